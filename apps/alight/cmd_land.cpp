// `alight land`: a whole approach and landing. Without --drone it flies the built-in simulator
// in the paper's set-up; it shows each phase as it happens and writes a report folder.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "alight/report/plot.h"
#include "alight/scenario/eval_land.h"
#include "alight/scenario/sim_landing.h"
#include "alight/sim/recording.h"
#include "cli_util.h"
#include "command.h"
#include "land_ardrone.h"
#include "sim_video_options.h"

namespace alight::cli {
namespace {

namespace fs = std::filesystem;

struct LandArgs {
  std::string drone = "sim", scene, start, report = "alight-report", envelope, record;
  std::uint64_t seed = 1;
  double altitude = 0.0;  ///< > 0: start hovering at this altitude instead of on the ground
  double camera_misalignment_deg = 0.0;  ///< SensorParams::camera_misalignment_std_deg
  SimVideoArgs video;
  bool search = false, json = false, no_report = false, quiet = false, no_slam = false;
};

struct ReportWriter {
  fs::path dir;
  std::ofstream log;
  Eigen::Vector3d start_world = Eigen::Vector3d::Zero();
  double start_yaw = 0.0;
  std::vector<double> t, ex, ey, ez, tx, ty, tz;
  std::set<std::string> saved;  ///< camera/state pairs with a key frame

  Status open(const std::string& d) {
    dir = d;
    std::error_code ec;
    fs::create_directories(dir / "frames", ec);
    if (ec) return make_error(fmt::format("{}: cannot create report folder: {}", d, ec.message()));
    log.open(dir / "flight_log.csv");
    if (!log) return make_error(fmt::format("{}: cannot write flight_log.csv", d));
    log << "t_s,state,est_x_m,est_y_m,est_z_m,est_yaw_deg,true_x_m,true_y_m,true_z_m,true_yaw_deg,"
           "sp_x_m,sp_y_m,sp_z_m,sp_yaw_deg,u_roll,u_pitch,u_yaw,u_gaz,pad_known,pad_x_m,pad_y_m,cycle_ms\n";
    return Ok{};
  }
  Eigen::Vector3d odom_to_world(const Eigen::Vector3d& p) const {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(start_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Vector3d w = R * p;
    w.head<2>() += start_world.head<2>();
    return w;
  }
  void cycle(const TruthCycle& c, double t0) {
    const auto& e = c.cycle.estimate;
    const Eigen::Vector3d pw = odom_to_world(e.p_world_m);
    const Eigen::Vector3d sp = odom_to_world(c.cycle.setpoint.p_world_m);
    const Eigen::Vector3d pad = odom_to_world(e.pad_world_m);
    const double ts = ns_to_s(c.t_ns) - t0;
    log << fmt::format("{:.3f},{},{:.4f},{:.4f},{:.4f},{:.2f},{:.4f},{:.4f},{:.4f},{:.2f},{:.4f},{:.4f},{:.4f},{:.2f},"
                       "{:.3f},{:.3f},{:.3f},{:.3f},{},{:.4f},{:.4f},{:.3f}\n",
                       ts, to_string(c.cycle.state), pw.x(), pw.y(), pw.z(),
                       rad2deg(wrap_angle(e.attitude_rad.yaw + start_yaw)), c.truth.p_world_m.x(),
                       c.truth.p_world_m.y(), c.truth.p_world_m.z(), rad2deg(c.truth.attitude_rad.yaw), sp.x(),
                       sp.y(), sp.z(), rad2deg(wrap_angle(c.cycle.setpoint.yaw_rad + start_yaw)), c.cycle.command.roll,
                       c.cycle.command.pitch, c.cycle.command.yaw, c.cycle.command.gaz, e.pad_known ? 1 : 0,
                       pad.x(), pad.y(), c.cycle.cycle_ms);
    t.push_back(ts);
    ex.push_back(pw.x());
    ey.push_back(pw.y());
    ez.push_back(pw.z());
    tx.push_back(c.truth.p_world_m.x());
    ty.push_back(c.truth.p_world_m.y());
    tz.push_back(c.truth.p_world_m.z());
  }
  // Key frames like the paper's Fig. 5: the first few sightings of each camera.
  void frame(const FrameRecord& f) {
    if (f.result->detections.empty()) return;
    const std::string key = fmt::format("{}_{}", to_string(f.frame->camera), to_string(f.state));
    if (!saved.insert(key).second) return;  // the first sighting of each camera in each phase
    const cv::Mat img = draw_detections(f.frame->image, *f.detector, *f.result);
    cv::imwrite((dir / "frames" / fmt::format("{}_{:05d}_{}.png", to_string(f.frame->camera), f.frame->frame_number,
                                               to_string(f.state)))
                    .string(),
                img);
  }
  Status plots(const Eigen::Vector3d& pad_world) {
    PlotPanel top{"Top view (world frame)", "x [m]", "y [m]", {}, true, 0.6};
    top.series.push_back({"true", tx, ty, 3, 1, false});
    top.series.push_back({"estimated", ex, ey, 1, 2, false});
    top.series.push_back({"pad", {pad_world.x()}, {pad_world.y()}, 9, 1, true});
    PlotPanel alt{"Altitude", "time [s]", "z [m]", {}, false, 0.0};
    alt.series.push_back({"true", t, tz, 3, 1, false});
    alt.series.push_back({"estimated", t, ez, 1, 2, false});
    return write_plot_png((dir / "trajectory.png").string(), {top, alt});
  }
};

int run_land(const LandArgs& a) {
  if (a.drone != "sim") {
    if (a.camera_misalignment_deg != 0)
      return fail("--camera-misalignment-deg: only for the simulator (a real drone's cameras are where they are)");
    if (a.video.h264_kbps != 0)
      return fail("--h264: only for the simulator (a real drone's video is H.264 already)");
    if (a.video.drone_shadow != 0) return fail("--drone-shadow: only for the simulator");
    if (a.drone.rfind("ardrone://", 0) == 0)
      return run_land_ardrone({a.drone, a.json, a.quiet, !a.no_slam, a.record});
    return fail(fmt::format("--drone '{}': expected sim or ardrone://ADDRESS", a.drone));
  }
  std::optional<Envelope> envelope;
  if (!a.envelope.empty()) {
    auto env = parse_envelope(a.envelope);
    if (!env) return fail("--envelope: " + env.error());
    envelope = *env;
  }
  auto world = load_sim_world(!a.scene.empty() ? a.scene : envelope ? default_scene(*envelope) : "room", true);
  if (!world) return fail(world.error());
  if (envelope)
    if (auto e = envelope_fits_scene(*envelope, *world->scene); !e.empty())
      return fail(world->scene_path + ": " + e);
  const std::string& scene_path = world->scene_path;
  const auto& shared_scene = world->scene;
  SimLandingConfig cfg = paper_setup(shared_scene, world->front, world->bottom, a.seed);
  if (envelope) cfg = eval_run_config(cfg, *envelope, a.seed, false, nullptr);  // one flight of `alight eval land`
  if (auto st = apply_start_option(a.start, cfg.sim.start); !st) return fail(st.error());
  cfg.sim.sensors.camera_misalignment_std_deg = a.camera_misalignment_deg;
  a.video.apply(cfg.sim.sensors);
  if (auto e = cfg.sim.sensors.validate(); !e.empty()) return fail("simulator sensors: " + e);
  if (a.altitude > 0) {
    cfg.sim.start.p_world_m.z() = a.altitude;
    cfg.sim.start.flight_state = FlightState::kHovering;
    cfg.sim.start.on_ground = false;
    cfg.runner.mission.settle_altitude_m = a.altitude;
  }
  cfg.runner.mission.search = a.search;
  cfg.runner.use_slam = !a.no_slam;

  ReportWriter report;
  const bool write_report = !a.no_report;
  if (write_report) {
    if (auto st = report.open(a.report); !st) return fail(st.error());
    report.start_world = cfg.sim.start.p_world_m;
    report.start_yaw = cfg.sim.start.attitude_rad.yaw;
  }
  std::FILE* live = a.json ? stderr : stdout;
  SimLandingObserver obs;
  double t0 = -1;
  std::ofstream transitions_file;
  if (write_report) transitions_file.open(report.dir / "transitions.txt");
  obs.on_transition = [&](const MissionTransition& tr) {
    if (t0 < 0) t0 = ns_to_s(tr.t_ns);
    const std::string line = fmt::format("[{:6.2f} s] {:>16} -> {:<16} {}", ns_to_s(tr.t_ns) - t0, to_string(tr.from),
                                         to_string(tr.to), tr.reason);
    if (!a.quiet) fmt::print(live, "{}\n", line);
    if (transitions_file) transitions_file << line << "\n";
  };
  std::unique_ptr<RecordingWriter> recording;
  Status recording_status = Ok{};
  if (!a.record.empty()) {
    auto w = RecordingWriter::open(a.record);
    if (!w) return fail(w.error());
    recording = std::move(*w);
    obs.on_inputs = [&](const DroneInputs& in) {
      for (const auto& m : in.navdata) recording->navdata(m);
      for (const auto& f : in.frames)
        if (auto st = recording->frame(f); !st && recording_status) recording_status = st;
    };
  }
  obs.on_cycle = [&](const TruthCycle& c) {
    if (t0 < 0) t0 = ns_to_s(c.t_ns);
    if (write_report) report.cycle(c, t0);
    if (recording) {
      recording->truth(c.t_ns, c.truth);
      recording->command(c.t_ns, c.cycle.command);
    }
  };
  if (write_report) obs.on_frame = [&](const FrameRecord& f, const Simulator&) { report.frame(f); };

  if (!a.quiet) {
    fmt::print(live, "alight land: simulated AR.Drone 2.0 in {}, start ({:.2f}, {:.2f}) m, yaw {:.0f} deg, seed {}\n",
               scene_path, cfg.sim.start.p_world_m.x(), cfg.sim.start.p_world_m.y(),
               rad2deg(cfg.sim.start.attitude_rad.yaw), a.seed);
    a.video.print(live);
  }
  const SimLandingResult r = fly_sim_landing(cfg, obs);

  std::string report_dir;
  if (write_report) {
    report.log.flush();
    if (auto st = report.plots(shared_scene->pad->T_world_pad.translation()); !st)
      std::fprintf(stderr, "alight: %s\n", st.error().c_str());
    report_dir = fs::absolute(report.dir).string();
    nlohmann::json summary = {{"landed", r.landed}, {"on_pad", r.on_pad}, {"landing_error_m", r.landing_error_m},
                              {"approach_error_m", r.approach_error_m}, {"duration_s", r.duration_s},
                              {"aborted", r.aborted}, {"abort_reason", r.abort_reason},
                              {"travel_distance_m", r.outcome.travel_distance_m},
                              {"max_cycle_ms", r.outcome.max_cycle_ms},
                              {"max_cycle_cpu_ms", r.outcome.max_cycle_cpu_ms},
                              {"perception_ms_median", r.outcome.perception_ms_median},
                              {"cycles_over_deadline", r.outcome.cycles_over_deadline}, {"seed", a.seed}};
    std::ofstream(report.dir / "summary.json") << summary.dump(2) << "\n";
  }
  if (a.json) {
    nlohmann::json j = {{"landed", r.landed},
                        {"on_pad", r.on_pad},
                        {"landing_error_m", r.landed ? nlohmann::json(round_to(r.landing_error_m, 4)) : nlohmann::json(nullptr)},
                        {"approach_error_m", r.approach_error_m >= 0 ? nlohmann::json(round_to(r.approach_error_m, 4)) : nlohmann::json(nullptr)},
                        {"duration_s", round_to(r.duration_s, 2)},
                        {"aborted", r.aborted},
                        {"abort_reason", r.abort_reason},
                        {"report_dir", write_report ? nlohmann::json(report_dir) : nlohmann::json(nullptr)}};
    fmt::print("{}\n", j.dump());
  } else {
    if (r.landed)
      fmt::print("{} {:.1f} cm from the pad's centre (bottom camera, horizontal) in {:.1f} s\n",
                 r.on_pad ? "LANDED ON THE PAD:" : "LANDED OFF THE PAD:", 100.0 * r.landing_error_m, r.duration_s);
    else
      fmt::print("ABORTED after {:.1f} s: {}\n", r.duration_s, r.abort_reason);
    if (r.approach_error_m >= 0) fmt::print("approach ended {:.1f} cm from the pad (before centring); d_t was {:.2f} m\n",
                                            100.0 * r.approach_error_m, r.outcome.travel_distance_m);
    print_loop_summary(r.outcome);
    print_slam_summary(r.outcome);
    if (recording) fmt::print("recording: {}\n", fs::absolute(recording->dir()).string());
    if (write_report) fmt::print("report: {}\n", report_dir);
  }
  if (!recording_status) return fail("--record: " + recording_status.error());
  return r.landed && r.on_pad ? 0 : (r.aborted ? 2 : 3);
}

const CommandRegistrar kRegistrar{"10-land", [](CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<LandArgs>();
  auto* cmd = app.add_subcommand("land", "Fly a whole approach and landing (built-in simulator by default)");
  cmd->add_option("--drone", a->drone, "sim, or ardrone://ADDRESS for a real AR.Drone 2.0")->capture_default_str();
  cmd->add_option("--scene", a->scene,
                  "scene YAML, or a shipped scene name (room, cluttered, hall, hall_cluttered; "
                  "default room, hall for --envelope far)");
  cmd->add_option("--seed", a->seed, "simulation seed")->capture_default_str();
  cmd->add_option("--start", a->start, "X,Y,YAW: start position (m, world) and heading (deg); default 1.2 m behind the pad");
  cmd->add_option("--altitude", a->altitude, "start hovering at this altitude (m) instead of on the ground");
  cmd->add_option("--envelope", a->envelope,
                  "paper, wide or far: fly exactly the flight that `alight eval land --envelope E` flies for --seed");
  add_sim_video_options(cmd, a->video, true);
  cmd->add_option("--camera-misalignment-deg", a->camera_misalignment_deg,
                  "simulator: each camera mounted off its nominal mount by this much (std per axis, drawn per "
                  "seed; the estimator assumes the nominal mount)")
      ->capture_default_str();
  cmd->add_flag("--search", a->search,
                "turn in place (high, then low) when the pad is not in view at the start");
  cmd->add_option(
      "--record", a->record,
      "record the flight into this folder for `alight slam --recording`: the simulator's navdata, "
      "frames, "
      "truth and commands, or a real drone's raw link traffic (as `alight ardrone record`)");
  cmd->add_flag("--no-slam", a->no_slam, "fly without the monocular SLAM (navdata and pad sightings only)");
  cmd->add_flag("--json", a->json, "print the result as one JSON object");
  cmd->add_option("--report", a->report, "report folder (trajectory plot, key frames, flight log)")->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "do not write a report folder");
  cmd->add_flag("-q,--quiet", a->quiet, "do not show the phases as they happen");
  cmd->callback([run, a] { *run = [a] { return run_land(*a); }; });
}};

}  // namespace
}  // namespace alight::cli
