// Ellipse detection by edge grouping (Nguyen et al. 2009) as modified in the paper
// (approach-and-landing.md sec. 4.1): Douglas-Peucker line segmentation and ElliFit fitting.
#include "alight/ellipse/detector.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "alight/ellipse/edges.h"
#include "alight/ellipse/ellifit.h"
#include "arc_link.h"

namespace alight {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point& t) {
  const auto now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - t).count();
  t = now;
  return ms;
}

constexpr double kTwoPi = 6.283185307179586;

using arc_link::cross;
using arc_link::norm;
using arc_link::turn_angle;
inline cv::Point2f unit(const cv::Point2f& a) {
  const float n = norm(a);
  return n > 1e-9f ? a * (1.0f / n) : cv::Point2f(0, 0);
}

// Fitting a group uses at most this many points; validation uses all of them.
constexpr int kMaxGrowFitPoints = 96;
constexpr int kMaxFinalFitPoints = 480;

}  // namespace

std::string EllipseParams::validate() const {
  if (blur_ksize < 0 || (blur_ksize > 1 && blur_ksize % 2 == 0))
    return fmt::format("blur_ksize must be 0, 1 or odd, got {}", blur_ksize);
  if (blur_ksize > 1 && !(blur_sigma > 0)) return "blur_sigma must be > 0";
  if (canny_high < 0) return "canny_high must be >= 0 (0 = adaptive)";
  if (!(canny_low_ratio > 0 && canny_low_ratio <= 1)) return "canny_low_ratio must be in (0, 1]";
  if (!(canny_min_high > 0)) return "canny_min_high must be > 0";
  if (canny_noise_factor < 0) return "canny_noise_factor must be >= 0";
  if (min_contour_px < 2) return "min_contour_px must be >= 2";
  if (!(dp_epsilon_px > 0)) return "dp_epsilon_px must be > 0";
  if (!(max_turn_deg > 0 && max_turn_deg < 180)) return "max_turn_deg must be in (0, 180)";
  if (short_segment_px < 0) return "short_segment_px must be >= 0";
  if (!(max_length_ratio >= 1)) return "max_length_ratio must be >= 1";
  if (!(single_arc_min_px >= 0)) return "single_arc_min_px must be >= 0 (0 = off)";
  if (!(single_arc_min_sagitta_px > 0)) return "single_arc_min_sagitta_px must be > 0";
  if (!(single_arc_max_rms_px > 0)) return "single_arc_max_rms_px must be > 0";
  if (group_max_gap_px < 0) return "group_max_gap_px must be >= 0";
  if (!(group_max_turn_deg >= 0 && group_max_turn_deg < 180))
    return "group_max_turn_deg must be in [0, 180)";
  if (!(group_back_turn_deg >= 0 && group_back_turn_deg < 90))
    return "group_back_turn_deg must be in [0, 90)";
  if (!(group_end_uncertainty_px >= 0)) return "group_end_uncertainty_px must be >= 0";
  if (!(completion_loose_band == 0 || completion_loose_band >= 1))
    return "completion_loose_band must be 0 (off) or >= 1";
  if (!(refine_completion_loose_band == 0 || refine_completion_loose_band >= 1))
    return "refine_completion_loose_band must be 0 (off) or >= 1";
  if (!(completion_loose_min_arc_px >= 0)) return "completion_loose_min_arc_px must be >= 0";
  if (!(completion_loose_min_chain_px >= 0)) return "completion_loose_min_chain_px must be >= 0";
  if (!(completion_loose_max_residual > 0)) return "completion_loose_max_residual must be > 0";
  if (!(max_residual > 0)) return "max_residual must be > 0";
  if (!(max_rms_px > 0)) return "max_rms_px must be > 0";
  if (!(inlier_px > 0)) return "inlier_px must be > 0";
  if (!(min_coverage >= 0 && min_coverage <= 1)) return "min_coverage must be in [0, 1]";
  if (min_support_ratio < 0) return "min_support_ratio must be >= 0";
  if (!(min_semi_minor_px > 0)) return "min_semi_minor_px must be > 0";
  if (!(max_axis_ratio >= 1)) return "max_axis_ratio must be >= 1";
  if (!(min_normal_coverage >= 0 && min_normal_coverage <= 1))
    return "min_normal_coverage must be in [0, 1]";
  if (!(max_gradient_deviation >= 0 && max_gradient_deviation <= 1))
    return "max_gradient_deviation must be in [0, 1] (1 = off)";
  if (!(partial_min_coverage >= 0 && partial_min_coverage <= 1))
    return "partial_min_coverage must be in [0, 1]";
  if (!(partial_max_residual >= 0)) return "partial_max_residual must be >= 0";
  if (!(partial_max_gradient_deviation >= 0 && partial_max_gradient_deviation <= 1))
    return "partial_max_gradient_deviation must be in [0, 1]";
  if (refine_upsample < 0 || refine_upsample > 4) return "refine_upsample must be in [0, 4]";
  if (!(refine_max_b_px >= 0)) return "refine_max_b_px must be >= 0";
  if (refine_max_regions < 0) return "refine_max_regions must be >= 0";
  if (!(refine_dark_loop_min_contrast >= 0)) return "refine_dark_loop_min_contrast must be >= 0";
  if (!(refine_dark_band_scale >= 0 && refine_dark_band_scale <= 4))
    return "refine_dark_band_scale must be in [0, 4]";
  if (!(nms_relative >= 0)) return "nms_relative must be >= 0";
  return {};
}

EllipseDetector::EllipseDetector(EllipseParams params) : params_(std::move(params)) {
  assert(params_.validate().empty());
}

cv::Mat EllipseDetector::edges() const {
  if (padded_.empty()) return {};
  cv::Mat e = padded_(cv::Rect(1, 1, padded_.cols - 2, padded_.rows - 2)) != 0;
  return e;
}

std::vector<std::pair<std::vector<cv::Point2f>, int>> EllipseDetector::arcs() const {
  std::vector<std::pair<std::vector<cv::Point2f>, int>> out;
  for (const Arc& a : arcs_)
    out.emplace_back(std::vector<cv::Point2f>(arc_pts_.begin() + a.begin, arc_pts_.begin() + a.end),
                     a.polarity);
  return out;
}

// Step 1: Canny on Sobel gradients of the (optionally blurred) image. Adaptive high threshold:
// max(canny_min_high, canny_noise_factor * median of |dx|+|dy|), so flat, noisy or dark images
// get a threshold above their noise and texture level, and low-contrast ones a low one.
void EllipseDetector::detect_edges(const cv::Mat& gray, EllipseStats& st) {
  const cv::Mat* src = &gray;
  if (gray.channels() != 1 || gray.depth() != CV_8U) {
    cv::Mat tmp = gray;
    if (gray.channels() == 3) cv::cvtColor(gray, tmp, cv::COLOR_BGR2GRAY);
    if (gray.channels() == 4) cv::cvtColor(gray, tmp, cv::COLOR_BGRA2GRAY);
    if (tmp.depth() == CV_16U)
      tmp.convertTo(gray8_, CV_8U, 1.0 / 256.0);
    else if (tmp.depth() != CV_8U)
      tmp.convertTo(gray8_, CV_8U);
    else
      gray8_ = tmp;
    src = &gray8_;
  }
  if (params_.blur_ksize > 1) {
    cv::GaussianBlur(*src, blurred_, cv::Size(params_.blur_ksize, params_.blur_ksize),
                     params_.blur_sigma, params_.blur_sigma, cv::BORDER_REPLICATE);
    src = &blurred_;
  }
  cv::spatialGradient(*src, dx_, dy_, 3, cv::BORDER_REPLICATE);

  double high = params_.canny_high;
  if (high <= 0) {
    const int median = median_gradient(dx_, dy_, hist_);
    high = std::max(params_.canny_min_high, params_.canny_noise_factor * median);
  }
  const double low = params_.canny_low_ratio * high;
  st.canny_low = low;
  st.canny_high = high;
  st.edge_pixels = canny_padded(dx_, dy_, int(low), int(high), padded_, stack_);
}

// Step 4 for one contour: splits its Douglas-Peucker polyline where one of the paper's three
// conditions fails (curvature sign, neighbouring lengths, tangent angle) and keeps the convex
// arcs of two or more segments (one segment is a straight line, unless single_segment_arc says
// it is an arc).
void EllipseDetector::segment_curves(std::span<const cv::Point2f> pts,
                                     std::span<const cv::Point> raw, std::span<const int> verts,
                                     bool closed) {
  const int n = int(pts.size());
  const int m = int(verts.size());
  if (m < 3) return;
  const float max_turn = float(params_.max_turn_deg * M_PI / 180.0);
  const float ratio = float(params_.max_length_ratio);
  const float short_len = float(params_.short_segment_px);

  // Unrolled vertex list: indices into pts, possibly >= n for a closed contour (read mod n).
  thread_local std::vector<int> u;
  thread_local std::vector<cv::Point2f> seg;
  thread_local std::vector<float> len;
  thread_local std::vector<float> turn;
  auto build = [&](int start, bool cyclic) {
    u.clear();
    const int count = cyclic ? m + 1 : m;
    for (int k = 0; k < count; ++k) {
      const int i = (start + k) % m;
      u.push_back(verts[i] + ((cyclic && start + k >= m) ? n : 0));
    }
    const int s = int(u.size()) - 1;
    seg.resize(s);
    len.resize(s);
    for (int k = 0; k < s; ++k) {
      seg[k] = pts[u[k + 1] % n] - pts[u[k] % n];
      len[k] = norm(seg[k]);
    }
    turn.assign(u.size(), 0.f);
    for (int k = 1; k < s; ++k) turn[k] = turn_angle(seg[k - 1], seg[k]);
  };
  // The "angle" condition. A smooth curve simplified with accuracy eps has radius R >= L^2/(8 eps)
  // on a segment of length L, so it turns by at most about 8 eps / L between segments of length
  // L: larger turns are corners (e.g. where a straight edge meets an ellipse, convex as a whole).
  // Turns between two short segments never split (small ellipses are coarse polygons).
  const float curv_k = float(params_.turn_curvature_factor * 8.0 * params_.dp_epsilon_px);
  auto turn_limit = [&](float l0, float l1) {
    if (std::max(l0, l1) <= short_len) return float(M_PI);
    return std::min(max_turn, curv_k / std::sqrt(std::max(l0 * l1, 1e-6f)));
  };
  auto breaks = [&](int k) {  // conditions that split at vertex k regardless of the arc's sign
    const float l0 = len[k - 1], l1 = len[k];
    if (std::fabs(turn[k]) > turn_limit(l0, l1)) return true;
    if (std::max(l0, l1) > ratio * std::max(std::min(l0, l1), 1e-3f)) return true;
    return false;
  };

  int start = 0;
  bool cyclic = false;
  if (closed) {
    // Find a vertex where the loop must be split; without one the loop is a single arc.
    build(0, false);
    seg.push_back(pts[verts[0]] - pts[verts[m - 1]]);
    len.push_back(norm(seg.back()));
    // turn at vertex k between seg[k-1] and seg[k], cyclically.
    const int s = m;  // segments in the loop
    int split = -1;
    for (int k = 0; k < s && split < 0; ++k) {
      const int kp = (k + s - 1) % s;
      const float tk = turn_angle(seg[kp], seg[k]);
      const float tp = turn_angle(seg[(kp + s - 1) % s], seg[kp]);
      const float l0 = len[kp], l1 = len[k];
      if (std::fabs(tk) > turn_limit(l0, l1) ||
          std::max(l0, l1) > ratio * std::max(std::min(l0, l1), 1e-3f) || (tk > 0) != (tp > 0))
        split = k;
    }
    if (split < 0) {
      build(0, true);
      add_arc(pts, raw, u, len, turn, 0, int(u.size()) - 1, true);
      return;
    }
    start = split;
    cyclic = true;
  }
  build(start, cyclic);
  const int last = int(u.size()) - 1;
  int a0 = 0;
  int sign = 0;
  for (int k = 1; k < last; ++k) {
    const int sk = turn[k] > 0 ? 1 : -1;
    if (breaks(k) || (sign != 0 && sk != sign)) {
      add_arc(pts, raw, u, len, turn, a0, k, false);
      a0 = k;
      sign = 0;
    } else {
      sign = sk;
    }
  }
  add_arc(pts, raw, u, len, turn, a0, last, false);
}

// Edge polarity of the raw contour points i0..i1 (indices mod n, in traversal order): the sign of
// tangent x gradient, i.e. on which side of the curve the image is brighter.
int EllipseDetector::arc_polarity(std::span<const cv::Point> raw, int i0, int i1) const {
  const int n = int(raw.size());
  int pos = 0, count = 0;
  const int step = std::max(1, (i1 - i0) / 24);
  for (int i = i0 + 1; i < i1; i += step) {
    const cv::Point a = raw[(i - 1) % n], b = raw[(i + 1) % n], p = raw[i % n];
    const int gx = dx_.at<int16_t>(p.y, p.x), gy = dy_.at<int16_t>(p.y, p.x);
    const int c = (b.x - a.x) * gy - (b.y - a.y) * gx;
    pos += c > 0;
    count += c != 0;
  }
  if (count == 0) return 0;
  if (pos >= 0.75 * count) return 1;
  if (pos <= 0.25 * count) return -1;
  return 0;
}

// EllipseParams::single_arc_min_px: whether the points pts[i0..i1] (indices mod pts.size()) of
// one Douglas-Peucker segment of the given chord length lie on an arc rather than a line. The
// offsets from the chord are fitted by least squares with s * 4 t (1 - t) (t in [0, 1] along the
// chord: a parabola through both ends, which is the circle of sagitta s to second order). If it
// is one, turn is set to the signed turning of the circle through the ends with that sagitta
// (8 s / L, its end tangents rotated by -+4 s / L from the chord) and the start and end tangents
// are returned.
std::optional<std::pair<cv::Point2f, cv::Point2f>> EllipseDetector::single_segment_arc(
    std::span<const cv::Point2f> pts, int i0, int i1, float length, float& turn) const {
  const EllipseParams& p = params_;
  if (!(p.single_arc_min_px > 0) || length < p.single_arc_min_px) return std::nullopt;
  const int n = int(pts.size());
  const int count = i1 - i0 + 1;
  if (count < 8) return std::nullopt;
  const cv::Point2f a = pts[i0 % n];
  const cv::Point2f d = unit(pts[i1 % n] - a), nrm(-d.y, d.x);
  auto offset = [&](int i, double& basis) {
    const cv::Point2f q = pts[i % n] - a;
    const double t = q.dot(d) / length;
    basis = 4 * t * (1 - t);
    return double(q.dot(nrm));
  };
  double sxy = 0, sxx = 0;
  for (int i = i0; i <= i1; ++i) {
    double basis;
    const double off = offset(i, basis);
    sxy += basis * off;
    sxx += basis * basis;
  }
  if (!(sxx > 0)) return std::nullopt;
  const double sag = sxy / sxx;  // > 0: bulging toward nrm
  if (std::fabs(sag) < p.single_arc_min_sagitta_px) return std::nullopt;
  double sum_r2 = 0;
  for (int i = i0; i <= i1; ++i) {
    double basis;
    const double r = offset(i, basis) - sag * basis;
    sum_r2 += r * r;
  }
  if (std::sqrt(sum_r2 / count) > p.single_arc_max_rms_px) return std::nullopt;
  // Bulging toward nrm, the curve starts turned toward it by half the turn and ends turned away:
  // it turns from nrm's side back across the chord (negative turn_angle).
  const float half = float(4.0 * sag / length);
  turn = -2 * half;
  const float c = std::cos(half), s = std::sin(half);
  return std::pair{cv::Point2f(c * d.x - s * d.y, s * d.x + c * d.y),
                   cv::Point2f(c * d.x + s * d.y, -s * d.x + c * d.y)};
}

void EllipseDetector::add_arc(std::span<const cv::Point2f> pts, std::span<const cv::Point> raw,
                              std::span<const int> u, std::span<const float> seg_len,
                              std::span<const float> turn, int first, int last, bool closed) {
  const int n = int(pts.size());
  float total = 0, length = seg_len[first];
  // A single segment is a straight line, unless it is long and its points bulge like an arc.
  std::optional<std::pair<cv::Point2f, cv::Point2f>> single_tangents;
  if (last - first < 2) {
    if (closed || last - first < 1) return;
    single_tangents = single_segment_arc(pts, u[first], u[last], length, total);
    if (!single_tangents) return;
  }
  for (int k = first + 1; k < last; ++k) {
    total += turn[k];
    length += seg_len[k];
  }
  if (closed)
    total += turn_angle(pts[u[last] % n] - pts[u[last - 1] % n],
                        pts[u[first + 1] % n] - pts[u[first] % n]);
  if (std::fabs(total) < 0.1f) return;  // practically straight

  Arc arc;
  arc.begin = int(arc_pts_.size());
  const int i0 = u[first], i1 = u[last];
  for (int i = i0; i <= i1 - (closed ? 1 : 0); ++i) arc_pts_.push_back(pts[i % n]);
  arc.end = int(arc_pts_.size());
  if (uses_gradient_check())
    for (int i = i0; i <= i1 - (closed ? 1 : 0); ++i) arc_nrm_.push_back(edge_normal(raw[i % n]));
  cv::Point2f t0 =
      single_tangents ? single_tangents->first : unit(pts[u[first + 1] % n] - pts[u[first] % n]);
  cv::Point2f t1 =
      single_tangents ? single_tangents->second : unit(pts[u[last] % n] - pts[u[last - 1] % n]);
  cv::Point2f p0 = pts[i0 % n], p1 = pts[i1 % n];
  int polarity = arc_polarity(raw, i0, i1);
  if (total < 0) {
    polarity = -polarity;  // orient every arc to turn positively (clockwise on screen, y down)
    std::reverse(arc_pts_.begin() + arc.begin, arc_pts_.end());
    if (uses_gradient_check()) std::reverse(arc_nrm_.begin() + arc.begin, arc_nrm_.end());
    std::swap(p0, p1);
    const cv::Point2f t = t0;
    t0 = -t1;
    t1 = -t;
    total = -total;
  }
  int x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
  for (int i = i0; i <= i1; ++i) {
    const cv::Point& q = raw[i % n];
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  }
  arc.raw_box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  arc.p0 = p0;
  arc.p1 = p1;
  arc.t0 = t0;
  arc.t1 = t1;
  arc.turn = closed ? float(kTwoPi) : total;
  arc.length = length;
  arc.polarity = polarity;
  arcs_.push_back(arc);
}

cv::Point2f EllipseDetector::edge_normal(const cv::Point& q) const {
  const float gx = dx_.at<int16_t>(q.y, q.x), gy = dy_.at<int16_t>(q.y, q.x);
  float nx = gx, ny = gy;
  if (cur_map_) {
    // J = d(output)/d(input) by differences of the map's neighbours (one-sided at its border).
    const cv::Mat& m = *cur_map_;
    const int x0 = std::max(q.x - 1, 0), x1 = std::min(q.x + 1, m.cols - 1);
    const int y0 = std::max(q.y - 1, 0), y1 = std::min(q.y + 1, m.rows - 1);
    if (x1 == x0 || y1 == y0) return {0.0f, 0.0f};
    const cv::Point2f jx =
        (m.at<cv::Point2f>(q.y, x1) - m.at<cv::Point2f>(q.y, x0)) / float(x1 - x0);
    const cv::Point2f jy =
        (m.at<cv::Point2f>(y1, q.x) - m.at<cv::Point2f>(y0, q.x)) / float(y1 - y0);
    const float det = jx.x * jy.y - jy.x * jx.y;
    if (!(std::fabs(det) > 1e-12f)) return {0.0f, 0.0f};
    // J^-T g (the adjugate's transpose times g, over det).
    nx = (jy.y * gx - jx.y * gy) / det;
    ny = (-jy.x * gx + jx.x * gy) / det;
  }
  const float g = std::sqrt(nx * nx + ny * ny);
  return g > 0 ? cv::Point2f(nx / g, ny / g) : cv::Point2f(0.0f, 0.0f);
}

void EllipseDetector::gather_group(std::span<const int> group) {
  fit_pts_.clear();
  fit_nrm_.clear();
  for (int g : group) {
    const Arc& a = arcs_[g];
    fit_pts_.insert(fit_pts_.end(), arc_pts_.begin() + a.begin, arc_pts_.begin() + a.end);
    if (uses_gradient_check())
      fit_nrm_.insert(fit_nrm_.end(), arc_nrm_.begin() + a.begin, arc_nrm_.begin() + a.end);
  }
}

bool EllipseDetector::validate_candidate(std::span<const cv::Point2f> pts,
                                         std::span<const cv::Point2f> normals, Ellipse* e) const {
  const EllipseParams& p = params_;
  if (!(e->residual < p.max_residual)) return false;
  if (e->residual * std::sqrt(e->a * e->b) > p.max_rms_px) return false;
  if (e->b < p.min_semi_minor_px || e->a > p.max_axis_ratio * e->b) return false;
  int support = 0;
  double normal_coverage = 0.0;
  e->coverage = ellipse_coverage(*e, pts, p.inlier_px, &support, 36,
                                 p.min_normal_coverage > 0 || uses_gradient_check()
                                     ? &normal_coverage
                                     : nullptr);  // also for the partial-outline rule
  e->support = support;
  e->normal_coverage = normal_coverage;
  // Below the lowest coverage any rule accepts, the gradient check need not run.
  const double lowest_coverage =
      uses_gradient_check() ? std::min(p.min_coverage, p.partial_min_coverage) : p.min_coverage;
  if (e->coverage < lowest_coverage) return false;
  if (support < p.min_support_ratio * e->perimeter() * e->coverage) return false;
  if (uses_gradient_check()) {
    e->gradient_deviation = gradient_deviation(*e, pts, normals, p.inlier_px);
    if (e->gradient_deviation > p.max_gradient_deviation) return false;
  }
  // A partial outline with strong evidence (a tight fit whose edges run along it) passes with
  // less coverage (photograph mode only: it needs the gradient check).
  const bool strong_partial = uses_gradient_check() && e->coverage >= p.partial_min_coverage &&
                              normal_coverage >= p.partial_min_coverage &&
                              e->residual < p.partial_max_residual &&
                              e->gradient_deviation <= p.partial_max_gradient_deviation;
  if (e->coverage < p.min_coverage && !strong_partial) return false;
  if (normal_coverage < p.min_normal_coverage && !strong_partial) return false;
  return true;
}

// Steps 5 and 6: grows groups of arcs from the longest ones, forward from the last arc's end and
// backward from the first arc's start, accepting a neighbour if the end points are close, the
// tangents agree, the group stays convex (turning below a full turn) and ElliFit on the union
// still has rho below the threshold; then validates each group's ellipse.
void EllipseDetector::PairFitCache::clear() {
  count = 0;
  if (++gen == 0) {  // wrapped: forget every slot once
    for (Slot& sl : slots) sl.gen = 0;
    gen = 1;
  }
}

std::pair<std::optional<Ellipse>*, bool> EllipseDetector::PairFitCache::find_or_insert(
    uint64_t key) {
  if (2 * (count + 1) > slots.size()) {  // keep the load at most 1/2: rehash the live entries
    std::vector<Slot> old = std::move(slots);
    slots.assign(std::max<size_t>(1024, 2 * old.size()), Slot{});
    count = 0;
    for (Slot& sl : old)
      if (sl.gen == gen) *find_or_insert(sl.key).first = std::move(sl.fit);
  }
  const size_t mask = slots.size() - 1;  // a power of two
  for (size_t i = (key * 0x9E3779B97F4A7C15ull) >> 32 & mask;; i = (i + 1) & mask) {
    Slot& sl = slots[i];
    if (sl.gen != gen) {
      sl.key = key;
      sl.gen = gen;
      sl.fit.reset();
      ++count;
      return {&sl.fit, true};
    }
    if (sl.key == key) return {&sl.fit, false};
  }
}

void EllipseDetector::group_and_fit(std::vector<Ellipse>& found, EllipseStats& st) {
  const EllipseParams& p = params_;
  const int na = int(arcs_.size());
  std::vector<int> order(na);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int i, int j) { return arcs_[i].length > arcs_[j].length; });
  by_start_x_.resize(na);
  std::iota(by_start_x_.begin(), by_start_x_.end(), 0);
  std::sort(by_start_x_.begin(), by_start_x_.end(),
            [&](int i, int j) { return arcs_[i].p0.x < arcs_[j].p0.x; });
  std::vector<int> by_end_x(na);
  std::iota(by_end_x.begin(), by_end_x.end(), 0);
  std::sort(by_end_x.begin(), by_end_x.end(),
            [&](int i, int j) { return arcs_[i].p1.x < arcs_[j].p1.x; });
  // The arcs' start (end) points in by_start_x_ (by_end_x) order, with what the neighbour scan
  // below tests first: the scan then reads one contiguous array instead of each arc's record.
  struct EndPoint {
    float x, y;
    int arc, polarity;
  };
  thread_local std::vector<EndPoint> starts, ends;
  starts.resize(na);
  ends.resize(na);
  for (int k = 0; k < na; ++k) {
    const Arc& s = arcs_[by_start_x_[k]];
    starts[k] = {s.p0.x, s.p0.y, by_start_x_[k], s.polarity};
    const Arc& e = arcs_[by_end_x[k]];
    ends[k] = {e.p1.x, e.p1.y, by_end_x[k], e.polarity};
  }
  arc_starts_.resize(na);
  for (int k = 0; k < na; ++k) arc_starts_[k] = {arcs_[k].p0.x, arcs_[k].p0.y, arcs_[k].polarity};
  used_.assign(na, 0);
  pair_fits_.clear();
  thread_local std::vector<int> near;  // positions in starts / ends (the neighbour scan)
  near.resize(na);

  const float gap_max = float(p.group_max_gap_px);
  const float turn_max = float(p.group_max_turn_deg * M_PI / 180.0);
  const float back_max = float(p.group_back_turn_deg * M_PI / 180.0);
  const float full_turn = float(kTwoPi + 0.6);

  auto gather = [&](std::span<const int> group, int extra, int max_pts) {
    fit_pts_.clear();
    int total = extra >= 0 ? arcs_[extra].end - arcs_[extra].begin : 0;
    for (int g : group) total += arcs_[g].end - arcs_[g].begin;
    const int stride = std::max(1, (total + max_pts - 1) / max_pts);
    int phase = 0;
    auto add = [&](const Arc& a) {
      for (int i = a.begin + phase; i < a.end; i += stride) fit_pts_.push_back(arc_pts_[i]);
      phase = (phase + stride - (a.end - a.begin) % stride) % stride;
    };
    for (int g : group) add(arcs_[g]);
    if (extra >= 0) add(arcs_[extra]);
  };
  // (Growth and completion fits only ever pass fit_ok or are dropped: ellifit_within skips the
  // conic conversion of those that clearly fail it.)
  auto fit_ok = [&](const std::optional<Ellipse>& e) {
    return e && e->residual < p.max_residual && e->residual * std::sqrt(e->a * e->b) < p.max_rms_px;
  };
  // RMS Sampson distance of (about 24 of) an arc's points to e [px]; infinite for an empty arc.
  auto arc_rms = [&](const Ellipse& e, const Arc& a) {
    const int step = std::max(1, (a.end - a.begin) / 24);
    double sum = 0;
    int cnt = 0;
    const SampsonDistance dist(e);
    for (int i = a.begin; i < a.end; i += step, ++cnt) {
      const double d = dist(arc_pts_[i].x, arc_pts_[i].y);
      sum += d * d;
    }
    return cnt > 0 ? std::sqrt(sum / cnt) : std::numeric_limits<double>::infinity();
  };
  // The new arc itself must lie on the group's ellipse (not only the average of all points).
  auto arc_fits = [&](const Ellipse& e, const Arc& a) { return arc_rms(e, a) <= p.max_rms_px; };
  // Link from arc i's end to arc j's start: the cost, or < 0 if not linkable.
  const arc_link::Limits limits{gap_max, turn_max, back_max, float(p.group_end_uncertainty_px)};
  auto link_cost = [&](const Arc& ai, const Arc& aj) -> float {
    if (ai.polarity != aj.polarity) return -1;  // one boundary has one edge polarity
    return arc_link::cost(ai.p1, ai.t1, aj.p0, aj.t0, limits);
  };

  // The loose round of the ellipse-guided completion (EllipseParams::completion_loose_band):
  // the arcs within the wider band around hyp join the group one at a time, nearest first; each
  // stays only if it is long enough, the union still fits tightly and every arc joined so lies on
  // the union's ellipse. True if any joined.
  auto chain_length = [&] {
    double length = 0;
    for (int g : group_) length += arcs_[g].length;
    return length;
  };
  thread_local std::vector<std::pair<double, int>> loose;  // (RMS distance to hyp, arc)
  auto loose_complete = [&](const Ellipse& hyp, int polarity) {
    const size_t before = group_.size();
    complete_group(hyp, polarity, p.completion_loose_band);
    loose.clear();
    for (size_t g = before; g < group_.size(); ++g) {
      const Arc& a = arcs_[group_[g]];
      if (a.length >= p.completion_loose_min_arc_px) loose.emplace_back(arc_rms(hyp, a), group_[g]);
    }
    group_.resize(before);
    std::sort(loose.begin(), loose.end());
    for (const auto& [d2, k] : loose) {
      group_.push_back(k);
      gather(group_, -1, kMaxGrowFitPoints);
      ++st.fits;
      const auto u = ellifit_within(fit_pts_, p.completion_loose_max_residual, p.max_rms_px);
      bool ok = fit_ok(u) && u->residual < p.completion_loose_max_residual;
      for (size_t g = before; ok && g < group_.size(); ++g) ok = arc_fits(*u, arcs_[group_[g]]);
      if (!ok) group_.pop_back();
    }
    return group_.size() > before;
  };

  struct Cand {
    float cost;
    int arc;
  };
  std::vector<Cand> cands;
  for (int seed : order) {
    if (used_[seed]) continue;
    group_.assign(1, seed);
    float group_turn = arcs_[seed].turn;
    const bool seed_closed = arcs_[seed].turn >= float(kTwoPi) - 1e-3f;
    // Forward (dir = 0) and backward (dir = 1) growth.
    for (int dir = 0; dir < 2 && !seed_closed; ++dir) {
      for (int step = 0; step < 12 && group_turn < full_turn; ++step) {
        const Arc& tip = dir == 0 ? arcs_[group_.back()] : arcs_[group_.front()];
        const cv::Point2f q = dir == 0 ? tip.p1 : tip.p0;
        const std::vector<EndPoint>& idx = dir == 0 ? starts : ends;
        auto lo = std::lower_bound(idx.begin(), idx.end(), q.x - gap_max,
                                   [](const EndPoint& ep, float x) { return ep.x < x; });
        cands.clear();
        // Cheap rejections first (each implies link_cost < 0 or a skip below), without branches:
        // the end points of the x strip that also pass the y window and the polarity, in order.
        int n_near = 0;
        for (auto it = lo; it != idx.end() && !(it->x > q.x + gap_max); ++it) {
          near[n_near] = int(it - idx.begin());
          n_near += int(!(std::fabs(it->y - q.y) > gap_max)) & int(it->polarity == tip.polarity);
        }
        for (int k = 0; k < n_near; ++k) {
          const auto it = idx.begin() + near[k];
          const int j = it->arc;
          if (used_[j] || std::find(group_.begin(), group_.end(), j) != group_.end()) continue;
          const Arc& aj = arcs_[j];
          if (group_turn + aj.turn > full_turn) continue;
          const float c = dir == 0 ? link_cost(tip, aj) : link_cost(aj, tip);
          if (c >= 0) cands.push_back({c, j});
        }
        if (cands.empty()) break;
        std::sort(cands.begin(), cands.end(),
                  [](const Cand& x, const Cand& y) { return x.cost < y.cost; });
        bool grown = false;
        for (size_t c = 0; c < cands.size() && c < 3 && !grown; ++c) {
          // A two-arc fit is the same whichever arc seeds the group (arcs of groups that fail
          // validation seed again later): fitted once per pair and frame.
          std::optional<Ellipse> e;
          if (group_.size() == 1) {
            const int lo_arc = std::min(group_[0], cands[c].arc);
            const int hi_arc = std::max(group_[0], cands[c].arc);
            const uint64_t key = (uint64_t(uint32_t(lo_arc)) << 32) | uint32_t(hi_arc);
            auto [fit, inserted] = pair_fits_.find_or_insert(key);
            if (inserted) {
              gather(group_, cands[c].arc, kMaxGrowFitPoints);
              ++st.fits;
              *fit = ellifit_within(fit_pts_, p.max_residual, p.max_rms_px);
            }
            e = *fit;
          } else {
            gather(group_, cands[c].arc, kMaxGrowFitPoints);
            ++st.fits;
            e = ellifit_within(fit_pts_, p.max_residual, p.max_rms_px);
          }
          if (fit_ok(e) && arc_fits(*e, arcs_[cands[c].arc])) {
            if (dir == 0)
              group_.push_back(cands[c].arc);
            else
              group_.insert(group_.begin(), cands[c].arc);
            group_turn += arcs_[cands[c].arc].turn;
            grown = true;
          }
        }
        if (!grown) break;
      }
    }
    ++st.groups;
    // Ellipse-guided completion: once the chain turns through a quarter of an ellipse its fit is
    // a usable hypothesis; arcs of the same polarity lying on it join (pieces separated by gaps
    // larger than group_max_gap_px, e.g. where a line crosses the ellipse at a shallow angle).
    // Where that joins nothing in the first round, a chain turning less than half a turn tries
    // the wider band (completion_loose_band) around its ellipse, then around its circle.
    if (group_turn >= 0.5 * M_PI && !seed_closed) {
      for (int round = 0; round < 2; ++round) {
        gather(group_, -1, kMaxGrowFitPoints);
        ++st.fits;
        const auto e = ellifit_within(fit_pts_, p.max_residual, p.max_rms_px);
        if (!fit_ok(e)) break;
        const size_t before = group_.size();
        complete_group(*e, arcs_[seed].polarity);
        if (group_.size() == before && round == 0 && p.completion_loose_band > 0 &&
            group_turn < float(M_PI) && chain_length() >= p.completion_loose_min_chain_px &&
            !loose_complete(*e, arcs_[seed].polarity)) {
          gather(group_, -1, kMaxGrowFitPoints);
          const auto c = circle_fit(fit_pts_);
          if (c && c->residual * c->a < p.max_rms_px) loose_complete(*c, arcs_[seed].polarity);
        }
        if (group_.size() == before) break;
        for (size_t g = before; g < group_.size(); ++g) group_turn += arcs_[group_[g]].turn;
      }
    }
    // Validation needs enough of the ellipse: skip groups turning far less than the coverage asks.
    if (group_turn < 0.6 * p.min_coverage * kTwoPi) continue;
    gather(group_, -1, kMaxFinalFitPoints);
    ++st.fits;
    auto e = ellifit(fit_pts_);
    if (!e) continue;
    if (!fit_ok(e) && e->residual < 3 * p.max_residual) {
      // One round of outlier rejection (e.g. a straight edge merged into the arc at a shallow
      // junction): refit on the points within 2 inlier distances if most points are.
      const size_t n_all = fit_pts_.size();
      const SampsonDistance dist(*e);
      std::erase_if(fit_pts_,
                    [&](const cv::Point2f& q) { return dist(q.x, q.y) > 2 * p.inlier_px; });
      if (static_cast<double>(fit_pts_.size()) >= 0.6 * static_cast<double>(n_all)) {
        ++st.fits;
        e = ellifit(fit_pts_);
        if (!e) continue;
      }
    }
    ++st.candidates;
    gather_group(group_);
    if (!validate_candidate(fit_pts_, fit_nrm_, &*e)) {
      propose(*e);
      continue;
    }
    // Completion: arcs of the same polarity lying on the ellipse join the group (pieces the
    // chaining could not reach across large gaps); the ellipse is refitted if any joined.
    const size_t before = group_.size();
    complete_group(*e, arcs_[seed].polarity);
    if (group_.size() > before) {
      gather(group_, -1, kMaxFinalFitPoints);
      auto e2 = ellifit(fit_pts_);
      gather_group(group_);
      if (e2 && validate_candidate(fit_pts_, fit_nrm_, &*e2) && e2->coverage >= e->coverage)
        e = e2;
      else
        group_.resize(before);
    }
    // Polish: refit on the inliers of all the group's points (drops junction ends and stray
    // points that the first fit averaged in).
    {
      std::vector<cv::Point2f>& all = fit_pts_;
      all.clear();
      for (int g : group_)
        all.insert(all.end(), arc_pts_.begin() + arcs_[g].begin, arc_pts_.begin() + arcs_[g].end);
      const Ellipse prev = *e;
      const SampsonDistance dist(prev);
      std::erase_if(all, [&](const cv::Point2f& q) { return dist(q.x, q.y) > p.inlier_px; });
      if (all.size() > size_t(kMaxFinalFitPoints)) {
        const size_t stride = (all.size() + kMaxFinalFitPoints - 1) / kMaxFinalFitPoints;
        size_t w = 0;
        for (size_t i = 0; i < all.size(); i += stride) all[w++] = all[i];
        all.resize(w);
      }
      ++st.fits;
      auto e3 = ellifit(all);
      if (e3 && fit_ok(e3)) {
        e3->coverage = prev.coverage;
        e3->support = prev.support;
        e3->normal_coverage = prev.normal_coverage;
        e3->gradient_deviation = prev.gradient_deviation;
        e = e3;
      }
    }
    found.push_back(*e);
    for (int g : group_) used_[g] = 1;
  }
}

// Step 7 input: a rejected group's ellipse, if small, with the box of its arcs' input pixels.
void EllipseDetector::propose(const Ellipse& e) {
  const EllipseParams& p = params_;
  if (p.refine_upsample < 2 || !(e.b < p.refine_max_b_px) || !(e.a <= p.max_axis_ratio * e.b) ||
      !(e.residual < 3 * p.max_residual))
    return;
  Proposal pr{e, arcs_[group_.front()].raw_box};
  for (int g : group_) pr.raw_box |= arcs_[g].raw_box;
  proposals_.push_back(pr);
}

EllipseParams paper_validation(EllipseParams p) {
  p.min_normal_coverage = 0;
  p.max_gradient_deviation = 1;  // off, and with it the partial-outline rule
  return p;
}

EllipseParams loose_completion(EllipseParams p) {
  p.completion_loose_band = 4.0;
  return p;
}

// The lengths that the paper and the defaults give in pixels of the detector's input apply to the
// upsampled pixels (the ellipses still come out in output coordinates through the region's point
// map, so lengths compared with output coordinates are divided by k).
EllipseParams second_pass_params(const EllipseParams& p, int k) {
  EllipseParams f = p;
  const double s = 1.0 / k;
  f.dp_epsilon_px *= s;
  f.short_segment_px *= s;
  f.single_arc_min_px *= s;
  f.single_arc_min_sagitta_px *= s;
  f.single_arc_max_rms_px *= s;
  f.group_max_gap_px *= s;
  f.group_end_uncertainty_px *= s;
  f.completion_loose_band = p.refine_completion_loose_band;
  f.completion_loose_min_arc_px *= s;
  f.completion_loose_min_chain_px *= s;
  f.max_rms_px *= s;
  f.inlier_px *= s;
  f.refine_upsample = 0;
  // The regions hold clutter besides what proposed them (now also any small contour): there a
  // partial ellipse needs more of its perimeter to count (SyntheticClutteredScenes: back within
  // its 9 false ellipses in 6 frames, the same 44 of 58 hits; eval detect --n 600 5-8 px recall
  // 57 vs 58 of 82 frames without it).
  f.min_coverage = std::max(f.min_coverage, 0.7);
  return f;
}

namespace {

// Bilinear sample of a CV_32FC2 map at (x, y), clamped to the map.
cv::Point2f sample_map(const cv::Mat& map, float x, float y) {
  x = std::clamp(x, 0.0f, float(map.cols - 1));
  y = std::clamp(y, 0.0f, float(map.rows - 1));
  const int x0 = std::min(int(x), map.cols - 2), y0 = std::min(int(y), map.rows - 2);
  const float fx = x - float(x0), fy = y - float(y0);
  const cv::Point2f* r0 = map.ptr<cv::Point2f>(y0) + x0;
  const cv::Point2f* r1 = map.ptr<cv::Point2f>(y0 + 1) + x0;
  const cv::Point2f top = r0[0] + (r0[1] - r0[0]) * fx, bot = r1[0] + (r1[1] - r1[0]) * fx;
  return top + (bot - top) * fy;
}

// Whether e is about one of found (centre within a quarter of its b, axes within a quarter): a
// second pass's fit of an ellipse already detected.
bool near_one_of(const std::vector<Ellipse>& found, const Ellipse& e) {
  return std::any_of(found.begin(), found.end(), [&](const Ellipse& f) {
    return std::hypot(f.cx - e.cx, f.cy - e.cy) < std::max(1.5, 0.25 * f.b) &&
           std::fabs(f.a - e.a) < 0.25 * f.a + 1 && std::fabs(f.b - e.b) < 0.25 * f.b + 1;
  });
}

// Extents [input px] of a contour that may lie on an ellipse with 3.5 <= b < max_b: the
// smaller side of its box is at least about b (half of the ellipse), the larger at most 2 a.
struct SmallExtents {
  int min_side, max_small_side, max_large_side;
};
SmallExtents small_extents(double max_b) {
  return {5, int(std::ceil(2.6 * max_b)) + 2, int(std::ceil(2.0 * 5.0 * max_b)) + 2};
}

// The boundaries of src's dark thin structures (EllipseParams::refine_dark_loop_min_contrast): the
// blobs of its black-hat (a closing with a flat kw x kh box, minus src) above the black-hat's
// Otsu threshold and at least min_contrast grey levels, as point lists (cv::findContours, every
// boundary pixel). bh and mask are scratch.
double dark_loop_boundaries(const cv::Mat& src, int kw, int kh, double min_contrast, cv::Mat& bh,
                            cv::Mat& mask, std::vector<std::vector<cv::Point>>& out) {
  cv::morphologyEx(src, bh, cv::MORPH_BLACKHAT,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kw, kh)));
  double level = cv::threshold(bh, mask, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  if (level < min_contrast) {
    cv::threshold(bh, mask, min_contrast, 255, cv::THRESH_BINARY);
    level = min_contrast;
  }
  out.clear();
  cv::findContours(mask, out, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  return level;
}
}  // namespace

void upsample_region(const cv::Mat& src, const cv::Rect& r, int k, const cv::Mat* point_map,
                     cv::Mat& up, cv::Mat& up_map) {
  cv::resize(src(r), up, cv::Size(r.width * k, r.height * k), 0, 0, cv::INTER_LINEAR);
  // Upsampled pixel (x, y) is input pixel (r.x + (x + 0.5) / k - 0.5, ...) (cv::resize's
  // pixel-centre convention), and through the point map an output position.
  up_map.create(up.size(), CV_32FC2);
  const float inv_k = 1.0f / float(k), off = 0.5f * inv_k - 0.5f;
  for (int y = 0; y < up_map.rows; ++y) {
    cv::Point2f* row = up_map.ptr<cv::Point2f>(y);
    const float ry = float(r.y) + float(y) * inv_k + off;
    for (int x = 0; x < up_map.cols; ++x) {
      const float rx = float(r.x) + float(x) * inv_k + off;
      row[x] = point_map ? sample_map(*point_map, rx, ry) : cv::Point2f(rx, ry);
    }
  }
}

// Step 7: steps 1-6 again on the regions of the small rejected candidates, upsampled.

void EllipseDetector::refine_small(const cv::Mat& src, const cv::Mat* point_map,
                                   std::vector<Ellipse>& found, EllipseStats& st) {
  const int k = params_.refine_upsample;
  if (k < 2 || src.cols < 2 || src.rows < 2) return;
  // Step 7 input, second source: contours (step 2) whose own ellipse is small. At b of 5-8 px a
  // thin ring's edges are coarse polygons broken at every junction, so step 4 cuts them into arcs
  // that never group; a contour along the ring still follows the ellipse as a whole. Each
  // contour with a compact bounding box gets an ElliFit on (a subsample of) its points; a small,
  // roughly elliptical fit not already detected proposes its region. The fits are capped per frame
  // (longest contours first), so the cost stays bounded in clutter.
  {
    const EllipseParams& p = params_;
    const double max_b = p.refine_max_b_px;
    const auto [min_side, max_small_side, max_large_side] = small_extents(max_b);
    constexpr int kMaxFits = 24;
    constexpr int kMaxPts = 48;
    struct Cand {
      int contour;
      cv::Rect box;
    };
    thread_local std::vector<Cand> cands, pieces;
    cands.clear();
    pieces.clear();
    for (int c = 0; c < int(contours_.size()); ++c) {
      const Contour& ct = contours_[c];
      if (ct.size() < 6) continue;
      int x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
      for (int i = ct.begin; i < ct.end; ++i) {
        const cv::Point& q = raw_pts_[i];
        x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x),
        y1 = std::max(y1, q.y);
      }
      const int w = x1 - x0 + 1, h = y1 - y0 + 1;
      const int lo = std::min(w, h), hi = std::max(w, h);
      if (lo > max_small_side || hi > max_large_side) continue;
      // Any piece that fits in a pad-sized box may be a fragment of a ring broken by its junctions.
      pieces.push_back({c, cv::Rect(x0, y0, w, h)});
      if (ct.size() < 12 || lo < min_side) continue;
      // An 8-connected chain along a straight edge has about as many pixels as its box's larger
      // side; one along half an ellipse or more has more.
      if (ct.size() < hi + lo / 4) continue;
      cands.push_back({c, cv::Rect(x0, y0, w, h)});
    }
    std::sort(cands.begin(), cands.end(), [&](const Cand& x, const Cand& y) {
      return contours_[x.contour].size() > contours_[y.contour].size();
    });
    if (int(cands.size()) > kMaxFits) cands.resize(kMaxFits);
    // Clusters of neighbouring pieces: the ring of a pad at b of 5-8 px often comes out as several
    // short contours (broken where the H or the square's edges touch it), none of which alone
    // spans enough of the ellipse. Each piece, longest first, that is not yet in a cluster seeds
    // one and takes in the free pieces whose boxes lie within kGap px of its box while the union
    // stays pad-sized (one level, so clutter cannot chain clusters across the image).
    // Off unless refine_clusters: the pieces are then dropped here.
    constexpr int kGap = 3;
    // Clusters fitted per frame, from the longest seeds: 64 keeps the recall of 256 (eval detect
    // --n 1500 5-8 px, seeds 1 and 2) at half the extra time (bench detect +0.26 vs +0.47 ms).
    constexpr int kMaxClusters = 64;
    struct Cluster {
      std::vector<int> members;
      cv::Rect box;
      int npts;
    };
    thread_local std::vector<Cluster> clusters;
    thread_local std::vector<char> taken;
    clusters.clear();
    if (!p.refine_clusters) pieces.clear();
    std::sort(pieces.begin(), pieces.end(), [&](const Cand& x, const Cand& y) {
      return contours_[x.contour].size() > contours_[y.contour].size();
    });
    taken.assign(pieces.size(), 0);
    // The pieces by the left side of their box, to visit only those within reach of a seed.
    thread_local std::vector<int> by_x;
    by_x.resize(pieces.size());
    for (int i = 0; i < int(pieces.size()); ++i) by_x[i] = i;
    std::sort(by_x.begin(), by_x.end(),
              [&](int x, int y) { return pieces[x].box.x < pieces[y].box.x; });
    for (int i = 0; i < int(pieces.size()) && int(clusters.size()) < kMaxClusters; ++i) {
      if (taken[i]) continue;
      const cv::Rect seed = pieces[i].box;
      const cv::Rect reach(seed.x - kGap, seed.y - kGap, seed.width + 2 * kGap,
                           seed.height + 2 * kGap);
      Cluster cl{{pieces[i].contour}, seed, contours_[pieces[i].contour].size()};
      // A box that meets the reach starts at most max_large_side px left of it.
      auto it = std::lower_bound(by_x.begin(), by_x.end(), reach.x - max_large_side,
                                 [&](int q, int x) { return pieces[q].box.x < x; });
      for (; it != by_x.end() && pieces[*it].box.x < reach.x + reach.width; ++it) {
        const int j = *it;
        if (j == i || taken[j] || (pieces[j].box & reach).area() == 0) continue;
        const cv::Rect u = cl.box | pieces[j].box;
        if (std::min(u.width, u.height) > max_small_side ||
            std::max(u.width, u.height) > max_large_side)
          continue;
        cl.members.push_back(pieces[j].contour);
        cl.box = u;
        cl.npts += contours_[pieces[j].contour].size();
        taken[j] = 1;
      }
      if (cl.members.size() < 2) continue;
      taken[i] = 1;
      const int lo = std::min(cl.box.width, cl.box.height);
      const int hi = std::max(cl.box.width, cl.box.height);
      if (lo < min_side || cl.npts < hi + lo / 4) continue;
      clusters.push_back(std::move(cl));
    }
    thread_local std::vector<cv::Point2f> sub, all_pts;
    // One ElliFit on (a subsample of) the given contours' points; a small, roughly elliptical fit
    // not already detected proposes the box.
    auto propose = [&](std::span<const cv::Point2f> all, const cv::Rect& box, double max_res,
                       bool whole, double min_coverage) {
      const int n = int(all.size());
      sub.clear();
      const int stride = std::max(1, (n + kMaxPts - 1) / kMaxPts);
      for (int i = 0; i < n; i += stride) sub.push_back(all[i]);
      auto e = ellifit(sub);
      if (!e || !(e->b >= 3.5 && e->b < max_b) || !(e->a <= p.max_axis_ratio * e->b) ||
          !(e->residual < max_res))
        return;
      if (near_one_of(found, *e)) return;
      int support = 0;
      e->coverage = ellipse_coverage(*e, all, p.inlier_px, &support);
      e->support = support;
      if (e->coverage < min_coverage) return;
      proposals_.push_back({*e, box, whole});
    };
    auto try_fit = [&](std::span<const int> members, const cv::Rect& box, double max_res,
                       bool whole) {
      all_pts.clear();
      for (int c : members) {
        const Contour& ct = contours_[c];
        all_pts.insert(all_pts.end(), pts_.begin() + ct.begin, pts_.begin() + ct.end);
      }
      propose(all_pts, box, max_res, whole, 0.3);
    };
    for (const Cand& cd : cands)
      try_fit(std::span<const int>(&cd.contour, 1), cd.box, 3 * p.max_residual, false);
    for (const Cluster& cl : clusters) try_fit(cl.members, cl.box, 1.0, true);
    // Dark loops of the whole input (refine_dark_loop_min_contrast), in a cascade's second pass
    // only (its cost): a thin ring's black-hat stays one connected loop where blur has broken
    // its edges.
    if (p.refine_dark_loop_min_contrast > 0 && blob_regions_ > 0) {
      // The box: wider than the ring's band at the ends of a grazing view's major axis (0.16 a,
      // a up to ~6 b, b below refine_max_b_px), 3 px high (the band across the minor axis).
      thread_local std::vector<std::vector<cv::Point>> blobs;
      dark_level_ =
          dark_loop_boundaries(src, int(std::ceil(0.16 * 6.0 * max_b)) | 1, 3,
                               p.refine_dark_loop_min_contrast, dark_bh_, dark_mask_, blobs);
      for (const auto& c : blobs) {
        if (c.size() < 16) continue;
        const cv::Rect box = cv::boundingRect(c);
        const int lo = std::min(box.width, box.height), hi = std::max(box.width, box.height);
        if (lo < min_side || lo > max_small_side || hi > max_large_side) continue;
        all_pts.clear();
        for (const cv::Point& q : c)
          all_pts.push_back(point_map ? point_map->at<cv::Point2f>(q.y, q.x)
                                      : cv::Point2f(float(q.x), float(q.y)));
        // The loop holds the whole ellipse (both boundaries of the ring's band, or one).
        propose(all_pts, box, 3 * p.max_residual, true, 0.5);
      }
    }
  }
  if (proposals_.empty() && blob_regions_ == 0) return;
  if (!fine_) fine_ = std::make_unique<EllipseDetector>(second_pass_params(params_, k));
  std::sort(proposals_.begin(), proposals_.end(), [](const Proposal& x, const Proposal& y) {
    return x.e.coverage * x.e.support > y.e.coverage * y.e.support;
  });
  const cv::Rect image(0, 0, src.cols, src.rows);
  std::vector<cv::Rect> regions;
  for (const Proposal& pr : proposals_) {
    if (int(regions.size()) >= params_.refine_max_regions) break;
    // The ellipse's extent around where its arcs lie: the offset and the half extents are
    // estimated in output pixels, which are input pixels up to the map's local scale (~1).
    const cv::Point2f bc(float(pr.raw_box.x + 0.5 * (pr.raw_box.width - 1)),
                         float(pr.raw_box.y + 0.5 * (pr.raw_box.height - 1)));
    const cv::Point2f bo = point_map ? sample_map(*point_map, bc.x, bc.y) : bc;
    const double c = std::cos(pr.e.theta), s = std::sin(pr.e.theta);
    const double hx = std::hypot(pr.e.a * c, pr.e.b * s), hy = std::hypot(pr.e.a * s, pr.e.b * c);
    const double m = 4.0 + 0.15 * std::max(hx, hy);
    const double cx = bc.x + (pr.e.cx - bo.x), cy = bc.y + (pr.e.cy - bo.y);
    cv::Rect r(int(std::floor(cx - hx - m)), int(std::floor(cy - hy - m)), 0, 0);
    r.width = int(std::ceil(cx + hx + m)) - r.x + 1;
    r.height = int(std::ceil(cy + hy + m)) - r.y + 1;
    r = (r | pr.raw_box) & image;
    // A cluster's fit is rough (its residual may be large), but its pieces span the ellipse.
    if (pr.whole) {
      constexpr int kPad = 4;
      r = cv::Rect(pr.raw_box.x - kPad, pr.raw_box.y - kPad, pr.raw_box.width + 2 * kPad,
                   pr.raw_box.height + 2 * kPad) &
          image;
    }
    if (r.width < 8 || r.height < 8) continue;
    bool covered = false;
    for (const cv::Rect& q : regions) covered |= (r & q).area() > 0.7 * r.area();
    if (covered) continue;
    regions.push_back(r);
  }
  if (blob_regions_ > 0) propose_pad_blobs(src, blob_regions_, regions);
  for (const cv::Rect& r : regions) {
    upsample_region(src, r, k, point_map, roi_up_, roi_map_);
    EllipseStats fst;
    const std::vector<Ellipse> more = fine_->detect(roi_up_, &fst, &roi_map_);
    ++st.refine_regions;
    st.refine_found += int(more.size());
    found.insert(found.end(), more.begin(), more.end());
  }
  // After the regions: a band's fit only where steps 1-6 found no ellipse, from the dark loops'
  // mask made above (a cascade's second pass with dark loops on).
  if (params_.refine_dark_band_scale > 0 && params_.refine_dark_loop_min_contrast > 0 &&
      blob_regions_ > 0)
    dark_bands(point_map, found);
}

// Step 7, dark bands (EllipseParams::refine_dark_band_scale), in two masks: the dark loops'
// (the black-hat above its level), then with hysteresis (above half that level, the components
// that hold a pixel of the first mask), which keeps a band whose arcs the blur thinned below the
// level (a diagonal blur leaves a grazing ring's long sides faint and its ends strong), then the
// components of that mask dilated 3 x 3 (fitted to the hysteresis mask's own pixels: the blur
// that thins a ring's sides to nothing leaves its two ends and the H's bars as pieces 1-2 px
// apart). eval detect --n 1500 seeds 1 / 2 / 3, 5-8 px recall: 87.8 / 87.8 / 83.6 % with the
// first mask alone, 88.3 / 90.4 / 85.7 % with the hysteresis (false frames 0 / 3 / 0; that mask
// alone: 85.2 % on seed 3), 88.8 / 90.4 / 87.8 % with the joined pieces too (false frames the
// same; session 15: about 1 ms more on the frames where the second pass runs, `eval detect --n
// 400 --seed 3 --threads 1` median 5.8 -> 6.9 ms; the joined mask instead of the hysteresis one
// gave 89.4 / 88.3 / 86.8 %).
void EllipseDetector::dark_bands(const cv::Mat* point_map, std::vector<Ellipse>& found) {
  fit_bands(dark_mask_, nullptr, nullptr, point_map, found);
  cv::threshold(dark_bh_, dark_low_, 0.5 * dark_level_, 255, cv::THRESH_BINARY);
  fit_bands(dark_low_, &dark_mask_, nullptr, point_map, found);
  cv::dilate(dark_low_, dark_joined_, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  fit_bands(dark_joined_, &dark_mask_, &dark_low_, point_map, found);
}

// One mask's bands: each blob the size of a small ellipse (holding a pixel of `seeds` if given)
// is fitted on all its pixels, then five times on its middle: the mean normalised radius of its
// pixels within 0.8-1.3 of the previous fit, per sector of 7.5 deg (the H's bars, which a grazing
// view joins to the ring's band, lie inside 0.7; an algebraic fit to the band's pixels themselves
// comes out small, by about their radial spread squared over b: 4-9 % at b = 4-6 px). That
// middle, scaled to the edge it stands for, is a detection unless an ellipse is known there.
void EllipseDetector::fit_bands(const cv::Mat& mask, const cv::Mat* seeds, const cv::Mat* pixels,
                                const cv::Mat* point_map, std::vector<Ellipse>& found) {
  const EllipseParams& p = params_;
  const SmallExtents ext = small_extents(p.refine_max_b_px);
  constexpr double kRhoLo = 0.8, kRhoHi = 1.3;
  constexpr int kRounds = 5, kSectors = 48, kMinArea = 24, kMinMiddle = 12;
  constexpr double kMinCoverage = 0.7;
  const int n =
      cv::connectedComponentsWithStats(mask, dark_labels_, dark_stats_, dark_centroids_, 8, CV_32S);
  thread_local std::vector<uint8_t> seeded;
  seeded.assign(size_t(n), seeds ? 0 : 1);
  if (seeds) {
    for (int y = 0; y < seeds->rows; ++y) {
      const uint8_t* m = seeds->ptr<uint8_t>(y);
      const int* lab = dark_labels_.ptr<int>(y);
      for (int x = 0; x < seeds->cols; ++x)
        if (m[x]) seeded[size_t(lab[x])] = 1;
    }
  }
  thread_local std::vector<cv::Point2f> pts, middle;
  for (int l = 1; l < n; ++l) {
    if (!seeded[size_t(l)]) continue;
    const cv::Rect box(
        dark_stats_.at<int>(l, cv::CC_STAT_LEFT), dark_stats_.at<int>(l, cv::CC_STAT_TOP),
        dark_stats_.at<int>(l, cv::CC_STAT_WIDTH), dark_stats_.at<int>(l, cv::CC_STAT_HEIGHT));
    const int lo = std::min(box.width, box.height), hi = std::max(box.width, box.height);
    if (lo < ext.min_side || lo > ext.max_small_side || hi > ext.max_large_side) continue;
    if (dark_stats_.at<int>(l, cv::CC_STAT_AREA) < kMinArea) continue;
    pts.clear();
    for (int y = box.y; y < box.y + box.height; ++y) {
      const int* row = dark_labels_.ptr<int>(y);
      const uint8_t* own = pixels ? pixels->ptr<uint8_t>(y) : nullptr;
      for (int x = box.x; x < box.x + box.width; ++x)
        if (row[x] == l && (!own || own[x]))
          pts.push_back(point_map ? point_map->at<cv::Point2f>(y, x)
                                  : cv::Point2f(float(x), float(y)));
    }
    std::optional<Ellipse> e = ellifit(pts);
    for (int round = 0; round < kRounds && e; ++round) {
      const double c = std::cos(e->theta), sn = std::sin(e->theta);
      double sum_rho[kSectors] = {}, sum_cos[kSectors] = {}, sum_sin[kSectors] = {};
      int count[kSectors] = {};
      int n_in = 0;
      for (const cv::Point2f& q : pts) {
        const double dx = q.x - e->cx, dy = q.y - e->cy;
        const double u = (c * dx + sn * dy) / e->a, v = (-sn * dx + c * dy) / e->b;
        const double rho = std::sqrt(u * u + v * v);
        if (!(rho > kRhoLo && rho < kRhoHi)) continue;
        const int k =
            std::clamp(int((std::atan2(v, u) + CV_PI) / (2 * CV_PI) * kSectors), 0, kSectors - 1);
        sum_rho[k] += rho;
        sum_cos[k] += u / rho;
        sum_sin[k] += v / rho;
        ++count[k];
        ++n_in;
      }
      middle.clear();
      for (int k = 0; k < kSectors; ++k) {
        if (count[k] == 0) continue;
        const double rho = sum_rho[k] / count[k], phi = std::atan2(sum_sin[k], sum_cos[k]);
        const double u = e->a * rho * std::cos(phi), v = e->b * rho * std::sin(phi);
        middle.emplace_back(float(e->cx + c * u - sn * v), float(e->cy + sn * u + c * v));
      }
      e = int(middle.size()) >= kMinMiddle && n_in >= 2 * kMinMiddle ? ellifit(middle)
                                                                     : std::nullopt;
    }
    if (!e) continue;
    const double b_edge = p.refine_dark_band_scale * e->b;
    if (!(b_edge >= 3.5 && b_edge < p.refine_max_b_px) || !(e->a <= p.max_axis_ratio * e->b) ||
        !(e->residual < 3 * p.max_residual))
      continue;
    int support = 0;
    e->coverage = ellipse_coverage(*e, middle, std::max(p.inlier_px, 0.2 * e->b), &support);
    if (e->coverage < kMinCoverage) continue;
    e->a *= p.refine_dark_band_scale;
    e->b *= p.refine_dark_band_scale;
    e->support = support;
    if (!near_one_of(found, *e)) found.push_back(*e);
  }
}

// Pad-keyed proposals for step 7 (a landpad cascade's second pass): the ring of a marker seen at
// a grazing angle (b of 5-8 px, a of 3-7 b) has, left and right of its centre, a dark band (the
// ring, 0.84-1.0 a) flanked outside by the white quiet zone (1.0-1.25 r is always inside the
// square). Box sums on an integral image score every position and scale (axis-aligned boxes:
// the forward camera's view of the floor); the best positions whose flanks are brighter than
// the ring bands on both sides propose the ring's region.
void EllipseDetector::propose_pad_blobs(const cv::Mat& src, int n, std::vector<cv::Rect>& regions) {
  if (src.cols < 32 || src.rows < 16) return;
  cv::integral(src, integral_, CV_32S);
  const cv::Mat& I = integral_;
  auto sum = [&](int x0, int y0, int x1, int y1) {  // [x0, x1) x [y0, y1), inside the image
    return I.at<int>(y1, x1) - I.at<int>(y0, x1) - I.at<int>(y1, x0) + I.at<int>(y0, x0);
  };
  struct Hit {
    float score;
    cv::Rect r;
  };
  thread_local std::vector<Hit> hits;
  hits.clear();
  constexpr float kMinContrast = 25.0f;  // grey levels between the flanks and the ring bands
  // a / b in steps of ~20 %: the ring band is 0.16 a wide, so a template 20 % off in a puts
  // it half off the ring (eval detect --n 1500, 5-8 px recall with {3.5, 5.5}: seed 1 78.2 %,
  // seed 2 74.6 %; with these five 80.9 / 79.2 %, with 6 regions instead of 4).
  for (const double b : {5.5, 7.0}) {
    for (const double ratio : {3.0, 3.6, 4.3, 5.2, 6.2}) {
      const double a = ratio * b;
      const int hh = std::max(1, int(std::lround(0.45 * b)));  // half height of the bands
      const int r0 = int(std::lround(0.84 * a)), r1 = int(std::lround(1.0 * a));
      const int w1 = int(std::lround(1.22 * a));
      const int ring_w = std::max(1, r1 - r0), white_w = std::max(1, w1 - r1);
      const float ring_area = float(ring_w * 2 * hh), white_area = float(white_w * 2 * hh);
      const int step_x = std::max(2, int(a / 8));
      for (int cy = hh + 1; cy + hh + 1 < src.rows; cy += 2) {
        for (int cx = w1 + 1; cx + w1 + 1 < src.cols; cx += step_x) {
          const int y0 = cy - hh, y1 = cy + hh;
          const float lw = float(sum(cx - w1, y0, cx - r1, y1)) / white_area;
          const float lr = float(sum(cx - r1, y0, cx - r0, y1)) / ring_area;
          const float rr = float(sum(cx + r0, y0, cx + r1, y1)) / ring_area;
          const float rw = float(sum(cx + r1, y0, cx + w1, y1)) / white_area;
          const float score = std::min(lw - lr, rw - rr);
          if (score < kMinContrast) continue;
          const int mx = int(std::ceil(0.3 * a)) + 4, my = int(std::ceil(0.6 * b)) + 4;
          hits.push_back({score, cv::Rect(cx - r1 - mx, cy - int(std::ceil(b)) - my,
                                          2 * (r1 + mx) + 1, 2 * (int(std::ceil(b)) + my) + 1)});
        }
      }
    }
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return x.score > y.score; });
  const cv::Rect image(0, 0, src.cols, src.rows);
  int added = 0;
  for (const Hit& h : hits) {
    if (added >= n) break;
    const cv::Rect r = h.r & image;
    bool covered = false;
    for (const cv::Rect& q : regions)
      covered |= (r & q).area() > 0.3 * std::min(r.area(), q.area());
    if (covered) continue;
    regions.push_back(r);
    ++added;
  }
}

void EllipseDetector::complete_group(const Ellipse& e, int polarity, double band) {
  const double tol = band * 1.5 * params_.inlier_px;
  const double reach = e.a + 3 * tol;
  const SampsonDistance dist(e);
  // The cheap rejections without branches first (arcs used, of the other polarity or starting
  // out of reach), over the compact start records; the rest in arc order as before.
  const int na = int(arcs_.size());
  thread_local std::vector<int> near;
  near.resize(na);
  int n_near = 0;
  for (int k = 0; k < na; ++k) {
    const ArcStart& s = arc_starts_[k];
    near[n_near] = k;
    n_near += int(!used_[k]) & int(s.polarity == polarity) & int(!(std::fabs(s.x - e.cx) > reach)) &
              int(!(std::fabs(s.y - e.cy) > reach));
  }
  for (int m = 0; m < n_near; ++m) {
    const int k = near[m];
    const Arc& a = arcs_[k];
    if (std::find(group_.begin(), group_.end(), k) != group_.end()) continue;
    const cv::Point2f& mid = arc_pts_[(a.begin + a.end) / 2];
    if (dist(mid.x, mid.y) > tol) continue;
    // Most of the arc on the ellipse (its ends may bend into a junction; the polish drops them).
    const int n = a.end - a.begin;
    const int step = std::max(1, n / 24);
    int in = 0, cnt = 0;
    for (int i = a.begin; i < a.end; i += step, ++cnt)
      in += dist(arc_pts_[i].x, arc_pts_[i].y) <= tol;
    if (in >= 0.75 * cnt) group_.push_back(k);
  }
}

bool EllipseDetector::first_pass(const cv::Mat& gray, EllipseStats& st, const cv::Mat* point_map) {
  found_.clear();
  pass_src_.release();
  pass_map_ = nullptr;
  if (gray.empty() || gray.rows < 3 || gray.cols < 3) return false;
  // A wrong map is a programmer error; checked in release builds too (reads would go out of
  // bounds).
  CV_Assert(!point_map || (point_map->type() == CV_32FC2 && point_map->size() == gray.size()));
  auto t = Clock::now();

  // Step 1. Edge detection.
  detect_edges(gray, st);
  st.edges_ms = ms_since(t);

  // Step 2. Edge linking into ordered contours; contours under l pixels are dropped.
  link_edges_padded(padded_, params_.min_contour_px, raw_pts_, contours_, &dx_, &dy_);
  st.contours = int(contours_.size());
  // Contour points in output coordinates (through the point map if given).
  pts_.resize(raw_pts_.size());
  if (point_map) {
    for (size_t i = 0; i < raw_pts_.size(); ++i)
      pts_[i] = point_map->at<cv::Point2f>(raw_pts_[i].y, raw_pts_[i].x);
  } else {
    for (size_t i = 0; i < raw_pts_.size(); ++i)
      pts_[i] = cv::Point2f(float(raw_pts_[i].x), float(raw_pts_[i].y));
  }
  st.link_ms = ms_since(t);

  // Step 3. Douglas-Peucker line segmentation (eps = 1.5 px).
  verts_.clear();
  std::vector<int> vbegin(contours_.size() + 1, 0);
  for (size_t c = 0; c < contours_.size(); ++c) {
    const Contour& k = contours_[c];
    vbegin[c] = int(verts_.size());
    std::span<const cv::Point2f> cp(pts_.data() + k.begin, size_t(k.size()));
    if (k.closed)
      douglas_peucker_closed(cp, params_.dp_epsilon_px, verts_);
    else
      douglas_peucker(cp, params_.dp_epsilon_px, verts_);
  }
  vbegin[contours_.size()] = int(verts_.size());
  st.vertices = int(verts_.size());
  st.lines_ms = ms_since(t);

  // Step 4. Curve segmentation into convex arcs.
  arcs_.clear();
  arc_pts_.clear();
  arc_nrm_.clear();
  cur_map_ = point_map;
  for (size_t c = 0; c < contours_.size(); ++c) {
    const Contour& k = contours_[c];
    segment_curves(
        std::span<const cv::Point2f>(pts_.data() + k.begin, size_t(k.size())),
        std::span<const cv::Point>(raw_pts_.data() + k.begin, size_t(k.size())),
        std::span<const int>(verts_.data() + vbegin[c], size_t(vbegin[c + 1] - vbegin[c])),
        k.closed);
  }
  st.arcs = int(arcs_.size());
  st.curves_ms = ms_since(t);

  // Steps 5-6. Curve grouping with ElliFit checks, validation of each group's ellipse.
  proposals_.clear();
  group_and_fit(found_, st);
  st.group_ms = ms_since(t);
  // What step 7 needs of the frame.
  pass_src_ = gray.channels() == 1 && gray.depth() == CV_8U ? gray : gray8_;
  pass_map_ = point_map;
  return true;
}

// Step 8. Non-maximum suppression: the best of near-identical ellipses.
std::vector<Ellipse> EllipseDetector::suppress_duplicates(EllipseStats& st) const {
  std::vector<Ellipse> found = found_;
  std::sort(found.begin(), found.end(), [](const Ellipse& x, const Ellipse& y) {
    if (x.coverage != y.coverage) return x.coverage > y.coverage;
    return x.support > y.support;
  });
  std::vector<Ellipse> kept;
  const double k = params_.nms_relative;
  for (const Ellipse& e : found) {
    bool dup = false;
    for (const Ellipse& o : kept) {
      const double am = std::max(e.a, o.a), bm = std::max(e.b, o.b);
      if (std::hypot(e.cx - o.cx, e.cy - o.cy) <= k * bm + 0.5 &&
          std::fabs(e.a - o.a) <= k * am + 0.5 && std::fabs(e.b - o.b) <= k * bm + 0.5) {
        dup = true;
        break;
      }
    }
    if (!dup) kept.push_back(e);
  }
  st.ellipses = int(kept.size());
  return kept;
}

std::vector<Ellipse> EllipseDetector::detect(const cv::Mat& gray, EllipseStats* stats,
                                             const cv::Mat* point_map) {
  return run_passes(gray, stats, point_map, true);
}

std::vector<Ellipse> EllipseDetector::detect_first_pass(const cv::Mat& gray, EllipseStats* stats,
                                                        const cv::Mat* point_map) {
  return run_passes(gray, stats, point_map, false);
}

std::vector<Ellipse> EllipseDetector::run_passes(const cv::Mat& gray, EllipseStats* stats,
                                                 const cv::Mat* point_map, bool second_pass) {
  EllipseStats local;
  EllipseStats& st = stats ? *stats : local;
  st = {};
  const auto t_start = Clock::now();
  if (!first_pass(gray, st, point_map)) return {};
  auto t = Clock::now();
  if (second_pass) {
    // Step 7. Scale-aware second pass on the small candidates that were rejected.
    refine_small(pass_src_, pass_map_, found_, st);
    pass_src_.release();
    st.refine_ms = ms_since(t);
  }
  std::vector<Ellipse> kept = suppress_duplicates(st);
  st.nms_ms = ms_since(t);
  st.total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  return kept;
}

std::vector<Ellipse> EllipseDetector::detect_second_pass(EllipseStats* stats, int blob_regions) {
  EllipseStats local;
  EllipseStats& st = stats ? *stats : local;
  if (pass_src_.empty()) return {};
  const auto t_start = Clock::now();
  auto t = t_start;
  blob_regions_ = std::max(0, blob_regions);
  refine_small(pass_src_, pass_map_, found_, st);
  blob_regions_ = 0;
  pass_src_.release();
  st.refine_ms += ms_since(t);
  std::vector<Ellipse> kept = suppress_duplicates(st);
  st.nms_ms += ms_since(t);
  st.total_ms += std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  return kept;
}

std::vector<Ellipse> detect_ellipses(const cv::Mat& gray, const EllipseParams& params,
                                     EllipseStats* stats, const cv::Mat* point_map) {
  EllipseDetector det(params);
  return det.detect(gray, stats, point_map);
}

}  // namespace alight
