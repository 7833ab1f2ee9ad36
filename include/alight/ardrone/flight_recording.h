#pragma once
// A raw recording of an AR.Drone 2.0 link (`alight ardrone record`): everything the ground
// station received and sent, with its times on the ground station's monotonic clock, before
// any parsing, so that a flight can be decoded again offline with newer code. A folder:
//
//   DIR/navdata.alnavrec   every navdata datagram from the drone's address with its arrival
//                          time (the ALNAVREC format of capture.h)
//   DIR/video.pave         the TCP video bytes as received, connections back to back (a PaVE
//                          stream: `alight ardrone decode-video` reads it as it is)
//   DIR/video_chunks.csv   t_arrival_ns,offset,bytes: one line per read from the socket
//                          (offset into video.pave)
//   DIR/at_commands.csv    t_sent_ns,datagram: every AT datagram sent; in the datagram a CR is
//                          written \r, a LF \n and a backslash \\ (one line per datagram)
//   DIR/meta.json          written by the CLI: drone, camera, navdata mode, start, counters
//
// replay_flight_recording() merges the three streams by time and feeds them through the same
// InputDecoder as the live driver, so the replayed messages carry the live time stamps.

#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "alight/ardrone/at_command.h"
#include "alight/ardrone/capture.h"
#include "alight/ardrone/driver.h"
#include "alight/ardrone/h264.h"
#include "alight/ardrone/input_decoder.h"
#include "alight/ardrone/pave.h"

namespace alight::ardrone {

namespace recording_files {
constexpr const char* kNavdata = "navdata.alnavrec";
constexpr const char* kVideo = "video.pave";
constexpr const char* kVideoChunks = "video_chunks.csv";
constexpr const char* kAtCommands = "at_commands.csv";
constexpr const char* kMeta = "meta.json";
}  // namespace recording_files

struct RecorderStats {
  std::uint64_t navdata_packets = 0, navdata_bytes = 0;
  std::uint64_t video_chunks = 0, video_bytes = 0;
  std::uint64_t at_datagrams = 0;
  bool write_error = false;  ///< a write failed (disk full?); the files may be incomplete
};

/// Writes a recording folder. Thread-safe: the driver's threads call the three streams
/// concurrently (tap()).
class FlightRecorder {
 public:
  /// Creates DIR and the stream files (overwriting earlier ones); one-line error otherwise.
  static Result<std::unique_ptr<FlightRecorder>> open(const std::string& dir);
  ~FlightRecorder();

  void navdata(TimeNs t_arrival_ns, std::span<const std::uint8_t> datagram);
  void video(TimeNs t_arrival_ns, std::span<const std::uint8_t> bytes);
  void at(TimeNs t_sent_ns, std::string_view datagram);
  /// Flushes and closes the files; later calls are ignored.
  void close();

  /// The driver tap writing into this recorder (which must outlive the driver).
  RawLinkTap tap();
  RecorderStats stats() const;
  const std::string& dir() const { return dir_; }

 private:
  struct Files;
  explicit FlightRecorder(std::string dir);
  std::string dir_;
  std::unique_ptr<Files> files_;
  mutable std::mutex navdata_mutex_, video_mutex_, at_mutex_;
  RecorderStats stats_;
};

struct VideoChunk {
  TimeNs t_arrival_ns = 0;
  std::uint64_t offset = 0;
  std::uint64_t bytes = 0;
};

struct AtDatagram {
  TimeNs t_sent_ns = 0;
  std::string text;
};

struct FlightRecording {
  std::vector<NavdataRecord> navdata;
  std::vector<std::uint8_t> video;  ///< the whole TCP stream
  std::vector<VideoChunk> video_chunks;
  std::vector<AtDatagram> at;
};

/// True when `dir` is a folder holding navdata.alnavrec.
bool is_flight_recording_dir(const std::string& dir);
/// Reads a recording folder. navdata.alnavrec is required; the video and AT files are optional
/// (empty when absent). Errors name the file and the line or record.
Result<FlightRecording> load_flight_recording(const std::string& dir);

/// AT datagram <-> one CSV field (CR, LF and backslash escaped).
std::string escape_at_datagram(std::string_view datagram);
std::string unescape_at_datagram(std::string_view field);

/// Parses video_chunks.csv text; chunks must be contiguous from offset 0 and, when
/// stream_bytes is given, cover exactly that many bytes.
Result<std::vector<VideoChunk>> parse_video_chunks(std::string_view csv, std::uint64_t stream_bytes,
                                                   const std::string& origin);

struct ReplayParams {
  InputDecoderParams decoder;  ///< initial_camera: the recording's (meta.json)
  PictureFormat picture_format = PictureFormat::kGray;
  bool decode_video = true;  ///< false: navdata and AT only
};

struct ReplaySink {
  std::function<void(const DecodedNavdata&, TimeNs t_arrival_ns)> navdata;
  std::function<void(VideoFrame)> frame;
  /// Every command of every AT datagram, with the datagram's send time.
  std::function<void(const AtCommand&, TimeNs t_sent_ns)> at_command;
};

struct ReplayStats {
  InputDecoderStats decoder;
  PaveStats pave;
  H264DecoderStats h264;
  std::uint64_t navdata_records = 0, at_datagrams = 0, video_chunks = 0;
};

/// Feeds the recording through InputDecoder (and H.264 decoding) in time order (ties: AT before
/// navdata before video, each stream in file order). Fails only when no H.264 decoder exists.
Result<ReplayStats> replay_flight_recording(const FlightRecording& rec, const ReplayParams& params,
                                            const ReplaySink& sink);

}  // namespace alight::ardrone
