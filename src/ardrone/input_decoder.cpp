#include "alight/ardrone/input_decoder.h"

#include <fmt/format.h>

#include <algorithm>

namespace alight::ardrone {

const char* video_channel_value(CameraId id) { return id == CameraId::kFront ? "0" : "1"; }

InputDecoder::InputDecoder(InputDecoderParams params)
    : params_(params),
      navdata_clock_(LinkClockParams{2e-4, 2048 * kNsPerSecond, params.navdata_prior_delay_ns}),
      video_clock_(LinkClockParams{2e-4, 0, params.video_prior_delay_ns}),
      requested_camera_(params.initial_camera),
      streaming_camera_(params.initial_camera) {}

InputDecoderStats InputDecoder::stats() const {
  InputDecoderStats s = stats_;
  s.navdata = receiver_.stats();
  s.last_state_bits = last_state_bits_;
  s.navdata_round_trip = navdata_clock_.has_round_trip();
  return s;
}

void InputDecoder::on_at_sent(std::string_view datagram, TimeNs t_sent_ns) {
  for (const auto& c : at_parser_.parse(datagram)) {
    if (c.name != "CONFIG") continue;
    const auto cfg = decode_config(c);
    if (!cfg) continue;
    const std::string kv = cfg->key + "=" + cfg->value;
    if (!config_sent_ns_ || kv != config_in_flight_) {
      config_sent_ns_ = t_sent_ns;  // the first send of this key: a resend only widens the bound
      config_in_flight_ = kv;
    }
    if (cfg->key == kVideoChannelKey) {
      const CameraId id = cfg->value == "1" ? CameraId::kBottom : CameraId::kFront;
      if (id != requested_camera_) {
        requested_camera_ = id;
        switch_phase_ = SwitchPhase::kAwaitAck;
        switch_sent_ns_ = t_sent_ns;  // frames captured from now on may show either camera
      }
    }
  }
}

std::optional<DecodedNavdata> InputDecoder::on_navdata(std::span<const std::uint8_t> bytes,
                                                       TimeNs t_arrival_ns) {
  auto pkt = receiver_.accept(bytes);
  if (!pkt) return std::nullopt;
  const std::uint32_t prev_bits = last_state_bits_;
  last_state_bits_ = pkt->state;

  // Capture time: the drone's time option through the link clock, else arrival - delay.
  TimeNs t_capture;
  std::optional<TimeNs> drone_ns;
  if (pkt->time_raw) {
    drone_ns = s_to_ns(navdata_time_s(*pkt->time_raw));
    t_capture = navdata_clock_.on_arrival(*drone_ns, t_arrival_ns);
  } else {
    t_capture = t_arrival_ns - (navdata_clock_.synced() ? navdata_clock_.last_delay_ns()
                                                        : params_.navdata_prior_delay_ns);
  }
  stats_.navdata_delay_ms = ns_to_ms(t_arrival_ns - t_capture);

  // The acknowledgement of the CONFIG in flight: a round trip, and maybe a camera switch.
  const bool ack_now = pkt->state & state_bits::kCommandAck;
  const bool ack_before = prev_bits & state_bits::kCommandAck;
  if (ack_now && !ack_before && config_sent_ns_) {
    if (drone_ns) navdata_clock_.on_round_trip(*config_sent_ns_, *drone_ns);
    const std::string wanted =
        fmt::format("{}={}", kVideoChannelKey, video_channel_value(requested_camera_));
    if (switch_phase_ == SwitchPhase::kAwaitAck && config_in_flight_ == wanted) {
      switch_phase_ = SwitchPhase::kAwaitIdr;
      switch_ack_capture_ns_ = t_capture;  // frames captured after this are the new camera's
    }
    config_sent_ns_.reset();
    config_in_flight_.clear();
  }

  DecodedNavdata out;
  out.t_capture_ns = t_capture;
  if (pkt->demo) out.message = to_navdata_message(*pkt, t_capture, t_arrival_ns);
  out.packet = std::move(*pkt);
  return out;
}

std::vector<VideoFrame> InputDecoder::on_video_frame(const PaveHeader& header,
                                                     std::vector<cv::Mat> pictures,
                                                     TimeNs t_arrival_ns) {
  const TimeNs ts_ns = static_cast<TimeNs>(header.timestamp_ms) * kNsPerMs;
  TimeNs t_capture = video_clock_.on_arrival(ts_ns, t_arrival_ns);
  TimeNs t_latest_capture = t_arrival_ns;  // no later than its arrival, whatever the clocks say
  if (auto g = navdata_clock_.to_ground(ts_ns);
      g && *g <= t_arrival_ns && t_arrival_ns - *g <= kNsPerSecond) {
    t_capture = *g;  // the PaVE timestamp and the navdata time share the drone's clock
    // The stamp is whole milliseconds: the picture was taken up to 1 ms after it says.
    t_latest_capture = std::min(*navdata_clock_.latest_ground(ts_ns + kNsPerMs - 1), t_arrival_ns);
  }
  stats_.video_delay_ms = ns_to_ms(t_arrival_ns - t_capture);

  std::vector<VideoFrame> out;
  // Whether a frame may show the new camera is decided on its latest possible capture time: the
  // estimate t_capture can be early by half the width of the round trip that bounds the clock
  // offset (tens of ms on a loaded link), enough to call a new picture an old one.
  if (switch_phase_ == SwitchPhase::kAwaitAck && t_latest_capture >= switch_sent_ns_) {
    // The drone may already stream the new camera while its ack is still on the way (the video
    // link can be faster than the navdata one): neither label is safe, so the frame is dropped.
    // Without an ack for switch_give_up_ns, the switch is taken as done, the IDR wait follows.
    if (t_arrival_ns - switch_sent_ns_ <= params_.switch_give_up_ns) {
      stats_.frames_dropped += pictures.size();
      return out;
    }
    switch_phase_ = SwitchPhase::kAwaitIdr;
    switch_ack_capture_ns_ = switch_sent_ns_;
  }
  if (switch_phase_ == SwitchPhase::kAwaitIdr) {
    const bool idr = header.frame_type == static_cast<std::uint8_t>(PaveFrameType::kIdr);
    const bool stale_wait = t_arrival_ns - switch_ack_capture_ns_ > params_.switch_give_up_ns;
    if ((idr && t_capture > switch_ack_capture_ns_) || stale_wait) {
      streaming_camera_ = requested_camera_;
      switch_phase_ = SwitchPhase::kIdle;
    } else {
      stats_.frames_dropped += pictures.size();
      return out;
    }
  }
  for (auto& img : pictures) {
    VideoFrame v;
    v.t_capture_ns = t_capture;
    v.t_arrival_ns = t_arrival_ns;
    v.frame_number = header.frame_number;
    v.camera = streaming_camera_;
    v.image = std::move(img);
    out.push_back(std::move(v));
    ++stats_.frames_delivered;
  }
  return out;
}

}  // namespace alight::ardrone
