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

// A simulated drone hovering 1 m up near the pad, its flow velocities biased by ~5 cm/s, no
// camera frames (the tests below make the pad observations themselves).
SimParams hovering_with_biased_flow() {
  SimParams p;
  p.seed = 11;
  p.render_frames = false;
  p.start.p_world_m = {0.1, -0.1, 1.0};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  p.sensors.velocity_bias_std_mps = 0.05;
  p.sensors.velocity_scale_error_std = 0.0;
  return p;
}

// One 30 ms cycle of the blackout flights: a gentle sway command, the navdata into the filter,
// and a bottom-camera pad observation (5 mm noise) every other cycle while the pad is in view
// (the first 8 s).
void sway_cycle(int cycle, Simulator& sim, Ekf& ekf, std::mt19937& rng, std::normal_distribution<double>& n01) {
  const double t = cycle * 0.03;
  DroneCommand u{0.15 * std::sin(t * 0.7), 0.15 * std::sin(t * 0.5), 0.0, 0.0, false};
  sim.set_command(u);
  ekf.add_command(sim.now_ns(), u);
  auto in = sim.spin(ms_to_ns(30));
  for (const auto& m : in.navdata) ekf.add_navdata(m);
  if (t < 8.0 && cycle % 2 == 0) {
    Eigen::Vector3d p_cam = sim.T_world_cam(CameraId::kBottom).inverse() * kPadWorld;
    p_cam += 0.005 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    ekf.add_pad_observation(sim.now_ns(), sim.now_ns(), ardrone_mount(CameraId::kBottom), p_cam);
  }
}

// GIVEN optical-flow velocities with a per-flight bias of several cm/s and the pad in view of the
// bottom camera for 8 s, WHEN the pad then leaves the view for 10 s (a recovery), THEN the
// estimate of the pad relative to the drone drifts far less with the bias learnt than without.
double drift_after_blackout(double bias_prior_mps) {
  const SimParams p = hovering_with_biased_flow();
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  EkfParams ep;
  ep.flow_bias_initial_mps = bias_prior_mps;
  Ekf ekf(ep);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  Eigen::Vector3d err_at_blackout = Eigen::Vector3d::Zero();
  for (int cycle = 0; cycle < 600; ++cycle) {  // 18 s
    sway_cycle(cycle, sim, ekf, rng, n01);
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

// A SLAM-like visual input: the truth in a map frame whose origin jumps (re-anchoring, a bundle
// adjustment moving the map) at 5 s and 12 s and whose scale estimate changes at 6 s, with a
// true scale error of 6 % on top.
enum class VisualMode { kNone, kPosition, kDisplacement };
struct VisualRun {
  double drift_m = -1;          ///< |change of the pad-relative error| over the blackout, m
  double in_view_rmse_m = 0;    ///< pad-relative error while the pad is in view (after 2 s)
  double scale_error = 0;       ///< the filter's visual scale error at the end
  EkfStats stats;
};
VisualRun visual_blackout_run(VisualMode mode) {
  const SimParams p = hovering_with_biased_flow();
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  Ekf ekf;
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  const Eigen::Vector3d p0 = p.start.p_world_m;
  // Output position of the visual input at a time: its map's origin (odom, m) plus the scale
  // estimate times the true-scale error times the displacement from the start.
  auto visual_position = [&](double t, const Eigen::Vector3d& p_true) {
    const Eigen::Vector3d origin = t < 5.0 ? Eigen::Vector3d(0, 0, 0)
                                   : t < 12.0 ? Eigen::Vector3d(0.08, -0.05, 0.02)
                                              : Eigen::Vector3d(-0.04, 0.09, 0.0);
    const double scale_estimate = t < 6.0 ? 1.0 : 0.95;
    return Eigen::Vector3d(p0 + origin + scale_estimate * 1.06 * (p_true - p0));
  };
  struct VisualSample { TimeNs t_capture, t_arrival; Eigen::Vector3d p, d; TimeNs t_from; };
  std::deque<VisualSample> visual;
  TimeNs last_visual_ns = -1;
  Eigen::Vector3d last_true = Eigen::Vector3d::Zero(), last_jitter = Eigen::Vector3d::Zero();
  Eigen::Vector3d err_at_blackout = Eigen::Vector3d::Zero();
  double sum2 = 0;
  int n = 0;
  VisualRun r;
  for (int cycle = 0; cycle < 600; ++cycle) {  // 18 s; the pad is in view until 8 s
    const double t = cycle * 0.03;
    sway_cycle(cycle, sim, ekf, rng, n01);
    // The visual input every 0.3 s (positions: every cycle), 60 ms late, 2 mm of jitter per pose.
    if (mode != VisualMode::kNone && t > 1.0 && (mode == VisualMode::kPosition || cycle % 10 == 0)) {
      const Eigen::Vector3d p_true = sim.truth().p_world_m;
      const Eigen::Vector3d jitter = 0.002 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      VisualSample v{sim.now_ns(), sim.now_ns() + ms_to_ns(60), visual_position(t, p_true) + jitter, {}, last_visual_ns};
      // The displacement through the current map and scale estimate (what the SLAM outputs).
      v.d = visual_position(t, p_true) + jitter - (visual_position(t, last_true) + last_jitter);
      visual.push_back(v);
      last_visual_ns = sim.now_ns();
      last_true = p_true;
      last_jitter = jitter;
    }
    while (!visual.empty() && visual.front().t_arrival <= sim.now_ns()) {
      const VisualSample& v = visual.front();
      if (mode == VisualMode::kPosition) ekf.add_visual_position(v.t_capture, v.p, 0.01);
      if (mode == VisualMode::kDisplacement) ekf.add_visual_displacement(v.t_capture, v.t_from, v.d, 0.004);
      visual.pop_front();
    }
    ekf.advance(sim.now_ns());
    const EkfEstimate e = ekf.estimate(sim.now_ns());
    const Eigen::Vector3d err = e.pad_rel_world() - (kPadWorld - sim.truth().p_world_m);
    if (t > 2.0 && t < 8.0) {
      sum2 += err.head<2>().squaredNorm();
      ++n;
    }
    if (cycle == 280) err_at_blackout = err;  // 8.4 s: the last observation is fused
    if (cycle == 599) {
      r.drift_m = (err - err_at_blackout).head<2>().norm();
      r.scale_error = e.visual_scale_error;
    }
  }
  r.in_view_rmse_m = std::sqrt(sum2 / std::max(1, n));
  r.stats = ekf.stats();
  return r;
}

// GIVEN a visual input whose map frame jumps and is rescaled and whose scale is 6 % off, WHEN
// the filter fuses its displacements, THEN the pad-relative estimate is as good as without it
// while the pad is in view, the scale error is learnt from the pad, and through a 10 s blackout
// of the pad it drifts far less than on navdata alone; fused as absolute positions, the same
// input pulls the estimate away.
TEST(Ekf, VisualDisplacementsIgnoreTheMapFramesDriftAndCarryThroughABlackout) {
  const VisualRun none = visual_blackout_run(VisualMode::kNone);
  const VisualRun pos = visual_blackout_run(VisualMode::kPosition);
  const VisualRun disp = visual_blackout_run(VisualMode::kDisplacement);
  std::printf("pad-relative error in view / drift over the blackout: navdata %.4f / %.4f m, positions %.4f / %.4f m, "
              "displacements %.4f / %.4f m (scale error learnt %.3f, %d fused, %d gated)\n",
              none.in_view_rmse_m, none.drift_m, pos.in_view_rmse_m, pos.drift_m, disp.in_view_rmse_m, disp.drift_m,
              disp.scale_error, disp.stats.visual_displacements_fused, disp.stats.gated);
  EXPECT_GT(disp.stats.visual_displacements_fused, 50);
  EXPECT_LT(disp.in_view_rmse_m, 1.2 * none.in_view_rmse_m + 0.002);
  EXPECT_LT(disp.drift_m, 0.5 * none.drift_m);
  EXPECT_LT(disp.drift_m, 0.5 * pos.drift_m);
  EXPECT_NEAR(disp.scale_error, 1.06 * 0.95 - 1.0, 0.03);
}

// GIVEN displacements with a gap (a lost SLAM frame) and one whose start is not the previous
// measurement, WHEN fused, THEN each only starts a new chain and nothing is fused across it.
TEST(Ekf, VisualDisplacementChainsBreakOnGaps) {
  NavdataMessage first;
  first.t_capture_ns = 0;
  first.flight_state = FlightState::kHovering;
  first.altitude_m = 1.0;
  Ekf ekf;
  ekf.add_navdata(first);
  const TimeNs dt = ms_to_ns(33);
  ekf.add_visual_displacement(1 * dt, -1, Eigen::Vector3d::Zero(), 0.003);                        // starts
  ekf.add_visual_displacement(2 * dt, 1 * dt, Eigen::Vector3d(0.001, 0, 0), 0.003);              // fused
  ekf.add_visual_displacement(4 * dt, 3 * dt, Eigen::Vector3d(0.5, 0, 0), 0.003);                // gap: starts
  ekf.add_visual_displacement(5 * dt, 4 * dt, Eigen::Vector3d(0.0, 0.001, 0), 0.003);            // fused
  ekf.advance(s_to_ns(2.0));
  EXPECT_EQ(ekf.stats().visual_displacements_fused, 2);
  EXPECT_EQ(ekf.stats().visual_chains_started, 2);
  EXPECT_LT(ekf.estimate(s_to_ns(2.0)).p_world_m.head<2>().norm(), 0.05);  // the 0.5 m step was never fused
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
