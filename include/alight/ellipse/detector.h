#pragma once
// Step 2 of the perception pipeline: ellipse detection by edge grouping, after
//   T. M. Nguyen, S. Ahuja, Q. M. J. Wu, "A real-time ellipse detection based on edge grouping",
//   IEEE SMC 2009,
// as modified in approach-and-landing.md sec. 4.1: Douglas-Peucker line segmentation
// (eps = 1.5 px) and ElliFit geometric fitting (Prasad et al. 2013), residual rho < 0.075.
//
//   1. edge detection (Canny on Sobel gradients, thresholds adapted to the image's gradient
//      distribution)                                 -> thin edge map
//   2. edge linking (only between pixels whose gradients point to the same side), contours under
//      l = 10 px dropped                             -> ordered contours
//   3. Douglas-Peucker, eps = 1.5 px                  -> polylines
//   4. curve segmentation (curvature sign, neighbouring lengths, tangent angle) -> convex arcs
//   5. curve grouping (close end points, similar end tangents, convex as a whole)
//   6. ElliFit on each group, kept if rho < 0.075 and the ellipse is well covered
//   7. scale-aware second pass (not in the paper): small candidates that step 6 rejected are
//      detected again, steps 1-6, in their region upsampled (the paper's pixel parameters then
//      apply at a finer scale: thin rings, short contours, coarse polygons of small ellipses)
//   8. non-maximum suppression of duplicates
//
// The detector is general: it runs on any grey image without calibration. With a point map it
// detects edges in the raw (distorted) image and maps only the contour points, so ellipses come
// out in the map's (rectified) frame without remapping the image.

#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "alight/ellipse/contours.h"
#include "alight/ellipse/ellipse.h"

namespace alight {

struct EllipseParams {
  // Step 1: edges.
  int blur_ksize = 5;            ///< Gaussian pre-blur kernel [px], odd; 0 or 1 = none
  double blur_sigma = 1.0;       ///< Gaussian sigma [px]
  double canny_high = 0.0;       ///< Canny high threshold on |dx|+|dy| of 3x3 Sobel; 0 = adaptive
  double canny_low_ratio = 0.4;  ///< low threshold = ratio * high
  double canny_min_high = 30.0;  ///< adaptive: high >= this (a step of ~8 grey levels)
  double canny_noise_factor = 3.0;  ///< adaptive: high >= factor * median gradient (noise/texture)
  // Step 2: linking.
  int min_contour_px = 10;  ///< paper's l: contours shorter than this are dropped [px]
  // Step 3: line segmentation.
  double dp_epsilon_px = 1.5;  ///< paper's epsilon: Douglas-Peucker accuracy [px]
  // Step 4: curve segmentation.
  double max_turn_deg = 75.0;  ///< "angle": split where neighbouring segments turn more [deg]
  double turn_curvature_factor = 1.0;  ///< also split where the turn exceeds factor * 8 eps / L
                                       ///< (L: geometric mean of the two lengths), see detector.cpp
  double short_segment_px = 8;  ///< turns between two segments both shorter than this never split
  double max_length_ratio = 4;  ///< "length": split where neighbouring lengths differ by more
  /// A piece of a single segment is a straight line to the paper, but on a large ellipse one
  /// Douglas-Peucker segment spans 20-30 px (a chord of r = 60 px within eps = 1.5 px is up to
  /// 27 px long), and where the outline meets texture its contour often breaks into such pieces.
  /// A single segment at least this long whose points bulge from its chord like an arc (the
  /// least-squares sagitta of a parabola through them at least single_arc_min_sagitta_px, its
  /// RMS residual at most single_arc_max_rms_px) is an arc: turn 8 s / L, end tangents of the
  /// circle through its ends. 0 = off. `alight eval ellipses --synthetic 200`: outlines visible
  /// >= 90 / 60-90 / 40-60 % found 389 / 174 / 72 -> 396 / 187 / 72 (false 71 -> 72); photographs
  /// opencv-doc 23 / 14 unchanged, held-out skimage 34 / 10 -> 35 / 10 (found / false). [px]
  double single_arc_min_px = 12.0;
  double single_arc_min_sagitta_px = 0.4;  ///< [px]
  double single_arc_max_rms_px = 0.5;      ///< [px]
  // Step 5: grouping.
  /// End point of one arc to start of the next [px]. `alight eval ellipses --synthetic 200`:
  /// outlines >= 90 / 60-90 % visible found 396 / 187 at 20 px, 405 / 194 at 30 (false 72 -> 73;
  /// 411 / 202 at 40); photographs: opencv-doc 23 / 14 -> 23 / 13, held-out skimage 35 / 10 ->
  /// 35 / 9 (found / false), 20 % more time (still 1.9x faster than EdgeDrawing). The landpad
  /// pipeline keeps 20 (pad_ellipse_params).
  double group_max_gap_px = 30.0;
  double group_max_turn_deg = 60.0;   ///< end tangent to start tangent across a gap [deg]
  double group_back_turn_deg = 15.0;  ///< tolerated turn against the convexity across a gap [deg]
  /// End points are pixel positions, so a gap's direction is known only to about
  /// atan(this / gap): the back-turn tolerance across a gap widens by that much. Without it, a
  /// 2 px gap with a 1 px step (a contour broken at a junction) reads as a 17 deg turn against
  /// the convexity, beyond group_back_turn_deg, and the arcs never join (a toy disc's outline in
  /// rubberwhale1, `make eval-photos`; test ArcLink.*). [px]
  double group_end_uncertainty_px = 0.7;
  /// The ellipse-guided completion joins arcs lying within 1.5 inlier_px of the chain's ellipse.
  /// From a chain turning less than half a turn, ElliFit extrapolates poorly: a 128 deg arc of a
  /// disc of r = 28 px gave a = 32.6, b = 29.5 px, off by 5-8 px where the outline's other piece
  /// lay. When that band joins nothing, the first completion round of such a chain (at least
  /// completion_loose_min_chain_px long) takes the arcs within this many times the band, around
  /// the chain's ellipse or, if none of them stays, around the circle fitted to it (circle_fit):
  /// nearest first, each kept only if it is at least completion_loose_min_arc_px long, the
  /// union's rho stays below completion_loose_max_residual and every arc so joined lies on the
  /// union's ellipse (as in growth). 0 = off. Off in the first pass by default:
  /// - `alight eval ellipses --synthetic 200` (`--loose-completion`: band 4): outlines visible
  ///   >= 90 / 60-90 / 40-60 % found 389 / 174 / 72 -> 411 / 192 / 76 (EdgeDrawing 424 / 196 /
  ///   47), false 71 -> 71;
  /// - but on the held-out skimage pictures it found none more and passed 3 more false ones,
  ///   round shapes that are no ellipse outline (a helmet, a head); opencv-doc unchanged;
  /// - and in the landpad pipeline's first pass it found 2 more pads in 4500 frames for about
  ///   0.06 ms more per frame on `alight bench detect` (more candidates to match).
  /// The second pass has its own band (refine_completion_loose_band).
  double completion_loose_band = 0.0;
  double completion_loose_min_chain_px = 30.0;  ///< [px]
  double completion_loose_min_arc_px = 15.0;    ///< [px]
  double completion_loose_max_residual = 0.03;
  // Step 6: fitting and validation.
  double max_residual = 0.075;     ///< paper's rho (ellifit.h): RMS Sampson distance / sqrt(a b)
  double max_rms_px = 1.5;         ///< and RMS Sampson distance at most this [px]
  double inlier_px = 1.5;          ///< edge points within this distance support the ellipse [px]
  double min_coverage = 0.6;       ///< fraction of 36 angular bins holding inliers
  double min_support_ratio = 0.5;  ///< inliers >= ratio * perimeter * coverage
  double min_semi_minor_px = 3.0;  ///< smallest b [px]
  double max_axis_ratio = 12.0;    ///< largest a / b
  /// Two checks that are not in the paper, for the bare detector on photographs (the landpad
  /// pipeline turns them off: its matcher verifies every candidate; see pad_ellipse_params()).
  /// Measured by `make eval-photos` (README): on the opencv-doc pictures they cut the false
  /// ellipses from 35 to 14 and keep all 22 found; on the held-out skimage pictures, 23 -> 9,
  /// all 34 kept (with the partial outlines below: 23 / 14 and 34 / 10).
  /// - the share of the ellipse's normal direction covered by inliers (Ellipse::normal_coverage):
  ///   two roughly parallel edges (a leaf, a fold, a print) cover the parametric angle of the
  ///   elongated ellipse they fit cheaply, but not its tight ends (alone: 35 -> 23 false on the
  ///   opencv-doc pictures, none of the found lost);
  double min_normal_coverage = 0.55;
  /// - the mean |sin| of the angle between the image gradient and the ellipse's normal at the
  ///   inliers (Ellipse::gradient_deviation): texture edges that happen to lie on an ellipse run
  ///   across it. The true ellipses of the labelled pictures stay below 0.24. 1 = off.
  double max_gradient_deviation = 0.25;
  /// A partial outline, covered between partial_min_coverage and min_coverage (and as much of the
  /// normal direction), still counts when its evidence is strong: rho below
  /// partial_max_residual and gradient deviation at most partial_max_gradient_deviation. Needs
  /// the gradient check (off in the landpad pipeline). Chosen on `alight eval ellipses
  /// --synthetic` and the opencv-doc pictures (see README); residual 0 = off.
  double partial_min_coverage = 0.5;
  double partial_max_residual = 0.02;
  double partial_max_gradient_deviation = 0.12;
  // Step 7: scale-aware second pass on small candidates.
  int refine_upsample = 2;        ///< region upsampling factor; 0 or 1 = no second pass
  double refine_max_b_px = 10.0;  ///< candidates with b below this get the second pass [px]
  int refine_max_regions = 4;     ///< at most this many regions per frame
  /// Step 7 also proposes regions from clusters of neighbouring short contours (a ring at b of
  /// 5-8 px broken into fragments). eval detect --n 1500, 5-8 px recall: seed 1 63.8 -> 68.6 %,
  /// seed 2 62.4 -> 64.5 %, b >= 8 px and false 0 % unchanged; bench detect --frames 100 total
  /// median 3.69 -> 3.97 ms (load ~3; at most 64 clusters fitted, refine_max_regions regions).
  bool refine_clusters = true;
  /// The second pass's completion_loose_band (its regions are small; photographs are unchanged
  /// by it). `alight eval detect --n 1500`, seeds 1 / 2 / 3: 5-8 px recall 80.9 / 78.7 / 67.2 ->
  /// 81.4 / 79.8 / 67.7 %, b >= 8 px 99.7 / 99.6 / 98.8 -> 99.7 / 99.6 / 99.0 %, frames with a
  /// false detection 0 / 2 / 0 either way; `make eval-photos` and `--synthetic 200` unchanged.
  double refine_completion_loose_band = 4.0;
  /// In a landpad cascade's second pass (detect_second_pass with blob regions), step 7 also
  /// proposes the regions of thin dark closed loops: the black-hat of the input (a closing with a
  /// flat box wider than a grazing ring's band, 0.16 a, minus the input) above its Otsu
  /// threshold and at least this many grey levels (half the Otsu level gave the same figures);
  /// each boundary of its blobs that fits a small ellipse (ElliFit, rho below 3x max_residual,
  /// half its outline covered) proposes its region, where steps 1-6 run again upsampled. A ring
  /// about 1 px thick blurred by 3-5 px leaves Canny faint, broken edges that no contour
  /// proposal reaches, but its black-hat is still one loop.
  /// The loops' boundaries are proposals only: as detections they found 3-4 % more small pads,
  /// but a blurred band's boundary is not the ring's edge (5-8 px distance error median 1.8 %
  /// instead of 1.0 %), and in `eval land --envelope far --runs 10` 1 landing of 10 with SLAM,
  /// 3 without, ended off the pad. 0 = off (the bare detector); pad_ellipse_params() sets 12.
  double refine_dark_loop_min_contrast = 0.0;
  /// With dark loops on: the middle of each loop's band (the mean radius of all its pixels per
  /// sector, which blur widens on both sides alike) is fitted, and that ellipse times this
  /// factor is a detection where steps 1-6 found none there. The landpad: 1 / 0.92, the ring's
  /// outer edge over the middle of its band 0.84-1.0 r. The bands come from the dark loops' mask
  /// and from the same with hysteresis (half its level, grown from it). eval detect --n 1500,
  /// 5-8 px recall on seeds 1 / 2 / 3: 83.0 / 82.7 / 75.7 % -> 88.3 / 90.4 / 85.7 %, false
  /// frames 0 / 2 / 0 -> 0 / 3 / 0; the new detections' distance error median +1.9 % (p90
  /// 4.4 %, seed 3, first mask; a heavy motion blur still leaves some bias: test
  /// DarkBandsGiveTheOuterEdgeOfABlurredThinRing). 0 = off.
  double refine_dark_band_scale = 0.0;
  // Step 8: non-maximum suppression.
  double nms_relative = 0.1;  ///< same ellipse if centres and axes agree within this fraction of a

  /// Empty if the parameters are usable, else what is wrong (one line).
  std::string validate() const;
};

/// Per-frame statistics: times in milliseconds (steady clock, for profiling only), counts.
struct EllipseStats {
  double edges_ms = 0, link_ms = 0, lines_ms = 0, curves_ms = 0, group_ms = 0, fit_ms = 0,
         refine_ms = 0, nms_ms = 0, total_ms = 0;
  double canny_low = 0, canny_high = 0;
  int edge_pixels = 0, contours = 0, vertices = 0, arcs = 0, groups = 0, fits = 0, candidates = 0,
      ellipses = 0;
  int refine_regions = 0, refine_found = 0;  ///< second pass: regions run, ellipses found there
};

/// p with the paper's validation alone: the photograph checks off (min_normal_coverage 0,
/// max_gradient_deviation 1, which also turns off the partial-outline rule).
EllipseParams paper_validation(EllipseParams p);

/// p with the loose completion round on in the first pass as well (completion_loose_band 4, the
/// second pass's default band; `--loose-completion` of `alight ellipses` and `alight eval
/// ellipses`).
EllipseParams loose_completion(EllipseParams p);

/// The parameters of step 7's second pass on a region upsampled k times, from the first pass's.
EllipseParams second_pass_params(const EllipseParams& p, int k);

/// Step 7's input for region r of src (CV_8UC1): up, the region upsampled k times (bilinear), and
/// up_map (CV_32FC2), the output position of each of its pixels through point_map (src's own
/// pixel positions when null). Both buffers are reused when their size fits.
void upsample_region(const cv::Mat& src, const cv::Rect& r, int k, const cv::Mat* point_map,
                     cv::Mat& up, cv::Mat& up_map);

/// The detector with its reusable per-frame buffers (not thread safe; one per thread).
class EllipseDetector {
 public:
  explicit EllipseDetector(EllipseParams params = {});

  const EllipseParams& params() const { return params_; }

  /// Detects ellipses in gray (CV_8UC1, or CV_8UC3/4 converted to grey). point_map, if given, is
  /// CV_32FC2 of gray's size mapping each integer pixel (x, y) to output coordinates (e.g.
  /// Rectifier's table, raw -> rectified pixels; values may lie outside the image). Ellipses are
  /// in output coordinates, best first. Empty or uniform images give no ellipse.
  std::vector<Ellipse> detect(const cv::Mat& gray, EllipseStats* stats = nullptr,
                              const cv::Mat* point_map = nullptr);

  /// The same in two calls, for a caller that needs step 7 only when the first pass's ellipses
  /// are not enough (a cascade). detect_first_pass: steps 1-6 and 8, the ellipses of the first
  /// pass alone. It keeps the frame (gray's pixels by reference counting, point_map by pointer:
  /// the map must outlive the next call) for detect_second_pass: step 7 on that frame, then
  /// step 8 over both passes' ellipses, i.e. exactly what detect() returns for the frame. stats,
  /// if given, should be the first call's: refine_* and the step 8 and total times are added to
  /// it. Without a first pass (or after a second one) detect_second_pass returns nothing.
  std::vector<Ellipse> detect_first_pass(const cv::Mat& gray, EllipseStats* stats = nullptr,
                                         const cv::Mat* point_map = nullptr);
  /// blob_regions: up to this many more second-pass regions from pad-keyed proposals (a dark
  /// ring's flanks against the white square around it, at the scale of b = 5-8 px), for a
  /// landpad cascade; 0 = the regions of detect() alone.
  std::vector<Ellipse> detect_second_pass(EllipseStats* stats = nullptr, int blob_regions = 0);

  /// The last frame's edge map (CV_8UC1, 255 on edges), for overlays and debugging.
  cv::Mat edges() const;
  /// The last frame's convex arcs (step 4) in output coordinates, each with its edge polarity
  /// (+1 brighter inside, -1 darker, 0 mixed), for overlays and debugging.
  std::vector<std::pair<std::vector<cv::Point2f>, int>> arcs() const;

 private:
  struct Arc {
    int begin = 0, end = 0;  ///< arc_pts_[begin, end), ordered so the arc turns positively
    cv::Point2f p0, p1;      ///< first and last point
    cv::Point2f t0, t1;      ///< unit tangents of the first and last line segment
    float turn = 0;          ///< total turning [rad], > 0
    float length = 0;        ///< polyline length [px]
    int polarity = 0;        ///< +1 brighter inside the arc's curvature, -1 darker, 0 mixed
    cv::Rect raw_box;        ///< bounding box of the arc's pixels in the input image
  };
  /// A small ellipse hypothesis that validation rejected, for the second pass.
  struct Proposal {
    Ellipse e;           ///< output coordinates
    cv::Rect raw_box;    ///< its arcs' pixels in the input image
    bool whole = false;  ///< raw_box holds the whole ellipse (a cluster of contours around it)
  };

  void detect_edges(const cv::Mat& gray, EllipseStats& st);
  void segment_curves(std::span<const cv::Point2f> pts, std::span<const cv::Point> raw,
                      std::span<const int> verts, bool closed);
  /// seg_len[k], turn[k]: length of segment verts[k]..verts[k+1] and the turn at verts[k]
  /// (from segment k - 1 to k), as segment_curves computed them.
  void add_arc(std::span<const cv::Point2f> pts, std::span<const cv::Point> raw,
               std::span<const int> verts, std::span<const float> seg_len,
               std::span<const float> turn, int first, int last, bool closed);
  int arc_polarity(std::span<const cv::Point> raw, int i0, int i1) const;
  std::optional<std::pair<cv::Point2f, cv::Point2f>> single_segment_arc(
      std::span<const cv::Point2f> pts, int i0, int i1, float length, float& turn) const;
  /// Arcs of `polarity` lying within band x 1.5 inlier_px of e join group_.
  void complete_group(const Ellipse& e, int polarity, double band = 1.0);
  void group_and_fit(std::vector<Ellipse>& found, EllipseStats& st);
  void propose(const Ellipse& e);
  void refine_small(const cv::Mat& src, const cv::Mat* point_map, std::vector<Ellipse>& found,
                    EllipseStats& st);
  /// Step 6's checks of e against the group's points (and their edge normals, empty if the
  /// gradient check is off); fills e's coverage, support and the two photograph measures.
  bool validate_candidate(std::span<const cv::Point2f> pts, std::span<const cv::Point2f> normals,
                          Ellipse* e) const;
  /// All points (and edge normals) of the arcs in group into fit_pts_ (fit_nrm_).
  void gather_group(std::span<const int> group);
  bool uses_gradient_check() const { return params_.max_gradient_deviation < 1.0; }
  /// The unit normal of the edge at input pixel q, in output coordinates: the image gradient,
  /// carried through the point map's local Jacobian if there is one (a gradient is a covector:
  /// it maps by J^-T). Zero where the gradient or the map degenerates.
  cv::Point2f edge_normal(const cv::Point& q) const;
  /// Step 7's dark bands (EllipseParams::refine_dark_band_scale) into found.
  void dark_bands(const cv::Mat* point_map, std::vector<Ellipse>& found);
  /// The bands of one mask (components holding a pixel of seeds, if given; fitted to their
  /// pixels that are also set in `pixels`, if given) into found.
  void fit_bands(const cv::Mat& mask, const cv::Mat* seeds, const cv::Mat* pixels,
                 const cv::Mat* point_map, std::vector<Ellipse>& found);
  /// Up to n regions (input pixels) from pad-keyed proposals, not covered by regions.
  void propose_pad_blobs(const cv::Mat& src, int n, std::vector<cv::Rect>& regions);
  /// Steps 1-6 on gray into found_ (false for an image too small to hold an ellipse).
  bool first_pass(const cv::Mat& gray, EllipseStats& st, const cv::Mat* point_map);
  /// detect (second_pass true: step 7 too) and detect_first_pass.
  std::vector<Ellipse> run_passes(const cv::Mat& gray, EllipseStats* stats,
                                  const cv::Mat* point_map, bool second_pass);
  /// Step 8 on found_.
  std::vector<Ellipse> suppress_duplicates(EllipseStats& st) const;

  EllipseParams params_;
  // Per-frame buffers, kept between frames to avoid allocations.
  cv::Mat gray8_, blurred_, dx_, dy_, padded_;
  std::vector<int> hist_;
  std::vector<uint8_t*> stack_;
  std::vector<cv::Point> raw_pts_;
  std::vector<cv::Point2f> pts_;
  std::vector<Contour> contours_;
  std::vector<int> verts_;
  std::vector<cv::Point2f> arc_pts_;
  std::vector<cv::Point2f> arc_nrm_;  ///< unit edge normal per arc_pts_ entry (gradient check on)
  const cv::Mat* cur_map_ = nullptr;  ///< this pass's point map (null: identity)
  std::vector<Arc> arcs_;
  std::vector<int> by_start_x_;
  std::vector<char> used_;
  /// Start point and polarity of every arc (arcs_ order): what complete_group tests first.
  struct ArcStart {
    float x, y;
    int polarity;
  };
  std::vector<ArcStart> arc_starts_;
  std::vector<int> group_;
  std::vector<cv::Point2f> fit_pts_;
  std::vector<cv::Point2f> fit_nrm_;
  /// Two-arc fits of one frame, by arc pair: open addressing in a table kept across frames (a
  /// new frame bumps the generation instead of freeing entries; no allocation per entry).
  struct PairFitCache {
    struct Slot {
      uint64_t key = 0;
      uint32_t gen = 0;  ///< the entry is live iff gen equals the cache's
      std::optional<Ellipse> fit;
    };
    std::vector<Slot> slots;
    uint32_t gen = 1;
    size_t count = 0;
    void clear();
    /// The entry of key, and whether it was just inserted (its fit then still to be set).
    std::pair<std::optional<Ellipse>*, bool> find_or_insert(uint64_t key);
  };
  PairFitCache pair_fits_;
  std::vector<Proposal> proposals_;
  /// The frame's ellipses before step 8, and what step 7 needs of the frame between
  /// detect_first_pass and detect_second_pass (empty source: no second pass pending).
  std::vector<Ellipse> found_;
  cv::Mat pass_src_;
  int blob_regions_ = 0;  ///< for this second pass (detect_second_pass)
  cv::Mat integral_;      ///< propose_pad_blobs' integral image
  const cv::Mat* pass_map_ = nullptr;
  // Second pass: its own detector (second pass off) and buffers.
  std::unique_ptr<EllipseDetector> fine_;
  cv::Mat roi_up_, roi_map_;
  double dark_level_ = 0;  ///< the dark loops' black-hat level (Otsu, at least the minimum)
  cv::Mat dark_low_;       ///< the black-hat above half that level
  cv::Mat dark_joined_;    ///< dark_low_ dilated 3 x 3 (its pieces joined across 1-2 px)
  cv::Mat dark_bh_, dark_mask_, dark_labels_, dark_stats_,
      dark_centroids_;  ///< step 7's dark loops (scratch)
};

/// One-shot convenience wrapper around EllipseDetector (allocates its buffers each call).
std::vector<Ellipse> detect_ellipses(const cv::Mat& gray, const EllipseParams& params = {},
                                     EllipseStats* stats = nullptr,
                                     const cv::Mat* point_map = nullptr);

}  // namespace alight
