#include "alight/perception/eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "alight/camera/mount.h"
#include "alight/core/landpad_design.h"
#include "alight/core/pad_yaw.h"
#include "alight/perception/photo_eval.h"
#include "alight/pose/circle_pose.h"
#include "alight/render/renderer.h"

namespace alight::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// SplitMix64: small, portable and fully specified (std:: distributions are not), so a sweep is
// the same on every platform for a given seed.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool chance(double p) { return uniform() < p; }
  double normal() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
};

Rng frame_rng(std::uint64_t seed, int index, std::uint64_t stream) {
  Rng r{seed * 0xD1B54A32D192ED03ull ^ (static_cast<std::uint64_t>(index) * 0x8CB92BA72F3D8DD7ull) ^
        (stream * 0xA24BAED4963EE407ull)};
  r.next();
  r.next();
  return r;
}

EllipseGeometry geometry(const render::ImageEllipse& e) {
  return {e.cx, e.cy, e.a, e.b, deg2rad(e.theta_deg)};
}
EllipseGeometry geometry(const Ellipse& e) { return {e.cx, e.cy, e.a, e.b, e.theta}; }

// Is the world point inside a box (with a margin)?
bool inside_box(const render::Box& b, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d d = p - b.position_m;
  const double c = std::cos(deg2rad(b.yaw_deg)), s = std::sin(deg2rad(b.yaw_deg));
  const double x = c * d.x() + s * d.y(), y = -s * d.x() + c * d.y();
  return std::abs(x) < 0.5 * b.size_m.x() + margin && std::abs(y) < 0.5 * b.size_m.y() + margin &&
         d.z() > -margin && d.z() < b.size_m.z() + margin;
}

bool pose_in_room(const render::Scene& scene, const Eigen::Vector3d& body,
                  const Eigen::Vector3d& cam, const SweepParams& p) {
  const auto& room = scene.room;
  constexpr double kWall = 0.3;
  for (const Eigen::Vector3d& q : {body, cam}) {
    if (q.x() < room.min_m.x() + kWall || q.x() > room.max_m.x() - kWall) return false;
    if (q.y() < room.min_m.y() + kWall || q.y() > room.max_m.y() - kWall) return false;
    if (q.z() < 0.05 || q.z() > room.max_m.z() - 0.2) return false;
    for (const auto& b : scene.boxes)
      if (inside_box(b, q, 0.1)) return false;
  }
  return body.z() >= p.min_height_m - 1e-9 && body.z() <= p.max_height_m + 1e-9;
}

// Does any part of a disc of `radius` (pad frame T_cam_pad) project into the image (+ margin)?
bool disc_in_image(const CameraInfo& cam, const Eigen::Isometry3d& T_cam_pad, double radius) {
  constexpr double kMargin = 8.0;
  for (int ring = 0; ring <= 2; ++ring) {
    const double rr = radius * ring / 2.0;
    const int n = ring == 0 ? 1 : 48;
    for (int k = 0; k < n; ++k) {
      const double phi = 2.0 * kPi * k / n;
      const Eigen::Vector3d p =
          T_cam_pad * Eigen::Vector3d(rr * std::cos(phi), rr * std::sin(phi), 0);
      if (p.z() <= 0.02) continue;
      const Eigen::Vector2d xn(p.x() / p.z(), p.y() / p.z());
      if (xn.norm() > 2.0) continue;  // far outside any AR.Drone field of view
      const Eigen::Vector2d px = cam.normalized_to_pixel(xn);
      if (px.x() > -kMargin && px.y() > -kMargin && px.x() < cam.width - 1 + kMargin &&
          px.y() < cam.height - 1 + kMargin)
        return true;
    }
  }
  return false;
}

// The view of a target on a horizontal surface: the camera placed at a sampled distance and
// elevation, pointing at it up to a random offset. Returns the body position.
struct AimedPose {
  Eigen::Vector3d body;
  EulerRpy rpy;
};
std::optional<AimedPose> aim_at(const Eigen::Vector3d& target, CameraId id, const SweepParams& p,
                                Rng& rng) {
  const CameraMount mount = ardrone_mount(id);
  AimedPose out;
  out.rpy.roll = deg2rad(rng.uniform(-p.max_tilt_deg, p.max_tilt_deg));
  out.rpy.pitch = deg2rad(rng.uniform(-p.max_tilt_deg, p.max_tilt_deg));
  const double h = rng.uniform(p.min_height_m, p.max_height_m);
  const double dz = h + mount.T_body_cam.translation().z() - target.z();
  if (dz < 0.02) return std::nullopt;
  const double phi = rng.uniform(0, 2 * kPi);
  double horizontal = 0;
  if (id == CameraId::kFront) {
    const double d = rng.uniform(p.min_distance_m, p.max_distance_m);
    if (d <= dz) return std::nullopt;
    horizontal = std::sqrt(d * d - dz * dz);
    out.rpy.yaw = std::atan2(-std::sin(phi), -std::cos(phi)) + deg2rad(rng.uniform(-28.0, 28.0));
  } else {
    horizontal = dz * std::tan(deg2rad(rng.uniform(0.0, 40.0)));
    out.rpy.yaw = rng.uniform(-kPi, kPi);
  }
  const Eigen::Vector3d cam(target.x() + horizontal * std::cos(phi),
                            target.y() + horizontal * std::sin(phi), target.z() + dz);
  out.body = cam - rotation_from_rpy(out.rpy) * mount.T_body_cam.translation();
  return out;
}

render::Degradation sample_degradation(Rng& rng) {
  render::Degradation d;
  if (rng.chance(0.4)) {
    d.blur_length_px = rng.uniform(1.0, 5.0);
    d.blur_angle_deg = rng.uniform(0.0, 180.0);
  }
  if (rng.chance(0.7)) {
    d.gain = rng.uniform(0.6, 1.5);
    d.gamma = rng.uniform(0.8, 1.25);
  }
  d.noise_sigma = rng.uniform(0.0, 6.0);
  if (rng.chance(0.5)) d.jpeg_quality = static_cast<int>(std::lround(rng.uniform(35.0, 90.0)));
  d.seed = rng.next();
  return d;
}

}  // namespace

// ---- Association ----

bool ellipse_matches(const EllipseGeometry& truth, const EllipseGeometry& det,
                     const MatchTolerance& tol) {
  const double centre = std::hypot(det.cx - truth.cx, det.cy - truth.cy);
  if (!(centre < std::max(tol.centre_min_px, tol.centre_b_frac * truth.b))) return false;
  auto close = [&](double t, double d) {
    return std::abs(d - t) <= std::max(tol.axis_min_px, tol.axis_rel * t);
  };
  return close(truth.a, det.a) && close(truth.b, det.b);
}

Association associate(const std::optional<EllipseGeometry>& truth,
                      const std::vector<EllipseGeometry>& detections, const MatchTolerance& tol) {
  Association a;
  std::vector<int> matching;
  for (int i = 0; i < static_cast<int>(detections.size()); ++i) {
    if (truth && ellipse_matches(*truth, detections[i], tol))
      matching.push_back(i);
    else
      a.false_positives.push_back(i);
  }
  if (!matching.empty()) {
    auto dist = [&](int i) {
      return std::hypot(detections[i].cx - truth->cx, detections[i].cy - truth->cy);
    };
    a.matched = *std::min_element(matching.begin(), matching.end(),
                                  [&](int x, int y) { return dist(x) < dist(y); });
    for (int i : matching)
      if (i != a.matched) a.duplicates.push_back(i);
  }
  return a;
}

PoseErrors pose_errors(const PadDetection& det, const render::PadTruth& truth) {
  PoseErrors e;
  e.distance_rel = std::abs(det.distance_m - truth.distance_m) / truth.distance_m;
  e.normal_deg =
      rad2deg(std::acos(std::clamp(det.normal_cam.normalized().dot(truth.normal_cam), -1.0, 1.0)));
  e.yaw_deg = std::abs(wrap_yaw_mod180_deg(det.yaw_deg - truth.yaw_deg));
  return e;
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  if (i + 1 >= v.size()) return v.back();
  const double f = pos - static_cast<double>(i);
  return v[i] * (1 - f) + v[i + 1] * f;
}

// ---- Sweep ----

const char* to_string(FrameKind k) {
  switch (k) {
    case FrameKind::kPad:
      return "pad";
    case FrameKind::kPadAway:
      return "away";
    case FrameKind::kDistractors:
      return "distractors";
  }
  return "?";
}

const char* to_string(MissCause c) {
  switch (c) {
    case MissCause::kNone:
      return "none";
    case MissCause::kNoEllipse:
      return "no_ellipse";
    case MissCause::kNotTried:
      return "ellipse_not_tried";
    case MissCause::kMatcher:
      return "matcher_rejected";
    case MissCause::kImplausible:
      return "implausible_pose";
    case MissCause::kOffTolerance:
      return "off_tolerance";
    case MissCause::kOther:
      return "other";
  }
  return "?";
}

std::optional<SweepWorld> make_world(render::Scene scene, const CameraInfo& front,
                                     const CameraInfo& bottom, const SweepParams& params,
                                     std::string* error) {
  auto fail = [&](std::string m) -> std::optional<SweepWorld> {
    if (error) *error = std::move(m);
    return std::nullopt;
  };
  if (!scene.pad) return fail("the scene has no landpad");
  SweepWorld w;
  auto& room = scene.room;
  for (int axis = 0; axis < 2; ++axis) {
    const double c = 0.5 * (room.min_m[axis] + room.max_m[axis]);
    const double half = 0.5 * (room.max_m[axis] - room.min_m[axis]);
    if (half < params.min_room_half_extent_m) {
      room.min_m[axis] = c - params.min_room_half_extent_m;
      room.max_m[axis] = c + params.min_room_half_extent_m;
      w.room_enlarged = true;
    }
  }
  if (auto s = finalize_scene(scene); !s) return fail(s.error());
  w.with_pad = scene;
  w.without_pad = scene;
  w.without_pad.pad.reset();
  if (auto s = finalize_scene(w.without_pad); !s) return fail(s.error());
  w.front = front;
  w.bottom = bottom;
  return w;
}

Eigen::Isometry3d camera_pose(const ViewSpec& v) {
  return render::camera_pose_in_world(v.body_position_m, v.attitude, v.camera);
}

std::optional<ViewSpec> sample_view(const SweepWorld& world, const SweepParams& p,
                                    std::uint64_t seed, int index, std::optional<FrameKind> kind,
                                    std::optional<CameraId> camera) {
  Rng rng = frame_rng(seed, index, 1);
  ViewSpec v;
  v.index = index;
  const double u = rng.uniform();
  v.kind = u < p.away_fraction                           ? FrameKind::kPadAway
           : u < p.away_fraction + p.distractor_fraction ? FrameKind::kDistractors
                                                         : FrameKind::kPad;
  v.camera = rng.chance(p.front_fraction) ? CameraId::kFront : CameraId::kBottom;
  if (kind) v.kind = *kind;
  if (camera) v.camera = *camera;
  const CameraInfo& cam = world.camera(v.camera);
  const render::Scene& scene =
      v.kind == FrameKind::kDistractors ? world.without_pad : world.with_pad;
  const render::PadPlacement& pad = *world.with_pad.pad;

  // Distractor frames aim at a marker lying flat (floor, box top), if there is one.
  std::vector<const render::Marker*> flat;
  for (const auto& m : scene.markers)
    if (m.T_world_marker.linear().col(2).z() > 0.9) flat.push_back(&m);
  const render::Marker* aimed = nullptr;
  if (v.kind == FrameKind::kDistractors && !flat.empty())
    aimed =
        flat[std::min(flat.size() - 1,
                      static_cast<std::size_t>(rng.uniform() * static_cast<double>(flat.size())))];

  for (int attempt = 0; attempt < 2000; ++attempt) {
    std::optional<AimedPose> pose;
    if (v.kind == FrameKind::kPad) {
      pose = aim_at(pad.T_world_pad.translation(), v.camera, p, rng);
    } else if (aimed) {
      pose = aim_at(aimed->T_world_marker.translation(), v.camera, p, rng);
    } else {
      AimedPose a;
      a.rpy = {deg2rad(rng.uniform(-p.max_tilt_deg, p.max_tilt_deg)),
               deg2rad(rng.uniform(-p.max_tilt_deg, p.max_tilt_deg)), rng.uniform(-kPi, kPi)};
      a.body = {rng.uniform(scene.room.min_m.x(), scene.room.max_m.x()),
                rng.uniform(scene.room.min_m.y(), scene.room.max_m.y()),
                rng.uniform(p.min_height_m, p.max_height_m)};
      pose = a;
    }
    if (!pose) continue;
    const Eigen::Isometry3d T_world_cam =
        render::camera_pose_in_world(pose->body, pose->rpy, v.camera);
    if (!pose_in_room(scene, pose->body, T_world_cam.translation(), p)) continue;
    if (v.kind == FrameKind::kPad) {
      const render::PadTruth t = render::pad_truth(scene, cam, T_world_cam, v.camera);
      if (!t.visible || !t.ellipse_valid || t.viewing_angle_deg > p.max_view_angle_deg ||
          t.distance_m < p.min_distance_m || t.distance_m > p.max_distance_m)
        continue;
    } else if (v.kind == FrameKind::kPadAway) {
      const Eigen::Isometry3d T_cam_pad = T_world_cam.inverse() * pad.T_world_pad;
      if (disc_in_image(cam, T_cam_pad,
                        pad.radius_m * 0.5 * landpad_design::kQuietSquareSide * std::sqrt(2.0)))
        continue;
    } else if (aimed) {
      const Eigen::Isometry3d T_cam_m = T_world_cam.inverse() * aimed->T_world_marker;
      if (!disc_in_image(cam, T_cam_m, 0.0)) continue;  // its centre in the image
    }
    v.body_position_m = pose->body;
    v.attitude = pose->rpy;
    Rng noise = frame_rng(seed, index, 2);
    v.attitude_measured = v.attitude;
    v.attitude_measured.roll += deg2rad(p.attitude_noise_deg) * noise.normal();
    v.attitude_measured.pitch += deg2rad(p.attitude_noise_deg) * noise.normal();
    if (p.degrade) v.degradation = sample_degradation(noise);
    if (p.lighting) {
      // The shadow's edge through the pad's ellipse (or anywhere in the frame without a pad).
      Eigen::Vector2d through(noise.uniform(0.0, cam.width), noise.uniform(0.0, cam.height));
      if (v.kind == FrameKind::kPad) {
        const render::PadTruth t = render::pad_truth(scene, cam, T_world_cam, v.camera);
        const double ang = noise.uniform(0.0, 2 * kPi), r = noise.uniform(0.0, 0.7);
        through = {t.ellipse.cx + r * t.ellipse.a * std::cos(ang),
                   t.ellipse.cy + r * t.ellipse.b * std::sin(ang)};
      }
      render::UnevenLight& l = v.degradation.light;
      if (noise.chance(0.6)) {
        l.gradient = noise.uniform(0.2, 0.6);
        l.gradient_angle_deg = noise.uniform(0.0, 360.0);
      }
      if (noise.chance(0.5)) {
        l.shadow_factor = noise.uniform(0.35, 0.7);
        l.shadow_x_px = through.x();
        l.shadow_y_px = through.y();
        l.shadow_angle_deg = noise.uniform(0.0, 360.0);
        l.shadow_softness_px = noise.uniform(0.5, 4.0);
      }
    }
    return v;
  }
  return std::nullopt;
}

namespace {

// Per-thread state: renderers are built on first use (they are not thread safe).
struct Worker {
  const SweepWorld& world;
  const SweepConfig& config;
  std::unique_ptr<render::Renderer> renderers[2][2];  // [without_pad][camera]
  std::unique_ptr<PadDetector> detectors[2];
  LandpadMatcher matcher;

  Worker(const SweepWorld& w, const SweepConfig& c)
      : world(w), config(c), matcher(c.detector.match) {}

  render::Renderer& renderer(bool no_pad, CameraId id) {
    auto& r = renderers[no_pad][static_cast<int>(id)];
    if (!r) {
      render::RenderOptions o;
      r = std::make_unique<render::Renderer>(no_pad ? world.without_pad : world.with_pad,
                                             world.camera(id), o);
    }
    return *r;
  }
  PadDetector& detector(CameraId id) {
    auto& d = detectors[static_cast<int>(id)];
    if (!d) d = std::make_unique<PadDetector>(world.camera(id), id, config.detector);
    return *d;
  }

  // The --diagnose-small report of a 5-8 px pad whose ring no ellipse matched: which variant of
  // step 2 would have found it (bit 1: the outer edge, bit 2: the inner edge)? "clusters": step 7
  // with refine_clusters; "regions16": up to 16 second-pass regions; "oracle<k>x": the second
  // pass alone on the true ring's region (1.15 x the ellipse + 4 raw px) upsampled k times. A
  // miss that only the oracles find lacks a proposal; one they miss too, the fine pass fails on.
  void diagnose_small(const FrameResult& fr, const cv::Mat& img, PadDetector& det,
                      const EllipseGeometry& outer, const std::optional<EllipseGeometry>& inner) {
    auto hits = [&](const std::vector<Ellipse>& found) {
      int h = 0;
      for (const Ellipse& e : found) {
        if (ellipse_matches(outer, geometry(e), config.tolerance)) h |= 1;
        if (inner && ellipse_matches(*inner, geometry(e), config.tolerance)) h |= 2;
      }
      return h;
    };
    cv::Mat gray = img;
    if (img.channels() != 1) cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
    const Rectifier& rect = det.rectifier();
    const cv::Mat& pm = rect.point_map();  // raw px -> rectified px
    const EllipseParams& base = config.detector.ellipse;
    std::string out;
    {
      EllipseParams p = base;
      p.refine_clusters = true;
      out += fmt::format(" clusters={}", hits(EllipseDetector(p).detect(gray, nullptr, &pm)));
      p = base;
      p.refine_max_regions = 16;
      out += fmt::format(" regions16={}", hits(EllipseDetector(p).detect(gray, nullptr, &pm)));
    }
    // The true ring's region in raw pixels.
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    const double c = std::cos(outer.theta), s = std::sin(outer.theta);
    for (int k = 0; k < 32; ++k) {
      const double t = 2 * kPi * k / 32;
      const double x = 1.15 * outer.a * std::cos(t), y = 1.15 * outer.b * std::sin(t);
      const Eigen::Vector2d q =
          rect.unrectify_point({outer.cx + c * x - s * y, outer.cy + s * x + c * y});
      x0 = std::min(x0, q.x()), y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x()), y1 = std::max(y1, q.y());
    }
    const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(x0) - 4, static_cast<int>(y0) - 4),
                                  cv::Point(static_cast<int>(x1) + 5, static_cast<int>(y1) + 5)) &
                         cv::Rect(0, 0, gray.cols, gray.rows);
    for (int k : {2, 3}) {
      if (roi.width < 4 || roi.height < 4) break;
      const EllipseParams f = second_pass_params(base, k);  // step 7's own parameters at k
      cv::Mat up, map;
      upsample_region(gray, roi, k, &pm, up, map);
      out += fmt::format(" oracle{}x={}", k, hits(EllipseDetector(f).detect(up, nullptr, &map)));
    }
    const auto& d = fr.view.degradation;
    std::fprintf(stderr,
                 "small-miss #%d b %.2f a %.2f px, view %.0f deg, blur %.1f px, noise %.1f, jpeg "
                 "%d:%s\n",
                 fr.view.index, outer.b, outer.a, fr.view_angle_deg, d.blur_length_px,
                 d.noise_sigma, d.jpeg_quality, out.c_str());
  }

  void diagnose(FrameResult& fr, const render::PadTruth& truth, const cv::Mat& img,
                const DetectResult& res, PadDetector& det) {
    const EllipseGeometry te = geometry(truth.ellipse);
    for (const auto& d : res.detections) {
      if (std::hypot(d.ellipse_px.cx - te.cx, d.ellipse_px.cy - te.cy) <
          std::max(3.0, 0.5 * te.b)) {
        fr.miss = MissCause::kOffTolerance;
        return;
      }
    }
    const Eigen::Matrix3d K_rect = det.rectifier().rectified_camera().K();
    const Eigen::Matrix3d R = truth.T_cam_pad.linear();
    const double r = truth.radius_m;
    const auto outer = ellipse_from_conic(project_circle(K_rect, R, truth.center_cam_m, r));
    const auto inner = ellipse_from_conic(
        project_circle(K_rect, R, truth.center_cam_m, r * landpad_design::kRingInner));
    const auto& found = det.last_ellipses();
    bool is_inner = false;
    for (int i = 0; i < static_cast<int>(found.size()); ++i) {
      const EllipseGeometry g = geometry(found[i]);
      const bool mo = outer && ellipse_matches(*outer, g, config.tolerance);
      const bool mi = inner && ellipse_matches(*inner, g, config.tolerance);
      if (mo || mi) {
        fr.miss_ellipse_rank = i;
        is_inner = !mo;
        break;
      }
    }
    const bool whole = config.detector.rectify_mode == RectifyMode::kWholeImage;
    cv::Mat gray = img, rect;
    if (whole) det.rectifier().rectify_image(img, rect);
    const PadImage pi{whole ? rect : gray, whole ? nullptr : &det.rectifier()};
    const Eigen::Vector3d forward = forward_in_camera(fr.view.camera);
    if (fr.miss_ellipse_rank < 0) {
      fr.miss = MissCause::kNoEllipse;
      // Would the matcher verify the pad on its true outer ring?
      std::vector<CirclePose> sols =
          conic_pose(project_circle(K_rect, R, truth.center_cam_m, r), K_rect, r);
      for (auto& s : sols) s.radius_m = config.detector.pad_radius_m;
      if (!sols.empty()) {
        const LandpadMatch m = matcher.match(pi, K_rect, sols, forward);
        fr.miss_true_ring_score = m.score;
        fr.miss_true_ring_verified = m.is_landpad;
      }
      if (config.diagnose_small && te.b >= 5.0 && te.b < 8.0 && outer)
        diagnose_small(fr, img, det, *outer, inner);
      return;
    }
    if (fr.miss_ellipse_rank >= config.detector.max_candidates) {
      fr.miss = MissCause::kNotTried;
      return;
    }
    // Re-run the matcher on the ring's ellipse with the right edge's radius.
    const Ellipse& el = found[fr.miss_ellipse_rank];
    std::vector<CirclePose> sols =
        conic_pose(el.conic(), K_rect, is_inner ? r * landpad_design::kRingInner : r);
    for (auto& s : sols) s.radius_m = config.detector.pad_radius_m;
    if (sols.empty()) {
      fr.miss = MissCause::kOther;
      return;
    }
    const LandpadMatch m = matcher.match(pi, K_rect, sols, forward);
    fr.miss_match_score = m.score;
    if (!m.is_landpad) {
      fr.miss = MissCause::kMatcher;
      return;
    }
    const auto ranked = rank_poses(sols, up_in_camera(fr.view.camera, fr.view.attitude_measured),
                                   config.detector.disambiguation);
    fr.miss =
        ranked.empty() || !ranked.front().plausible ? MissCause::kImplausible : MissCause::kOther;
  }

  void dump(const FrameResult& fr, const cv::Mat& img, const DetectResult& res, PadDetector& det,
            const render::PadTruth* truth, std::atomic<int>& dumps) {
    if (dumps.fetch_add(1) >= config.max_dumps) return;
    cv::Mat out = draw_detections(img, det, res);
    const CameraInfo& cam = world.camera(fr.view.camera);
    if (truth) {  // the true outer circle, dashed yellow
      for (int k = 0; k < 96; k += 2) {
        Eigen::Vector3d p[2];
        bool ok = true;
        for (int j = 0; j < 2; ++j) {
          const double phi = 2 * kPi * (k + j) / 96;
          p[j] = truth->T_cam_pad * Eigen::Vector3d(truth->radius_m * std::cos(phi),
                                                    truth->radius_m * std::sin(phi), 0);
          ok &= p[j].z() > 1e-3;
        }
        if (!ok) continue;
        const Eigen::Vector2d a = cam.project(p[0]), b = cam.project(p[1]);
        cv::line(out, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()), cv::Scalar(0, 230, 255),
                 1, cv::LINE_AA);
      }
    }
    const bool missed = fr.pad_visible && !fr.detected;
    if (truth) {  // a magnified view of the pad's surroundings, top right
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      bool first = true;
      for (int k = 0; k < 32; ++k) {
        const double phi = 2 * kPi * k / 32;
        const Eigen::Vector3d p =
            truth->T_cam_pad * Eigen::Vector3d(1.6 * truth->radius_m * std::cos(phi),
                                               1.6 * truth->radius_m * std::sin(phi), 0);
        if (p.z() <= 1e-3) continue;
        const Eigen::Vector2d q = cam.project(p);
        x0 = std::min(x0, q.x()), y0 = std::min(y0, q.y()), x1 = std::max(x1, q.x()),
        y1 = std::max(y1, q.y());
        first = false;
      }
      const cv::Rect roi =
          first ? cv::Rect()
                : cv::Rect(
                      cv::Point(cvFloor(std::max(x0, -1.0)) - 4, cvFloor(std::max(y0, -1.0)) - 4),
                      cv::Point(cvCeil(std::min(x1, 1e4)) + 4, cvCeil(std::min(y1, 1e4)) + 4)) &
                      cv::Rect(0, 0, out.cols, out.rows);
      if (!first && roi.area() > 0) {
        const double scale = std::min(std::min(240.0 / roi.width, 160.0 / roi.height), 8.0);
        if (scale > 1.5) {
          cv::Mat zoom;
          cv::resize(out(roi).clone(), zoom, cv::Size(), scale, scale, cv::INTER_NEAREST);
          const cv::Rect dst(out.cols - zoom.cols - 2, 22, zoom.cols, zoom.rows);
          if (dst.x >= 0 && dst.br().y <= out.rows) {
            zoom.copyTo(out(dst));
            cv::rectangle(out, dst, cv::Scalar(0, 230, 255), 1);
          }
        }
      }
    }
    char label[220];
    std::snprintf(label, sizeof(label), "#%d %s %s b=%.1f view=%.0f d=%.2f ell=%d %s%s%s fp=%d",
                  fr.view.index, to_string(fr.view.kind), alight::to_string(fr.view.camera),
                  fr.minor_px, fr.view_angle_deg, fr.distance_m, fr.ellipses, missed ? "MISS:" : "",
                  missed ? to_string(fr.miss) : "",
                  missed && fr.miss_match_score > -2
                      ? fmt::format(" ncc={:.2f}", fr.miss_match_score).c_str()
                      : "",
                  fr.false_positives);
    cv::putText(out, label, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(out, label, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    // <base>.png: the overlay; <base>_raw.png: the frame as the detector got it; <base>.txt: how
    // to run the detector on it again, and the frame's figures.
    const std::string base =
        fmt::format("{:05d}_{}{}_{}_b{:04.1f}_v{:02.0f}", fr.view.index, missed ? "miss" : "",
                    fr.false_positives > 0 ? "fp" : "", alight::to_string(fr.view.camera),
                    fr.minor_px, fr.view_angle_deg);
    const std::filesystem::path dir(config.dump_dir);
    cv::imwrite((dir / (base + ".png")).string(), out);
    cv::imwrite((dir / (base + "_raw.png")).string(), img);
    if (std::FILE* f = std::fopen((dir / (base + ".txt")).string().c_str(), "w")) {
      const auto& v = fr.view;
      std::fprintf(f, "alight detect %s_raw.png --camera %s --attitude=%.4f,%.4f --json\n",
                   base.c_str(), alight::to_string(v.camera), rad2deg(v.attitude_measured.roll),
                   rad2deg(v.attitude_measured.pitch));
      std::fprintf(
          f,
          "kind %s; body %.3f %.3f %.3f m; rpy %.2f %.2f %.2f deg; truth b %.2f a %.2f px, view "
          "%.1f deg, "
          "d %.3f m; ellipses %d, detections %d, false %d; miss %s (ellipse rank %d, ncc %.3f)\n"
          "degradation: blur %.1f px @ %.0f deg, gain %.2f gamma %.2f, noise %.1f, jpeg %d\n",
          to_string(v.kind), v.body_position_m.x(), v.body_position_m.y(), v.body_position_m.z(),
          rad2deg(v.attitude.roll), rad2deg(v.attitude.pitch), rad2deg(v.attitude.yaw), fr.minor_px,
          fr.major_px, fr.view_angle_deg, fr.distance_m, fr.ellipses, fr.detections,
          fr.false_positives, to_string(fr.miss), fr.miss_ellipse_rank, fr.miss_match_score,
          v.degradation.blur_length_px, v.degradation.blur_angle_deg, v.degradation.gain,
          v.degradation.gamma, v.degradation.noise_sigma, v.degradation.jpeg_quality);
      std::fclose(f);
    }
  }

  FrameResult run(int index, std::atomic<int>& dumps) {
    FrameResult fr;
    auto view = sample_view(world, config.params, config.seed, index);
    if (!view) {
      fr.view.index = index;
      return fr;
    }
    fr.view = *view;
    fr.rendered = true;
    const bool no_pad = view->kind == FrameKind::kDistractors;
    const Eigen::Isometry3d T = camera_pose(*view);
    cv::Mat clean, img;
    renderer(no_pad, view->camera).render(T, clean);
    render::degrade(clean, img, view->degradation);
    const render::Scene& scene = no_pad ? world.without_pad : world.with_pad;
    const render::PadTruth truth =
        render::pad_truth(scene, world.camera(view->camera), T, view->camera);
    fr.pad_visible = view->kind == FrameKind::kPad && truth.visible && truth.ellipse_valid;
    if (truth.ellipse_valid) {
      fr.minor_px = truth.ellipse.b;
      fr.major_px = truth.ellipse.a;
      fr.center_x_px = truth.ellipse.cx;
      fr.center_y_px = truth.ellipse.cy;
    }
    fr.view_angle_deg = truth.viewing_angle_deg;
    fr.distance_m = truth.distance_m;

    PadDetector& det = detector(view->camera);
    DetectContext ctx;
    ctx.attitude = view->attitude_measured;
    const DetectResult res = det.detect(img, ctx);
    fr.timing = res.timing;
    fr.detections = static_cast<int>(res.detections.size());
    fr.ellipses = res.ellipses;
    std::vector<EllipseGeometry> dets;
    for (const auto& d : res.detections) dets.push_back(d.ellipse_px);
    std::optional<EllipseGeometry> te;
    if (fr.pad_visible) te = geometry(truth.ellipse);
    const Association a = associate(te, dets, config.tolerance);
    fr.detected = a.matched >= 0;
    fr.duplicates = static_cast<int>(a.duplicates.size());
    fr.false_positives = static_cast<int>(a.false_positives.size());
    if (fr.detected) {
      fr.errors = pose_errors(res.detections[a.matched], truth);
      fr.from_inner_edge = res.detections[a.matched].from_inner_edge;
    } else if (fr.pad_visible) {
      diagnose(fr, truth, img, res, det);
    }
    if (!config.dump_dir.empty() && ((fr.pad_visible && !fr.detected) || fr.false_positives > 0))
      dump(fr, img, res, det, truth.pad_present && truth.in_front ? &truth : nullptr, dumps);
    return fr;
  }
};

}  // namespace

std::vector<FrameResult> run_sweep(const SweepWorld& world, const SweepConfig& config) {
  std::vector<FrameResult> out(static_cast<std::size_t>(std::max(0, config.frames)));
  if (!config.dump_dir.empty()) std::filesystem::create_directories(config.dump_dir);
  std::atomic<int> next{0}, done{0}, dumps{0};
  std::mutex progress_mutex;
  auto work = [&] {
    Worker w(world, config);
    for (int i; (i = next.fetch_add(1)) < config.frames;) {
      out[i] = w.run(i, dumps);
      const int n = done.fetch_add(1) + 1;
      if (config.progress) {
        std::lock_guard lock(progress_mutex);
        config.progress(n, config.frames);
      }
    }
  };
  const int threads = std::clamp(config.threads, 1, 64);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return out;
}

// ---- Figures ----

namespace {

struct Errors {
  std::vector<double> dist, normal, yaw;
  void add(const PoseErrors& e, bool with_yaw) {
    dist.push_back(e.distance_rel);
    normal.push_back(e.normal_deg);
    if (with_yaw) yaw.push_back(e.yaw_deg);
  }
};

Bin make_bin(std::string label, double lo, double hi,
             const std::vector<const FrameResult*>& frames) {
  Bin b;
  b.label = std::move(label);
  b.lo = lo;
  b.hi = hi;
  Errors e;
  for (const FrameResult* f : frames) {
    ++b.frames;
    if (!f->detected) continue;
    ++b.detected;
    e.add(f->errors, f->minor_px > 15.0);
  }
  b.recall = b.frames > 0 ? static_cast<double>(b.detected) / b.frames : kNaN;
  b.distance_rel_median = quantile(e.dist, 0.5);
  b.distance_rel_p95 = quantile(e.dist, 0.95);
  b.normal_deg_median = quantile(e.normal, 0.5);
  b.normal_deg_p95 = quantile(e.normal, 0.95);
  // Yaw over every matched detection of the bin (the b > 15 px rule is for the overall figure).
  std::vector<double> yaw;
  for (const FrameResult* f : frames)
    if (f->detected) yaw.push_back(f->errors.yaw_deg);
  b.yaw_deg_median = quantile(yaw, 0.5);
  b.yaw_deg_p95 = quantile(yaw, 0.95);
  return b;
}

}  // namespace

Summary summarize(const std::vector<FrameResult>& frames) {
  Summary s;
  Errors all, domain;
  std::vector<double> total_ms;
  int det_8 = 0, det_5 = 0;
  std::vector<std::pair<std::string, int>> causes;
  auto add_cause = [&](const char* c) {
    for (auto& [k, n] : causes)
      if (k == c) {
        ++n;
        return;
      }
    causes.emplace_back(c, 1);
  };
  std::vector<const FrameResult*> positives;
  for (const FrameResult& f : frames) {
    if (!f.rendered) {
      ++s.skipped;
      continue;
    }
    ++s.frames;
    total_ms.push_back(f.timing.total_ms);
    s.false_positives += f.false_positives;
    s.duplicates += f.duplicates;
    if (f.false_positives > 0) {
      ++s.false_frames;
      ++(f.pad_visible ? s.false_frames_positive : s.false_frames_negative);
    }
    if (!f.pad_visible) {
      ++s.negative_frames;
      ++(f.view.kind == FrameKind::kDistractors ? s.distractor_frames : s.away_frames);
      continue;
    }
    ++s.positive_frames;
    positives.push_back(&f);
    const bool in_view = f.view_angle_deg <= 80.0;
    if (in_view && f.minor_px >= 8.0) {
      ++s.frames_b_ge_8;
      det_8 += f.detected;
    } else if (in_view && f.minor_px >= 5.0) {
      ++s.frames_b_5_8;
      det_5 += f.detected;
    }
    if (!f.detected) {
      add_cause(to_string(f.miss));
      if (f.miss == MissCause::kNoEllipse && f.miss_true_ring_verified) {
        ++s.no_ellipse_true_ring_verified;
        s.no_ellipse_true_ring_verified_b_5_8 += in_view && f.minor_px >= 5.0 && f.minor_px < 8.0;
      }
      continue;
    }
    ++s.detected;
    s.inner_edge += f.from_inner_edge;
    s.wrong_normal += f.errors.normal_deg > 10.0;
    all.add(f.errors, f.minor_px > 15.0);
    if (in_view && f.minor_px >= 8.0) domain.add(f.errors, false);
  }
  s.miss_causes = causes;
  auto ratio = [](int a, int b) { return b > 0 ? static_cast<double>(a) / b : kNaN; };
  s.recall = ratio(s.detected, s.positive_frames);
  s.recall_b_ge_8 = ratio(det_8, s.frames_b_ge_8);
  s.recall_b_5_8 = ratio(det_5, s.frames_b_5_8);
  s.false_positives_per_frame = ratio(s.false_positives, s.frames);
  s.false_positive_frames_rate = ratio(s.false_frames, s.frames);
  s.distance_rel_median = quantile(all.dist, 0.5);
  s.distance_rel_p95 = quantile(all.dist, 0.95);
  s.normal_deg_median = quantile(all.normal, 0.5);
  s.normal_deg_p95 = quantile(all.normal, 0.95);
  s.domain_distance_rel_median = quantile(domain.dist, 0.5);
  s.domain_distance_rel_p95 = quantile(domain.dist, 0.95);
  s.domain_normal_deg_median = quantile(domain.normal, 0.5);
  s.domain_normal_deg_p95 = quantile(domain.normal, 0.95);
  s.domain_pose_samples = static_cast<int>(domain.dist.size());
  s.yaw_deg_median = quantile(all.yaw, 0.5);
  s.yaw_deg_p95 = quantile(all.yaw, 0.95);
  s.yaw_samples = static_cast<int>(all.yaw.size());
  s.total_ms_median = quantile(total_ms, 0.5);
  s.total_ms_p95 = quantile(total_ms, 0.95);

  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::tuple<std::string, double, double>> b_bins = {
      {"<5", 0, 5}, {"5-8", 5, 8}, {"8-15", 8, 15}, {"15-30", 15, 30}, {"30+", 30, inf}};
  for (const auto& [label, lo, hi] : b_bins) {
    std::vector<const FrameResult*> in;
    for (const FrameResult* f : positives)
      if (f->minor_px >= lo && f->minor_px < hi) in.push_back(f);
    s.by_minor_axis.push_back(make_bin(label, lo, hi, in));
  }
  const std::vector<std::tuple<std::string, double, double>> v_bins = {
      {"0-30", 0, 30}, {"30-60", 30, 60}, {"60-70", 60, 70}, {"70-80", 70, 80}, {"80-85", 80, 90}};
  for (const auto& [label, lo, hi] : v_bins) {
    std::vector<const FrameResult*> in;
    for (const FrameResult* f : positives)
      if (f->view_angle_deg >= lo && f->view_angle_deg < hi) in.push_back(f);
    s.by_view_angle.push_back(make_bin(label, lo, hi, in));
  }

  s.targets = {
      {"recall, b >= 8 px and view <= 80 deg", "recall_b_ge_8", s.recall_b_ge_8, 0.98, true,
       s.frames_b_ge_8},
      {"recall, 5 <= b < 8 px and view <= 80 deg", "recall_b_5_8", s.recall_b_5_8, 0.90, true,
       s.frames_b_5_8},
      {"frames with a false detection", "false_positive_frames_rate", s.false_positive_frames_rate,
       0.005, false, s.frames},
      {"distance error median (b >= 8, view <= 80)", "domain_distance_error_rel_median",
       s.domain_distance_rel_median, 0.015, false, s.domain_pose_samples},
      {"distance error p95 (b >= 8, view <= 80)", "domain_distance_error_rel_p95",
       s.domain_distance_rel_p95, 0.05, false, s.domain_pose_samples},
      {"normal error median, deg (b >= 8, view <= 80)", "domain_normal_error_deg_median",
       s.domain_normal_deg_median, 2.0, false, s.domain_pose_samples},
      {"yaw error median mod 180, deg (b > 15 px)", "yaw_error_deg_median", s.yaw_deg_median, 3.0,
       false, s.yaw_samples},
  };
  return s;
}

std::vector<double> time_edge_drawing(const std::vector<cv::Mat>& images, std::size_t* ellipses,
                                      int warmup) {
  for (int i = 0; i < warmup && !images.empty(); ++i)
    edge_drawing_ellipses(images[static_cast<std::size_t>(i) % images.size()]);
  std::vector<double> ms;
  std::size_t count = 0;
  for (const cv::Mat& img : images) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = edge_drawing_ellipses(img).size();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    count += n;
  }
  if (ellipses) *ellipses = count;
  return ms;
}

}  // namespace alight::eval
