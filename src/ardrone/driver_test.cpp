// The driver on loopback against a minimal fake drone (real sockets, the standard framing):
// handshake, configuration with the ack, take-off only on request, commands, video and camera
// switching, foreign packets, link loss. Every wait is bounded; port bases are picked at random
// and retried when taken.
#include "alight/ardrone/driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <random>
#include <thread>

namespace alight::ardrone {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::uint32_t kLoopback = 0x7F000001;

int random_port_base() {
  static std::mt19937 rng(static_cast<unsigned>(::getpid()) ^
                          static_cast<unsigned>(Clock::now().time_since_epoch().count()));
  return 20000 + 10 * std::uniform_int_distribution<int>(0, 3000)(rng);
}

// Waits up to `seconds` for pred(), polling; returns its last value.
bool eventually(double seconds, const std::function<bool()>& pred) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

// A drone that speaks just enough protocol: navdata at 200 Hz after the handshake (full mode
// with the time option), the command-ack bit from CONFIG until CTRL, the flying state after a
// take-off REF, and a small H.264 stream whose pictures are dark (front) or bright (bottom).
class FakeDrone {
 public:
  static std::unique_ptr<FakeDrone> start() {
    for (int attempt = 0; attempt < 20; ++attempt) {
      auto f = std::unique_ptr<FakeDrone>(new FakeDrone(random_port_base()));
      if (f->bind()) {
        f->run();
        return f;
      }
    }
    return nullptr;
  }
  ~FakeDrone() {
    running_ = false;
    for (auto* t : {&udp_thread_, &video_thread_})
      if (t->joinable()) t->join();
  }

  int port_base() const { return base_; }
  std::atomic<bool> send_navdata{true};

  struct Seen {
    int refs = 0, refs_with_takeoff = 0, refs_with_takeoff_before_request = 0, pcmds = 0, ctrls = 0;
    bool takeoff_requested = false;  // set by the test before it calls takeoff()
    DroneCommand last_pcmd;
    bool last_ref_takeoff = false;
    std::map<std::string, std::string> config;
    std::optional<net::Endpoint> navdata_client;
  };
  Seen seen() {
    std::lock_guard lock(mutex_);
    return seen_;
  }
  void mark_takeoff_requested() {
    std::lock_guard lock(mutex_);
    seen_.takeoff_requested = true;
  }
  // Sends one well-formed navdata packet to the driver from another loopback address.
  bool send_foreign_packet(std::uint32_t sequence) {
    auto client = seen().navdata_client;
    if (!client) return false;
    auto s = net::Socket::udp_bind({0x7F000002, 0});
    if (!s) return false;
    NavdataPacket p;
    p.sequence = sequence;
    p.demo = NavdataDemo{};
    return s->send_to(encode_navdata(p), *client);
  }

 private:
  explicit FakeDrone(int base) : base_(base), t0_(Clock::now()) {}
  bool bind() {
    auto nav = net::Socket::udp_bind({kLoopback, static_cast<std::uint16_t>(base_ + 4)});
    auto at = net::Socket::udp_bind({kLoopback, static_cast<std::uint16_t>(base_ + 6)});
    auto video = net::Socket::tcp_listen({kLoopback, static_cast<std::uint16_t>(base_ + 5)});
    if (!nav || !at || !video) return false;
    nav_ = std::move(*nav);
    at_ = std::move(*at);
    video_ = std::move(*video);
    return true;
  }
  TimeNs now() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0_).count();
  }
  void run() {
    udp_thread_ = std::thread([this] { udp_loop(); });
    video_thread_ = std::thread([this] { video_loop(); });
  }

  void udp_loop() {
    AtParser parser;
    std::vector<std::uint8_t> buf;
    std::uint32_t sequence = 1;
    TimeNs next_navdata = now();
    const TimeNs drone_clock_offset = 1000 * kNsPerSecond;  // the fake drone booted long ago
    while (running_) {
      if (auto from = nav_.recv_from(buf, 0); from && buf.size() == 4) {
        std::lock_guard lock(mutex_);
        seen_.navdata_client = *from;
      }
      while (at_.recv_from(buf, 1)) {
        const auto cmds =
            parser.parse(std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
        std::lock_guard lock(mutex_);
        for (const auto& c : cmds) {
          if (c.name == "REF") {
            const bool up = decode_ref(c)->takeoff;
            ++seen_.refs;
            seen_.last_ref_takeoff = up;
            if (up) ++seen_.refs_with_takeoff;
            if (up && !seen_.takeoff_requested) ++seen_.refs_with_takeoff_before_request;
            if (up) flying_ = true;
          } else if (c.name == "PCMD") {
            ++seen_.pcmds;
            seen_.last_pcmd = to_drone_command(*decode_pcmd(c));
          } else if (c.name == "CONFIG") {
            const auto cfg = decode_config(c);
            seen_.config[cfg->key] = cfg->value;
            ack_ = true;
            if (cfg->key == "video:video_channel") {
              bottom_ = cfg->value == "1";
              force_idr_ = true;
            }
          } else if (c.name == "CTRL" && c.int_arg(0) == 5) {
            ++seen_.ctrls;
            ack_ = false;
          }
        }
      }
      const TimeNs t = now();
      if (t < next_navdata) continue;
      next_navdata += 5 * kNsPerMs;
      if (next_navdata < t) next_navdata = t;
      std::optional<net::Endpoint> client;
      NavdataPacket p;
      {
        std::lock_guard lock(mutex_);
        client = seen_.navdata_client;
        p.state = (ack_ ? state_bits::kCommandAck : 0u) | (flying_ ? state_bits::kFlying : 0u);
      }
      if (!client || !send_navdata) continue;
      p.sequence = sequence++;
      NavdataDemo d;
      d.ctrl_state = static_cast<std::uint32_t>(flying_ ? CtrlState::kHovering : CtrlState::kLanded)
                     << 16;
      d.battery_percent = 80;
      d.altitude_mm = flying_ ? 700 : 0;
      p.demo = d;
      p.time_raw = navdata_time_raw(ns_to_s(t + drone_clock_offset));
      nav_.send_to(encode_navdata(p), *client);
    }
  }

  void video_loop() {
    H264EncoderParams ep;
    ep.width = 160;
    ep.height = 96;
    ep.keyframe_interval = 10;
    auto enc = H264Encoder::create(ep);
    if (!enc) return;
    while (running_) {
      auto conn = video_.accept(20);
      if (!conn) continue;
      std::uint32_t frame_number = 0;
      while (running_) {
        bool bottom = false;
        TimeNs t_capture = 0;
        {
          std::lock_guard lock(mutex_);
          bottom = bottom_;
          t_capture = now();  // stamped when the picture is taken, as the drone does
          if (force_idr_) (*enc)->request_keyframe();
          force_idr_ = false;
        }
        const cv::Mat img(ep.height, ep.width, CV_8UC1, cv::Scalar(bottom ? 220 : 30));
        auto packets = (*enc)->encode(img);
        if (!packets) return;
        bool ok = true;
        for (const auto& pk : *packets) {
          PaveHeader h;
          h.encoded_width = h.display_width = static_cast<std::uint16_t>(ep.width);
          h.encoded_height = h.display_height = static_cast<std::uint16_t>(ep.height);
          h.frame_number = ++frame_number;
          h.timestamp_ms = static_cast<std::uint32_t>(t_capture / kNsPerMs + 1000 * 1000);
          h.frame_type =
              static_cast<std::uint8_t>(pk.keyframe ? PaveFrameType::kIdr : PaveFrameType::kP);
          ok = ok && conn->send_all(encode_pave(h, pk.data), 1000);
        }
        if (!ok) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(33));
      }
    }
  }

  int base_;
  Clock::time_point t0_;
  net::Socket nav_, at_, video_;
  std::atomic<bool> running_{true};
  std::thread udp_thread_, video_thread_;
  std::mutex mutex_;
  Seen seen_;
  bool ack_ = false, flying_ = false, bottom_ = false, force_idr_ = false;
};

DriverParams params_for(int port_base) {
  DriverParams p;
  p.address.host = "127.0.0.1";
  p.address.port_base = port_base;
  return p;
}

TEST(ArdroneUrl, ParsesHostAndPortBase) {
  auto a = parse_drone_url("ardrone://192.168.1.1");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->host, "192.168.1.1");
  EXPECT_EQ(a->port_base, 5550);
  EXPECT_EQ(a->navdata_port(), 5554);
  EXPECT_EQ(a->video_port(), 5555);
  EXPECT_EQ(a->at_port(), 5556);
  auto b = parse_drone_url("ardrone://localhost:27000/");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->host, "localhost");
  EXPECT_EQ(b->port_base, 27000);
  EXPECT_FALSE(parse_drone_url("udp://1.2.3.4").ok());
  EXPECT_FALSE(parse_drone_url("ardrone://").ok());
  EXPECT_FALSE(parse_drone_url("ardrone://h:x5").ok());
  EXPECT_FALSE(parse_drone_url("ardrone://h:70000").ok());
}

// GIVEN nothing listening WHEN connecting THEN a one-line error within the timeout.
TEST(ArdroneDriver, UnreachableDroneIsAClearError) {
  DriverParams p = params_for(random_port_base());
  p.connect_timeout_ns = 400 * kNsPerMs;
  const auto t = Clock::now();
  auto d = ArdroneDrone::connect(p);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find("no navdata"), std::string::npos) << d.error();
  EXPECT_EQ(d.error().find('\n'), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t).count(), 5.0);
}

TEST(ArdroneDriver, FliesAFakeDroneOverLoopback) {
  auto fake = FakeDrone::start();
  ASSERT_TRUE(fake) << "no free port base";
  auto connected = ArdroneDrone::connect(params_for(fake->port_base()));
  ASSERT_TRUE(connected.ok()) << connected.error();
  ArdroneDrone& drone = **connected;

  // Navdata flows, stamped on the driver's clock, capture before arrival.
  std::vector<NavdataMessage> nav;
  std::vector<VideoFrame> frames;
  auto collect = [&](double seconds) {
    const TimeNs end = drone.now_ns() + s_to_ns(seconds);
    while (drone.now_ns() < end) {
      DroneInputs in = drone.spin(30 * kNsPerMs);
      EXPECT_FALSE(in.link_lost) << in.link_error;
      nav.insert(nav.end(), in.navdata.begin(), in.navdata.end());
      for (auto& f : in.frames) frames.push_back(std::move(f));
    }
  };
  collect(0.5);
  ASSERT_GT(nav.size(), 10u);
  for (std::size_t i = 0; i < nav.size(); ++i) {
    EXPECT_LE(nav[i].t_capture_ns, nav[i].t_arrival_ns);
    EXPECT_GE(nav[i].t_arrival_ns, 0);
    EXPECT_LE(nav[i].t_arrival_ns, drone.now_ns());
    if (i) {
      EXPECT_GT(nav[i].sequence, nav[i - 1].sequence);
    }
  }
  EXPECT_EQ(nav.back().flight_state, FlightState::kLanded);

  // The configuration handshake: full navdata and the front camera, each acknowledged.
  ASSERT_TRUE(eventually(3.0, [&] {
    const auto s = fake->seen();
    return s.config.count("general:navdata_demo") && s.config.count("video:video_channel") &&
           s.ctrls > 0 && (drone.stats().last_state_bits & state_bits::kCommandAck) == 0;
  }));
  EXPECT_EQ(fake->seen().config.at("general:navdata_demo"), "FALSE");
  EXPECT_EQ(fake->seen().config.at("video:video_channel"), "0");
  EXPECT_TRUE(drone.stats().navdata_round_trip);
  collect(0.2);
  // Loopback takes a few ms; the bound is loose (a loaded CI machine can stall a thread for
  // tens of ms) and only catches a unit or clock mix-up, which would be off by 1e3 or more.
  EXPECT_GE(drone.stats().navdata_delay_ms, 0.0);
  EXPECT_LT(drone.stats().navdata_delay_ms, 500.0);

  // No take-off bit until asked; then it goes out, with the command.
  EXPECT_GT(fake->seen().refs, 10);
  fake->mark_takeoff_requested();
  EXPECT_EQ(fake->seen().refs_with_takeoff_before_request, 0);
  drone.takeoff();
  DroneCommand u;
  u.hover = false;
  u.pitch = -0.5;
  u.gaz = 0.25;
  drone.set_command(u);
  ASSERT_TRUE(eventually(2.0, [&] { return fake->seen().refs_with_takeoff > 0; }));
  ASSERT_TRUE(eventually(2.0, [&] {
    const auto s = fake->seen();
    return !s.last_pcmd.hover && std::abs(s.last_pcmd.pitch + 0.5) < 1e-6;
  }));
  EXPECT_NEAR(fake->seen().last_pcmd.gaz, 0.25, 1e-6);
  nav.clear();
  collect(0.3);
  ASSERT_FALSE(nav.empty());
  EXPECT_EQ(nav.back().flight_state, FlightState::kHovering);

  // Commands keep going out on their own (the driver sends one at least every 30 ms, ~33 in a
  // second on an idle machine). Counted over one second of wall time, so the bound leaves room
  // for a loaded machine: it fails when the sender stops or sends only on spin().
  const int pcmds_before = fake->seen().pcmds;
  collect(1.0);
  EXPECT_GE(fake->seen().pcmds - pcmds_before, 10);

  // Video: decoded front-camera frames; then the bottom camera after the switch.
  ASSERT_TRUE(eventually(3.0, [&] {
    collect(0.1);
    return !frames.empty();
  }));
  EXPECT_EQ(frames.back().camera, CameraId::kFront);
  EXPECT_LE(frames.back().t_capture_ns, frames.back().t_arrival_ns);
  EXPECT_LT(cv::mean(frames.back().image)[0], 100.0);
  drone.select_camera(CameraId::kBottom);
  EXPECT_EQ(drone.selected_camera(), CameraId::kBottom);
  frames.clear();
  ASSERT_TRUE(eventually(4.0, [&] {
    collect(0.1);
    return !frames.empty() && frames.back().camera == CameraId::kBottom;
  }));
  EXPECT_EQ(fake->seen().config.at("video:video_channel"), "1");
  for (const auto& f : frames)  // no bright (bottom) picture labelled as the front camera
    if (f.camera == CameraId::kFront) {
      EXPECT_LT(cv::mean(f.image)[0], 100.0);
    }
  EXPECT_GT(cv::mean(frames.back().image)[0], 150.0);

  // Packets from another address are ignored.
  const auto foreign_before = drone.stats().foreign_packets;
  ASSERT_TRUE(fake->send_foreign_packet(0x7FFFFFF0u));
  ASSERT_TRUE(eventually(2.0, [&] { return drone.stats().foreign_packets > foreign_before; }));
  nav.clear();
  collect(0.1);
  for (const auto& m : nav) {
    EXPECT_NE(m.sequence, 0x7FFFFFF0u);
  }

  // The drone goes silent: link loss reported, hover, then land (REF without take-off).
  fake->send_navdata = false;
  bool lost = false;
  std::string why;
  const TimeNs t_silent = drone.now_ns();
  while (!lost && drone.now_ns() - t_silent < 3 * kNsPerSecond) {
    DroneInputs in = drone.spin(30 * kNsPerMs);
    lost = in.link_lost;
    why = in.link_error;
  }
  ASSERT_TRUE(lost);
  EXPECT_NE(why.find("no navdata"), std::string::npos) << why;
  ASSERT_TRUE(eventually(3.0, [&] { return drone.link_state() == LinkState::kSilentLand; }));
  ASSERT_TRUE(eventually(1.0, [&] { return !fake->seen().last_ref_takeoff; }));
  EXPECT_TRUE(fake->seen().last_pcmd.hover);
}

// GIVEN a flying drone WHEN the driver is destroyed THEN its last REF lands.
TEST(ArdroneDriver, DestructorLands) {
  auto fake = FakeDrone::start();
  ASSERT_TRUE(fake) << "no free port base";
  fake->mark_takeoff_requested();
  {
    auto drone = ArdroneDrone::connect(params_for(fake->port_base()));
    ASSERT_TRUE(drone.ok()) << drone.error();
    (*drone)->takeoff();
    ASSERT_TRUE(eventually(2.0, [&] { return fake->seen().last_ref_takeoff; }));
  }
  EXPECT_TRUE(eventually(1.0, [&] { return !fake->seen().last_ref_takeoff; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // datagrams still in flight
  const int refs = fake->seen().refs;
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_EQ(fake->seen().refs, refs);  // and stopped sending
}

}  // namespace
}  // namespace alight::ardrone
