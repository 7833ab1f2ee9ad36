#include "alight/ardrone_sim/emulator.h"

#include <fmt/format.h>

#include <utility>

#include "alight/ardrone/navdata.h"
#include "alight/ardrone/pave.h"

namespace alight::ardrone {
namespace {

constexpr TimeNs kMaxStepsPerLoop = 40;  // keep the network served while catching up

bool is_airborne(FlightState s) {
  return s == FlightState::kTakingOff || s == FlightState::kFlying || s == FlightState::kHovering;
}
bool is_true(const std::string& v) { return v == "TRUE" || v == "true" || v == "1"; }

}  // namespace

std::string EmulatorParams::validate() const {
  if (port_base < 1 || port_base > 65535 - 6) return "port base must be in 1..65529";
  if (!(navdata_loss >= 0.0 && navdata_loss < 1.0)) return "navdata loss must be in [0, 1)";
  if (!(latency_ms >= 0.0 && latency_ms <= 10000.0)) return "latency must be in [0, 10000] ms";
  if (!(demo_rate_hz > 0.0 && demo_rate_hz <= 200.0)) return "demo rate must be in (0, 200] Hz";
  return video.validate();
}

ArdroneEmulator::ArdroneEmulator(EmulatorParams params, std::unique_ptr<Simulator> sim,
                                 std::unique_ptr<H264Encoder> encoder)
    : params_(std::move(params)),
      sim_(std::move(sim)),
      encoder_(std::move(encoder)),
      t0_(std::chrono::steady_clock::now()),
      rng_(params_.seed) {}

Result<std::unique_ptr<ArdroneEmulator>> ArdroneEmulator::create(
    EmulatorParams params, SimParams sim, CameraInfo front, CameraInfo bottom,
    std::shared_ptr<SceneImager> imager) {
  if (auto e = params.validate(); !e.empty()) return make_error("emulator: " + e);
  // The link is real: no simulated transport delays (the drone's clock stamps the capture).
  sim.sensors.navdata_delay_ms = 0.0;
  sim.sensors.navdata_jitter_ms = 0.0;
  sim.sensors.video_delay_ms = 0.0;
  sim.sensors.video_jitter_ms = 0.0;
  sim.sensors.command_delay_ms = 0.0;
  sim.sensors.camera_fps = params.video.fps;
  if (auto e = sim.sensors.validate(); !e.empty()) return make_error("emulator: " + e);
  auto host = net::resolve_ipv4(params.bind_address, 0);
  if (!host) return make_error(host.error());
  const auto port = [&](int offset) {
    return net::Endpoint{host->address, static_cast<std::uint16_t>(params.port_base + offset)};
  };
  auto nav = net::Socket::udp_bind(port(4));
  if (!nav) return make_error(nav.error());
  auto at = net::Socket::udp_bind(port(6));
  if (!at) return make_error(at.error());
  auto video = net::Socket::tcp_listen(port(5));
  if (!video) return make_error(video.error());
  auto encoder = H264Encoder::create(params.video);
  if (!encoder) return make_error(encoder.error());
  auto simulator = std::make_unique<Simulator>(std::move(sim), std::move(front), std::move(bottom),
                                               std::move(imager));
  std::unique_ptr<ArdroneEmulator> e(
      new ArdroneEmulator(std::move(params), std::move(simulator), std::move(*encoder)));
  e->navdata_socket_ = std::move(*nav);
  e->at_socket_ = std::move(*at);
  e->video_listen_ = std::move(*video);
  e->flight_state_ = e->sim_->truth().flight_state;
  return e;
}

ArdroneEmulator::~ArdroneEmulator() { stop(); }

void ArdroneEmulator::start() {
  if (running_) return;
  running_ = true;
  t0_ = std::chrono::steady_clock::now();
  sim_thread_ = std::thread([this] { sim_loop(); });
  video_thread_ = std::thread([this] { video_loop(); });
}

void ArdroneEmulator::stop() {
  running_ = false;
  frames_cv_.notify_all();
  for (std::thread* t : {&sim_thread_, &video_thread_})
    if (t->joinable()) t->join();
  at_socket_.close();
  navdata_socket_.close();
  video_listen_.close();
}

EmulatorStats ArdroneEmulator::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

TimeNs ArdroneEmulator::now_ns() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                              t0_)
      .count();
}

void ArdroneEmulator::log(const std::string& line) const {
  if (on_log) on_log(line);
}

void ArdroneEmulator::sim_loop() {
  const TimeNs step = ms_to_ns(sim_->params().sensors.physics_step_ms);
  std::vector<std::uint8_t> buf;
  while (running_) {
    // 1. Network in: AT commands, navdata handshakes.
    while (at_socket_.recv_from(buf, 0)) {
      const auto cmds =
          parser_.parse(std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
      {
        std::lock_guard lock(mutex_);
        ++stats_.at_datagrams;
        stats_.at_errors = parser_.stats().errors;
      }
      for (const auto& c : cmds) handle_at(c);
    }
    while (auto from = navdata_socket_.recv_from(buf, 0)) {
      if (!navdata_client_ || !(*navdata_client_ == *from))
        log(fmt::format("navdata client {}", from->to_string()));
      navdata_client_ = *from;
      std::lock_guard lock(mutex_);
      stats_.navdata_client = true;
    }

    // 2. Simulated time catches up with the steady clock.
    const TimeNs now = now_ns();
    for (int i = 0; i < kMaxStepsPerLoop && sim_->now_ns() + step <= now; ++i) {
      DroneInputs out = sim_->spin(step);
      for (const auto& m : out.navdata) emit_navdata(m);
      if (!out.frames.empty()) {
        std::lock_guard lock(mutex_);
        for (auto& f : out.frames) {
          frames_.push_back({f.t_capture_ns, f.camera, std::move(f.image)});
          if (frames_.size() > 3) {
            frames_.pop_front();
            ++stats_.frames_skipped;
          }
        }
        frames_cv_.notify_one();
      }
      const FlightState s = sim_->truth().flight_state;
      if (s != flight_state_) {
        const FlightState from = flight_state_;
        flight_state_ = s;
        if (!is_airborne(s)) land_sent_ = false;
        if (on_flight_state) on_flight_state(from, s, *sim_);
      }
    }
    {
      std::lock_guard lock(mutex_);
      stats_.sim_time_s = ns_to_s(sim_->now_ns());
      stats_.max_lag_ms = std::max(stats_.max_lag_ms, ns_to_ms(now - sim_->now_ns()));
    }

    // 3. Network out: navdata whose (extra) latency has passed.
    const TimeNs t_send = now_ns();
    while (!navdata_queue_.empty() && navdata_queue_.front().due_ns <= t_send) {
      if (navdata_client_) navdata_socket_.send_to(navdata_queue_.front().bytes, *navdata_client_);
      navdata_queue_.pop_front();
    }

    // 4. Wait for a command or the next step.
    const TimeNs next_step = sim_->now_ns() + step;
    TimeNs wake = next_step;
    if (!navdata_queue_.empty()) wake = std::min(wake, navdata_queue_.front().due_ns);
    const TimeNs wait_ns = wake - now_ns();
    if (wait_ns > 0)
      at_socket_.wait_readable(static_cast<int>(std::clamp<TimeNs>(wait_ns / kNsPerMs, 0, 5)));
  }
}

void ArdroneEmulator::handle_at(const AtCommand& c) {
  // The drone drops commands that are not newer than the last one; 1 restarts the count.
  if (c.sequence == 1) last_at_sequence_.reset();
  if (last_at_sequence_ && c.sequence <= *last_at_sequence_) {
    std::lock_guard lock(mutex_);
    ++stats_.at_stale;
    return;
  }
  last_at_sequence_ = c.sequence;
  {
    std::lock_guard lock(mutex_);
    ++stats_.at_commands;
  }
  if (c.name == "REF") {
    const auto r = decode_ref(c);
    if (!r) return;
    const FlightState s = sim_->truth().flight_state;
    if (r->emergency && !ref_emergency_ && s != FlightState::kEmergency) {
      sim_->emergency();
      log("REF emergency: motors cut");
    }
    if (r->takeoff && !ref_takeoff_ && s == FlightState::kLanded) {
      sim_->takeoff();
      land_sent_ = false;
      log("REF take-off");
    }
    if (!r->takeoff && is_airborne(s) && !land_sent_) {
      sim_->land();
      land_sent_ = true;
      log("REF land");
    }
    ref_takeoff_ = r->takeoff;
    ref_emergency_ = r->emergency;
  } else if (c.name == "PCMD" || c.name == "PCMD_MAG") {
    if (const auto p = decode_pcmd(c)) sim_->set_command(to_drone_command(*p));
  } else if (c.name == "CONFIG_IDS") {
    preceding_ids_ = decode_config_ids(c);
    return;  // applies to the next command only when that is a CONFIG
  } else if (c.name == "CONFIG") {
    const auto ids = std::exchange(preceding_ids_, std::nullopt);
    const auto cfg = decode_config(c);
    if (!cfg) return;
    // Multiconfig: selecting ids needs a CONFIG_IDS that names them; once a session is
    // selected, every CONFIG needs a CONFIG_IDS with the current ids.
    const bool selects = cfg->key == "custom:session_id" || cfg->key == "custom:profile_id" ||
                         cfg->key == "custom:application_id";
    bool accepted = true;
    if (selects) {
      const std::string named = !ids                                     ? std::string()
                                : cfg->key == "custom:session_id"        ? ids->session
                                : cfg->key == "custom:profile_id"        ? ids->user
                                                                         : ids->application;
      accepted = ids && named == cfg->value &&
                 (active_ids_.session.empty() || cfg->key == "custom:session_id" ||
                  ids->session == active_ids_.session);
    } else if (!active_ids_.session.empty()) {
      accepted = ids && *ids == active_ids_;
    }
    if (!accepted) {
      std::lock_guard lock(mutex_);
      ++stats_.configs_ignored;
      return;
    }
    if (cfg->key == "custom:session_id") {
      active_ids_ = ConfigIdsCommand{cfg->value, "00000000", "00000000"};
      std::lock_guard lock(mutex_);
      stats_.session_id = cfg->value;
    } else if (cfg->key == "custom:profile_id") {
      active_ids_.user = cfg->value;
    } else if (cfg->key == "custom:application_id") {
      active_ids_.application = cfg->value;
    }
    if (selects) log(fmt::format("multiconfig: {} = {}", cfg->key, cfg->value));
    handle_config(cfg->key, cfg->value);
  } else if (c.name == "CTRL") {
    if (c.int_arg(0) == kCtrlAckControlMode) ack_ = false;
  } else if (c.name == "COMWDG") {
    com_watchdog_latched_ = false;
    std::lock_guard lock(mutex_);
    ++stats_.comwdg;
  }
  preceding_ids_.reset();
  // FTRIM: accepted; the simulator's own watchdog follows the PCMDs.
}

void ArdroneEmulator::handle_config(const std::string& key, const std::string& value) {
  ack_ = true;
  {
    std::lock_guard lock(mutex_);
    ++stats_.configs;
  }
  if (key == "video:video_channel") {
    const CameraId id = value == "1" ? CameraId::kBottom : CameraId::kFront;
    if (id != sim_->selected_camera()) log(fmt::format("camera: {}", to_string(id)));
    sim_->select_camera(id);
  } else if (key == "general:navdata_demo") {
    std::lock_guard lock(mutex_);
    const bool demo = is_true(value);
    if (stats_.bootstrap || stats_.demo_mode != demo)
      log(fmt::format("navdata: {} mode", demo ? "demo (15 Hz)" : "full (200 Hz)"));
    stats_.bootstrap = false;
    stats_.demo_mode = demo;
  }
}

void ArdroneEmulator::emit_navdata(const NavdataMessage& m) {
  bool bootstrap, demo;
  {
    std::lock_guard lock(mutex_);
    bootstrap = stats_.bootstrap;
    demo = stats_.demo_mode;
  }
  if (!navdata_client_) return;
  const bool slow = bootstrap || demo;
  if (slow) {
    if (m.t_capture_ns - last_slow_navdata_ns_ < s_to_ns(1.0 / params_.demo_rate_hz)) return;
    last_slow_navdata_ns_ = m.t_capture_ns;
  }
  NavdataPacket p =
      navdata_packet_from_message(m, ++navdata_sequence_, ctrl_state_from(m.flight_state));
  // The com-watchdog bit stays set until AT*COMWDG arrives, as on the real drone.
  if (m.state_flags & state_bits::kComWatchdog) com_watchdog_latched_ = true;
  p.state = (m.state_flags & ~state_bits::kComWatchdog) |
            (com_watchdog_latched_ ? state_bits::kComWatchdog : 0u) |
            (ack_ ? state_bits::kCommandAck : 0u) |
            (bootstrap ? state_bits::kNavdataBootstrap : 0u) |
            (demo ? state_bits::kNavdataDemo : 0u);
  if (bootstrap) {
    p.demo.reset();
    p.phys_measures.reset();
  } else if (demo) {
    p.phys_measures.reset();
  } else {
    p.time_raw = navdata_time_raw(ns_to_s(m.t_capture_ns));
  }
  std::lock_guard lock(mutex_);
  if (std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < params_.navdata_loss) {
    ++stats_.navdata_dropped;
    return;
  }
  ++stats_.navdata_sent;
  navdata_queue_.push_back({now_ns() + ms_to_ns(params_.latency_ms), encode_navdata(p)});
}

void ArdroneEmulator::video_loop() {
  const TimeNs latency = ms_to_ns(params_.latency_ms);
  const auto& vp = params_.video;
  while (running_) {
    net::Endpoint peer;
    auto conn = video_listen_.accept(50, &peer);
    if (!conn) continue;
    log(fmt::format("video client {}", peer.to_string()));
    {
      std::lock_guard lock(mutex_);
      ++stats_.video_clients;
      frames_.clear();
    }
    encoder_->request_keyframe();
    std::optional<CameraId> last_camera;
    std::uint32_t frame_number = 0;
    std::deque<PendingPacket> out;  // the delay line (--latency)
    bool ok = true;
    while (running_ && ok) {
      int wait_ms = 50;
      if (!out.empty())
        wait_ms =
            static_cast<int>(std::clamp<TimeNs>((out.front().due_ns - now_ns()) / kNsPerMs, 0, 50));
      std::optional<PendingFrame> f;
      {
        std::unique_lock lock(mutex_);
        frames_cv_.wait_for(lock, std::chrono::milliseconds(wait_ms),
                            [&] { return !frames_.empty() || !running_; });
        if (!frames_.empty()) {
          f = std::move(frames_.front());
          frames_.pop_front();
        }
      }
      if (f) {
        if (last_camera && *last_camera != f->camera) encoder_->request_keyframe();
        last_camera = f->camera;
        auto packets = encoder_->encode(f->image);
        if (!packets) {
          log("video: " + packets.error());
          break;
        }
        for (const auto& pk : *packets) {
          PaveHeader h;
          h.encoded_width = static_cast<std::uint16_t>((vp.width + 15) / 16 * 16);
          h.encoded_height = static_cast<std::uint16_t>((vp.height + 15) / 16 * 16);
          h.display_width = static_cast<std::uint16_t>(vp.width);
          h.display_height = static_cast<std::uint16_t>(vp.height);
          h.frame_number = ++frame_number;
          h.timestamp_ms = static_cast<std::uint32_t>(f->t_capture_ns / kNsPerMs);
          h.frame_type =
              static_cast<std::uint8_t>(pk.keyframe ? PaveFrameType::kIdr : PaveFrameType::kP);
          if (pk.keyframe) {
            const auto ps = h264_parameter_set_sizes(pk.data);
            h.header1_size = ps.sps;
            h.header2_size = ps.pps;
          }
          out.push_back({now_ns() + latency, encode_pave(h, pk.data)});
        }
      }
      while (ok && !out.empty() && out.front().due_ns <= now_ns()) {
        if (!conn->send_all(out.front().bytes, 1000)) {
          ok = false;
          log("video client gone");
          break;
        }
        out.pop_front();
        std::lock_guard lock(mutex_);
        ++stats_.frames_sent;
      }
    }
  }
}

}  // namespace alight::ardrone
