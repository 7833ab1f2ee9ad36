// `alight land --drone ardrone://HOST`: the same MissionRunner that flies the simulator, on the
// AR.Drone driver. The drone starts on the ground; the mission takes off. The true landing
// error is unknown here: the outcome reports what the estimator believes (bottom camera to the
// estimated pad centre). Ctrl-C aborts the mission (which lands); a second Ctrl-C kills the
// process, and the drone's own com watchdog lands it.
#include "land_ardrone.h"

#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "alight/ardrone/driver.h"
#include "alight/ardrone/flight_recording.h"
#include "alight/drone/link_guard.h"
#include "alight/mission/runner.h"
#include "cli_util.h"
#include "command.h"
#include "recording_meta.h"

namespace alight::cli {
namespace {

std::atomic<bool> g_interrupted{false};
void on_sigint(int) {
  g_interrupted = true;
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process
}

constexpr TimeNs kGiveUpAfterLossNs = 5 * kNsPerSecond;

/// Horizontal distance from the bottom camera to the pad centre, as the estimator believes.
double estimated_bottom_camera_error(const EkfEstimate& e, const ArdroneMountParams& mount) {
  const double bottom_x = mount.front_x_m - mount.camera_spacing_m;
  const double c = std::cos(e.attitude_rad.yaw), s = std::sin(e.attitude_rad.yaw);
  const Eigen::Vector2d cam = e.p_world_m.head<2>() + Eigen::Vector2d(c * bottom_x, s * bottom_x);
  return (e.pad_world_m.head<2>() - cam).norm();
}

}  // namespace

void print_slam_summary(const RunOutcome& out) {
  if (out.slam_frames == 0) return;
  const auto& st = out.slam_stats;
  fmt::print("SLAM: {} forward frames, {} fused ({:.0f} %), {} lost, {} keyframes, {} map points, "
             "{} relocalisations, slowest frame {:.1f} ms\n",
             out.slam_frames, out.slam_fused, 100.0 * out.slam_fused / out.slam_frames, out.slam_lost,
             st.keyframes, st.map_points, st.relocalisations, out.slam_max_ms);
}

void print_loop_summary(const RunOutcome& out) {
  fmt::print("control loop: {} cycles, slowest {:.1f} ms wall-clock ({:.1f} ms of CPU), {} over the 30 ms deadline, "
             "nice {}\n",
             out.cycles, out.max_cycle_ms, out.max_cycle_cpu_ms, out.cycles_over_deadline, out.control_thread_nice);
  fmt::print("perception thread: {:.1f} ms per frame (median), slowest {:.1f} ms, {} frames dropped\n",
             out.perception_ms_median, out.perception_ms_max, out.perception_frames_dropped);
  if (out.front_tilt_rad)
    fmt::print("forward camera against its nominal mount, from the pad's normal: tilted {:+.2f} deg (up +), "
               "rolled {:+.2f} deg\n",
               rad2deg(out.front_tilt_rad->x()), rad2deg(out.front_tilt_rad->z()));
}

int run_land_ardrone(const LandArdroneArgs& a) {
  auto address = ardrone::parse_drone_url(a.url);
  if (!address) return fail("--drone " + address.error());
  auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  if (!front) return fail(front.error());
  auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  if (!bottom) return fail(bottom.error());

  std::FILE* live = a.json ? stderr : stdout;
  if (!a.quiet)
    fmt::print(live, "alight land: AR.Drone 2.0 at {}, connecting...\n", address->to_url());
  ardrone::DriverParams dp;
  dp.address = *address;
  // The recorder is declared before the driver so that it outlives it: the driver's threads
  // (and its last AT datagrams, the landing's) stop before the files close. Its meta.json is
  // written now, so that a flight cut short still leaves a readable recording.
  std::unique_ptr<ardrone::FlightRecorder> recorder;
  if (!a.record.empty()) {
    auto r = ardrone::FlightRecorder::open(a.record);
    if (!r) return fail("--record: " + r.error());
    recorder = std::move(*r);
    const nlohmann::json meta = {{"format", "alight-ardrone-recording"},
                                 {"version", 1},
                                 {"drone", address->to_url()},
                                 {"camera", to_string(dp.initial_camera)},
                                 {"navdata_mode", dp.full_navdata ? "full" : "demo"},
                                 {"started_utc", utc_now_iso()},
                                 {"written_by", "alight land"}};
    std::ofstream f(std::filesystem::path(a.record) / ardrone::recording_files::kMeta);
    f << meta.dump(2) << "\n";
    if (!f)
      return fail(
          fmt::format("--record: cannot write {}/{}", a.record, ardrone::recording_files::kMeta));
    dp.tap = recorder->tap();
  }
  auto connected = ardrone::ArdroneDrone::connect(dp);
  if (!connected) {
    if (recorder) {  // nothing worth keeping: remove what was created (the folder too, if now
                     // empty)
      recorder->close();
      std::error_code ec;
      for (const char* f : {ardrone::recording_files::kNavdata, ardrone::recording_files::kVideo,
                            ardrone::recording_files::kVideoChunks,
                            ardrone::recording_files::kAtCommands, ardrone::recording_files::kMeta})
        std::filesystem::remove(std::filesystem::path(a.record) / f, ec);
      if (std::filesystem::is_empty(a.record, ec)) std::filesystem::remove(a.record, ec);
    }
    return fail(connected.error());
  }
  ardrone::ArdroneDrone& driver = **connected;

  g_interrupted = false;
  std::signal(SIGINT, on_sigint);
  LinkGuard drone(driver, kGiveUpAfterLossNs, &g_interrupted);
  RunnerParams rp;  // the pad is the shipped design (r = 0.135 m), as in the simulator
  rp.use_slam = a.slam;
  MissionRunner runner(drone, *front, *bottom, rp);
  double t0 = -1;
  runner.on_transition = [&](const MissionTransition& tr) {
    if (t0 < 0) t0 = ns_to_s(tr.t_ns);
    if (!a.quiet)
      fmt::print(live, "[{:6.2f} s] {:>16} -> {:<16} {}\n", ns_to_s(tr.t_ns) - t0,
                 to_string(tr.from), to_string(tr.to), tr.reason);
    std::fflush(live);
  };
  RunOutcome out;
  const TimeNs t_run_start_ns = driver.now_ns();
  try {
    out = runner.run();
  } catch (const LinkGone& gone) {
    out.aborted = true;
    out.abort_reason = fmt::format("link to the drone lost ({}); it lands by itself", gone.why);
    out.t_start_ns = t_run_start_ns;
    out.t_end_ns = driver.now_ns();
    if (!a.quiet) fmt::print(live, "link lost for good: {}\n", gone.why);
  }
  std::signal(SIGINT, SIG_DFL);

  const EkfEstimate e = runner.ekf().estimate(driver.now_ns());
  const bool pad_known = e.pad_known;
  const double est_error_m = pad_known ? estimated_bottom_camera_error(e, rp.mission.mount) : -1.0;
  const bool believed_on_pad = out.landed && pad_known && est_error_m <= rp.detector.pad_radius_m;
  const ardrone::DriverStats st = driver.stats();
  const double duration_s = out.duration_s();

  if (a.json) {
    auto num_or_null = [](bool ok, double v, int d) {
      return ok ? nlohmann::json(round_to(v, d)) : nlohmann::json(nullptr);
    };
    nlohmann::json j = {
        {"landed", out.landed},
        {"on_pad", nullptr},
        {"landing_error_m", nullptr},
        {"estimated_landing_error_m", num_or_null(out.landed && pad_known, est_error_m, 4)},
        {"approach_error_m", nullptr},
        {"duration_s", round_to(duration_s, 2)},
        {"aborted", out.aborted},
        {"abort_reason", out.abort_reason},
        {"report_dir", nullptr},
        {"drone", address->to_url()},
        {"navdata_delay_ms", round_to(st.navdata_delay_ms, 1)},
        {"video_delay_ms", round_to(st.video_delay_ms, 1)},
        {"navdata_accepted", st.navdata.accepted},
        {"frames", out.frames},
        {"frames_with_pad", out.frames_with_pad}};
    fmt::print("{}\n", j.dump());
  } else {
    if (out.landed && pad_known)
      fmt::print(
          "LANDED in {:.1f} s; the estimator puts the bottom camera {:.1f} cm from the pad's "
          "centre "
          "({}; the true error is unknown on a real drone)\n",
          duration_s, 100.0 * est_error_m, believed_on_pad ? "on the pad" : "off the pad");
    else if (out.landed)
      fmt::print("LANDED in {:.1f} s; the pad was never located\n", duration_s);
    else
      fmt::print("ABORTED after {:.1f} s: {}\n", duration_s, out.abort_reason);
    print_loop_summary(out);
    fmt::print("{} frames, {} with the pad\n", out.frames, out.frames_with_pad);
    print_slam_summary(out);
    fmt::print(
        "link: {} navdata accepted ({} duplicate, {} stale, {} bad checksum, {} foreign), delay "
        "{:.1f} ms; "
        "video {} frames, {} dropped, delay {:.1f} ms\n",
        st.navdata.accepted, st.navdata.duplicates, st.navdata.stale, st.navdata.bad_checksums,
        st.foreign_packets, st.navdata_delay_ms, st.frames_delivered, st.frames_dropped,
        st.video_delay_ms);
  }
  if (recorder) {
    // Stop the driver's threads before the files close. Nothing uses the driver after this
    // (`drone` and `runner` do not touch it when they are destroyed).
    (*connected).reset();
    recorder->close();
    const ardrone::RecorderStats rs = recorder->stats();
    if (!a.json)
      fmt::print("recording: {} ({} navdata packets, {:.1f} MB of video, {} AT datagrams){}\n",
                 a.record, rs.navdata_packets, static_cast<double>(rs.video_bytes) / 1e6,
                 rs.at_datagrams,
                 rs.write_error ? "; A WRITE FAILED, the recording is incomplete" : "");
    if (rs.write_error)
      return fail(
          fmt::format("--record {}: a write failed; the recording is incomplete", a.record));
  }
  return believed_on_pad ? 0 : (out.aborted ? 2 : 3);
}

}  // namespace alight::cli
