// `alight eval land`: Monte Carlo over randomised starts, sensor noise and delays.
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "alight/scenario/eval_land.h"
#include "cli_util.h"
#include "command.h"
#include "sim_video_options.h"

namespace alight::cli {
namespace {

struct EvalLandArgs {
  int runs = 100;
  std::uint64_t seed = 1;
  std::string envelope = "paper", scene;  // scene: the envelope's default when empty
  int threads = 2;
  double camera_misalignment_deg = 0.0;  ///< SensorParams::camera_misalignment_std_deg
  SimVideoArgs video;
  bool json = false, ground = false, verbose = false, no_slam = false, no_baseline = false;
};

// The slowest control cycle's CPU time by step, ms (see CycleCpuProfile).
nlohmann::json slowest_cycle_json(const CycleCpuProfile& c, std::uint64_t seed) {
  return {{"seed", seed},           {"t_s", round_to(ns_to_s(c.t_ns), 3)},
          {"state", to_string(c.state)}, {"navdata", c.navdata},
          {"frames", c.frames},     {"results", c.results},
          {"navdata_ms", round_to(c.navdata_ms, 3)}, {"collect_ms", round_to(c.collect_ms, 3)},
          {"submit_ms", round_to(c.submit_ms, 3)},   {"results_ms", round_to(c.results_ms, 3)},
          {"mission_ms", round_to(c.mission_ms, 3)}, {"fuse_pad_ms", round_to(c.fuse_pad_ms, 3)},
          {"command_ms", round_to(c.command_ms, 3)}, {"wall_ms", round_to(c.wall_ms, 3)}};
}

int run_eval_land(const EvalLandArgs& a) {
  auto env = parse_envelope(a.envelope);
  if (!env) return fail("--envelope: " + env.error());
  if (a.runs < 1) return fail("--runs must be at least 1");
  auto world = load_sim_world(a.scene.empty() ? default_scene(*env) : a.scene, true);
  if (!world) return fail(world.error());
  if (auto e = envelope_fits_scene(*env, *world->scene); !e.empty())
    return fail(world->scene_path + ": " + e);
  SimLandingConfig base = paper_setup(world->scene, world->front, world->bottom, a.seed);
  base.runner.use_slam = !a.no_slam;
  base.sim.sensors.camera_misalignment_std_deg = a.camera_misalignment_deg;
  a.video.apply(base.sim.sensors);
  if (auto e = base.sim.sensors.validate(); !e.empty()) return fail("simulator sensors: " + e);
  EvalLandParams p;
  p.runs = a.runs;
  p.seed = a.seed;
  p.envelope = *env;
  p.threads = a.threads;
  p.start_on_ground = a.ground;
  p.navdata_baseline = !a.no_baseline;
  int ok = 0, bad = 0;
  const auto progress = [&](int done, int total, const EvalRun& run) {
    (run.result.on_pad ? ok : bad)++;
    const int width = 30;
    const int filled = done * width / total;
    std::fprintf(stderr, "\r[%s%s] %d/%d  on pad %d  other %d", std::string(filled, '#').c_str(),
                 std::string(width - filled, '-').c_str(), done, total, ok, bad);
    if (a.verbose) {
      std::fprintf(stderr, "\n  seed %llu: %s error %.3f m approach %.3f m (navigation %.3f m; %.3f m when the pad "
                   "left the view, %.2f m blind) %.1f s %s\n",
                   static_cast<unsigned long long>(run.seed), run.result.on_pad ? "on pad" : "NOT on pad",
                   run.result.final_error_m, run.result.approach_error_m, run.result.approach_estimate_error_m,
                   run.result.last_sighting_estimate_error_m, run.result.blind_distance_m, run.result.duration_s,
                   run.result.abort_reason.c_str());
      if (!a.no_slam)
        std::fprintf(stderr,
                     "    SLAM: %d maps, %d landpad observations, %d landpad pairs; scale at the end of the approach "
                     "%+.1f %% off the truth as fused (its own estimate %+.1f %%)\n",
                     run.result.outcome.slam_stats.initialisations, run.result.outcome.slam_stats.landpad_observations,
                     run.result.outcome.slam_stats.landpad_pairs, 100 * run.result.approach_slam_scale_error,
                     100 * run.result.approach_slam_own_scale_error);
      if (run.navdata_only)
        std::fprintf(stderr, "    without SLAM: %s error %.3f m approach %.3f m (navigation %.3f m; %.3f m, %.2f m blind) %s\n",
                     run.navdata_only->on_pad ? "on pad" : "NOT on pad", run.navdata_only->final_error_m,
                     run.navdata_only->approach_error_m, run.navdata_only->approach_estimate_error_m,
                     run.navdata_only->last_sighting_estimate_error_m, run.navdata_only->blind_distance_m,
                     run.navdata_only->abort_reason.c_str());
    }
    if (done == total) std::fprintf(stderr, "\n");
  };
  const EvalLandSummary s = eval_land(base, p, progress);
  const auto optional_m = [](double v) { return v >= 0 ? nlohmann::json(round_to(v, 4)) : nlohmann::json(nullptr); };
  nlohmann::json aborts = nlohmann::json::array();
  for (const auto& r : s.per_run)
    if (r.result.aborted) aborts.push_back({{"seed", r.seed}, {"reason", r.result.abort_reason}});
  if (a.json) {
    nlohmann::json j = {
        {"runs", s.runs},
        {"envelope", to_string(*env)},
        {"camera_misalignment_std_deg", a.camera_misalignment_deg},
        {"video_h264_kbps", a.video.h264_kbps},
        {"drone_shadow", a.video.drone_shadow},
        {"success_rate", round_to(s.success_rate, 4)},
        {"landing_error_mean_m", round_to(s.landing_error_mean_m, 4)},
        {"landing_error_std_m", round_to(s.landing_error_std_m, 4)},
        {"landing_error_p95_m", round_to(s.landing_error_p95_m, 4)},
        {"approach_error_mean_m", round_to(s.approach_error_mean_m, 4)},
        {"approach_error_navdata_only_mean_m",
         s.approach_error_navdata_only_mean_m >= 0
             ? nlohmann::json(round_to(s.approach_error_navdata_only_mean_m, 4))
             : nlohmann::json(nullptr)},
        {"approach_estimate_error_mean_m", round_to(s.approach_estimate_error_mean_m, 4)},
        {"approach_estimate_error_navdata_only_mean_m",
         s.approach_estimate_error_navdata_only_mean_m >= 0
             ? nlohmann::json(round_to(s.approach_estimate_error_navdata_only_mean_m, 4))
             : nlohmann::json(nullptr)},
        {"last_sighting_error_mean_m", round_to(s.last_sighting_error_mean_m, 4)},
        {"last_sighting_error_navdata_only_mean_m",
         optional_m(s.last_sighting_error_navdata_only_mean_m)},
        {"blind_distance_mean_m", round_to(s.blind_distance_mean_m, 3)},
        {"blind_distance_navdata_only_mean_m", optional_m(s.blind_distance_navdata_only_mean_m)},
        {"success_rate_navdata_only", s.success_rate_navdata_only >= 0
                                          ? nlohmann::json(round_to(s.success_rate_navdata_only, 4))
                                          : nlohmann::json(nullptr)},
        {"slam", !a.no_slam},
        {"slam_fused_share", round_to(s.slam_fused_share, 4)},
        {"slam_lost_share", round_to(s.slam_lost_share, 4)},
        {"slam_max_ms", round_to(s.slam_max_ms, 2)},
        {"slam_scale_error_mean_abs", s.slam_scale_flights > 0
                                          ? nlohmann::json(round_to(s.slam_scale_error_mean_abs, 4))
                                          : nlohmann::json(nullptr)},
        {"slam_own_scale_error_mean_abs",
         s.slam_scale_flights > 0 ? nlohmann::json(round_to(s.slam_own_scale_error_mean_abs, 4))
                                  : nlohmann::json(nullptr)},
        {"time_to_land_mean_s", round_to(s.time_to_land_mean_s, 2)},
        {"aborts", aborts},
        {"off_pad_unreported", s.off_pad_unreported},
        {"max_cycle_ms", round_to(s.max_cycle_ms, 2)},
        {"max_cycle_cpu_ms", round_to(s.max_cycle_cpu_ms, 2)},
        {"cycles_over_deadline", s.cycles_over_deadline},
        {"slowest_cycle", slowest_cycle_json(s.slowest_cycle, s.slowest_cycle_seed)},
        {"perception_ms_median", round_to(s.perception_ms_median, 2)},
        {"perception_ms_max", round_to(s.perception_ms_max, 2)},
        {"perception_frames_dropped", s.perception_frames_dropped},
        {"wall_s", round_to(s.wall_s, 1)}};
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("alight eval land: {} runs, envelope {}, seeds {}..{}, {:.0f} s on {} threads\n", s.runs,
               to_string(*env), a.seed, a.seed + s.runs - 1, s.wall_s, a.threads);
    a.video.print(stdout);
    if (a.camera_misalignment_deg > 0)
      fmt::print("  cameras mounted off the nominal mount by {:.2f} deg (std per axis, per flight)\n",
                 a.camera_misalignment_deg);
    fmt::print("  landed on the pad      {:.1f} %\n", 100.0 * s.success_rate);
    fmt::print("  landing error          mean {:.1f} cm, std {:.1f} cm, p95 {:.1f} cm, max {:.1f} cm"
               "   (paper: 15.7 +- 10.6 cm)\n",
               100 * s.landing_error_mean_m, 100 * s.landing_error_std_m, 100 * s.landing_error_p95_m,
               100 * s.landing_error_max_m);
    fmt::print("  approach error         mean {:.1f} cm (end of the approach, before centring), of which "
               "navigation {:.1f} cm (estimate - truth)\n",
               100 * s.approach_error_mean_m, 100 * s.approach_estimate_error_mean_m);
    if (s.approach_error_navdata_only_mean_m >= 0)
      fmt::print("  without SLAM           approach error mean {:.1f} cm, navigation {:.1f} cm, landed on the pad "
                 "{:.1f} % (same seeds)\n",
                 100 * s.approach_error_navdata_only_mean_m, 100 * s.approach_estimate_error_navdata_only_mean_m,
                 100 * s.success_rate_navdata_only);
    fmt::print("  where it comes from    navigation error {:.1f} cm when the pad left the forward view, then "
               "{:.2f} m flown blind",
               100 * s.last_sighting_error_mean_m, s.blind_distance_mean_m);
    if (s.last_sighting_error_navdata_only_mean_m >= 0)
      fmt::print(" (without SLAM: {:.1f} cm, {:.2f} m)", 100 * s.last_sighting_error_navdata_only_mean_m,
                 s.blind_distance_navdata_only_mean_m);
    fmt::print("\n");
    if (!a.no_slam)
      fmt::print("  SLAM                   {:.1f} % of forward frames fused, {:.1f} % lost, slowest frame {:.1f} ms\n",
                 100 * s.slam_fused_share, 100 * s.slam_lost_share, s.slam_max_ms);
    if (s.slam_scale_flights > 0)
      fmt::print("  SLAM scale             {:.1f} % off the truth as fused at the end of the approach (mean |error|, "
                 "{} flights; the SLAM's own estimate {:.1f} %): blind, the navigation error grows by this much "
                 "of the distance\n",
                 100 * s.slam_scale_error_mean_abs, s.slam_scale_flights, 100 * s.slam_own_scale_error_mean_abs);
    fmt::print("  time to land           mean {:.1f} s\n", s.time_to_land_mean_s);
    fmt::print("  control loop           slowest cycle {:.1f} ms wall-clock ({:.1f} ms of CPU), {} cycles over 30 ms\n",
               s.max_cycle_ms, s.max_cycle_cpu_ms, s.cycles_over_deadline);
    {
      const CycleCpuProfile& c = s.slowest_cycle;
      fmt::print("    slowest CPU cycle    seed {}, t {:.2f} s, {}: navdata {:.1f}, collect {:.1f}, submit {:.1f}, "
                 "results {:.1f}, mission {:.1f}, pad fusion {:.1f}, command {:.1f} ms of CPU in {:.1f} ms\n",
                 s.slowest_cycle_seed, ns_to_s(c.t_ns), to_string(c.state), c.navdata_ms, c.collect_ms,
                 c.submit_ms, c.results_ms, c.mission_ms, c.fuse_pad_ms, c.command_ms, c.wall_ms);
    }
    fmt::print("  perception thread      {:.1f} ms per frame (median), slowest {:.1f} ms, {} frames dropped\n",
               s.perception_ms_median, s.perception_ms_max, s.perception_frames_dropped);
    fmt::print("  off the pad, unreported {}\n", s.off_pad_unreported);
    fmt::print("  aborts                 {}\n", s.aborted);
    for (const auto& r : s.per_run)
      if (r.result.aborted) fmt::print("    seed {}: {}\n", r.seed, r.result.abort_reason);
  }
  return 0;
}

const CommandRegistrar kRegistrar{"30-eval-land", [](CLI::App& app, std::function<int()>* run) {
  CLI::App* eval = group_command(app, "eval", "Evaluations that print figures (detection, landing)");
  auto a = std::make_shared<EvalLandArgs>();
  auto* cmd = eval->add_subcommand("land", "Monte Carlo landings in the simulator: success rate, landing error");
  cmd->add_option("--runs", a->runs, "number of flights")->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the first flight (flight i uses seed + i)")->capture_default_str();
  cmd->add_option("--envelope", a->envelope, "paper, wide (0.8-3 m) or far (3-5 m, in the hall scene)")->capture_default_str();
  cmd->add_option("--scene", a->scene, "scene YAML or shipped scene name (default: room; hall for --envelope far)");
  cmd->add_option("--threads", a->threads, "worker threads")->capture_default_str();
  add_sim_video_options(cmd, a->video, true);
  cmd->add_option("--camera-misalignment-deg", a->camera_misalignment_deg,
                  "each camera mounted off its nominal mount by this much (std per axis, drawn per flight; the "
                  "estimator assumes the nominal mount)")
      ->capture_default_str();
  cmd->add_flag("--ground", a->ground, "start on the ground and take off (slower)");
  cmd->add_flag("--no-slam", a->no_slam, "fly without the monocular SLAM (navdata and pad sightings only)");
  cmd->add_flag("--no-baseline", a->no_baseline, "do not fly every seed a second time without the SLAM");
  cmd->add_flag("--json", a->json, "print the figures as one JSON object");
  cmd->add_flag("--runs-verbose", a->verbose, "print every flight's result");
  cmd->callback([run, a] { *run = [a] { return run_eval_land(*a); }; });
}};

}  // namespace
}  // namespace alight::cli
