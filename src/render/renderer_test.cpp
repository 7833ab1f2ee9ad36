#include "alight/render/renderer.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "alight/camera/mount.h"
#include "alight/core/landpad_design.h"
#include "alight/render/pad_truth.h"

namespace alight::render {
namespace {

CameraInfo calib(CameraId id) {
  auto c = load_camera_info(default_calibration_path(id));
  EXPECT_TRUE(c.ok());
  return *c;
}

const Scene& room() {
  static const Scene s = [] {
    auto r = load_scene(default_scene_path("room"));
    EXPECT_TRUE(r.ok()) << r.error();
    return *r;
  }();
  return s;
}

/// Bilinear sample of a grey image at a sub-pixel position.
double sample(const cv::Mat& img, const Eigen::Vector2d& px) {
  cv::Mat patch;
  cv::getRectSubPix(img, cv::Size(1, 1), cv::Point2f(float(px.x()), float(px.y())), patch, CV_32F);
  return patch.at<float>(0, 0);
}

/// Point of the ellipse at parameter phi and its outward unit normal (undistorted K pixels).
void ellipse_point(const ImageEllipse& e, double phi, Eigen::Vector2d* p, Eigen::Vector2d* n) {
  const double th = deg2rad(e.theta_deg);
  const Eigen::Vector2d ax(std::cos(th), std::sin(th)), ay(-std::sin(th), std::cos(th));
  *p = Eigen::Vector2d(e.cx, e.cy) + e.a * std::cos(phi) * ax + e.b * std::sin(phi) * ay;
  *n = (std::cos(phi) / e.a * ax + std::sin(phi) / e.b * ay).normalized();
}

Eigen::Vector2d k_to_distorted(const CameraInfo& cam, const Eigen::Vector2d& pk) {
  return cam.normalized_to_pixel({(pk.x() - cam.cx) / cam.fx, (pk.y() - cam.cy) / cam.fy});
}

TEST(Renderer, FastUndistortionMatchesTheCameraModel) {
  for (CameraId id : {CameraId::kFront, CameraId::kBottom}) {
    const CameraInfo cam = calib(id);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-0.5, cam.width - 0.5), V(-0.5, cam.height - 0.5);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d px(U(rng), V(rng));
      const Eigen::Vector2d a = cam.pixel_to_normalized(px);
      const Eigen::Vector2d b = undistort_pixel_fast(cam, px, {0, 0});
      EXPECT_LT((a - b).norm(), 1e-9) << px.transpose();
      EXPECT_LT((cam.normalized_to_pixel(b) - px).norm(), 1e-6);
    }
  }
}

class FrontView : public ::testing::Test {
 protected:
  // The paper's start: about 1.2 m from the pad at 0.5 m altitude, nose slightly down.
  const Eigen::Isometry3d T_world_cam = camera_pose_in_world(
      {-1.1, 0.1, 0.55}, {deg2rad(2.0), deg2rad(8.0), deg2rad(-4.0)}, CameraId::kFront);
  const CameraInfo cam = calib(CameraId::kFront);
};

TEST_F(FrontView, PadOuterCircleAgreesWithTruthEllipse) {
  const PadTruth truth = pad_truth(room(), cam, T_world_cam, CameraId::kFront);
  ASSERT_TRUE(truth.visible);
  ASSERT_TRUE(truth.ellipse_valid);
  EXPECT_GT(truth.minor_px, 10.0);
  Renderer r(room(), cam);
  cv::Mat img;
  r.render(T_world_cam, img);
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, 640);
  // Paper white 232 and black 22, lit as the box top.
  double lo = 255, hi = 0;
  int n = 0;
  for (int k = 0; k < 64; ++k) {
    Eigen::Vector2d p, nrm;
    ellipse_point(truth.ellipse, 2 * kPi * k / 64, &p, &nrm);
    const double in = sample(img, k_to_distorted(cam, p - 2.0 * nrm));
    const double out = sample(img, k_to_distorted(cam, p + 2.0 * nrm));
    EXPECT_LT(in, 70) << "inside the ring at k=" << k;
    EXPECT_GT(out, 130) << "outside the ring at k=" << k;
    lo = std::min(lo, in);
    hi = std::max(hi, out);
    ++n;
  }
  // On the boundary itself the antialiased edge is about halfway (sub-pixel agreement).
  for (int k = 0; k < 64; ++k) {
    Eigen::Vector2d p, nrm;
    ellipse_point(truth.ellipse, 2 * kPi * k / 64, &p, &nrm);
    const double in = sample(img, k_to_distorted(cam, p - 3.0 * nrm));
    const double out = sample(img, k_to_distorted(cam, p + 3.0 * nrm));
    const double edge = sample(img, k_to_distorted(cam, p));
    EXPECT_NEAR((edge - in) / (out - in), 0.5, 0.3) << "k=" << k;
  }
}

TEST_F(FrontView, TruthMatchesProjectionAndConventions) {
  const PadTruth t = pad_truth(room(), cam, T_world_cam, CameraId::kFront);
  // Centre: the pad centre in the camera frame projects to the ellipse centre only approximately
  // (perspective), but the conic must contain the projected circle points exactly.
  for (int k = 0; k < 16; ++k) {
    const double phi = 2 * kPi * k / 16;
    const Eigen::Vector3d p =
        t.T_cam_pad * Eigen::Vector3d(0.135 * std::cos(phi), 0.135 * std::sin(phi), 0);
    const Eigen::Vector3d x = cam.K() * (p / p.z());
    EXPECT_NEAR(x.dot(t.conic * x) / (x.norm() * x.norm()), 0.0, 1e-12);
  }
  EXPECT_GE(t.ellipse.a, t.ellipse.b);
  EXPECT_GT(t.normal_cam.dot(-t.center_cam_m), 0);  // normal toward the camera side
  EXPECT_LT(t.normal_cam.y(), 0);                   // pad up = image up-ish for a level camera
  EXPECT_GT(t.center_cam_m.y(), 0);                 // pad below the optical axis
  EXPECT_NEAR(t.distance_m, t.center_cam_m.norm(), 1e-12);
  EXPECT_GT(t.viewing_angle_deg, 50);
  EXPECT_LT(t.viewing_angle_deg, 85);
  // Yaw: drone yaw -4 deg (turned right) and pad yaw 0: pad y (world y) is 94 deg CCW of the
  // forward direction, i.e. -86 modulo 180.
  EXPECT_NEAR(t.yaw_deg, -86.0, 0.5);
  const auto j = to_json(t);
  EXPECT_TRUE(j["visible"].get<bool>());
  EXPECT_NEAR(j["ellipse"]["a"].get<double>(), t.ellipse.a, 1e-12);
}

TEST_F(FrontView, OccludingBoxHidesThePad) {
  Scene s = room();
  const Eigen::Vector3d cam_pos = T_world_cam.translation();
  Box blocker;
  blocker.name = "blocker";
  blocker.size_m = {0.3, 0.6, 0.6};
  blocker.position_m = {0.5 * cam_pos.x(), 0.5 * cam_pos.y(), 0.0};
  s.boxes.push_back(blocker);
  ASSERT_TRUE(finalize_scene(s).ok());
  const PadTruth open = pad_truth(room(), cam, T_world_cam, CameraId::kFront);
  const PadTruth hidden = pad_truth(s, cam, T_world_cam, CameraId::kFront);
  ASSERT_TRUE(open.visible);
  EXPECT_TRUE(hidden.occluded);
  EXPECT_FALSE(hidden.visible);
  EXPECT_TRUE(hidden.in_image);
  // In the image, the ring is gone: the dark-inside / bright-outside pattern no longer holds.
  Renderer r(s, cam);
  cv::Mat img;
  r.render(T_world_cam, img);
  int ring_like = 0;
  for (int k = 0; k < 32; ++k) {
    Eigen::Vector2d p, nrm;
    ellipse_point(hidden.ellipse, 2 * kPi * k / 32, &p, &nrm);
    const double in = sample(img, k_to_distorted(cam, p - 2.0 * nrm));
    const double out = sample(img, k_to_distorted(cam, p + 2.0 * nrm));
    ring_like += (in < 70 && out > 130);
  }
  EXPECT_LT(ring_like, 3);
}

TEST(Renderer, BottomCameraSeesPadBelowAtPrincipalPointNoseUp) {
  const CameraInfo cam = calib(CameraId::kBottom);
  const CameraMount mount = ardrone_mount(CameraId::kBottom);
  // Body placed so the bottom camera is right above the pad centre, 0.8 m above it.
  const Eigen::Vector3d body(-mount.T_body_cam.translation().x(), 0.0,
                             0.14 + 0.8 - mount.T_body_cam.translation().z());
  const Eigen::Isometry3d T_world_cam = camera_pose_in_world(body, {}, CameraId::kBottom);
  const PadTruth t = pad_truth(room(), cam, T_world_cam, CameraId::kBottom);
  ASSERT_TRUE(t.visible);
  EXPECT_NEAR(t.ellipse.cx, cam.cx, 1e-6);
  EXPECT_NEAR(t.ellipse.cy, cam.cy, 1e-6);
  EXPECT_NEAR(t.ellipse.a, cam.fx * 0.135 / 0.8, 1.0);
  EXPECT_NEAR(t.viewing_angle_deg, 0.0, 1e-6);
  EXPECT_NEAR(t.yaw_deg, 90.0, 1e-6);  // pad y = world y is 90 deg CCW of the nose (world x)
  Renderer r(room(), cam);
  cv::Mat img;
  r.render(T_world_cam, img);
  const double s = cam.fx * 0.135 / 0.8;  // pixels per unit of r
  auto at = [&](double du, double dv) {
    return sample(img, cam.normalized_to_pixel({du / cam.fx, dv / cam.fy}));
  };
  EXPECT_LT(at(0, 0), 70);           // the crossbar at the centre
  EXPECT_LT(at(0, -0.25 * s), 70);   // image up = nose = pad x: an H bar
  EXPECT_GT(at(-0.25 * s, 0), 150);  // image left = pad y: white between the bars
  EXPECT_LT(at(-0.92 * s, 0), 70);   // the ring
  EXPECT_GT(at(0, -1.1 * s), 150);   // the quiet zone
}

/// A room with a black floor and white walls, to find the floor/wall edge.
Scene two_tone_room() {
  Scene s;
  for (Surface& surf : s.room.surfaces) {
    surf.texture.kind = TextureKind::kSolid;
    surf.texture.color_rgb = {230, 230, 230};
    surf.texture.size_px = 16;
  }
  s.room.surfaces[static_cast<int>(BoxFace::kZMin)].texture.color_rgb = {20, 20, 20};
  s.lighting.ambient = 1.0;
  EXPECT_TRUE(finalize_scene(s).ok());
  return s;
}

/// Row of the floor/wall edge in column u (first row from the bottom that is bright).
double edge_row(const cv::Mat& img, int u) {
  for (int v = img.rows - 1; v > 0; --v) {
    const double a = img.at<std::uint8_t>(v, u), b = img.at<std::uint8_t>(v - 1, u);
    if (a < 125 && b >= 125) return v - 0.5 + (a - 125) / (a - b) * 0.0;  // integer is enough
  }
  return -1;
}

TEST(Renderer, DistortionBendsStraightEdges) {
  const Scene s = two_tone_room();
  CameraInfo cam = calib(CameraId::kFront);
  // Camera 1 m above the floor at x = 0 looking at the wall x = 3 (edge 18 deg below).
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  T_world_cam.linear() = ardrone_mount(CameraId::kFront).T_body_cam.linear();
  T_world_cam.translation() = Eigen::Vector3d(0, 0, 1.0);
  cv::Mat img;
  Renderer(s, cam).render(T_world_cam, img);
  const double mid = edge_row(img, static_cast<int>(cam.cx)), left = edge_row(img, 5),
               right = edge_row(img, cam.width - 6);
  ASSERT_GT(mid, 0);
  ASSERT_GT(left, 0);
  EXPECT_GT(mid - left, 8.0);  // barrel: the ends of a line below the centre bend up
  EXPECT_GT(mid - right, 8.0);
  cam.dist = {0, 0, 0, 0, 0};
  Renderer(s, cam).render(T_world_cam, img);
  EXPECT_NEAR(edge_row(img, static_cast<int>(cam.cx)), edge_row(img, 5), 1.01);
  EXPECT_NEAR(edge_row(img, static_cast<int>(cam.cx)), edge_row(img, cam.width - 6), 1.01);
}

TEST_F(FrontView, DeterministicAndAdaptiveMatchesFullSupersampling) {
  Renderer a(room(), cam), b(room(), cam);
  cv::Mat ia, ia2, ib;
  a.render(T_world_cam, ia);
  a.render(T_world_cam, ia2);
  b.render(T_world_cam, ib);
  EXPECT_EQ(cv::norm(ia, ia2, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_GT(a.last_stats().supersampled_pixels, 100);
  EXPECT_LT(a.last_stats().supersampled_pixels, a.last_stats().pixels / 3);
  RenderOptions full;
  full.adaptive = false;
  cv::Mat ifull;
  Renderer(room(), cam, full).render(T_world_cam, ifull);
  cv::Mat diff;
  cv::absdiff(ia, ifull, diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
  // Colour output is BGR of the same size and agrees with the grey image.
  RenderOptions colour;
  colour.color = true;
  cv::Mat ic, ig;
  Renderer(room(), cam, colour).render(T_world_cam, ic);
  ASSERT_EQ(ic.type(), CV_8UC3);
  cv::cvtColor(ic, ig, cv::COLOR_BGR2GRAY);
  EXPECT_LE(cv::norm(ig, ia, cv::NORM_INF), 2.0);
}

TEST(Renderer, FloorAndWallsAreTexturedForTracking) {
  const CameraInfo cam = calib(CameraId::kFront);
  const Eigen::Isometry3d T =
      camera_pose_in_world({-1.5, 0.5, 1.0}, {0, deg2rad(5.0), deg2rad(-20.0)}, CameraId::kFront);
  cv::Mat img;
  Renderer(room(), cam).render(T, img);
  std::vector<cv::KeyPoint> kps;
  cv::FAST(img, kps, 20);
  int wall = 0, floor = 0;
  for (const auto& k : kps) {
    wall += k.pt.y < 0.3f * static_cast<float>(img.rows);
    floor += k.pt.y > 0.55f * static_cast<float>(img.rows);
  }
  std::printf("FAST(20) corners: %zu, walls (top) %d, floor (bottom) %d\n", kps.size(), wall,
              floor);
  EXPECT_GT(wall, 150);
  EXPECT_GT(floor, 100);
}

}  // namespace
}  // namespace alight::render
