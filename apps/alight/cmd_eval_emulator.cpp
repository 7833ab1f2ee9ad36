// `alight eval emulator`: the same seeds flown in the in-process simulator and through the real
// AR.Drone 2.0 protocol against the emulator on loopback (include/alight/ardrone_sim/eval_emulator.h).
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "alight/ardrone_sim/eval_emulator.h"
#include "cli_util.h"
#include "command.h"

namespace alight::cli {
namespace {

struct EvalEmulatorArgs {
  int runs = 5;
  std::uint64_t seed = 1;
  std::string envelope = "paper", scene;  // scene: the envelope's default when empty
  double loss = 0.0, latency_ms = 0.0;
  int port_base = 20000;
  bool json = false, verbose = false, concurrent = false;
};

std::string cm_or_dash(double m) { return m >= 0 ? fmt::format("{:5.1f} cm", 100.0 * m) : "    -   "; }

std::string in_process_cell(const SimLandingResult& r) {
  const char* what = r.on_pad ? "on pad" : r.aborted ? "ABORT" : r.landed ? "OFF PAD" : "not landed";
  return fmt::format("{:<10} {} {:5.1f} s", what, cm_or_dash(r.landing_error_m), r.duration_s);
}

std::string emulator_cell(const ardrone::EvalEmulatorRun& run) {
  if (!run.emulator_error.empty()) return "NOT RUN";
  const auto& r = run.emulator;
  const char* what = r.on_pad ? "on pad" : r.aborted ? "ABORT" : r.landed ? "OFF PAD" : "not landed";
  return fmt::format("{:<10} {} {:5.1f} s", what, cm_or_dash(r.landing_error_m), r.duration_s);
}

nlohmann::json path_json(const ardrone::LandingPathSummary& s, const nlohmann::json& aborts) {
  return {{"success_rate", round_to(s.success_rate, 4)},
          {"landing_error_mean_m", round_to(s.landing_error_mean_m, 4)},
          {"landing_error_std_m", round_to(s.landing_error_std_m, 4)},
          {"landing_error_p95_m", round_to(s.landing_error_p95_m, 4)},
          {"aborts", aborts},
          {"off_pad_unreported", s.off_pad_unreported}};
}

int run_eval_emulator(const EvalEmulatorArgs& a) {
  auto env = parse_envelope(a.envelope);
  if (!env) return fail("--envelope: " + env.error());
  ardrone::EvalEmulatorParams p;
  p.runs = a.runs;
  p.seed = a.seed;
  p.envelope = *env;
  p.link.port_base = a.port_base;
  p.link.navdata_loss = a.loss;
  p.link.latency_ms = a.latency_ms;
  p.concurrent_in_process = a.concurrent;
  if (auto e = p.validate(); !e.empty()) return fail(e);
  auto world = load_sim_world(a.scene.empty() ? default_scene(*env) : a.scene, true);
  if (!world) return fail(world.error());
  if (auto e = envelope_fits_scene(*env, *world->scene); !e.empty())
    return fail(world->scene_path + ": " + e);
  const SimLandingConfig base = paper_setup(world->scene, world->front, world->bottom, a.seed);

  // The progress line (stderr): the emulator flight under way and how far the in-process ones are.
  int in_process_done = 0, emulator_done = 0, emulator_on_pad = 0, emulator_index = 0;
  std::string emulator_state = "connecting";
  double state_t_s = 0;
  const auto redraw = [&] {
    std::fprintf(stderr, "\r\033[K[emulator %d/%d, seed %llu] %-16s %5.1f s | emulator on pad %d/%d | in process %d/%d",
                 emulator_index + 1, a.runs, static_cast<unsigned long long>(a.seed + static_cast<std::uint64_t>(emulator_index)),
                 emulator_state.c_str(), state_t_s, emulator_on_pad, emulator_done, in_process_done, a.runs);
    std::fflush(stderr);
  };
  ardrone::EvalEmulatorProgress progress;
  progress.in_process_done = [&](int i, const EvalRun& run) {
    ++in_process_done;
    if (a.verbose)
      std::fprintf(stderr, "\r\033[K  in process seed %llu: %s\n", static_cast<unsigned long long>(run.seed),
                   in_process_cell(run.result).c_str());
    (void)i;
    redraw();
  };
  progress.emulator_transition = [&](int i, const MissionTransition& tr) {
    emulator_index = i;
    state_t_s = ns_to_s(tr.t_ns);  // the driver's clock: seconds since it connected
    emulator_state = to_string(tr.to);
    if (a.verbose)
      std::fprintf(stderr, "\r\033[K  emulator seed %llu [%6.2f s] %16s -> %-16s %s\n",
                   static_cast<unsigned long long>(a.seed + static_cast<std::uint64_t>(i)), state_t_s,
                   to_string(tr.from), to_string(tr.to), tr.reason.c_str());
    redraw();
  };
  progress.emulator_done = [&](int i, const ardrone::EvalEmulatorRun& run) {
    ++emulator_done;
    if (run.emulator.on_pad) ++emulator_on_pad;
    if (a.verbose) {
      const auto& r = run.emulator;
      if (!run.emulator_error.empty())
        std::fprintf(stderr, "\r\033[K  emulator seed %llu: not run: %s\n",
                     static_cast<unsigned long long>(a.seed + static_cast<std::uint64_t>(i)), run.emulator_error.c_str());
      else
        std::fprintf(stderr,
                     "\r\033[K  emulator seed %llu: %s%s%s; navdata %llu sent, %llu dropped, %llu accepted, "
                     "delay %.0f ms; video %llu frames sent, %llu delivered, delay %.0f ms; fell behind real time by up to %.0f ms\n",
                     static_cast<unsigned long long>(a.seed + static_cast<std::uint64_t>(i)), emulator_cell(run).c_str(),
                     r.aborted ? ": " : "", r.abort_reason.c_str(), static_cast<unsigned long long>(r.navdata_sent),
                     static_cast<unsigned long long>(r.navdata_dropped), static_cast<unsigned long long>(r.navdata_accepted),
                     r.navdata_delay_ms, static_cast<unsigned long long>(r.frames_sent),
                     static_cast<unsigned long long>(r.frames_delivered), r.video_delay_ms, r.max_lag_ms);
    }
    emulator_index = std::min(i + 1, a.runs - 1);
    emulator_state = i + 1 < a.runs ? "connecting" : "done";
    state_t_s = 0;
    redraw();
  };
  redraw();
  const ardrone::EvalEmulatorSummary s = ardrone::eval_emulator(base, p, progress);
  std::fprintf(stderr, "\n");

  nlohmann::json in_aborts = nlohmann::json::array(), emu_aborts = nlohmann::json::array();
  for (const auto& run : s.per_run) {
    if (run.in_process.result.aborted)
      in_aborts.push_back({{"seed", run.in_process.seed}, {"reason", run.in_process.result.abort_reason}});
    if (run.emulator_error.empty() && run.emulator.aborted)
      emu_aborts.push_back({{"seed", run.in_process.seed}, {"reason", run.emulator.abort_reason}});
  }
  if (a.json) {
    nlohmann::json per_seed = nlohmann::json::array();
    const auto err_or_null = [](double m) { return m >= 0 ? nlohmann::json(round_to(m, 4)) : nlohmann::json(nullptr); };
    for (const auto& run : s.per_run) {
      nlohmann::json j = {{"seed", run.in_process.seed},
                          {"in_process_error_m", err_or_null(run.in_process.result.landing_error_m)},
                          {"emulator_error_m", err_or_null(run.emulator_error.empty() ? run.emulator.landing_error_m : -1)},
                          {"in_process_on_pad", run.in_process.result.on_pad},
                          {"emulator_on_pad", run.emulator.on_pad},
                          {"emulator_navdata_dropped", run.emulator.navdata_dropped},
                          {"emulator_max_lag_ms", round_to(run.emulator.max_lag_ms, 1)}};
      if (!run.emulator_error.empty()) j["emulator_error"] = run.emulator_error;
      per_seed.push_back(j);
    }
    nlohmann::json emu = path_json(s.emulator, emu_aborts);
    emu["failed_to_run"] = s.emulator.failed_to_run;
    emu["behind_real_time"] = s.emulator_behind_real_time;
    nlohmann::json j = {{"runs", s.runs},
                        {"envelope", to_string(*env)},
                        {"loss", a.loss},
                        {"latency_ms", a.latency_ms},
                        {"in_process", path_json(s.in_process, in_aborts)},
                        {"emulator", emu},
                        {"error_difference_mean_m", round_to(s.error_difference_mean_m, 4)},
                        {"both_on_pad", s.both_on_pad},
                        {"per_seed", per_seed},
                        {"wall_s", round_to(s.wall_s, 1)}};
    fmt::print("{}\n", j.dump());
    return 0;
  }

  fmt::print("alight eval emulator: {} seeds ({}..{}), envelope {}, start on the ground; emulator: navdata loss {:.0f} %, "
             "extra latency {:.0f} ms; {:.0f} s\n",
             s.runs, a.seed, a.seed + static_cast<std::uint64_t>(s.runs) - 1, to_string(*env), 100.0 * a.loss, a.latency_ms,
             s.wall_s);
  fmt::print("  seed  start (distance, bearing, altitude)  {:<30} {:<30} {:<10} {}\n", "in process",
             "emulator (AR.Drone protocol)", "difference", "emulator behind real time");
  for (const auto& run : s.per_run) {
    const auto& d = run.in_process;
    const bool both = d.result.on_pad && run.emulator.on_pad;
    const std::string diff =
        both ? fmt::format("{:+5.1f} cm", 100.0 * (run.emulator.landing_error_m - d.result.landing_error_m)) : "-";
    const std::string lag =
        run.emulator_error.empty()
            ? fmt::format("up to {:.0f} ms{}", run.emulator.max_lag_ms,
                          run.emulator.max_lag_ms > p.real_time_lag_limit_ms ? " (NOT REAL TIME)" : "")
            : "-";
    fmt::print("  {:4}  {:4.2f} m {:+5.1f} deg {:4.2f} m           {:<30} {:<30} {:<10} {}\n", d.seed,
               d.start_distance_m, d.start_bearing_deg, d.start_altitude_m, in_process_cell(d.result),
               emulator_cell(run), diff, lag);
  }
  const auto line = [](const char* what, const std::string& x, const std::string& y) {
    fmt::print("  {:<24} {:<28} {}\n", what, x, y);
  };
  const auto rate = [](const ardrone::LandingPathSummary& x) { return fmt::format("{:.1f} %", 100.0 * x.success_rate); };
  const auto errors = [](const ardrone::LandingPathSummary& x) {
    return fmt::format("{:.1f} +- {:.1f} cm (p95 {:.1f})", 100 * x.landing_error_mean_m, 100 * x.landing_error_std_m,
                       100 * x.landing_error_p95_m);
  };
  fmt::print("\n");
  line("", "in process", "emulator");
  line("landed on the pad", rate(s.in_process), rate(s.emulator));
  line("landing error", errors(s.in_process), errors(s.emulator));
  line("aborts", std::to_string(s.in_process.aborted), std::to_string(s.emulator.aborted));
  line("off the pad, unreported", std::to_string(s.in_process.off_pad_unreported),
       std::to_string(s.emulator.off_pad_unreported));
  if (s.emulator.failed_to_run > 0) line("emulator not run", "", std::to_string(s.emulator.failed_to_run));
  line("behind real time", "-",
       fmt::format("{} (simulation more than {:.0f} ms behind the clock)", s.emulator_behind_real_time,
                   p.real_time_lag_limit_ms));
  if (s.emulator_behind_real_time > 0)
    fmt::print("  note: {} emulator flight(s) fell behind real time (the machine was overloaded: rendering, x264 and the "
               "mission share its cores); rerun on a quieter machine\n",
               s.emulator_behind_real_time);
  if (s.both_on_pad > 0)
    fmt::print("  mean difference (emulator - in process): {:+.1f} cm over the {} seeds both landed on the pad\n",
               100.0 * s.error_difference_mean_m, s.both_on_pad);
  for (const auto& run : s.per_run) {
    if (run.in_process.result.aborted)
      fmt::print("  abort, in process, seed {}: {}\n", run.in_process.seed, run.in_process.result.abort_reason);
    if (run.emulator_error.empty() && run.emulator.aborted)
      fmt::print("  abort, emulator, seed {}: {}\n", run.in_process.seed, run.emulator.abort_reason);
    if (!run.emulator_error.empty())
      fmt::print("  emulator not run, seed {}: {}\n", run.in_process.seed, run.emulator_error);
  }
  return 0;
}

const CommandRegistrar kRegistrar{"31-eval-emulator", [](CLI::App& app, std::function<int()>* run) {
  CLI::App* eval = group_command(app, "eval", "Evaluations that print figures (detection, landing)");
  auto a = std::make_shared<EvalEmulatorArgs>();
  auto* cmd = eval->add_subcommand(
      "emulator", "The same seeds landed in process and through the AR.Drone protocol against the emulator (real time)");
  cmd->add_option("--runs", a->runs, "number of seeds (each emulator flight takes 20-40 s)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "first seed (run i uses seed + i, as eval land)")->capture_default_str();
  cmd->add_option("--loss", a->loss, "emulator: probability of dropping each navdata packet")->capture_default_str();
  cmd->add_option("--latency", a->latency_ms, "emulator: extra delay of everything it sends (ms)")->capture_default_str();
  cmd->add_option("--envelope", a->envelope, "paper, wide (0.8-3 m) or far (3-5 m, in the hall scene)")->capture_default_str();
  cmd->add_option("--scene", a->scene, "scene YAML or shipped scene name (default: room; hall for --envelope far)");
  cmd->add_option("--port-base", a->port_base, "loopback ports of run i: base + 10 i (+4 navdata, +5 video, +6 AT)")
      ->capture_default_str();
  cmd->add_flag("--concurrent", a->concurrent,
                "fly the in-process flights beside the emulator flights (faster; on 2 cores the emulator may fall "
                "behind real time)");
  cmd->add_flag("--json", a->json, "print the figures as one JSON object");
  cmd->add_flag("--runs-verbose", a->verbose, "print every flight's result, the emulator flights' transitions and link");
  cmd->callback([run, a] { *run = [a] { return run_eval_emulator(*a); }; });
}};

}  // namespace
}  // namespace alight::cli
