#pragma once
// The AR.Drone 2.0 driver: a real drone (or the emulator, `alight sim-ardrone`) behind the Drone
// interface, over the standard ports (ardrone2.md): UDP 5556 AT commands, UDP 5554 navdata,
// TCP 5555 PaVE/H.264 video.
//
// Threads: the command thread ticks the AtScheduler every command_period (<= 30 ms) and sends
// its datagrams; the navdata thread receives, verifies (NavdataReceiver) and time-stamps
// navdata; the video thread reads the TCP stream (PaveParser), decodes it (H264Decoder) and
// time-stamps the pictures. spin() hands over what arrived. The safety rules are AtScheduler's:
// no take-off bit without takeoff(), hover after 250 ms of navdata silence, land after 2 s
// (latched). The destructor lands and joins the threads.
//
// Clock. This driver is the one place in alight that reads a clock: now_ns() is
// std::chrono::steady_clock since the driver was created (monotonic, ns). Every message's
// t_arrival_ns is read on that clock when its last byte was received; t_capture_ns is
// estimated by LinkClock (link_clock.h) from the drone's own time stamps: navdata from the time
// option (full mode) against the arrivals, bounded from below by the CONFIG/ack round trips;
// video from the PaVE timestamp (ms) mapped through the navdata clock when it agrees with the
// arrival (same drone clock, delay within 0-1 s), else through its own lower envelope minus a
// prior video delay. Demo-mode navdata has no time option: arrival minus the last estimated
// navdata delay (or the prior).
//
// Camera switching: select_camera() queues CONFIG video:video_channel. The PaVE header does not
// say which camera a frame comes from; frames keep the old camera's label until the CONFIG is
// acknowledged, frames after the ack are dropped until the first IDR frame captured after it
// (the drone restarts its encoder on a switch), which starts the new camera's label.
//
// Packets from any address other than the drone's are ignored (counted).
//
// Multiconfig: with config_ids set, the driver first selects that session, profile and
// application (CONFIG custom:session_id / profile_id / application_id) and sends AT*CONFIG_IDS
// before every CONFIG, as a drone in multiconfig mode requires.
//
// Recording: a RawLinkTap sees every navdata datagram from the drone, every chunk of TCP video
// bytes and every AT datagram sent, with their times, before any parsing
// (`alight ardrone record`; InputDecoder replays them offline).

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "alight/ardrone/at_scheduler.h"
#include "alight/ardrone/h264.h"
#include "alight/ardrone/input_decoder.h"
#include "alight/ardrone/link_clock.h"
#include "alight/ardrone/navdata.h"
#include "alight/ardrone/net.h"
#include "alight/ardrone/pave.h"
#include "alight/drone/drone.h"

namespace alight::ardrone {

/// Where the drone is. Ports: navdata base+4, video base+5, AT commands base+6 (the real drone:
/// base 5550).
struct DroneAddress {
  std::string host = "192.168.1.1";
  int port_base = 5550;
  int navdata_port() const { return port_base + 4; }
  int video_port() const { return port_base + 5; }
  int at_port() const { return port_base + 6; }
  std::string to_url() const;
};

/// Parses `ardrone://HOST[:PORTBASE]` (PORTBASE default 5550). Errors name the URL.
Result<DroneAddress> parse_drone_url(std::string_view url);

/// Raw traffic, for recordings. Each function is called from one driver thread only (navdata,
/// video, command thread respectively), outside the driver's lock; keep them quick.
struct RawLinkTap {
  std::function<void(TimeNs t_arrival_ns, std::span<const std::uint8_t> datagram)> navdata;
  std::function<void(TimeNs t_arrival_ns, std::span<const std::uint8_t> bytes)> video;
  std::function<void(TimeNs t_sent_ns, std::string_view datagram)> at;
};

struct DriverParams {
  DroneAddress address;
  AtSchedulerParams scheduler;
  TimeNs command_period_ns = 20 * kNsPerMs;      ///< AT tick (the drone wants <= 30 ms)
  TimeNs connect_timeout_ns = 3 * kNsPerSecond;  ///< no navdata by then: connect() fails
  TimeNs handshake_resend_ns = 500 * kNsPerMs;   ///< resend the 4 navdata bytes while silent
  TimeNs link_lost_after_ns = 1 * kNsPerSecond;  ///< navdata silence reported as link loss
  bool full_navdata = true;                    ///< general:navdata_demo FALSE (200 Hz, time option)
  CameraId initial_camera = CameraId::kFront;  ///< sent as video:video_channel at start
  bool video = true;                           ///< connect TCP video
  PictureFormat picture_format = PictureFormat::kGray;
  TimeNs navdata_prior_delay_ns = 10 * kNsPerMs;  ///< one-way, before a round trip was measured
  TimeNs video_prior_delay_ns = 60 * kNsPerMs;    ///< encoding + link, when the clocks disagree
  std::size_t max_pending_frames = 30;            ///< frames kept between spins (oldest dropped)
  ConfigIds config_ids;  ///< multiconfig session/profile/application; empty session: plain CONFIG
  RawLinkTap tap;        ///< raw traffic for recordings (empty functions: none)
  std::string validate() const;
};

struct DriverStats {
  NavdataReceiverStats navdata;
  PaveStats pave;
  H264DecoderStats decoder;
  std::uint64_t foreign_packets = 0;  ///< from addresses other than the drone's
  std::uint64_t at_datagrams_sent = 0;
  std::uint64_t frames_delivered = 0;
  std::uint64_t frames_dropped = 0;  ///< around camera switches, or not collected in time
  std::uint64_t video_connections = 0;
  double navdata_delay_ms = 0.0;  ///< last estimated capture -> arrival
  double video_delay_ms = 0.0;
  bool navdata_round_trip = false;  ///< the navdata clock has a round-trip bound
  std::uint32_t last_state_bits = 0;
};

class ArdroneDrone final : public Drone {
 public:
  /// Opens the sockets, sends the navdata handshake, starts the threads and waits for the first
  /// navdata. Error (one line) when the drone does not answer within connect_timeout.
  static Result<std::unique_ptr<ArdroneDrone>> connect(DriverParams params);
  /// Lands (REF without the take-off bit for a few ticks) and stops the threads.
  ~ArdroneDrone() override;

  TimeNs now_ns() const override;
  void set_command(const DroneCommand& u) override;
  void takeoff() override;
  void land() override;
  void emergency() override;
  void select_camera(CameraId id) override;
  CameraId selected_camera() const override;
  /// Sleeps until the previous spin's target + dt (a steady period; never before now) and
  /// returns what arrived meanwhile.
  DroneInputs spin(TimeNs dt_ns) override;

  LinkState link_state() const;
  DriverStats stats() const;
  const DriverParams& params() const { return params_; }

 private:
  explicit ArdroneDrone(DriverParams params);
  Status open();
  void command_loop();
  void navdata_loop();
  void video_loop();
  void handle_navdata(std::span<const std::uint8_t> bytes, TimeNs t_arrival_ns);
  void handle_video_frame(const PaveFrame& f, TimeNs t_arrival_ns, H264Decoder& decoder);
  void stop_threads();

  DriverParams params_;
  const std::chrono::steady_clock::time_point t0_;
  net::Endpoint at_remote_, navdata_remote_, video_remote_;
  net::Socket at_socket_, navdata_socket_;
  std::atomic<bool> running_{false};
  std::thread command_thread_, navdata_thread_, video_thread_;

  mutable std::mutex mutex_;  // guards everything below
  AtScheduler scheduler_;
  InputDecoder decoder_;  // receiver, link clocks, CONFIG round trips, camera labels
  std::vector<NavdataMessage> pending_navdata_;
  std::vector<VideoFrame> pending_frames_;
  DriverStats stats_;
  std::optional<TimeNs> first_navdata_ns_, last_navdata_ns_;
  CameraId requested_camera_;
  TimeNs next_spin_target_ns_ = -1;
};

}  // namespace alight::ardrone
