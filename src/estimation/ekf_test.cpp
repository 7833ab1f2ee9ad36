// The EKF against the simulator's ground truth, with delayed measurements.
#include "alight/estimation/ekf.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "alight/sim/simulator.h"

namespace alight {
namespace {

const Eigen::Vector3d kPadWorld(0.0, 0.0, 0.14);

struct RunResult {
  double pad_rel_rmse_m = 0;  ///< error of (pad - drone) over the run
  double vel_rmse_mps = 0;
  EkfStats stats;
};

// GIVEN a simulated flight with navdata (40 ms late) and pad observations from the bottom
// camera (120 ms late), WHEN the EKF fuses them, THEN its estimate of the pad relative to the
// drone at now + control delay tracks the truth.
RunResult run(bool compensate, std::uint64_t seed = 3) {
  SimParams p;
  p.seed = seed;
  p.render_frames = false;
  p.start.p_world_m = {-0.3, 0.2, 1.0};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  p.sensors.navdata_delay_ms = 40;
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  EkfParams ep;
  ep.compensate_delays = compensate;
  Ekf ekf(ep);
  const CameraMount bottom = ardrone_mount(CameraId::kBottom);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  struct PendingObs { TimeNs t_capture, t_arrival; Eigen::Vector3d p; };
  std::deque<PendingObs> obs;
  TimeNs next_obs = 0;
  double sum_pad = 0, sum_vel = 0;
  int n = 0;
  for (int cycle = 0; cycle < 400; ++cycle) {  // 12 s, 30 ms cycles
    const double t = cycle * 0.03;
    // A lively manoeuvre: sway left/right and back/forth.
    DroneCommand u{0.35 * std::sin(t * 1.3), 0.35 * std::sin(t * 0.9 + 1.0), 0.0, 0.0, false};
    sim.set_command(u);
    ekf.add_command(sim.now_ns(), u);
    auto in = sim.spin(ms_to_ns(30));
    for (const auto& m : in.navdata) ekf.add_navdata(m);
    // Pad observations at 15 Hz from the truth at capture time, delivered 120 ms later.
    if (sim.now_ns() >= next_obs) {
      const Eigen::Isometry3d T_wc = sim.T_world_cam(CameraId::kBottom);
      Eigen::Vector3d p_cam = T_wc.inverse() * kPadWorld;
      p_cam += 0.005 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      obs.push_back({sim.now_ns(), sim.now_ns() + ms_to_ns(120), p_cam});
      next_obs += ms_to_ns(66);
    }
    while (!obs.empty() && obs.front().t_arrival <= sim.now_ns()) {
      ekf.add_pad_observation(obs.front().t_capture, obs.front().t_arrival, bottom, obs.front().p);
      obs.pop_front();
    }
    ekf.advance(sim.now_ns());
    if (t < 2.0) continue;  // settle
    const EkfEstimate e = ekf.estimate(sim.now_ns());
    const Eigen::Vector3d truth_rel = kPadWorld - sim.truth().p_world_m;
    sum_pad += (e.pad_rel_world() - truth_rel).squaredNorm();
    sum_vel += (e.v_world_mps - sim.truth().v_world_mps).squaredNorm();
    ++n;
  }
  RunResult r;
  r.pad_rel_rmse_m = std::sqrt(sum_pad / n);
  r.vel_rmse_mps = std::sqrt(sum_vel / n);
  r.stats = ekf.stats();
  return r;
}

TEST(Ekf, TracksTheTruthWithDelayedMeasurements) {
  const RunResult r = run(true);
  EXPECT_LT(r.pad_rel_rmse_m, 0.03);
  EXPECT_LT(r.vel_rmse_mps, 0.08);
  EXPECT_GT(r.stats.pad_fused, 100);
  EXPECT_GT(r.stats.navdata_fused, 2000);
}

TEST(Ekf, DelayCompensationBeatsFusingOnArrival) {
  const RunResult with = run(true);
  const RunResult without = run(false);
  std::printf("pad-relative RMSE: compensated %.4f m, on arrival %.4f m\n", with.pad_rel_rmse_m,
              without.pad_rel_rmse_m);
  EXPECT_LT(with.pad_rel_rmse_m, 0.7 * without.pad_rel_rmse_m)
      << "with " << with.pad_rel_rmse_m << " without " << without.pad_rel_rmse_m;
}

// GIVEN optical-flow velocities with a per-flight bias of several cm/s and the pad in view of the
// bottom camera for 8 s, WHEN the pad then leaves the view for 10 s (a recovery), THEN the
// estimate of the pad relative to the drone drifts far less with the bias learnt than without.
double drift_after_blackout(double bias_prior_mps) {
  SimParams p;
  p.seed = 11;
  p.render_frames = false;
  p.start.p_world_m = {0.1, -0.1, 1.0};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  p.sensors.velocity_bias_std_mps = 0.05;
  p.sensors.velocity_scale_error_std = 0.0;
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  EkfParams ep;
  ep.flow_bias_initial_mps = bias_prior_mps;
  Ekf ekf(ep);
  const CameraMount bottom = ardrone_mount(CameraId::kBottom);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  Eigen::Vector3d err_at_blackout = Eigen::Vector3d::Zero();
  for (int cycle = 0; cycle < 600; ++cycle) {  // 18 s
    const double t = cycle * 0.03;
    DroneCommand u{0.15 * std::sin(t * 0.7), 0.15 * std::sin(t * 0.5), 0.0, 0.0, false};
    sim.set_command(u);
    ekf.add_command(sim.now_ns(), u);
    auto in = sim.spin(ms_to_ns(30));
    for (const auto& m : in.navdata) ekf.add_navdata(m);
    if (t < 8.0 && cycle % 2 == 0) {
      Eigen::Vector3d p_cam = sim.T_world_cam(CameraId::kBottom).inverse() * kPadWorld;
      p_cam += 0.005 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      ekf.add_pad_observation(sim.now_ns(), sim.now_ns(), bottom, p_cam);
    }
    ekf.advance(sim.now_ns());
    const EkfEstimate e = ekf.estimate(sim.now_ns());
    const Eigen::Vector3d err = e.pad_rel_world() - (kPadWorld - sim.truth().p_world_m);
    if (cycle == 280) err_at_blackout = err;  // 8.4 s: the last observation is fused
    if (cycle == 599) return (err - err_at_blackout).head<2>().norm();
  }
  return -1;
}

TEST(Ekf, LearnsTheFlowBiasWhileThePadIsInView) {
  const double learnt = drift_after_blackout(0.03);
  const double unmodelled = drift_after_blackout(1e-4);
  std::printf("drift over 10 s without the pad: bias learnt %.3f m, bias not modelled %.3f m\n", learnt,
              unmodelled);
  ASSERT_GT(unmodelled, 0.1) << "this seed's flow bias is too small to test anything";
  EXPECT_LT(learnt, 0.3 * unmodelled);
}

TEST(Ekf, GatesOutlierPadObservations) {
  SimParams p;
  p.render_frames = false;
  p.start.p_world_m = {0, 0, 1.0};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  Ekf ekf;
  const CameraMount bottom = ardrone_mount(CameraId::kBottom);
  for (int cycle = 0; cycle < 100; ++cycle) {
    sim.set_command(DroneCommand::hover_in_place());
    ekf.add_command(sim.now_ns(), DroneCommand::hover_in_place());
    auto in = sim.spin(ms_to_ns(30));
    for (const auto& m : in.navdata) ekf.add_navdata(m);
    const Eigen::Vector3d p_cam = sim.T_world_cam(CameraId::kBottom).inverse() * kPadWorld;
    // Every tenth observation is a wild false detection 1 m off.
    const Eigen::Vector3d obs = cycle % 10 == 5 ? Eigen::Vector3d(p_cam + Eigen::Vector3d(1.0, 0.5, 0)) : p_cam;
    ekf.add_pad_observation(sim.now_ns(), sim.now_ns(), bottom, obs);
    ekf.advance(sim.now_ns());
  }
  ekf.advance(sim.now_ns() + s_to_ns(1.0));
  EXPECT_GE(ekf.stats().gated, 8);
  const EkfEstimate e = ekf.estimate(sim.now_ns());
  EXPECT_LT((e.pad_rel_world() - (kPadWorld - sim.truth().p_world_m)).norm(), 0.03);
}

TEST(Ekf, SonarStepOverTheBoxMovesTheGroundNotTheDrone) {
  SimParams p;
  p.render_frames = false;
  p.start.p_world_m = {-1.0, 0, 0.8};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  // The box under the pad: the simulator's stand-in ground with a 0.14 m box.
  class BoxGround : public SceneImager {
   public:
    void render(CameraId, const Eigen::Isometry3d&, cv::Mat&) override {}
    double ground_height(double x, double y) const override {
      return (std::abs(x) < 0.25 && std::abs(y) < 0.25) ? 0.14 : 0.0;
    }
    double ground_texture(double, double) const override { return 1.0; }
  };
  Simulator sim(p, CameraInfo{}, CameraInfo{}, std::make_shared<BoxGround>());
  Ekf ekf;
  double max_err = 0;
  for (int cycle = 0; cycle < 200; ++cycle) {
    DroneCommand u{0, -0.12, 0, 0, false};
    sim.set_command(u);
    ekf.add_command(sim.now_ns(), u);
    auto in = sim.spin(ms_to_ns(30));
    for (const auto& m : in.navdata) ekf.add_navdata(m);
    ekf.advance(sim.now_ns());
    const double err = std::abs(ekf.estimate(sim.now_ns()).p_world_m.z() - sim.truth().p_world_m.z());
    if (cycle > 20) max_err = std::max(max_err, err);
  }
  EXPECT_GE(ekf.stats().ground_jumps, 2);  // onto the box and off it again
  EXPECT_LT(max_err, 0.06);
}

}  // namespace
}  // namespace alight
