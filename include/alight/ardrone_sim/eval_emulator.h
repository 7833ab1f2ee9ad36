#pragma once
// The landing through the real AR.Drone 2.0 protocol against the in-process simulator, from the
// same seeds (`alight eval emulator`, issue 5: "against the emulator it must land as well as the
// in-process simulator does"; "with 20% navdata loss and 100 ms extra latency, the landing still
// succeeds or aborts safely").
//
// For each seed, one randomised configuration (eval_run_config: start, sensor noise, wind, scene)
// is flown twice:
//   (a) in process: fly_sim_landing, the simulator in lockstep (as `alight eval land --ground`);
//   (b) through the protocol: the same SimParams in an ArdroneEmulator on loopback, flown by the
//       driver (ArdroneDrone) and the same MissionRunner in real time, the way `alight land
//       --drone ardrone://127.0.0.1` flies it. The truth comes from the emulator's simulator at
//       touchdown (on_flight_state), judged as fly_sim_landing judges it.
// Both paths start on the ground: a drone behind the protocol cannot start in the air (the
// driver's first AT*REF, without the take-off bit, lands it), so the mission takes off in both.
// Differences that remain by construction: in (b) the emulator zeroes the simulator's own link
// delays (the link is real: loopback, encoding, decoding, plus --latency) and the navdata loss
// and the machine's scheduling are real-time effects.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "alight/scenario/eval_land.h"
#include "alight/scenario/sim_landing.h"

namespace alight::ardrone {

/// The emulator and link of one flight through the protocol.
struct EmulatorFlightParams {
  std::string bind_address = "127.0.0.1";
  int port_base = 20000;       ///< first port base tried (navdata +4, video +5, AT +6)
  int port_attempts = 20;      ///< a taken port base: try the next (+10) this many times
  double navdata_loss = 0.0;   ///< probability of dropping each navdata packet, [0, 1)
  double latency_ms = 0.0;     ///< extra delay of everything the emulator sends, ms
  std::uint64_t loss_seed = 1;
  /// Give up on a link that stays lost this long (the mission's abort waits for a "landed" a
  /// silent drone never sends), s.
  double give_up_after_loss_s = 5.0;
  /// After the mission ends, wait this long for the emulator's touchdown (latency, loss), s.
  double touchdown_wait_s = 3.0;
  std::string validate() const;
};

/// One flight through the protocol, judged against the emulator's truth.
struct EmulatorLandingResult {
  RunOutcome outcome;
  bool landed = false;   ///< the mission said landed and the simulated drone is on the ground
  bool on_pad = false;   ///< ... on the pad box, bottom camera within r of the pad's centre
  bool aborted = false;
  std::string abort_reason;
  bool touched_down = false;           ///< the simulated drone touched down after flying
  bool touched_down_off_pad = false;   ///< on the ground (after flying) but not on the pad
  bool emergency = false;              ///< the simulated motors were cut
  double landing_error_m = -1;  ///< bottom camera to pad centre, horizontal, when landed
  double touchdown_error_m = -1;  ///< the same at the last touchdown, whatever the mission said
  double duration_s = 0;
  int port_base = 0;  ///< the one actually used
  // The link, for the report.
  std::uint64_t navdata_sent = 0, navdata_dropped = 0, navdata_accepted = 0;
  std::uint64_t frames_sent = 0, frames_delivered = 0;
  double navdata_delay_ms = 0, video_delay_ms = 0;
  double max_lag_ms = 0;  ///< how far the emulator fell behind real time
};

struct EmulatorLandingObserver {
  std::function<void(const MissionTransition&)> on_transition;
};

/// Flies `config` through an emulator on loopback, in real time (~20-40 s). Errors: the emulator
/// could not bind any port base tried, or the driver did not connect.
Result<EmulatorLandingResult> fly_emulator_landing(const SimLandingConfig& config,
                                                   const EmulatorFlightParams& params,
                                                   const EmulatorLandingObserver& observer = {});

struct EvalEmulatorParams {
  int runs = 5;
  std::uint64_t seed = 1;  ///< run i uses seed + i
  Envelope envelope = Envelope::kPaper;
  EmulatorFlightParams link;  ///< run i uses port base link.port_base + 10 * i (then further)
  /// Fly the in-process flights on a second thread while the emulator flies (faster), or all of
  /// them before the first emulator flight (the default: on 2 cores the in-process flights made
  /// the emulator fall behind real time by up to 2 s).
  bool concurrent_in_process = false;
  /// An emulator flight whose simulation fell behind real time by more than this is counted as
  /// "behind real time": the machine could not render, encode and fly at once (its result says
  /// more about the machine's load than about the protocol), ms.
  double real_time_lag_limit_ms = 100.0;
  std::string validate() const;
};

struct EvalEmulatorRun {
  EvalRun in_process;  ///< seed, start, and fly_sim_landing's result
  EmulatorLandingResult emulator;
  std::string emulator_error;  ///< the emulator flight could not be set up (counted as failed)
};

/// The figures of one path, as `alight eval land` gives them.
struct LandingPathSummary {
  double success_rate = 0;  ///< landed on the pad
  double landing_error_mean_m = 0, landing_error_std_m = 0, landing_error_p95_m = 0;
  int aborted = 0;
  int off_pad_unreported = 0;  ///< on the ground off the pad without having said so
  int failed_to_run = 0;       ///< (emulator) not set up: ports taken, no connection
};

struct EvalEmulatorSummary {
  int runs = 0;
  LandingPathSummary in_process, emulator;
  /// Mean of (emulator - in-process) landing error over the seeds where both landed on the pad.
  double error_difference_mean_m = 0;
  int both_on_pad = 0;
  int emulator_behind_real_time = 0;  ///< emulator flights with max_lag_ms over the limit
  double wall_s = 0;
  std::vector<EvalEmulatorRun> per_run;  ///< in seed order
};

/// Progress: "in_process" or "emulator" finished run `index` (any thread, serialised), or an
/// emulator flight changed state (transition set).
struct EvalEmulatorProgress {
  std::function<void(int index, const EvalRun& run)> in_process_done;
  std::function<void(int index, const EvalEmulatorRun& run)> emulator_done;
  std::function<void(int index, const MissionTransition& tr)> emulator_transition;
};

/// `base` as from paper_setup; every run is eval_run_config(base, envelope, seed + i, ground).
EvalEmulatorSummary eval_emulator(const SimLandingConfig& base, const EvalEmulatorParams& params,
                                  const EvalEmulatorProgress& progress = {});

}  // namespace alight::ardrone
