// `alight ardrone decode-navdata FILE|DIR [--json]` and `alight ardrone decode-video FILE|DIR
// --out DIR [--json]`: offline decoding of what a real AR.Drone 2.0 (or the emulator) sent; DIR
// is a recording folder of `alight ardrone record` (flight_recording.h).
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "alight/ardrone/capture.h"
#include "alight/ardrone/flight_recording.h"
#include "alight/ardrone/h264.h"
#include "alight/ardrone/navdata.h"
#include "alight/ardrone/pave.h"
#include "cli_util.h"
#include "command.h"

namespace alight::cli {
namespace {

using namespace alight::ardrone;
using nlohmann::json;

Result<std::vector<std::uint8_t>> read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return make_error(fmt::format("{}: no such file", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(fmt::format("{}: cannot open", path));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  return bytes;
}

// Rounded for short lines; + 0.0 turns -0.0 into 0.
double num(double v, int decimals) { return round_to(v, decimals) + 0.0; }

json navdata_json(const NavdataPacket& p) {
  json j;
  j["sequence"] = p.sequence;
  j["state_raw"] = p.state;
  json state = json::object();
  const auto& names = navdata_state_bit_names();
  for (std::size_t b = 0; b < names.size(); ++b) state[names[b]] = ((p.state >> b) & 1u) != 0;
  j["state"] = state;
  j["vision_flag"] = p.vision_flag;
  if (p.demo) {
    const NavdataDemo& d = *p.demo;
    j["demo"] = {
        {"ctrl_state", to_string(static_cast<CtrlState>(d.ctrl_state >> 16))},
        {"ctrl_state_raw", d.ctrl_state},
        {"battery_percent", d.battery_percent},
        {"theta_deg", num(d.theta_mdeg * 1e-3, 4)},
        {"phi_deg", num(d.phi_mdeg * 1e-3, 4)},
        {"psi_deg", num(d.psi_mdeg * 1e-3, 4)},
        {"altitude_m", num(d.altitude_mm * 1e-3, 4)},
        {"vx_mps", num(d.vx_mmps * 1e-3, 5)},
        {"vy_mps", num(d.vy_mmps * 1e-3, 5)},
        {"vz_mps", num(d.vz_mmps * 1e-3, 5)},
        {"num_frames", d.num_frames},
    };
  }
  if (p.time_raw) j["time_s"] = num(navdata_time_s(*p.time_raw), 6);
  if (p.raw_measures) {
    const NavdataRawMeasures& r = *p.raw_measures;
    j["raw_measures"] = {
        {"accelerometers", r.raw_accs},
        {"gyrometers", r.raw_gyros},
        {"gyrometers_110", r.raw_gyros_110},
        {"battery_mv", r.vbat_raw_mv},
        {"us_debut_echo", r.us_debut_echo},
        {"us_fin_echo", r.us_fin_echo},
        {"us_association_echo", r.us_association_echo},
        {"us_distance_echo", r.us_distance_echo},
        {"us_courbe_temps", r.us_courbe_temps},
        {"us_courbe_valeur", r.us_courbe_valeur},
        {"us_courbe_ref", r.us_courbe_ref},
        {"flag_echo_ini", r.flag_echo_ini},
        {"nb_echo", r.nb_echo},
        {"sum_echo", r.sum_echo},
        {"alt_temp_raw", r.alt_temp_raw},
        {"gradient", r.gradient},
    };
  }
  if (p.phys_measures) {
    const NavdataPhysMeasures& m = *p.phys_measures;
    j["phys_measures"] = {
        {"accs_temp", m.accs_temp},
        {"gyro_temp", m.gyro_temp},
        {"accelerometers_mg", m.phys_accs_mg},
        {"gyrometers_dps", m.phys_gyros_dps},
        {"alim3v3", m.alim3v3},
        {"vref_epson", m.vref_epson},
        {"vref_idg", m.vref_idg},
    };
  }
  j["checksum_ok"] = p.checksum_ok;
  json options = json::array();
  for (const auto& o : p.options) options.push_back({{"tag", o.tag}, {"size", o.size}});
  j["options"] = options;
  return j;
}

std::string navdata_text(const NavdataPacket& p) {
  std::string s = fmt::format("seq {} state 0x{:08x}", p.sequence, p.state);
  if (p.demo) {
    const NavdataDemo& d = *p.demo;
    s += fmt::format(
        " {} bat {}% theta {:.2f} phi {:.2f} psi {:.2f} deg alt {:.3f} m v ({:.3f}, {:.3f}) m/s",
        to_string(static_cast<CtrlState>(d.ctrl_state >> 16)), d.battery_percent,
        d.theta_mdeg * 1e-3, d.phi_mdeg * 1e-3, d.psi_mdeg * 1e-3, d.altitude_mm * 1e-3,
        d.vx_mmps * 1e-3, d.vy_mmps * 1e-3);
  }
  s += fmt::format(" options {} checksum {}", p.options.size(),
                   p.has_checksum ? (p.checksum_ok ? "ok" : "BAD") : "missing");
  return s;
}

int decode_navdata(const std::string& path_arg, bool as_json) {
  // A recording folder (`alight ardrone record`): its navdata file.
  const std::string path = is_flight_recording_dir(path_arg)
                               ? (std::filesystem::path(path_arg) / recording_files::kNavdata).string()
                               : path_arg;
  auto file = read_file(path);
  if (!file) return fail(file.error());
  std::vector<NavdataRecord> records;
  const bool recording = is_navdata_recording(*file);
  if (recording) {
    auto r = parse_navdata_recording(*file);
    if (!r) return fail(fmt::format("{}: {}", path, r.error()));
    records = std::move(*r);
  } else {
    records.push_back({0, std::move(*file)});
  }
  std::size_t bad = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    auto p = parse_navdata(records[i].bytes);
    if (!p) {
      ++bad;
      if (!recording) return fail(fmt::format("{}: {}", path, p.error()));
      if (as_json) {
        fmt::print(
            "{}\n",
            json{{"index", i}, {"t_arrival_ns", records[i].t_arrival_ns}, {"error", p.error()}}
                .dump());
      } else {
        fmt::print("#{} error: {}\n", i, p.error());
      }
      continue;
    }
    if (as_json) {
      json j = navdata_json(*p);
      if (recording) {
        j["index"] = i;
        j["t_arrival_ns"] = records[i].t_arrival_ns;
      }
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print(
          "{}{}\n",
          recording ? fmt::format("#{} t {:.6f} s ", i, ns_to_s(records[i].t_arrival_ns)) : "",
          navdata_text(*p));
    }
  }
  if (recording && bad == records.size() && !records.empty())
    return fail(fmt::format("{}: none of the {} packets is valid navdata", path, records.size()));
  return 0;
}

int decode_video(const std::string& path, const std::string& out_dir, bool as_json) {
  // The bytes and, for a recording folder, the chunks they arrived in (with their times).
  std::vector<std::uint8_t> stream;
  std::vector<VideoChunk> chunks;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    const auto video = std::filesystem::path(path) / recording_files::kVideo;
    auto bytes = read_file(video.string());
    if (!bytes) return fail(fmt::format("{}: not a recording with video ({})", path, bytes.error()));
    stream = std::move(*bytes);
    const auto index = std::filesystem::path(path) / recording_files::kVideoChunks;
    auto text = read_file(index.string());
    if (!text) return fail(text.error());
    auto parsed = parse_video_chunks(std::string_view(reinterpret_cast<const char*>(text->data()),
                                                      text->size()),
                                     stream.size(), index.string());
    if (!parsed) return fail(parsed.error());
    chunks = std::move(*parsed);
  } else {
    auto bytes = read_file(path);
    if (!bytes) return fail(bytes.error());
    stream = std::move(*bytes);
    for (std::uint64_t off = 0; off < stream.size(); off += 1 << 16)
      chunks.push_back({-1, off, std::min<std::uint64_t>(1 << 16, stream.size() - off)});
  }
  std::filesystem::create_directories(out_dir, ec);
  if (ec)
    return fail(fmt::format("{}: cannot create the output folder: {}", out_dir, ec.message()));
  auto decoder = H264Decoder::create({.format = PictureFormat::kBgr});
  if (!decoder) return fail(decoder.error());

  PaveParser parser;
  std::size_t frames = 0, decoded_frames = 0;
  auto handle = [&](const PaveFrame& f, TimeNs t_arrival_ns) -> Status {
    ++frames;
    const auto pictures = (*decoder)->decode(f.payload);
    bool decoded = false;
    for (const auto& pic : pictures) {
      const auto png =
          std::filesystem::path(out_dir) / fmt::format("frame_{:06d}.png", f.header.frame_number);
      if (!cv::imwrite(png.string(), pic))
        return make_error(fmt::format("{}: cannot write", png.string()));
      decoded = true;
    }
    if (decoded) ++decoded_frames;
    const auto type = static_cast<PaveFrameType>(f.header.frame_type);
    if (as_json) {
      json j = {{"frame_number", f.header.frame_number},
                {"frame_type", to_string(type)},
                {"timestamp_ms", f.header.timestamp_ms},
                {"width", f.header.display_width},
                {"height", f.header.display_height},
                {"payload_bytes", f.payload.size()},
                {"decoded", decoded}};
      if (t_arrival_ns >= 0) j["t_arrival_ns"] = t_arrival_ns;
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("frame {} {} t {} ms {}x{} {} bytes {}{}\n", f.header.frame_number,
                 to_string(type), f.header.timestamp_ms, f.header.display_width,
                 f.header.display_height, f.payload.size(), decoded ? "decoded" : "not decoded",
                 t_arrival_ns >= 0 ? fmt::format(" arrived {:.6f} s", ns_to_s(t_arrival_ns)) : "");
    }
    return Ok{};
  };
  for (const VideoChunk& c : chunks) {
    parser.push(std::span(stream).subspan(c.offset, c.bytes));
    while (auto f = parser.next()) {
      if (auto s = handle(*f, c.t_arrival_ns); !s) return fail(s.error());
    }
  }
  const auto& st = parser.stats();
  if (frames == 0) return fail(fmt::format("{}: no PaVE frame in {} bytes", path, st.bytes_in));
  fmt::print(stderr, "{}: {} frames, {} decoded, {} bytes skipped, {} resyncs, {} decoder errors\n",
             path, frames, decoded_frames, st.bytes_skipped, st.resyncs,
             (*decoder)->stats().errors);
  if (decoded_frames == 0)
    return fail(fmt::format("{}: {} PaVE frames but none decoded", path, frames));
  return 0;
}

const CommandRegistrar kRegistrar{
    "70-ardrone", [](CLI::App& app, std::function<int()>* run) {
      CLI::App* ardrone = group_command(app, "ardrone", "AR.Drone 2.0 protocol tools");

      auto* nav = ardrone->add_subcommand("decode-navdata",
                                          "Decode a raw navdata packet or a navdata recording");
      auto nav_file = std::make_shared<std::string>();
      auto nav_json = std::make_shared<bool>(false);
      nav->add_option("file", *nav_file,
                      "one raw UDP payload, an ALNAVREC file, or a recording folder")
          ->required();
      nav->add_flag("--json", *nav_json, "one JSON object per packet");
      nav->callback([run, nav_file, nav_json] {
        *run = [=] { return decode_navdata(*nav_file, *nav_json); };
      });

      auto* vid =
          ardrone->add_subcommand("decode-video", "Decode a raw TCP video capture (PaVE + H.264)");
      auto vid_file = std::make_shared<std::string>();
      auto vid_out = std::make_shared<std::string>();
      auto vid_json = std::make_shared<bool>(false);
      vid->add_option("file", *vid_file,
                      "the bytes received on TCP 5555, or a recording folder (arrival times)")
          ->required();
      vid->add_option("--out", *vid_out, "folder for one PNG per decoded picture")->required();
      vid->add_flag("--json", *vid_json, "one JSON object per PaVE frame");
      vid->callback([run, vid_file, vid_out, vid_json] {
        *run = [=] { return decode_video(*vid_file, *vid_out, *vid_json); };
      });
    }};

}  // namespace
}  // namespace alight::cli
