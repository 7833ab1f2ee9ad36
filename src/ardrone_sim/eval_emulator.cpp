#include "alight/ardrone_sim/eval_emulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "alight/ardrone/driver.h"
#include "alight/core/stats.h"
#include "alight/ardrone_sim/emulator.h"
#include "alight/drone/link_guard.h"
#include "alight/sim/rendered_scene.h"

namespace alight::ardrone {
namespace {

using Clock = std::chrono::steady_clock;

bool airborne(FlightState s) {
  return s == FlightState::kTakingOff || s == FlightState::kFlying || s == FlightState::kHovering ||
         s == FlightState::kLanding;
}

/// The truth at the emulator's last touchdown, written on its simulation thread.
struct Touchdown {
  std::mutex mutex;
  bool flew = false, on_ground = false, on_pad_box = false, emergency = false;
  double error_m = -1;
  int touchdowns = 0;
};

LandingPathSummary summarise(const std::vector<bool>& on_pad, const std::vector<double>& errors_on_pad,
                             int aborted, int off_pad_unreported, int runs) {
  LandingPathSummary s;
  s.aborted = aborted;
  s.off_pad_unreported = off_pad_unreported;
  const auto n_on_pad = std::count(on_pad.begin(), on_pad.end(), true);
  s.success_rate = runs > 0 ? static_cast<double>(n_on_pad) / runs : 0.0;
  s.landing_error_mean_m = mean(errors_on_pad);
  s.landing_error_std_m = sample_std(errors_on_pad);
  s.landing_error_p95_m = nearest_rank_quantile(errors_on_pad, 0.95);  // as eval_land reports it
  return s;
}

}  // namespace

std::string EmulatorFlightParams::validate() const {
  if (port_base < 1 || port_base > 65535 - 6) return "port base must be in 1..65529";
  if (port_attempts < 1) return "port attempts must be at least 1";
  if (!(navdata_loss >= 0.0 && navdata_loss < 1.0)) return "navdata loss must be in [0, 1)";
  if (!(latency_ms >= 0.0 && latency_ms <= 10000.0)) return "latency must be in [0, 10000] ms";
  if (!(give_up_after_loss_s > 0.0)) return "give-up time after link loss must be positive";
  if (!(touchdown_wait_s >= 0.0)) return "touchdown wait must not be negative";
  return {};
}

std::string EvalEmulatorParams::validate() const {
  if (runs < 1) return "runs must be at least 1";
  if (!(real_time_lag_limit_ms > 0.0)) return "real-time lag limit must be positive";
  if (link.port_base + 10 * (runs - 1) + 10 * (link.port_attempts - 1) > 65535 - 6)
    return fmt::format("port base {} + 10 per run and attempt runs past port 65529", link.port_base);
  return link.validate();
}

Result<EmulatorLandingResult> fly_emulator_landing(const SimLandingConfig& config,
                                                   const EmulatorFlightParams& p,
                                                   const EmulatorLandingObserver& observer) {
  if (auto e = p.validate(); !e.empty()) return make_error("emulator flight: " + e);
  const render::Scene& scene = *config.scene;
  auto imager = std::make_shared<RenderedScene>(config.scene, config.front, config.bottom, config.render);
  SimParams sim = config.sim;
  // Start on whatever is below (floor or a box top), as fly_sim_landing does.
  if (sim.start.flight_state == FlightState::kLanded)
    sim.start.p_world_m.z() = imager->ground_height(sim.start.p_world_m.x(), sim.start.p_world_m.y());

  // 1. The emulator, on the first free port base.
  EmulatorParams ep;
  ep.bind_address = p.bind_address;
  ep.navdata_loss = p.navdata_loss;
  ep.latency_ms = p.latency_ms;
  ep.seed = p.loss_seed;
  std::unique_ptr<ArdroneEmulator> emulator;
  std::string bind_error;
  for (int attempt = 0; attempt < p.port_attempts && !emulator; ++attempt) {
    ep.port_base = p.port_base + 10 * attempt;
    auto e = ArdroneEmulator::create(ep, sim, config.front, config.bottom, imager);
    if (e) emulator = std::move(*e);
    else bind_error = e.error();
  }
  if (!emulator)
    return make_error(fmt::format("no free port base from {} ({} tried): {}", p.port_base,
                                  p.port_attempts, bind_error));

  // 2. Ground truth at every touchdown (on the emulator's simulation thread).
  const double pad_top = scene.pad->T_world_pad.translation().z();
  Touchdown touchdown;
  emulator->on_flight_state = [&](FlightState, FlightState to, const Simulator& s) {
    std::lock_guard lock(touchdown.mutex);
    if (airborne(to)) {
      touchdown.flew = true;
      touchdown.on_ground = false;
    }
    if (to == FlightState::kEmergency) touchdown.emergency = true;
    if ((to == FlightState::kLanded || to == FlightState::kEmergency) && touchdown.flew) {
      touchdown.on_ground = true;
      ++touchdown.touchdowns;
      touchdown.error_m = bottom_camera_pad_error(s, scene);
      touchdown.on_pad_box = std::abs(s.truth().p_world_m.z() - pad_top) < 0.02;
    }
  };
  emulator->start();

  // 3. The driver and the mission, as `alight land --drone` builds them, with this run's
  //    mission parameters (settle altitude, pad radius).
  DriverParams dp;
  dp.address.host = p.bind_address;
  dp.address.port_base = ep.port_base;
  auto connected = ArdroneDrone::connect(dp);
  if (!connected) {
    emulator->stop();
    return make_error(connected.error());
  }
  EmulatorLandingResult r;
  r.port_base = ep.port_base;
  {
    std::unique_ptr<ArdroneDrone> driver = std::move(*connected);
    LinkGuard drone(*driver, s_to_ns(p.give_up_after_loss_s));
    MissionRunner runner(drone, config.front, config.bottom, config.runner);
    if (observer.on_transition) runner.on_transition = observer.on_transition;
    const TimeNs t_start_ns = driver->now_ns();
    try {
      r.outcome = runner.run();
    } catch (const LinkGone& gone) {
      r.outcome.aborted = true;
      r.outcome.abort_reason = fmt::format("link to the drone lost ({})", gone.why);
      r.outcome.t_start_ns = t_start_ns;
      r.outcome.t_end_ns = driver->now_ns();
    }
    // The touchdown reaches the truth before the mission hears of it, unless the mission ended
    // in the air (timeout, lost link): then the driver lands the drone below.
    const auto deadline = Clock::now() + std::chrono::duration<double>(p.touchdown_wait_s);
    while (Clock::now() < deadline) {
      {
        std::lock_guard lock(touchdown.mutex);
        if (!touchdown.flew || touchdown.on_ground) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const DriverStats ds = driver->stats();
    r.navdata_accepted = ds.navdata.accepted;
    r.frames_delivered = ds.frames_delivered;
    r.navdata_delay_ms = ds.navdata_delay_ms;
    r.video_delay_ms = ds.video_delay_ms;
  }  // the driver lands (if still flying) and stops
  emulator->stop();
  const EmulatorStats es = emulator->stats();
  r.navdata_sent = es.navdata_sent;
  r.navdata_dropped = es.navdata_dropped;
  r.frames_sent = es.frames_sent;
  r.max_lag_ms = es.max_lag_ms;

  // 4. Judged as fly_sim_landing judges: on the ground after the mission's LAND, on the pad box,
  //    the bottom camera within the pad's radius.
  std::lock_guard lock(touchdown.mutex);
  r.duration_s = r.outcome.duration_s();
  r.aborted = r.outcome.aborted;
  r.abort_reason = r.outcome.abort_reason;
  r.emergency = touchdown.emergency;
  r.touched_down = touchdown.flew && touchdown.on_ground;
  if (r.touched_down) r.touchdown_error_m = touchdown.error_m;
  r.landed = r.outcome.landed && r.touched_down && !touchdown.emergency;
  if (r.landed) r.landing_error_m = touchdown.error_m;
  r.on_pad = r.landed && touchdown.on_pad_box && touchdown.error_m <= scene.pad->radius_m;
  r.touched_down_off_pad = r.touched_down && !r.on_pad;
  return r;
}

EvalEmulatorSummary eval_emulator(const SimLandingConfig& base, const EvalEmulatorParams& params,
                                  const EvalEmulatorProgress& progress) {
  const auto t0 = Clock::now();
  EvalEmulatorSummary sum;
  sum.runs = params.runs;
  sum.per_run.resize(static_cast<std::size_t>(params.runs));
  constexpr bool kStartOnGround = true;  // see the header: the protocol cannot start in the air
  const auto config_of = [&](int i, EvalRun* d) {
    return eval_run_config(base, params.envelope, params.seed + static_cast<std::uint64_t>(i),
                           kStartOnGround, d);
  };
  std::mutex progress_mutex;

  // (a) In process, deterministic: on a second thread while the emulator flies, or first.
  const auto fly_in_process = [&] {
    for (int i = 0; i < params.runs; ++i) {
      EvalRun run;
      const auto tr = Clock::now();
      const SimLandingConfig c = config_of(i, &run);
      run.result = fly_sim_landing(c);
      run.wall_s = std::chrono::duration<double>(Clock::now() - tr).count();
      std::lock_guard lock(progress_mutex);
      sum.per_run[static_cast<std::size_t>(i)].in_process = run;
      if (progress.in_process_done) progress.in_process_done(i, run);
    }
  };
  std::thread in_process_thread;
  if (params.concurrent_in_process) in_process_thread = std::thread(fly_in_process);
  else fly_in_process();

  // (b) Through the protocol, one at a time (real time).
  for (int i = 0; i < params.runs; ++i) {
    const SimLandingConfig c = config_of(i, nullptr);
    EmulatorFlightParams link = params.link;
    link.port_base = params.link.port_base + 10 * i;
    link.loss_seed = params.seed + static_cast<std::uint64_t>(i);
    EmulatorLandingObserver obs;
    if (progress.emulator_transition)
      obs.on_transition = [&, i](const MissionTransition& tr) {
        std::lock_guard lock(progress_mutex);
        progress.emulator_transition(i, tr);
      };
    auto flown = fly_emulator_landing(c, link, obs);
    std::lock_guard lock(progress_mutex);
    EvalEmulatorRun& run = sum.per_run[static_cast<std::size_t>(i)];
    if (flown) run.emulator = std::move(*flown);
    else run.emulator_error = flown.error();
    if (progress.emulator_done) progress.emulator_done(i, run);
  }
  if (in_process_thread.joinable()) in_process_thread.join();

  // Figures per path, the way eval_land counts them.
  std::vector<bool> a_on_pad, b_on_pad;
  std::vector<double> a_errors, b_errors, differences;
  int a_aborted = 0, b_aborted = 0, a_unreported = 0, b_unreported = 0, b_failed = 0;
  for (const EvalEmulatorRun& run : sum.per_run) {
    const SimLandingResult& a = run.in_process.result;
    const EmulatorLandingResult& b = run.emulator;
    a_on_pad.push_back(a.on_pad);
    if (a.on_pad) a_errors.push_back(a.landing_error_m);
    if (a.aborted) ++a_aborted;
    if (a.touched_down_off_pad && !a.aborted) ++a_unreported;
    if (!run.emulator_error.empty()) {
      ++b_failed;
      b_on_pad.push_back(false);
      continue;
    }
    b_on_pad.push_back(b.on_pad);
    if (b.max_lag_ms > params.real_time_lag_limit_ms) ++sum.emulator_behind_real_time;
    if (b.on_pad) b_errors.push_back(b.landing_error_m);
    if (b.aborted) ++b_aborted;
    if (b.touched_down_off_pad && !b.aborted) ++b_unreported;
    if (a.on_pad && b.on_pad) differences.push_back(b.landing_error_m - a.landing_error_m);
  }
  sum.in_process = summarise(a_on_pad, a_errors, a_aborted, a_unreported, params.runs);
  sum.emulator = summarise(b_on_pad, b_errors, b_aborted, b_unreported, params.runs);
  sum.emulator.failed_to_run = b_failed;
  sum.both_on_pad = static_cast<int>(differences.size());
  if (!differences.empty()) sum.error_difference_mean_m = mean(differences);
  sum.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return sum;
}

}  // namespace alight::ardrone
