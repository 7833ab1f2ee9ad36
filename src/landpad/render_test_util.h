#pragma once
// A small ray-casting renderer for the matcher's tests: a plane carrying a pad design (a
// function of pad coordinates in units of r) seen through a pinhole camera (rectified image) or
// through the real lens model (raw image), supersampled.

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/core.hpp>
#include <random>

#include "alight/camera/camera_model.h"
#include "alight/core/landpad_design.h"

namespace alight::test {

/// True where the design is black, (x, y) in units of r in the pad frame.
using PadDesign = std::function<bool(double x, double y)>;

struct RenderOptions {
  int width = 640;
  int height = 360;
  int supersampling = 3;  ///< per axis
  double black = 35.0, white = 215.0;
  double noise_sigma = 0.0;  ///< additive Gaussian noise, grey levels
  unsigned seed = 1;
  /// If set, render the raw distorted image of this camera instead of the rectified one.
  const CameraInfo* distorted = nullptr;
};

inline cv::Mat render_pad(const Eigen::Matrix3d& K_rect, const Eigen::Matrix3d& R_cam_pad,
                          const Eigen::Vector3d& p_pad_in_cam, double r, const PadDesign& design,
                          const RenderOptions& o = {}) {
  cv::Mat img(o.height, o.width, CV_8UC1);
  const Eigen::Matrix3d Kinv = K_rect.inverse();
  const Eigen::Vector3d n = R_cam_pad.col(2);
  const double nc = n.dot(p_pad_in_cam);
  auto shade = [&](const Eigen::Vector3d& ray) -> double {
    const double nd = n.dot(ray);
    if (std::abs(nd) < 1e-12) return 200.0;
    const double t = nc / nd;
    if (t <= 0.0) return 200.0;  // looking away from the plane (sky)
    const Eigen::Vector3d q = R_cam_pad.transpose() * (t * ray - p_pad_in_cam) / r;
    if (landpad_design::inside_square(q.x(), q.y()))
      return design(q.x(), q.y()) ? o.black : o.white;
    // Textured floor: a checkerboard of 0.6 r squares.
    const int cx = static_cast<int>(std::floor(q.x() / 0.6)),
              cy = static_cast<int>(std::floor(q.y() / 0.6));
    return ((cx + cy) & 1) ? 95.0 : 150.0;
  };
  auto ray_of = [&](double u, double v) -> Eigen::Vector3d {
    if (o.distorted != nullptr) {
      const Eigen::Vector2d xn = o.distorted->pixel_to_normalized({u, v});
      return {xn.x(), xn.y(), 1.0};
    }
    return Kinv * Eigen::Vector3d(u, v, 1.0);
  };
  // Bounding box of the quiet square (supersampled there only).
  double u0 = o.width, v0 = o.height, u1 = -1, v1 = -1;
  const double hs = 0.5 * landpad_design::kQuietSquareSide;
  bool behind = false;
  for (int k = 0; k < 4 * 32; ++k) {
    const int side = k / 32;
    const double s = -hs + 2 * hs * (k % 32) / 31.0;
    const double x = side == 0 ? s : side == 1 ? hs : side == 2 ? -s : -hs;
    const double y = side == 0 ? -hs : side == 1 ? s : side == 2 ? hs : -s;
    const Eigen::Vector3d p = p_pad_in_cam + r * (R_cam_pad.col(0) * x + R_cam_pad.col(1) * y);
    if (p.z() <= 1e-3) {
      behind = true;
      break;
    }
    Eigen::Vector2d px;
    if (o.distorted != nullptr) {
      px = o.distorted->project(p);
    } else {
      const Eigen::Vector3d h = K_rect * p;
      px = {h.x() / h.z(), h.y() / h.z()};
    }
    u0 = std::min(u0, px.x());
    v0 = std::min(v0, px.y());
    u1 = std::max(u1, px.x());
    v1 = std::max(v1, px.y());
  }
  if (behind) u0 = v0 = 0, u1 = o.width, v1 = o.height;
  const int ss = std::max(1, o.supersampling);
  for (int v = 0; v < o.height; ++v) {
    uchar* row = img.ptr<uchar>(v);
    for (int u = 0; u < o.width; ++u) {
      const bool fine = u >= u0 - 3 && u <= u1 + 3 && v >= v0 - 3 && v <= v1 + 3;
      const int s = fine ? ss : 1;
      double acc = 0.0;
      for (int a = 0; a < s; ++a)
        for (int b = 0; b < s; ++b)
          acc += shade(ray_of(u - 0.5 + (b + 0.5) / s, v - 0.5 + (a + 0.5) / s));
      row[u] = static_cast<uchar>(std::clamp(acc / (s * s), 0.0, 255.0) + 0.5);
    }
  }
  if (o.noise_sigma > 0.0) {
    std::mt19937 rng(o.seed);
    std::normal_distribution<double> N(0.0, o.noise_sigma);
    for (int v = 0; v < o.height; ++v)
      for (int u = 0; u < o.width; ++u) {
        uchar& p = img.at<uchar>(v, u);
        p = static_cast<uchar>(std::clamp(p + N(rng), 0.0, 255.0) + 0.5);
      }
  }
  return img;
}

// ---- designs: the landpad and distractors (units of r) ----
inline bool ring(double x, double y) {
  const double rho = std::hypot(x, y);
  return rho >= landpad_design::kRingInner && rho <= 1.0;
}
inline bool design_landpad(double x, double y) { return landpad_design::is_black(x, y); }
inline bool design_ring(double x, double y) { return ring(x, y); }
inline bool design_disc(double x, double y) { return std::hypot(x, y) <= 1.0; }
inline bool stroke(double x, double y, double x0, double y0, double x1, double y1, double w) {
  // distance from (x, y) to the segment (x0, y0)-(x1, y1) <= w / 2
  const double dx = x1 - x0, dy = y1 - y0;
  const double t = std::clamp(((x - x0) * dx + (y - y0) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
  return std::hypot(x - x0 - t * dx, y - y0 - t * dy) <= 0.5 * w;
}
inline bool design_x(double x, double y) {
  return ring(x, y) || stroke(x, y, -0.4, -0.55, 0.4, 0.55, 0.2) ||
         stroke(x, y, -0.4, 0.55, 0.4, -0.55, 0.2);
}
inline bool design_a(double x, double y) {
  return ring(x, y) || stroke(x, y, -0.4, -0.55, 0.0, 0.55, 0.2) ||
         stroke(x, y, 0.4, -0.55, 0.0, 0.55, 0.2) ||
         (std::abs(y + 0.1) <= 0.08 && std::abs(x) <= 0.25);
}
inline bool design_t(double x, double y) {
  return ring(x, y) || (std::abs(y - 0.45) <= 0.1 && std::abs(x) <= 0.45) ||
         (std::abs(x) <= 0.1 && y >= -0.55 && y <= 0.45);
}
/// The scene's "E" glyph (render/scene.cpp): a bar and three arms.
inline bool design_e(double x, double y) {
  return ring(x, y) || stroke(x, y, -0.3, 0.45, -0.3, -0.45, 0.18) ||
         stroke(x, y, -0.3, 0.45, 0.35, 0.45, 0.18) || stroke(x, y, -0.3, 0.0, 0.25, 0.0, 0.18) ||
         stroke(x, y, -0.3, -0.45, 0.35, -0.45, 0.18);
}
inline bool design_o(double x, double y) {
  const double rho = std::hypot(x / 0.75, y);
  return ring(x, y) || (rho >= 0.38 && rho <= 0.58);
}
inline bool design_double_ring(double x, double y) {
  const double rho = std::hypot(x, y);
  return ring(x, y) || (rho >= 0.55 && rho <= 0.7);
}
/// A design with the name the tests print.
struct NamedDesign {
  const char* name;
  PadDesign design;
};
/// The pad-like distractors of the eval's cluttered scene: a plain ring, a disc, and rings with
/// another letter or a second ring inside.
inline std::vector<NamedDesign> ring_distractors() {
  return {{"ring", design_ring},
          {"disc", design_disc},
          {"X", design_x},
          {"A", design_a},
          {"T", design_t},
          {"O", design_o},
          {"double ring", design_double_ring}};
}
/// A ring filled with a random blob texture (seeded, deterministic).
inline PadDesign design_random_texture(unsigned seed, bool with_ring) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Eigen::Vector3d> blobs;
  for (int i = 0; i < 14; ++i) blobs.emplace_back(U(rng), U(rng), 0.08 + 0.12 * (U(rng) + 1.0));
  return [blobs, with_ring](double x, double y) {
    if (with_ring && ring(x, y)) return true;
    if (std::hypot(x, y) > 1.0) return false;
    int c = 0;
    for (const auto& b : blobs) c += std::hypot(x - b.x(), y - b.y()) <= b.z() ? 1 : 0;
    return (c & 1) == 1;
  };
}

}  // namespace alight::test
