#pragma once
// The whole landpad pipeline of the paper (section 4.1-4.2) on one camera frame:
//   1. rectify   lens undistortion + aspect ratio (only the edge points, through the rectifier's
//                table, or the whole image with precomputed maps: PadDetectorParams::rectify_mode)
//   2. ellipses  edge-grouping ellipse detection (ellipse/detector.h), as a cascade: the first
//                pass's ellipses go through steps 3-4 first; the second pass (the detector's
//                step 7, small ellipses in upsampled regions) runs, and its ellipses are
//                matched, only when none of those is a verified landpad
//   3. match     the H verified and the yaw measured (landpad/matcher.h)
//   4. pose      the circle pose from the conic, disambiguated (pose/), and the travel distance
//                d_t of eq. (18) for the forward camera.
// Frames: ellipses in PadDetection::ellipse_px are in the undistorted image with the
// calibration's own camera matrix K; 3-D vectors in the OpenCV camera frame (metres).

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/camera_model.h"
#include "alight/camera/rectifier.h"
#include "alight/core/rotation.h"
#include "alight/ellipse/detector.h"
#include "alight/landpad/matcher.h"
#include "alight/pose/circle_pose.h"
#include "alight/pose/conic.h"
#include "alight/pose/disambiguation.h"
#include "alight/pose/travel.h"

namespace alight {

enum class RectifyMode {
  /// Map only the contour points through the table (default). Measured by `alight bench detect`:
  /// it keeps the distorted periphery that a same-size remap crops and avoids the remap's
  /// interpolation blur, so it detects more pads (81 % vs 66 % of the bench's frames) at equal
  /// pose accuracy; the whole-image mode can be slightly faster per frame.
  kEdgePoints,
  kWholeImage,  ///< remap the whole frame first (the paper's way)
};

/// The ellipse detector's parameters for the landpad pipeline: the defaults (the paper's), without
/// the two photograph checks (EllipseParams::min_normal_coverage, max_gradient_deviation). The
/// matcher verifies every candidate here, and a ring seen at 70-85 deg loses its tight ends to
/// blur: with the normal-coverage check, `alight eval detect --n 1500 --seed 1` found 5 fewer
/// pads (5-8 px recall 80.9 -> 79.8 %) and no fewer false ones (0). The gradient check alone
/// (through the rectification map's Jacobian) changed nothing on seeds 1 and 2: same recall,
/// same frames with a false detection (0 and 2); it is off to save its per-point work.
EllipseParams pad_ellipse_params();

struct PadDetectorParams {
  double pad_radius_m = 0.135;  ///< r: the ring's outer radius
  RectifyMode rectify_mode = RectifyMode::kEdgePoints;
  EllipseParams ellipse = pad_ellipse_params();
  LandpadMatchParams match;
  /// A landpad lies flat: a solution whose normal is more than 40 deg from "up" (the drone's
  /// attitude, or level) is not plausible. The paper's pitch constraint alone (90 deg) lets
  /// small blobs on walls and ceilings through.
  DisambiguationParams disambiguation{40.0};
  TravelParams travel;
  int max_candidates = 12;  ///< ellipses tried by the matcher per frame, best first
  /// A pad farther than this is not believed (at 8 m its image is a few pixels: anything that
  /// "matches" there is a blob), m.
  double max_distance_m = 8.0;
  /// Refinement by the matcher (not in the paper): a candidate with b below
  /// refine_rejected_below_b_px that the matcher rejects with a score of at least
  /// refine_rejected_min_score gets its ellipse refined (refine_candidate_by_match) and matched
  /// again, for at most refine_rejected_max candidates per frame (0 = off). At b of 5-8 px a
  /// thin ring's fit is often off by 10-20 % in b, which misplaces the H in the canonical patch.
  /// eval detect --n 1500, 5-8 px recall (view <= 80 deg), with refine_accept_min_score 0.7:
  /// seed 1 72.9 -> 78.2 %, seed 2 70.1 -> 74.6 %, seed 3 61.4 -> 67.2 %; b >= 8 px 99.3 -> 99.7 %,
  /// 99.4 / 98.8 % unchanged; frames with a false detection 0 -> 0 / 1 / 0 (the one: the pad's
  /// own ring, off the eval's tolerance); bench detect --frames 100 total median 2.62 -> 2.86 ms
  /// (5 interleaved pairs, match 0.86 -> 1.01 ms).
  int refine_rejected_max = 2;
  /// Speed (not in the paper): a candidate with b of at least refine_rejected_below_b_px has its
  /// disambiguation's preferred solution matched first, and if that scores below this NCC, its
  /// other solution is not matched (-2: always both). At 0.3 the H is barely there, and the
  /// small candidates the refinement may still save are left alone. eval detect --n 1500, seeds
  /// 1-3: recall, false detections, pose and yaw figures identical; bench detect --frames 100:
  /// match 1.14-1.15 -> 1.00-1.03 ms (two alternating pairs). Without the preferred-first order,
  /// b >= 8 px recall fell to 97.7-98.2 %; with it at 0.3 for every candidate, seed 3's 5-8 px
  /// recall fell 87.8 -> 86.8 %.
  double give_up_below_score = 0.3;
  /// The same for the candidates under refine_rejected_below_b_px, with a lower score (below the
  /// refinement's refine_rejected_min_score, so that one solution near it still gets the other
  /// matched). eval detect --n 1500, seeds 1-5: every figure identical; bench detect --frames
  /// 100: match 0.99 -> 0.87-0.89 ms, total 2.92 -> 2.71-2.80 ms (two alternating pairs).
  double give_up_small_below_score = 0.2;
  double refine_rejected_below_b_px = 10.0;  ///< px
  double refine_rejected_min_score = 0.25;   ///< NCC
  /// The refined candidate is accepted only with at least this NCC (above the matcher's
  /// min_score): the search picks the best of dozens of ellipses, which lifts a non-pad's score
  /// too (at 0.6, a checkerboard box at 5.6 m passed with 0.62).
  double refine_accept_min_score = 0.7;
  /// Rematch on the band's middle (not in the paper): a candidate with b below this that the
  /// matcher rejects with a score of at least midline_rematch_from_score is matched once more on
  /// the outer edge that the middle of its ring's band places (ring_band_midline, scaled by 2 / (1
  /// + kRingInner)), and verified there with at least midline_rematch_min_score (and the matcher's
  /// own rule). Where a sharp grazing view makes the band under a pixel thin across the minor axis,
  /// the first pass's edge lies 0.3-1 px outside the ring (the pre-blur's width, not the band's),
  /// and at b of 5 px that misplaces the H (eval detect seed 101: true rings verified at 0.86
  /// matched at 0.38 on the detected edge). `alight eval detect --n 1500`, seeds 1-24: 5-8 px
  /// recall pooled 92.1 -> 92.9 % (seeds under 90 %: 4 -> 1, none lower), b >= 8 px and the frames
  /// with a false detection (16) unchanged; accepted at the matcher's rule alone (0.6), 93.4 % but
  /// 29 false frames (rings with other letters 4 m away, blurred, at 0.61). The first score's floor
  /// keeps its cost: `alight bench detect --frames 200`, alternating runs, match 0.94-0.98 ->
  /// 0.98-0.99 ms, total 2.82-2.91 -> 2.86-2.91 ms (without the floor match 1.17 ms, total
  /// 3.07 ms); the recall the same on 8 of those seeds (a floor of 0.25 lost one pad). 0 = off.
  /// [px]
  double midline_rematch_below_b_px = 10.0;
  double midline_rematch_min_score = 0.65;   ///< NCC
  double midline_rematch_from_score = 0.15;  ///< NCC
  /// Pose from the ring's band (not in the paper): the pose comes from the middle of the ring's
  /// black band (the centroid of its darkness across it, at 64 angles: ring_band_midline in
  /// pad_detector.cpp), taken for the circle of radius (1 + kRingInner) / 2 r, instead of from
  /// the detected edge. Where a grazing view makes the band 1-3 px thin across the minor axis,
  /// the gradients of its two edges overlap and push each detected edge away from the band (the
  /// outer ellipse's b 0.2-0.5 px too large, the normal 0.3-0.6 deg toward the camera), and blur
  /// moves the edges of small pads further; a symmetric blur leaves the darkness centroid where
  /// it is. `alight eval detect --n 1500 --seed 1`, from the edge -> from the band's middle:
  /// b >= 8 px, view <= 80 deg, distance error median 0.07 -> 0.04 % (p95 1.08 -> 0.43 %),
  /// normal error median 0.52 -> 0.20 deg (p95 2.33 -> 1.80); b 5-8 px: distance 1.29 -> 0.64 %
  /// (p95 6.1 -> 2.3 %), normal 1.14 -> 0.33 deg; recall and false detections unchanged.
  bool ring_midline_pose = true;
  std::string validate() const;
};

/// A candidate ellipse after refine_candidate_by_match, with its pose solutions and match.
struct RefinedCandidate {
  Ellipse ellipse;  ///< rectified pixels (K_rect)
  std::vector<CirclePose> solutions;
  LandpadMatch match;
};

/// Refines a candidate ellipse (rectified pixels) by coordinate ascent on the matcher's score:
/// centre, axes and angle in turn, steps of 1 px, 8 % and 3 deg halved twice, within 2 px and
/// 20 % of `start`. radius_used_m: the circle the ellipse is taken for (the ring's outer or
/// inner edge). nullopt if no step improved the score; the caller judges the result's match.
std::optional<RefinedCandidate> refine_candidate_by_match(const LandpadMatcher& matcher,
                                                          const PadImage& image,
                                                          const Eigen::Matrix3d& K_rect,
                                                          const Ellipse& start,
                                                          double radius_used_m, double pad_radius_m,
                                                          const Eigen::Vector3d& forward_in_cam);

/// One of the two circle-pose solutions of a verified pad.
struct PoseCandidate {
  Eigen::Vector3d center_cam_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_cam = Eigen::Vector3d::UnitZ();  ///< from the pad toward the camera
  double tilt_from_up_deg = 0.0;  ///< angle between the normal and the expected up direction
  double match_score = -1.0;
  bool plausible = false;
  bool chosen = false;
};

struct PadDetection {
  EllipseGeometry ellipse_px;    ///< outer circle, undistorted image, calibration's K
  Ellipse ellipse_rect;          ///< as detected, rectified pixels (K_rect)
  bool from_inner_edge = false;  ///< the ring's inner edge (0.84 r) was what got detected
  /// The pose is the ring band's midline's (PadDetectorParams::ring_midline_pose).
  bool pose_from_ring_midline = false;
  double residual = 0.0;         ///< ElliFit residual rho
  double match_score = -1.0;     ///< NCC with the reference
  double yaw_deg = 0.0;          ///< core/pad_yaw.h, (-90, 90]
  Eigen::Vector3d center_cam_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_cam = Eigen::Vector3d::UnitZ();
  Eigen::Matrix3d R_cam_pad = Eigen::Matrix3d::Identity();
  double distance_m = 0.0;               ///< |t|: camera centre to pad centre
  std::optional<TravelEstimate> travel;  ///< forward camera only (eq. 18)
  std::vector<PoseCandidate> candidates;
};

struct DetectTiming {
  double rectify_ms = 0, ellipses_ms = 0, match_ms = 0, pose_ms = 0, total_ms = 0;
};

struct DetectResult {
  std::vector<PadDetection> detections;  ///< verified landpads, best first
  DetectTiming timing;
  int ellipses = 0;  ///< ellipses found before matching
  /// The ellipse detector's second pass (step 7) ran: the first pass gave no verified landpad.
  bool second_pass = false;
  EllipseStats ellipse_stats;
};

/// What the detector knows about the drone at the frame's capture time.
struct DetectContext {
  std::optional<EulerRpy> attitude;          ///< drone roll and pitch (yaw unused)
  std::optional<Eigen::Vector3d> up_in_cam;  ///< overrides the attitude: "up" in the camera frame
};

class PadDetector {
 public:
  /// Precondition: params.validate() and cam.validate() empty.
  PadDetector(const CameraInfo& cam, CameraId camera, PadDetectorParams params = {});
  ~PadDetector();
  PadDetector(const PadDetector&) = delete;
  PadDetector& operator=(const PadDetector&) = delete;

  /// Runs the pipeline on a raw (distorted) frame of the calibration's size (grey or BGR).
  /// A frame of another size yields an empty result (the caller reports the mismatch).
  DetectResult detect(const cv::Mat& raw, const DetectContext& ctx = {});

  const Rectifier& rectifier() const { return rectifier_; }
  CameraId camera_id() const { return camera_; }
  const PadDetectorParams& params() const { return params_; }
  /// The ellipses of the last frame (rectified pixels), for overlays: both passes' if the second
  /// pass ran (DetectResult::second_pass), else the first pass's.
  const std::vector<Ellipse>& last_ellipses() const { return ellipses_; }

 private:
  CameraInfo cam_;
  CameraId camera_;
  PadDetectorParams params_;
  Rectifier rectifier_;
  EllipseDetector ellipse_detector_;
  LandpadMatcher matcher_;
  /// The refinement's (step 3a): without the blur-matched check, whose threshold would make the
  /// coordinate ascent's score jump (and which costs a rendering per step).
  LandpadMatcher refine_matcher_;
  cv::Mat gray_, rectified_;
  std::vector<Ellipse> ellipses_;
};

/// Draws detections like the paper's Fig. 5 (ellipse, H axes, normal) on a BGR copy of `raw`.
cv::Mat draw_detections(const cv::Mat& raw, const PadDetector& detector,
                        const DetectResult& result);

}  // namespace alight
