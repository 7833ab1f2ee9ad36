// `alight sim`: fly a scripted command sequence in the simulator and record it;
// `alight bench sim`: how much faster than real time the simulator runs.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "alight/scenario/sim_landing.h"
#include "alight/sim/recording.h"
#include "alight/sim/rendered_scene.h"
#include "alight/sim/script.h"
#include "cli_util.h"
#include "command.h"
#include "sim_video_options.h"

namespace alight::cli {
namespace {

namespace fs = std::filesystem;

struct SimArgs {
  std::string scene = "room", script, record;
  std::uint64_t seed = 1;
  bool quiet = false;
  SimVideoArgs video;  ///< its --h264 (a scripted flight has no lamp)
};

int run_sim(const SimArgs& a) {
  auto world = load_sim_world(a.scene, false);
  if (!world) return fail(world.error());
  auto script = load_flight_script(a.script);
  if (!script) return fail(script.error());
  std::unique_ptr<RecordingWriter> rec;
  if (!a.record.empty()) {
    auto w = RecordingWriter::open(a.record);
    if (!w) return fail(w.error());
    rec = std::move(*w);
  }
  auto imager = std::make_shared<RenderedScene>(world->scene, world->front, world->bottom);
  SimParams p;
  p.seed = a.seed;
  a.video.apply(p.sensors);
  p.start.p_world_m = {script->start_x_m, script->start_y_m, script->start_z_m};
  p.start.attitude_rad.yaw = deg2rad(script->start_yaw_deg);
  const double ground = imager->ground_height(p.start.p_world_m.x(), p.start.p_world_m.y());
  if (script->start_z_m <= ground + 1e-6) {
    p.start.p_world_m.z() = ground;
    p.start.flight_state = FlightState::kLanded;
  } else {
    p.start.flight_state = FlightState::kHovering;
    p.start.on_ground = false;
  }
  Simulator sim(p, world->front, world->bottom, imager);
  const TimeNs period = ms_to_ns(30);
  DroneCommand current = DroneCommand::hover_in_place();
  std::size_t next = 0;
  std::size_t frames = 0, navdata = 0;
  while (sim.now_ns() < script->end_ns) {
    while (next < script->steps.size() && script->steps[next].at_ns <= sim.now_ns()) {
      const ScriptStep& s = script->steps[next++];
      switch (s.kind) {
        case ScriptStep::Kind::kTakeoff: sim.takeoff(); break;
        case ScriptStep::Kind::kLand: sim.land(); break;
        case ScriptStep::Kind::kEmergency: sim.emergency(); break;
        case ScriptStep::Kind::kCommand: current = s.command; break;
        case ScriptStep::Kind::kHover: current = DroneCommand::hover_in_place(); break;
        case ScriptStep::Kind::kCamera: sim.select_camera(s.camera); break;
      }
      if (!a.quiet) fmt::print("[{:6.2f} s] line {}: step applied\n", ns_to_s(sim.now_ns()), s.line);
    }
    sim.set_command(current);
    if (rec) rec->command(sim.now_ns(), current);
    DroneInputs in = sim.spin(period);
    if (rec) {
      for (const auto& m : in.navdata) rec->navdata(m);
      for (const auto& f : in.frames)
        if (auto st = rec->frame(f); !st) return fail(st.error());
      rec->truth(sim.now_ns(), sim.truth());
    }
    frames += in.frames.size();
    navdata += in.navdata.size();
  }
  if (!a.quiet)
    fmt::print("simulated {:.1f} s: {} frames, {} navdata packets{}\n", ns_to_s(sim.now_ns()), frames, navdata,
               rec ? fmt::format(", recorded in {}", rec->dir()) : std::string());
  return 0;
}

struct BenchSimArgs {
  double seconds = 20.0;
  bool json = false;
};

int run_bench_sim(const BenchSimArgs& a) {
  auto world = load_sim_world("room", false);
  if (!world) return fail(world.error());
  auto imager = std::make_shared<RenderedScene>(world->scene, world->front, world->bottom);
  SimParams p;
  p.start.p_world_m = {-1.2, 0, 0.8};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  Simulator sim(p, world->front, world->bottom, imager);
  const TimeNs period = ms_to_ns(30);
  std::size_t frames = 0, navdata = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (ns_to_s(sim.now_ns()) < a.seconds) {
    const double t = ns_to_s(sim.now_ns());
    if (t > a.seconds / 2 && sim.selected_camera() == CameraId::kFront) sim.select_camera(CameraId::kBottom);
    sim.set_command({0.3 * std::sin(0.7 * t), 0.3 * std::sin(0.5 * t), 0.2 * std::sin(0.3 * t), 0.0, false});
    const DroneInputs in = sim.spin(period);
    frames += in.frames.size();
    navdata += in.navdata.size();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double factor = ns_to_s(sim.now_ns()) / wall;
  if (a.json) {
    fmt::print("{}\n", nlohmann::json{{"realtime_factor", round_to(factor, 3)}, {"simulated_s", ns_to_s(sim.now_ns())},
                                      {"wall_s", round_to(wall, 3)}, {"frames", frames}, {"navdata", navdata}}
                           .dump());
  } else {
    fmt::print("simulated {:.1f} s in {:.2f} s on one core: {:.2f}x real time ({} frames at 30 fps, {} navdata at "
               "200 Hz; target >= 3x)\n",
               ns_to_s(sim.now_ns()), wall, factor, frames, navdata);
  }
  return 0;
}

const CommandRegistrar kSim{"40-sim", [](CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<SimArgs>();
  auto* cmd = app.add_subcommand("sim", "Fly a scripted command sequence in the simulator and record it");
  cmd->add_option("--scene", a->scene, "scene YAML or shipped scene name")->capture_default_str();
  cmd->add_option("--script", a->script, "flight script YAML (see include/alight/sim/script.h)")->required();
  cmd->add_option("--record", a->record, "record frames (PNG), sensor logs (CSV) and ground truth here");
  cmd->add_option("--seed", a->seed, "simulation seed")->capture_default_str();
  add_sim_video_options(cmd, a->video, false);
  cmd->add_flag("-q,--quiet", a->quiet, "no progress output");
  cmd->callback([run, a] { *run = [a] { return run_sim(*a); }; });
}};

const CommandRegistrar kBenchSim{"60-bench-sim", [](CLI::App& app, std::function<int()>* run) {
  CLI::App* bench = group_command(app, "bench", "Benchmarks that print figures");
  auto a = std::make_shared<BenchSimArgs>();
  auto* cmd = bench->add_subcommand("sim", "Simulator speed with the camera streaming at 30 fps and navdata at 200 Hz");
  cmd->add_option("--seconds", a->seconds, "simulated seconds")->capture_default_str();
  cmd->add_flag("--json", a->json, "print {\"realtime_factor\"}");
  cmd->callback([run, a] { *run = [a] { return run_bench_sim(*a); }; });
}};

}  // namespace
}  // namespace alight::cli
