#pragma once
// A protocol-exact AR.Drone 2.0 on the network: the Simulator run in real time behind the
// drone's own ports (ardrone2.md), so that the driver, or an unmodified third-party client,
// can fly it over real sockets (`alight sim-ardrone`).
//
// - UDP base+6 (5556): AT commands, parsed with AtParser; commands with a sequence number not
//   above the last one are dropped as the drone does (1 restarts the count). REF take-off
//   (rising edge of bit 9, when landed), land (bit 9 clear while airborne), emergency (rising
//   edge of bit 8); PCMD / PCMD_MAG; CONFIG (sets the command-ack state bit 6 until AT*CTRL=5),
//   including video:video_channel (0 front, 1 bottom) and general:navdata_demo; COMWDG clears
//   the com-watchdog state bit (30), which otherwise stays set once the simulator raised it
//   (250 ms without a command); FTRIM accepted. Multiconfig as the SDK describes it: CONFIG custom:session_id (then profile_id,
//   application_id), preceded by CONFIG_IDS naming the new ids, selects a session; once one is
//   selected, a CONFIG is applied (and acknowledged) only when the CONFIG_IDS just before it
//   names the current ids, else ignored (counted in configs_ignored).
// - UDP base+4 (5554): any datagram (the SDK sends 4 bytes) makes its sender the navdata client.
//   Until general:navdata_demo is set the drone is in bootstrap mode (state bit 11, packets
//   with the state only, 15 Hz); demo mode (TRUE): demo option at 15 Hz, state bit 10; full mode
//   (FALSE): every simulated sample (200 Hz) with the demo, time and phys measures options. Every
//   packet ends with the checksum option. State bits from the simulator (flying 0, low battery
//   15, com watchdog 30 after 250 ms without a command, latched, emergency 31) plus ack, demo,
//   bootstrap.
// - TCP base+5 (5555): one client at a time gets the active camera as H.264 (libx264 baseline,
//   an IDR on connect and on every camera switch) in 64-byte PaVE frames; the PaVE timestamp is
//   the capture time on the drone clock (ms), the same clock as the navdata time option.
//
// The drone clock is simulated time, which the emulator keeps level with its steady clock (it
// falls behind only when the machine cannot render in real time; max_lag_ms says by how much).
// The link is real here, so the simulator's own link delays are set to zero; --latency adds a
// delay to everything the emulator sends, --loss drops navdata packets at random.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>

#include "alight/ardrone/at_command.h"
#include "alight/ardrone/h264.h"
#include "alight/ardrone/net.h"
#include "alight/sim/simulator.h"

namespace alight::ardrone {

struct EmulatorParams {
  std::string bind_address = "127.0.0.1";
  int port_base = 5550;        ///< navdata base+4, video base+5, AT base+6
  double navdata_loss = 0.0;   ///< probability of dropping each navdata packet, [0, 1)
  double latency_ms = 0.0;     ///< extra delay of every packet and frame sent
  std::uint64_t seed = 1;      ///< the loss process
  double demo_rate_hz = 15.0;  ///< demo and bootstrap navdata rate
  H264EncoderParams video;     ///< 640x360, 30 fps, baseline
  std::string validate() const;
};

struct EmulatorStats {
  std::uint64_t navdata_sent = 0, navdata_dropped = 0;
  std::uint64_t at_datagrams = 0, at_commands = 0, at_errors = 0, at_stale = 0;
  std::uint64_t configs = 0;
  std::uint64_t configs_ignored = 0;  ///< multiconfig: no or wrong CONFIG_IDS before them
  std::string session_id;             ///< the selected multiconfig session (empty: none)
  std::uint64_t comwdg = 0;           ///< AT*COMWDG received
  std::uint64_t frames_sent = 0, frames_skipped = 0;  ///< skipped: the encoder fell behind
  std::uint64_t video_clients = 0;
  double sim_time_s = 0.0;
  double max_lag_ms = 0.0;  ///< how far simulated time fell behind the steady clock
  bool navdata_client = false;
  bool demo_mode = false, bootstrap = true;
};

class ArdroneEmulator {
 public:
  /// Binds the three ports (an error names the one that is taken) and sets up the simulator
  /// (its link delays zeroed) and the encoder. Nothing runs before start().
  static Result<std::unique_ptr<ArdroneEmulator>> create(EmulatorParams params, SimParams sim,
                                                         CameraInfo front, CameraInfo bottom,
                                                         std::shared_ptr<SceneImager> imager);
  ~ArdroneEmulator();
  ArdroneEmulator(const ArdroneEmulator&) = delete;
  ArdroneEmulator& operator=(const ArdroneEmulator&) = delete;

  /// Starts the real-time simulation and the video thread. Callbacks must be set before.
  void start();
  /// Stops and joins (also in the destructor); the sockets close, as if the drone died.
  void stop();

  EmulatorStats stats() const;
  int port_base() const { return params_.port_base; }

  /// On the simulation thread: the simulated flight state changed (truth, for logs).
  std::function<void(FlightState from, FlightState to, const Simulator& sim)> on_flight_state;
  /// On any emulator thread: one line worth logging (clients, configuration).
  std::function<void(const std::string&)> on_log;

 private:
  ArdroneEmulator(EmulatorParams params, std::unique_ptr<Simulator> sim,
                  std::unique_ptr<H264Encoder> encoder);
  struct PendingPacket {
    TimeNs due_ns;
    std::vector<std::uint8_t> bytes;
  };
  struct PendingFrame {
    TimeNs t_capture_ns;
    CameraId camera;
    cv::Mat image;
  };

  TimeNs now_ns() const;
  void sim_loop();
  void video_loop();
  void handle_at(const AtCommand& c);
  void handle_config(const std::string& key, const std::string& value);
  void emit_navdata(const NavdataMessage& m);
  void log(const std::string& line) const;

  EmulatorParams params_;
  std::unique_ptr<Simulator> sim_;
  std::unique_ptr<H264Encoder> encoder_;
  net::Socket at_socket_, navdata_socket_, video_listen_;
  std::chrono::steady_clock::time_point t0_;
  std::atomic<bool> running_{false};
  std::thread sim_thread_, video_thread_;

  // Simulation thread only.
  AtParser parser_;
  std::mt19937_64 rng_;
  std::optional<net::Endpoint> navdata_client_;
  std::deque<PendingPacket> navdata_queue_;
  std::uint32_t navdata_sequence_ = 0;
  std::optional<std::uint32_t> last_at_sequence_;
  bool ref_takeoff_ = false, ref_emergency_ = false, land_sent_ = false;
  bool ack_ = false;
  bool com_watchdog_latched_ = false;  // state bit 30: set by the simulator, cleared by COMWDG
  ConfigIdsCommand active_ids_;                   // multiconfig: session empty = not in use
  std::optional<ConfigIdsCommand> preceding_ids_;  // the CONFIG_IDS just before the next CONFIG
  TimeNs last_slow_navdata_ns_ = -kNsPerSecond;
  FlightState flight_state_ = FlightState::kLanded;

  mutable std::mutex mutex_;  // guards stats_, frames_, mode flags read by stats()
  std::condition_variable frames_cv_;
  std::deque<PendingFrame> frames_;
  EmulatorStats stats_;
};

}  // namespace alight::ardrone
