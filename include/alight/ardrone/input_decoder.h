#pragma once
// What arrived from the drone, turned into time-stamped Drone inputs; pure (every time is given).
// The driver feeds it live from its threads; `alight ardrone export` feeds it a recording
// (flight_recording.h) in arrival order, so an offline replay stamps every message exactly as the
// live driver did.
//
// - navdata bytes -> NavdataReceiver (checksum, stale/duplicate sequence numbers) -> capture time
//   from the drone's time option through the navdata LinkClock (demo mode has no time option:
//   arrival minus the last estimated delay, or the prior) -> NavdataMessage (packets with a demo
//   option; bootstrap packets only carry the state).
// - the AT datagrams the ground station sent -> the CONFIG in flight: its first send and the
//   packet that acknowledges it (state bit 6 rising) bound the navdata clock from below (a round
//   trip); a CONFIG video:video_channel that changes the camera starts a switch.
// - PaVE frames with their decoded pictures -> capture time from the PaVE timestamp (ms) mapped
//   through the navdata clock when it agrees with the arrival (same drone clock, delay within
//   0-1 s), else through the video LinkClock; the camera label: the old camera's for frames
//   captured before the switch's CONFIG first went out; nothing for frames captured after it
//   until the ack arrives (the new picture can overtake the ack), then nothing until the first
//   IDR frame captured after the ack (the drone restarts its encoder), which starts the new
//   camera's label. Without an ack or an IDR, the label changes 3 s after the send or the ack.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "alight/ardrone/at_command.h"
#include "alight/ardrone/link_clock.h"
#include "alight/ardrone/navdata.h"
#include "alight/ardrone/pave.h"
#include "alight/drone/messages.h"

namespace alight::ardrone {

struct InputDecoderParams {
  CameraId initial_camera = CameraId::kFront;     ///< what the stream shows at the start
  TimeNs navdata_prior_delay_ns = 10 * kNsPerMs;  ///< one-way, before a round trip was measured
  TimeNs video_prior_delay_ns = 60 * kNsPerMs;    ///< encoding + link, when the clocks disagree
  TimeNs switch_give_up_ns = 3 * kNsPerSecond;    ///< no ack / no IDR after a switch: go on anyway
};

struct InputDecoderStats {
  NavdataReceiverStats navdata;
  std::uint64_t frames_delivered = 0;
  std::uint64_t frames_dropped = 0;  ///< between a camera switch's CONFIG and the next IDR
  double navdata_delay_ms = 0.0;     ///< last estimated capture -> arrival
  double video_delay_ms = 0.0;
  bool navdata_round_trip = false;  ///< the navdata clock has a round-trip bound
  std::uint32_t last_state_bits = 0;
};

/// One accepted navdata packet.
struct DecodedNavdata {
  NavdataPacket packet;
  TimeNs t_capture_ns = 0;
  std::optional<NavdataMessage> message;  ///< packets with the demo option
};

class InputDecoder {
 public:
  explicit InputDecoder(InputDecoderParams params = {});

  /// An AT datagram the ground station sent at t_sent_ns.
  void on_at_sent(std::string_view datagram, TimeNs t_sent_ns);
  /// A navdata datagram from the drone's address; nullopt when the receiver rejected it.
  std::optional<DecodedNavdata> on_navdata(std::span<const std::uint8_t> bytes,
                                           TimeNs t_arrival_ns);
  /// A PaVE frame that arrived complete at t_arrival_ns, with the pictures its payload decoded
  /// to (moved into the frames). Empty while a camera switch waits for its IDR frame.
  std::vector<VideoFrame> on_video_frame(const PaveHeader& header, std::vector<cv::Mat> pictures,
                                         TimeNs t_arrival_ns);

  /// The camera the ground station last asked for (through CONFIG video:video_channel).
  CameraId requested_camera() const { return requested_camera_; }
  /// The camera the delivered frames are labelled with.
  CameraId streaming_camera() const { return streaming_camera_; }
  const LinkClock& navdata_clock() const { return navdata_clock_; }
  InputDecoderStats stats() const;

 private:
  enum class SwitchPhase { kIdle, kAwaitAck, kAwaitIdr };

  InputDecoderParams params_;
  AtParser at_parser_;
  NavdataReceiver receiver_;
  LinkClock navdata_clock_, video_clock_;
  InputDecoderStats stats_;
  std::uint32_t last_state_bits_ = 0;
  std::optional<TimeNs> config_sent_ns_;  ///< first send of the CONFIG in flight
  std::string config_in_flight_;          ///< "key=value"
  CameraId requested_camera_, streaming_camera_;
  SwitchPhase switch_phase_ = SwitchPhase::kIdle;
  TimeNs switch_sent_ns_ = 0;         ///< first send of the switch's CONFIG (ground clock)
  TimeNs switch_ack_capture_ns_ = 0;  ///< capture time of the packet that acknowledged a switch
};

/// The value of CONFIG video:video_channel for a camera ("0" front, "1" bottom).
const char* video_channel_value(CameraId id);
constexpr const char* kVideoChannelKey = "video:video_channel";

}  // namespace alight::ardrone
