#include "alight/scenario/sim_landing.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "alight/sim/rendered_scene.h"

namespace alight {

Result<SimWorld> load_sim_world(const std::string& scene_arg, bool require_pad) {
  SimWorld w;
  // A path (an existing file, or anything that looks like one) is used as given; otherwise the
  // argument names a shipped scene.
  const bool looks_like_path = scene_arg.find('/') != std::string::npos ||
                               (scene_arg.size() > 5 && scene_arg.substr(scene_arg.size() - 5) == ".yaml");
  w.scene_path = std::filesystem::exists(scene_arg) || looks_like_path ? scene_arg : render::default_scene_path(scene_arg);
  auto scene = render::load_scene(w.scene_path);
  if (!scene) return make_error(scene.error());
  if (require_pad && !scene->pad) return make_error(fmt::format("{}: the scene has no landpad", w.scene_path));
  auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  if (!front) return make_error(front.error());
  auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  if (!bottom) return make_error(bottom.error());
  w.scene = std::make_shared<const render::Scene>(std::move(*scene));
  w.front = std::move(*front);
  w.bottom = std::move(*bottom);
  return w;
}

double bottom_camera_pad_error(const Simulator& sim, const render::Scene& scene) {
  const Eigen::Vector3d cam = sim.T_world_cam(CameraId::kBottom).translation();
  const Eigen::Vector3d pad = scene.pad->T_world_pad.translation();
  return (cam - pad).head<2>().norm();
}

SimLandingConfig paper_setup(std::shared_ptr<const render::Scene> scene, const CameraInfo& front,
                             const CameraInfo& bottom, std::uint64_t seed) {
  SimLandingConfig c;
  c.scene = std::move(scene);
  c.front = front;
  c.bottom = bottom;
  c.sim.seed = seed;
  const Eigen::Vector3d pad = c.scene->pad->T_world_pad.translation();
  c.sim.start.p_world_m = {pad.x() - 1.2, pad.y(), 0.0};
  c.sim.start.flight_state = FlightState::kLanded;
  c.sim.start.on_ground = true;
  c.runner.detector.pad_radius_m = c.scene->pad->radius_m;
  return c;
}

SimLandingResult fly_sim_landing(const SimLandingConfig& config, const SimLandingObserver& observer) {
  auto imager = std::make_shared<RenderedScene>(config.scene, config.front, config.bottom, config.render);
  SimParams sp = config.sim;
  // Start on whatever is below (floor or a box top).
  const double ground = imager->ground_height(sp.start.p_world_m.x(), sp.start.p_world_m.y());
  if (sp.start.flight_state == FlightState::kLanded) sp.start.p_world_m.z() = ground;
  Simulator sim(sp, config.front, config.bottom, imager);
  MissionRunner runner(sim, config.front, config.bottom, config.runner);
  const render::Scene& scene = *config.scene;

  SimLandingResult result;
  // The approach's figures are those of the last approach (a false target makes a second one).
  bool approach_just_ended = false;
  runner.on_transition = [&](const MissionTransition& tr) {
    if (tr.from == MissionState::kApproach && tr.to == MissionState::kSwitchToBottom) {
      result.approach_error_m = bottom_camera_pad_error(sim, scene);
      approach_just_ended = true;
    }
    if (observer.on_transition) observer.on_transition(tr);
  };
  // The navigation error of a cycle: the estimate and the truth at the same time. The estimator's
  // world frame is the drone's at the start (its position and heading).
  auto navigation_error = [&](const CycleRecord& rec) {
    const Eigen::Vector3d true_rel = scene.pad->T_world_pad.translation() - sim.truth().p_world_m;
    const Eigen::Vector3d est_rel =
        Eigen::AngleAxisd(sp.start.attitude_rad.yaw, Eigen::Vector3d::UnitZ()) * rec.estimate_now.pad_rel_world();
    return (est_rel - true_rel).head<2>().norm();
  };
  Eigen::Vector2d last_sighting_p_world_m = Eigen::Vector2d::Zero();
  // For the scale diagnostics: the true forward-camera centre of every cycle (world, m) and the
  // SLAM's tracked outputs (capture time, map, camera centre in map units, scales), of the approach.
  std::vector<std::pair<TimeNs, Eigen::Vector3d>> true_cam;
  std::vector<CycleRecord::SlamScale> slam_track;
  auto true_cam_at = [&](TimeNs t) {  // linear interpolation (clamped) in the cycle history
    auto it = std::lower_bound(true_cam.begin(), true_cam.end(), t,
                               [](const auto& e, TimeNs v) { return e.first < v; });
    if (it == true_cam.begin()) return it->second;
    if (it == true_cam.end()) return true_cam.back().second;
    const auto& [t1, c1] = *it;
    const auto& [t0, c0] = *(it - 1);
    const double w = t1 > t0 ? static_cast<double>(t - t0) / static_cast<double>(t1 - t0) : 1.0;
    return Eigen::Vector3d(c0 + w * (c1 - c0));
  };
  auto scale_errors = [&]() {
    if (slam_track.empty() || true_cam.empty()) return;
    // The newest output, and the newest one before it (same map, within kScaleMaxSpanS) from
    // which the forward camera truly moved kScaleMoveM.
    const CycleRecord::SlamScale& s1 = slam_track.back();
    const Eigen::Vector3d c1_true = true_cam_at(s1.t_capture_ns);
    const TimeNs t_oldest = s1.t_capture_ns - s_to_ns(SimLandingResult::kScaleMaxSpanS);
    const CycleRecord::SlamScale* s0 = nullptr;
    double d_true = 0.0;
    for (auto it = slam_track.rbegin(); it != slam_track.rend() && it->map_id == s1.map_id; ++it) {
      if (it->t_capture_ns < t_oldest) break;
      d_true = (c1_true - true_cam_at(it->t_capture_ns)).norm();
      if (d_true >= SimLandingResult::kScaleMoveM) {
        s0 = &*it;
        break;
      }
    }
    if (!s0) return;
    const double d_map = (s1.c_map - s0->c_map).norm();
    if (!(d_map > 0)) return;
    const double true_scale = d_true / d_map;
    result.approach_slam_scale_error = s1.fused_m_per_unit / true_scale - 1.0;
    result.approach_slam_own_scale_error = s1.slam_m_per_unit / true_scale - 1.0;
  };
  runner.on_cycle = [&](const CycleRecord& rec) {
    const bool approaching = rec.state == MissionState::kTurnToPad || rec.state == MissionState::kInitMap ||
                             rec.state == MissionState::kApproach;
    if (approaching) {
      true_cam.emplace_back(rec.t_ns, sim.T_world_cam(CameraId::kFront).translation());
      // One entry per SLAM output; a later cycle with the same output refreshes the scale the
      // estimator applies to it.
      if (rec.slam.t_capture_ns >= 0) {
        if (!slam_track.empty() && slam_track.back().t_capture_ns == rec.slam.t_capture_ns)
          slam_track.back() = rec.slam;
        else
          slam_track.push_back(rec.slam);
      }
    }
    if (approaching && rec.sightings > 0) {
      result.last_sighting_estimate_error_m = navigation_error(rec);
      last_sighting_p_world_m = sim.truth().p_world_m.head<2>();
    }
    if (rec.state == MissionState::kSwitchToBottom && approach_just_ended) {
      // The first cycle after the approach ended.
      approach_just_ended = false;
      result.approach_estimate_error_m = navigation_error(rec);
      scale_errors();  // the SLAM's track as the approach left it (the switch may have ended it)
      if (result.last_sighting_estimate_error_m >= 0)
        result.blind_distance_m = (sim.truth().p_world_m.head<2>() - last_sighting_p_world_m).norm();
    }
    if (observer.on_cycle) observer.on_cycle({rec.t_ns, sim.truth(), rec});
  };
  runner.on_inputs = observer.on_inputs;
  if (observer.on_frame) runner.on_frame = [&](const FrameRecord& f) { observer.on_frame(f, sim); };

  result.outcome = runner.run();
  result.duration_s = result.outcome.duration_s();
  result.final_error_m = bottom_camera_pad_error(sim, scene);
  const bool on_ground = sim.truth().flight_state == FlightState::kLanded;
  result.landed = result.outcome.landed && on_ground;
  result.aborted = result.outcome.aborted;
  result.abort_reason = result.outcome.abort_reason;
  const double pad_top = scene.pad->T_world_pad.translation().z();
  const bool on_pad_box = std::abs(sim.truth().p_world_m.z() - pad_top) < 0.02;
  if (result.landed) result.landing_error_m = result.final_error_m;
  result.on_pad = result.landed && on_pad_box && result.final_error_m <= scene.pad->radius_m;
  result.touched_down_off_pad = on_ground && !result.on_pad;
  return result;
}

}  // namespace alight
