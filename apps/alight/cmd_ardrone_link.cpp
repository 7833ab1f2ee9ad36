// The live AR.Drone 2.0 tools: `alight ardrone status` (navdata in the terminal),
// `alight ardrone record` (the raw link into a folder, flight_recording.h) and
// `alight ardrone export` (a recording decoded into the simulator's recording format,
// sim/recording.h, for `alight slam --recording` and the estimator tools).
//
// status and record never take off: the driver sends REF without the take-off bit (a flying
// drone they connect to lands) and PCMD hover.
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "alight/ardrone/driver.h"
#include "alight/ardrone/flight_recording.h"
#include "alight/core/rotation.h"
#include "alight/sim/recording.h"
#include "cli_util.h"
#include "command.h"
#include "recording_meta.h"

namespace alight::cli {
namespace {

using namespace alight::ardrone;
using nlohmann::json;
namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
void on_sigint(int) {
  g_stop = true;
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process
}

struct SigintScope {
  SigintScope() {
    g_stop = false;
    std::signal(SIGINT, on_sigint);
  }
  ~SigintScope() { std::signal(SIGINT, SIG_DFL); }
};

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string state_flag_names(std::uint32_t bits) {
  std::string s;
  const auto& names = navdata_state_bit_names();
  for (std::size_t b = 0; b < names.size(); ++b)
    if ((bits >> b) & 1u) s += (s.empty() ? "" : " ") + std::string(names[b]);
  return s.empty() ? "-" : s;
}

json state_flag_list(std::uint32_t bits) {
  json a = json::array();
  const auto& names = navdata_state_bit_names();
  for (std::size_t b = 0; b < names.size(); ++b)
    if ((bits >> b) & 1u) a.push_back(names[b]);
  return a;
}

// ---------------------------------------------------------------------------------------------
// status

struct StatusArgs {
  std::string url;
  double duration_s = 0.0;  // 0: until Ctrl-C
  double rate_hz = 4.0;
  bool json = false;
  bool video = true;
  double timeout_s = 3.0;
};

/// Per-update rates from the driver's counters.
struct LinkRates {
  double navdata_hz = 0, video_fps = 0;
};

int run_status(const StatusArgs& a) {
  auto address = parse_drone_url(a.url);
  if (!address) return fail("--drone " + address.error());
  if (!(a.rate_hz > 0.0 && a.rate_hz <= 50.0)) return fail("--rate must be in (0, 50] Hz");
  if (!(a.duration_s >= 0.0)) return fail("--duration must be >= 0 s");
  if (!(a.timeout_s > 0.0)) return fail("--timeout must be positive");
  DriverParams dp;
  dp.address = *address;
  dp.video = a.video;
  dp.connect_timeout_ns = s_to_ns(a.timeout_s);
  if (!a.json && ::isatty(STDERR_FILENO))
    fmt::print(stderr, "alight ardrone status: connecting to {}...\n", address->to_url());
  auto connected = ArdroneDrone::connect(dp);
  if (!connected) return fail(connected.error());
  ArdroneDrone& drone = **connected;

  SigintScope sigint;
  const bool tty = !a.json && ::isatty(STDOUT_FILENO);
  const TimeNs period_ns = s_to_ns(1.0 / a.rate_hz);
  const TimeNs t_start_ns = drone.now_ns();
  std::optional<NavdataMessage> last;
  std::optional<std::uint32_t> last_sequence;
  std::uint64_t sequence_gaps = 0;
  DriverStats prev = drone.stats();
  TimeNs t_prev_ns = t_start_ns;
  int lines_printed = 0;
  bool link_lost = false;
  std::string link_error;

  while (!g_stop) {
    DroneInputs in = drone.spin(period_ns);
    for (const auto& m : in.navdata) {
      if (last_sequence && m.sequence > *last_sequence)
        sequence_gaps += m.sequence - *last_sequence - 1;
      last_sequence = m.sequence;
      last = m;
    }
    link_lost = in.link_lost;
    link_error = in.link_error;
    const TimeNs now = drone.now_ns();
    const DriverStats st = drone.stats();
    const double dt_s = std::max(1e-3, ns_to_s(now - t_prev_ns));
    LinkRates r;
    r.navdata_hz = static_cast<double>(st.navdata.accepted - prev.navdata.accepted) / dt_s;
    r.video_fps = static_cast<double>(st.frames_delivered - prev.frames_delivered) / dt_s;
    prev = st;
    t_prev_ns = now;
    const NavdataReceiverStats& n = st.navdata;
    const std::uint64_t rejected = n.parse_errors + n.bad_checksums + n.missing_checksums;
    const char* link = link_lost ? "lost" : to_string(drone.link_state());
    const double t_s = ns_to_s(now - t_start_ns);

    if (a.json) {
      json j = {{"t_s", round_to(t_s, 3)},
                {"link", link},
                {"state_raw", st.last_state_bits},
                {"state", state_flag_list(st.last_state_bits)},
                {"navdata_hz", round_to(r.navdata_hz, 1)},
                {"navdata_delay_ms", round_to(st.navdata_delay_ms, 2)},
                {"navdata_round_trip", st.navdata_round_trip},
                {"navdata_accepted", n.accepted},
                {"navdata_lost", sequence_gaps},
                {"navdata_duplicates", n.duplicates},
                {"navdata_stale", n.stale},
                {"navdata_rejected", rejected},
                {"foreign_packets", st.foreign_packets},
                {"video_fps", round_to(r.video_fps, 1)},
                {"video_delay_ms", round_to(st.video_delay_ms, 2)},
                {"video_frames", st.frames_delivered},
                {"video_frames_dropped", st.frames_dropped}};
      if (last) {
        j["flight_state"] = to_string(last->flight_state);
        j["battery_percent"] = round_to(last->battery_percent, 1);
        j["roll_deg"] = round_to(last->attitude_rad.roll * kRadToDeg, 2);
        j["pitch_deg"] = round_to(last->attitude_rad.pitch * kRadToDeg, 2);
        j["yaw_deg"] = round_to(last->attitude_rad.yaw * kRadToDeg, 2);
        j["altitude_m"] = round_to(last->altitude_m, 3);
        j["v_body_mps"] = {round_to(last->velocity_body_mps.x(), 3),
                           round_to(last->velocity_body_mps.y(), 3),
                           round_to(last->velocity_body_mps.z(), 3)};
      } else {
        j["flight_state"] = nullptr;
      }
      if (link_lost) j["link_error"] = link_error;
      fmt::print("{}\n", j.dump());
    } else {
      std::vector<std::string> lines;
      lines.push_back(fmt::format("{}  t {:7.1f} s  link {}{}", address->to_url(), t_s, link,
                                  link_lost ? " (" + link_error + ")" : ""));
      if (last) {
        const NavdataMessage& m = *last;
        lines.push_back(fmt::format("battery {:5.1f} %   flight state {}", m.battery_percent,
                                    to_string(m.flight_state)));
        lines.push_back(fmt::format(
            "attitude roll {:+7.2f}  pitch {:+7.2f}  yaw {:+8.2f} deg   altitude {:6.3f} m",
            m.attitude_rad.roll * kRadToDeg, m.attitude_rad.pitch * kRadToDeg,
            m.attitude_rad.yaw * kRadToDeg, m.altitude_m));
        lines.push_back(fmt::format(
            "velocity (body, x fwd y left z up) {:+6.3f} {:+6.3f} {:+6.3f} m/s",
            m.velocity_body_mps.x(), m.velocity_body_mps.y(), m.velocity_body_mps.z()));
      } else {
        lines.push_back("no navdata with the demo option yet (bootstrap)");
      }
      lines.push_back(fmt::format("state 0x{:08x}: {}", st.last_state_bits,
                                  state_flag_names(st.last_state_bits)));
      lines.push_back(fmt::format(
          "navdata {:6.1f} Hz  delay {:6.2f} ms ({})  lost {}  dup {}  stale {}  rejected {}  "
          "foreign {}",
          r.navdata_hz, st.navdata_delay_ms,
          st.navdata_round_trip ? "round trip" : "prior", sequence_gaps, n.duplicates, n.stale,
          rejected, st.foreign_packets));
      if (a.video)
        lines.push_back(fmt::format("video   {:6.1f} fps delay {:6.2f} ms  frames {}  dropped {}",
                                    r.video_fps, st.video_delay_ms, st.frames_delivered,
                                    st.frames_dropped));
      if (tty) {
        // Back to the top of the previous block, then rewrite every line.
        if (lines_printed > 0) fmt::print("\x1b[{}F", lines_printed);
        for (const auto& l : lines) fmt::print("\x1b[2K{}\n", l);
        lines_printed = static_cast<int>(lines.size());
      } else {
        for (const auto& l : lines) fmt::print("{}\n", l);
        fmt::print("\n");
      }
    }
    std::fflush(stdout);
    if (a.duration_s > 0 && now - t_start_ns >= s_to_ns(a.duration_s)) break;
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// record

struct RecordArgs {
  std::string url, out;
  double duration_s = 0.0;
  std::string camera = "front";
  bool demo = false;
  double timeout_s = 3.0;
  bool quiet = false;
};

int run_record(const RecordArgs& a) {
  auto address = parse_drone_url(a.url);
  if (!address) return fail("--drone " + address.error());
  auto camera = parse_camera_id(a.camera);
  if (!camera) return fail("--camera " + camera.error());
  if (!(a.duration_s >= 0.0)) return fail("--duration must be >= 0 s");
  auto recorder = FlightRecorder::open(a.out);
  if (!recorder) return fail(recorder.error());

  DriverParams dp;
  dp.address = *address;
  dp.initial_camera = *camera;
  dp.full_navdata = !a.demo;
  dp.connect_timeout_ns = s_to_ns(a.timeout_s);
  dp.tap = (*recorder)->tap();
  const std::string started = utc_now_iso();
  if (!a.quiet && ::isatty(STDERR_FILENO))
    fmt::print(stderr, "alight ardrone record: connecting to {}...\n", address->to_url());
  DriverStats st;
  double recorded_s = 0.0;
  {
    auto connected = ArdroneDrone::connect(dp);
    if (!connected) {
      // Nothing worth keeping: remove the empty stream files (and the folder, if now empty).
      (*recorder)->close();
      std::error_code ec;
      for (const char* f : {recording_files::kNavdata, recording_files::kVideo,
                            recording_files::kVideoChunks, recording_files::kAtCommands})
        fs::remove(fs::path(a.out) / f, ec);
      if (fs::is_empty(a.out, ec)) fs::remove(a.out, ec);
      return fail(connected.error());
    }
    ArdroneDrone& drone = **connected;
    SigintScope sigint;
    const bool tty = ::isatty(STDERR_FILENO);
    const TimeNs t_start_ns = drone.now_ns();
    TimeNs t_last_print_ns = t_start_ns;
    while (!g_stop) {
      const DroneInputs in = drone.spin(100 * kNsPerMs);
      const TimeNs now = drone.now_ns();
      recorded_s = ns_to_s(now - t_start_ns);
      if (!a.quiet && now - t_last_print_ns >= kNsPerSecond) {
        t_last_print_ns = now;
        const RecorderStats rs = (*recorder)->stats();
        st = drone.stats();
        fmt::print(stderr, "{}recording {:6.1f} s: navdata {} packets, video {} frames ({:.1f} MB){}{}",
                   tty ? "\r\x1b[2K" : "", recorded_s, rs.navdata_packets, st.frames_delivered,
                   static_cast<double>(rs.video_bytes) / 1e6, in.link_lost ? ", LINK LOST" : "",
                   tty ? "" : "\n");
      }
      if (a.duration_s > 0 && now - t_start_ns >= s_to_ns(a.duration_s)) break;
    }
    st = drone.stats();
  }  // the driver stops (and its last AT datagrams are recorded) before the files close
  (*recorder)->close();
  const RecorderStats rs = (*recorder)->stats();
  if (!a.quiet && ::isatty(STDERR_FILENO)) fmt::print(stderr, "\n");

  const json meta = {
      {"format", "alight-ardrone-recording"},
      {"version", 1},
      {"drone", address->to_url()},
      {"camera", to_string(*camera)},
      {"navdata_mode", a.demo ? "demo" : "full"},
      {"started_utc", started},
      {"duration_s", round_to(recorded_s, 3)},
      {"clock", "ground station steady clock, ns since the driver started"},
      {"navdata_packets", rs.navdata_packets},
      {"video_bytes", rs.video_bytes},
      {"video_chunks", rs.video_chunks},
      {"at_datagrams", rs.at_datagrams},
      {"navdata_accepted", st.navdata.accepted},
      {"navdata_bad_checksums", st.navdata.bad_checksums},
      {"foreign_packets", st.foreign_packets},
      {"frames_delivered", st.frames_delivered},
      {"navdata_delay_ms", round_to(st.navdata_delay_ms, 2)},
      {"video_delay_ms", round_to(st.video_delay_ms, 2)},
      {"write_error", rs.write_error}};
  {
    std::ofstream f(fs::path(a.out) / recording_files::kMeta);
    f << meta.dump(2) << "\n";
    if (!f) return fail(fmt::format("{}: cannot write {}", a.out, recording_files::kMeta));
  }
  if (rs.write_error) return fail(fmt::format("{}: a write failed; the recording is incomplete", a.out));
  fmt::print("{}: {:.1f} s, {} navdata packets, {} video bytes in {} chunks, {} AT datagrams\n",
             a.out, recorded_s, rs.navdata_packets, rs.video_bytes, rs.video_chunks,
             rs.at_datagrams);
  if (rs.navdata_packets == 0) return fail(fmt::format("{}: no navdata was recorded", a.out));
  return 0;
}

// ---------------------------------------------------------------------------------------------
// export

int run_export(const std::string& dir, const std::string& out, bool no_frames) {
  auto rec = load_flight_recording(dir);
  if (!rec) return fail(rec.error());
  std::error_code ec;
  if (fs::equivalent(fs::path(dir), fs::path(out), ec))
    return fail("--out must differ from the recording folder");
  auto writer = RecordingWriter::open(out);
  if (!writer) return fail(writer.error());
  ReplayParams rp;
  rp.decoder.initial_camera = recording_start_camera(dir);
  rp.decode_video = !no_frames;
  std::size_t navdata = 0, frames = 0, commands = 0;
  std::string frame_error;
  ReplaySink sink;
  sink.navdata = [&](const DecodedNavdata& n, TimeNs) {
    if (!n.message) return;
    (*writer)->navdata(*n.message);
    ++navdata;
  };
  sink.frame = [&](VideoFrame f) {
    if (!frame_error.empty()) return;
    if (auto s = (*writer)->frame(f); !s) frame_error = s.error();
    ++frames;
  };
  sink.at_command = [&](const AtCommand& c, TimeNs t_sent_ns) {
    if (c.name != "PCMD" && c.name != "PCMD_MAG") return;
    if (const auto p = decode_pcmd(c)) {
      (*writer)->command(t_sent_ns, to_drone_command(*p));
      ++commands;
    }
  };
  auto st = replay_flight_recording(*rec, rp, sink);
  if (!st) return fail(st.error());
  if (!frame_error.empty()) return fail(frame_error);
  fmt::print(
      "{} -> {}: {} navdata messages (of {} packets; {} bad checksums, {} parse errors, {} "
      "duplicate/stale), {} frames ({} PaVE frames, {} bytes skipped, {} dropped at camera "
      "switches), {} commands\n",
      dir, out, navdata, st->navdata_records, st->decoder.navdata.bad_checksums,
      st->decoder.navdata.parse_errors, st->decoder.navdata.duplicates + st->decoder.navdata.stale,
      frames, st->pave.frames, st->pave.bytes_skipped, st->decoder.frames_dropped, commands);
  if (navdata == 0) return fail(fmt::format("{}: no navdata message in the recording", dir));
  return 0;
}

const CommandRegistrar kRegistrar{
    "71-ardrone-link", [](CLI::App& app, std::function<int()>* run) {
      CLI::App* ardrone = group_command(app, "ardrone", "AR.Drone 2.0 protocol tools");

      auto* status = ardrone->add_subcommand(
          "status", "Live navdata of an AR.Drone 2.0 in the terminal (never takes off)");
      auto sa = std::make_shared<StatusArgs>();
      status->add_option("--drone", sa->url, "ardrone://HOST[:PORTBASE]")->required();
      status->add_option("--duration", sa->duration_s, "seconds, then exit (default: until Ctrl-C)");
      status->add_option("--rate", sa->rate_hz, "updates per second (default 4)");
      status->add_option("--timeout", sa->timeout_s, "seconds to wait for the first navdata (3)");
      status->add_flag("--json", sa->json, "one JSON object per update");
      status->add_flag("!--no-video", sa->video, "do not connect the video stream");
      status->callback([run, sa] { *run = [=] { return run_status(*sa); }; });

      auto* record = ardrone->add_subcommand(
          "record", "Record the raw navdata, video and AT traffic into a folder (never takes off)");
      auto ra = std::make_shared<RecordArgs>();
      record->add_option("--drone", ra->url, "ardrone://HOST[:PORTBASE]")->required();
      record->add_option("--out", ra->out, "the recording folder")->required();
      record->add_option("--duration", ra->duration_s, "seconds (default: until Ctrl-C)");
      record->add_option("--camera", ra->camera, "front or bottom (default front)");
      record->add_flag("--demo", ra->demo, "15 Hz demo navdata instead of the full 200 Hz");
      record->add_option("--timeout", ra->timeout_s, "seconds to wait for the first navdata (3)");
      record->add_flag("-q,--quiet", ra->quiet, "no progress line");
      record->callback([run, ra] { *run = [=] { return run_record(*ra); }; });

      auto* exp = ardrone->add_subcommand(
          "export", "Decode a recording into frames.csv + PNGs + navdata.csv (sim/recording.h)");
      auto dir = std::make_shared<std::string>();
      auto out = std::make_shared<std::string>();
      auto no_frames = std::make_shared<bool>(false);
      exp->add_option("recording", *dir, "a folder written by `alight ardrone record`")->required();
      exp->add_option("--out", *out, "the output folder (alight sim --record layout)")->required();
      exp->add_flag("--no-frames", *no_frames, "navdata and commands only");
      exp->callback([run, dir, out, no_frames] {
        *run = [=] { return run_export(*dir, *out, *no_frames); };
      });
    }};

}  // namespace
}  // namespace alight::cli
