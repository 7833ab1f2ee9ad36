#include "alight/scenario/eval_land.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <mutex>
#include <random>
#include <thread>

#include "alight/core/stats.h"

namespace alight {

Result<Envelope> parse_envelope(const std::string& s) {
  if (s == "paper") return Envelope::kPaper;
  if (s == "wide") return Envelope::kWide;
  if (s == "far") return Envelope::kFar;
  return make_error(fmt::format("unknown envelope '{}' (expected paper, wide or far)", s));
}

const char* to_string(Envelope e) {
  switch (e) {
    case Envelope::kPaper: return "paper";
    case Envelope::kWide: return "wide";
    case Envelope::kFar: return "far";
  }
  return "?";
}

const char* default_scene(Envelope e) { return e == Envelope::kFar ? "hall" : "room"; }

namespace {
// Where a start may lie: inside the room, kStartWallMarginM from its walls.
bool in_start_area(const render::Room& room, const Eigen::Vector2d& q) {
  const double m = kStartWallMarginM;
  return q.x() > room.min_m.x() + m && q.x() < room.max_m.x() - m && q.y() > room.min_m.y() + m &&
         q.y() < room.max_m.y() - m;
}
}  // namespace

EnvelopeRanges envelope_ranges(Envelope e) {
  switch (e) {
    case Envelope::kPaper:
      return {1.1, 1.3, 5.0, 0.45, 0.55};
    case Envelope::kWide:
      return {0.8, 3.0, 25.0, 0.4, 1.2};
    case Envelope::kFar:
      return {3.0, 5.0, 15.0, 0.4, 1.2};
  }
  return {1.1, 1.3, 5.0, 0.45, 0.55};
}

std::string envelope_fits_scene(Envelope e, const render::Scene& scene) {
  if (!scene.pad) return "the scene has no landpad";
  const Eigen::Vector3d pad = scene.pad->T_world_pad.translation();
  const Eigen::Vector3d lo = scene.room.min_m, hi = scene.room.max_m;
  const double m = kStartWallMarginM;
  // The farthest point of the allowed rectangle from the pad is one of its corners.
  const double dx = std::max(std::abs(pad.x() - (lo.x() + m)), std::abs(pad.x() - (hi.x() - m)));
  const double dy = std::max(std::abs(pad.y() - (lo.y() + m)), std::abs(pad.y() - (hi.y() - m)));
  const double farthest = std::hypot(dx, dy);
  const EnvelopeRanges er = envelope_ranges(e);
  const bool pad_inside = in_start_area(scene.room, pad.head<2>());
  if (pad_inside && farthest >= er.distance_max_m) return {};
  return fmt::format(
      "the {} envelope starts up to {:.1f} m from the pad, but this scene's room "
      "({:.1f} x {:.1f} m) has no start farther than {:.2f} m from it at {:.1f} m from the walls "
      "(the far envelope flies in the hall scene)",
      to_string(e), er.distance_max_m, hi.x() - lo.x(), hi.y() - lo.y(),
      pad_inside ? farthest : 0.0, m);
}

SimLandingConfig eval_run_config(const SimLandingConfig& base, Envelope envelope, std::uint64_t seed,
                                 bool start_on_ground, EvalRun* d) {
  SimLandingConfig c = base;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 17);
  auto uni = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const Eigen::Vector3d pad = c.scene->pad->T_world_pad.translation();
  const EnvelopeRanges er = envelope_ranges(envelope);
  const double distance = uni(er.distance_min_m, er.distance_max_m);
  const double bearing_deg = uni(-er.bearing_max_deg, er.bearing_max_deg);
  const double altitude = uni(er.altitude_min_m, er.altitude_max_m);
  double approach_dir = uni(-kPi, kPi);
  // Keep the start inside the room with a margin: a new direction while it is not; after 50, the
  // direction of the inner rectangle's corner farthest from the pad (inside whenever the corner
  // is at least `distance` away, which envelope_fits_scene checks for the envelope's farthest).
  const Eigen::Vector3d lo = c.scene->room.min_m, hi = c.scene->room.max_m;
  const double m = kStartWallMarginM;
  auto inside = [&](const Eigen::Vector2d& q) { return in_start_area(c.scene->room, q); };
  auto start_at = [&](double dir) {
    return Eigen::Vector2d(pad.head<2>() -
                           distance * Eigen::Vector2d(std::cos(dir), std::sin(dir)));
  };
  Eigen::Vector2d start = start_at(approach_dir);
  for (int tries = 1; tries < 50 && !inside(start); ++tries) {
    approach_dir = uni(-kPi, kPi);
    start = start_at(approach_dir);
  }
  if (!inside(start)) {
    const Eigen::Vector2d corner(pad.x() < 0.5 * (lo.x() + hi.x()) ? hi.x() - m : lo.x() + m,
                                 pad.y() < 0.5 * (lo.y() + hi.y()) ? hi.y() - m : lo.y() + m);
    const Eigen::Vector2d away = corner - pad.head<2>();
    approach_dir = std::atan2(-away.y(), -away.x());  // the start lies opposite the approach
    start = start_at(approach_dir);
  }
  c.sim.seed = seed;
  c.sim.start = TrueDroneState{};
  c.sim.start.p_world_m = {start.x(), start.y(), start_on_ground ? 0.0 : altitude};
  // Heading: toward the pad, off by the bearing (positive: the pad is to the left of the nose).
  c.sim.start.attitude_rad.yaw = wrap_angle(approach_dir - deg2rad(bearing_deg));
  c.sim.start.flight_state = start_on_ground ? FlightState::kLanded : FlightState::kHovering;
  c.sim.start.on_ground = start_on_ground;
  c.runner.mission.settle_altitude_m = altitude;
  // Sensor noise and delays of this run.
  auto& s = c.sim.sensors;
  s.video_delay_ms = uni(60.0, 130.0);
  s.navdata_delay_ms = uni(20.0, 60.0);
  s.command_delay_ms = uni(15.0, 45.0);
  s.velocity_noise_mps *= uni(0.7, 1.5);
  s.velocity_noise_plain_mps *= uni(0.7, 1.5);
  s.attitude_noise_deg *= uni(0.7, 1.5);
  s.image_noise_std = uni(1.0, 5.0);
  s.exposure_drift = uni(0.0, 0.08);
  c.sim.wind.gust_std_mps = uni(0.0, 0.08);
  if (d) {
    d->seed = seed;
    d->start_distance_m = distance;
    d->start_bearing_deg = bearing_deg;
    d->start_altitude_m = altitude;
  }
  return c;
}

EvalLandSummary eval_land(const SimLandingConfig& base, const EvalLandParams& p,
                          const std::function<void(int, int, const EvalRun&)>& progress) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  EvalLandSummary sum;
  sum.runs = p.runs;
  sum.per_run.resize(p.runs);
  // Jobs: every seed with the configuration as given, then (baseline) with the SLAM off. A run is
  // reported once both of its flights are done.
  const bool baseline = p.navdata_baseline && base.runner.use_slam;
  const int flights_per_run = baseline ? 2 : 1;
  std::atomic<int> next{0};
  std::mutex mu;
  int done = 0;
  std::vector<int> flights_done(p.runs, 0);
  auto worker = [&] {
    while (true) {
      const int job = next.fetch_add(1);
      if (job >= p.runs * flights_per_run) return;
      const int i = job / flights_per_run;
      const bool navdata_only = job % flights_per_run == 1;
      EvalRun desc;
      const auto tr = Clock::now();
      SimLandingConfig c = eval_run_config(base, p.envelope, p.seed + i, p.start_on_ground, &desc);
      if (navdata_only) c.runner.use_slam = false;
      SimLandingResult r = fly_sim_landing(c);
      const double wall = std::chrono::duration<double>(Clock::now() - tr).count();
      std::lock_guard<std::mutex> lock(mu);
      EvalRun& run = sum.per_run[i];
      if (navdata_only) {
        run.navdata_only = std::move(r);
      } else {
        const auto kept = std::move(run.navdata_only);
        run = desc;
        run.result = std::move(r);
        run.navdata_only = kept;
      }
      run.wall_s += wall;
      if (++flights_done[i] == flights_per_run) {
        ++done;
        if (progress) progress(done, p.runs, run);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, p.threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  std::vector<double> errors, approach, approach_navdata_only, perception_medians;
  std::vector<double> approach_estimate, approach_estimate_navdata_only;
  std::vector<double> last_sighting, last_sighting_navdata_only, blind, blind_navdata_only;
  auto add_sighting = [](const SimLandingResult& r, std::vector<double>& err, std::vector<double>& dist) {
    if (r.last_sighting_estimate_error_m >= 0 && r.blind_distance_m >= 0) {
      err.push_back(r.last_sighting_estimate_error_m);
      dist.push_back(r.blind_distance_m);
    }
  };
  double time_sum = 0;
  int success = 0, success_navdata_only = 0;
  long slam_frames = 0, slam_fused = 0, slam_lost = 0;
  std::vector<double> slam_scale, slam_own_scale;
  for (const auto& r : sum.per_run) {
    const auto& res = r.result;
    if (r.navdata_only) {
      if (r.navdata_only->on_pad) ++success_navdata_only;
      if (r.navdata_only->approach_error_m >= 0) approach_navdata_only.push_back(r.navdata_only->approach_error_m);
      if (r.navdata_only->approach_estimate_error_m >= 0)
        approach_estimate_navdata_only.push_back(r.navdata_only->approach_estimate_error_m);
      add_sighting(*r.navdata_only, last_sighting_navdata_only, blind_navdata_only);
    }
    add_sighting(r.result, last_sighting, blind);
    if (std::isfinite(res.approach_slam_scale_error)) {
      slam_scale.push_back(std::abs(res.approach_slam_scale_error));
      slam_own_scale.push_back(std::abs(res.approach_slam_own_scale_error));
    }
    slam_frames += res.outcome.slam_frames;
    slam_fused += res.outcome.slam_fused;
    slam_lost += res.outcome.slam_lost;
    sum.slam_max_ms = std::max(sum.slam_max_ms, res.outcome.slam_max_ms);
    if (res.on_pad) {
      ++success;
      errors.push_back(res.landing_error_m);
      time_sum += res.duration_s;
    }
    if (res.approach_error_m >= 0) approach.push_back(res.approach_error_m);
    if (res.approach_estimate_error_m >= 0) approach_estimate.push_back(res.approach_estimate_error_m);
    if (res.aborted) ++sum.aborted;
    if (res.touched_down_off_pad && !res.aborted) ++sum.off_pad_unreported;
    sum.max_cycle_ms = std::max(sum.max_cycle_ms, res.outcome.max_cycle_ms);
    if (res.outcome.max_cycle_cpu_ms > sum.max_cycle_cpu_ms) {
      sum.max_cycle_cpu_ms = res.outcome.max_cycle_cpu_ms;
      sum.slowest_cycle = res.outcome.slowest_cycle;
      sum.slowest_cycle_seed = r.seed;
    }
    sum.cycles_over_deadline += res.outcome.cycles_over_deadline;
    perception_medians.push_back(res.outcome.perception_ms_median);
    sum.perception_ms_max = std::max(sum.perception_ms_max, res.outcome.perception_ms_max);
    sum.perception_frames_dropped += res.outcome.perception_frames_dropped;
  }
  sum.perception_ms_median = median(perception_medians);
  sum.success_rate = p.runs > 0 ? static_cast<double>(success) / p.runs : 0.0;
  if (!errors.empty()) {
    sum.landing_error_mean_m = mean(errors);
    sum.landing_error_std_m = sample_std(errors);
    sum.landing_error_p95_m = nearest_rank_quantile(errors, 0.95);
    sum.landing_error_max_m = *std::max_element(errors.begin(), errors.end());
    sum.time_to_land_mean_s = time_sum / static_cast<double>(errors.size());
  }
  sum.approach_error_mean_m = mean(approach);
  sum.approach_estimate_error_mean_m = mean(approach_estimate);
  sum.last_sighting_error_mean_m = mean(last_sighting);
  sum.blind_distance_mean_m = mean(blind);
  sum.slam_scale_flights = static_cast<int>(slam_scale.size());
  if (!slam_scale.empty()) {
    sum.slam_scale_error_mean_abs = mean(slam_scale);
    sum.slam_own_scale_error_mean_abs = mean(slam_own_scale);
  }
  if (baseline) {
    sum.approach_error_navdata_only_mean_m = mean(approach_navdata_only);
    sum.approach_estimate_error_navdata_only_mean_m = mean(approach_estimate_navdata_only);
    sum.last_sighting_error_navdata_only_mean_m = mean(last_sighting_navdata_only);
    sum.blind_distance_navdata_only_mean_m = mean(blind_navdata_only);
    sum.success_rate_navdata_only = p.runs > 0 ? static_cast<double>(success_navdata_only) / p.runs : 0.0;
  }
  if (slam_frames > 0) {
    sum.slam_fused_share = static_cast<double>(slam_fused) / static_cast<double>(slam_frames);
    sum.slam_lost_share = static_cast<double>(slam_lost) / static_cast<double>(slam_frames);
  }
  sum.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return sum;
}

}  // namespace alight
