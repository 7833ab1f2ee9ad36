#pragma once
// Landpad matching (paper section 4.1, "Landpad Matching"): is this ellipse the standard landpad
// (shared/landpad.md), and what is its yaw?
//
// For each of the two circle-pose solutions (pose/circle_pose.h):
//  1. rectify the candidate: the exact plane-to-image homography of the solution maps a canonical
//     top view of the pad (units of r) into the image, sampled bilinearly (the paper's homography
//     "from four points" between the ellipse and the reference circle, here the true one);
//  2. dominant lines: gradient-orientation votes inside the ring, 18 bins of 10 deg over
//     [0, 180), the angle alpha = mean of the angles in the winning bin;
//  3. rotate by alpha so the bars are vertical, and by alpha + 90 deg (the half turn is a symmetry
//     of the H); Otsu threshold of the circular region;
//  4. normalised cross-correlation with the reference inside the ring; the better hypothesis wins.
// alpha gives the yaw (core/pad_yaw.h).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "alight/camera/rectifier.h"
#include "alight/pose/circle_pose.h"

namespace alight {

struct LandpadMatchParams {
  int patch_size_px = 64;            ///< side of the canonical top view, px
  double patch_half_extent_r = 1.0;  ///< the patch covers [-e, e]^2 in units of r
  /// NCC and the dominant-line votes use the disc inside this radius (units of r): the H lies
  /// within 0.66, the ring starts at 0.84 and is left out (any ring-shaped distractor has it).
  double inner_radius_r = 0.78;
  int histogram_bins = 18;  ///< paper: 18 bins of 10 deg over [0, 180)
  double min_score = 0.6;   ///< NCC threshold for "is the landpad", in [-1, 1]
  /// Large candidates must correlate better (not in the paper): from b (px per r, about the minor
  /// semi-axis) large_from_b_px the threshold rises linearly from min_score to large_min_score at
  /// large_full_b_px and stays there. A sharp, large view of another letter in the ring can pass
  /// 0.6 (an "E" seen by the bottom camera from 1 m: 0.61-0.63, and the mission landed on it),
  /// while the true pad at b >= 20 px scores 0.87-0.98 (`alight eval detect --n 1500` seeds 1-3
  /// and --lighting seeds 1 and 3: lowest 0.898 at 20-30 px, 0.957 beyond 30 px).
  double large_min_score = 0.75;
  double large_from_b_px = 20.0;
  double large_full_b_px = 30.0;
  /// The threshold for a candidate of pad scale b_px (min_score, rising as above).
  double min_score_at(double b_px) const {
    if (!(b_px > large_from_b_px) || !(large_min_score > min_score)) return min_score;
    const double w =
        std::min(1.0, (b_px - large_from_b_px) / std::max(1e-9, large_full_b_px - large_from_b_px));
    return min_score + w * (large_min_score - min_score);
  }
  /// Minimum difference between the two Otsu class means over the disc, grey levels: a
  /// uniform candidate (a disc, a blank region) has no black-and-white structure.
  double min_contrast = 20.0;
  /// Anti-aliasing: 2x2 samples per patch pixel when one patch pixel spans more image pixels than
  /// this (large candidates), px.
  double antialias_above_px = 2.5;
  /// Angle refinement (not in the paper): the yaw is refined by maximising the grey-level NCC
  /// with the reference over +-refine_range_deg around the dominant-line angle (coarse to fine).
  /// Thin, blurred bars at oblique views bias the gradient and moment angles by several degrees;
  /// the template's maximum is not biased by a symmetric blur. 0 disables.
  double refine_range_deg = 15.0;
  /// The two finer steps of that refinement (half and quarter of the coarse step, every 2nd and
  /// every patch pixel) only run for a solution whose best coarse grey-level NCC reaches this:
  /// below it the candidate is no landpad (its binary score, still computed at the coarse angle,
  /// stays far under min_score), and the fine angle would only refine the yaw of a non-pad.
  double refine_min_grey_ncc = 0.3;
  /// Uneven light (not in the paper): the canonical patch is divided by its white level before
  /// Otsu's threshold, the line histogram and the NCC, so that a shadow's edge or a falloff
  /// across the pad does not split it into a bright and a dark half. The white level is the
  /// patch's morphological closing (a max then a min filter over the filled disc, at half
  /// resolution: 2 x 2 maxima; a shadow's edge lands within one patch pixel) with a square
  /// of half side flatten_half_r + flatten_blur_px / b (units of r; b: the pad's smaller image
  /// scale, px per r, about the ellipse's minor semi-axis; at most 0.45): the closing removes
  /// the black ring and H (at most 0.1 r from their middle to white, plus the blur) but keeps
  /// every shadow wider than the square. 0 disables.
  /// `alight eval detect --n 1500 --lighting` (a falloff across the frame and a shadow's edge
  /// across the pad), seeds 1 / 3: b >= 8 px recall 83.1 / 83.1 % without, 99.4 / 99.1 % with
  /// (5-8 px 78.7 / 73.5 -> 85.1 / 80.4 %); the default sweep (even light), seeds 1-5, within
  /// one frame of what it was per bin; `alight bench detect` match 0.86 -> 0.95 ms.
  double flatten_half_r = 0.14;
  double flatten_blur_px = 5.0;
  /// Smaller pads (b below this, px) are left as they are: the closing then also lifts the
  /// blurred strokes (seed 1, b 5-8 px: 88.8 % with this, 87.8 % with 0).
  double flatten_min_b_px = 6.0;
  /// Blur-matched check (not in the paper): a small pad under motion blur or defocus loses its
  /// thin bars to Otsu's threshold (the binary NCC of step 5 then stays at 0.3-0.55 for a true
  /// pad of b 5-8 px), although its grey levels still show a blurred H. A candidate whose pad
  /// scale b (px per r, about the minor semi-axis) is below blur_check_below_b_px and whose
  /// binary NCC lies in [blur_check_min_binary, min_score) is compared with the expected image
  /// instead: the whole design (ring and H, at the found yaw) rendered through the candidate's
  /// own homography, blurred by an isotropic Gaussian of each of blur_sigmas_px, sampled where
  /// the patch was; the best grey-level NCC over the inner disc must reach blur_min_ncc, and beat
  /// the same NCC with the H replaced by a uniform dark rectangle (its box, its mean darkness) by
  /// blur_min_margin_over_blob: a blurred H must be told from a blurred blob. A passing
  /// candidate scores its grey NCC shifted by blur_min_ncc - min_score (the threshold maps onto
  /// min_score). A blur in the image is stretched 3-5x along the minor axis in the canonical
  /// patch, so a reference blurred in the patch does not match it (tried in session 17).
  /// `alight eval detect --n 1500`, seeds 1-8, 5-8 px recall (view <= 80 deg): 88.8 / 89.9 /
  /// 87.8 / 91.5 / 87.6 / 91.2 / 89.6 / 87.2 % without, 91.0 / 92.9 / 90.5 / 93.8 / 90.7 / 92.2 /
  /// 90.2 / 90.4 % with; frames with a false detection the same on every seed (0-2); without the
  /// blob margin one more on seed 5 and one on seed 7; `bench detect` match +0.02-0.05 ms.
  /// 0 disables. blur_min_ncc 0.80 instead of 0.85 (session 23): 5-8 px recall pooled over
  /// seeds 1-24 91.2 -> 92.1 % (seeds under 90 %: 8 -> 4 of 24), frames with a false detection
  /// 8 -> 16 of 36000 (letter rings blurred 4-5 m away; a wider blob margin, 0.15 or 0.2, did not
  /// remove them and cost the gains). 0.75: 92.9 % (3 seeds under), but 61 false frames. At 0.80
  /// far seed 7 used to abort: a false sighting during the scan had placed the filter's pad 3.5 m
  /// off, fixed in the mission's confirmation (it restarts the landmark); `alight eval land
  /// --envelope far --runs 10 --seed 1` / `--seed 11` land 100 % at both thresholds.
  double blur_check_below_b_px = 10.0;
  double blur_check_min_binary = 0.2;
  double blur_min_ncc = 0.80;
  double blur_min_margin_over_blob = 0.1;
  std::array<double, 4> blur_sigmas_px = {0.6, 1.1, 1.7, 2.4};  ///< rectified pixels
  /// Error message if inconsistent, empty if valid.
  std::string validate() const;
};

/// An image to sample candidates from: either a rectified image (rectifier == nullptr), or the
/// raw distorted image with the Rectifier that relates it to the rectified pixels the conic and
/// K_rect live in (Rectifier::unrectify_point), so the pipeline can skip whole-image remapping.
struct PadImage {
  cv::Mat gray;                          ///< CV_8UC1
  const Rectifier* rectifier = nullptr;  ///< null: `gray` is already rectified
};

/// The match of one circle-pose solution.
struct SolutionMatch {
  bool evaluated = false;  ///< false if the solution could not be sampled (off image, ...)
  double score = -1.0;     ///< NCC in [-1, 1]
  double yaw_deg = 0.0;    ///< core/pad_yaw.h, (-90, 90]
  double alpha_deg = 0.0;  ///< dominant line angle in the solution's canonical patch, [0, 180)
  double b_px = 0.0;       ///< the pad's smaller image scale at its centre, px per r
  Eigen::Matrix3d R_cam_pad = Eigen::Matrix3d::Identity();
};

struct LandpadMatch {
  bool is_landpad = false;  ///< score >= min_score_at(the best solution's b_px)
  double score = -1.0;      ///< best NCC over the solutions and the two hypotheses
  double yaw_deg = 0.0;     ///< yaw of the best solution, core/pad_yaw.h
  int best_solution = -1;   ///< index into the solutions passed to match(), -1 if none
  Eigen::Matrix3d R_cam_pad = Eigen::Matrix3d::Identity();  ///< of the best solution
  std::vector<SolutionMatch> per_solution;                  ///< same order as the input
};

class LandpadMatcher {
 public:
  /// Precondition: params.validate() is empty.
  explicit LandpadMatcher(const LandpadMatchParams& params = {});

  /// Matches the candidate whose circle-pose solutions are `solutions` (from conic_pose() with
  /// K_rect, the rectified camera's matrix). forward_in_cam: the drone's forward direction in the
  /// camera frame (forward_in_camera() in pose/disambiguation.h), the yaw's reference.
  /// The solutions are evaluated in the order of `order` (indices into `solutions`; empty: their
  /// own order); once one was evaluated with a score below `give_up_below`, the rest are not
  /// (their SolutionMatch stays unevaluated). per_solution keeps the order of `solutions`.
  LandpadMatch match(const PadImage& image, const Eigen::Matrix3d& K_rect,
                     const std::vector<CirclePose>& solutions,
                     const Eigen::Vector3d& forward_in_cam, std::span<const int> order = {},
                     double give_up_below = -2.0) const;

  /// The reference top view (CV_32FC1, 1 = black, antialiased, H upright: bars along +y up).
  const cv::Mat& reference() const { return reference_; }
  const LandpadMatchParams& params() const { return params_; }

 private:
  SolutionMatch match_solution(const PadImage& image, const Eigen::Matrix3d& K_rect,
                               const CirclePose& pose, const Eigen::Vector3d& forward_in_cam) const;
  /// The blur-matched check's score (LandpadMatchParams::blur_*): the best grey NCC of the
  /// patch `base` (step 1's, pad frame at yaw 0) with the design rendered at yaw_deg through
  /// H (pad units of r -> rectified pixels) and blurred; -2 when the blob explains it as well
  /// (margin) or the candidate is too large to render.
  double blurred_design_ncc(const Eigen::Matrix3d& H, double yaw_deg,
                            const std::vector<float>& base) const;

  LandpadMatchParams params_;
  cv::Mat reference_;  ///< patch_size^2, 1 = black
  /// Patch pixels inside the disc of radius 1 (Otsu) and inside inner_radius_r (NCC, lines).
  std::vector<int> disc_idx_, inner_idx_;
  std::vector<int> fill_begin_, fill_end_;  ///< per patch row, the columns step 1 samples
  std::vector<std::uint8_t> filled_;        ///< the same as a mask (the disc and a margin)
  std::vector<float> inner_x_, inner_y_;   ///< pad coordinates (units of r) of inner_idx_
  std::vector<double> inner_xd_, inner_yd_;  ///< the same in double (exact: half-integer x step)
  /// Patch index of inner_idx_[m] turned a quarter: P2(i, j) = P1(N - 1 - j, i).
  std::vector<int> inner_quarter_idx_;
  std::vector<float> ref_centered_inner_;  ///< reference minus its mean, over inner_idx_
  double ref_norm_inner_ = 0.0;            ///< sqrt(sum of squares) of the above
  /// Count, sum and sum of squares of ref_centered_inner_ over every 1st, 2nd, 4th element.
  std::array<std::array<double, 3>, 3> ref_sums_{};
};

}  // namespace alight
