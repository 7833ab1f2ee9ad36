#include "alight/ardrone/h264.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace alight::ardrone {

namespace {

std::string av_error(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(err, buf, sizeof(buf));
  return buf;
}

struct CodecContextDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};
using CodecContextPtr = std::unique_ptr<AVCodecContext, CodecContextDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;

}  // namespace

// --- decoder ------------------------------------------------------------------------------

struct H264Decoder::Impl {
  Params params;
  CodecContextPtr ctx;
  FramePtr frame;
  PacketPtr packet;
  SwsContext* sws = nullptr;  // sws_getCachedContext manages it
  H264DecoderStats stats;

  ~Impl() { sws_freeContext(sws); }

  void receive_all(std::vector<cv::Mat>* out) {
    for (;;) {
      const int r = avcodec_receive_frame(ctx.get(), frame.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) {
        ++stats.errors;
        return;
      }
      cv::Mat m = convert(*frame);
      av_frame_unref(frame.get());
      if (m.empty()) {
        ++stats.errors;
        continue;
      }
      ++stats.pictures;
      out->push_back(std::move(m));
    }
  }

  cv::Mat convert(const AVFrame& f) {
    if (f.width <= 0 || f.height <= 0 || f.format < 0) return {};
    const bool gray = params.format == PictureFormat::kGray;
    sws = sws_getCachedContext(sws, f.width, f.height, static_cast<AVPixelFormat>(f.format),
                               f.width, f.height, gray ? AV_PIX_FMT_GRAY8 : AV_PIX_FMT_BGR24,
                               SWS_BILINEAR, nullptr, nullptr, nullptr);
    if (!sws) return {};
    cv::Mat out(f.height, f.width, gray ? CV_8UC1 : CV_8UC3);
    std::uint8_t* dst[4] = {out.data, nullptr, nullptr, nullptr};
    int dst_stride[4] = {static_cast<int>(out.step[0]), 0, 0, 0};
    const int rows = sws_scale(sws, f.data, f.linesize, 0, f.height, dst, dst_stride);
    if (rows != f.height) return {};
    return out;
  }
};

H264Decoder::H264Decoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
H264Decoder::~H264Decoder() = default;

Result<std::unique_ptr<H264Decoder>> H264Decoder::create(Params params) {
  if (params.quiet_ffmpeg_log) av_log_set_level(AV_LOG_QUIET);
  const AVCodec* codec = avcodec_find_decoder(AV_CODEC_ID_H264);
  if (!codec) return make_error("h264: libavcodec has no H.264 decoder");
  auto impl = std::make_unique<Impl>();
  impl->params = params;
  impl->ctx.reset(avcodec_alloc_context3(codec));
  impl->frame.reset(av_frame_alloc());
  impl->packet.reset(av_packet_alloc());
  if (!impl->ctx || !impl->frame || !impl->packet) return make_error("h264: out of memory");
  impl->ctx->flags |= AV_CODEC_FLAG_LOW_DELAY;  // output each picture as soon as it is decoded
  impl->ctx->thread_count = 1;                  // no frame-threading delay
  const int r = avcodec_open2(impl->ctx.get(), codec, nullptr);
  if (r < 0) return make_error("h264: cannot open the decoder: " + av_error(r));
  return std::unique_ptr<H264Decoder>(new H264Decoder(std::move(impl)));
}

std::vector<cv::Mat> H264Decoder::decode(std::span<const std::uint8_t> access_unit) {
  std::vector<cv::Mat> out;
  Impl& d = *impl_;
  ++d.stats.packets;
  if (access_unit.empty()) return out;
  if (access_unit.size() > static_cast<std::size_t>(INT32_MAX - AV_INPUT_BUFFER_PADDING_SIZE)) {
    ++d.stats.errors;
    return out;
  }
  // av_new_packet adds the zeroed padding libavcodec's bitstream readers may touch.
  if (av_new_packet(d.packet.get(), static_cast<int>(access_unit.size())) < 0) {
    ++d.stats.errors;
    return out;
  }
  std::copy(access_unit.begin(), access_unit.end(), d.packet->data);
  int r = avcodec_send_packet(d.ctx.get(), d.packet.get());
  if (r == AVERROR(EAGAIN)) {  // output pending: drain, then retry once
    d.receive_all(&out);
    r = avcodec_send_packet(d.ctx.get(), d.packet.get());
  }
  av_packet_unref(d.packet.get());
  if (r < 0) ++d.stats.errors;
  d.receive_all(&out);
  return out;
}

std::vector<cv::Mat> H264Decoder::flush() {
  std::vector<cv::Mat> out;
  Impl& d = *impl_;
  if (avcodec_send_packet(d.ctx.get(), nullptr) >= 0) d.receive_all(&out);
  avcodec_flush_buffers(d.ctx.get());  // leaves draining mode: decode() works again
  return out;
}

const H264DecoderStats& H264Decoder::stats() const { return impl_->stats; }

// --- encoder ------------------------------------------------------------------------------

std::string H264EncoderParams::validate() const {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    return fmt::format("h264: size {}x{} must be positive and even", width, height);
  if (width > 4096 || height > 4096)
    return fmt::format("h264: size {}x{} too large", width, height);
  if (fps <= 0 || fps > 240) return fmt::format("h264: fps {} out of (0, 240]", fps);
  if (keyframe_interval <= 0) return "h264: keyframe_interval must be positive";
  if (bitrate_bps < 10'000) return fmt::format("h264: bitrate {} bps too low", bitrate_bps);
  return {};
}

struct H264Encoder::Impl {
  H264EncoderParams params;
  CodecContextPtr ctx;
  FramePtr frame;
  PacketPtr packet;
  SwsContext* sws = nullptr;
  std::int64_t next_pts = 0;
  bool force_keyframe = false;

  ~Impl() { sws_freeContext(sws); }

  Result<std::vector<H264Packet>> receive_all() {
    std::vector<H264Packet> out;
    for (;;) {
      const int r = avcodec_receive_packet(ctx.get(), packet.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return out;
      if (r < 0) return make_error("h264: encoding failed: " + av_error(r));
      H264Packet p;
      p.data.assign(packet->data, packet->data + packet->size);
      p.keyframe = (packet->flags & AV_PKT_FLAG_KEY) != 0;
      p.frame_index = packet->pts;
      av_packet_unref(packet.get());
      out.push_back(std::move(p));
    }
  }
};

H264Encoder::H264Encoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
H264Encoder::~H264Encoder() = default;

Result<std::unique_ptr<H264Encoder>> H264Encoder::create(const H264EncoderParams& params) {
  if (auto e = params.validate(); !e.empty()) return make_error(e);
  if (params.quiet_ffmpeg_log) av_log_set_level(AV_LOG_QUIET);
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) return make_error("h264: libavcodec was built without libx264");
  auto impl = std::make_unique<Impl>();
  impl->params = params;
  impl->ctx.reset(avcodec_alloc_context3(codec));
  impl->frame.reset(av_frame_alloc());
  impl->packet.reset(av_packet_alloc());
  if (!impl->ctx || !impl->frame || !impl->packet) return make_error("h264: out of memory");
  AVCodecContext* c = impl->ctx.get();
  c->width = params.width;
  c->height = params.height;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->time_base = AVRational{1, params.fps};
  c->framerate = AVRational{params.fps, 1};
  c->gop_size = params.keyframe_interval;
  c->keyint_min = params.keyframe_interval;
  c->max_b_frames = 0;
  c->bit_rate = params.bitrate_bps;
  c->thread_count = 1;
  // No AV_CODEC_FLAG_GLOBAL_HEADER: SPS/PPS are repeated in front of every keyframe, as the
  // drone does, so a client can join the stream at any IDR frame.
  av_opt_set(c->priv_data, "preset", params.preset.c_str(), 0);
  av_opt_set(c->priv_data, "tune", "zerolatency", 0);
  av_opt_set(c->priv_data, "profile", "baseline", 0);
  // No scene-cut keyframes: IDR frames exactly every keyframe_interval.
  av_opt_set(c->priv_data, "x264-params", "scenecut=0", 0);
  const int r = avcodec_open2(c, codec, nullptr);
  if (r < 0) return make_error("h264: cannot open libx264: " + av_error(r));

  AVFrame* f = impl->frame.get();
  f->format = c->pix_fmt;
  f->width = c->width;
  f->height = c->height;
  if (av_frame_get_buffer(f, 0) < 0) return make_error("h264: out of memory for a frame");
  return std::unique_ptr<H264Encoder>(new H264Encoder(std::move(impl)));
}

Result<std::vector<H264Packet>> H264Encoder::encode(const cv::Mat& image) {
  Impl& e = *impl_;
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return make_error("h264: the encoder takes CV_8UC1 or CV_8UC3 pictures");
  cv::Mat src = image;
  if (src.cols != e.params.width || src.rows != e.params.height)
    cv::resize(image, src, cv::Size(e.params.width, e.params.height), 0, 0, cv::INTER_AREA);
  if (!src.isContinuous()) src = src.clone();
  const bool gray = src.channels() == 1;
  e.sws = sws_getCachedContext(
      e.sws, src.cols, src.rows, gray ? AV_PIX_FMT_GRAY8 : AV_PIX_FMT_BGR24, e.params.width,
      e.params.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!e.sws) return make_error("h264: no colour conversion to YUV420P");
  if (av_frame_make_writable(e.frame.get()) < 0) return make_error("h264: frame not writable");
  const std::uint8_t* src_planes[4] = {src.data, nullptr, nullptr, nullptr};
  const int src_stride[4] = {static_cast<int>(src.step[0]), 0, 0, 0};
  sws_scale(e.sws, src_planes, src_stride, 0, src.rows, e.frame->data, e.frame->linesize);
  e.frame->pts = e.next_pts++;
  e.frame->pict_type = e.force_keyframe ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
  e.force_keyframe = false;
  const int r = avcodec_send_frame(e.ctx.get(), e.frame.get());
  if (r < 0) return make_error("h264: encoder rejected a frame: " + av_error(r));
  return e.receive_all();
}

void H264Encoder::request_keyframe() { impl_->force_keyframe = true; }

Result<std::unique_ptr<H264RoundTrip>> H264RoundTrip::create(const H264EncoderParams& params) {
  auto e = H264Encoder::create(params);
  if (!e) return make_error(e.error());
  H264Decoder::Params dp;
  dp.quiet_ffmpeg_log = params.quiet_ffmpeg_log;
  auto d = H264Decoder::create(dp);
  if (!d) return make_error(d.error());
  return std::unique_ptr<H264RoundTrip>(new H264RoundTrip(std::move(*e), std::move(*d)));
}

Result<cv::Mat> H264RoundTrip::pass(const cv::Mat& picture) {
  auto packets = encoder_->encode(picture);
  if (!packets) return make_error(packets.error());
  cv::Mat out;
  for (const auto& pk : *packets)
    for (auto& pic : decoder_->decode(pk.data)) out = std::move(pic);
  return out;
}

Result<std::vector<H264Packet>> H264Encoder::flush() {
  const int r = avcodec_send_frame(impl_->ctx.get(), nullptr);
  if (r < 0 && r != AVERROR_EOF) return make_error("h264: cannot flush: " + av_error(r));
  return impl_->receive_all();
}

// --- Annex B ------------------------------------------------------------------------------

ParameterSetSizes h264_parameter_set_sizes(std::span<const std::uint8_t> au) {
  // Finds NAL units: start codes 00 00 01 or 00 00 00 01.
  struct Nal {
    std::size_t begin;  // of the start code
    int type;
  };
  std::vector<Nal> nals;
  for (std::size_t i = 0; i + 3 < au.size() && nals.size() < 3; ++i) {
    if (au[i] == 0 && au[i + 1] == 0 && au[i + 2] == 1) {
      const std::size_t begin = (i > 0 && au[i - 1] == 0) ? i - 1 : i;
      nals.push_back({begin, au[i + 3] & 0x1F});
      i += 2;
    }
  }
  ParameterSetSizes s;
  auto size_of = [&](std::size_t k) {
    const std::size_t end = k + 1 < nals.size() ? nals[k + 1].begin : au.size();
    const std::size_t n = end - nals[k].begin;
    return static_cast<std::uint8_t>(n <= 255 ? n : 0);
  };
  if (nals.size() >= 2 && nals[0].type == 7 && nals[1].type == 8) {
    s.sps = size_of(0);
    s.pps = size_of(1);
  }
  return s;
}

}  // namespace alight::ardrone
