#include "alight/ardrone/driver.h"

#include <fmt/format.h>

#include <charconv>

namespace alight::ardrone {
namespace {

constexpr int kPollMs = 20;  // how often the receiving threads look at their stop flag

}  // namespace

std::string DroneAddress::to_url() const {
  return port_base == 5550 ? fmt::format("ardrone://{}", host)
                           : fmt::format("ardrone://{}:{}", host, port_base);
}

Result<DroneAddress> parse_drone_url(std::string_view url) {
  constexpr std::string_view kScheme = "ardrone://";
  if (url.substr(0, kScheme.size()) != kScheme)
    return make_error(fmt::format("'{}': expected ardrone://HOST[:PORTBASE]", url));
  std::string_view rest = url.substr(kScheme.size());
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  DroneAddress a;
  const auto colon = rest.rfind(':');
  std::string_view host = rest;
  if (colon != std::string_view::npos) {
    host = rest.substr(0, colon);
    const std::string_view port = rest.substr(colon + 1);
    int base = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), base);
    if (ec != std::errc() || end != port.data() + port.size() || base < 1 || base > 65535 - 6)
      return make_error(
          fmt::format("'{}': port base '{}' is not a number in 1..65529 (ports "
                      "base+4 navdata, +5 video, +6 AT)",
                      url, port));
    a.port_base = base;
  }
  if (host.empty()) return make_error(fmt::format("'{}': no host (expected ardrone://HOST)", url));
  a.host = std::string(host);
  return a;
}

std::string DriverParams::validate() const {
  if (auto e = scheduler.validate(); !e.empty()) return e;
  if (command_period_ns <= 0 || command_period_ns > 30 * kNsPerMs)
    return "command_period must be in (0, 30] ms (the drone wants a command every 30 ms)";
  if (connect_timeout_ns <= 0) return "connect_timeout must be positive";
  if (handshake_resend_ns <= 0) return "handshake_resend must be positive";
  if (link_lost_after_ns <= 0) return "link_lost_after must be positive";
  if (address.port_base < 1 || address.port_base > 65535 - 6) return "port base out of range";
  if (!config_ids.session.empty()) {
    const auto hex8 = [](const std::string& s) {
      return s.size() == 8 && s.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos;
    };
    if (!hex8(config_ids.session) || !hex8(config_ids.user) || !hex8(config_ids.application))
      return "multiconfig ids (session, profile, application) must be 8 hex digits each";
  }
  return {};
}

ArdroneDrone::ArdroneDrone(DriverParams params)
    : params_(std::move(params)),
      t0_(std::chrono::steady_clock::now()),
      scheduler_(params_.scheduler, params_.config_ids),
      decoder_(InputDecoderParams{params_.initial_camera, params_.navdata_prior_delay_ns,
                                  params_.video_prior_delay_ns}),
      requested_camera_(params_.initial_camera) {}

TimeNs ArdroneDrone::now_ns() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                              t0_)
      .count();
}

Result<std::unique_ptr<ArdroneDrone>> ArdroneDrone::connect(DriverParams params) {
  if (auto e = params.validate(); !e.empty()) return make_error("driver: " + e);
  std::unique_ptr<ArdroneDrone> d(new ArdroneDrone(std::move(params)));
  if (auto st = d->open(); !st) return make_error(st.error());
  const DriverParams& p = d->params_;
  const TimeNs deadline = d->now_ns() + p.connect_timeout_ns;
  while (d->now_ns() < deadline) {
    {
      std::lock_guard lock(d->mutex_);
      if (d->first_navdata_ns_) return d;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  d->stop_threads();
  return make_error(fmt::format(
      "{}: no navdata from {} within {:.1f} s (is the drone switched on and this computer on its "
      "Wi-Fi?)",
      p.address.to_url(), d->navdata_remote_.to_string(), ns_to_s(p.connect_timeout_ns)));
}

Status ArdroneDrone::open() {
  const DroneAddress& a = params_.address;
  auto at = net::resolve_ipv4(a.host, static_cast<std::uint16_t>(a.at_port()));
  if (!at) return make_error(fmt::format("{}: {}", a.to_url(), at.error()));
  at_remote_ = *at;
  navdata_remote_ = {at_remote_.address, static_cast<std::uint16_t>(a.navdata_port())};
  video_remote_ = {at_remote_.address, static_cast<std::uint16_t>(a.video_port())};
  auto at_sock = net::Socket::udp_bind({});
  if (!at_sock) return make_error(at_sock.error());
  auto nav_sock = net::Socket::udp_bind({});
  if (!nav_sock) return make_error(nav_sock.error());
  at_socket_ = std::move(*at_sock);
  navdata_socket_ = std::move(*nav_sock);

  if (const ConfigIds& ids = params_.config_ids; !ids.session.empty()) {
    // Select (creating if needed) the session, then the profile and the application; every
    // CONFIG after this carries the same CONFIG_IDS.
    scheduler_.queue_config("custom:session_id", ids.session);
    scheduler_.queue_config("custom:profile_id", ids.user);
    scheduler_.queue_config("custom:application_id", ids.application);
  }
  scheduler_.queue_config("general:navdata_demo", params_.full_navdata ? "FALSE" : "TRUE");
  scheduler_.queue_config(kVideoChannelKey, video_channel_value(params_.initial_camera));
  running_ = true;
  navdata_thread_ = std::thread([this] { navdata_loop(); });
  command_thread_ = std::thread([this] { command_loop(); });
  if (params_.video) video_thread_ = std::thread([this] { video_loop(); });
  return Ok{};
}

ArdroneDrone::~ArdroneDrone() {
  if (running_) {
    {
      std::lock_guard lock(mutex_);
      scheduler_.land();
      scheduler_.set_command(DroneCommand::hover_in_place());
    }
    // A few ticks of REF without the take-off bit (UDP may lose one), then stop.
    std::this_thread::sleep_for(std::chrono::nanoseconds(5 * params_.command_period_ns));
  }
  stop_threads();
}

void ArdroneDrone::stop_threads() {
  running_ = false;
  for (std::thread* t : {&command_thread_, &navdata_thread_, &video_thread_})
    if (t->joinable()) t->join();
}

void ArdroneDrone::set_command(const DroneCommand& u) {
  std::lock_guard lock(mutex_);
  scheduler_.set_command(u);
}
void ArdroneDrone::takeoff() {
  std::lock_guard lock(mutex_);
  scheduler_.takeoff();
}
void ArdroneDrone::land() {
  std::lock_guard lock(mutex_);
  scheduler_.land();
}
void ArdroneDrone::emergency() {
  std::lock_guard lock(mutex_);
  scheduler_.emergency();
}

void ArdroneDrone::select_camera(CameraId id) {
  std::lock_guard lock(mutex_);
  if (id == requested_camera_) return;
  requested_camera_ = id;  // the decoder starts the switch when the CONFIG goes out
  scheduler_.queue_config(kVideoChannelKey, video_channel_value(id));
}

CameraId ArdroneDrone::selected_camera() const {
  std::lock_guard lock(mutex_);
  return requested_camera_;
}

LinkState ArdroneDrone::link_state() const {
  const TimeNs now = now_ns();
  std::lock_guard lock(mutex_);
  return scheduler_.link_state(now);
}

DriverStats ArdroneDrone::stats() const {
  std::lock_guard lock(mutex_);
  DriverStats s = stats_;
  const InputDecoderStats d = decoder_.stats();
  s.navdata = d.navdata;
  s.last_state_bits = d.last_state_bits;
  s.navdata_round_trip = d.navdata_round_trip;
  s.navdata_delay_ms = d.navdata_delay_ms;
  s.video_delay_ms = d.video_delay_ms;
  s.frames_dropped += d.frames_dropped;
  return s;
}

DroneInputs ArdroneDrone::spin(TimeNs dt_ns) {
  TimeNs now = now_ns();
  const TimeNs prev = next_spin_target_ns_ < 0 ? now : next_spin_target_ns_;
  const TimeNs target = std::max(prev + std::max<TimeNs>(dt_ns, 0), now);
  next_spin_target_ns_ = target;
  std::this_thread::sleep_until(t0_ + std::chrono::nanoseconds(target));
  now = now_ns();
  DroneInputs in;
  std::lock_guard lock(mutex_);
  in.navdata.swap(pending_navdata_);
  in.frames.swap(pending_frames_);
  if (last_navdata_ns_ && now - *last_navdata_ns_ >= params_.link_lost_after_ns) {
    in.link_lost = true;
    in.link_error = fmt::format("no navdata from {} for {:.1f} s", navdata_remote_.to_string(),
                                ns_to_s(now - *last_navdata_ns_));
  }
  return in;
}

void ArdroneDrone::command_loop() {
  TimeNs next = now_ns();
  while (running_) {
    const TimeNs now = now_ns();
    std::vector<std::string> datagrams;
    {
      std::lock_guard lock(mutex_);
      datagrams = scheduler_.tick(now);
      // Read back for round trips and camera switches.
      for (const auto& g : datagrams) decoder_.on_at_sent(g, now);
    }
    for (const auto& g : datagrams) {
      if (params_.tap.at) params_.tap.at(now, g);
      if (at_socket_.send_to(g, at_remote_)) {
        std::lock_guard lock(mutex_);
        ++stats_.at_datagrams_sent;
      }
    }
    next += params_.command_period_ns;
    const TimeNs after = now_ns();
    if (next < after) next = after;  // fell behind: no burst
    std::this_thread::sleep_until(t0_ + std::chrono::nanoseconds(next));
  }
}

void ArdroneDrone::navdata_loop() {
  static constexpr std::uint8_t kHandshake[4] = {1, 0, 0, 0};  // int32 1, little-endian
  std::vector<std::uint8_t> buf;
  TimeNs last_handshake = -params_.handshake_resend_ns;
  while (running_) {
    const TimeNs now = now_ns();
    bool silent;
    {
      std::lock_guard lock(mutex_);
      silent = !last_navdata_ns_ || now - *last_navdata_ns_ >= params_.handshake_resend_ns;
    }
    if (silent && now - last_handshake >= params_.handshake_resend_ns) {
      navdata_socket_.send_to(kHandshake, navdata_remote_);
      last_handshake = now;
    }
    const auto from = navdata_socket_.recv_from(buf, kPollMs);
    if (!from) continue;
    const TimeNs t_arrival = now_ns();
    if (from->address != navdata_remote_.address) {
      std::lock_guard lock(mutex_);
      ++stats_.foreign_packets;
      continue;
    }
    if (params_.tap.navdata) params_.tap.navdata(t_arrival, buf);
    handle_navdata(buf, t_arrival);
  }
}

void ArdroneDrone::handle_navdata(std::span<const std::uint8_t> bytes, TimeNs t_arrival_ns) {
  std::lock_guard lock(mutex_);
  auto decoded = decoder_.on_navdata(bytes, t_arrival_ns);
  if (!decoded) return;
  scheduler_.on_navdata(t_arrival_ns, decoded->packet.state);
  if (!first_navdata_ns_) first_navdata_ns_ = t_arrival_ns;
  last_navdata_ns_ = t_arrival_ns;
  if (decoded->message) {  // bootstrap packets (no demo option) only carry the state
    pending_navdata_.push_back(std::move(*decoded->message));
    if (pending_navdata_.size() > 4000) pending_navdata_.erase(pending_navdata_.begin());
  }
}

void ArdroneDrone::video_loop() {
  while (running_) {
    auto sock = net::Socket::tcp_connect(video_remote_, 500);
    if (!sock) {
      for (int i = 0; i < 25 && running_; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(kPollMs));
      continue;
    }
    auto decoder = H264Decoder::create({params_.picture_format, true});
    if (!decoder) return;  // no H.264 decoder in this libavcodec: navdata only
    {
      std::lock_guard lock(mutex_);
      ++stats_.video_connections;
    }
    PaveParser parser;
    std::vector<std::uint8_t> buf;
    while (running_) {
      buf.clear();
      const long n = sock->recv_some(buf, kPollMs);
      if (n < 0) break;  // the drone closed the stream: reconnect
      if (n == 0) continue;
      const TimeNs t_arrival = now_ns();
      if (params_.tap.video) params_.tap.video(t_arrival, buf);
      parser.push(buf);
      while (auto f = parser.next()) handle_video_frame(*f, t_arrival, **decoder);
      std::lock_guard lock(mutex_);
      stats_.pave = parser.stats();
      stats_.decoder = (*decoder)->stats();
    }
  }
}

void ArdroneDrone::handle_video_frame(const PaveFrame& f, TimeNs t_arrival_ns,
                                      H264Decoder& decoder) {
  std::vector<cv::Mat> pictures = decoder.decode(f.payload);  // slow: outside the lock
  std::lock_guard lock(mutex_);
  for (auto& v : decoder_.on_video_frame(f.header, std::move(pictures), t_arrival_ns)) {
    pending_frames_.push_back(std::move(v));
    ++stats_.frames_delivered;
  }
  while (pending_frames_.size() > params_.max_pending_frames) {
    pending_frames_.erase(pending_frames_.begin());
    ++stats_.frames_dropped;
  }
}

}  // namespace alight::ardrone
