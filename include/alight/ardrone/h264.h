#pragma once
// H.264 through FFmpeg's libavcodec (FFmpeg 5.1): a decoder for the drone's stream and an
// x264 encoder (baseline profile, zero latency) for the emulator. FFmpeg types stay in the .cpp.
//
// The decoder is robust to garbage: libavcodec's errors are counted, never thrown, and a
// corrupt access unit only costs the pictures that depend on it.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "alight/core/result.h"

namespace alight::ardrone {

enum class PictureFormat { kGray, kBgr };  ///< CV_8UC1 or CV_8UC3

struct H264DecoderStats {
  std::uint64_t packets = 0;   ///< access units given to decode()
  std::uint64_t pictures = 0;  ///< pictures out
  std::uint64_t errors = 0;    ///< packets libavcodec rejected, failed conversions
};

class H264Decoder {
 public:
  struct Params {
    PictureFormat format = PictureFormat::kGray;
    /// Silences libavcodec's stderr logging (process-wide: av_log_set_level).
    bool quiet_ffmpeg_log = true;
  };
  /// Fails only when libavcodec has no H.264 decoder or cannot allocate one.
  static Result<std::unique_ptr<H264Decoder>> create(Params params);
  ~H264Decoder();
  H264Decoder(const H264Decoder&) = delete;
  H264Decoder& operator=(const H264Decoder&) = delete;

  /// Decodes one access unit (a PaVE payload); returns the pictures that came out (usually one,
  /// none while waiting for a keyframe or after an error). Each picture is freshly allocated.
  std::vector<cv::Mat> decode(std::span<const std::uint8_t> access_unit);
  /// End of stream: returns the pictures still inside the decoder; decoding may continue after.
  std::vector<cv::Mat> flush();

  const H264DecoderStats& stats() const;

 private:
  struct Impl;
  explicit H264Decoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct H264EncoderParams {
  int width = 640;  ///< pixels (the drone streams 640x360)
  int height = 360;
  int fps = 30;                     ///< frames per second (time base 1/fps)
  int keyframe_interval = 30;       ///< frames between IDR frames (GOP size)
  int bitrate_bps = 1'500'000;      ///< target bitrate
  std::string preset = "veryfast";  ///< x264 preset
  bool quiet_ffmpeg_log = true;     ///< silence libavcodec's / libx264's own stderr messages
  /// An error message, or empty when valid.
  std::string validate() const;
};

struct H264Packet {
  std::vector<std::uint8_t> data;  ///< Annex B, SPS/PPS in front of every keyframe
  bool keyframe = false;
  std::int64_t frame_index = 0;  ///< presentation index, in frames
};

class H264Encoder {
 public:
  /// Fails with a clear message when libavcodec has no libx264 or the params are invalid.
  static Result<std::unique_ptr<H264Encoder>> create(const H264EncoderParams& params);
  ~H264Encoder();
  H264Encoder(const H264Encoder&) = delete;
  H264Encoder& operator=(const H264Encoder&) = delete;

  /// Encodes one picture (CV_8UC1 or CV_8UC3 BGR, any size: resized to the params' size);
  /// zerolatency returns one packet per picture.
  Result<std::vector<H264Packet>> encode(const cv::Mat& image);
  /// Forces the next picture to be an IDR frame (e.g. when a client connects).
  void request_keyframe();
  /// Drains the encoder at end of stream.
  Result<std::vector<H264Packet>> flush();

 private:
  struct Impl;
  explicit H264Encoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Pictures through x264 and back through libavcodec's decoder, in stream order: what a link
/// delivers (the simulator's camera, SensorParams::video_h264_kbps, and `alight slam --h264`).
class H264RoundTrip {
 public:
  static Result<std::unique_ptr<H264RoundTrip>> create(const H264EncoderParams& params);
  /// The decoded picture (grey, CV_8UC1), or an empty Mat when the decoder gave none (the frame
  /// is lost); an error only when the encoder failed.
  Result<cv::Mat> pass(const cv::Mat& picture);
  /// The next picture is an IDR frame (the drone restarts its stream at a camera switch).
  void request_keyframe() { encoder_->request_keyframe(); }

 private:
  H264RoundTrip(std::unique_ptr<H264Encoder> e, std::unique_ptr<H264Decoder> d)
      : encoder_(std::move(e)), decoder_(std::move(d)) {}
  std::unique_ptr<H264Encoder> encoder_;
  std::unique_ptr<H264Decoder> decoder_;
};

/// Sizes of the leading SPS and PPS NAL units of an Annex B access unit, start codes included
/// (for PaVE's header1_size / header2_size); 0 when absent or larger than 255.
struct ParameterSetSizes {
  std::uint8_t sps = 0;
  std::uint8_t pps = 0;
};
ParameterSetSizes h264_parameter_set_sizes(std::span<const std::uint8_t> access_unit);

}  // namespace alight::ardrone
