#include "alight/landpad/matcher.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "alight/core/landpad_design.h"
#include "alight/core/pad_yaw.h"
#include "alight/core/rotation.h"
#include "steps.h"

namespace alight {

namespace {

/// atan2 in degrees, |error| < 0.01 deg (odd minimax polynomial on [0, 1] plus octant folding);
/// a few times faster than std::atan2, which dominates the vote loop otherwise.
inline float fast_atan2_deg(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;  // atan(a), rad
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0.0f) r = 3.14159274f - r;
  if (y < 0.0f) r = -r;
  return r * 57.2957795f;
}

/// Bilinear sample of an 8-bit image, coordinates clamped to the image; false if outside.
inline bool sample_bilinear(const cv::Mat& g, double u, double v, float* out) {
  bool inside = true;
  if (!(u >= 0.0 && v >= 0.0 && u <= g.cols - 1.0 && v <= g.rows - 1.0)) {
    inside = u >= -0.5 && v >= -0.5 && u <= g.cols - 0.5 && v <= g.rows - 0.5;
    u = std::clamp(u, 0.0, g.cols - 1.0);
    v = std::clamp(v, 0.0, g.rows - 1.0);
    if (!(u >= 0.0)) u = 0.0;  // NaN
    if (!(v >= 0.0)) v = 0.0;
  }
  const int x0 = std::min(static_cast<int>(u), g.cols - 2),
            y0 = std::min(static_cast<int>(v), g.rows - 2);
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const uchar* r0 = g.ptr<uchar>(y0) + x0;
  const uchar* r1 = g.ptr<uchar>(y0 + 1) + x0;
  const float top = r0[0] + fx * (r0[1] - r0[0]);
  const float bot = r1[0] + fx * (r1[1] - r1[0]);
  *out = top + fy * (bot - top);
  return inside;
}

/// The Jacobian of the pad-plane-to-image homography H (pad units of r -> pixels) at the pad's
/// centre (pad point (0, 0)): pixels per unit of r; its singular values are about the ellipse's
/// semi-axes a and b, its left singular vectors their image directions.
inline Eigen::Matrix2d centre_jacobian(const Eigen::Matrix3d& H) {
  const Eigen::Vector3d qc = H.col(2);
  return (H.topLeftCorner<2, 2>() - qc.head<2>() * H.block<1, 2>(2, 0) / qc.z()) / qc.z();
}

}  // namespace

std::string LandpadMatchParams::validate() const {
  if (patch_size_px < 16 || patch_size_px > 512) return "patch_size_px must be in [16, 512]";
  if (!(patch_half_extent_r >= 1.0 && patch_half_extent_r <= 1.25))
    return "patch_half_extent_r must be in [1, 1.25] (the ring must be inside the patch)";
  if (!(inner_radius_r > landpad_design::kBarHalfHeight &&
        inner_radius_r < landpad_design::kRingInner))
    return "inner_radius_r must lie between the H's extent and the ring";
  if (histogram_bins < 2 || histogram_bins > 180) return "histogram_bins must be in [2, 180]";
  if (!(min_score >= -1.0 && min_score <= 1.0)) return "min_score must be in [-1, 1]";
  if (!(large_min_score >= -1.0 && large_min_score <= 1.0))
    return "large_min_score must be in [-1, 1]";
  if (!(large_from_b_px >= 0.0 && large_full_b_px > large_from_b_px))
    return "large_full_b_px must exceed large_from_b_px >= 0";
  if (!(min_contrast >= 0.0)) return "min_contrast must be non-negative";
  if (!(antialias_above_px > 0.0)) return "antialias_above_px must be positive";
  if (!(refine_range_deg >= 0.0 && refine_range_deg <= 45.0))
    return "refine_range_deg must be in [0, 45]";
  if (!(refine_min_grey_ncc >= -1.0 && refine_min_grey_ncc <= 1.0))
    return "refine_min_grey_ncc must be in [-1, 1]";
  if (!(flatten_half_r >= 0.0 && flatten_half_r <= 0.5))
    return "flatten_half_r must be in [0, 0.5]";
  if (!(flatten_blur_px >= 0.0)) return "flatten_blur_px must be >= 0";
  if (!(flatten_min_b_px >= 0.0)) return "flatten_min_b_px must be >= 0";
  if (!(blur_check_below_b_px >= 0.0)) return "blur_check_below_b_px must be >= 0";
  if (!(blur_check_min_binary >= -1.0 && blur_check_min_binary <= 1.0))
    return "blur_check_min_binary must be in [-1, 1]";
  if (!(blur_min_ncc > 0.0 && blur_min_ncc <= 1.0)) return "blur_min_ncc must be in (0, 1]";
  if (!(blur_min_margin_over_blob >= -2.0 && blur_min_margin_over_blob <= 2.0))
    return "blur_min_margin_over_blob must be in [-2, 2]";
  for (const double sg : blur_sigmas_px)
    if (!(sg > 0.0 && sg <= 5.0)) return "blur_sigmas_px must be in (0, 5]";
  return {};
}

LandpadMatcher::LandpadMatcher(const LandpadMatchParams& params) : params_(params) {
  const int N = params_.patch_size_px;
  const double step = 2.0 * params_.patch_half_extent_r / N;  // units of r per patch pixel
  // The pixels step 1 fills, row by row: the disc and a margin of 2.5 patch pixels.
  fill_begin_.assign(N, 0);
  fill_end_.assign(N, -1);
  filled_.assign(static_cast<size_t>(N) * N, 0);
  {
    const double c0 = 0.5 * N - 0.5;
    const double fill_radius2 = std::pow(1.0 + 2.5 * step, 2);
    for (int i = 0; i < N; ++i) {
      const double y = (c0 - i) * step;
      const double x_half = std::sqrt(std::max(0.0, fill_radius2 - y * y));
      fill_begin_[i] = std::max(0, static_cast<int>(std::ceil(c0 - x_half / step)));
      fill_end_[i] = std::min(N - 1, static_cast<int>(std::floor(c0 + x_half / step)));
      for (int j = fill_begin_[i]; j <= fill_end_[i]; ++j)
        filled_[static_cast<size_t>(i) * N + j] = 1;
    }
  }
  // Step 0: the reference top view, 4x4 supersampled (antialiased), 1 = black.
  reference_.create(N, N, CV_32FC1);
  constexpr int kSs = 4;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      int black = 0;
      for (int si = 0; si < kSs; ++si) {
        for (int sj = 0; sj < kSs; ++sj) {
          const double x = (j + (sj + 0.5) / kSs - 0.5 * N) * step;
          const double y = (0.5 * N - i - (si + 0.5) / kSs) * step;
          black += landpad_design::is_black(x, y) ? 1 : 0;
        }
      }
      reference_.at<float>(i, j) = static_cast<float>(black) / (kSs * kSs);
      const double x = (j + 0.5 - 0.5 * N) * step, y = (0.5 * N - i - 0.5) * step;
      const double rho = std::hypot(x, y);
      if (rho <= 1.0) disc_idx_.push_back(i * N + j);
      if (rho <= params_.inner_radius_r && i > 0 && j > 0 && i < N - 1 && j < N - 1) {
        inner_idx_.push_back(i * N + j);
        inner_x_.push_back(static_cast<float>(x));
        inner_y_.push_back(static_cast<float>(y));
        inner_xd_.push_back(x);
        inner_yd_.push_back(y);
        inner_quarter_idx_.push_back((N - 1 - j) * N + i);
      }
    }
  }
  double mean = 0.0;
  for (const int k : inner_idx_) mean += reference_.ptr<float>()[k];
  mean /= double(inner_idx_.size());
  ref_centered_inner_.reserve(inner_idx_.size());
  double ss = 0.0;
  for (const int k : inner_idx_) {
    const double d = reference_.ptr<float>()[k] - mean;
    ref_centered_inner_.push_back(static_cast<float>(d));
    ss += d * d;
  }
  ref_norm_inner_ = std::sqrt(ss);
  for (const size_t stride : {1, 2, 4}) {
    auto& rs = ref_sums_[stride == 1 ? 0 : stride == 2 ? 1 : 2];
    rs = {0.0, 0.0, 0.0};
    for (size_t m = 0; m < ref_centered_inner_.size(); m += stride) {
      rs[0] += 1.0;
      rs[1] += ref_centered_inner_[m];
      rs[2] += double(ref_centered_inner_[m]) * ref_centered_inner_[m];
    }
  }
}

SolutionMatch LandpadMatcher::match_solution(const PadImage& image, const Eigen::Matrix3d& K_rect,
                                             const CirclePose& pose,
                                             const Eigen::Vector3d& forward_in_cam) const {
  SolutionMatch out;
  const int N = params_.patch_size_px;
  const double step = 2.0 * params_.patch_half_extent_r / N;
  const double c0 = 0.5 * N - 0.5;  // patch centre in array coordinates

  // Step 1: rectify the candidate. The solution's plane-to-image homography (yaw 0: pad y along
  // the drone's forward direction projected on the pad) maps pad coordinates (units of r) to
  // rectified pixels; sample the image there (through the lens model for a raw image).
  const Eigen::Matrix3d R0 = rotation_from_normal_and_yaw(pose.n_in_cam, 0.0, forward_in_cam);
  const Eigen::Matrix3d H = homography_pad_to_image(pose, R0, K_rect);
  // Per-thread buffers, reused across candidates (no allocation per call).
  thread_local std::vector<float> base;
  base.assign(static_cast<size_t>(N) * N, 0.0f);
  // Anti-aliasing: when a patch pixel covers more than two image pixels (a large candidate),
  // average 2x2 samples per patch pixel; point samples would give jagged, axis-biased edges.
  const Eigen::Vector3d qc = H.col(2);
  if (!(qc.z() > 0.0)) return out;
  const double pixels_per_step =
      step * std::max(H.col(0).head<2>().norm(), H.col(1).head<2>().norm()) / qc.z();
  const int ss = pixels_per_step > params_.antialias_above_px ? 2 : 1;
  const Eigen::Vector3d dq_x = H.col(0) * step;  // q changes linearly along a patch row
  const float inv_ss2 = 1.0f / static_cast<float>(ss * ss);
  int outside = 0, sampled = 0;
  // Image position of pad point (x, y) (units of r), or false if the plane is behind the camera.
  auto to_image = [&](const Eigen::Vector3d& q, Eigen::Vector2d* px) {
    if (!(q.z() > 0.0)) return false;
    const double iz = 1.0 / q.z();
    *px = Eigen::Vector2d(q.x() * iz, q.y() * iz);
    if (image.rectifier != nullptr) *px = image.rectifier->unrectify_point(*px);
    return true;
  };
  if (ss == 1) {
    for (int i = 0; i < N; ++i) {
      const double y = (c0 - i) * step;
      const int j_begin = fill_begin_[i], j_end = fill_end_[i];  // the row inside the disc
      if (j_begin > j_end) continue;
      // The map is evaluated exactly at every other patch pixel of the row (and its last one);
      // the pixels between take the midpoint of their neighbours' positions (one patch pixel
      // spans at most antialias_above_px image pixels here: the map's curvature over two of
      // them moves a position by far less than 0.01 px).
      thread_local std::vector<Eigen::Vector2d> pos;
      pos.resize(static_cast<size_t>(N));
      Eigen::Vector3d q = H * Eigen::Vector3d((j_begin - c0) * step, y, 1.0);
      const Eigen::Vector3d dq_x2 = 2.0 * dq_x;
      int j = j_begin;
      for (; j <= j_end; j += 2, q += dq_x2)
        if (!to_image(q, &pos[j])) return out;  // the plane is behind the camera
      if (j - 2 != j_end) {
        q = H * Eigen::Vector3d((j_end - c0) * step, y, 1.0);
        if (!to_image(q, &pos[j_end])) return out;
      }
      for (j = j_begin + 1; j < j_end; j += 2) pos[j] = 0.5 * (pos[j - 1] + pos[j + 1]);
      float* row = &base[static_cast<size_t>(i) * N];
      for (j = j_begin; j <= j_end; ++j) {
        float val = 0.0f;
        if (!sample_bilinear(image.gray, pos[j].x(), pos[j].y(), &val)) ++outside;
        ++sampled;
        row[j] = val;
      }
    }
  } else {
    // Large candidates, 2x2 samples per patch pixel at a quarter pixel from its corners: the
    // lens and perspective map is smooth over one patch pixel (a few image pixels), so it is
    // evaluated exactly at the patch pixels' corners only and interpolated bilinearly for the
    // samples (a quarter of the unrectify calls; position error well below 0.01 px).
    thread_local std::vector<Eigen::Vector2d> corners;
    const std::vector<int>& jb = fill_begin_;
    const std::vector<int>& je = fill_end_;
    corners.resize(static_cast<size_t>(N + 1) * (N + 1));
    // Corner row ci bounds patch rows ci - 1 and ci.
    for (int ci = 0; ci <= N; ++ci) {
      int lo = N + 1, hi = -1;
      for (const int i : {ci - 1, ci}) {
        if (i < 0 || i >= N || jb[i] > je[i]) continue;
        lo = std::min(lo, jb[i]);
        hi = std::max(hi, je[i] + 1);
      }
      if (lo > hi) continue;
      const double yc = (0.5 * N - ci) * step;
      Eigen::Vector3d q = H * Eigen::Vector3d((lo - 0.5 * N) * step, yc, 1.0);
      Eigen::Vector2d* crow = &corners[static_cast<size_t>(ci) * (N + 1)];
      for (int cj = lo; cj <= hi; ++cj, q += dq_x)
        if (!to_image(q, &crow[cj])) return out;  // the plane is behind the camera
    }
    constexpr double kW[2] = {0.75, 0.25};  // weight of the near corner for the two samples
    // The two sample rows of patch row i, interpolated once per corner column (each corner
    // column serves the patch pixels on both of its sides).
    thread_local std::vector<Eigen::Vector2d> sub;
    sub.resize(2 * static_cast<size_t>(N + 1));
    for (int i = 0; i < N; ++i) {
      if (jb[i] > je[i]) continue;
      const Eigen::Vector2d* top = &corners[static_cast<size_t>(i) * (N + 1)];
      const Eigen::Vector2d* bot = top + (N + 1);
      for (int si = 0; si < 2; ++si) {
        const double wt = kW[si];
        Eigen::Vector2d* srow = &sub[static_cast<size_t>(si) * (N + 1)];
        for (int cj = jb[i]; cj <= je[i] + 1; ++cj) srow[cj] = wt * top[cj] + (1.0 - wt) * bot[cj];
      }
      float* row = &base[static_cast<size_t>(i) * N];
      for (int j = jb[i]; j <= je[i]; ++j) {
        float acc = 0.0f;
        for (int si = 0; si < 2; ++si) {
          const Eigen::Vector2d& l = sub[static_cast<size_t>(si) * (N + 1) + j];
          const Eigen::Vector2d& r = (&l)[1];
          for (int sj = 0; sj < 2; ++sj) {
            const double wl = kW[sj];
            const Eigen::Vector2d px = wl * l + (1.0 - wl) * r;
            float val = 0.0f;
            if (!sample_bilinear(image.gray, px.x(), px.y(), &val)) ++outside;
            ++sampled;
            acc += val;
          }
        }
        row[j] = acc * inv_ss2;
      }
    }
  }
  if (outside > sampled / 4) return out;  // mostly off the image: nothing to verify
  out.evaluated = true;

  // Step 1b (not in the paper): flatten uneven light, base /= its white level (the closing;
  // LandpadMatchParams::flatten_half_r), rescaled by the white level's mean over the disc so that
  // grey-level thresholds keep their meaning. Outside the filled disc base is 0: neutral for the
  // max filter; those pixels are set to +inf for the min filter.
  // The pad's smaller image scale at its centre (px per unit of r: about the ellipse's minor
  // semi-axis b), the smaller singular value of the homography's Jacobian there.
  double b_px = 0.0;
  {
    const Eigen::Matrix2d J = centre_jacobian(H);
    const double e = 0.5 * (J.squaredNorm());
    const double d = std::abs(J.determinant());
    b_px = std::sqrt(std::max(0.0, e - std::sqrt(std::max(0.0, e * e - d * d))));
  }
  out.b_px = b_px;
  // The square grows by the blur a small pad may carry, in units of r (at most 0.45 r: some white
  // of the interior is always within it).
  const double half_r =
      std::min(0.45, params_.flatten_half_r + params_.flatten_blur_px / std::max(1.0, b_px));
  const int flatten_k =
      params_.flatten_half_r > 0 ? static_cast<int>(std::lround(half_r / step)) : 0;
  if (flatten_k >= 1 && b_px >= params_.flatten_min_b_px) {
    // At half resolution (2 x 2 maxima: the white level is smooth but for a shadow's edge, which
    // then lands within one patch pixel), a quarter of the pixels and half the square.
    const int M = N / 2;
    const int kh = std::max(1, static_cast<int>(std::lround(0.5 * flatten_k)));
    thread_local cv::Mat pooled, white_half;
    pooled.create(M, M, CV_32FC1);
    thread_local std::vector<std::uint8_t> inside;
    inside.assign(static_cast<size_t>(M) * M, 0);
    for (int i = 0; i < M; ++i) {
      float* prow = pooled.ptr<float>(i);
      for (int j = 0; j < M; ++j) {
        const size_t k0 = static_cast<size_t>(2 * i) * N + 2 * j, k1 = k0 + N;
        prow[j] = std::max(std::max(base[k0], base[k0 + 1]), std::max(base[k1], base[k1 + 1]));
        inside[static_cast<size_t>(i) * M + j] =
            filled_[k0] | filled_[k0 + 1] | filled_[k1] | filled_[k1 + 1];
      }
    }
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kh + 1, 2 * kh + 1));
    cv::dilate(pooled, white_half, kernel);
    float* wh = white_half.ptr<float>();
    for (int k = 0; k < M * M; ++k)
      if (!inside[static_cast<size_t>(k)]) wh[k] = std::numeric_limits<float>::max();
    cv::erode(white_half, white_half, kernel);
    thread_local std::vector<float> white;
    white.resize(static_cast<size_t>(N) * N);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) white[static_cast<size_t>(i) * N + j] = wh[(i / 2) * M + j / 2];
    const float* w = white.data();
    double mean_white = 0.0;
    for (const int k : disc_idx_) mean_white += w[k];
    mean_white /= static_cast<double>(disc_idx_.size());
    for (int k = 0; k < N * N; ++k)
      if (filled_[static_cast<size_t>(k)] && w[k] > 1.0f)
        base[static_cast<size_t>(k)] =
            std::min(255.0f, base[static_cast<size_t>(k)] * static_cast<float>(mean_white) / w[k]);
  }

  // Step 2: Otsu's threshold over the disc (ring + interior: bimodal for any ringed marker).
  const auto otsu = landpad_steps::otsu_threshold(base.data(), disc_idx_);
  if (!otsu.valid || otsu.mean_bright - otsu.mean_dark < params_.min_contrast) {
    out.score = 0.0;
    return out;
  }

  // Step 3: dominant lines inside the ring: gradient orientation of the canonical patch, votes
  // weighted by magnitude, the paper's 18-bin histogram, alpha = mean of the winning bin (with
  // the bin-edge refinement of steps.h).
  const float contrast = static_cast<float>(otsu.mean_bright - otsu.mean_dark);
  const float min_grad = 0.15f * contrast;
  thread_local std::vector<landpad_steps::LineVote> votes;
  votes.clear();
  for (const int k : inner_idx_) {
    const float gx = base[k + 1] - base[k - 1];  // along +x (pad)
    const float gy = base[k - N] - base[k + N];  // along +y (pad y is up, rows go down)
    const float mag = std::sqrt(gx * gx + gy * gy);
    if (mag < min_grad) continue;
    votes.push_back({fast_atan2_deg(gy, gx) + 90.0, mag});  // line direction = gradient + 90
  }
  auto alpha = landpad_steps::dominant_line_angle_deg(votes, params_.histogram_bins, 2);
  if (!alpha) {
    out.score = 0.0;
    return out;
  }
  // Refinement (not in the paper): gradient orientations of sharp, resampled edges are biased
  // toward the patch axes and diagonals by several degrees. The second moments of the dark
  // mass inside the ring are not: for the H the major axis lies along the bars (moment ratio
  // about 1.5). Accept it when it agrees with the histogram's line (or its normal) within 30 deg.
  {
    double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m02 = 0, m11 = 0;
    const float inv_contrast = 1.0f / contrast;
    const float bright = static_cast<float>(otsu.mean_bright);
    // (inner_xd_, inner_yd_: (j - c0) step and (c0 - i) step of the pixel, precomputed.)
    for (size_t m = 0; m < inner_idx_.size(); ++m) {
      const float w = std::clamp((bright - base[inner_idx_[m]]) * inv_contrast, 0.0f, 1.0f);
      if (w <= 0.0f) continue;
      const double x = inner_xd_[m], y = inner_yd_[m];
      m00 += w;
      m10 += w * x;
      m01 += w * y;
      m20 += w * x * x;
      m02 += w * y * y;
      m11 += w * x * y;
    }
    if (m00 > 0.0) {
      const double mx = m10 / m00, my = m01 / m00;
      const double mu20 = m20 / m00 - mx * mx, mu02 = m02 / m00 - my * my;
      const double mu11 = m11 / m00 - mx * my;
      const double anisotropy = std::hypot(mu20 - mu02, 2.0 * mu11) / (mu20 + mu02);
      if (anisotropy > 0.05) {
        double major = rad2deg(0.5 * std::atan2(2.0 * mu11, mu20 - mu02));
        // bring to the alpha line or its normal, whichever is closer
        for (const double cand : {major, major + 90.0}) {
          const double d = wrap_yaw_mod180_deg(cand - *alpha);
          if (std::abs(d) < 30.0) {
            alpha = std::fmod(*alpha + d + 360.0, 180.0);
            break;
          }
        }
      }
    }
  }
  out.alpha_deg = *alpha;

  // Step 4: rotate so the bars are vertical: the true pad y axis lies at angle alpha in this
  // patch, i.e. at yaw = alpha - 90 deg from the patch's y axis (CCW about the normal). The
  // alternative hypothesis (the crossbar's direction won) is the exact quarter turn of it.
  const float inv_step = static_cast<float>(1.0 / step);
  const float c0f = static_cast<float>(c0);
  // The base patch at pad point (x, y) (pad pixels from the centre) turned by (cy, sy) = (cos,
  // sin) of the yaw: bilinear, always inside (the base patch has a margin).
  auto sample_turned = [&](float cy, float sy, float x, float y) {
    const float jb = (cy * x - sy * y) * inv_step + c0f;  // in the base patch
    const float ib = c0f - (sy * x + cy * y) * inv_step;
    const int j0 = static_cast<int>(jb), i0 = static_cast<int>(ib);  // positive: inside
    const float fx = jb - static_cast<float>(j0), fy = ib - static_cast<float>(i0);
    const float* r0 = &base[static_cast<size_t>(i0) * N + j0];
    const float* r1 = r0 + N;
    const float top = r0[0] + fx * (r0[1] - r0[0]);
    const float bot = r1[0] + fx * (r1[1] - r1[0]);
    return top + fy * (bot - top);
  };
  // The base patch rotated by yaw, sampled at inner_idx_[m] for m = first, first + stride, ...
  auto rotated = [&](double yaw_deg, size_t first, size_t stride, auto&& sink) {
    const float cy = static_cast<float>(std::cos(deg2rad(yaw_deg)));
    const float sy = static_cast<float>(std::sin(deg2rad(yaw_deg)));
    for (size_t m = first; m < inner_idx_.size(); m += stride) sink(m, sample_turned(cy, sy, inner_x_[m], inner_y_[m]));
  };
  // Grey-level NCC with the reference (1 = black, hence the sign), over every stride-th pixel
  // of the disc (float sums: a few thousand values of at most 255 x 1). K yaws are scored in one
  // pass over the pixels: each keeps its own sums in the same order as a pass of its own would
  // (identical scores), and the K independent chains of float additions overlap instead of
  // waiting on each other.
  auto grey_ncc_n = [&]<size_t K>(const std::array<double, K>& yaws_deg, size_t stride) {
    std::array<float, K> cy, sy, sv, svv, svr;
    for (size_t a = 0; a < K; ++a) {
      cy[a] = static_cast<float>(std::cos(deg2rad(yaws_deg[a])));
      sy[a] = static_cast<float>(std::sin(deg2rad(yaws_deg[a])));
      sv[a] = svv[a] = svr[a] = 0.0f;
    }
    for (size_t m = 0; m < inner_idx_.size(); m += stride) {
      const float x = inner_x_[m], y = inner_y_[m], r = ref_centered_inner_[m];
      for (size_t a = 0; a < K; ++a) {
        const float v = sample_turned(cy[a], sy[a], x, y);
        sv[a] += v;
        svv[a] += v * v;
        svr[a] += v * r;
      }
    }
    const auto& rs = ref_sums_[stride == 1 ? 0 : stride == 2 ? 1 : 2];
    const double n = rs[0];
    const double var_r = rs[2] - rs[1] * rs[1] / n;
    std::array<double, K> scores;
    for (size_t a = 0; a < K; ++a) {
      const double var_v = double(svv[a]) - double(sv[a]) * sv[a] / n;
      scores[a] = var_v > 1e-6 && var_r > 1e-12
                   ? -(double(svr[a]) - double(sv[a]) * rs[1] / n) / std::sqrt(var_v * var_r)
                   : 0.0;
    }
    return scores;
  };
  double yaw0_deg = *alpha - 90.0;
  if (params_.refine_range_deg > 0.0) {
    // The hypothesis first (bars or crossbar along alpha: 90 deg apart, never confused by a few
    // degrees), then a coarse scan (every 4th pixel) and two halvings around the better one
    // (every 2nd, then every pixel), a parabola through the last three samples.
    // (The hypothesis' score is the coarse scan's centre sample: computed once.)
    const auto s_pair = grey_ncc_n(std::array<double, 2>{yaw0_deg + 90.0, yaw0_deg}, 4);
    const double s_alt = s_pair[0], s_hyp = s_pair[1];
    double s_centre = s_hyp;
    if (s_alt > s_hyp) yaw0_deg += 90.0, s_centre = s_alt;
    const double range = params_.refine_range_deg;
    const int coarse_n = std::max(1, static_cast<int>(std::ceil(range / 5.0)));
    const double coarse_step = range / coarse_n;
    // The coarse samples k = -coarse_n..coarse_n (k = 0 known), three per pass.
    thread_local std::vector<double> coarse;
    coarse.assign(2 * static_cast<size_t>(coarse_n) + 1, s_centre);
    for (int k = -coarse_n; k <= coarse_n;) {
      std::array<int, 3> ks{};
      size_t cnt = 0;
      for (; k <= coarse_n && cnt < 3; ++k)
        if (k != 0) ks[cnt++] = k;
      if (cnt == 0) break;
      for (size_t c = cnt; c < 3; ++c) ks[c] = ks[0];  // padding: a repeated sample
      const auto sc = grey_ncc_n(std::array<double, 3>{yaw0_deg + ks[0] * coarse_step,
                                                       yaw0_deg + ks[1] * coarse_step,
                                                       yaw0_deg + ks[2] * coarse_step},
                                 4);
      for (size_t c = 0; c < cnt; ++c) coarse[static_cast<size_t>(ks[c] + coarse_n)] = sc[c];
    }
    double best = yaw0_deg, best_s = -2.0;
    for (int k = -coarse_n; k <= coarse_n; ++k) {
      const double sc = coarse[static_cast<size_t>(k + coarse_n)];
      if (sc > best_s) best_s = sc, best = yaw0_deg + k * coarse_step;
    }
    if (best_s < params_.refine_min_grey_ncc) {
      yaw0_deg = best;  // no pad: the fine steps are skipped
    } else {
      double h = 0.5 * coarse_step;
      const auto s2 = grey_ncc_n(std::array<double, 3>{best, best - h, best + h}, 2);
      best_s = s2[0];
      const double sm1 = s2[1], sp1 = s2[2];
      if (sm1 > best_s && sm1 >= sp1) best -= h;
      else if (sp1 > best_s) best += h;
      h *= 0.5;
      const auto s1 = grey_ncc_n(std::array<double, 3>{best, best - h, best + h}, 1);
      const double s0 = s1[0], sm = s1[1], sp = s1[2];
      const double den = sm - 2.0 * s0 + sp;
      if (den < 0.0) best += std::clamp(0.5 * h * (sm - sp) / den, -h, h);
      else if (sm > s0 || sp > s0) best += sm > sp ? -h : h;
      yaw0_deg = best;
    }
    out.alpha_deg = std::fmod(std::fmod(yaw0_deg + 90.0, 180.0) + 180.0, 180.0);
  }
  thread_local std::vector<float> rot;
  rot.assign(static_cast<size_t>(N) * N, 0.0f);
  rotated(yaw0_deg, 0, 1, [&](size_t m, float v) { rot[inner_idx_[m]] = v; });

  // Step 5: binarise with Otsu's threshold and correlate with the reference inside the ring.
  const float thr = static_cast<float>(otsu.threshold + 0.5);
  const double n = static_cast<double>(inner_idx_.size());
  double best_score = -2.0, best_yaw = yaw0_deg;
  for (int hyp = 0; hyp < 2; ++hyp) {
    double dot = 0.0, n_black = 0.0;
    for (size_t m = 0; m < inner_idx_.size(); ++m) {
      // hyp 1: quarter turn, P2(i, j) = P1(N - 1 - j, i).
      const float v = rot[hyp == 0 ? inner_idx_[m] : inner_quarter_idx_[m]];
      if (v < thr) {
        dot += ref_centered_inner_[m];
        n_black += 1.0;
      }
    }
    const double var_c = n_black * (1.0 - n_black / n);
    const double score =
        var_c > 0.5 ? dot / std::sqrt(var_c * ref_norm_inner_ * ref_norm_inner_) : 0.0;
    if (score > best_score) {
      best_score = score;
      best_yaw = yaw0_deg + 90.0 * hyp;
    }
  }
  // Step 5b (not in the paper): a small pad that blur took its bars from is compared with the
  // blurred design instead (LandpadMatchParams::blur_*).
  if (best_score < params_.min_score && best_score >= params_.blur_check_min_binary &&
      b_px < params_.blur_check_below_b_px) {
    const double blurred = blurred_design_ncc(H, best_yaw, base);
    if (blurred >= params_.blur_min_ncc)
      best_score = std::max(best_score, blurred - (params_.blur_min_ncc - params_.min_score));
  }
  out.score = std::clamp(best_score, -1.0, 1.0);
  out.R_cam_pad = rotation_from_normal_and_yaw(pose.n_in_cam, deg2rad(best_yaw), forward_in_cam);
  out.yaw_deg = pad_yaw_deg(out.R_cam_pad, forward_in_cam);
  return out;
}

double LandpadMatcher::blurred_design_ncc(const Eigen::Matrix3d& H, double yaw_deg,
                                          const std::vector<float>& base) const {
  namespace d = landpad_design;
  const int N = params_.patch_size_px;
  const double step = 2.0 * params_.patch_half_extent_r / N;
  const double c0 = 0.5 * N - 0.5;
  // The image is rendered on a grid of 1 px cells aligned with the ellipse's axes (u1 the
  // major, u2 the minor direction at the pad's centre, the singular vectors of the homography's
  // Jacobian there), centred on the pad's image centre c.
  const Eigen::Vector3d qc = H.col(2);
  const Eigen::Vector2d c = qc.head<2>() / qc.z();
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(centre_jacobian(H), Eigen::ComputeFullU);
  const Eigen::Vector2d u1 = svd.matrixU().col(0), u2 = svd.matrixU().col(1);
  double sigma_max = 0.0;
  for (const double sg : params_.blur_sigmas_px) sigma_max = std::max(sigma_max, sg);
  const int margin = static_cast<int>(std::ceil(3.0 * sigma_max)) + 2;
  // Half sizes: the ring's extent (perspective makes the far half larger: 15 %) and the margin.
  const int S0 = static_cast<int>(std::ceil(1.15 * svd.singularValues()(0))) + margin;
  const int T0 = static_cast<int>(std::ceil(1.15 * svd.singularValues()(1))) + margin;
  const int W = 2 * S0 + 1, Hh = 2 * T0 + 1;
  // At most about 0.3 ms per check: a 10 px thin ellipse over 100 px long is a view beyond 84 deg.
  if (W * Hh > 12000) return -2.0;
  thread_local cv::Mat design, blob, blurred;
  design.create(Hh, W, CV_32FC1);
  blob.create(Hh, W, CV_32FC1);
  // The blob: the H's box |x| <= bar outer x, |y| <= bar half height, uniformly as dark as the
  // H is on average over it.
  const double h_area = 4.0 * (d::kBarOuterX - d::kBarInnerX) * d::kBarHalfHeight +
                        4.0 * d::kBarInnerX * d::kCrossHalfHeight;
  const float blob_dark = static_cast<float>(h_area / (4.0 * d::kBarOuterX * d::kBarHalfHeight));
  const Eigen::Matrix3d H_inv = H.inverse();
  const double cy = std::cos(deg2rad(yaw_deg)), sy = std::sin(deg2rad(yaw_deg));
  for (int i = 0; i < Hh; ++i) {
    float* drow = design.ptr<float>(i);
    float* brow = blob.ptr<float>(i);
    for (int j = 0; j < W; ++j) {
      float dark = 0.0f, dark_blob = 0.0f;
      for (const double dt : {-0.25, 0.25}) {  // 2 x 2 samples per cell
        for (const double ds : {-0.25, 0.25}) {
          const Eigen::Vector2d px = c + (j - S0 + ds) * u1 + (i - T0 + dt) * u2;
          const Eigen::Vector3d q = H_inv * Eigen::Vector3d(px.x(), px.y(), 1.0);
          if (!(q.z() > 0.0)) continue;
          // Pad frame at yaw 0 -> the reference's frame: turned back by the yaw.
          const double xb = q.x() / q.z(), yb = q.y() / q.z();
          const double x = cy * xb + sy * yb, y = -sy * xb + cy * yb;
          dark += d::is_black(x, y) ? 0.25f : 0.0f;
          const double rho2 = x * x + y * y;
          if (rho2 <= 1.0 && rho2 >= d::kRingInner * d::kRingInner)
            dark_blob += 0.25f;
          else if (std::abs(x) <= d::kBarOuterX && std::abs(y) <= d::kBarHalfHeight)
            dark_blob += 0.25f * blob_dark;
        }
      }
      drow[j] = dark;
      brow[j] = dark_blob;
    }
  }
  // The patch's values over the inner disc (as step 5 sees them, turned by the yaw) and where
  // those pad points fall on the grid.
  const size_t n = inner_idx_.size();
  thread_local std::vector<float> v, gs, gt;
  v.resize(n);
  gs.resize(n);
  gt.resize(n);
  double sum_v = 0.0;
  for (size_t m = 0; m < n; ++m) {
    const double xr = inner_xd_[m], yr = inner_yd_[m];
    const double x = cy * xr - sy * yr, y = sy * xr + cy * yr;  // pad frame at yaw 0
    const double jb = x / step + c0, ib = c0 - y / step;        // inside: the patch's margin
    const int j0 = static_cast<int>(jb), i0 = static_cast<int>(ib);
    const float fx = static_cast<float>(jb - j0), fy = static_cast<float>(ib - i0);
    const float* r0 = &base[static_cast<size_t>(i0) * N + j0];
    const float* r1 = r0 + N;
    const float top = r0[0] + fx * (r0[1] - r0[0]), bot = r1[0] + fx * (r1[1] - r1[0]);
    v[m] = top + fy * (bot - top);
    sum_v += v[m];
    const Eigen::Vector3d q = H * Eigen::Vector3d(x, y, 1.0);
    const Eigen::Vector2d p = q.head<2>() / q.z() - c;
    gs[m] = static_cast<float>(std::clamp(u1.dot(p) + S0, 0.0, W - 1.001));
    gt[m] = static_cast<float>(std::clamp(u2.dot(p) + T0, 0.0, Hh - 1.001));
  }
  const double mean_v = sum_v / static_cast<double>(n);
  double var_v = 0.0;
  for (const float x : v) var_v += (x - mean_v) * (x - mean_v);
  if (var_v < 1e-6) return -2.0;
  // Grey NCC of the patch with a blurred rendering (1 = dark, hence the sign).
  auto ncc = [&](const cv::Mat& img) {
    double se = 0.0, see = 0.0, sev = 0.0;
    for (size_t m = 0; m < n; ++m) {
      const int x0 = static_cast<int>(gs[m]), y0 = static_cast<int>(gt[m]);
      const float fx = gs[m] - static_cast<float>(x0), fy = gt[m] - static_cast<float>(y0);
      const float* r0 = img.ptr<float>(y0) + x0;
      const float* r1 = img.ptr<float>(y0 + 1) + x0;
      const float top = r0[0] + fx * (r0[1] - r0[0]), bot = r1[0] + fx * (r1[1] - r1[0]);
      const double e = top + fy * (bot - top);
      se += e;
      see += e * e;
      sev += e * (v[m] - mean_v);
    }
    const double var_e = see - se * se / static_cast<double>(n);
    return var_e > 1e-9 ? -sev / std::sqrt(var_e * var_v) : -2.0;
  };
  double best = -2.0, best_sigma = 0.0;
  for (const double sg : params_.blur_sigmas_px) {
    cv::GaussianBlur(design, blurred, cv::Size(0, 0), sg, sg, cv::BORDER_REPLICATE);
    const double score = ncc(blurred);
    if (score > best) best = score, best_sigma = sg;
  }
  if (best < params_.blur_min_ncc) return best;
  cv::GaussianBlur(blob, blurred, cv::Size(0, 0), best_sigma, best_sigma, cv::BORDER_REPLICATE);
  return best - ncc(blurred) >= params_.blur_min_margin_over_blob ? best : -2.0;
}

LandpadMatch LandpadMatcher::match(const PadImage& image, const Eigen::Matrix3d& K_rect,
                                   const std::vector<CirclePose>& solutions,
                                   const Eigen::Vector3d& forward_in_cam,
                                   std::span<const int> order, double give_up_below) const {
  LandpadMatch m;
  if (image.gray.empty() || image.gray.type() != CV_8UC1 || image.gray.cols < 2 ||
      image.gray.rows < 2)
    return m;
  m.per_solution.assign(solutions.size(), SolutionMatch{});
  const size_t n = order.empty() ? solutions.size() : order.size();
  for (size_t k = 0; k < n; ++k) {
    const size_t i = order.empty() ? k : static_cast<size_t>(order[k]);
    if (i >= solutions.size() || m.per_solution[i].evaluated)
      continue;  // (a bad or repeated index)
    m.per_solution[i] = match_solution(image, K_rect, solutions[i], forward_in_cam);
    const SolutionMatch& s = m.per_solution[i];
    if (s.evaluated && s.score > m.score) {
      m.score = s.score;
      m.best_solution = static_cast<int>(i);
      m.yaw_deg = s.yaw_deg;
      m.R_cam_pad = s.R_cam_pad;
    }
    if (s.evaluated && s.score < give_up_below) break;
  }
  m.is_landpad =
      m.best_solution >= 0 &&
      m.score >= params_.min_score_at(m.per_solution[static_cast<size_t>(m.best_solution)].b_px);
  return m;
}

}  // namespace alight
