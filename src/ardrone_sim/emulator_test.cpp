// End to end on loopback, through the real sockets: the driver (ArdroneDrone) flies the
// emulator (the simulator behind the AR.Drone protocol): take off, fly, switch cameras, land;
// and the emulator dying mid-flight. Bounded waits; random port bases, retried when taken.
#include "alight/ardrone_sim/emulator.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <thread>
#include <random>

#include "alight/ardrone/driver.h"
#include "alight/ardrone/flight_recording.h"

namespace alight::ardrone {
namespace {

using Clock = std::chrono::steady_clock;

// A cheap stand-in for the renderer: dark front pictures, bright bottom ones, so a frame's
// camera label can be checked from its pixels.
class FlatImager final : public SceneImager {
 public:
  void render(CameraId id, const Eigen::Isometry3d&, cv::Mat& out) override {
    out.create(360, 640, CV_8UC1);
    out.setTo(id == CameraId::kFront ? 40 : 210);
    out(cv::Rect(300, 160, 40, 40)).setTo(128);
  }
  double ground_height(double, double) const override { return 0.0; }
  double ground_texture(double, double) const override { return 1.0; }
};

CameraInfo camera(CameraId id) {
  auto c = load_camera_info(default_calibration_path(id));
  EXPECT_TRUE(c.ok()) << c.error();
  return *c;
}

std::unique_ptr<ArdroneEmulator> start_emulator() {
  std::mt19937 rng(static_cast<unsigned>(::getpid()) ^
                   static_cast<unsigned>(Clock::now().time_since_epoch().count()));
  for (int attempt = 0; attempt < 20; ++attempt) {
    EmulatorParams p;
    p.port_base = 20005 + 10 * std::uniform_int_distribution<int>(0, 3000)(rng);
    p.video.width = 320;  // small and slow video: the test machine is shared
    p.video.height = 180;
    p.video.fps = 15;
    p.video.keyframe_interval = 15;
    SimParams sim;
    sim.sensors.image_noise_std = 0.0;
    auto e = ArdroneEmulator::create(p, sim, camera(CameraId::kFront), camera(CameraId::kBottom),
                                     std::make_shared<FlatImager>());
    if (e) {
      (*e)->start();
      return std::move(*e);
    }
  }
  return nullptr;
}

std::unique_ptr<ArdroneDrone> connect_to(const ArdroneEmulator& e) {
  DriverParams p;
  p.address.host = "127.0.0.1";
  p.address.port_base = e.port_base();
  auto d = ArdroneDrone::connect(p);
  EXPECT_TRUE(d.ok()) << d.error();
  return d ? std::move(*d) : nullptr;
}

// Spins the driver like the mission does until pred(latest navdata, frames of this spin) holds.
struct Flight {
  explicit Flight(ArdroneDrone& d) : drone(d) {}
  ArdroneDrone& drone;
  NavdataMessage last;
  bool have_navdata = false, link_lost = false;
  std::vector<VideoFrame> frames;
  bool until(double seconds, const std::function<bool()>& pred) {
    const TimeNs end = drone.now_ns() + s_to_ns(seconds);
    while (drone.now_ns() < end) {
      DroneInputs in = drone.spin(30 * kNsPerMs);
      link_lost = link_lost || in.link_lost;
      for (const auto& m : in.navdata) {
        EXPECT_LE(m.t_capture_ns, m.t_arrival_ns);
        last = m;
        have_navdata = true;
      }
      frames = std::move(in.frames);
      if (pred()) return true;
    }
    return false;
  }
};

bool airborne(const NavdataMessage& m) {
  return m.flight_state == FlightState::kHovering || m.flight_state == FlightState::kFlying;
}

TEST(ArdroneEmulator, TakeOffFlySwitchCamerasLandOverLoopback) {
  auto emu = start_emulator();
  ASSERT_TRUE(emu) << "no free port base";
  auto drone = connect_to(*emu);
  ASSERT_TRUE(drone);
  Flight f(*drone);

  // Navdata in full mode (200 Hz), on the ground, front camera frames.
  ASSERT_TRUE(f.until(3.0, [&] { return f.have_navdata && !emu->stats().bootstrap; }));
  EXPECT_FALSE(emu->stats().demo_mode);
  EXPECT_EQ(f.last.flight_state, FlightState::kLanded);
  bool dark_front = false;
  ASSERT_TRUE(f.until(4.0, [&] {
    for (const auto& v : f.frames)
      if (v.camera == CameraId::kFront && cv::mean(v.image)[0] < 100) dark_front = true;
    return dark_front;
  }));
  const std::uint32_t seq0 = f.last.sequence;
  f.until(1.0, [] { return false; });
  EXPECT_GT(f.last.sequence - seq0, 100u);  // ~200 Hz; at least half of it under load

  // Take off (only now) and climb to the hover.
  drone->takeoff();
  ASSERT_TRUE(f.until(10.0, [&] { return airborne(f.last) && f.last.altitude_m > 0.4; }))
      << to_string(f.last.flight_state) << " at " << f.last.altitude_m << " m";

  // Fly forward: pitch < 0 tilts the nose down, the body velocity becomes positive.
  DroneCommand u;
  u.hover = false;
  u.pitch = -0.4;
  drone->set_command(u);
  ASSERT_TRUE(f.until(3.0, [&] { return f.last.velocity_body_mps.x() > 0.15; }))
      << f.last.velocity_body_mps.transpose();
  drone->set_command(DroneCommand::hover_in_place());

  // The bottom camera: its (bright) frames arrive with the bottom label, none mislabelled.
  drone->select_camera(CameraId::kBottom);
  bool bottom = false, mislabelled = false;
  ASSERT_TRUE(f.until(5.0, [&] {
    for (const auto& v : f.frames) {
      const bool bright = cv::mean(v.image)[0] > 150;
      if (bright != (v.camera == CameraId::kBottom)) mislabelled = true;
      if (v.camera == CameraId::kBottom) bottom = true;
    }
    return bottom;
  }));
  EXPECT_FALSE(mislabelled);

  // Land.
  drone->land();
  ASSERT_TRUE(f.until(10.0, [&] { return f.last.flight_state == FlightState::kLanded; }))
      << to_string(f.last.flight_state);
  EXPECT_FALSE(f.link_lost);
  const auto ds = drone->stats();
  EXPECT_EQ(ds.navdata.bad_checksums, 0u);
  EXPECT_EQ(ds.navdata.parse_errors, 0u);
  EXPECT_GT(ds.frames_delivered, 10u);
  EXPECT_LT(ds.navdata_delay_ms, 100.0);
  EXPECT_EQ(emu->stats().at_errors, 0u);
}

TEST(ArdroneEmulator, KilledMidFlightTheDriverReportsTheLossAndLands) {
  auto emu = start_emulator();
  ASSERT_TRUE(emu) << "no free port base";
  auto drone = connect_to(*emu);
  ASSERT_TRUE(drone);
  Flight f(*drone);
  drone->takeoff();
  ASSERT_TRUE(f.until(10.0, [&] { return airborne(f.last); })) << to_string(f.last.flight_state);
  EXPECT_EQ(drone->link_state(), LinkState::kOk);

  emu->stop();  // the drone is gone
  ASSERT_TRUE(f.until(3.0, [&] { return f.link_lost; }));
  EXPECT_NE(drone->link_state(), LinkState::kOk);
  ASSERT_TRUE(f.until(3.0, [&] { return drone->link_state() == LinkState::kSilentLand; }));
}

// Multiconfig: the driver selects a session (CONFIG_IDS before every CONFIG); the emulator
// ignores CONFIGs without the session's ids, so the camera switch working proves the ids went
// out. The raw traffic is recorded through the tap, and the offline replay stamps the navdata
// and labels the frames as the live driver did.
TEST(ArdroneEmulator, MulticonfigSessionAndARecordingThatReplaysLikeTheLiveLink) {
  auto emu = start_emulator();
  ASSERT_TRUE(emu) << "no free port base";
  const std::string dir =
      (std::filesystem::temp_directory_path() / fmt::format("alight-emu-rec-{}", ::getpid()))
          .string();
  std::filesystem::remove_all(dir);
  auto recorder = FlightRecorder::open(dir);
  ASSERT_TRUE(recorder.ok()) << recorder.error();

  std::map<std::uint32_t, TimeNs> live_navdata;  // sequence -> capture time
  std::map<std::uint32_t, std::pair<CameraId, TimeNs>> live_frames;
  {
    DriverParams p;
    p.address.host = "127.0.0.1";
    p.address.port_base = emu->port_base();
    p.config_ids = {"1a2b3c4d", "5e6f7a8b", "9c0d1e2f"};
    p.tap = (*recorder)->tap();
    auto d = ArdroneDrone::connect(p);
    ASSERT_TRUE(d.ok()) << d.error();
    ArdroneDrone& drone = **d;
    Flight f(drone);
    auto until = [&](double seconds, const std::function<bool()>& pred) {
      const TimeNs end = drone.now_ns() + s_to_ns(seconds);
      while (drone.now_ns() < end) {
        DroneInputs in = drone.spin(30 * kNsPerMs);
        for (const auto& m : in.navdata) live_navdata[m.sequence] = m.t_capture_ns;
        for (const auto& v : in.frames) live_frames[v.frame_number] = {v.camera, v.t_capture_ns};
        f.frames = std::move(in.frames);
        if (pred()) return true;
      }
      return false;
    };
    ASSERT_TRUE(until(4.0, [&] { return !emu->stats().bootstrap && !live_frames.empty(); }));
    drone.select_camera(CameraId::kBottom);
    ASSERT_TRUE(until(5.0, [&] {
      for (const auto& v : f.frames)
        if (v.camera == CameraId::kBottom) return true;
      return false;
    }));
    until(0.3, [] { return false; });
  }
  (*recorder)->close();
  const EmulatorStats es = emu->stats();
  EXPECT_EQ(es.session_id, "1a2b3c4d");
  EXPECT_EQ(es.configs_ignored, 0u);
  EXPECT_FALSE(es.demo_mode);

  auto rec = load_flight_recording(dir);
  ASSERT_TRUE(rec.ok()) << rec.error();
  std::map<std::uint32_t, TimeNs> replay_navdata;
  std::map<std::uint32_t, std::pair<CameraId, TimeNs>> replay_frames;
  ReplaySink sink;
  sink.navdata = [&](const DecodedNavdata& n, TimeNs) {
    if (n.message) replay_navdata[n.message->sequence] = n.message->t_capture_ns;
  };
  sink.frame = [&](VideoFrame v) { replay_frames[v.frame_number] = {v.camera, v.t_capture_ns}; };
  auto st = replay_flight_recording(*rec, ReplayParams{}, sink);
  ASSERT_TRUE(st.ok()) << st.error();
  EXPECT_TRUE(st->decoder.navdata_round_trip);

  // Every message the live driver delivered is in the replay with the same capture time (the
  // threads' interleaving can move a time by the few microseconds between two arrivals).
  ASSERT_GT(live_navdata.size(), 100u);
  std::size_t exact = 0;
  for (const auto& [seq, t] : live_navdata) {
    const auto it = replay_navdata.find(seq);
    ASSERT_NE(it, replay_navdata.end()) << seq;
    EXPECT_LE(std::abs(it->second - t), kNsPerMs) << seq;
    if (it->second == t) ++exact;
  }
  EXPECT_GE(exact, live_navdata.size() * 9 / 10);
  ASSERT_GT(live_frames.size(), 5u);
  bool bottom = false;
  for (const auto& [n, cam_t] : live_frames) {
    const auto it = replay_frames.find(n);
    ASSERT_NE(it, replay_frames.end()) << n;
    EXPECT_EQ(it->second.first, cam_t.first) << n;
    EXPECT_LE(std::abs(it->second.second - cam_t.second), kNsPerMs) << n;
    bottom = bottom || cam_t.first == CameraId::kBottom;
  }
  EXPECT_TRUE(bottom);
  std::filesystem::remove_all(dir);
}

// A raw client: navdata without any AT command raises the com-watchdog bit (30); PCMDs alone
// do not clear it (it is latched, as on the real drone), AT*COMWDG does.
TEST(ArdroneEmulator, TheComWatchdogBitStaysUpUntilComwdg) {
  auto emu = start_emulator();
  ASSERT_TRUE(emu) << "no free port base";
  auto nav = net::Socket::udp_bind({});
  auto at = net::Socket::udp_bind({});
  ASSERT_TRUE(nav.ok() && at.ok());
  const net::Endpoint nav_to{0x7F000001u, static_cast<std::uint16_t>(emu->port_base() + 4)};
  const net::Endpoint at_to{0x7F000001u, static_cast<std::uint16_t>(emu->port_base() + 6)};
  const std::vector<std::uint8_t> hello = {1, 0, 0, 0};
  ASSERT_TRUE(nav->send_to(hello, nav_to));
  AtEncoder enc;
  std::vector<std::uint8_t> buf;
  // The state bit 30 of the next navdata packets, while `send` runs every 20 ms.
  auto watch = [&](double seconds, const std::function<void()>& send) {
    std::vector<bool> bits;
    const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(seconds * 1000));
    while (Clock::now() < end) {
      if (send) send();
      if (nav->recv_from(buf, 20)) {
        auto p = parse_navdata(buf);
        if (p) bits.push_back((p->state & state_bits::kComWatchdog) != 0);
      }
    }
    return bits;
  };
  auto silent = watch(0.6, nullptr);
  ASSERT_FALSE(silent.empty());
  EXPECT_TRUE(silent.back()) << "no command for 0.6 s: bit 30 expected";
  auto pcmd_only = watch(0.5, [&] { at->send_to(enc.pcmd(DroneCommand::hover_in_place()), at_to); });
  ASSERT_FALSE(pcmd_only.empty());
  EXPECT_TRUE(pcmd_only.back()) << "PCMDs alone cleared the latched bit";
  auto with_comwdg = watch(0.5, [&] {
    at->send_to(pack_at_datagrams({enc.comwdg(), enc.pcmd(DroneCommand::hover_in_place())}).front(),
                at_to);
  });
  ASSERT_FALSE(with_comwdg.empty());
  EXPECT_FALSE(with_comwdg.back());
  EXPECT_GE(emu->stats().comwdg, 1u);
}

TEST(ArdroneEmulator, MulticonfigIgnoresConfigsWithoutTheSessionIds) {
  auto emu = start_emulator();
  ASSERT_TRUE(emu) << "no free port base";
  auto at = net::Socket::udp_bind({});
  ASSERT_TRUE(at.ok());
  const net::Endpoint to{0x7F000001u, static_cast<std::uint16_t>(emu->port_base() + 6)};
  AtEncoder enc;
  auto send = [&](const std::vector<std::string>& cmds) {
    for (const auto& g : pack_at_datagrams(cmds)) ASSERT_TRUE(at->send_to(g, to));
  };
  auto wait_for = [&](const std::function<bool(const EmulatorStats&)>& pred) {
    for (int i = 0; i < 200; ++i) {
      if (pred(emu->stats())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  };
  // Selecting a session without CONFIG_IDS naming it is ignored.
  send({enc.config("custom:session_id", "aaaaaaaa")});
  ASSERT_TRUE(wait_for([](const EmulatorStats& s) { return s.configs_ignored == 1; }));
  EXPECT_EQ(emu->stats().session_id, "");
  send({enc.config_ids("aaaaaaaa", "bbbbbbbb", "cccccccc"), enc.config("custom:session_id", "aaaaaaaa")});
  ASSERT_TRUE(wait_for([](const EmulatorStats& s) { return s.session_id == "aaaaaaaa"; }));
  // Now a plain CONFIG is ignored, one with the current ids applied.
  const auto configs_before = emu->stats().configs;
  send({enc.config("general:navdata_demo", "TRUE")});
  ASSERT_TRUE(wait_for([](const EmulatorStats& s) { return s.configs_ignored == 2; }));
  EXPECT_EQ(emu->stats().configs, configs_before);
  send({enc.config_ids("aaaaaaaa", "00000000", "00000000"), enc.config("general:navdata_demo", "TRUE")});
  ASSERT_TRUE(wait_for([&](const EmulatorStats& s) { return s.configs == configs_before + 1; }));
  EXPECT_EQ(emu->stats().configs_ignored, 2u);
}

}  // namespace
}  // namespace alight::ardrone
