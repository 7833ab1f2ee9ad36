// MonocularSlam on rendered flights of the simulator (room scene, shipped front calibration)
// against ground truth: take-off initialisation, tracking over a forward approach, metric
// scale, determinism of the mapping thread, relocalisation after a camera blackout.
#include "alight/slam/slam.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "alight/camera/mount.h"
#include "alight/render/scene.h"
#include "alight/sim/rendered_scene.h"
#include "alight/sim/simulator.h"

namespace alight::slam {
namespace {

struct Flight {
  CameraInfo front;
  std::vector<NavdataMessage> navdata;  ///< arrival order
  std::vector<VideoFrame> frames;       ///< arrival order (front camera)
  std::map<TimeNs, Eigen::Isometry3d> truth;  ///< T_world_body at every physics step
  Eigen::Isometry3d T_world_odom = Eigen::Isometry3d::Identity();
};

/// Take-off 1.2 m behind the pad, then a slow forward climb toward it, then hover (~8.5 s).
const Flight& approach_flight() {
  static const Flight flight = [] {
    Flight f;
    auto scene = render::load_scene(render::default_scene_path("room"));
    EXPECT_TRUE(scene.ok());
    auto front = load_camera_info(default_calibration_path(CameraId::kFront));
    auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
    EXPECT_TRUE(front.ok() && bottom.ok());
    f.front = *front;
    auto imager = std::make_shared<RenderedScene>(std::make_shared<render::Scene>(std::move(*scene)), *front, *bottom);
    SimParams p;
    p.seed = 3;
    p.start.p_world_m = {-1.2, 0.0, 0.0};
    Simulator sim(p, *front, *bottom, imager);
    sim.takeoff();
    f.T_world_odom.translation() = Eigen::Vector3d(-1.2, 0.0, 0.0);
    while (sim.now_ns() < s_to_ns(8.5)) {
      const double t = ns_to_s(sim.now_ns());
      DroneCommand u = DroneCommand::hover_in_place();
      if (t >= 4.5 && t < 7.5) u = {0.0, -0.08, 0.0, 0.1, false};
      sim.set_command(u);
      const DroneInputs in = sim.spin(ms_to_ns(5));
      f.truth[sim.now_ns()] = sim.T_world_body();
      for (const auto& m : in.navdata) f.navdata.push_back(m);
      for (const auto& fr : in.frames)
        if (fr.camera == CameraId::kFront) f.frames.push_back(fr);
    }
    return f;
  }();
  return flight;
}

/// The room scene's landpad centre (on its 0.14 m box at the origin), world frame.
const Eigen::Vector3d kPadCentreWorld(0.0, 0.0, 0.14);

Eigen::Vector3d true_position(const Flight& f, TimeNs t) {
  auto it = f.truth.lower_bound(t);
  if (it == f.truth.end()) return f.truth.rbegin()->second.translation();
  return it->second.translation();
}

struct RunResult {
  std::vector<SlamOutput> out;
  SlamStats stats;
  double ate_rmse_m = 0;
  int tracked = 0;
  double final_scale_error = 1;
};

/// Runs the SLAM over the flight in arrival order; `blank` blacks out frames in [t0, t1).
/// prior_drift_mps: if non-zero, every frame gets the true odom pose as its prior, shifted by
/// this velocity times the capture time (the drift of a navdata integration).
/// landpad_noise_m >= 0: after each frame the pad's true centre in that frame's camera goes to
/// add_landpad_observation, with this much noise per axis.
/// landpad_before_map_only: only the frames before the map is initialised get one (a pad that
/// left the view when the map started).
RunResult run(const Flight& f, SlamParams params, TimeNs blank_t0 = -1, TimeNs blank_t1 = -1,
              const Eigen::Vector3d& prior_drift_mps = Eigen::Vector3d::Zero(), double landpad_noise_m = -1.0,
              bool landpad_before_map_only = false) {
  MonocularSlam slam(f.front, ardrone_mount(CameraId::kFront), params);
  RunResult r;
  std::size_t nav = 0;
  double sq = 0;
  for (const auto& fr : f.frames) {
    while (nav < f.navdata.size() && f.navdata[nav].t_arrival_ns <= fr.t_arrival_ns) slam.add_navdata(f.navdata[nav++]);
    VideoFrame frame = fr;
    if (fr.t_capture_ns >= blank_t0 && fr.t_capture_ns < blank_t1) frame.image = cv::Mat::zeros(fr.image.size(), CV_8UC1);
    std::optional<Eigen::Isometry3d> prior;
    if (!prior_drift_mps.isZero()) {
      auto it = f.truth.lower_bound(fr.t_capture_ns);
      if (it == f.truth.end()) --it;
      prior = f.T_world_odom.inverse() * it->second;
      prior->translation() += prior_drift_mps * ns_to_s(fr.t_capture_ns);
    }
    const SlamOutput o = slam.track(frame, prior);
    if (landpad_noise_m >= 0.0 && (!landpad_before_map_only || o.quality == TrackingQuality::kNotInitialized)) {
      static std::mt19937 rng(5);
      std::normal_distribution<double> n01(0, 1);
      auto it = f.truth.lower_bound(fr.t_capture_ns);
      if (it == f.truth.end()) --it;
      const Eigen::Isometry3d T_world_cam = it->second * ardrone_mount(CameraId::kFront).T_body_cam;
      const Eigen::Vector3d p_cam = T_world_cam.inverse() * kPadCentreWorld +
                                    landpad_noise_m * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      // (Whether or not it is in the image: this stands in for a pad seen all along.)
      if (p_cam.z() > 0.2) slam.add_landpad_observation(fr.t_capture_ns, p_cam);
    }
    r.out.push_back(o);
    if (o.quality == TrackingQuality::kGood || o.quality == TrackingQuality::kWeak) {
      const Eigen::Vector3d p_world = f.T_world_odom * o.T_odom_body.translation();
      sq += (p_world - true_position(f, fr.t_capture_ns)).squaredNorm();
      ++r.tracked;
    }
  }
  r.stats = slam.stats();
  r.ate_rmse_m = r.tracked > 0 ? std::sqrt(sq / r.tracked) : 1e9;
  return r;
}

SlamParams test_params() {
  SlamParams p;
  p.synchronous_mapping = true;
  return p;
}

TEST(MonocularSlam, ParamsValidate) {
  EXPECT_EQ(SlamParams{}.validate(), "");
  SlamParams bad;
  bad.good_ratio = 0.1;
  EXPECT_NE(bad.validate(), "");
}

TEST(MonocularSlam, InitialisesOnTheTakeoffAndTracksTheApproach) {
  // GIVEN a take-off and a forward approach rendered by the simulator
  const Flight& f = approach_flight();
  ASSERT_GT(f.frames.size(), 200u);
  // WHEN the SLAM runs on its forward frames and navdata
  const RunResult r = run(f, test_params());
  // THEN it initialises during the climb (no up-and-down manoeuvre), tracks nearly every
  // later frame and follows the truth to a few centimetres with a metric scale
  int first = -1;
  for (std::size_t i = 0; i < r.out.size(); ++i)
    if (r.out[i].quality != TrackingQuality::kNotInitialized) {
      first = static_cast<int>(i);
      break;
    }
  ASSERT_GE(first, 0);
  EXPECT_LT(ns_to_s(r.out[first].t_capture_ns), 2.0);
  EXPECT_GE(r.stats.keyframes_created, 5);
  EXPECT_EQ(r.stats.lost_frames, 0);
  EXPECT_GT(r.tracked, static_cast<int>(r.out.size()) - first - 5);
  EXPECT_LT(r.ate_rmse_m, 0.05) << "tracked " << r.tracked;
  EXPECT_TRUE(r.out.back().metric) << "scale rel std " << r.out.back().scale_rel_std;
}

TEST(MonocularSlam, DisplacementsFollowTheTrueMotion) {
  // GIVEN the rendered take-off and approach
  const Flight& f = approach_flight();
  // WHEN the SLAM runs on it
  const RunResult r = run(f, test_params());
  // THEN once the scale is metric, every displacement anchor (at least displacement_interval_s
  // apart) carries the body's motion since the previous one to a few millimetres, and the
  // chain is unbroken (the flight has no loss)
  const double interval_s = test_params().displacement_interval_s;
  int n = 0, chain_starts = 0;
  double sq = 0, err_len = 0, true_len = 0;
  TimeNs last_anchor = -1;
  for (const auto& o : r.out) {
    if (!o.displacement_anchor) continue;
    if (last_anchor >= 0) {
      EXPECT_GE(ns_to_s(o.t_capture_ns - last_anchor), interval_s - 1e-6);
    }
    last_anchor = o.t_capture_ns;
    if (o.displacement_from_ns < 0) {
      ++chain_starts;
      continue;
    }
    if (!o.metric) continue;
    const Eigen::Vector3d d_true = true_position(f, o.t_capture_ns) - true_position(f, o.displacement_from_ns);
    const Eigen::Vector3d err = f.T_world_odom.linear() * o.displacement_odom_m - d_true;
    sq += err.squaredNorm();
    err_len += err.norm();
    true_len += d_true.norm();
    EXPECT_GT(o.displacement_std_m, 0.0);
    ++n;
  }
  std::printf("%d displacements: rms error %.4f m, %.1f %% of the motion; %d chain starts\n", n,
              std::sqrt(sq / std::max(1, n)), 100.0 * err_len / std::max(1e-9, true_len), chain_starts);
  EXPECT_GE(n, 10);
  EXPECT_EQ(chain_starts, r.stats.initialisations);
  // (measured: 5 mm rms, 12 % of this slow flight's 3 cm steps: the pose jitter of single frames)
  EXPECT_LT(std::sqrt(sq / std::max(1, n)), 0.008);
  EXPECT_LT(err_len, 0.2 * true_len);
}

/// Length-weighted ratio of the output displacements to the true ones over the flight's last
/// `last_s` seconds (1: the scale is right).
double displacement_scale_ratio(const Flight& f, const RunResult& r, double last_s) {
  double along = 0, true_sq = 0;
  const TimeNs t_end = r.out.back().t_capture_ns;
  for (const auto& o : r.out) {
    if (!o.displacement_anchor || o.displacement_from_ns < 0 || ns_to_s(t_end - o.t_capture_ns) > last_s) continue;
    const Eigen::Vector3d d_true = true_position(f, o.t_capture_ns) - true_position(f, o.displacement_from_ns);
    along += (f.T_world_odom.linear() * o.displacement_odom_m).dot(d_true);
    true_sq += d_true.squaredNorm();
  }
  return true_sq > 0 ? along / true_sq : 0.0;
}

TEST(MonocularSlam, LandpadObservationsGiveTheMetricScale) {
  // GIVEN the rendered take-off and approach, with the pad's centre in the camera (as the conic
  // pose gives it, 3 mm noise) after every frame
  // (the tracked frames' pairs alone: the pre-map sightings of the take-off, located in the map,
  // are noisier and move this flight's ratio to ~0.983; LandpadSightingsBeforeTheMap... tests them)
  const Flight& f = approach_flight();
  SlamParams params = test_params();
  params.premap_landpad_frames = 0;
  const RunResult navdata_only = run(f, params);
  const RunResult with_pad = run(f, params, -1, -1, Eigen::Vector3d::Zero(), 0.003);
  // THEN landpad pairs enter the scale and the displacements of the approach are metric to ~1 %
  std::printf("landpad observations %d, pairs %d\n", with_pad.stats.landpad_observations, with_pad.stats.landpad_pairs);
  EXPECT_GT(with_pad.stats.landpad_pairs, 5);
  EXPECT_GT(with_pad.out.back().scale_landpad_pairs, 3);
  EXPECT_EQ(navdata_only.stats.landpad_pairs, 0);
  EXPECT_EQ(navdata_only.out.back().scale_landpad_pairs, 0);
  const double ratio_pad = displacement_scale_ratio(f, with_pad, 4.0);
  const double ratio_nav = displacement_scale_ratio(f, navdata_only, 4.0);
  std::printf("displacement scale over the last 4 s: %.4f with the pad, %.4f with navdata alone\n", ratio_pad,
              ratio_nav);
  EXPECT_NEAR(ratio_pad, 1.0, 0.015);
}

TEST(MonocularSlam, FloorPairsGiveTheMetricScaleWithoutThePad) {
  // GIVEN the rendered take-off and approach over the room's textured floor, no landpad
  const Flight& f = approach_flight();
  const RunResult without =
      run(f, test_params());  // (off by default: ScaleParams::floor_interval_s)
  SlamParams on = test_params();
  on.scale.floor_interval_s = 0.5;
  const RunResult with = run(f, on);
  // THEN the camera's height above the map's floor against the sonar's gives pairs, and the
  // approach's displacements are metric to ~1.5 %; without them only the navdata pairs scale it
  const double ratio_with = displacement_scale_ratio(f, with, 4.0);
  const double ratio_without = displacement_scale_ratio(f, without, 4.0);
  std::printf(
      "floor pairs %d (%d among the last estimate's inliers); displacement scale over the last 4 "
      "s: %.4f "
      "with, %.4f without\n",
      with.stats.floor_pairs, with.out.back().scale_floor_pairs, ratio_with, ratio_without);
  EXPECT_EQ(without.stats.floor_pairs, 0);
  EXPECT_GE(with.stats.floor_pairs, 4);
  EXPECT_GE(with.out.back().scale_floor_pairs, 3);
  EXPECT_NEAR(ratio_with, 1.0, 0.015);
}

TEST(MonocularSlam, LandpadSightingsBeforeTheMapScaleItOnceLocated) {
  // GIVEN the rendered take-off and approach, with the pad's centre in the camera (3 mm noise)
  // only for the frames before the map is initialised
  const Flight& f = approach_flight();
  SlamParams off = test_params();
  off.premap_landpad_frames = 0;
  const RunResult without = run(f, off, -1, -1, Eigen::Vector3d::Zero(), 0.003, true);
  const RunResult with = run(f, test_params(), -1, -1, Eigen::Vector3d::Zero(), 0.003, true);
  // THEN without the pre-map frames the pad gives no scale pair at all; with them, located in
  // the map once it exists, it does, and the approach's displacements are metric
  std::printf("landpad pairs: %d without pre-map frames, %d with (%d of them pre-map)\n", without.stats.landpad_pairs,
              with.stats.landpad_pairs, with.stats.premap_landpad_pairs);
  EXPECT_EQ(without.stats.landpad_pairs, 0);
  EXPECT_GE(with.stats.premap_landpad_pairs, 2);
  const double ratio_with = displacement_scale_ratio(f, with, 4.0);
  const double ratio_without = displacement_scale_ratio(f, without, 4.0);
  std::printf("displacement scale over the last 4 s: %.4f with, %.4f without\n", ratio_with, ratio_without);
  EXPECT_NEAR(ratio_with, 1.0, 0.03);
}

TEST(MonocularSlam, MappingThreadGivesTheSameResultAsSynchronousMapping) {
  const Flight& f = approach_flight();
  SlamParams async = test_params();
  async.synchronous_mapping = false;
  Flight shortened = f;
  shortened.frames.resize(std::min<std::size_t>(f.frames.size(), 150));
  const RunResult a = run(shortened, async), b = run(shortened, test_params());
  ASSERT_EQ(a.out.size(), b.out.size());
  for (std::size_t i = 0; i < a.out.size(); ++i) {
    ASSERT_EQ(a.out[i].quality, b.out[i].quality) << i;
    ASSERT_EQ(a.out[i].T_odom_body.translation(), b.out[i].T_odom_body.translation()) << i;
  }
}

TEST(MonocularSlam, RelocalisesAfterACameraBlackout) {
  // GIVEN the approach with 0.5 s of black frames in the middle of the forward flight
  const Flight& f = approach_flight();
  const TimeNs t0 = s_to_ns(5.5), t1 = s_to_ns(6.0);
  const RunResult r = run(f, test_params(), t0, t1);
  // THEN tracking is lost during the blackout, relocalises when the view returns, and the
  // trajectory after it is as good as before
  int lost_in = 0, good_after = 0, after = 0;
  for (const auto& o : r.out) {
    if (o.t_capture_ns >= t0 + ms_to_ns(40) && o.t_capture_ns < t1) lost_in += o.quality == TrackingQuality::kLost;
    if (o.t_capture_ns >= t1 + ms_to_ns(200)) {
      ++after;
      good_after += o.quality == TrackingQuality::kGood;
    }
  }
  EXPECT_GE(lost_in, 12);
  EXPECT_GE(r.stats.relocalisations, 1);
  EXPECT_GE(good_after, after - 2);
  EXPECT_LT(r.ate_rmse_m, 0.06);
}

TEST(MonocularSlam, AnchorsTheMapOnTheFirstViewDespiteADriftingPrior) {
  // GIVEN the approach with a prior that drifts by 5 cm/s (as a navdata integration in hover
  // does), so that at the map's initialisation the prior is already several cm off
  const Flight& f = approach_flight();
  const Eigen::Vector3d drift(0.04, -0.03, 0.0);
  SlamParams anchored = test_params();
  anchored.anchor_first_view = true;
  SlamParams unanchored = test_params();
  unanchored.anchor_first_view = false;
  // WHEN the SLAM runs with and without the anchoring on the first view
  const RunResult a = run(f, anchored, -1, -1, drift);
  const RunResult u = run(f, unanchored, -1, -1, drift);
  // THEN the first view (on the ground, whose prior is exact) is located in the map, and the
  // trajectory follows the truth, while without it the initial drift stays in every pose
  EXPECT_TRUE(a.stats.first_view_anchored);
  EXPECT_GT(a.stats.anchor_shift_m, 0.03);
  EXPECT_LT(a.ate_rmse_m, 0.04) << "tracked " << a.tracked;
  EXPECT_FALSE(u.stats.first_view_anchored);
  EXPECT_GT(u.ate_rmse_m, a.ate_rmse_m + 0.02) << "anchored " << a.ate_rmse_m << " m, not anchored " << u.ate_rmse_m << " m";
}

TEST(MonocularSlam, IntegratedOutputHasNoJumpWhenTheScaleChanges) {
  // GIVEN the approach, WHEN the SLAM runs with the odometry-style output
  const Flight& f = approach_flight();
  SlamParams params = test_params();
  params.integrate_output = true;
  const RunResult r = run(f, params);
  // THEN consecutive outputs while tracking with a metric scale never jump by more than the
  // drone can fly in one frame (< 3 cm at <= 0.6 m/s and 30 fps, with margin), and the
  // trajectory is as accurate as the map-through-one-scale output
  double max_step = 0;
  for (std::size_t i = 1; i < r.out.size(); ++i) {
    const auto& a = r.out[i - 1];
    const auto& b = r.out[i];
    if (!a.metric || !b.metric || b.quality == TrackingQuality::kLost || a.quality == TrackingQuality::kLost) continue;
    max_step = std::max(max_step, (b.T_odom_body.translation() - a.T_odom_body.translation()).norm());
  }
  EXPECT_LT(max_step, 0.03);
  EXPECT_LT(r.ate_rmse_m, 0.05);
}

}  // namespace
}  // namespace alight::slam
