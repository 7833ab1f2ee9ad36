#include "alight/slam/slam.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <unordered_set>
#include <cstdio>
#include <deque>

#include "alight/core/rotation.h"
#include "alight/slam/navdata_odometry.h"
#include "bundle_adjustment.h"
#include "geometry.h"
#include "map.h"

namespace alight::slam {

const char* to_string(TrackingQuality q) {
  switch (q) {
    case TrackingQuality::kNotInitialized: return "not_initialized";
    case TrackingQuality::kGood: return "good";
    case TrackingQuality::kWeak: return "weak";
    case TrackingQuality::kLost: return "lost";
  }
  return "?";
}

std::string SlamParams::validate() const {
  if (max_features < 20) return "slam: max_features must be >= 20";
  if (grid_cols < 1 || grid_rows < 1) return "slam: grid must be at least 1x1";
  if (klt_window_px < 5 || klt_levels < 0) return "slam: klt_window_px >= 5 and klt_levels >= 0";
  if (!(ransac_threshold_px > 0) || !(huber_px > 0) || !(inlier_threshold_px > 0)) return "slam: pixel thresholds must be positive";
  if (min_inliers < 6) return "slam: min_inliers must be >= 6";
  if (!(good_ratio > weak_ratio && weak_ratio >= 0)) return "slam: need good_ratio > weak_ratio >= 0";
  if (!(init_min_baseline_m > 0) || init_min_points < 8) return "slam: initialisation needs a baseline and >= 8 points";
  if (!(kf_min_interval_s > 0) || !(kf_min_distance_m > 0)) return "slam: keyframe spacing must be positive";
  if (ba_window < 2 || ba_iterations < 1) return "slam: ba_window >= 2, ba_iterations >= 1";
  if (mapping_lag_frames < 0) return "slam: mapping_lag_frames must be >= 0";
  if (max_keyframes < ba_window + 1) return "slam: max_keyframes must exceed ba_window";
  if (reloc_min_inliers < 6 || reloc_max_keyframes < 1) return "slam: relocalisation limits";
  if (!(metric_rel_std > 0) || !(position_std_base_m > 0)) return "slam: metric_rel_std and position_std_base_m must be positive";
  if (!(displacement_std_base_m > 0) || !(displacement_std_rel >= 0) || !(displacement_interval_s >= 0))
    return "slam: displacement_std_base_m must be positive, displacement_std_rel and displacement_interval_s >= 0";
  if (anchor_max_tries < 0 || !(anchor_max_shift_m > 0) || !(anchor_max_rotation_deg > 0))
    return "slam: anchor_max_tries >= 0, anchor_max_shift_m and anchor_max_rotation_deg > 0";
  if (!(init_rotation_prior_std_deg >= 0) || !(init_max_hint_angle_deg > 0 && init_max_hint_angle_deg <= 180) ||
      !(init_attitude_half_window_s >= 0))
    return "slam: init_rotation_prior_std_deg and init_attitude_half_window_s must be >= 0, init_max_hint_angle_deg in (0, 180]";
  if (premap_landpad_frames < 0 || !(premap_landpad_interval_s >= 0))
    return "slam: premap_landpad_frames and premap_landpad_interval_s must be >= 0";
  return scale.validate();
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/// A feature followed from frame to frame by KLT.
struct Track {
  cv::Point2f px;                                  ///< raw pixel in the current frame
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();   ///< ideal normalised coordinates
  int point_id = -1;                               ///< map point, or -1 for a candidate
  int first_kf = -1, first_feature = -1;           ///< candidate: its first keyframe view
};

/// Raw pixel -> ideal normalised coordinates through a table at integer pixels (bilinear).
class Undistorter {
 public:
  explicit Undistorter(const CameraInfo& cam) : w_(cam.width), h_(cam.height), table_(cam.width * cam.height) {
    for (int v = 0; v < h_; ++v)
      for (int u = 0; u < w_; ++u) table_[v * w_ + u] = cam.pixel_to_normalized({u, v});
  }
  Eigen::Vector2d operator()(float u, float v) const {
    const float uc = std::clamp(u, 0.0f, static_cast<float>(w_ - 1) - 1e-3f);
    const float vc = std::clamp(v, 0.0f, static_cast<float>(h_ - 1) - 1e-3f);
    const int u0 = static_cast<int>(uc), v0 = static_cast<int>(vc);
    const double a = uc - static_cast<float>(u0), b = vc - static_cast<float>(v0);
    const auto& p00 = table_[v0 * w_ + u0];
    const auto& p10 = table_[v0 * w_ + u0 + 1];
    const auto& p01 = table_[(v0 + 1) * w_ + u0];
    const auto& p11 = table_[(v0 + 1) * w_ + u0 + 1];
    return (1 - a) * (1 - b) * p00 + a * (1 - b) * p10 + (1 - a) * b * p01 + a * b * p11;
  }

 private:
  int w_, h_;
  std::vector<Eigen::Vector2d> table_;
};

/// A local bundle adjustment over a snapshot of the map (runs on the worker thread).
struct MappingJob {
  BaProblem problem;
  BaOptions options;
  std::vector<int> pose_kf;                    ///< problem pose -> keyframe id
  std::vector<int> point_ids;                  ///< problem point -> map point id
  std::vector<std::pair<int, int>> obs_ids;    ///< observation -> (point id, keyframe id)
  BaSummary summary;
  std::vector<double> errors_px;
  double ms = 0.0;
};

void run_mapping_job(MappingJob& job) {
  const auto t0 = Clock::now();
  job.summary = bundle_adjust(job.problem, job.options);
  job.errors_px = reprojection_errors_px(job.problem, job.options.f_px);
  job.ms = ms_since(t0);
}

cv::Mat to_grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

double rotation_angle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
}

}  // namespace

struct MonocularSlam::Impl {
  Impl(const CameraInfo& c, const CameraMount& m, SlamParams params)
      : cam(c), mount(m), p(params), f_px(0.5 * (c.fx + c.fy)), undistort(c), scale(params.scale) {
    orb = cv::ORB::create(500, 1.2f, 1, kOrbBorder, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
  }
  ~Impl() { finish_job(false); }

  static constexpr int kOrbBorder = 16;  ///< ORB's patch needs this much margin

  // --- configuration
  CameraInfo cam;
  CameraMount mount;
  SlamParams p;
  double f_px;
  Undistorter undistort;
  cv::Ptr<cv::ORB> orb;

  // --- state
  NavdataOdometry odometry;
  ScaleEstimator scale;
  double init_scale_m_per_unit = 1.0;
  Map map;
  SlamStats stats;
  bool initialized = false;
  TrackingQuality quality = TrackingQuality::kNotInitialized;
  std::vector<Track> tracks;
  std::vector<cv::Mat> prev_pyramid;
  cv::Mat prev_grey;
  Eigen::Isometry3d T_cam_map = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cam_map_prev = Eigen::Isometry3d::Identity();
  bool have_velocity = false;
  int frame_index = 0;
  TimeNs prev_frame_t_ns = 0;
  Eigen::Matrix3d R_odom_map = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_odom_map = Eigen::Vector3d::Zero();

  struct Reference {
    TimeNs t_ns = 0;
    cv::Mat grey;
    std::vector<cv::Point2f> px;   ///< per reference feature
    Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
    int attempts = 0;
  };
  std::optional<Reference> ref;

  int last_kf_id = -1;
  TimeNs last_kf_t_ns = 0;
  int last_kf_tracked = 0;
  double last_kf_median_depth = 1.0;
  bool need_keyframe = false;

  struct ScaleSample {
    TimeNs t_ns = 0;
    Eigen::Vector3d c_visual = Eigen::Vector3d::Zero();  ///< camera centre, odom axes, map units
    /// The frame's pose relative to the newest keyframe then: bundle adjustment moves the
    /// keyframes, and a displacement must be measured in one version of the map.
    int kf_id = -1;
    Eigen::Isometry3d T_cam_kf = Eigen::Isometry3d::Identity();
    Eigen::Vector3d c_metric = Eigen::Vector3d::Zero();  ///< camera centre, odom, metres
    int jumps = 0;
    bool sonar_valid = false;
  };
  std::optional<ScaleSample> scale_anchor;
  std::deque<ScaleSample> scale_queue;  ///< waiting for the sonar readings after their time
  TimeNs last_floor_pair_ns = -1;  ///< the newest floor pair's time (ScaleParams::floor_interval_s)

  /// A pose kept relative to a keyframe, so that bundle adjustment moves it with the keyframe
  /// (the stored map pose stands in if the keyframe was culled).
  struct KfRelativePose {
    int kf_id = -1;
    Eigen::Isometry3d T_cam_kf = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d T_cam_map = Eigen::Isometry3d::Identity();
  };
  KfRelativePose kf_relative(const Eigen::Isometry3d& T_cam_map_pose, int kf_id) const {
    KfRelativePose r;
    r.T_cam_map = T_cam_map_pose;
    if (auto kf = map.keyframes.find(kf_id); kf != map.keyframes.end()) {
      r.kf_id = kf_id;
      r.T_cam_kf = T_cam_map_pose * kf->second.T_cam_map.inverse();
    }
    return r;
  }
  Eigen::Isometry3d current_map_pose(const KfRelativePose& r) const {
    auto kf = map.keyframes.find(r.kf_id);
    return kf == map.keyframes.end() ? r.T_cam_map : r.T_cam_kf * kf->second.T_cam_map;
  }
  static Eigen::Vector3d centre_of(const Eigen::Isometry3d& T_cam_map_pose) {
    return -(T_cam_map_pose.linear().transpose() * T_cam_map_pose.translation());
  }

  // Odometry-style output (integrate_output): the previous output's map pose and odom centre.
  struct OutputAnchor {
    KfRelativePose pose;
    Eigen::Vector3d c_odom_m = Eigen::Vector3d::Zero();  ///< camera centre, odom, metres
  };
  std::optional<OutputAnchor> out_anchor;
  // The previous tracked output, for SlamOutput::displacement_odom_m.
  struct DisplacementAnchor {
    KfRelativePose pose;
    TimeNs t_ns = 0;
    int map_id = 0;
  };
  std::optional<DisplacementAnchor> disp_anchor;
  /// The last frame tracked well (landpad observations refer to it) and the landpad anchor.
  struct LandpadFrame {
    KfRelativePose pose;
    TimeNs t_ns = 0;
    int map_id = 0;
    Eigen::Vector3d p_pad_in_cam = Eigen::Vector3d::Zero();  ///< metres, camera axes
  };
  std::optional<LandpadFrame> last_good_frame, landpad_anchor;
  /// Landpad sightings from before the map existed (SlamParams::premap_landpad_frames): the frame's
  /// ORB features and its pose in odom (a hint), kept until the map is initialised; then located
  /// in the map (as the first view is), so that the pad's metric size also scales a map that
  /// started only after the pad had left the view.
  struct PremapLandpadFrame {
    TimeNs t_ns = 0;
    Eigen::Vector3d p_pad_in_cam = Eigen::Vector3d::Zero();
    Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    std::optional<KfRelativePose> located;
  };
  std::deque<PremapLandpadFrame> premap_frames;
  int premap_tries = 0;
  Eigen::Isometry3d last_frame_T_odom_body = Eigen::Isometry3d::Identity();
  bool integrating = false;  ///< the output integrates displacements (the scale was metric)
  std::deque<std::pair<TimeNs, Eigen::Vector3d>> recent_output;  ///< integrated outputs of the last second

  // The first forward frame (anchor_first_view).
  struct FirstView {
    TimeNs t_ns = 0;
    Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    int tries = 0;
    std::optional<KfRelativePose> located;
    bool done = false;  ///< applied, or given up
    /// Applied to the current map (so located): the map -> odom similarity pivots on it
    /// (output_pose).
    bool applied = false;
  };
  std::optional<FirstView> first_view;

  std::unique_ptr<MappingJob> job;
  std::future<void> job_future;
  int job_merge_frame = 0;

  // ------------------------------------------------------------------ helpers
  double current_scale() const { return scale.valid() ? scale.scale() : init_scale_m_per_unit; }
  /// Metric: the scale's relative std below metric_rel_std; once the output integrates
  /// displacements (the past is fixed, only the current scale matters) up to twice that, so that
  /// the recency weighting's loss of old pairs during slow flight does not switch the fusion off.
  bool scale_is_metric() const {
    if (!scale.valid()) return false;
    return scale.rel_std() < (integrating ? 2.0 : 1.0) * p.metric_rel_std;
  }

  Eigen::Isometry3d T_odom_cam_of(const Eigen::Isometry3d& T_odom_body) const { return T_odom_body * mount.T_body_cam; }

  Eigen::Isometry3d prior_or_odometry(TimeNs t_ns, const std::optional<Eigen::Isometry3d>& prior) const {
    if (prior) return *prior;
    if (auto s = odometry.at(t_ns)) return s->T_odom_body();
    return Eigen::Isometry3d::Identity();
  }

  /// T_odom_body of a map pose with the current scale (map -> odom similarity).
  Eigen::Isometry3d odom_body_from_map(const Eigen::Isometry3d& T_cam_map_pose) const {
    const Eigen::Isometry3d T_map_cam = T_cam_map_pose.inverse();
    Eigen::Isometry3d T_odom_cam = Eigen::Isometry3d::Identity();
    T_odom_cam.linear() = R_odom_map * T_map_cam.linear();
    T_odom_cam.translation() = R_odom_map * (current_scale() * T_map_cam.translation()) + t_odom_map;
    return T_odom_cam * mount.T_body_cam.inverse();
  }

  bool inside(const cv::Point2f& q, int border) const {
    const auto b = static_cast<float>(border);
    return q.x >= b && q.y >= b && q.x < static_cast<float>(cam.width) - b && q.y < static_cast<float>(cam.height) - b;
  }

  void build_pyramid(const cv::Mat& grey, std::vector<cv::Mat>& pyr) const {
    cv::buildOpticalFlowPyramid(grey, pyr, cv::Size(p.klt_window_px, p.klt_window_px), p.klt_levels, true);
  }

  /// KLT of every track from the previous frame; drops the failures. `guess` holds initial
  /// positions (same size as tracks) or is empty.
  void klt(const std::vector<cv::Mat>& pyr, const std::vector<cv::Point2f>& guess) {
    if (tracks.empty() || prev_pyramid.empty()) return;
    std::vector<cv::Point2f> from(tracks.size()), to;
    for (std::size_t i = 0; i < tracks.size(); ++i) from[i] = tracks[i].px;
    int flags = 0;
    if (guess.size() == tracks.size()) {
      to = guess;
      flags = cv::OPTFLOW_USE_INITIAL_FLOW;
    }
    std::vector<uchar> status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev_pyramid, pyr, from, to, status, err, cv::Size(p.klt_window_px, p.klt_window_px),
                             p.klt_levels, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03),
                             flags);
    std::vector<Track> kept;
    kept.reserve(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      if (!status[i] || err[i] > p.klt_max_error || !inside(to[i], p.border_px)) continue;
      Track t = tracks[i];
      t.px = to[i];
      t.xn = undistort(t.px.x, t.px.y);
      kept.push_back(t);
    }
    tracks.swap(kept);
  }

  /// FAST corners of the frame, strongest first, away from the border.
  std::vector<cv::KeyPoint> detect_corners(const cv::Mat& grey, int max_count) const {
    std::vector<cv::KeyPoint> kps;
    cv::FAST(grey, kps, p.fast_threshold, true);
    const int border = std::max(p.border_px, kOrbBorder + 1);
    kps.erase(std::remove_if(kps.begin(), kps.end(),
                             [&](const cv::KeyPoint& k) { return !inside(k.pt, border); }),
              kps.end());
    cv::KeyPointsFilter::retainBest(kps, max_count);
    std::stable_sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
    for (auto& k : kps) {
      k.size = 31.0f;
      k.angle = 0.0f;  // upright descriptors: the drone barely rolls; steady across frames
      k.octave = 0;
    }
    return kps;
  }

  /// Upright ORB descriptors at `kps`; class_id keeps each keypoint's original index.
  cv::Mat describe(const cv::Mat& grey, std::vector<cv::KeyPoint>& kps) const {
    for (std::size_t i = 0; i < kps.size(); ++i) kps[i].class_id = static_cast<int>(i);
    cv::Mat desc;
    orb->compute(grey, kps, desc);
    return desc;
  }

  // ------------------------------------------------------------------ mapping jobs
  void finish_job(bool merge) {
    if (!job) return;
    const auto t0 = Clock::now();
    if (job_future.valid()) job_future.get();
    stats.mapping_wait_ms_total += ms_since(t0);
    if (merge) merge_job(*job);
    job.reset();
  }

  void schedule_job() {
    finish_job(true);
    auto j = std::make_unique<MappingJob>();
    // Window: the last ba_window keyframes; their points; every observer of those (older ones fixed).
    std::vector<int> window;
    // A small map is adjusted whole (its first two keyframes fixed): the early map is where the
    // scale and the geometry are still weak, and every keyframe constrains the others.
    const int window_size = static_cast<int>(map.keyframes.size()) <= p.global_ba_max_keyframes
                                ? static_cast<int>(map.keyframes.size())
                                : p.ba_window;
    for (auto it = map.keyframes.rbegin(); it != map.keyframes.rend() && static_cast<int>(window.size()) < window_size; ++it)
      window.push_back(it->first);
    std::reverse(window.begin(), window.end());
    std::unordered_map<int, int> pose_index;
    auto add_pose = [&](int kf_id, bool fixed) {
      auto it = pose_index.find(kf_id);
      if (it != pose_index.end()) return it->second;
      const int idx = static_cast<int>(j->pose_kf.size());
      pose_index[kf_id] = idx;
      j->pose_kf.push_back(kf_id);
      j->problem.T_cam_map.push_back(map.keyframes.at(kf_id).T_cam_map);
      j->problem.pose_fixed.push_back(fixed);
      return idx;
    };
    for (std::size_t i = 0; i < window.size(); ++i) add_pose(window[i], false);
    std::unordered_map<int, int> point_index;
    for (int kf_id : window)
      for (const auto& f : map.keyframes.at(kf_id).features)
        if (f.point_id >= 0 && !point_index.count(f.point_id)) {
          point_index[f.point_id] = static_cast<int>(j->point_ids.size());
          j->point_ids.push_back(f.point_id);
          j->problem.points.push_back(map.points.at(f.point_id).p_map);
        }
    for (std::size_t pi = 0; pi < j->point_ids.size(); ++pi) {
      const MapPoint& mp = map.points.at(j->point_ids[pi]);
      for (const auto& o : mp.observations) {
        const int pose = add_pose(o.kf_id, true);
        j->problem.observations.push_back({pose, static_cast<int>(pi), map.keyframes.at(o.kf_id).features[o.feature].xn});
        j->obs_ids.emplace_back(mp.id, o.kf_id);
      }
    }
    // Gauge: fixed poses (older observers, else the window's oldest ones).
    int fixed = static_cast<int>(std::count(j->problem.pose_fixed.begin(), j->problem.pose_fixed.end(), true));
    for (std::size_t i = 0; i < window.size() && fixed < p.ba_min_fixed_poses; ++i) {
      j->problem.pose_fixed[i] = true;
      ++fixed;
    }
    j->options.f_px = f_px;
    j->options.huber_px = p.ba_huber_px;
    j->options.max_iterations = p.ba_iterations;
    job = std::move(j);
    job_merge_frame = frame_index + p.mapping_lag_frames;
    ++stats.ba_runs;
    if (p.synchronous_mapping) {
      run_mapping_job(*job);
    } else {
      MappingJob* raw = job.get();
      job_future = std::async(std::launch::async, [raw] { run_mapping_job(*raw); });
    }
    if (p.mapping_lag_frames == 0) finish_job(true);
  }

  void merge_job(MappingJob& j) {
    stats.mapping_ms_total += j.ms;
    stats.mapping_ms_max = std::max(stats.mapping_ms_max, j.ms);
    if (!j.summary.usable) return;
    // The tracked pose stays where it is relative to the newest keyframe (the map moved under it:
    // without this the next frame's pose jumps by the adjustment, against the motion prior).
    std::optional<Eigen::Isometry3d> T_cam_kf, T_prev_kf;
    if (auto it = map.keyframes.find(last_kf_id); it != map.keyframes.end()) {
      T_cam_kf = T_cam_map * it->second.T_cam_map.inverse();
      T_prev_kf = T_cam_map_prev * it->second.T_cam_map.inverse();
    }
    for (std::size_t i = 0; i < j.pose_kf.size(); ++i) {
      if (j.problem.pose_fixed[i]) continue;
      auto it = map.keyframes.find(j.pose_kf[i]);
      if (it != map.keyframes.end()) it->second.T_cam_map = j.problem.T_cam_map[i];
    }
    if (T_cam_kf && p.adjust_pose_on_merge) {
      const Eigen::Isometry3d& T_kf_map = map.keyframes.at(last_kf_id).T_cam_map;
      T_cam_map = *T_cam_kf * T_kf_map;
      T_cam_map_prev = *T_prev_kf * T_kf_map;
    }
    for (std::size_t i = 0; i < j.point_ids.size(); ++i) {
      auto it = map.points.find(j.point_ids[i]);
      if (it != map.points.end()) it->second.p_map = j.problem.points[i];
    }
    // Culling: observations the adjusted map cannot explain; points left with < 2 views go.
    const std::size_t before = map.points.size();
    for (std::size_t i = 0; i < j.obs_ids.size(); ++i)
      if (j.errors_px[i] > p.cull_error_px) map.remove_observation(j.obs_ids[i].first, j.obs_ids[i].second);
    stats.points_culled += static_cast<int>(before - map.points.size());
    if (p.debug_log)
      std::fprintf(stderr, "dbg merge: ba %d poses %zu points rmse %.2f -> %.2f px, culled %zu points\n",
                   static_cast<int>(j.pose_kf.size()), j.point_ids.size(), j.summary.initial_rmse_px,
                   j.summary.final_rmse_px, before - map.points.size());
    cull_keyframes();
    drop_dead_tracks();
  }

  /// Redundant keyframes (PTAM/ORB-SLAM style): most of their points are seen by enough others.
  void cull_keyframes() {
    if (map.keyframes.size() < 4) return;
    std::vector<int> ids;
    for (const auto& [id, kf] : map.keyframes) ids.push_back(id);
    // Candidates: the window except its newest two keyframes and the map's first one.
    const int n = static_cast<int>(ids.size());
    for (int k = std::max(1, n - p.ba_window); k < n - 2; ++k) {
      const Keyframe& kf = map.keyframes.at(ids[k]);
      int pts = 0, redundant = 0;
      for (const auto& f : kf.features) {
        if (f.point_id < 0) continue;
        ++pts;
        if (static_cast<int>(map.points.at(f.point_id).observations.size()) - 1 >= p.kf_redundant_observers) ++redundant;
      }
      if (pts > 0 && redundant >= p.kf_redundant_ratio * pts) {
        stats.points_culled += map.remove_keyframe(ids[k]);
        ++stats.keyframes_culled;
        break;  // one per merge keeps the window stable
      }
    }
    while (static_cast<int>(map.keyframes.size()) > p.max_keyframes) {
      stats.points_culled += map.remove_keyframe(map.keyframes.begin()->first);
      ++stats.keyframes_culled;
    }
  }

  void drop_dead_tracks() {
    std::vector<Track> kept;
    kept.reserve(tracks.size());
    for (auto& t : tracks) {
      if (t.point_id >= 0 && !map.points.count(t.point_id)) continue;
      if (t.point_id < 0 && t.first_kf >= 0 && !map.keyframes.count(t.first_kf)) t.first_kf = -1;
      kept.push_back(t);
    }
    tracks.swap(kept);
  }

  // ------------------------------------------------------------------ initialisation
  void start_reference(const cv::Mat& grey, TimeNs t_ns, const Eigen::Isometry3d& T_odom_body) {
    Reference r;
    r.t_ns = t_ns;
    r.grey = grey.clone();
    r.T_odom_cam = T_odom_cam_of(T_odom_body);
    tracks.clear();
    const auto corners = detect_corners(grey, p.max_features * 4);
    // Spread over the grid: the strongest corners per cell first.
    std::vector<int> per_cell(p.grid_cols * p.grid_rows, 0);
    const int cap = (p.max_features + static_cast<int>(per_cell.size()) - 1) / static_cast<int>(per_cell.size());
    cv::Mat occupied = cv::Mat::zeros(grey.size(), CV_8U);
    for (const auto& k : corners) {
      const int cx = std::min(p.grid_cols - 1, static_cast<int>(k.pt.x / static_cast<float>(grey.cols) * static_cast<float>(p.grid_cols)));
      const int cy = std::min(p.grid_rows - 1, static_cast<int>(k.pt.y / static_cast<float>(grey.rows) * static_cast<float>(p.grid_rows)));
      if (per_cell[cy * p.grid_cols + cx] >= cap || occupied.at<uchar>(cv::Point(k.pt))) continue;
      ++per_cell[cy * p.grid_cols + cx];
      cv::circle(occupied, k.pt, p.min_feature_distance_px, cv::Scalar(255), -1);
      Track t;
      t.px = k.pt;
      t.xn = undistort(k.pt.x, k.pt.y);
      t.first_feature = static_cast<int>(r.px.size());
      r.px.push_back(k.pt);
      tracks.push_back(t);
    }
    ref = std::move(r);
  }

  bool try_initialize(const cv::Mat& grey, TimeNs t_ns, const Eigen::Isometry3d& T_odom_body) {
    if (static_cast<int>(tracks.size()) < p.init_min_points * 3 / 2) {
      if (p.debug_log && ref)
        std::fprintf(stderr,
                     "dbg init: new reference at t=%.3f: %zu tracks left of the one at t=%.3f\n",
                     ns_to_s(t_ns), tracks.size(), ns_to_s(ref->t_ns));
      start_reference(grey, t_ns, T_odom_body);
      return false;
    }
    std::vector<double> disp;
    for (const auto& t : tracks) disp.push_back(cv::norm(t.px - ref->px[t.first_feature]));
    std::nth_element(disp.begin(), disp.begin() + static_cast<std::ptrdiff_t>(disp.size() / 2), disp.end());
    const double parallax = disp[disp.size() / 2];
    const Eigen::Isometry3d T_odom_cam = T_odom_cam_of(T_odom_body);
    const Eigen::Vector3d move_odom = T_odom_cam.translation() - ref->T_odom_cam.translation();
    const double baseline = move_odom.norm();
    if (baseline < p.init_min_baseline_m || parallax < p.init_min_parallax_px) {
      if (ns_to_s(t_ns - ref->t_ns) > p.init_max_wait_s && baseline < p.init_min_baseline_m) {
        if (p.debug_log)
          std::fprintf(stderr,
                       "dbg init: new reference at t=%.3f: the one at t=%.3f is %.3f m away after "
                       "%.1f s (%.2f m needed)\n",
                       ns_to_s(t_ns), ns_to_s(ref->t_ns), baseline, ns_to_s(t_ns - ref->t_ns),
                       p.init_min_baseline_m);
        start_reference(grey, t_ns, T_odom_body);
      }
      return false;
    }
    std::vector<Eigen::Vector2d> xn0, xn1;
    for (const auto& t : tracks) {
      const cv::Point2f& q = ref->px[t.first_feature];
      xn0.push_back(undistort(q.x, q.y));
      xn1.push_back(t.xn);
    }
    TwoViewParams tv;
    tv.f_px = f_px;
    tv.min_points = p.init_min_points;
    tv.min_parallax_deg = p.min_triangulation_deg;
    tv.rotation_prior_std_deg = p.init_rotation_prior_std_deg;
    tv.max_hint_angle_deg = p.init_max_hint_angle_deg;
    const Eigen::Vector3d hint_c0 = ref->T_odom_cam.linear().transpose() * move_odom;
    // The navdata's rotation between the two views (camera 0 axes -> camera 1 axes), from the
    // attitude averaged around each view's capture time.
    const auto R_odom_cam_at = [&](TimeNs t, const Eigen::Matrix3d& fallback) -> Eigen::Matrix3d {
      if (!(p.init_attitude_half_window_s > 0)) return fallback;
      const auto a = odometry.smoothed_attitude(t, p.init_attitude_half_window_s);
      return a ? Eigen::Matrix3d(rotation_from_rpy(*a) * mount.T_body_cam.linear()) : fallback;
    };
    const Eigen::Matrix3d R_hint_c1_c0 = R_odom_cam_at(t_ns, T_odom_cam.linear()).transpose() *
                                         R_odom_cam_at(ref->t_ns, ref->T_odom_cam.linear());
    const TwoViewResult res = two_view_initialize(xn0, xn1, tv, hint_c0, R_hint_c1_c0);
    if (!res.ok) {
      if (p.debug_log)
        std::fprintf(stderr,
                     "dbg init: two views t=%.3f and t=%.3f (%.3f m, %.1f px) rejected: %s\n",
                     ns_to_s(ref->t_ns), ns_to_s(t_ns), baseline, parallax, res.reason);
      if (++ref->attempts > 8) start_reference(grey, t_ns, T_odom_body);
      return false;
    }
    if (p.debug_log) {
      const double rot_err = Eigen::AngleAxisd(res.T_c1_c0.linear() * R_hint_c1_c0.transpose()).angle();
      const Eigen::Vector3d c1 = -(res.T_c1_c0.linear().transpose() * res.T_c1_c0.translation());
      const double t_err = std::acos(std::clamp(c1.normalized().dot(hint_c0.normalized()), -1.0, 1.0));
      std::fprintf(stderr, "dbg init: ref t=%.3f now t=%.3f baseline %.4f m (odom move %.4f %.4f %.4f), %d points, parallax %.2f deg, rotation off navdata %.2f deg (turned %.2f deg, navdata %.2f), direction off navdata %.2f deg\n",
                   ns_to_s(ref->t_ns), ns_to_s(t_ns), baseline, move_odom.x(), move_odom.y(), move_odom.z(),
                   res.triangulated, res.median_parallax_deg, rot_err * 180 / 3.14159265,
                   Eigen::AngleAxisd(res.T_c1_c0.linear()).angle() * 180 / 3.14159265, Eigen::AngleAxisd(R_hint_c1_c0).angle() * 180 / 3.14159265,
                   t_err * 180 / 3.14159265);
    }
    create_map(grey, t_ns, res, xn0, baseline);
    return true;
  }

  void create_map(const cv::Mat& grey, TimeNs t_ns, const TwoViewResult& res, const std::vector<Eigen::Vector2d>& xn0,
                  double baseline_m) {
    map.clear();
    R_odom_map = ref->T_odom_cam.linear();
    t_odom_map = ref->T_odom_cam.translation();
    init_scale_m_per_unit = baseline_m;  // |t| = 1 map unit between the two views
    out_anchor.reset();
    integrating = false;
    recent_output.clear();
    if (first_view) {  // a new map: locate the first view in it
      first_view->tries = 0;
      first_view->located.reset();
      first_view->done = false;
      first_view->applied = false;
    }
    scale.clear();
    scale_anchor.reset();
    scale_queue.clear();
    last_floor_pair_ns = -1;

    Keyframe kf0;
    kf0.id = map.next_kf_id++;
    kf0.t_ns = ref->t_ns;
    Keyframe kf1;
    kf1.id = map.next_kf_id++;
    kf1.t_ns = t_ns;
    kf1.T_cam_map = res.T_c1_c0;
    std::vector<cv::KeyPoint> k0, k1;
    std::vector<Track> kept;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      Track t = tracks[i];
      KeyframeFeature f0, f1;
      f0.px = {ref->px[t.first_feature].x, ref->px[t.first_feature].y};
      f0.xn = xn0[i];
      f1.px = {t.px.x, t.px.y};
      f1.xn = t.xn;
      const int i0 = static_cast<int>(kf0.features.size());
      const int i1 = static_cast<int>(kf1.features.size());
      if (res.points_c0[i]) {
        MapPoint mp;
        mp.id = map.next_point_id++;
        mp.p_map = *res.points_c0[i];
        mp.observations = {{kf0.id, i0}, {kf1.id, i1}};
        mp.descriptor_kf = kf1.id;
        mp.descriptor_feature = i1;
        mp.created_kf = kf1.id;
        f0.point_id = f1.point_id = mp.id;
        t.point_id = mp.id;
        map.points.emplace(mp.id, std::move(mp));
      } else {
        t.first_kf = kf0.id;
        t.first_feature = i0;
      }
      kf0.features.push_back(f0);
      kf1.features.push_back(f1);
      k0.emplace_back(ref->px[tracks[i].first_feature], 31.0f, 0.0f);
      k1.emplace_back(t.px, 31.0f, 0.0f);
      if (t.point_id < 0) {
        // Candidate: also listed in kf1 at i1 but first seen in kf0.
      }
      kept.push_back(t);
    }
    attach_descriptors(ref->grey, kf0, k0);
    attach_descriptors(grey, kf1, k1);
    tracks.swap(kept);
    map.keyframes.emplace(kf0.id, std::move(kf0));
    const int kf1_id = kf1.id;
    map.keyframes.emplace(kf1.id, std::move(kf1));
    T_cam_map = res.T_c1_c0;
    T_cam_map_prev = T_cam_map;
    have_velocity = false;
    initialized = true;
    premap_tries = 0;
    ref.reset();
    ++stats.initialisations;
    stats.keyframes_created += 2;
    note_keyframe(kf1_id, t_ns);
    add_new_features(grey, map.keyframes.at(kf1_id), {});
    schedule_job();
  }

  /// Computes descriptors for a keyframe's features (keypoints in feature order).
  void attach_descriptors(const cv::Mat& grey, Keyframe& kf, std::vector<cv::KeyPoint> kps) const {
    cv::Mat desc = describe(grey, kps);
    kf.descriptors = cv::Mat::zeros(static_cast<int>(kf.features.size()), 32, CV_8U);
    for (std::size_t r = 0; r < kps.size(); ++r) {
      const int idx = kps[r].class_id;
      desc.row(static_cast<int>(r)).copyTo(kf.descriptors.row(idx));
      kf.features[idx].has_descriptor = true;
    }
  }

  void note_keyframe(int kf_id, TimeNs t_ns) {
    last_kf_id = kf_id;
    last_kf_t_ns = t_ns;
    last_kf_tracked = 0;
    std::vector<double> depth;
    const Keyframe& kf = map.keyframes.at(kf_id);
    for (const auto& f : kf.features)
      if (f.point_id >= 0) {
        ++last_kf_tracked;
        depth.push_back((kf.T_cam_map * map.points.at(f.point_id).p_map).z());
      }
    if (!depth.empty()) {
      std::nth_element(depth.begin(), depth.begin() + static_cast<std::ptrdiff_t>(depth.size() / 2), depth.end());
      last_kf_median_depth = std::max(1e-3, depth[depth.size() / 2]);
    }
  }

  // ------------------------------------------------------------------ keyframes
  /// New candidate tracks in the free parts of the image, listed as features of `kf` (which
  /// must be the frame `grey`). `corners` may hold the frame's corners already.
  void add_new_features(const cv::Mat& grey, Keyframe& kf, std::vector<cv::KeyPoint> corners) {
    if (corners.empty()) corners = detect_corners(grey, p.max_features * 4);
    cv::Mat occupied = cv::Mat::zeros(grey.size(), CV_8U);
    std::vector<int> per_cell(p.grid_cols * p.grid_rows, 0);
    auto cell = [&](const cv::Point2f& q) {
      const int cx = std::min(p.grid_cols - 1, static_cast<int>(q.x / static_cast<float>(grey.cols) * static_cast<float>(p.grid_cols)));
      const int cy = std::min(p.grid_rows - 1, static_cast<int>(q.y / static_cast<float>(grey.rows) * static_cast<float>(p.grid_rows)));
      return cy * p.grid_cols + cx;
    };
    for (const auto& t : tracks) {
      cv::circle(occupied, t.px, p.min_feature_distance_px, cv::Scalar(255), -1);
      ++per_cell[cell(t.px)];
    }
    const int cap = (p.max_features + static_cast<int>(per_cell.size()) - 1) / static_cast<int>(per_cell.size());
    std::vector<cv::KeyPoint> added;
    for (const auto& k : corners) {
      if (static_cast<int>(tracks.size()) >= p.max_features) break;
      if (per_cell[cell(k.pt)] >= cap || occupied.at<uchar>(cv::Point(k.pt))) continue;
      ++per_cell[cell(k.pt)];
      cv::circle(occupied, k.pt, p.min_feature_distance_px, cv::Scalar(255), -1);
      Track t;
      t.px = k.pt;
      t.xn = undistort(k.pt.x, k.pt.y);
      t.first_kf = kf.id;
      t.first_feature = static_cast<int>(kf.features.size());
      KeyframeFeature f;
      f.px = {k.pt.x, k.pt.y};
      f.xn = t.xn;
      kf.features.push_back(f);
      tracks.push_back(t);
      added.push_back(k);
    }
    if (added.empty()) return;
    const int base = kf.descriptors.rows;
    cv::Mat desc = describe(grey, added);
    cv::Mat grown = cv::Mat::zeros(static_cast<int>(kf.features.size()), 32, CV_8U);
    if (base > 0) kf.descriptors.copyTo(grown.rowRange(0, base));
    for (int r = 0; r < desc.rows; ++r) {
      const int idx = base + added[r].class_id;
      desc.row(r).copyTo(grown.row(idx));
      kf.features[idx].has_descriptor = true;
    }
    kf.descriptors = grown;
  }

  bool keyframe_needed(TimeNs t_ns, int tracked_map) const {
    if (need_keyframe) return true;
    const double dt = ns_to_s(t_ns - last_kf_t_ns);
    if (dt < p.kf_min_interval_fast_s) return false;
    const Keyframe& last = map.keyframes.count(last_kf_id) ? map.keyframes.at(last_kf_id) : map.keyframes.rbegin()->second;
    const Eigen::Vector3d c_now = -(T_cam_map.linear().transpose() * T_cam_map.translation());
    const double moved_units = (c_now - last.center_map()).norm();
    const double moved_m = moved_units * current_scale();
    const double rot_deg = rad2deg(rotation_angle(T_cam_map.linear() * last.T_cam_map.linear().transpose()));
    if (tracked_map < p.kf_tracked_ratio * last_kf_tracked) return true;
    if (moved_m >= p.kf_min_distance_m) return true;
    if (dt >= p.kf_min_interval_s &&
        (moved_units >= p.kf_min_parallax_rel * last_kf_median_depth || rot_deg >= p.kf_min_rotation_deg))
      return true;
    return false;
  }

  void insert_keyframe(const cv::Mat& grey, TimeNs t_ns) {
    finish_job(true);  // merge a pending job first: the new keyframe builds on it
    need_keyframe = false;
    Keyframe kf;
    kf.id = map.next_kf_id++;
    kf.t_ns = t_ns;
    kf.T_cam_map = T_cam_map;

    // Step 1. Corners of this frame with descriptors.
    std::vector<cv::KeyPoint> corners = detect_corners(grey, p.max_features * 4);
    std::vector<cv::KeyPoint> described = corners;
    cv::Mat corner_desc = describe(grey, described);

    // Step 2. Re-acquire local map points that KLT lost: project, match descriptors nearby.
    std::unordered_set<int> tracked;
    for (const auto& t : tracks)
      if (t.point_id >= 0) tracked.insert(t.point_id);
    std::vector<int> local;
    {
      std::unordered_set<int> seen;
      int count = 0;
      for (auto it = map.keyframes.rbegin(); it != map.keyframes.rend() && count < p.ba_window; ++it, ++count)
        for (const auto& f : it->second.features)
          if (f.point_id >= 0 && !tracked.count(f.point_id) && seen.insert(f.point_id).second) local.push_back(f.point_id);
    }
    std::vector<bool> corner_used(described.size(), false);
    constexpr double kSearchRadiusPx = 10.0;
    constexpr int kMaxHamming = 50;
    for (int pid : local) {
      if (static_cast<int>(tracks.size()) >= p.max_features) break;
      const MapPoint& mp = map.points.at(pid);
      const Keyframe& dkf = map.keyframes.at(mp.descriptor_kf);
      if (!dkf.features[mp.descriptor_feature].has_descriptor) continue;
      const Eigen::Vector3d pc = T_cam_map * mp.p_map;
      if (pc.z() <= 1e-3) continue;
      const Eigen::Vector2d uv = cam.project(pc);
      const cv::Point2f q(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      if (!inside(q, kOrbBorder + 1)) continue;
      int best = -1, best_d = 256;
      for (std::size_t c = 0; c < described.size(); ++c) {
        if (corner_used[c] || cv::norm(described[c].pt - q) > kSearchRadiusPx) continue;
        const int d = static_cast<int>(cv::norm(corner_desc.row(static_cast<int>(c)),
                                                dkf.descriptors.row(mp.descriptor_feature), cv::NORM_HAMMING));
        if (d < best_d) {
          best_d = d;
          best = static_cast<int>(c);
        }
      }
      if (best < 0 || best_d > kMaxHamming) continue;
      corner_used[best] = true;
      Track t;
      t.px = described[best].pt;
      t.xn = undistort(t.px.x, t.px.y);
      if (reprojection_error_px(T_cam_map, mp.p_map, t.xn, f_px) > 3.0 * p.inlier_threshold_px) continue;
      t.point_id = pid;
      tracks.push_back(t);
    }

    // Step 3. Triangulate candidates whose first view is far enough away.
    const double min_par = deg2rad(p.min_triangulation_deg);
    for (auto& t : tracks) {
      if (t.point_id >= 0 || t.first_kf < 0) continue;
      auto fk = map.keyframes.find(t.first_kf);
      if (fk == map.keyframes.end()) continue;
      const KeyframeFeature& f0 = fk->second.features[t.first_feature];
      const auto X = triangulate(fk->second.T_cam_map, f0.xn, T_cam_map, t.xn);
      if (!X) continue;
      if (parallax_rad(fk->second.T_cam_map, T_cam_map, *X) < min_par) continue;
      if (reprojection_error_px(fk->second.T_cam_map, *X, f0.xn, f_px) > p.inlier_threshold_px) continue;
      if (reprojection_error_px(T_cam_map, *X, t.xn, f_px) > p.inlier_threshold_px) continue;
      MapPoint mp;
      mp.id = map.next_point_id++;
      mp.p_map = *X;
      mp.observations.push_back({fk->first, t.first_feature});
      mp.descriptor_kf = fk->first;
      mp.descriptor_feature = t.first_feature;
      mp.created_kf = kf.id;
      fk->second.features[t.first_feature].point_id = mp.id;
      t.point_id = mp.id;
      map.points.emplace(mp.id, std::move(mp));
    }

    // Step 4. This keyframe's features: every track (observations of map points, candidates).
    std::vector<cv::KeyPoint> kps;
    for (auto& t : tracks) {
      KeyframeFeature f;
      f.px = {t.px.x, t.px.y};
      f.xn = t.xn;
      f.point_id = t.point_id;
      const int idx = static_cast<int>(kf.features.size());
      kf.features.push_back(f);
      kps.emplace_back(t.px, 31.0f, 0.0f);
      if (t.point_id >= 0) {
        MapPoint& mp = map.points.at(t.point_id);
        mp.observations.push_back({kf.id, idx});
        mp.descriptor_kf = kf.id;  // the newest view describes it best for what comes next
        mp.descriptor_feature = idx;
      } else if (t.first_kf < 0) {
        t.first_kf = kf.id;
        t.first_feature = idx;
      }
    }
    attach_descriptors(grey, kf, kps);

    // Step 5. New features where the image is empty.
    std::vector<cv::KeyPoint> free_corners;
    for (std::size_t c = 0; c < described.size(); ++c)
      if (!corner_used[c]) free_corners.push_back(described[c]);
    const int kf_id = kf.id;
    map.keyframes.emplace(kf.id, std::move(kf));
    add_new_features(grey, map.keyframes.at(kf_id), free_corners);
    ++stats.keyframes_created;
    note_keyframe(kf_id, t_ns);
    schedule_job();
  }

  // ------------------------------------------------------------------ relocalisation
  /// A frame located in the map by descriptor matching against keyframes and PnP.
  struct Located {
    PoseRefineResult pose;
    int kf_id = -1;                    ///< the keyframe whose matches gave the pose
    std::vector<int> point_ids, kps;   ///< inlier map points and their keypoints
  };

  /// Locates a frame (its upright ORB keypoints and descriptors) against the keyframes nearest to
  /// c_hint (map units; the newest ones without a hint), at most reloc_max_keyframes of them.
  std::optional<Located> locate(const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc,
                                const std::optional<Eigen::Vector3d>& c_hint) const {
    if (desc.rows < p.reloc_min_inliers) return std::nullopt;
    std::vector<std::pair<double, int>> order;
    for (const auto& [id, kf] : map.keyframes)
      order.emplace_back(c_hint ? (kf.center_map() - *c_hint).norm() : -static_cast<double>(id), id);
    std::sort(order.begin(), order.end());
    cv::BFMatcher matcher(cv::NORM_HAMMING);
    std::optional<Located> best;
    for (std::size_t k = 0; k < order.size() && static_cast<int>(k) < p.reloc_max_keyframes; ++k) {
      const Keyframe& kf = map.keyframes.at(order[k].second);
      std::vector<int> rows;
      for (std::size_t i = 0; i < kf.features.size(); ++i)
        if (kf.features[i].point_id >= 0 && kf.features[i].has_descriptor) rows.push_back(static_cast<int>(i));
      if (static_cast<int>(rows.size()) < p.reloc_min_inliers) continue;
      cv::Mat kd(static_cast<int>(rows.size()), 32, CV_8U);
      for (std::size_t r = 0; r < rows.size(); ++r) kf.descriptors.row(rows[r]).copyTo(kd.row(static_cast<int>(r)));
      std::vector<std::vector<cv::DMatch>> knn;
      matcher.knnMatch(kd, desc, knn, 2);
      std::vector<Eigen::Vector3d> P;
      std::vector<Eigen::Vector2d> X;
      std::vector<int> pids, kidx;
      std::vector<bool> used(kps.size(), false);
      for (const auto& m : knn) {
        if (m.empty() || m[0].distance > 64) continue;
        if (m.size() > 1 && m[0].distance > 0.8f * m[1].distance) continue;
        if (used[m[0].trainIdx]) continue;
        used[m[0].trainIdx] = true;
        const int pid = kf.features[rows[m[0].queryIdx]].point_id;
        P.push_back(map.points.at(pid).p_map);
        const cv::Point2f q = kps[m[0].trainIdx].pt;
        X.push_back(undistort(q.x, q.y));
        pids.push_back(pid);
        kidx.push_back(m[0].trainIdx);
      }
      auto r = solve_pnp(P, X, f_px, p.ransac_threshold_px, p.huber_px, p.inlier_threshold_px, std::nullopt,
                         p.reloc_min_inliers);
      if (!r || r->inliers < p.reloc_min_inliers || (best && r->inliers <= best->pose.inliers)) continue;
      Located l;
      l.pose = *r;
      l.kf_id = kf.id;
      for (std::size_t i = 0; i < P.size(); ++i)
        if (r->inlier[i]) {
          l.point_ids.push_back(pids[i]);
          l.kps.push_back(kidx[i]);
        }
      best = std::move(l);
    }
    return best;
  }

  bool relocalise(const cv::Mat& grey, TimeNs t_ns, const std::optional<Eigen::Isometry3d>& prior) {
    std::vector<cv::KeyPoint> kps = detect_corners(grey, p.reloc_orb_features);
    if (static_cast<int>(kps.size()) < p.reloc_min_inliers) return false;
    cv::Mat desc = describe(grey, kps);
    // Candidate keyframes: nearest to the prior (in the map) if there is one, else the newest.
    std::optional<Eigen::Vector3d> c_hint;
    if (prior) {
      const Eigen::Vector3d c_odom = T_odom_cam_of(*prior).translation();
      c_hint = R_odom_map.transpose() * (c_odom - t_odom_map) / current_scale();
    } else if (auto s = odometry.at(t_ns)) {
      const Eigen::Vector3d c_odom = T_odom_cam_of(s->T_odom_body()).translation();
      c_hint = R_odom_map.transpose() * (c_odom - t_odom_map) / current_scale();
    }
    const std::optional<Located> best = locate(kps, desc, c_hint);
    if (!best) return false;
    T_cam_map = best->pose.T_cam_map;
    T_cam_map_prev = T_cam_map;
    have_velocity = false;
    tracks.clear();
    for (std::size_t i = 0; i < best->point_ids.size(); ++i) {
      Track t;
      t.px = kps[best->kps[i]].pt;
      t.xn = undistort(t.px.x, t.px.y);
      t.point_id = best->point_ids[i];
      tracks.push_back(t);
    }
    need_keyframe = true;  // re-acquire the rest of the map and add features next frame
    ++stats.relocalisations;
    return true;
  }

  // ------------------------------------------------------------------ per frame
  SlamOutput track(const VideoFrame& frame, const std::optional<Eigen::Isometry3d>& prior) {
    const auto t0 = Clock::now();
    SlamOutput out;
    out.t_capture_ns = frame.t_capture_ns;
    ++stats.frames;
    if (frame.camera != CameraId::kFront || frame.image.cols != cam.width || frame.image.rows != cam.height ||
        frame.image.depth() != CV_8U) {
      // Not a forward-camera frame of this calibration (e.g. the bottom camera streaming): no
      // tracking; the track is broken and relocalises when forward frames return.
      tracks.clear();
      prev_pyramid.clear();
      if (initialized) {
        quality = TrackingQuality::kLost;
        ++stats.lost_frames;
        break_scale_chain();
      }
      ref.reset();
      disp_anchor.reset();
      out.quality = quality;
      out.map_id = stats.initialisations;
      out.T_odom_body = prior_or_odometry(frame.t_capture_ns, prior);
      out.scale_m_per_unit = current_scale();
      out.scale_rel_std = scale.valid() ? scale.rel_std() : 0.2;
      out.scale_landpad_pairs = scale.valid() ? scale.landpad_inliers() : 0;
      out.scale_floor_pairs = scale.valid() ? scale.floor_inliers() : 0;
      out.tracking_ms = ms_since(t0);
      return out;
    }
    const cv::Mat grey = to_grey(frame.image);
    std::vector<cv::Mat> pyr;
    build_pyramid(grey, pyr);
    const Eigen::Isometry3d T_odom_body_hint = prior_or_odometry(frame.t_capture_ns, prior);
    last_frame_T_odom_body = T_odom_body_hint;
    if (p.anchor_first_view && !first_view && !initialized && stats.initialisations == 0) {
      FirstView fv;
      fv.t_ns = frame.t_capture_ns;
      fv.T_odom_cam = T_odom_cam_of(T_odom_body_hint);
      fv.kps = detect_corners(grey, p.reloc_orb_features);
      fv.desc = describe(grey, fv.kps);
      first_view = std::move(fv);
    }

    if (!initialized) {
      if (!ref) {
        start_reference(grey, frame.t_capture_ns, T_odom_body_hint);
      } else {
        klt(pyr, {});
        try_initialize(grey, frame.t_capture_ns, T_odom_body_hint);
      }
      quality = initialized ? TrackingQuality::kGood : TrackingQuality::kNotInitialized;
      if (initialized) {
        out.T_odom_body = output_pose(false);
        out.position_std_m = 0.05;
      } else {
        out.T_odom_body = T_odom_body_hint;
      }
    } else {
      track_frame(grey, pyr, frame.t_capture_ns, prior, T_odom_body_hint, out);
    }
    prev_pyramid = std::move(pyr);
    prev_grey = grey;
    prev_frame_t_ns = frame.t_capture_ns;
    ++frame_index;
    if (job && frame_index >= job_merge_frame) finish_job(true);
    output_displacement(frame.t_capture_ns, out);

    out.quality = quality;
    out.scale_m_per_unit = current_scale();
    out.scale_rel_std = scale.valid() ? scale.rel_std() : 0.2;
    out.scale_landpad_pairs = scale.valid() ? scale.landpad_inliers() : 0;
    out.scale_floor_pairs = scale.valid() ? scale.floor_inliers() : 0;
    out.metric = initialized && scale.valid() && scale_is_metric();
    stats.keyframes = static_cast<int>(map.keyframes.size());
    stats.map_points = static_cast<int>(map.points.size());
    stats.scale_pairs = scale.pairs();
    stats.scale_pairs_rejected = scale.rejected();
    out.tracking_ms = ms_since(t0);
    return out;
  }

  void track_frame(const cv::Mat& grey, const std::vector<cv::Mat>& pyr, TimeNs t_ns,
                   const std::optional<Eigen::Isometry3d>& prior, const Eigen::Isometry3d& T_odom_body_hint,
                   SlamOutput& out) {
    // Step 1. Motion prediction (constant velocity) and KLT with predicted positions.
    const Eigen::Isometry3d predicted = have_velocity ? (T_cam_map * T_cam_map_prev.inverse()) * T_cam_map : T_cam_map;
    int expected = 0;
    std::vector<cv::Point2f> guess(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      guess[i] = tracks[i].px;
      if (tracks[i].point_id < 0) continue;
      ++expected;
      const Eigen::Vector3d pc = predicted * map.points.at(tracks[i].point_id).p_map;
      if (pc.z() <= 1e-3) continue;
      const Eigen::Vector2d uv = cam.project(pc);
      const cv::Point2f q(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      if (p.klt_predict && inside(q, 0) && cv::norm(q - tracks[i].px) < 40.0) guess[i] = q;
    }
    if (quality != TrackingQuality::kLost) klt(pyr, guess);

    // Step 2. Pose: PnP RANSAC on the map tracks, motion-only refinement.
    bool ok = false;
    int inliers = 0;
    if (quality != TrackingQuality::kLost) {
      std::vector<Eigen::Vector3d> P;
      std::vector<Eigen::Vector2d> X;
      std::vector<int> idx;
      for (std::size_t i = 0; i < tracks.size(); ++i) {
        if (tracks[i].point_id < 0) continue;
        P.push_back(map.points.at(tracks[i].point_id).p_map);
        X.push_back(tracks[i].xn);
        idx.push_back(static_cast<int>(i));
      }
      // The rotation since the previous frame from the navdata attitude (gyro-stabilised, good to
      // a few tenths of a degree between frames).
      std::optional<RotationPrior> rot_prior;
      const auto odo_now = odometry.at(t_ns), odo_prev = odometry.at(prev_frame_t_ns);
      if (p.rotation_prior_std_deg > 0 && odo_now && odo_prev && prev_frame_t_ns > 0) {
        const Eigen::Matrix3d R_bc = mount.T_body_cam.linear();
        const Eigen::Matrix3d R_c1_c0 = (rotation_from_rpy(odo_now->attitude_rad) * R_bc).transpose() *
                                        (rotation_from_rpy(odo_prev->attitude_rad) * R_bc);
        rot_prior = RotationPrior{R_c1_c0 * T_cam_map.linear(), deg2rad(p.rotation_prior_std_deg)};
      }
      // The camera centre predicted by the navdata displacement since the previous frame.
      std::optional<PositionPrior> pos_prior;
      Eigen::Isometry3d guess_pose = T_cam_map;
      if ((p.position_prior_std_m > 0 || p.position_prior_rel > 0) && odo_now && odo_prev && prev_frame_t_ns > 0) {
        const Eigen::Vector3d d_odom = T_odom_cam_of(odo_now->T_odom_body()).translation() -
                                       T_odom_cam_of(odo_prev->T_odom_body()).translation();
        const double s = current_scale();
        const Eigen::Vector3d c_prev = -(T_cam_map.linear().transpose() * T_cam_map.translation());
        pos_prior = PositionPrior{c_prev + R_odom_map.transpose() * d_odom / s,
                                  (p.position_prior_std_m + p.position_prior_rel * d_odom.norm()) / s};
        if (rot_prior) guess_pose.linear() = rot_prior->R_cam_map;
        guess_pose.translation() = -(guess_pose.linear() * pos_prior->c_map);
      }
      auto r = solve_pnp(P, X, f_px, p.ransac_threshold_px, p.huber_px, p.inlier_threshold_px, guess_pose,
                         p.min_inliers, rot_prior, pos_prior);
      if (p.debug_log && r) {
        const Eigen::Vector3d c0 = T_cam_map.inverse().translation(), c1 = r->T_cam_map.inverse().translation();
        std::fprintf(stderr, "dbg pnp n=%zu inl=%d rmse=%.2f moved %.4f units\n", P.size(), r->inliers, r->rmse_px, (c1 - c0).norm());
      }
      if (r && r->inliers >= p.min_inliers) {
        ok = true;
        inliers = r->inliers;
        T_cam_map_prev = T_cam_map;
        T_cam_map = r->T_cam_map;
        have_velocity = true;
        // Outlier map tracks are dropped (their points stay in the map).
        std::vector<bool> drop(tracks.size(), false);
        for (std::size_t k = 0; k < idx.size(); ++k)
          if (!r->inlier[k]) drop[idx[k]] = true;
        std::vector<Track> kept;
        for (std::size_t i = 0; i < tracks.size(); ++i)
          if (!drop[i]) kept.push_back(tracks[i]);
        tracks.swap(kept);
      }
    }
    // Step 3. Quality (tum_ardrone: good / lost at 0.3 / 0.15 of the expected points).
    const double ratio = expected > 0 ? static_cast<double>(inliers) / expected : 0.0;
    if (ok && ratio >= p.good_ratio && inliers >= 2 * p.min_inliers) {
      quality = TrackingQuality::kGood;
    } else if (ok && ratio >= p.weak_ratio) {
      quality = TrackingQuality::kWeak;
    } else {
      quality = TrackingQuality::kLost;
    }
    // Step 4. Lost: relocalise against the keyframes.
    if (quality == TrackingQuality::kLost) {
      tracks.clear();
      break_scale_chain();
      if (relocalise(grey, t_ns, prior)) {
        quality = TrackingQuality::kWeak;
        inliers = static_cast<int>(tracks.size());
        expected = inliers;
      }
    }
    out.tracked_points = expected;
    out.inliers = inliers;
    if (quality == TrackingQuality::kLost) {
      ++stats.lost_frames;
      out.T_odom_body = T_odom_body_hint;
      out.position_std_m = 1.0;
      return;
    }
    if (quality == TrackingQuality::kWeak) ++stats.weak_frames;

    // Step 5. Keyframe.
    int tracked_map = 0;
    for (const auto& t : tracks) tracked_map += t.point_id >= 0 ? 1 : 0;
    const bool new_keyframe = keyframe_needed(t_ns, tracked_map);
    if (new_keyframe) insert_keyframe(grey, t_ns);
    if (first_view && !first_view->done && !first_view->located && (new_keyframe || first_view->tries == 0))
      try_locate_first_view();
    if (!premap_frames.empty() && (new_keyframe || premap_tries == 0)) locate_premap_frames(t_ns);

    // Step 6. Scale: pairs of visual and metric camera displacements over ~window_s.
    if (quality == TrackingQuality::kGood) add_scale_sample(t_ns);
    if (quality == TrackingQuality::kGood)
      last_good_frame = LandpadFrame{kf_relative(T_cam_map, last_kf_id), t_ns, stats.initialisations, Eigen::Vector3d::Zero()};
    else
      last_good_frame.reset();

    if (p.debug_log)
      std::fprintf(stderr, "dbg t=%.3f c=%.5f %.5f %.5f q=%s exp=%d inl=%d tracks=%d kfs=%zu pts=%zu scale=%.4f valid=%d pairs=%d\n",
                   ns_to_s(t_ns), (R_odom_map * T_cam_map.inverse().translation()).x(), (R_odom_map * T_cam_map.inverse().translation()).y(), (R_odom_map * T_cam_map.inverse().translation()).z(), to_string(quality), expected, inliers, static_cast<int>(tracks.size()),
                   map.keyframes.size(), map.points.size(), current_scale(), scale.valid(), scale.pairs());
    // Step 7. Output in odom.
    out.T_odom_body = output_pose(scale_is_metric());
    out.T_map_cam = T_cam_map.inverse();
    const double rel = scale.valid() ? scale.rel_std() : 0.2;
    // The scale's share of the error: through one scale it grows with the distance from the map
    // origin; integrated, the filter (which follows the measurements within about a second) sees
    // the scale error of the last second's displacement.
    double dist = (out.T_odom_body.translation() - t_odom_map).norm();
    if (integrating) {
      recent_output.emplace_back(t_ns, out.T_odom_body.translation());
      while (recent_output.size() > 1 && ns_to_s(t_ns - recent_output.front().first) > 1.0) recent_output.pop_front();
      dist = (recent_output.back().second - recent_output.front().second).norm();
    }
    out.position_std_m = p.position_std_base_m * std::sqrt(100.0 / std::max(10, inliers)) + rel * dist;
    if (quality == TrackingQuality::kWeak) out.position_std_m *= 2.0;
  }

  /// SlamOutput::displacement_*: this frame's body position minus the previous tracked one's,
  /// both through the current map (the previous pose kept relative to its keyframe, which the
  /// bundle adjustment may have moved since) and the current map -> odom similarity.
  void output_displacement(TimeNs t_ns, SlamOutput& out) {
    out.map_id = stats.initialisations;
    const bool tracking = initialized && (quality == TrackingQuality::kGood || quality == TrackingQuality::kWeak);
    if (!tracking) {
      disp_anchor.reset();
      return;
    }
    if (disp_anchor && disp_anchor->map_id == out.map_id && ns_to_s(t_ns - disp_anchor->t_ns) < p.displacement_interval_s)
      return;  // not yet: the next anchor is later
    out.displacement_anchor = true;
    if (disp_anchor && disp_anchor->map_id == out.map_id) {
      const Eigen::Vector3d p_now = odom_body_from_map(T_cam_map).translation();
      const Eigen::Vector3d p_prev = odom_body_from_map(current_map_pose(disp_anchor->pose)).translation();
      out.displacement_from_ns = disp_anchor->t_ns;
      out.displacement_odom_m = p_now - p_prev;
      out.displacement_std_m = p.displacement_std_base_m * std::sqrt(100.0 / std::max(10, out.inliers)) +
                               p.displacement_std_rel * out.displacement_odom_m.norm();
      if (quality == TrackingQuality::kWeak) out.displacement_std_m *= 2.0;
    }
    disp_anchor = DisplacementAnchor{kf_relative(T_cam_map, last_kf_id), t_ns, out.map_id};
  }

  /// A good frame's camera centre joins the queue; its metric side is computed once the sonar
  /// readings around its time have arrived (smoothed_height needs both sides).
  void add_scale_sample(TimeNs t_ns) {
    ScaleSample s;
    s.t_ns = t_ns;
    s.c_visual = R_odom_map * (-(T_cam_map.linear().transpose() * T_cam_map.translation()));
    if (auto kf = map.keyframes.find(last_kf_id); kf != map.keyframes.end()) {
      s.kf_id = last_kf_id;
      s.T_cam_kf = T_cam_map * kf->second.T_cam_map.inverse();
    }
    scale_queue.push_back(s);
    process_scale_queue(false);
  }

  void process_scale_queue(bool flush) {
    const TimeNs hw = s_to_ns(p.scale.sonar_half_window_s);
    while (!scale_queue.empty()) {
      ScaleSample s = scale_queue.front();
      if (!flush && s.t_ns + hw > odometry.last_sonar_ns()) break;
      scale_queue.pop_front();
      const auto odo = odometry.at(s.t_ns);
      if (!odo) continue;
      Eigen::Isometry3d T_odom_body = odo->T_odom_body();
      const auto z = odometry.smoothed_height(s.t_ns, p.scale.sonar_half_window_s);
      if (z) T_odom_body.translation().z() = *z;
      s.c_metric = (T_odom_body * mount.T_body_cam).translation();
      s.jumps = odo->ground_jumps;
      s.sonar_valid = z.has_value();
      if (s.sonar_valid) add_floor_pair(s);
      if (!scale_anchor) {
        scale_anchor = s;
        continue;
      }
      if (ns_to_s(s.t_ns - scale_anchor->t_ns) < p.scale.window_s) continue;
      ScalePair pair;
      pair.t0_ns = scale_anchor->t_ns;
      pair.t1_ns = s.t_ns;
      pair.visual = visual_centre(s) - visual_centre(*scale_anchor);
      pair.metric = s.c_metric - scale_anchor->c_metric;
      pair.vertical_valid = s.jumps == scale_anchor->jumps && s.sonar_valid && scale_anchor->sonar_valid;
      const bool used = scale.add(pair);
      if (p.debug_log)
        std::fprintf(stderr, "dbg pair %.3f-%.3f visual %.4f %.4f %.4f metric %.4f %.4f %.4f vvalid %d used %d -> %.4f\n",
                     ns_to_s(pair.t0_ns), ns_to_s(pair.t1_ns), pair.visual.x(), pair.visual.y(), pair.visual.z(),
                     pair.metric.x(), pair.metric.y(), pair.metric.z(), pair.vertical_valid, used, scale.scale());
      scale_anchor = s;
    }
  }

  /// The camera's height above the floor in map units: the densest level of the map points
  /// below it along gravity (odom's z), looked for within 0.6-1.6 times the height the current
  /// scale expects (the floor: the lowest large horizontal surface; a box's top holds few points),
  /// among the points that at least floor_min_observations keyframes saw (a young point's depth
  /// is poor), one of them among the newest floor_recent_keyframes (the floor in view); the mean
  /// over the points within floor_band_rel of it, re-centred three times. nullopt without
  /// floor_min_points there.
  std::optional<double> floor_depth_map(const Eigen::Vector3d& c_odom_axes_map,
                                        double expected_map) const {
    const Eigen::Vector3d up_map = R_odom_map.transpose() * Eigen::Vector3d::UnitZ();
    const double lo = 0.6 * expected_map, hi = 1.6 * expected_map,
                 band = p.scale.floor_band_rel * expected_map;
    const std::size_t min_obs = static_cast<std::size_t>(p.scale.floor_min_observations);
    int min_kf = -1;  // the oldest of the newest floor_recent_keyframes
    int k = 0;
    for (auto it = map.keyframes.rbegin();
         it != map.keyframes.rend() && k < p.scale.floor_recent_keyframes; ++it, ++k)
      min_kf = it->first;
    thread_local std::vector<double> depths;
    depths.clear();
    for (const auto& [id, mp] : map.points) {
      if (mp.observations.size() < min_obs ||
          std::none_of(mp.observations.begin(), mp.observations.end(),
                       [&](const PointObservation& o) { return o.kf_id >= min_kf; }))
        continue;
      const double d = c_odom_axes_map.z() - up_map.dot(mp.p_map);
      if (d >= lo && d <= hi) depths.push_back(d);
    }
    if (static_cast<int>(depths.size()) < p.scale.floor_min_points) return std::nullopt;
    std::sort(depths.begin(), depths.end());
    // The window of 2 band holding the most points (two pointers over the sorted depths).
    std::size_t best_i = 0, best_n = 0;
    for (std::size_t i = 0, j = 0; i < depths.size(); ++i) {
      while (j < depths.size() && depths[j] <= depths[i] + 2.0 * band) ++j;
      if (j - i > best_n) best_n = j - i, best_i = i;
    }
    double level = depths[best_i] + band;
    std::size_t n = 0;
    for (int it = 0; it < 3; ++it) {
      double sum = 0.0;
      n = 0;
      for (const double d : depths)
        if (std::abs(d - level) <= band) sum += d, ++n;
      if (n == 0) return std::nullopt;
      level = sum / static_cast<double>(n);
    }
    if (static_cast<int>(n) < p.scale.floor_min_points) return std::nullopt;
    return level;
  }
  /// A floor pair (ScaleParams::floor_interval_s) for a sample whose sonar height is valid.
  void add_floor_pair(const ScaleSample& s) {
    if (p.scale.floor_interval_s <= 0 || p.scale.floor_weight <= 0) return;
    if (last_floor_pair_ns >= 0 && ns_to_s(s.t_ns - last_floor_pair_ns) < p.scale.floor_interval_s)
      return;
    const double h_m = s.c_metric.z();  // the camera's height above the floor (odom: floor at 0)
    if (!(h_m >= p.scale.floor_min_height_m)) return;
    const Eigen::Vector3d c = visual_centre(s);
    const auto d = floor_depth_map(c, h_m / current_scale());
    if (!d) return;
    ScalePair pair;
    pair.t0_ns = pair.t1_ns = s.t_ns;
    pair.visual = Eigen::Vector3d(0.0, 0.0, *d);
    pair.metric = Eigen::Vector3d(0.0, 0.0, h_m);
    pair.weight = p.scale.floor_weight;
    pair.from_floor = true;
    const bool used = scale.add(pair);
    last_floor_pair_ns = s.t_ns;
    if (used) ++stats.floor_pairs;
    if (p.debug_log)
      std::fprintf(stderr,
                   "dbg floor pair %.3f: %.4f map units below, %.4f m -> %.4f (scale %.4f)\n",
                   ns_to_s(s.t_ns), *d, h_m, h_m / *d, scale.scale());
  }

  /// A sample's camera centre (odom axes, map units) in the map as it is now.
  Eigen::Vector3d visual_centre(const ScaleSample& s) const {
    auto kf = map.keyframes.find(s.kf_id);
    if (kf == map.keyframes.end()) return s.c_visual;
    const Eigen::Isometry3d T = s.T_cam_kf * kf->second.T_cam_map;
    return R_odom_map * (-(T.linear().transpose() * T.translation()));
  }

  /// Tracking broke: the samples so far still pair among themselves, not across the gap.
  void break_scale_chain() {
    process_scale_queue(true);
    scale_anchor.reset();
  }

  static constexpr double kLandpadMaxSpanS = 3.0;  ///< a landpad pair spans at most this, seconds
  /// The landpad scale pair of two frames: the visual side the map's displacement of the camera
  /// centre, the metric side p0 - R_c0c1 p1, both in the first camera's axes; both poses through
  /// the map as it is now (the bundle adjustment may have moved them since).
  ScalePair landpad_pair(const KfRelativePose& pose0, const Eigen::Vector3d& p_pad0, TimeNs t0_ns,
                         const KfRelativePose& pose1, const Eigen::Vector3d& p_pad1, TimeNs t1_ns) const {
    const Eigen::Isometry3d T0 = current_map_pose(pose0), T1 = current_map_pose(pose1);
    const Eigen::Matrix3d R_c0c1 = T0.linear() * T1.linear().transpose();
    ScalePair pair;
    pair.t0_ns = t0_ns;
    pair.t1_ns = t1_ns;
    pair.visual = T0.linear() * (centre_of(T1) - centre_of(T0));  // map units
    pair.metric = p_pad0 - R_c0c1 * p_pad1;                       // metres
    pair.from_landpad = true;
    return pair;
  }
  void add_landpad_observation(TimeNs t_ns, const Eigen::Vector3d& p_pad_in_cam) {
    ++stats.landpad_observations;
    if (!initialized && p.premap_landpad_frames > 0 && t_ns == prev_frame_t_ns && !prev_grey.empty() &&
        p_pad_in_cam.allFinite() && p_pad_in_cam.z() > 0.0 &&
        (premap_frames.empty() || ns_to_s(t_ns - premap_frames.back().t_ns) >= p.premap_landpad_interval_s)) {
      PremapLandpadFrame f;
      f.t_ns = t_ns;
      f.p_pad_in_cam = p_pad_in_cam;
      f.T_odom_cam = T_odom_cam_of(last_frame_T_odom_body);
      f.kps = detect_corners(prev_grey, p.reloc_orb_features);
      f.desc = describe(prev_grey, f.kps);
      premap_frames.push_back(std::move(f));
      while (static_cast<int>(premap_frames.size()) > p.premap_landpad_frames) premap_frames.pop_front();
      return;
    }
    if (!initialized || !last_good_frame || last_good_frame->t_ns != t_ns || !p_pad_in_cam.allFinite() ||
        p_pad_in_cam.z() <= 0.0)
      return;
    LandpadFrame now = *last_good_frame;
    now.p_pad_in_cam = p_pad_in_cam;
    if (!landpad_anchor || landpad_anchor->map_id != now.map_id ||
        ns_to_s(t_ns - landpad_anchor->t_ns) > kLandpadMaxSpanS) {
      landpad_anchor = now;
      return;
    }
    if (ns_to_s(t_ns - landpad_anchor->t_ns) < p.scale.landpad_window_s) return;
    const ScalePair pair = landpad_pair(landpad_anchor->pose, landpad_anchor->p_pad_in_cam, landpad_anchor->t_ns,
                                        now.pose, p_pad_in_cam, t_ns);
    if (!scale.add(pair)) {
      // Too little motion for a pair: keep the anchor so that the next one spans more of it (a
      // hover), up to kLandpadMaxSpanS (then the map's drift between the two would show).
      return;
    }
    ++stats.landpad_pairs;
    if (p.debug_log)
      std::fprintf(stderr, "dbg landpad pair: visual %.4f %.4f %.4f metric %.4f %.4f %.4f -> scale %.4f (%d landpad inliers)\n",
                   pair.visual.x(), pair.visual.y(), pair.visual.z(), pair.metric.x(), pair.metric.y(), pair.metric.z(),
                   scale.scale(), scale.landpad_inliers());
    landpad_anchor = now;
  }

  /// The pre-map landpad frames located in the map (at the first tracked frame, then at new
  /// keyframes, up to anchor_max_tries tries); once all are located (or at the last try), landpad
  /// pairs between consecutive located ones in time order, as add_landpad_observation makes them
  /// (a gap over kLandpadMaxSpanS restarts the chain), and the newest becomes the landpad anchor
  /// so that the map's own sightings, if any, continue the chain (those pairs weigh as tracked
  /// ones). The frames are then dropped.
  void locate_premap_frames(TimeNs t_ns) {
    ++premap_tries;
    bool any_new = false;
    for (auto& f : premap_frames) {
      if (f.located) continue;
      const Eigen::Vector3d c_hint = R_odom_map.transpose() * (f.T_odom_cam.translation() - t_odom_map) / current_scale();
      if (auto l = locate(f.kps, f.desc, c_hint)) {
        f.located = kf_relative(l->pose.T_cam_map, l->kf_id);
        any_new = true;
      }
    }
    if (p.debug_log) {
      int located = 0;
      for (const auto& f : premap_frames) located += f.located ? 1 : 0;
      std::fprintf(stderr, "dbg premap landpad frames: try %d, %d of %zu located\n", premap_tries, located,
                   premap_frames.size());
    }
    const bool last_try = premap_tries >= p.anchor_max_tries;
    if (!any_new && !last_try) return;
    std::vector<const PremapLandpadFrame*> located;
    for (const auto& f : premap_frames)
      if (f.located) located.push_back(&f);
    const bool all_located = located.size() == premap_frames.size();
    if (!(all_located || last_try)) return;  // wait for the rest (pairs are made once, in order)
    const PremapLandpadFrame* anchor = nullptr;
    for (const PremapLandpadFrame* f : located) {
      if (anchor && ns_to_s(f->t_ns - anchor->t_ns) < p.scale.landpad_window_s) continue;
      if (anchor && ns_to_s(f->t_ns - anchor->t_ns) <= kLandpadMaxSpanS) {
        ScalePair pair = landpad_pair(*anchor->located, anchor->p_pad_in_cam, anchor->t_ns, *f->located,
                                      f->p_pad_in_cam, f->t_ns);
        pair.weight = p.premap_landpad_weight;
        if (pair.metric.norm() < p.premap_landpad_min_move_m) continue;  // too short: keep the anchor
        if (scale.add(pair)) {
          ++stats.landpad_pairs;
          ++stats.premap_landpad_pairs;
          if (p.debug_log)
            std::fprintf(stderr, "dbg premap landpad pair %.3f-%.3f: visual %.4f %.4f %.4f metric %.4f %.4f %.4f -> scale %.4f\n",
                         ns_to_s(pair.t0_ns), ns_to_s(pair.t1_ns), pair.visual.x(), pair.visual.y(), pair.visual.z(),
                         pair.metric.x(), pair.metric.y(), pair.metric.z(), scale.scale());
        } else {
          continue;  // too little motion: keep the anchor
        }
      }
      anchor = f;
    }
    if (anchor && (!landpad_anchor || landpad_anchor->t_ns < anchor->t_ns) &&
        ns_to_s(t_ns - anchor->t_ns) <= kLandpadMaxSpanS)
      landpad_anchor = LandpadFrame{*anchor->located, anchor->t_ns, stats.initialisations, anchor->p_pad_in_cam};
    premap_frames.clear();
  }

  void reset() {
    premap_frames.clear();
    premap_tries = 0;
    last_good_frame.reset();
    landpad_anchor.reset();
    finish_job(false);
    map.clear();
    tracks.clear();
    ref.reset();
    initialized = false;
    quality = TrackingQuality::kNotInitialized;
    scale.clear();
    scale_anchor.reset();
    scale_queue.clear();
    prev_pyramid.clear();
    have_velocity = false;
    need_keyframe = false;
    out_anchor.reset();
    integrating = false;
    recent_output.clear();
    disp_anchor.reset();
  }

  // ------------------------------------------------------------------ output
  /// The first view located in the map (ORB matches and PnP against the keyframes nearest to
  /// where the odom pose puts it).
  void try_locate_first_view() {
    FirstView& fv = *first_view;
    ++fv.tries;
    const Eigen::Vector3d c_hint = R_odom_map.transpose() * (fv.T_odom_cam.translation() - t_odom_map) / current_scale();
    if (auto l = locate(fv.kps, fv.desc, c_hint)) fv.located = kf_relative(l->pose.T_cam_map, l->kf_id);
    if (p.debug_log)
      std::fprintf(stderr, "dbg first view: try %d %s\n", fv.tries, fv.located ? "located" : "not located");
    if (!fv.located && fv.tries >= p.anchor_max_tries) fv.done = true;
  }

  /// Re-anchors map -> odom on the located first view: its camera pose in odom is known
  /// (T_odom_cam0), its pose in the map too (T_cam0_map), so
  ///   R_odom_map = R_odom_cam0 R_cam0_map,  t_odom_map = c_odom_cam0 - R_odom_map s c_map_cam0.
  /// t_odom_map that puts the located first view at its known odom centre, through R_odom_map
  /// and the current scale.
  Eigen::Vector3d first_view_translation(const Eigen::Matrix3d& R_odom_map_new) const {
    const FirstView& fv = *first_view;
    return fv.T_odom_cam.translation() -
           R_odom_map_new * (current_scale() * centre_of(current_map_pose(*fv.located)));
  }
  void apply_first_view() {
    FirstView& fv = *first_view;
    fv.done = true;
    const Eigen::Isometry3d T_cam0_map = current_map_pose(*fv.located);
    const Eigen::Matrix3d R_new = fv.T_odom_cam.linear() * T_cam0_map.linear();
    const Eigen::Vector3d t_new = first_view_translation(R_new);
    const Eigen::Vector3d c_now = centre_of(T_cam_map);
    const Eigen::Vector3d old_c = R_odom_map * (current_scale() * c_now) + t_odom_map;
    const Eigen::Vector3d new_c = R_new * (current_scale() * c_now) + t_new;
    const double shift = (new_c - old_c).norm();
    const double rot_deg = rad2deg(rotation_angle(R_new * R_odom_map.transpose()));
    if (p.debug_log)
      std::fprintf(stderr, "dbg first view: re-anchor shift %.4f m rotation %.2f deg %s\n", shift, rot_deg,
                   shift <= p.anchor_max_shift_m && rot_deg <= p.anchor_max_rotation_deg ? "applied" : "rejected");
    if (shift > p.anchor_max_shift_m || rot_deg > p.anchor_max_rotation_deg) return;
    R_odom_map = R_new;
    t_odom_map = t_new;
    fv.applied = true;
    stats.first_view_anchored = true;
    stats.anchor_shift_m = shift;
  }

  /// The body pose in odom for the current map pose: through the map -> odom similarity until
  /// the scale is metric, then (integrate_output) the previous output moved by the camera's
  /// displacement in the map since, times the current scale.
  Eigen::Isometry3d output_pose(bool metric_now) {
    if (first_view && first_view->located && !first_view->done && !integrating) apply_first_view();
    // Once anchored, the map -> odom similarity pivots on the first view, not on the map's
    // origin: a new scale estimate keeps the first view at its known pose (see apply_first_view).
    if (first_view && first_view->applied && !integrating)
      t_odom_map = first_view_translation(R_odom_map);
    const Eigen::Isometry3d T_odom_body = odom_body_from_map(T_cam_map);
    if (!p.integrate_output) return T_odom_body;
    Eigen::Isometry3d T_odom_cam = T_odom_body * mount.T_body_cam;
    if (integrating && out_anchor) {
      const Eigen::Vector3d d_map = centre_of(T_cam_map) - centre_of(current_map_pose(out_anchor->pose));
      T_odom_cam.translation() = out_anchor->c_odom_m + R_odom_map * (current_scale() * d_map);
    }
    if (metric_now) integrating = true;
    out_anchor = OutputAnchor{kf_relative(T_cam_map, last_kf_id), T_odom_cam.translation()};
    return T_odom_cam * mount.T_body_cam.inverse();
  }
};

MonocularSlam::MonocularSlam(const CameraInfo& front, const CameraMount& front_mount, SlamParams params)
    : impl_(std::make_unique<Impl>(front, front_mount, params)) {}
MonocularSlam::~MonocularSlam() = default;

void MonocularSlam::add_navdata(const NavdataMessage& m) { impl_->odometry.add(m); }
void MonocularSlam::add_landpad_observation(TimeNs t_capture_ns, const Eigen::Vector3d& p_pad_in_cam_m) {
  impl_->add_landpad_observation(t_capture_ns, p_pad_in_cam_m);
}

SlamOutput MonocularSlam::track(const VideoFrame& frame, const std::optional<Eigen::Isometry3d>& prior_T_odom_body) {
  return impl_->track(frame, prior_T_odom_body);
}

const SlamStats& MonocularSlam::stats() const { return impl_->stats; }
const SlamParams& MonocularSlam::params() const { return impl_->p; }
void MonocularSlam::reset() { impl_->reset(); }

}  // namespace alight::slam
