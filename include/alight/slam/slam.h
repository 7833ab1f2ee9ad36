#pragma once
// Monocular keyframe SLAM on the AR.Drone 2.0's forward camera, with the map's metric scale
// estimated from navdata (the paper's section 4.3; PTAM-style as in tum_ardrone).
//
// Frames and units:
//  - map: the SLAM's own frame, the camera frame (OpenCV: x right, y down, z forward) of the
//    first keyframe, in map units (the scale is unknown to vision alone);
//  - odom: the estimator's frame (estimation/ekf.h): z up, origin where the filter started,
//    metres. map -> odom is a similarity: rotation and translation fixed at map initialisation
//    from the prior of the first keyframe, scale (metres per map unit) estimated continuously by
//    the maximum-likelihood closed form (scale_estimator.h);
//  - body: FLU (core/rotation.h); the camera sits on it by the CameraMount.
// Time: every t_*_ns is the ground station's clock, injected (core/time.h); the library reads
// the wall clock only to measure its own processing time (statistics, never decisions).
//
// Per frame (track()): 1. KLT of the tracked features from the previous frame, 2. undistortion,
// 3. pose by PnP RANSAC on the map points, 4. motion-only refinement (Gauss-Newton, Huber),
// 5. quality from the inlier ratio (PTAM's 0.3 / 0.15 of expected), 6. keyframe decision,
// 7. merge of a finished mapping job. Mapping (triangulation at keyframe insertion, local bundle
// adjustment with Ceres and a robust loss, culling of points and redundant keyframes) runs on a
// worker thread whose result is merged exactly `mapping_lag_frames` frames later (waiting if
// needed), so a run is deterministic whatever the machine's load; with synchronous_mapping the
// same job runs on the caller's thread and is merged at the same frame (identical results).
//
// Thread safety: one MonocularSlam is used from one thread (its worker is internal).

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>

#include "alight/camera/camera_model.h"
#include "alight/camera/mount.h"
#include "alight/core/time.h"
#include "alight/drone/messages.h"
#include "alight/slam/scale_estimator.h"

namespace alight::slam {

/// PTAM-style tracking quality.
enum class TrackingQuality { kNotInitialized, kGood, kWeak, kLost };
const char* to_string(TrackingQuality q);

struct SlamParams {
  // Features and KLT.
  int max_features = 300;            ///< tracked features kept per frame
  int fast_threshold = 15;           ///< FAST corner threshold, grey levels
  int grid_cols = 8, grid_rows = 5;  ///< new features are spread over this grid
  int min_feature_distance_px = 12;  ///< no new feature closer than this to a tracked one
  int klt_window_px = 15;            ///< KLT window side, pixels
  int klt_levels = 3;                ///< KLT pyramid levels above the base
  double klt_max_error = 30.0;       ///< KLT per-feature error limit (mean abs grey difference)
  int border_px = 8;                 ///< features closer to the image border are dropped
  bool klt_predict = false;          ///< start KLT of map points at their predicted projection

  // Pose.
  double ransac_threshold_px = 2.0;  ///< PnP RANSAC inlier threshold (undistorted pixels)
  double huber_px = 1.5;             ///< motion-only refinement Huber threshold (pixels)
  double inlier_threshold_px = 2.5;  ///< inlier after refinement (pixels)
  /// Prior on the frame-to-frame rotation from the navdata attitude (std, degrees; 0: off).
  double rotation_prior_std_deg = 0.3;
  /// Prior on the frame-to-frame camera displacement from the navdata dead reckoning: std
  /// position_prior_std_m + position_prior_rel * |displacement| (metres, through the current
  /// scale; 0 and 0: off). With the map's points on walls 2-4 m away, lateral translation and
  /// yaw (forward translation and depth) are nearly ambiguous and the pose jumped by 5-10 cm in
  /// one frame with every point an inlier.
  double position_prior_std_m = 0.01;
  double position_prior_rel = 0.3;
  int min_inliers = 20;              ///< fewer PnP inliers: the frame is lost
  double good_ratio = 0.3;           ///< inliers / expected >= this: good (tum_ardrone)
  double weak_ratio = 0.15;          ///< >= this: weak, else lost (tum_ardrone)
  int lost_frames_to_relocalise = 1; ///< consecutive lost frames before relocalisation starts

  // Initialisation (two views).
  double init_min_baseline_m = 0.25;   ///< navdata motion between the two views, metres
  double init_min_parallax_px = 20.0;  ///< median feature displacement between them, pixels
  int init_min_points = 60;            ///< triangulated points needed
  double init_max_wait_s = 2.5;        ///< a reference view older than this is replaced
  /// The essential matrix's pose is refined under the navdata's rotation between the two views
  /// as a prior of this std (deg; 0: off), and its direction of motion must lie within
  /// init_max_hint_angle_deg of the navdata's (else the next frames try again). Flying forward
  /// toward walls a few metres away, a small rotation and a sideways translation look alike: the
  /// essential matrix alone put the paper set-up's seed 1 rotation 2 deg and its direction of
  /// motion 25 deg off, and that map's trajectory error was 37 cm. alight slam on paper 1-3 and
  /// wide 1001-1008, 1011 (ATE mean / flights within 3 cm / local scale error mean): 7.4 cm / 4 of
  /// 12 / 3.9 % without either; the prior alone (0.4 deg) 7.1 cm / 6 / 3.0 %; the 12 deg limit
  /// alone 4.6 cm / 5 / 3.5 %; both 3.9 cm / 7 / 2.6 %.
  double init_rotation_prior_std_deg = 0.4;
  double init_max_hint_angle_deg = 12.0;
  /// The navdata's rotation between the two views is from the attitude averaged over +- this
  /// (seconds; 0: the samples interpolated at the capture times): on the take-off and approach
  /// of MonocularSlam.DisplacementsFollowTheTrueMotion the displacements' rms error fell from 5.0
  /// to 2.9 mm with it (4 of the 12 recordings above changed by up to 0.7 cm: 4.0 cm mean ATE).
  double init_attitude_half_window_s = 0.04;

  // Keyframes (PTAM: at least 0.4 m or 0.5 s apart; tum_ardrone adds one when tracking thins).
  double kf_min_interval_s = 0.5;        ///< a keyframe at most every this many seconds ...
  double kf_min_distance_m = 0.4;        ///< ... or when the camera moved this far (metres)
  double kf_min_parallax_rel = 0.04;     ///< and moved at least this fraction of the median depth
  double kf_min_rotation_deg = 6.0;      ///< (or rotated this much)
  double kf_tracked_ratio = 0.6;         ///< or map points tracked dropped below this of the last
  double kf_min_interval_fast_s = 0.1;   ///< never two keyframes closer than this
  double min_triangulation_deg = 1.0;    ///< parallax angle needed to create a map point

  // Mapping.
  int ba_window = 6;                  ///< local bundle adjustment over the last N keyframes
  int ba_iterations = 8;              ///< Ceres iterations per local BA
  int global_ba_max_keyframes = 0;    ///< maps with at most this many keyframes are adjusted whole
  double ba_huber_px = 1.5;           ///< robust loss scale (Huber), pixels
  int ba_min_fixed_poses = 2;         ///< gauge: at least this many fixed poses (2 also fixes the scale)
  double cull_error_px = 4.0;         ///< observations worse than this after BA are removed
  double kf_redundant_ratio = 0.9;    ///< keyframe culled if this share of its points ...
  int kf_redundant_observers = 3;     ///< ... is seen by at least this many other keyframes
  int max_keyframes = 60;             ///< oldest keyframes beyond this are dropped
  int mapping_lag_frames = 3;         ///< a mapping job is merged this many frames later
  bool synchronous_mapping = false;   ///< run mapping jobs on the caller's thread
  bool adjust_pose_on_merge = true;   ///< a merge moves the tracked pose with the newest keyframe

  // Relocalisation.
  int reloc_orb_features = 600;       ///< ORB features detected in a lost frame
  int reloc_min_inliers = 25;         ///< PnP inliers needed to accept a relocalisation
  int reloc_max_keyframes = 4;        ///< keyframes tried per lost frame (best candidates)

  // Metric scale.
  ScaleParams scale;
  double metric_rel_std = 0.05;       ///< `metric` once the scale's relative std is below this
  double position_std_base_m = 0.01;  ///< position std of a good frame with ~100 inliers
  /// Std of the frame-to-frame body displacement (SlamOutput::displacement_odom_m) of a good
  /// frame with ~100 inliers, metres per axis; plus displacement_std_rel * |displacement|.
  double displacement_std_base_m = 0.003;
  double displacement_std_rel = 0.02;
  /// A displacement spans at least this long (seconds): the pose jitter of single frames is
  /// nearly independent, so one displacement over 0.3 s is as precise as one over a frame and
  /// tells the estimator ten times more about the velocity.
  double displacement_interval_s = 0.3;

  // Output.
  /// Once the scale is metric, the output position integrates the map's frame-to-frame camera
  /// displacements with the current scale (odometry-style) instead of mapping the whole map
  /// through one scale: a monocular map's scale drifts as it grows, and a new scale estimate
  /// would otherwise move every output by (change of scale) x (distance from the map origin).
  /// Off by default: measured, it did not help (eval land --envelope wide --runs 10 --seed 1001:
  /// approach error 7.07 cm with it, 6.65 cm without; alight slam ATE on wide seeds 1001-1005 and
  /// paper seeds 1-3 equal or up to 1.2 cm worse).
  bool integrate_output = false;
  /// The first forward frame's pose in odom is the best known one (the start: before the hover
  /// drift of the navdata integration): after initialisation it is located in the map (ORB
  /// matching and PnP against the keyframes, up to anchor_max_tries new keyframes) and, before
  /// the scale is metric, the map -> odom rotation and translation are re-anchored on it.
  /// Off by default: in the mission the estimator's pad landmark was fixed with its (drifted)
  /// poses, and re-anchoring moves the drone's estimate away from it by the whole drift before
  /// the map. `alight slam` turns it on: there the start is known and the trajectory is compared
  /// with the truth. Once anchored, every later scale estimate rescales the map about the first
  /// view (which keeps its known pose), not about the map's origin: the scale at the anchoring is
  /// often the initialisation's navdata guess, and wide 1011, whose map starts 1.3 m from where
  /// the flight started, then sat 7.9 cm off its truth (ATE) instead of 5.2 cm.
  bool anchor_first_view = false;
  int anchor_max_tries = 12;
  double anchor_max_shift_m = 0.5;      ///< larger re-anchoring moves are taken as a wrong match
  double anchor_max_rotation_deg = 8.0; ///< likewise
  /// Landpad sightings before the map exists: up to this many (at least premap_landpad_interval_s
  /// apart, the newest kept) are stored with their ORB features and, once the map is initialised,
  /// located in it (as the first view is, at new keyframes, up to anchor_max_tries tries) to make
  /// landpad scale pairs among them (add_landpad_observation). The map often starts only when the
  /// approach begins, about when the pad leaves the forward view; without them such a map's scale
  /// rests on the flow, with its per-flight scale error. 0: off.
  int premap_landpad_frames = 6;
  double premap_landpad_interval_s = 0.3;
  /// Their pairs weigh this much relative to the tracked landpad pairs (a located pose is good to
  /// a few mm, not to a tracked pose's ~1 mm: over 0.3 s of slow flight 5-10 % of the pair), and
  /// span at least premap_landpad_min_move_m of metric motion. alight slam on wide 1001 / 1011
  /// and paper 1 (ATE cm, local scale error %): without them 2.0 / 18.8 / 2.8 cm, 0.5 / 9.5 / 3.1 %;
  /// weight 1: 2.3 / 3.9 / 1.3 cm; weight 0.25: 1.8 / 4.3 / 2.2 cm, 1.6 / 2.6 / 2.5 %; with 0.15 m
  /// of motion at least: 1.9 / 14.7 / 2.8 cm (too few pairs).
  double premap_landpad_weight = 0.25;
  double premap_landpad_min_move_m = 0.0;

  bool debug_log = false;             ///< one line per frame and per mapping merge on stderr

  /// Error message, empty if valid.
  std::string validate() const;
};

struct SlamOutput {
  TimeNs t_capture_ns = 0;
  TrackingQuality quality = TrackingQuality::kNotInitialized;
  bool metric = false;            ///< the map scale is known well enough (see scale_rel_std)
  double scale_m_per_unit = 1.0;  ///< metres per map unit (ML estimate)
  double scale_rel_std = 1.0;
  /// Landpad pairs among the scale estimator's inliers (add_landpad_observation): the scale is
  /// then measured against the pad's metric size, not only against the navdata.
  int scale_landpad_pairs = 0;
  int scale_floor_pairs = 0;  ///< of the scale estimate's inlier pairs, floor pairs
  /// Body pose in the odom frame, metres. While lost or not initialised: the prior (or the
  /// navdata dead reckoning), with a large position_std_m; do not fuse it then.
  Eigen::Isometry3d T_odom_body = Eigen::Isometry3d::Identity();
  double position_std_m = 1.0;  ///< for the EKF's visual position measurement
  /// The camera in the map (map units), valid while tracking (evaluation and debugging).
  Eigen::Isometry3d T_map_cam = Eigen::Isometry3d::Identity();
  /// The body's displacement since the previous tracked output in the same map, odom axes,
  /// metres through the current scale: p(t_capture) - p(displacement_from_ns), both poses taken
  /// in the map as it is now (after this frame's bundle-adjustment merge), so neither the
  /// map -> odom anchor nor a change of scale between the two outputs moves it. This is what the
  /// estimator fuses (a drifting, rescaled map frame never pulls its absolute position).
  /// Only frames with displacement_anchor set carry one (about every displacement_interval_s);
  /// each is where the next displacement starts. displacement_from_ns < 0 on an anchor: a new
  /// chain starts here (first tracked frame of a map, after a loss).
  bool displacement_anchor = false;
  TimeNs displacement_from_ns = -1;
  Eigen::Vector3d displacement_odom_m = Eigen::Vector3d::Zero();
  double displacement_std_m = 1.0;  ///< per axis
  int map_id = 0;                   ///< increments with every map initialisation (0: none yet)
  double tracking_ms = 0.0;     ///< wall-clock processing time of this frame (statistics only)
  int tracked_points = 0;       ///< map points followed into this frame (expected)
  int inliers = 0;              ///< of which consistent with the pose
};

struct SlamStats {
  int frames = 0, keyframes = 0, map_points = 0;  ///< frames seen; current map size
  int keyframes_created = 0, keyframes_culled = 0, points_culled = 0;
  int lost_frames = 0, weak_frames = 0, relocalisations = 0, initialisations = 0;
  int ba_runs = 0;
  double mapping_ms_total = 0.0;  ///< wall-clock time spent in mapping jobs
  double mapping_ms_max = 0.0;
  double mapping_wait_ms_total = 0.0;  ///< time the tracker waited for a late mapping job
  int scale_pairs = 0, scale_pairs_rejected = 0;
  int landpad_observations = 0, landpad_pairs = 0;  ///< add_landpad_observation calls; pairs made
  int floor_pairs = 0;           ///< floor pairs made (ScaleParams::floor_interval_s)
  int premap_landpad_pairs = 0;  ///< of landpad_pairs, from sightings before the map (premap_landpad_frames)
  bool first_view_anchored = false;  ///< the map was re-anchored on the first frame (anchor_first_view)
  double anchor_shift_m = 0.0;       ///< how far that moved the output (metres)
};

class MonocularSlam {
 public:
  /// Preconditions: front.validate() empty, params.validate() empty.
  MonocularSlam(const CameraInfo& front, const CameraMount& front_mount, SlamParams params = {});
  ~MonocularSlam();
  MonocularSlam(const MonocularSlam&) = delete;
  MonocularSlam& operator=(const MonocularSlam&) = delete;

  /// Raw navdata in arrival order (attitude, body velocities, sonar): the metric side of the
  /// scale estimator and the motion hint for initialisation.
  void add_navdata(const NavdataMessage& m);

  /// One forward-camera frame (raw, distorted, grey or BGR, the calibration's size), in capture
  /// order. Any other frame (bottom camera, wrong size) counts as lost and breaks the track.
  /// prior_T_odom_body: the estimator's body pose at the frame's capture time, if known. It
  /// anchors the map to odom at initialisation and is a hint for relocalisation; the SLAM pose
  /// is its own. Without it, the SLAM's navdata dead reckoning stands in.
  SlamOutput track(const VideoFrame& frame, const std::optional<Eigen::Isometry3d>& prior_T_odom_body);

  /// The verified landpad's centre in the camera frame of the frame track() was last called with
  /// (OpenCV camera axes of the undistorted image, metres, from the conic pose: its size is
  /// metric). With the pad's centre of an earlier tracked frame of the same map (from
  /// ScaleParams::landpad_window_s to 3 s before), it makes a scale pair whose metric side needs
  /// no navdata: the camera's displacement in the first camera's axes is p0 - R_c0c1 p1 (R_c0c1
  /// from the map, scale-free), the visual side the map's displacement of the camera centre in
  /// the same axes. Ignored unless that frame was tracked well (good).
  void add_landpad_observation(TimeNs t_capture_ns, const Eigen::Vector3d& p_pad_in_cam_m);

  const SlamStats& stats() const;
  const SlamParams& params() const;
  /// Forgets the map and the scale (the next frames initialise again).
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace alight::slam
