// Sensor rates and delays, the sonar over the box, camera switching and determinism.
#include "alight/sim/simulator.h"

#include <gtest/gtest.h>

#include <sstream>

namespace alight {
namespace {

// A cheap stand-in for the renderer: a flat grey image whose mean encodes the camera; the floor
// with a 0.14 m box under |x|,|y| < 0.25.
class FlatImager : public SceneImager {
 public:
  void render(CameraId id, const Eigen::Isometry3d&, cv::Mat& out) override {
    out = cv::Mat(360, 640, CV_8UC1, cv::Scalar(id == CameraId::kFront ? 60 : 180));
  }
  double ground_height(double x, double y) const override {
    return (std::abs(x) < 0.25 && std::abs(y) < 0.25) ? 0.14 : 0.0;
  }
  double ground_texture(double, double) const override { return 1.0; }
};

CameraInfo test_camera() {
  CameraInfo c;
  c.width = 640;
  c.height = 360;
  c.fx = c.fy = 570;
  c.cx = 320;
  c.cy = 180;
  return c;
}

SimParams hovering_params(std::uint64_t seed = 7) {
  SimParams p;
  p.seed = seed;
  p.start.p_world_m = {-1.2, 0, 0.5};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  return p;
}

std::unique_ptr<Simulator> make_sim(const SimParams& p) {
  return std::make_unique<Simulator>(p, test_camera(), test_camera(), std::make_shared<FlatImager>());
}

TEST(Simulator, SensorRatesMatchTheDrone) {
  auto sim = make_sim(hovering_params());
  int navdata = 0, sonar = 0, frames = 0;
  for (int i = 0; i < 100; ++i) {  // 3 s in 30 ms control cycles
    sim->set_command(DroneCommand::hover_in_place());
    auto in = sim->spin(ms_to_ns(30));
    navdata += static_cast<int>(in.navdata.size());
    frames += static_cast<int>(in.frames.size());
    for (const auto& m : in.navdata) sonar += m.sonar_altitude_m.has_value();
  }
  // 3 s minus the delays: 200 Hz navdata, 25 Hz sonar, 30 fps video.
  EXPECT_NEAR(navdata, 200 * 3 - 8, 4);
  EXPECT_NEAR(sonar, 25 * 3 - 1, 2);
  EXPECT_NEAR(frames, 30 * 3 - 3, 2);
}

TEST(Simulator, MessagesCarryCaptureTimeAndArriveLate) {
  SimParams p = hovering_params();
  p.sensors.video_delay_ms = 90;
  p.sensors.video_jitter_ms = 0;
  p.sensors.navdata_delay_ms = 40;
  p.sensors.navdata_jitter_ms = 0;
  auto sim = make_sim(p);
  std::vector<VideoFrame> frames;
  std::vector<NavdataMessage> nav;
  for (int i = 0; i < 40; ++i) {
    sim->set_command(DroneCommand::hover_in_place());
    auto in = sim->spin(ms_to_ns(25));
    for (auto& f : in.frames) {
      EXPECT_LE(f.t_arrival_ns, sim->now_ns());
      frames.push_back(f);
    }
    for (auto& m : in.navdata) nav.push_back(m);
  }
  ASSERT_GT(frames.size(), 5u);
  for (const auto& f : frames) EXPECT_EQ(f.t_arrival_ns - f.t_capture_ns, ms_to_ns(90));
  for (std::size_t i = 1; i < frames.size(); ++i)
    EXPECT_NEAR(ns_to_ms(frames[i].t_capture_ns - frames[i - 1].t_capture_ns), 1000.0 / 30, 5.1);
  for (const auto& m : nav) EXPECT_EQ(m.t_arrival_ns - m.t_capture_ns, ms_to_ns(40));
}

TEST(Simulator, SonarJumpsOverTheBox) {
  SimParams p = hovering_params();
  p.start.p_world_m = {-1.0, 0, 0.8};
  auto sim = make_sim(p);
  std::vector<std::pair<double, double>> x_and_sonar;
  for (int i = 0; i < 200; ++i) {  // fly forward slowly across the box
    sim->set_command({0, -0.15, 0, 0, false});
    auto in = sim->spin(ms_to_ns(30));
    for (const auto& m : in.navdata)
      if (m.sonar_altitude_m) x_and_sonar.push_back({sim->truth().p_world_m.x(), *m.sonar_altitude_m});
  }
  ASSERT_GT(sim->truth().p_world_m.x(), 0.4);
  double over_floor = 0, over_box = 0;
  int n_floor = 0, n_box = 0;
  for (const auto& [x, s] : x_and_sonar) {
    if (x < -0.4) { over_floor += s; ++n_floor; }
    if (std::abs(x) < 0.1) { over_box += s; ++n_box; }
  }
  ASSERT_GT(n_floor, 3);
  ASSERT_GT(n_box, 1);
  EXPECT_NEAR(over_floor / n_floor - over_box / n_box, 0.14, 0.04);
}

TEST(Simulator, SwitchingCameraTakesTime) {
  SimParams p = hovering_params();
  p.sensors.camera_switch_ms = 400;
  auto sim = make_sim(p);
  for (int i = 0; i < 20; ++i) sim->spin(ms_to_ns(30));
  sim->select_camera(CameraId::kBottom);
  const TimeNs t_switch = sim->now_ns();
  TimeNs first_bottom = -1;
  for (int i = 0; i < 40; ++i) {
    sim->set_command(DroneCommand::hover_in_place());
    for (const auto& f : sim->spin(ms_to_ns(30)).frames) {
      if (f.camera == CameraId::kBottom && first_bottom < 0) {
        first_bottom = f.t_capture_ns;
        EXPECT_GT(cv::mean(f.image)[0], 120);  // the bottom camera's picture
      }
      if (f.t_capture_ns > t_switch + ms_to_ns(30)) {
        EXPECT_EQ(f.camera, CameraId::kBottom);
      }
    }
  }
  ASSERT_GT(first_bottom, 0);
  EXPECT_GE(first_bottom - t_switch, ms_to_ns(400));
}

// A textured picture that moves with the camera (for the video codec): a checkerboard of 16 px
// squares under a smooth ramp, shifted by the camera's position; the bottom camera's is brighter.
class TexturedImager : public FlatImager {
 public:
  void render(CameraId id, const Eigen::Isometry3d& T_world_cam, cv::Mat& out) override {
    out.create(360, 640, CV_8UC1);
    const int dx = static_cast<int>(std::lround(200.0 * T_world_cam.translation().x()));
    const int dy = static_cast<int>(std::lround(200.0 * T_world_cam.translation().y()));
    for (int v = 0; v < out.rows; ++v)
      for (int u = 0; u < out.cols; ++u) {
        const bool dark = ((((u + dx) >> 4) + ((v + dy) >> 4)) & 1) != 0;
        out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((dark ? 40 : 140) + u / 8 +
                                                               (id == CameraId::kBottom ? 60 : 0));
      }
  }
};

TEST(Simulator, VideoThroughTheCodecIsCloseToTheRenderedFramesAndSurvivesACameraSwitch) {
  SimParams lossless = hovering_params();
  SimParams coded = lossless;
  coded.sensors.video_h264_kbps = 1500;
  auto imager = std::make_shared<TexturedImager>();
  Simulator a(lossless, test_camera(), test_camera(), imager),
      b(coded, test_camera(), test_camera(), imager),
      b2(coded, test_camera(), test_camera(), imager);
  int frames = 0, bottom_frames = 0;
  double worst_psnr = 1e9;
  bool any_difference = false;
  for (int i = 0; i < 60; ++i) {
    const DroneCommand u{0.1, -0.2, 0.0, 0.0, false};  // drifting: the picture moves
    a.set_command(u);
    b.set_command(u);
    b2.set_command(u);
    if (i == 30) {
      a.select_camera(CameraId::kBottom);
      b.select_camera(CameraId::kBottom);
      b2.select_camera(CameraId::kBottom);
    }
    const auto fa = a.spin(ms_to_ns(30)).frames, fb = b.spin(ms_to_ns(30)).frames,
               fb2 = b2.spin(ms_to_ns(30)).frames;
    ASSERT_EQ(fa.size(), fb.size());  // every frame is delivered, at the same times
    ASSERT_EQ(fb.size(), fb2.size());
    for (std::size_t k = 0; k < fa.size(); ++k) {
      EXPECT_EQ(fa[k].t_capture_ns, fb[k].t_capture_ns);
      EXPECT_EQ(fa[k].camera, fb[k].camera);
      ASSERT_EQ(fb[k].image.size(), fa[k].image.size());
      ASSERT_EQ(fb[k].image.type(), CV_8UC1);
      EXPECT_EQ(cv::norm(fb[k].image, fb2[k].image, cv::NORM_INF), 0.0);  // deterministic
      const double psnr = cv::PSNR(fa[k].image, fb[k].image);
      worst_psnr = std::min(worst_psnr, psnr);
      any_difference = any_difference || cv::norm(fa[k].image, fb[k].image, cv::NORM_INF) > 0;
      ++frames;
      if (fb[k].camera == CameraId::kBottom) {
        ++bottom_frames;
        EXPECT_NEAR(cv::mean(fb[k].image)[0], cv::mean(fa[k].image)[0],
                    2.0);  // the bottom camera's picture
      }
    }
  }
  EXPECT_GT(frames, 35);
  EXPECT_GT(bottom_frames, 10);
  EXPECT_TRUE(any_difference);  // the codec is not a pass-through
  EXPECT_GT(worst_psnr, 30.0);  // ... but at 1.5 Mbit/s close to the picture
  EXPECT_EQ(b.frames_lost_in_codec(), 0u);
}

TEST(Simulator, TheDroneCastsItsShadowWhereTheLampPutsIt) {
  SimParams p = hovering_params();
  p.initial_camera = CameraId::kBottom;
  p.sensors.image_noise_std = 0.0;
  p.sensors.exposure_drift = 0.0;
  p.sensors.drone_shadow = 0.5;
  p.sensors.shadow_light_world_m = {-0.9, 0.2,
                                    2.6};  // above and beside the drone at (-1.2, 0, 0.5)
  p.sensors.drone_shadow_radius_m = 0.08;  // small enough to see its edge in the view
  SimParams lit = p;
  lit.sensors.drone_shadow = 0.0;
  auto shadowed = make_sim(p), plain = make_sim(lit);
  std::vector<VideoFrame> fs, fp;
  for (int i = 0; i < 10 && fs.empty(); ++i) {
    fs = shadowed->spin(ms_to_ns(30)).frames;
    fp = plain->spin(ms_to_ns(30)).frames;
  }
  ASSERT_FALSE(fs.empty());
  ASSERT_EQ(fs.size(), fp.size());
  // The shadow of the drone's centre on the floor (the lamp, the drone and that point in line),
  // seen by the bottom camera where it was at capture (hovering: it barely moves).
  const Eigen::Vector3d L = p.sensors.shadow_light_world_m, D = shadowed->truth().p_world_m;
  const Eigen::Vector3d P = L + (D - L) * (L.z() / (L.z() - D.z()));
  ASSERT_NEAR(P.z(), 0.0, 1e-9);
  const Eigen::Vector3d pc = shadowed->T_world_cam(CameraId::kBottom).inverse() * P;
  const CameraInfo cam = test_camera();
  const int u = static_cast<int>(std::lround(cam.fx * pc.x() / pc.z() + cam.cx));
  const int v = static_cast<int>(std::lround(cam.fy * pc.y() / pc.z() + cam.cy));
  ASSERT_TRUE(u >= 0 && u < cam.width && v >= 0 && v < cam.height) << u << " " << v;
  const auto& a = fs.front().image;
  const auto& b = fp.front().image;
  EXPECT_NEAR(a.at<std::uint8_t>(v, u), 0.5 * b.at<std::uint8_t>(v, u), 2.0);  // in the shadow
  // The shadow is a disc of the drone's radius: at 1.5 radii from its centre on the floor the
  // light is untouched (the floor's scale in the image: fx / depth).
  const double px_per_m = cam.fx / pc.z();
  const int u_out = u + static_cast<int>(std::lround(1.5 * p.sensors.drone_shadow_radius_m *
                                                     px_per_m * (L.z() / (L.z() - D.z()))));
  ASSERT_LT(u_out, cam.width);
  EXPECT_EQ(a.at<std::uint8_t>(v, u_out), b.at<std::uint8_t>(v, u_out));
  EXPECT_LT(cv::mean(a)[0], cv::mean(b)[0]);
}

std::string log_of_run(std::uint64_t seed) {
  auto sim = make_sim(hovering_params(seed));
  std::ostringstream log;
  log.precision(17);
  for (int i = 0; i < 100; ++i) {
    sim->set_command({0.1 * std::sin(i * 0.1), -0.2, 0.05, 0.1, false});
    auto in = sim->spin(ms_to_ns(30));
    for (const auto& m : in.navdata)
      log << m.t_capture_ns << ' ' << m.attitude_rad.yaw << ' ' << m.velocity_body_mps.transpose()
          << ' ' << m.altitude_m << '\n';
    for (const auto& f : in.frames) log << f.t_capture_ns << ' ' << cv::sum(f.image)[0] << '\n';
  }
  log << sim->truth().p_world_m.transpose();
  return log.str();
}

TEST(Simulator, CamerasAreMisalignedPerRunWithoutChangingTheOtherDraws) {
  SimParams p = hovering_params(11);
  const Eigen::Isometry3d nominal = make_sim(p)->T_world_cam(CameraId::kFront);
  p.sensors.camera_misalignment_std_deg = 1.0;
  const auto sim = make_sim(p);
  double angle_sum = 0;
  for (const CameraId id : {CameraId::kFront, CameraId::kBottom}) {
    const Eigen::Isometry3d T = sim->T_world_cam(id);
    const Eigen::Isometry3d T0 = make_sim(hovering_params(11))->T_world_cam(id);
    EXPECT_TRUE(T.translation().isApprox(T0.translation()));
    const double angle = Eigen::AngleAxisd(T0.linear().transpose() * T.linear()).angle();
    EXPECT_GT(angle, 1e-4);                // turned off the nominal mount ...
    EXPECT_LT(angle, deg2rad(5.0 * 1.7));  // ... by about |N(0, 1 deg)^3|, not more than 5 sigma
    angle_sum += angle;
  }
  EXPECT_GT(angle_sum, 0);
  // The same seed draws the same misalignment; another seed another.
  const Eigen::Isometry3d T_front = sim->T_world_cam(CameraId::kFront);
  EXPECT_TRUE(make_sim(p)->T_world_cam(CameraId::kFront).isApprox(T_front));
  SimParams q = p;
  q.seed = 12;
  EXPECT_FALSE(make_sim(q)->T_world_cam(CameraId::kFront).linear().isApprox(
      make_sim(hovering_params(12))->T_world_cam(CameraId::kFront).linear(), 1e-6));
  EXPECT_FALSE(nominal.linear().isApprox(sim->T_world_cam(CameraId::kFront).linear(), 1e-6));
  // Every other draw of the run is what it was: the same navdata, byte for byte.
  auto navdata_of = [](const SimParams& sp) {
    auto s = make_sim(sp);
    std::ostringstream log;
    log.precision(17);
    for (int i = 0; i < 30; ++i) {
      s->set_command({0.1, -0.2, 0.05, 0.1, false});
      for (const auto& m : s->spin(ms_to_ns(30)).navdata)
        log << m.t_capture_ns << ' ' << m.attitude_rad.yaw << ' '
            << m.velocity_body_mps.transpose() << '\n';
    }
    return log.str();
  };
  EXPECT_EQ(navdata_of(p), navdata_of(hovering_params(11)));
  p.sensors.camera_misalignment_std_deg = 11.0;
  EXPECT_NE(p.sensors.validate(), "");
}

TEST(Simulator, SameSeedSameLogByteForByte) {
  const std::string a = log_of_run(42), b = log_of_run(42), c = log_of_run(43);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace alight
