#pragma once
// Evaluation of the landpad pipeline on rendered views (`alight eval detect`, `alight bench
// detect`): a deterministic sweep of camera poses, degradations and pad-less views, the
// association of detections with the ground truth, and the figures of issue 2 (recall, false
// detections, pose errors by the pad's minor semi-axis and by the viewing angle).
//
// Frames and conventions: ellipses in the undistorted image with the calibration's own K (as
// PadDetection::ellipse_px and render::PadTruth::ellipse); 3-D vectors in the OpenCV camera frame.

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/camera_model.h"
#include "alight/core/rotation.h"
#include "alight/perception/pad_detector.h"
#include "alight/pose/conic.h"
#include "alight/render/degrade.h"
#include "alight/render/pad_truth.h"
#include "alight/render/scene.h"

namespace alight::eval {

// ---- Truth-vs-detection association ----

/// When a detected ellipse is "the pad": centre within max(centre_min_px, centre_b_frac * b) of
/// the truth's centre, and both semi-axes within axis_rel of the truth's (at least axis_min_px).
struct MatchTolerance {
  double centre_min_px = 3.0;
  double centre_b_frac = 0.25;
  double axis_rel = 0.25;
  double axis_min_px = 1.0;
};

/// True if `det` is within `tol` of `truth` (orientation is not compared: for a nearly circular
/// ellipse it is meaningless, and the axes and centre already pin the ellipse down).
bool ellipse_matches(const EllipseGeometry& truth, const EllipseGeometry& det,
                     const MatchTolerance& tol = {});

/// The outcome of associating a frame's detections with its (at most one) true pad.
struct Association {
  int matched = -1;                  ///< index of the detection taken as the pad, -1: missed
  std::vector<int> duplicates;       ///< further detections that also match the truth
  std::vector<int> false_positives;  ///< detections that match no truth
};

/// The detection matching the truth with the smallest centre distance is the pad; any other one
/// that matches is a duplicate, everything else a false positive (all of them when `truth` is
/// empty, i.e. no pad visible).
Association associate(const std::optional<EllipseGeometry>& truth,
                      const std::vector<EllipseGeometry>& detections,
                      const MatchTolerance& tol = {});

/// Pose errors of a matched detection against the truth.
struct PoseErrors {
  double distance_rel = 0;  ///< |d - d_true| / d_true
  double normal_deg = 0;    ///< angle between the normals
  double yaw_deg = 0;       ///< |yaw - yaw_true| modulo 180 deg, in [0, 90]
};
PoseErrors pose_errors(const PadDetection& det, const render::PadTruth& truth);

/// The p-quantile (0..1) with linear interpolation; NaN for an empty sample.
double quantile(std::vector<double> v, double p);

// ---- The sweep ----

enum class FrameKind {
  kPad,          ///< the pad fully in view (positive frame)
  kPadAway,      ///< the pad's scene, camera pointed so no part of the pad is in the image
  kDistractors,  ///< the scene without the pad, camera aimed at a distractor (or anywhere)
};
const char* to_string(FrameKind k);

/// One view to render: the drone's body pose, the attitude the detector is told, degradations.
struct ViewSpec {
  int index = 0;
  FrameKind kind = FrameKind::kPad;
  CameraId camera = CameraId::kFront;
  Eigen::Vector3d body_position_m = Eigen::Vector3d::Zero();
  EulerRpy attitude;           ///< true attitude
  EulerRpy attitude_measured;  ///< told to the detector (true + small noise)
  render::Degradation degradation;
};

struct SweepParams {
  double min_distance_m = 0.5, max_distance_m = 5.0;  ///< camera to pad centre
  double max_view_angle_deg = 85.0;
  double min_height_m = 0.2, max_height_m = 2.0;  ///< drone body height above the floor
  double max_tilt_deg = 12.0;                     ///< |roll|, |pitch|
  double attitude_noise_deg = 0.3;                ///< sigma of the attitude told to the detector
  double front_fraction = 0.6;                    ///< of the frames, the rest bottom camera
  double away_fraction = 0.08;                    ///< negative frames: pad scene, pad out of view
  double distractor_fraction = 0.12;              ///< negative frames: scene without the pad
  bool degrade = true;                            ///< blur, exposure, noise, JPEG
  /// Uneven light too (render::UnevenLight): on 60 % of the frames a falloff of 20-60 % across the
  /// frame, on 50 % a shadow (35-70 % of the light) whose edge crosses the pad's ellipse (or the
  /// frame, without a pad). Off by default: the default sweep's figures stay comparable.
  bool lighting = false;
  /// Enlarge the room (x, y) to at least this half extent so that max_distance_m fits, m.
  double min_room_half_extent_m = 5.5;
};

/// The scenes of the sweep: the pad's scene (room enlarged as SweepParams says) and the same
/// without the pad (for distractor-only frames). Both finalized.
struct SweepWorld {
  render::Scene with_pad;
  render::Scene without_pad;
  CameraInfo front, bottom;
  bool room_enlarged = false;
  const CameraInfo& camera(CameraId id) const { return id == CameraId::kFront ? front : bottom; }
};
/// Precondition: `scene` has a pad. Returns an error message through `error` on failure.
std::optional<SweepWorld> make_world(render::Scene scene, const CameraInfo& front,
                                     const CameraInfo& bottom, const SweepParams& params,
                                     std::string* error);

/// Deterministic: the view depends only on (seed, index) and the world. `kind` and `camera`
/// override the sampled ones when given. nullopt if no valid pose was found (rare).
std::optional<ViewSpec> sample_view(const SweepWorld& world, const SweepParams& params,
                                    std::uint64_t seed, int index,
                                    std::optional<FrameKind> kind = std::nullopt,
                                    std::optional<CameraId> camera = std::nullopt);

/// The camera pose of a view, T_world_cam.
Eigen::Isometry3d camera_pose(const ViewSpec& v);

/// Why a positive frame was missed (stage analysis).
enum class MissCause {
  kNone,          ///< not missed
  kNoEllipse,     ///< no ellipse near the outer or inner ring edge
  kNotTried,      ///< the ring's ellipse was found but ranked beyond max_candidates
  kMatcher,       ///< tried, the matcher rejected it (NCC below threshold)
  kImplausible,   ///< matched, but both pose solutions failed the disambiguation gate
  kOffTolerance,  ///< a detection at the pad, outside the ellipse tolerance (wrong edge / fit)
  kOther,         ///< matched by the matcher here but not reported (e.g. deduplicated away)
};
const char* to_string(MissCause c);

/// What happened on one frame.
struct FrameResult {
  ViewSpec view;
  bool rendered = false;     ///< false: no pose found for this frame (skipped)
  bool pad_visible = false;  ///< positive frame
  double minor_px = 0, major_px = 0, view_angle_deg = 0, distance_m = 0;  ///< truth
  double center_x_px = 0, center_y_px = 0;  ///< truth: the outer ring's centre (undistorted image, the calibration's own K)
  int detections = 0, ellipses = 0;
  bool detected = false;
  int duplicates = 0, false_positives = 0;
  PoseErrors errors;             ///< valid if detected
  bool from_inner_edge = false;  ///< of the matched detection
  MissCause miss = MissCause::kNone;
  double miss_match_score = -2;  ///< best NCC of the ring's ellipse for kMatcher / kImplausible
  int miss_ellipse_rank = -1;    ///< index of the ring's ellipse among the frame's ellipses
  /// kNoEllipse: the matcher's best NCC on the true outer ring's ellipse (rectified, from the
  /// truth's pose), -2 if not computed, and whether it verifies the pad there: a miss it verifies
  /// is the ellipse stage's alone (proposal or fit), one it rejects needs the matcher as well.
  double miss_true_ring_score = -2;
  bool miss_true_ring_verified = false;
  DetectTiming timing;
};

struct SweepConfig {
  int frames = 600;
  std::uint64_t seed = 1;
  int threads = 2;
  SweepParams params;
  PadDetectorParams detector;
  MatchTolerance tolerance;
  std::string dump_dir;  ///< if set, missed and false frames are written here as PNG
  int max_dumps = 400;
  /// For each 5-8 px pad without a matching ellipse, one "small-miss" line on stderr: would
  /// step 7 with clusters, more regions, or the true region (upsampled 2x, 3x) have found it?
  bool diagnose_small = false;
  std::function<void(int done, int total)> progress;  ///< called from worker threads, serialised
};

/// Renders, degrades, detects and associates every frame. Deterministic given the seed
/// (independent of the number of threads). Results in frame order.
std::vector<FrameResult> run_sweep(const SweepWorld& world, const SweepConfig& config);

// ---- Figures ----

struct Bin {
  std::string label;
  double lo = 0, hi = 0;
  int frames = 0, detected = 0;
  double recall = 0;  ///< NaN if no frames
  double distance_rel_median = 0, distance_rel_p95 = 0;
  double normal_deg_median = 0, normal_deg_p95 = 0;
  double yaw_deg_median = 0, yaw_deg_p95 = 0;
};

struct Target {
  std::string name;  ///< e.g. "recall (b >= 8 px, view <= 80 deg)"
  std::string key;   ///< JSON key of the figure
  double value = 0, limit = 0;
  bool at_least = true;  ///< value >= limit (else value <= limit)
  int samples = 0;
  bool pass() const { return samples > 0 && (at_least ? value >= limit : value <= limit); }
};

struct Summary {
  int frames = 0, positive_frames = 0, negative_frames = 0, skipped = 0;
  int away_frames = 0, distractor_frames = 0;
  int detected = 0;
  double recall = 0;
  double recall_b_ge_8 = 0;  ///< b >= 8 px and view <= 80 deg
  int frames_b_ge_8 = 0;
  double recall_b_5_8 = 0;  ///< 5 <= b < 8 px and view <= 80 deg
  int frames_b_5_8 = 0;
  int false_positives = 0, false_frames = 0, duplicates = 0;
  int false_frames_positive = 0, false_frames_negative = 0;
  double false_positives_per_frame = 0, false_positive_frames_rate = 0;
  // Pose errors over all matched detections, and over the target domain (b >= 8, view <= 80).
  double distance_rel_median = 0, distance_rel_p95 = 0, normal_deg_median = 0, normal_deg_p95 = 0;
  double domain_distance_rel_median = 0, domain_distance_rel_p95 = 0;
  double domain_normal_deg_median = 0, domain_normal_deg_p95 = 0;
  double yaw_deg_median = 0, yaw_deg_p95 = 0;  ///< matched detections with b > 15 px
  int yaw_samples = 0, domain_pose_samples = 0;
  int wrong_normal = 0;  ///< matched detections with a normal error above 10 deg
  int inner_edge = 0;    ///< matched detections from the ring's inner edge
  std::vector<std::pair<std::string, int>> miss_causes;
  /// kNoEllipse misses that the matcher verifies on the true ring ellipse
  /// (FrameResult::miss_true_ring_verified): all, and those with 5 <= b < 8 px, view <= 80 deg.
  int no_ellipse_true_ring_verified = 0, no_ellipse_true_ring_verified_b_5_8 = 0;
  std::vector<Bin> by_minor_axis, by_view_angle;
  std::vector<Target> targets;
  double total_ms_median = 0, total_ms_p95 = 0;
};

Summary summarize(const std::vector<FrameResult>& frames);

/// OpenCV's EdgeDrawing ellipse detector (cv::ximgproc::EdgeDrawing, default parameters:
/// detectEdges + detectEllipses) timed on each grey image, ms, after `warmup` untimed runs;
/// `ellipses` (optional) receives the total number of ellipses and circles it found.
std::vector<double> time_edge_drawing(const std::vector<cv::Mat>& images,
                                      std::size_t* ellipses = nullptr, int warmup = 5);

}  // namespace alight::eval
