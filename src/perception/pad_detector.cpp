#include "alight/perception/pad_detector.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <span>

#include "alight/camera/mount.h"
#include "alight/core/landpad_design.h"
#include "alight/core/pad_yaw.h"
#include "alight/ellipse/ellifit.h"

namespace alight {

namespace {

// The cascade's second pass also runs on up to this many pad-keyed regions (the ring's flanks
// against the white square: EllipseDetector::detect_second_pass). eval detect --n 1500, 5-8 px
// recall (view <= 80 deg) seed 1 68.6 -> 72.9 %, seed 2 65.0 -> 70.1 %, false 0; 8 regions
// found no more than 4 (--n 600). bench detect: frames where the first pass verified no pad
// 4.06 -> 5.65 ms median (load ~9), all frames unchanged. With the finer template grid of
// propose_pad_blobs, 6 regions: seed 2 78.2 -> 79.2 % (4 -> 6), seed 1 unchanged, 8 no better.
constexpr int kPadBlobRegions = 6;

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Roll and pitch of a drone whose world "up" is up_in_cam in a camera mounted with R_body_cam.
EulerRpy attitude_from_up(const Eigen::Vector3d& up_in_cam, const Eigen::Matrix3d& R_body_cam) {
  const Eigen::Vector3d u = (R_body_cam * up_in_cam).normalized();  // R_world_body^T e_z
  EulerRpy a;
  a.pitch = -std::asin(std::clamp(u.x(), -1.0, 1.0));
  a.roll = std::atan2(u.y(), u.z());
  return a;
}

float sample_bilinear(const cv::Mat& img, double x, double y) {
  if (!(x >= 0 && y >= 0 && x < img.cols - 1 && y < img.rows - 1)) return -1.0f;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uchar* r0 = img.ptr<uchar>(y0) + x0;
  const uchar* r1 = img.ptr<uchar>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

/// The two circle poses of an ellipse (rectified pixels) taken for a circle of radius_used_m,
/// labelled with the pad's radius (the matcher works in units of r).
std::vector<CirclePose> pad_solutions(const Ellipse& e, const Eigen::Matrix3d& K_rect,
                                      double radius_used_m, double pad_radius_m) {
  std::vector<CirclePose> sols = conic_pose(e.conic(), K_rect, radius_used_m);
  for (auto& s : sols) s.radius_m = pad_radius_m;
  return sols;
}

/// Radius of the middle of the ring's black band, units of r.
constexpr double kRingBandMiddle = 0.5 * (landpad_design::kRingInner + landpad_design::kRingOuter);

/// The middle of the ring's black band (landpad_design: kRingInner <= rho <= 1), as an ellipse
/// (rectified pixels) to be taken for the circle of radius (1 + kRingInner) / 2 r. `edge` is the
/// detected ellipse of the ring's outer edge (edge_rho 1) or inner edge (kRingInner);
/// intensity(x, y) samples the image at a rectified pixel (negative outside the image).
///
/// Along 64 rays c + s E(t) of the edge's parametrisation (E(t) the ellipse's point at t minus
/// its centre; to first order the image of the pad's circle of radius s edge_rho r), the band's
/// middle is the centroid of its darkness (the profile's brightest sample minus each sample)
/// over s edge_rho in [0.74, 1.10], the white on both sides of the band (the H ends at 0.65, the
/// quiet zone at 1.25). Any symmetric blur keeps that centroid where it is, while it moves each
/// edge of a band a few pixels thin away from the band (their gradients overlap). ElliFit of the
/// 64 centroids, refitted once without those far from the first fit; nullopt if fewer than 48
/// rays lie inside the image (or remain), or if the fit is not the
/// band's (centre off by more than max(1 px, 0.15 b), axes off the expected ratio).
template <typename Intensity>
std::optional<Ellipse> ring_band_midline(const Ellipse& edge, double edge_rho,
                                         Intensity&& intensity) {
  constexpr int kRays = 64, kSamples = 17;
  constexpr double kFrom = 0.74, kTo = 1.10;  // units of r
  const double c = std::cos(edge.theta), sn = std::sin(edge.theta);
  std::array<cv::Point2f, kRays> pts;
  int n = 0;
  std::array<double, kSamples> v{}, s{};
  for (int i = 0; i < kSamples; ++i) s[i] = (kFrom + (kTo - kFrom) * i / (kSamples - 1)) / edge_rho;
  for (int k = 0; k < kRays; ++k) {
    const double t = k * (2.0 * kPi / kRays);
    const double ex = edge.a * std::cos(t), ey = edge.b * std::sin(t);
    const double ux = c * ex - sn * ey, uy = sn * ex + c * ey;
    double bright = 0.0;
    bool inside = true;
    for (int i = 0; i < kSamples && inside; ++i) {
      v[i] = intensity(edge.cx + s[i] * ux, edge.cy + s[i] * uy);
      inside = v[i] >= 0.0;
      bright = std::max(bright, v[i]);
    }
    if (!inside) continue;
    double w = 0.0, ws = 0.0;
    for (int i = 0; i < kSamples; ++i) {
      w += bright - v[i];
      ws += (bright - v[i]) * s[i];
    }
    if (!(w > 1e-6)) continue;
    const double sm = ws / w;
    pts[n++] =
        cv::Point2f(static_cast<float>(edge.cx + sm * ux), static_cast<float>(edge.cy + sm * uy));
  }
  if (n < kRays * 3 / 4) return std::nullopt;
  std::optional<Ellipse> m =
      ellifit(std::span<const cv::Point2f>(pts.data(), static_cast<size_t>(n)));
  if (!m) return std::nullopt;
  // One round against outliers (a ray whose profile something else darkens or lightens, e.g. an
  // object over part of the ring): centroids farther from the fit than max(0.5 px, 3 x the
  // median distance) are dropped and the rest refitted, if enough remain.
  std::array<double, kRays> dist{};
  for (int k = 0; k < n; ++k) dist[k] = std::abs(sampson_distance(*m, pts[k].x, pts[k].y));
  std::array<double, kRays> sorted = dist;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.begin() + n);
  const double limit = std::max(0.5, 3.0 * sorted[n / 2]);
  int kept = 0;
  for (int k = 0; k < n; ++k)
    if (dist[k] <= limit) pts[kept++] = pts[k];
  if (kept < n) {
    if (kept < kRays * 3 / 4) return std::nullopt;
    m = ellifit(std::span<const cv::Point2f>(pts.data(), static_cast<size_t>(kept)));
    if (!m) return std::nullopt;
  }
  const double k = kRingBandMiddle / edge_rho;  // expected axis ratio to the edge's
  if (std::hypot(m->cx - edge.cx, m->cy - edge.cy) > std::max(1.0, 0.15 * edge.b))
    return std::nullopt;
  if (m->a < 0.92 * k * edge.a || m->a > 1.08 * k * edge.a || m->b < 0.86 * k * edge.b ||
      m->b > 1.08 * k * edge.b)
    return std::nullopt;
  return m;
}

/// The circle-pose solutions of the band's middle `mid` (ring_band_midline), each one the
/// solution nearest in normal to its counterpart in `solutions` (within 5 deg); nullopt if one
/// has none.
std::optional<std::vector<CirclePose>> midline_solutions(const std::vector<CirclePose>& solutions,
                                                         const Ellipse& mid,
                                                         const Eigen::Matrix3d& K_rect,
                                                         double pad_radius_m) {
  const std::vector<CirclePose> mid_solutions =
      pad_solutions(mid, K_rect, kRingBandMiddle * pad_radius_m, pad_radius_m);
  std::vector<CirclePose> replaced;
  for (const CirclePose& sol : solutions) {
    const CirclePose* nearest = nullptr;
    double best = deg2rad(5.0);
    for (const CirclePose& m : mid_solutions) {
      const double angle = std::acos(std::clamp(m.n_in_cam.dot(sol.n_in_cam), -1.0, 1.0));
      if (angle < best) best = angle, nearest = &m;
    }
    if (!nearest) return std::nullopt;
    replaced.push_back(*nearest);
  }
  return replaced;
}

/// Some solution is plausible (disambiguation) and within the believable distance.
bool any_believable(const std::vector<RankedPose>& ranked, double max_distance_m) {
  return std::any_of(ranked.begin(), ranked.end(), [&](const RankedPose& r) {
    return r.plausible && r.pose.p_center_in_cam.norm() <= max_distance_m;
  });
}

LandpadMatchParams without_blur_check(LandpadMatchParams p) {
  p.blur_check_below_b_px = 0.0;
  return p;
}

}  // namespace

std::optional<RefinedCandidate> refine_candidate_by_match(const LandpadMatcher& matcher,
                                                          const PadImage& image,
                                                          const Eigen::Matrix3d& K_rect,
                                                          const Ellipse& start,
                                                          double radius_used_m, double pad_radius_m,
                                                          const Eigen::Vector3d& forward_in_cam) {
  auto score = [&](const Ellipse& e, RefinedCandidate* out) {
    std::vector<CirclePose> sols = pad_solutions(e, K_rect, radius_used_m, pad_radius_m);
    if (sols.empty()) return -2.0;
    LandpadMatch m = matcher.match(image, K_rect, sols, forward_in_cam);
    const double sc = m.best_solution >= 0 ? m.score : -2.0;
    if (out) *out = {e, std::move(sols), std::move(m)};
    return sc;
  };
  Ellipse best = start;
  double best_score = score(start, nullptr);
  // Coordinate ascent: each parameter in turn, one step up or down (the first that improves),
  // three rounds with the steps halved after each; the ellipse stays within the bounds.
  std::array<double, 5> step = {1.0, 1.0, 0.08, 0.08, deg2rad(3.0)};  // px, px, rel, rel, rad
  bool moved = false;
  for (int round = 0; round < 3; ++round) {
    for (int k = 0; k < 5; ++k) {
      for (const double sign : {1.0, -1.0}) {
        Ellipse e = best;
        if (k == 0) e.cx += sign * step[0];
        if (k == 1) e.cy += sign * step[1];
        if (k == 2) e.a *= 1.0 + sign * step[2];
        if (k == 3) e.b *= 1.0 + sign * step[3];
        if (k == 4) e.theta += sign * step[4];
        if (e.b > e.a || std::hypot(e.cx - start.cx, e.cy - start.cy) > 2.0 ||
            std::abs(e.a / start.a - 1.0) > 0.2 || std::abs(e.b / start.b - 1.0) > 0.2)
          continue;
        const double sc = score(e, nullptr);
        if (sc > best_score) {
          best_score = sc;
          best = e;
          moved = true;
          break;
        }
      }
    }
    for (double& x : step) x *= 0.5;
  }
  if (!moved) return std::nullopt;
  RefinedCandidate out;
  score(best, &out);
  return out;
}

EllipseParams pad_ellipse_params() {
  EllipseParams p = paper_validation(EllipseParams{});
  p.refine_dark_loop_min_contrast = 12.0;  // the pad's ring: thin, dark, often motion-blurred
  // The ring's band 0.84-1.0 r: the outer edge over the band's middle.
  p.refine_dark_band_scale = 2.0 / (1.0 + landpad_design::kRingInner);
  // Single-segment arcs off: `alight eval detect --n 1500` seeds 1 / 2 / 3, 5-8 px recall 88.3 /
  // 90.4 / 85.7 % without, 89.9 / 90.4 / 85.7 % with them (all of it from the first pass), but
  // `alight bench detect --frames 100` total 2.94-2.95 -> 3.07-3.11 ms (more arcs to group and
  // candidates to match), past the 3 ms target.
  p.single_arc_min_px = 0;
  // Arcs 20 px apart at most (the general detector's 30 px: seed 3's 5-8 px recall 90.5 -> 89.9 %,
  // `bench detect` total +0.3 ms).
  p.group_max_gap_px = 20.0;
  return p;
}

std::string PadDetectorParams::validate() const {
  if (!(pad_radius_m > 0)) return "pad radius must be positive";
  if (max_candidates < 1) return "max_candidates must be at least 1";
  if (!(max_distance_m > 0)) return "max_distance_m must be positive";
  if (refine_rejected_max < 0) return "refine_rejected_max must be >= 0";
  if (!(refine_rejected_below_b_px >= 0)) return "refine_rejected_below_b_px must be >= 0";
  if (!(give_up_below_score >= -2 && give_up_below_score <= 1))
    return "give_up_below_score must be in [-2, 1]";
  if (!(give_up_small_below_score >= -2 && give_up_small_below_score <= 1))
    return "give_up_small_below_score must be in [-2, 1]";
  if (!(refine_rejected_min_score >= -1 && refine_rejected_min_score <= 1))
    return "refine_rejected_min_score must be in [-1, 1]";
  if (!(refine_accept_min_score >= -1 && refine_accept_min_score <= 1))
    return "refine_accept_min_score must be in [-1, 1]";
  if (!(midline_rematch_below_b_px >= 0)) return "midline_rematch_below_b_px must be >= 0";
  if (!(midline_rematch_min_score >= -1 && midline_rematch_min_score <= 1))
    return "midline_rematch_min_score must be in [-1, 1]";
  if (!(midline_rematch_from_score >= -2 && midline_rematch_from_score <= 1))
    return "midline_rematch_from_score must be in [-2, 1]";
  if (auto e = ellipse.validate(); !e.empty()) return e;
  if (auto e = match.validate(); !e.empty()) return e;
  if (auto e = disambiguation.validate(); !e.empty()) return e;
  return travel.validate();
}

PadDetector::PadDetector(const CameraInfo& cam, CameraId camera, PadDetectorParams params)
    : cam_(cam),
      camera_(camera),
      params_(std::move(params)),
      rectifier_(cam),
      ellipse_detector_(params_.ellipse),
      matcher_(params_.match),
      refine_matcher_(without_blur_check(params_.match)) {}

PadDetector::~PadDetector() = default;

DetectResult PadDetector::detect(const cv::Mat& raw, const DetectContext& ctx) {
  DetectResult result;
  ellipses_.clear();
  if (raw.empty() || raw.cols != cam_.width || raw.rows != cam_.height) return result;
  const auto t_start = Clock::now();
  if (raw.channels() == 1)
    gray_ = raw;
  else
    cv::cvtColor(raw, gray_, raw.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);

  // Step 1. Rectification (whole image), or nothing here: the edge points are mapped in step 2.
  const bool whole = params_.rectify_mode == RectifyMode::kWholeImage;
  auto t0 = Clock::now();
  if (whole) rectifier_.rectify_image(gray_, rectified_);
  result.timing.rectify_ms = ms_since(t0);

  // Step 2. Ellipses, in rectified pixels: the detector's first pass (steps 1-6, 8) here; its
  // second pass (step 7) below, only if no landpad is verified among these.
  t0 = Clock::now();
  ellipses_ = whole ? ellipse_detector_.detect_first_pass(rectified_, &result.ellipse_stats)
                    : ellipse_detector_.detect_first_pass(gray_, &result.ellipse_stats,
                                                          &rectifier_.point_map());
  result.timing.ellipses_ms = ms_since(t0);
  result.ellipses = static_cast<int>(ellipses_.size());

  const Eigen::Matrix3d K_rect = rectifier_.rectified_camera().K();
  const CameraMount mount = ardrone_mount(camera_);
  const Eigen::Matrix3d R_body_cam = mount.T_body_cam.linear();
  Eigen::Vector3d up = ctx.up_in_cam ? ctx.up_in_cam->normalized()
                                     : up_in_camera(ctx.attitude.value_or(EulerRpy{}), R_body_cam);
  const EulerRpy attitude =
      ctx.up_in_cam ? attitude_from_up(up, R_body_cam) : ctx.attitude.value_or(EulerRpy{});
  const Eigen::Vector3d forward = forward_in_camera(camera_);
  const PadImage pad_image{whole ? rectified_ : gray_, whole ? nullptr : &rectifier_};

  // Intensity of the source image at a rectified pixel.
  auto intensity = [&](double xr, double yr) -> float {
    if (whole) return sample_bilinear(rectified_, xr, yr);
    const Eigen::Vector2d p = rectifier_.unrectify_point({xr, yr});
    return sample_bilinear(gray_, p.x(), p.y());
  };
  // Mean intensity on the ellipse scaled by s about its centre.
  auto band_mean = [&](const Ellipse& e, double s) {
    double sum = 0;
    int n = 0;
    const double c = std::cos(e.theta), sn = std::sin(e.theta);
    for (int k = 0; k < 32; ++k) {
      const double t = k * (2.0 * kPi / 32.0);
      const double x = s * e.a * std::cos(t), y = s * e.b * std::sin(t);
      const float v = intensity(e.cx + c * x - sn * y, e.cy + sn * x + c * y);
      if (v >= 0) {
        sum += v;
        ++n;
      }
    }
    return n > 0 ? sum / n : -1.0;
  };

  // Step 3 on the solutions in their disambiguation's order (`ranked`, from rank_poses).
  auto match_ranked = [&](const std::vector<CirclePose>& solutions,
                          const std::vector<RankedPose>& ranked, double give_up) {
    // (conic_pose gives 0 or 2 solutions: no allocation per candidate for their order.)
    std::array<int, 2> order{};
    const size_t n_order = std::min(ranked.size(), order.size());
    for (size_t k = 0; k < n_order; ++k) order[k] = ranked[k].solution_index;
    return matcher_.match(pad_image, K_rect, solutions, forward,
                          std::span<const int>(order.data(), n_order), give_up);
  };

  double match_ms = 0, pose_ms = 0;
  // The ellipses already matched (the first pass's best): the second pass's list holds them too.
  std::vector<Ellipse> tried;
  int refined = 0;
  auto same = [](const Ellipse& x, const Ellipse& y) {
    return x.cx == y.cx && x.cy == y.cy && x.a == y.a && x.b == y.b && x.theta == y.theta;
  };
  // Steps 3-4 on the best max_candidates of ellipses_ not tried yet.
  auto match_candidates = [&] {
    const int n_try = std::min<int>(params_.max_candidates, static_cast<int>(ellipses_.size()));
    for (int i = 0; i < n_try; ++i) {
      Ellipse el = ellipses_[i];
      if (std::any_of(tried.begin(), tried.end(), [&](const Ellipse& o) { return same(o, el); }))
        continue;
      tried.push_back(el);
      // The ring's other edge (or a duplicate) of a pad already verified from its outer edge: the
      // same pad, deduplicated below anyway; not matched again.
      bool known = false;
      for (const PadDetection& d : result.detections) {
        const Ellipse& o = d.ellipse_rect;
        known |= !d.from_inner_edge &&
                 std::hypot(el.cx - o.cx, el.cy - o.cy) < std::max(2.0, 0.25 * o.b) &&
                 el.a < 1.1 * o.a && el.a > 0.7 * o.a && el.b < 1.1 * o.b && el.b > 0.7 * o.b;
      }
      if (known) continue;
      // Step 4a. Which edge of the ring is this? Outside the outer edge is the white quiet zone,
      // outside the inner edge the black ring.
      auto tp = Clock::now();
      const double inside = band_mean(el, 0.93), outside = band_mean(el, 1.07);
      bool inner = inside >= 0 && outside >= 0 && inside > outside + 15.0;
      double radius_used =
          inner ? params_.pad_radius_m * landpad_design::kRingInner : params_.pad_radius_m;
      std::vector<CirclePose> solutions =
          pad_solutions(el, K_rect, radius_used, params_.pad_radius_m);
      pose_ms += ms_since(tp);
      if (solutions.empty()) continue;

      // Step 4b first: disambiguation (pitch constraint / gravity). A candidate without a plausible
      // solution within the believable distance is no pad (e.g. a blob on the ceiling, far away):
      // the matcher is not run on it.
      tp = Clock::now();
      std::vector<RankedPose> ranked = rank_poses(solutions, up, params_.disambiguation);
      pose_ms += ms_since(tp);
      if (!any_believable(ranked, params_.max_distance_m)) continue;

      // Step 3. Landpad matching on both solutions (the implausible one's view of the H also
      // counts as evidence: at oblique views both homographies show it), the disambiguation's
      // preferred one first; the other is left when that one is hopeless
      // (PadDetectorParams::give_up_below_score).
      auto tm = Clock::now();
      const double give_up = el.b >= params_.refine_rejected_below_b_px
                                 ? params_.give_up_below_score
                                 : params_.give_up_small_below_score;
      LandpadMatch match = match_ranked(solutions, ranked, give_up);
      // Step 3a (not in the paper): a small candidate that the matcher rejects is matched once
      // more on the outer edge that the middle of its ring's band places
      // (PadDetectorParams::midline_rematch_below_b_px). Its score does not replace the
      // candidate's: step 3b's refinements go to the candidates the first match ranked.
      if (!match.is_landpad && el.b < params_.midline_rematch_below_b_px &&
          match.score >= params_.midline_rematch_from_score) {
        if (const std::optional<Ellipse> mid =
                ring_band_midline(el, inner ? landpad_design::kRingInner : 1.0, intensity)) {
          Ellipse outer = *mid;
          outer.a /= kRingBandMiddle;
          outer.b /= kRingBandMiddle;
          std::vector<CirclePose> sols =
              pad_solutions(outer, K_rect, params_.pad_radius_m, params_.pad_radius_m);
          std::vector<RankedPose> rk = rank_poses(sols, up, params_.disambiguation);
          if (!sols.empty() && any_believable(rk, params_.max_distance_m)) {
            LandpadMatch m = match_ranked(sols, rk, give_up);
            if (m.is_landpad && m.score >= params_.midline_rematch_min_score) {
              el = outer;
              inner = false;
              radius_used = params_.pad_radius_m;
              solutions = std::move(sols);
              ranked = std::move(rk);
              match = std::move(m);
            }
          }
        }
      }
      // Step 3b (not in the paper): a small candidate that the matcher rejects, but not by far,
      // gets its ellipse refined by the matcher itself (PadDetectorParams::refine_rejected_max).
      if (!match.is_landpad && el.b < params_.refine_rejected_below_b_px &&
          match.score >= params_.refine_rejected_min_score &&
          refined < params_.refine_rejected_max) {
        ++refined;
        if (auto rc = refine_candidate_by_match(refine_matcher_, pad_image, K_rect, el, radius_used,
                                                params_.pad_radius_m, forward);
            rc && rc->match.is_landpad && rc->match.score >= params_.refine_accept_min_score) {
          std::vector<RankedPose> rk = rank_poses(rc->solutions, up, params_.disambiguation);
          if (any_believable(rk, params_.max_distance_m)) {
            el = rc->ellipse;
            solutions = std::move(rc->solutions);
            ranked = std::move(rk);
            match = std::move(rc->match);
          }
        }
      }
      match_ms += ms_since(tm);
      if (!match.is_landpad) continue;

      // Step 4c (not in the paper): the pose from the middle of the ring's band
      // (PadDetectorParams::ring_midline_pose), if each solution has a midline counterpart.
      tp = Clock::now();
      bool from_midline = false;
      const std::optional<Ellipse> mid =
          params_.ring_midline_pose
              ? ring_band_midline(el, inner ? landpad_design::kRingInner : 1.0, intensity)
              : std::nullopt;
      if (mid) {
        if (auto replaced = midline_solutions(solutions, *mid, K_rect, params_.pad_radius_m)) {
          std::vector<RankedPose> rk = rank_poses(*replaced, up, params_.disambiguation);
          if (any_believable(rk, params_.max_distance_m)) {
            solutions = std::move(*replaced);
            ranked = std::move(rk);
            from_midline = true;
          }
        }
      }
      pose_ms += ms_since(tp);
      auto solution_match = [&](int solution_index) { return match.per_solution[solution_index]; };

      // Near-ties of the disambiguation go to the better match.
      tp = Clock::now();
      int chosen = ranked.front().solution_index;
      if (ranked.size() == 2 && ranked[0].plausible && ranked[1].plausible &&
          std::abs(ranked[0].tilt_from_up_rad - ranked[1].tilt_from_up_rad) < deg2rad(8.0)) {
        const SolutionMatch m0 = solution_match(ranked[0].solution_index);
        const SolutionMatch m1 = solution_match(ranked[1].solution_index);
        if (m1.evaluated && m1.score > m0.score + 0.05) chosen = ranked[1].solution_index;
      }
      PadDetection d;
      d.ellipse_rect = el;
      d.from_inner_edge = inner;
      d.residual = el.residual;
      const SolutionMatch sm = solution_match(chosen);
      d.match_score = sm.evaluated ? std::max(sm.score, match.score) : match.score;
      d.yaw_deg = sm.evaluated ? sm.yaw_deg : match.yaw_deg;
      d.R_cam_pad = sm.evaluated ? sm.R_cam_pad : match.R_cam_pad;
      d.center_cam_m = solutions[chosen].p_center_in_cam;
      d.normal_cam = solutions[chosen].n_in_cam;
      d.pose_from_ring_midline = from_midline;
      if (from_midline) {
        // The matcher's rotation was built on the edge's normal: turned onto the midline's.
        const Eigen::Vector3d n_matched = d.R_cam_pad.col(2);
        const Eigen::Vector3d n_new =
            n_matched.dot(d.normal_cam) >= 0 ? d.normal_cam : Eigen::Vector3d(-d.normal_cam);
        d.R_cam_pad =
            Eigen::Quaterniond::FromTwoVectors(n_matched, n_new).toRotationMatrix() * d.R_cam_pad;
        d.yaw_deg = pad_yaw_deg(d.R_cam_pad, forward);
      }
      d.distance_m = d.center_cam_m.norm();
      if (d.distance_m > params_.max_distance_m) {
        pose_ms += ms_since(tp);
        continue;
      }
      for (const auto& r : ranked) {
        PoseCandidate c;
        c.center_cam_m = r.pose.p_center_in_cam;
        c.normal_cam = r.pose.n_in_cam;
        c.tilt_from_up_deg = rad2deg(r.tilt_from_up_rad);
        c.plausible = r.plausible;
        const SolutionMatch m = solution_match(r.solution_index);
        c.match_score = m.evaluated ? m.score : -1.0;
        c.chosen = r.solution_index == chosen;
        d.candidates.push_back(c);
      }
      if (camera_ == CameraId::kFront)
        d.travel = travel_distance(d.center_cam_m, attitude, R_body_cam, params_.travel);
      // The outer circle in the calibration's undistorted image.
      const Eigen::Matrix3d C_outer_rect =
          inner ? project_circle(K_rect, d.R_cam_pad, d.center_cam_m, params_.pad_radius_m)
                : el.conic();
      if (auto g = ellipse_from_conic(rectifier_.conic_rect_to_calibrated(C_outer_rect)))
        d.ellipse_px = *g;
      pose_ms += ms_since(tp);
      result.detections.push_back(std::move(d));
    }
  };
  match_candidates();
  // The cascade: step 7 of the ellipse detector (the scale-aware second pass, which finds small
  // pads the first pass missed) only on frames where no landpad was verified; its time counts
  // under ellipses, its matches under match. ellipses_ is then the detector's full list (both
  // passes, as EllipseDetector::detect gives it), of which the untried best are matched.
  if (result.detections.empty() && params_.ellipse.refine_upsample >= 2) {
    t0 = Clock::now();
    ellipses_ = ellipse_detector_.detect_second_pass(&result.ellipse_stats, kPadBlobRegions);
    result.timing.ellipses_ms += ms_since(t0);
    result.ellipses = static_cast<int>(ellipses_.size());
    result.second_pass = true;
    match_candidates();
  }

  // One pad, one detection: both ring edges (and duplicates) give the same centre; keep the
  // outer edge's, then the better match.
  std::sort(result.detections.begin(), result.detections.end(),
            [](const PadDetection& a, const PadDetection& b) {
              if (a.from_inner_edge != b.from_inner_edge) return !a.from_inner_edge;
              return a.match_score > b.match_score;
            });
  std::vector<PadDetection> kept;
  for (auto& d : result.detections) {
    bool dup = false;
    for (const auto& k : kept)
      dup |= (d.center_cam_m - k.center_cam_m).norm() < 0.5 * params_.pad_radius_m;
    if (!dup) kept.push_back(std::move(d));
  }
  std::sort(kept.begin(), kept.end(), [](const PadDetection& a, const PadDetection& b) {
    return a.match_score > b.match_score;
  });
  result.detections = std::move(kept);
  result.timing.match_ms = match_ms;
  result.timing.pose_ms = pose_ms;
  result.timing.total_ms = ms_since(t_start);
  return result;
}

cv::Mat draw_detections(const cv::Mat& raw, const PadDetector& det, const DetectResult& result) {
  cv::Mat out;
  if (raw.channels() == 1)
    cv::cvtColor(raw, out, cv::COLOR_GRAY2BGR);
  else
    out = raw.clone();
  const Rectifier& rect = det.rectifier();
  const CameraInfo& cam = rect.camera();
  const double r = det.params().pad_radius_m;
  auto to_raw = [&](const Eigen::Vector3d& p_cam) -> std::optional<cv::Point2d> {
    if (p_cam.z() <= 1e-3) return std::nullopt;
    const Eigen::Vector2d px = cam.project(p_cam);
    return cv::Point2d(px.x(), px.y());
  };
  // Every ellipse found, thin grey.
  for (const auto& e : det.last_ellipses()) {
    std::vector<cv::Point> poly;
    for (int k = 0; k <= 48; ++k) {
      const double t = k * 2.0 * kPi / 48;
      const double x = e.a * std::cos(t), y = e.b * std::sin(t);
      const Eigen::Vector2d p =
          rect.unrectify_point({e.cx + std::cos(e.theta) * x - std::sin(e.theta) * y,
                                e.cy + std::sin(e.theta) * x + std::cos(e.theta) * y});
      poly.emplace_back(cvRound(p.x()), cvRound(p.y()));
    }
    cv::polylines(out, poly, false, cv::Scalar(150, 150, 150), 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < result.detections.size(); ++i) {
    const PadDetection& d = result.detections[i];
    const cv::Scalar green(40, 220, 40), red(40, 40, 230), blue(230, 120, 30);
    // The pad's outer circle and the H's axes, through the pose and the lens model.
    std::vector<cv::Point> circle;
    for (int k = 0; k <= 64; ++k) {
      const double t = k * 2.0 * kPi / 64;
      if (auto p = to_raw(d.center_cam_m +
                          d.R_cam_pad * Eigen::Vector3d(r * std::cos(t), r * std::sin(t), 0)))
        circle.emplace_back(cvRound(p->x), cvRound(p->y));
    }
    cv::polylines(out, circle, false, green, 2, cv::LINE_AA);
    const auto c = to_raw(d.center_cam_m);
    const auto ya = to_raw(d.center_cam_m + d.R_cam_pad * Eigen::Vector3d(0, 0.55 * r, 0));
    const auto yb = to_raw(d.center_cam_m - d.R_cam_pad * Eigen::Vector3d(0, 0.55 * r, 0));
    const auto xa = to_raw(d.center_cam_m + d.R_cam_pad * Eigen::Vector3d(0.35 * r, 0, 0));
    const auto xb = to_raw(d.center_cam_m - d.R_cam_pad * Eigen::Vector3d(0.35 * r, 0, 0));
    const auto n = to_raw(d.center_cam_m + d.normal_cam * 2.0 * r);
    if (c && ya && yb) cv::line(out, *yb, *ya, blue, 2, cv::LINE_AA);
    if (c && xa && xb) cv::line(out, *xb, *xa, blue, 1, cv::LINE_AA);
    if (c && n) cv::arrowedLine(out, *c, *n, red, 2, cv::LINE_AA, 0, 0.15);
    if (c) {
      char label[96];
      std::snprintf(label, sizeof(label), "%.2f m  yaw %.0f  ncc %.2f", d.distance_m, d.yaw_deg,
                    d.match_score);
      cv::putText(out, label, *c + cv::Point2d(12, -12), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(out, label, *c + cv::Point2d(12, -12), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace alight
