// Flight recordings: what FlightRecorder writes, load_flight_recording reads back byte for byte;
// the replay stamps navdata through the link clock, takes the CONFIG round trip, and labels the
// video across a camera switch (old camera until the ack, nothing until the next IDR, new camera
// after it); broken files are one-line errors.
#include "alight/ardrone/flight_recording.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "alight/ardrone/h264.h"
#include "alight/ardrone/navdata.h"
#include "alight/ardrone/pave.h"

namespace alight::ardrone {
namespace {

namespace fs = std::filesystem;

std::string scratch_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / fmt::format("alight-recording-test-{}-{}", name,
                                                             static_cast<long>(::getpid()));
  fs::remove_all(p);
  return p.string();
}

std::vector<std::uint8_t> navdata_bytes(std::uint32_t seq, std::uint32_t state, double drone_t_s) {
  NavdataPacket p;
  p.sequence = seq;
  p.state = state;
  p.demo = NavdataDemo{};
  p.demo->ctrl_state = 2u << 16;
  p.demo->battery_percent = 77;
  p.demo->altitude_mm = 1234;
  p.time_raw = navdata_time_raw(drone_t_s);
  return encode_navdata(p);
}

TEST(FlightRecording, AtDatagramEscapingRoundTrips) {
  const std::string d = "AT*REF=1,290717696\rAT*CONFIG=2,\"a\\b\",\"x,y\"\r\n";
  const std::string e = escape_at_datagram(d);
  EXPECT_EQ(e.find('\r'), std::string::npos);
  EXPECT_EQ(e.find('\n'), std::string::npos);
  EXPECT_EQ(unescape_at_datagram(e), d);
}

TEST(FlightRecording, WhatTheRecorderWritesLoadsBackExactly) {
  const std::string dir = scratch_dir("roundtrip");
  {
    auto r = FlightRecorder::open(dir);
    ASSERT_TRUE(r.ok()) << r.error();
    RawLinkTap tap = (*r)->tap();
    tap.at(100, "AT*REF=1,290717696\r");
    tap.navdata(200, navdata_bytes(1, 0, 1.0));
    const std::vector<std::uint8_t> garbage = {1, 2, 3};
    tap.navdata(300, garbage);  // kept even though it does not parse
    const std::vector<std::uint8_t> a = {'P', 'a', 'V', 'E'}, b = {9, 8, 7, 6, 5};
    tap.video(400, a);
    tap.video(500, b);
    const RecorderStats st = (*r)->stats();
    EXPECT_EQ(st.navdata_packets, 2u);
    EXPECT_EQ(st.video_bytes, 9u);
    EXPECT_EQ(st.at_datagrams, 1u);
    EXPECT_FALSE(st.write_error);
  }
  EXPECT_TRUE(is_flight_recording_dir(dir));
  auto rec = load_flight_recording(dir);
  ASSERT_TRUE(rec.ok()) << rec.error();
  ASSERT_EQ(rec->navdata.size(), 2u);
  EXPECT_EQ(rec->navdata[0].t_arrival_ns, 200);
  EXPECT_EQ(rec->navdata[0].bytes, navdata_bytes(1, 0, 1.0));
  EXPECT_EQ(rec->navdata[1].bytes, (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(rec->video, (std::vector<std::uint8_t>{'P', 'a', 'V', 'E', 9, 8, 7, 6, 5}));
  ASSERT_EQ(rec->video_chunks.size(), 2u);
  EXPECT_EQ(rec->video_chunks[1].t_arrival_ns, 500);
  EXPECT_EQ(rec->video_chunks[1].offset, 4u);
  EXPECT_EQ(rec->video_chunks[1].bytes, 5u);
  ASSERT_EQ(rec->at.size(), 1u);
  EXPECT_EQ(rec->at[0].text, "AT*REF=1,290717696\r");
  EXPECT_EQ(rec->at[0].t_sent_ns, 100);
  fs::remove_all(dir);
}

TEST(FlightRecording, BrokenFilesAreOneLineErrors) {
  EXPECT_FALSE(load_flight_recording("/nonexistent/alight").ok());
  const std::string dir = scratch_dir("broken");
  fs::create_directories(dir);
  auto r = load_flight_recording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("not a recording"), std::string::npos) << r.error();

  // Chunks with a gap, or not covering the stream.
  EXPECT_FALSE(parse_video_chunks("t_arrival_ns,offset,bytes\n1,0,4\n2,5,3\n", 8, "x").ok());
  EXPECT_FALSE(parse_video_chunks("t_arrival_ns,offset,bytes\n1,0,4\n", 8, "x").ok());
  EXPECT_FALSE(parse_video_chunks("wrong header\n", 0, "x").ok());
  EXPECT_FALSE(parse_video_chunks("t_arrival_ns,offset,bytes\n1,0,x\n", 0, "x").ok());
  EXPECT_TRUE(parse_video_chunks("t_arrival_ns,offset,bytes\n1,0,4\n2,4,4\n", 8, "x").ok());

  // A truncated navdata recording.
  {
    std::ofstream f(fs::path(dir) / recording_files::kNavdata, std::ios::binary);
    auto h = navdata_recording_header();
    const auto rec = encode_navdata_record(5, navdata_bytes(1, 0, 1.0));
    h.insert(h.end(), rec.begin(), rec.end() - 3);
    f.write(reinterpret_cast<const char*>(h.data()), static_cast<std::streamsize>(h.size()));
  }
  r = load_flight_recording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("truncated"), std::string::npos) << r.error();
  fs::remove_all(dir);
}

// A drone whose clock is the ground clock minus 10 s: navdata at 200 Hz arriving 4 ms after
// capture, a camera switch acknowledged at 0.5 s, video at 10 fps with an IDR every 10 frames.
TEST(FlightRecording, ReplayStampsNavdataAndLabelsFramesAcrossACameraSwitch) {
  H264EncoderParams ep;
  ep.width = 160;
  ep.height = 96;
  ep.fps = 10;
  ep.keyframe_interval = 10;
  auto enc = H264Encoder::create(ep);
  ASSERT_TRUE(enc.ok()) << enc.error();

  FlightRecording rec;
  const TimeNs offset = 10 * kNsPerSecond;  // ground = drone + 10 s
  const TimeNs link = 4 * kNsPerMs;
  const TimeNs t_config_ns = offset + 496 * kNsPerMs;  // 4 ms before the ack's capture
  rec.at.push_back({offset, "AT*CONFIG=1,\"video:video_channel\",\"0\"\r"});
  rec.at.push_back({t_config_ns, "AT*CONFIG=7,\"video:video_channel\",\"1\"\r"});
  for (int i = 0; i < 300; ++i) {  // 1.5 s; the ack from 0.5 s to 0.55 s
    const double drone_t_s = 0.005 * i;
    const bool ack = drone_t_s >= 0.5 && drone_t_s < 0.55;
    const auto bytes = navdata_bytes(static_cast<std::uint32_t>(i + 1),
                                     ack ? state_bits::kCommandAck : 0u, drone_t_s);
    rec.navdata.push_back({offset + s_to_ns(drone_t_s) + link, bytes});
  }
  for (int i = 0; i < 15; ++i) {
    const TimeNs t_drone_ns = 100 * kNsPerMs * i;
    cv::Mat img(96, 160, CV_8UC1, cv::Scalar(i < 6 ? 40 : 200));
    auto packets = (*enc)->encode(img);
    ASSERT_TRUE(packets.ok()) << packets.error();
    for (const auto& pk : *packets) {
      PaveHeader h;
      h.display_width = 160;
      h.display_height = 96;
      h.frame_number = static_cast<std::uint32_t>(i + 1);
      h.timestamp_ms = static_cast<std::uint32_t>(t_drone_ns / kNsPerMs);
      h.frame_type =
          static_cast<std::uint8_t>(pk.keyframe ? PaveFrameType::kIdr : PaveFrameType::kP);
      const auto bytes = encode_pave(h, pk.data);
      rec.video_chunks.push_back({offset + t_drone_ns + 30 * kNsPerMs, rec.video.size(), bytes.size()});
      rec.video.insert(rec.video.end(), bytes.begin(), bytes.end());
    }
  }

  std::vector<DecodedNavdata> nav;
  std::vector<VideoFrame> frames;
  std::size_t at_commands = 0;
  ReplaySink sink;
  sink.navdata = [&](const DecodedNavdata& n, TimeNs) { nav.push_back(n); };
  sink.frame = [&](VideoFrame f) { frames.push_back(std::move(f)); };
  sink.at_command = [&](const AtCommand&, TimeNs) { ++at_commands; };
  auto st = replay_flight_recording(rec, ReplayParams{}, sink);
  ASSERT_TRUE(st.ok()) << st.error();
  EXPECT_EQ(at_commands, 2u);
  ASSERT_EQ(nav.size(), 300u);
  EXPECT_TRUE(st->decoder.navdata_round_trip);
  // Before the ack (packet 100): arrival minus the 10 ms prior delay, 6 ms early. After it the
  // round trip brackets the true offset: the capture time lies within the 4 ms link delay.
  EXPECT_EQ(nav[50].t_capture_ns, offset + s_to_ns(0.25) + link - 10 * kNsPerMs);
  for (std::size_t i = 101; i < nav.size(); ++i) {
    const TimeNs truth = offset + s_to_ns(0.005 * static_cast<double>(i));
    EXPECT_LE(std::abs(nav[i].t_capture_ns - truth), link) << i;
    ASSERT_TRUE(nav[i].message.has_value());
    EXPECT_NEAR(nav[i].message->altitude_m, 1.234, 1e-9);
  }
  // Frames 1-5 (before the ack at 0.5 s) are the front camera's; 6-10 wait for the IDR;
  // frame 11 (the IDR at 1.0 s) and after are the bottom camera's.
  ASSERT_FALSE(frames.empty());
  for (const auto& f : frames) {
    if (f.frame_number <= 5) {
      EXPECT_EQ(f.camera, CameraId::kFront) << f.frame_number;
    } else {
      EXPECT_GE(f.frame_number, 11u);
      EXPECT_EQ(f.camera, CameraId::kBottom) << f.frame_number;
      EXPECT_GT(f.image.at<std::uint8_t>(48, 80), 150);
    }
    EXPECT_LE(f.t_capture_ns, f.t_arrival_ns);
  }
  EXPECT_EQ(frames.back().frame_number, 15u);
  EXPECT_GT(st->decoder.frames_dropped, 0u);
}

}  // namespace
}  // namespace alight::ardrone
