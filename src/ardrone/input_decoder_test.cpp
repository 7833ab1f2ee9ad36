// The input decoder's camera labels around a switch, on hand-made packets with known capture
// times (ground clock = drone clock - 1000 s, 2 ms navdata link delay).
#include "alight/ardrone/input_decoder.h"

#include <gtest/gtest.h>

#include "alight/ardrone/at_command.h"
#include "alight/ardrone/navdata.h"

namespace alight::ardrone {
namespace {

constexpr TimeNs kDroneClockOffsetNs = 1000 * kNsPerSecond;
constexpr TimeNs kNavdataLinkNs = 2 * kNsPerMs;

class Link {
 public:
  explicit Link(TimeNs navdata_link_ns = kNavdataLinkNs) : navdata_link_ns_(navdata_link_ns) {}
  /// One navdata packet captured at t_capture_ns (ground clock); ack sets state bit 6.
  void navdata(TimeNs t_capture_ns, bool ack) {
    NavdataPacket p;
    p.sequence = sequence_++;
    p.state = ack ? state_bits::kCommandAck : 0u;
    p.demo = NavdataDemo{};
    p.time_raw = navdata_time_raw(ns_to_s(t_capture_ns + kDroneClockOffsetNs));
    ASSERT_TRUE(decoder.on_navdata(encode_navdata(p), t_capture_ns + navdata_link_ns_));
  }
  /// One decoded picture captured at t_capture_ns, arriving at t_arrival_ns.
  std::vector<VideoFrame> frame(TimeNs t_capture_ns, TimeNs t_arrival_ns, bool idr) {
    PaveHeader h;
    h.frame_number = ++frame_number_;
    h.timestamp_ms = static_cast<std::uint32_t>((t_capture_ns + kDroneClockOffsetNs) / kNsPerMs);
    h.frame_type = static_cast<std::uint8_t>(idr ? PaveFrameType::kIdr : PaveFrameType::kP);
    std::vector<cv::Mat> pictures{cv::Mat(8, 8, CV_8UC1, cv::Scalar(0))};
    return decoder.on_video_frame(h, std::move(pictures), t_arrival_ns);
  }
  void send_switch(CameraId id, TimeNs t_sent_ns) {
    decoder.on_at_sent(encoder_.config(kVideoChannelKey, video_channel_value(id)), t_sent_ns);
  }

  InputDecoder decoder;

 private:
  TimeNs navdata_link_ns_;
  AtEncoder encoder_;
  std::uint32_t sequence_ = 1;
  std::uint32_t frame_number_ = 0;
};

TimeNs ms(double v) { return static_cast<TimeNs>(v * kNsPerMs); }

// GIVEN a switch to the bottom camera WHEN a frame captured after the CONFIG went out arrives
// before the navdata that acknowledges it THEN it is dropped, never labelled as the front camera;
// a frame captured before the CONFIG keeps the front label; the first IDR after the ack is bottom.
TEST(InputDecoder, AFrameThatOvertakesTheSwitchAckIsNeverMislabelled) {
  Link link;
  for (int i = 0; i <= 20; ++i) link.navdata(ms(5.0 * i), false);  // clock synced, 0-100 ms
  link.send_switch(CameraId::kBottom, ms(100));
  EXPECT_EQ(link.decoder.requested_camera(), CameraId::kBottom);

  // Without a round trip yet, the navdata clock takes the prior 10 ms link delay for the real
  // 2 ms, so the capture times it gives are 8 ms early: the times below keep a wider margin.
  auto early = link.frame(ms(88), ms(103), false);  // captured before the CONFIG left
  ASSERT_EQ(early.size(), 1u);
  EXPECT_EQ(early[0].camera, CameraId::kFront);
  EXPECT_NEAR(ns_to_ms(early[0].t_capture_ns), 88.0, 8.5);

  EXPECT_TRUE(link.frame(ms(112), ms(114), true).empty());  // the new picture overtook the ack
  EXPECT_EQ(link.decoder.stats().frames_dropped, 1u);

  link.navdata(ms(115), true);                               // the ack
  EXPECT_TRUE(link.frame(ms(130), ms(132), false).empty());  // no IDR yet
  auto first = link.frame(ms(140), ms(142), true);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].camera, CameraId::kBottom);
  EXPECT_EQ(link.decoder.streaming_camera(), CameraId::kBottom);
  EXPECT_EQ(link.decoder.stats().frames_dropped, 2u);
  EXPECT_EQ(link.decoder.stats().frames_delivered, 2u);
}

// GIVEN a clock whose offset estimate is 14 ms early (a slow first round trip: its lower bound is
// 30 ms below the truth, the arrivals' upper bound 2 ms above) WHEN a picture captured 1 ms after
// the switch's CONFIG went out arrives before the ack THEN it is dropped, not labelled as the
// front camera (the estimated capture time, 87 ms, is before the CONFIG; the latest possible one
// is not); a picture captured 3 ms before the CONFIG still keeps the front label.
TEST(InputDecoder, AnEarlyClockEstimateDoesNotMislabelANewPicture) {
  Link link;
  for (int i = 0; i <= 12; ++i) link.navdata(ms(5.0 * i), false);
  AtEncoder encoder;
  link.decoder.on_at_sent(encoder.config("general:navdata_demo", "FALSE"), ms(60));
  for (int i = 13; i <= 17; ++i) link.navdata(ms(5.0 * i), false);
  link.navdata(ms(90), true);  // received at 60 ms, acknowledged only in the packet of 90 ms
  link.navdata(ms(95), false);
  ASSERT_TRUE(link.decoder.stats().navdata_round_trip);

  link.send_switch(CameraId::kBottom, ms(100));
  auto before = link.frame(ms(97), ms(99), false);
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0].camera, CameraId::kFront);
  EXPECT_NEAR(ns_to_ms(before[0].t_capture_ns), 83.0, 0.5);  // the early estimate itself

  EXPECT_TRUE(link.frame(ms(101), ms(103), true).empty());
  EXPECT_EQ(link.decoder.stats().frames_dropped, 1u);
  link.navdata(ms(105), true);
  auto first = link.frame(ms(110), ms(112), true);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].camera, CameraId::kBottom);
}

// GIVEN a fast navdata link (50 us: the clock offset's upper bound is that tight) WHEN a picture
// taken 0.3 ms after the switch's CONFIG went out carries the PaVE stamp of the whole millisecond
// before it THEN it is dropped, not labelled as the front camera; a picture of the millisecond
// before keeps the front label. (A loopback CI run of ArdroneDriver.FliesAFakeDroneOverLoopback
// labelled a bottom picture front this way.)
TEST(InputDecoder, APictureStampedInTheMillisecondOfTheSwitchIsNotTheOldCamera) {
  Link link(ms(0.05));
  for (int i = 0; i <= 20; ++i) link.navdata(ms(5.0 * i), false);
  link.send_switch(CameraId::kBottom, ms(100.3));
  auto before = link.frame(ms(99.2), ms(99.4), false);  // stamped 99 ms
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0].camera, CameraId::kFront);
  EXPECT_TRUE(link.frame(ms(100.6), ms(100.8), true).empty());  // stamped 100 ms
  EXPECT_EQ(link.decoder.stats().frames_dropped, 1u);
}

// GIVEN a switch whose ack never arrives WHEN the give-up time has passed THEN the next IDR
// starts the new camera's label (the stream does not stay dark forever).
TEST(InputDecoder, ASwitchWithoutAckGivesUpWaiting) {
  Link link;
  for (int i = 0; i <= 20; ++i) link.navdata(ms(5.0 * i), false);
  link.send_switch(CameraId::kBottom, ms(100));
  const TimeNs give_up = InputDecoderParams{}.switch_give_up_ns;
  EXPECT_TRUE(link.frame(ms(200), ms(205), true).empty());
  for (int i = 21; i * ms(5) < ms(100) + give_up + ms(50); ++i) link.navdata(ms(5.0 * i), false);
  const TimeNs t = ms(100) + give_up + ms(40);
  auto late = link.frame(t, t + ms(5), true);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].camera, CameraId::kBottom);
}

}  // namespace
}  // namespace alight::ardrone
