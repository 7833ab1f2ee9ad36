// `alight sim-ardrone`: the simulator in real time behind the AR.Drone 2.0 protocol on the
// standard ports (UDP 5554 navdata, TCP 5555 video, UDP 5556 AT), for `alight land --drone
// ardrone://127.0.0.1` or any AR.Drone client. Logs the clients, the flight and, on each
// touchdown, the true distance from the bottom camera to the pad's centre.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <thread>

#include "alight/ardrone_sim/emulator.h"
#include "alight/scenario/sim_landing.h"
#include "alight/sim/rendered_scene.h"
#include "cli_util.h"
#include "command.h"

namespace alight::cli {
namespace {

namespace fs = std::filesystem;

struct SimArdroneArgs {
  std::string bind = "127.0.0.1", scene = "room", start;
  double loss = 0.0, latency_ms = 0.0, duration_s = 0.0;
  int port_base = 5550;
  std::uint64_t seed = 1;
  bool exit_after_landing = false, quiet = false;
};

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

int run_sim_ardrone(const SimArdroneArgs& a) {
  auto world = load_sim_world(a.scene, true);
  if (!world) return fail(world.error());
  const auto& shared_scene = world->scene;
  const CameraInfo* front = &world->front;
  const CameraInfo* bottom = &world->bottom;
  // The same start as `alight land` in the simulator: 1.2 m behind the pad, on the ground.
  SimLandingConfig cfg = paper_setup(shared_scene, *front, *bottom, a.seed);
  if (auto st = apply_start_option(a.start, cfg.sim.start); !st) return fail(st.error());
  auto imager = std::make_shared<RenderedScene>(shared_scene, *front, *bottom, cfg.render);
  cfg.sim.start.p_world_m.z() =
      imager->ground_height(cfg.sim.start.p_world_m.x(), cfg.sim.start.p_world_m.y());

  ardrone::EmulatorParams ep;
  ep.bind_address = a.bind;
  ep.port_base = a.port_base;
  ep.navdata_loss = a.loss;
  ep.latency_ms = a.latency_ms;
  ep.seed = a.seed;
  auto emu = ardrone::ArdroneEmulator::create(ep, cfg.sim, *front, *bottom, imager);
  if (!emu) return fail(emu.error());

  const auto t0 = std::chrono::steady_clock::now();
  auto stamp = [t0] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::atomic<bool> landed_after_flight{false};
  bool flew = false;
  (*emu)->on_log = [&](const std::string& line) {
    if (!a.quiet) fmt::print("[{:7.2f} s] {}\n", stamp(), line);
    std::fflush(stdout);
  };
  (*emu)->on_flight_state = [&](FlightState from, FlightState to, const Simulator& sim) {
    if (to != FlightState::kLanded && to != FlightState::kEmergency) flew = true;
    std::string extra;
    if (to == FlightState::kLanded && flew) {
      const double err = bottom_camera_pad_error(sim, *shared_scene);
      extra = fmt::format(": bottom camera {:.1f} cm from the pad's centre ({})", 100.0 * err,
                          err <= shared_scene->pad->radius_m ? "on the pad" : "off the pad");
      landed_after_flight = true;
    }
    if (!a.quiet)
      fmt::print("[{:7.2f} s] flight state {} -> {}{}\n", stamp(), to_string(from), to_string(to),
                 extra);
    std::fflush(stdout);
  };

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  fmt::print(
      "alight sim-ardrone: {} on {} (navdata UDP {}, video TCP {}, AT UDP {}), seed {}, loss "
      "{:.0f}%, "
      "latency {:.0f} ms; Ctrl-C stops\n",
      world->scene_path, a.bind, a.port_base + 4, a.port_base + 5, a.port_base + 6, a.seed, 100.0 * a.loss,
      a.latency_ms);
  std::fflush(stdout);
  (*emu)->start();
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (a.duration_s > 0 && stamp() > a.duration_s) break;
    if (a.exit_after_landing && landed_after_flight) {
      std::this_thread::sleep_for(std::chrono::seconds(1));  // let the client see the landing
      break;
    }
  }
  (*emu)->stop();
  const auto s = (*emu)->stats();
  fmt::print(
      "navdata: {} sent, {} dropped; AT: {} commands ({} stale, {} malformed); video: {} frames to "
      "{} "
      "client(s), {} skipped; simulated {:.1f} s, fell behind real time by up to {:.0f} ms\n",
      s.navdata_sent, s.navdata_dropped, s.at_commands, s.at_stale, s.at_errors, s.frames_sent,
      s.video_clients, s.frames_skipped, s.sim_time_s, s.max_lag_ms);
  return 0;
}

const CommandRegistrar kRegistrar{
    "12-sim-ardrone", [](CLI::App& app, std::function<int()>* run) {
      auto a = std::make_shared<SimArdroneArgs>();
      auto* cmd = app.add_subcommand(
          "sim-ardrone", "Emulate an AR.Drone 2.0 on the network (simulator in real time)");
      cmd->add_option("--bind", a->bind, "address to listen on")->capture_default_str();
      cmd->add_option("--scene", a->scene, "scene YAML, or a shipped scene name (room, cluttered)")
          ->capture_default_str();
      cmd->add_option(
          "--start", a->start,
          "X,Y,YAW: start position (m, world) and heading (deg); default 1.2 m behind the pad");
      cmd->add_option("--loss", a->loss, "probability of dropping each navdata packet")
          ->capture_default_str();
      cmd->add_option("--latency", a->latency_ms, "extra delay of everything sent (ms)")
          ->capture_default_str();
      cmd->add_option("--port-base", a->port_base, "ports base+4 navdata, +5 video, +6 AT")
          ->capture_default_str();
      cmd->add_option("--seed", a->seed, "simulation and loss seed")->capture_default_str();
      cmd->add_option("--duration", a->duration_s,
                      "stop after this many seconds (0: until Ctrl-C)");
      cmd->add_flag("--exit-after-landing", a->exit_after_landing,
                    "stop once the drone has flown and landed");
      cmd->add_flag("-q,--quiet", a->quiet, "only the summary");
      cmd->callback([run, a] { *run = [a] { return run_sim_ardrone(*a); }; });
    }};

}  // namespace
}  // namespace alight::cli
