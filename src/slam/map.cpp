#include "map.h"

#include <algorithm>

namespace alight::slam {

void Map::remove_observation(int point_id, int kf_id) {
  auto it = points.find(point_id);
  if (it == points.end()) return;
  auto& obs = it->second.observations;
  for (auto o = obs.begin(); o != obs.end(); ++o) {
    if (o->kf_id != kf_id) continue;
    auto kf = keyframes.find(kf_id);
    if (kf != keyframes.end() && o->feature < static_cast<int>(kf->second.features.size()))
      kf->second.features[o->feature].point_id = -1;
    obs.erase(o);
    if (it->second.descriptor_kf == kf_id && !obs.empty()) {
      it->second.descriptor_kf = obs.back().kf_id;
      it->second.descriptor_feature = obs.back().feature;
    }
    break;
  }
  if (obs.size() < 2) remove_point(point_id);
}

void Map::remove_point(int point_id) {
  auto it = points.find(point_id);
  if (it == points.end()) return;
  for (const auto& o : it->second.observations) {
    auto kf = keyframes.find(o.kf_id);
    if (kf != keyframes.end() && o.feature < static_cast<int>(kf->second.features.size()))
      kf->second.features[o.feature].point_id = -1;
  }
  points.erase(it);
}

int Map::remove_keyframe(int kf_id) {
  auto kf = keyframes.find(kf_id);
  if (kf == keyframes.end()) return 0;
  std::vector<int> orphans;
  for (const auto& f : kf->second.features) {
    if (f.point_id < 0) continue;
    auto p = points.find(f.point_id);
    if (p == points.end()) continue;
    auto& obs = p->second.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const PointObservation& o) { return o.kf_id == kf_id; }),
              obs.end());
    if (p->second.descriptor_kf == kf_id && !obs.empty()) {
      p->second.descriptor_kf = obs.back().kf_id;
      p->second.descriptor_feature = obs.back().feature;
    }
    if (obs.size() < 2) orphans.push_back(f.point_id);
  }
  keyframes.erase(kf);
  for (int id : orphans) remove_point(id);
  return static_cast<int>(orphans.size());
}

}  // namespace alight::slam
