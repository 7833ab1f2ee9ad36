#pragma once
// Monte Carlo evaluation of the approach and landing in the simulator (`alight eval land`):
// randomised starts, sensor noise and delays, run on several threads; aggregate figures.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "alight/scenario/sim_landing.h"

namespace alight {

enum class Envelope {
  kPaper,  ///< the paper's set-up: ~1.2 m behind the pad, ~0.5 m altitude, facing it
  kWide,   ///< 0.8-3 m away, bearing up to 25 deg off the nose, altitude 0.4-1.2 m
  kFar,    ///< 3-5 m away, bearing up to 15 deg off the nose, altitude 0.4-1.2 m (needs a large
           ///< room: the shipped scene `hall`); the pad is too small to see from the start
};
/// The shipped scene an envelope is flown in by default (room, or hall for kFar).
const char* default_scene(Envelope e);
Result<Envelope> parse_envelope(const std::string& s);
const char* to_string(Envelope e);

struct EvalLandParams {
  int runs = 100;
  std::uint64_t seed = 1;  ///< run i uses seed + i
  Envelope envelope = Envelope::kPaper;
  int threads = 2;
  bool start_on_ground = false;  ///< take off first (slower) instead of starting in hover
  /// Fly every seed a second time with the SLAM off (navdata and pad sightings only), to report
  /// what the SLAM buys in the same run. Ignored when the base configuration has no SLAM.
  bool navdata_baseline = true;
};

/// One run's randomised set-up and result.
struct EvalRun {
  std::uint64_t seed = 0;
  double start_distance_m = 0, start_bearing_deg = 0, start_altitude_m = 0;
  SimLandingResult result;
  std::optional<SimLandingResult> navdata_only;  ///< the same flight with the SLAM off
  double wall_s = 0;
};

struct EvalLandSummary {
  int runs = 0;
  double success_rate = 0;  ///< landed on the pad
  double landing_error_mean_m = 0, landing_error_std_m = 0, landing_error_p95_m = 0,
         landing_error_max_m = 0;
  double approach_error_mean_m = 0;
  /// The same flights with the SLAM off (when EvalLandParams::navdata_baseline): -1 if not flown.
  double approach_error_navdata_only_mean_m = -1;
  /// The navigation part of it (SimLandingResult::approach_estimate_error_m), with and without SLAM.
  double approach_estimate_error_mean_m = 0, approach_estimate_error_navdata_only_mean_m = -1;
  /// Where that error comes from: the navigation error when the pad left the forward view, and the
  /// distance flown blind after it (SimLandingResult::last_sighting_estimate_error_m, blind_distance_m).
  double last_sighting_error_mean_m = 0, last_sighting_error_navdata_only_mean_m = -1;
  double blind_distance_mean_m = 0, blind_distance_navdata_only_mean_m = -1;
  /// The SLAM's scale error at the end of the approach (SimLandingResult::approach_slam_scale_error,
  /// ..._own_...): mean of the absolute relative errors over the flights that have one, and how
  /// many do (0: the means are NaN).
  double slam_scale_error_mean_abs = std::numeric_limits<double>::quiet_NaN();
  double slam_own_scale_error_mean_abs = std::numeric_limits<double>::quiet_NaN();
  int slam_scale_flights = 0;
  double success_rate_navdata_only = -1;
  double time_to_land_mean_s = 0;
  /// SLAM over all flights (with it on): share of forward frames fused, lost, slowest frame.
  double slam_fused_share = 0, slam_lost_share = 0, slam_max_ms = 0;
  int aborted = 0;
  int off_pad_unreported = 0;  ///< on the ground off the pad without having said so
  double max_cycle_ms = 0, max_cycle_cpu_ms = 0;
  int cycles_over_deadline = 0;
  CycleCpuProfile slowest_cycle;  ///< of the flight with max_cycle_cpu_ms
  std::uint64_t slowest_cycle_seed = 0;
  /// Perception thread: median over the flights of the median time per frame, slowest frame,
  /// frames dropped behind (a real-time link only; lockstep never drops).
  double perception_ms_median = 0, perception_ms_max = 0;
  int perception_frames_dropped = 0;
  double wall_s = 0;
  std::vector<EvalRun> per_run;  ///< in seed order
};

/// The start of an envelope's flights: distance from the pad (m), bearing of the pad off the nose
/// (+- deg), altitude (m). eval_run_config draws each uniformly.
struct EnvelopeRanges {
  double distance_min_m, distance_max_m, bearing_max_deg, altitude_min_m, altitude_max_m;
};
EnvelopeRanges envelope_ranges(Envelope e);

/// A start stays this far from the room's walls (m).
inline constexpr double kStartWallMarginM = 0.6;

/// Empty if the envelope's farthest start fits in the scene's room (kStartWallMarginM from the
/// walls, in some direction from the pad), else a one-line reason (e.g. `far` in a 6 m room).
std::string envelope_fits_scene(Envelope e, const render::Scene& scene);

/// The randomised configuration of run `seed` in an envelope.
SimLandingConfig eval_run_config(const SimLandingConfig& base, Envelope envelope, std::uint64_t seed,
                                 bool start_on_ground, EvalRun* description);

/// Runs the evaluation; `progress(done, total, last)` is called after every run (any thread,
/// serialised).
EvalLandSummary eval_land(const SimLandingConfig& base, const EvalLandParams& params,
                          const std::function<void(int, int, const EvalRun&)>& progress = {});

}  // namespace alight
