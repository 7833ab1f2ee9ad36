#include "alight/ardrone/flight_recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>

namespace alight::ardrone {

namespace fs = std::filesystem;

struct FlightRecorder::Files {
  std::ofstream navdata, video, video_chunks, at;
  bool closed = false;
};

FlightRecorder::FlightRecorder(std::string dir) : dir_(std::move(dir)), files_(new Files) {}
FlightRecorder::~FlightRecorder() { close(); }

Result<std::unique_ptr<FlightRecorder>> FlightRecorder::open(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    return make_error(fmt::format("{}: cannot create the recording folder{}", dir,
                                  ec ? ": " + ec.message() : ""));
  std::unique_ptr<FlightRecorder> r(new FlightRecorder(dir));
  const auto path = [&](const char* name) { return (fs::path(dir) / name).string(); };
  Files& f = *r->files_;
  f.navdata.open(path(recording_files::kNavdata), std::ios::binary | std::ios::trunc);
  f.video.open(path(recording_files::kVideo), std::ios::binary | std::ios::trunc);
  f.video_chunks.open(path(recording_files::kVideoChunks), std::ios::trunc);
  f.at.open(path(recording_files::kAtCommands), std::ios::binary | std::ios::trunc);
  if (!f.navdata || !f.video || !f.video_chunks || !f.at)
    return make_error(fmt::format("{}: cannot write the recording files", dir));
  const auto header = navdata_recording_header();
  f.navdata.write(reinterpret_cast<const char*>(header.data()),
                  static_cast<std::streamsize>(header.size()));
  f.video_chunks << "t_arrival_ns,offset,bytes\n";
  f.at << "t_sent_ns,datagram\n";
  return r;
}

void FlightRecorder::navdata(TimeNs t_arrival_ns, std::span<const std::uint8_t> datagram) {
  if (datagram.size() > kNavdataRecordMaxBytes) datagram = datagram.first(kNavdataRecordMaxBytes);
  const auto rec = encode_navdata_record(t_arrival_ns, datagram);
  std::lock_guard lock(navdata_mutex_);
  if (files_->closed) return;
  files_->navdata.write(reinterpret_cast<const char*>(rec.data()),
                        static_cast<std::streamsize>(rec.size()));
  if (!files_->navdata) stats_.write_error = true;
  ++stats_.navdata_packets;
  stats_.navdata_bytes += datagram.size();
}

void FlightRecorder::video(TimeNs t_arrival_ns, std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return;
  std::lock_guard lock(video_mutex_);
  if (files_->closed) return;
  files_->video.write(reinterpret_cast<const char*>(bytes.data()),
                      static_cast<std::streamsize>(bytes.size()));
  files_->video_chunks << t_arrival_ns << ',' << stats_.video_bytes << ',' << bytes.size() << '\n';
  if (!files_->video || !files_->video_chunks) stats_.write_error = true;
  ++stats_.video_chunks;
  stats_.video_bytes += bytes.size();
}

void FlightRecorder::at(TimeNs t_sent_ns, std::string_view datagram) {
  const std::string line = fmt::format("{},{}\n", t_sent_ns, escape_at_datagram(datagram));
  std::lock_guard lock(at_mutex_);
  if (files_->closed) return;
  files_->at << line;
  if (!files_->at) stats_.write_error = true;
  ++stats_.at_datagrams;
}

void FlightRecorder::close() {
  std::scoped_lock lock(navdata_mutex_, video_mutex_, at_mutex_);
  if (files_->closed) return;
  files_->closed = true;
  for (std::ofstream* f : {&files_->navdata, &files_->video, &files_->video_chunks, &files_->at}) {
    f->flush();
    if (!*f) stats_.write_error = true;
    f->close();
  }
}

RawLinkTap FlightRecorder::tap() {
  RawLinkTap t;
  t.navdata = [this](TimeNs t_ns, std::span<const std::uint8_t> b) { navdata(t_ns, b); };
  t.video = [this](TimeNs t_ns, std::span<const std::uint8_t> b) { video(t_ns, b); };
  t.at = [this](TimeNs t_ns, std::string_view d) { at(t_ns, d); };
  return t;
}

RecorderStats FlightRecorder::stats() const {
  std::scoped_lock lock(navdata_mutex_, video_mutex_, at_mutex_);
  return stats_;
}

std::string escape_at_datagram(std::string_view datagram) {
  std::string out;
  out.reserve(datagram.size() + 8);
  for (const char c : datagram) {
    if (c == '\r') {
      out += "\\r";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\\') {
      out += "\\\\";
    } else {
      out += c;
    }
  }
  return out;
}

std::string unescape_at_datagram(std::string_view field) {
  std::string out;
  out.reserve(field.size());
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field[i] == '\\' && i + 1 < field.size()) {
      const char n = field[++i];
      out += n == 'r' ? '\r' : n == 'n' ? '\n' : n;
    } else {
      out += field[i];
    }
  }
  return out;
}

namespace {

template <typename T>
bool parse_int(std::string_view s, T* out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size();
}

Result<std::string> read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return make_error(fmt::format("{}: cannot open", p.string()));
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Calls f(line, line_number) for every line after the header; stops at the first error.
template <typename F>
Status for_each_data_line(std::string_view text, const std::string& origin,
                          std::string_view header, F&& f) {
  std::size_t line_no = 0, pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != header)
        return make_error(fmt::format("{}: line 1: expected the header '{}'", origin, header));
      continue;
    }
    if (line.empty()) continue;
    if (auto s = f(line, line_no); !s) return s;
  }
  if (line_no == 0) return make_error(fmt::format("{}: empty file (no header)", origin));
  return Ok{};
}

}  // namespace

Result<std::vector<VideoChunk>> parse_video_chunks(std::string_view csv, std::uint64_t stream_bytes,
                                                   const std::string& origin) {
  std::vector<VideoChunk> out;
  std::uint64_t expected_offset = 0;
  auto st = for_each_data_line(
      csv, origin, "t_arrival_ns,offset,bytes", [&](std::string_view line, std::size_t n) -> Status {
        const auto c1 = line.find(',');
        const auto c2 = c1 == std::string_view::npos ? c1 : line.find(',', c1 + 1);
        VideoChunk c;
        if (c2 == std::string_view::npos || !parse_int(line.substr(0, c1), &c.t_arrival_ns) ||
            !parse_int(line.substr(c1 + 1, c2 - c1 - 1), &c.offset) ||
            !parse_int(line.substr(c2 + 1), &c.bytes))
          return make_error(
              fmt::format("{}: line {}: expected t_arrival_ns,offset,bytes", origin, n));
        if (c.offset != expected_offset || c.bytes == 0)
          return make_error(fmt::format("{}: line {}: chunk at offset {} ({} bytes), expected {}",
                                        origin, n, c.offset, c.bytes, expected_offset));
        expected_offset += c.bytes;
        out.push_back(c);
        return Ok{};
      });
  if (!st) return make_error(st.error());
  if (expected_offset != stream_bytes)
    return make_error(fmt::format("{}: the chunks cover {} bytes, the video stream has {}", origin,
                                  expected_offset, stream_bytes));
  return out;
}

bool is_flight_recording_dir(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / recording_files::kNavdata, ec);
}

Result<FlightRecording> load_flight_recording(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return make_error(fmt::format("{}: no such folder", dir));
  const fs::path root(dir);
  FlightRecording rec;

  const fs::path nav_path = root / recording_files::kNavdata;
  if (!fs::is_regular_file(nav_path, ec))
    return make_error(fmt::format("{}: not a recording (no {})", dir, recording_files::kNavdata));
  auto nav_text = read_text(nav_path);
  if (!nav_text) return make_error(nav_text.error());
  auto nav = parse_navdata_recording(std::span(
      reinterpret_cast<const std::uint8_t*>(nav_text->data()), nav_text->size()));
  if (!nav) return make_error(fmt::format("{}: {}", nav_path.string(), nav.error()));
  rec.navdata = std::move(*nav);

  const fs::path video_path = root / recording_files::kVideo;
  const fs::path chunks_path = root / recording_files::kVideoChunks;
  if (fs::is_regular_file(video_path, ec)) {
    auto video = read_text(video_path);
    if (!video) return make_error(video.error());
    rec.video.assign(video->begin(), video->end());
    auto chunks_text = read_text(chunks_path);
    if (!chunks_text) return make_error(chunks_text.error());
    auto chunks = parse_video_chunks(*chunks_text, rec.video.size(), chunks_path.string());
    if (!chunks) return make_error(chunks.error());
    rec.video_chunks = std::move(*chunks);
  }

  const fs::path at_path = root / recording_files::kAtCommands;
  if (fs::is_regular_file(at_path, ec)) {
    auto at_text = read_text(at_path);
    if (!at_text) return make_error(at_text.error());
    auto st = for_each_data_line(
        *at_text, at_path.string(), "t_sent_ns,datagram",
        [&](std::string_view line, std::size_t n) -> Status {
          const auto comma = line.find(',');
          AtDatagram d;
          if (comma == std::string_view::npos || !parse_int(line.substr(0, comma), &d.t_sent_ns))
            return make_error(
                fmt::format("{}: line {}: expected t_sent_ns,datagram", at_path.string(), n));
          d.text = unescape_at_datagram(line.substr(comma + 1));
          rec.at.push_back(std::move(d));
          return Ok{};
        });
    if (!st) return make_error(st.error());
  }
  return rec;
}

Result<ReplayStats> replay_flight_recording(const FlightRecording& rec, const ReplayParams& params,
                                            const ReplaySink& sink) {
  std::unique_ptr<H264Decoder> h264;
  if (params.decode_video && !rec.video_chunks.empty()) {
    auto d = H264Decoder::create({params.picture_format, true});
    if (!d) return make_error(d.error());
    h264 = std::move(*d);
  }
  InputDecoder decoder(params.decoder);
  PaveParser pave;
  AtParser at_parser;
  ReplayStats stats;

  // Merge the three streams by time; ties: AT (0), navdata (1), video (2), then file order.
  struct Event {
    TimeNs t_ns;
    int kind;
    std::size_t index;
  };
  std::vector<Event> events;
  events.reserve(rec.at.size() + rec.navdata.size() + rec.video_chunks.size());
  for (std::size_t i = 0; i < rec.at.size(); ++i) events.push_back({rec.at[i].t_sent_ns, 0, i});
  for (std::size_t i = 0; i < rec.navdata.size(); ++i)
    events.push_back({rec.navdata[i].t_arrival_ns, 1, i});
  if (params.decode_video)
    for (std::size_t i = 0; i < rec.video_chunks.size(); ++i)
      events.push_back({rec.video_chunks[i].t_arrival_ns, 2, i});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.kind < b.kind;
  });

  for (const Event& e : events) {
    if (e.kind == 0) {
      const AtDatagram& d = rec.at[e.index];
      decoder.on_at_sent(d.text, d.t_sent_ns);
      ++stats.at_datagrams;
      if (sink.at_command)
        for (const auto& c : at_parser.parse(d.text)) sink.at_command(c, d.t_sent_ns);
    } else if (e.kind == 1) {
      const NavdataRecord& r = rec.navdata[e.index];
      ++stats.navdata_records;
      auto n = decoder.on_navdata(r.bytes, r.t_arrival_ns);
      if (n && sink.navdata) sink.navdata(*n, r.t_arrival_ns);
    } else {
      const VideoChunk& c = rec.video_chunks[e.index];
      if (c.offset > rec.video.size() || c.bytes > rec.video.size() - c.offset) continue;
      ++stats.video_chunks;
      pave.push(std::span(rec.video).subspan(c.offset, c.bytes));
      while (auto f = pave.next()) {
        auto frames = decoder.on_video_frame(f->header, h264->decode(f->payload), c.t_arrival_ns);
        if (sink.frame)
          for (auto& v : frames) sink.frame(std::move(v));
      }
    }
  }
  stats.decoder = decoder.stats();
  stats.pave = pave.stats();
  if (h264) stats.h264 = h264->stats();
  return stats;
}

}  // namespace alight::ardrone
