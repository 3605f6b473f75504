// MP4 and GIF through libavformat/libavcodec. RGBA frames become yuv420p (BT.709, limited range)
// through swscale for H.264, or a per-frame median-cut palette for GIF. Packets are muxed as they
// come out of the encoder, so nothing but the encoder's own lookahead is buffered.
#include <cmath>
#include <cstdio>
#include <cstring>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "exports/gif_palette.h"
#include "exports/video_sink.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {

namespace {

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// SWS_FULL_CHR_H_INP takes swscale's full-resolution chroma input path: 4.5 instead of 8.3 ms
// a 1080p frame here, chroma within 0.6 levels rms of the default's.
constexpr int kScaleFlags = SWS_BILINEAR | SWS_FULL_CHR_H_INP;

class FfmpegSink final : public VideoWriter::Sink {
 public:
  FfmpegSink(const std::filesystem::path& path, VideoFormat format, int width, int height,
             double fps, const VideoOptions& options)
      : file_(path), where_(path.string()), format_(format), width_(width), height_(height) {
    try {
      open(fps, options);
    } catch (...) {
      release();
      throw;
    }
  }

  ~FfmpegSink() override { release(); }  // file_ then removes the temporary unless committed

  void add(const ImageRGBA& frame) override {
    const ImageRGBA* src = &frame;
    if (frame.width != enc_width_ || frame.height != enc_height_) src = &pad(frame);
    if (format_ != VideoFormat::Gif) return encode_packed(sws_, src->pixels.data(), src->width * 4);
    check(av_frame_make_writable(frame_), "cannot get a frame buffer");
    const GifPalette palette = median_cut_palette(*src, 256);
    map_to_palette(*src, palette, frame_->data[0], frame_->linesize[0]);
    auto* pal = reinterpret_cast<uint32_t*>(frame_->data[1]);
    for (int i = 0; i < 256; ++i) {
      const auto c = i < int(palette.colors.size()) ? palette.colors[size_t(i)]
                                                    : std::array<uint8_t, 3>{0, 0, 0};
      pal[i] = 0xFF000000u | uint32_t(c[0]) << 16 | uint32_t(c[1]) << 8 | c[2];
    }
    frame_->pts = next_pts_++;
    encode(frame_);
  }

  // Cairo's B, G, R, A straight into swscale (MP4 at an even size; the rest converts first).
  void add(const FrameBgra& frame) override {
    if (format_ == VideoFormat::Gif || frame.width != enc_width_ || frame.height != enc_height_)
      return Sink::add(frame);
    if (!sws_bgra_) sws_bgra_ = packed_to_yuv420p(AV_PIX_FMT_BGRA, "BGRA");
    encode_packed(sws_bgra_, frame.pixels, frame.stride);
  }

  void finish() override {
    encode(nullptr);  // drain the encoder's lookahead
    check(av_write_trailer(fmt_), "cannot finalise the file");
    if (!(fmt_->oformat->flags & AVFMT_NOFILE)) check(avio_closep(&fmt_->pb), "cannot close");
    release();
    file_.commit();
  }

  std::string encoder() const override { return encoder_; }

 private:
  void check(int code, const std::string& what) const {
    if (code < 0) throw Error(where_, what + ": " + av_error(code));
  }

  void open(double fps, const VideoOptions& options) {
    // x264 prints a page of statistics at INFO level; keep the terminal for our own progress
    // (only when the level is still FFmpeg's default, so a caller's choice wins).
    if (av_log_get_level() == AV_LOG_INFO) av_log_set_level(AV_LOG_WARNING);
    const bool gif = format_ == VideoFormat::Gif;
    enc_width_ = gif ? width_ : (width_ + 1) / 2 * 2;  // yuv420p: even sizes
    enc_height_ = gif ? height_ : (height_ + 1) / 2 * 2;

    // Pick the encoder: H.264 (x264) for MP4, falling back to MPEG-4 Part 2 when asked to.
    const AVCodec* codec = nullptr;
    if (gif) {
      codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
      if (!codec) throw Error(where_, "this FFmpeg build has no GIF encoder");
    } else {
      codec = avcodec_find_encoder_by_name(options.h264_encoder.c_str());
      if (!codec) {
        const std::string missing = "the H.264 encoder '" + options.h264_encoder +
                                    "' is not available in this FFmpeg (libavcodec) build";
        if (!options.allow_fallback)
          throw Error(where_, missing +
                                  "; install libx264 support (Debian: libavcodec59 with "
                                  "libx264-164) or write a .gif or a PNG folder instead");
        codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
        if (!codec)
          throw Error(where_, missing + ", and there is no mpeg4 encoder to fall back to");
        const std::string warning = where_ + ": " + missing +
                                    "; falling back to MPEG-4 Part 2 (mpeg4), which players such "
                                    "as VLC and mpv play but web browsers do not";
        if (options.on_warning)
          options.on_warning(warning);
        else
          std::fprintf(stderr, "occ: warning: %s\n", warning.c_str());
      }
    }
    encoder_ = codec->name;

    check(avformat_alloc_output_context2(&fmt_, nullptr, gif ? "gif" : "mp4",
                                         file_.temp_path().c_str()),
          "cannot create the container");
    stream_ = avformat_new_stream(fmt_, nullptr);
    if (!stream_) throw Error(where_, "cannot add a video stream");

    cc_ = avcodec_alloc_context3(codec);
    if (!cc_) throw Error(where_, "cannot allocate the encoder");
    const AVRational rate = av_d2q(fps, 100000);
    cc_->width = enc_width_;
    cc_->height = enc_height_;
    cc_->framerate = rate;
    cc_->time_base = av_inv_q(rate);
    cc_->thread_count = options.threads;
    cc_->pix_fmt = gif ? AV_PIX_FMT_PAL8 : AV_PIX_FMT_YUV420P;
    if (!gif) {
      cc_->gop_size = std::max(1, int(std::lround(fps * 2)));  // a keyframe every ~2 s: seekable
      cc_->colorspace = AVCOL_SPC_BT709;
      cc_->color_primaries = AVCOL_PRI_BT709;
      cc_->color_trc = AVCOL_TRC_BT709;
      cc_->color_range = AVCOL_RANGE_MPEG;
    }
    if (fmt_->oformat->flags & AVFMT_GLOBALHEADER) cc_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

    AVDictionary* codec_opts = nullptr;
    if (encoder_ == "libx264") {
      av_dict_set(&codec_opts, "preset", options.preset.c_str(), 0);
      av_dict_set(&codec_opts, "crf", std::to_string(options.crf).c_str(), 0);
    } else if (encoder_ == "mpeg4") {
      // Constant quantiser roughly matching the crf's quality.
      cc_->flags |= AV_CODEC_FLAG_QSCALE;
      cc_->global_quality = FF_QP2LAMBDA * std::clamp(options.crf / 6, 2, 31);
    } else if (gif) {
      // Each frame carries its own palette, so the encoder's inter-frame cropping (which compares
      // palette indices, not colours) must stay off.
      av_dict_set(&codec_opts, "gifflags", "0", 0);
    }
    const int opened = avcodec_open2(cc_, codec, &codec_opts);
    av_dict_free(&codec_opts);
    if (opened < 0 && encoder_ == "libx264")
      check(opened, "cannot open libx264 (preset '" + options.preset + "', crf " +
                        std::to_string(options.crf) + ")");
    check(opened, "cannot open the " + encoder_ + " encoder");
    check(avcodec_parameters_from_context(stream_->codecpar, cc_), "cannot set stream parameters");
    stream_->time_base = cc_->time_base;
    stream_->avg_frame_rate = rate;

    check(avio_open(&fmt_->pb, file_.temp_path().c_str(), AVIO_FLAG_WRITE),
          "cannot open for writing");
    AVDictionary* mux_opts = nullptr;
    if (gif)
      av_dict_set(&mux_opts, "loop", std::to_string(options.gif_loop).c_str(), 0);
    else
      av_dict_set(&mux_opts, "movflags", "+faststart", 0);  // moov first: browsers stream it
    const int header = avformat_write_header(fmt_, &mux_opts);
    av_dict_free(&mux_opts);
    check(header, "cannot write the header");

    frame_ = av_frame_alloc();
    packet_ = av_packet_alloc();
    if (!frame_ || !packet_) throw Error(where_, "out of memory");
    frame_->format = cc_->pix_fmt;
    frame_->width = enc_width_;
    frame_->height = enc_height_;
    check(av_frame_get_buffer(frame_, 0), "cannot allocate a frame");

    if (!gif) {
      sws_ = packed_to_yuv420p(AV_PIX_FMT_RGBA, "RGBA");
    }
  }

  // A converter from a packed 32-bit layout at the encoded size to yuv420p: BT.709 matrix into
  // limited range, matching the stream's colour tags.
  SwsContext* packed_to_yuv420p(AVPixelFormat format, const char* name) const {
    SwsContext* sws = sws_getContext(enc_width_, enc_height_, format, enc_width_, enc_height_,
                                     AV_PIX_FMT_YUV420P, kScaleFlags, nullptr, nullptr, nullptr);
    if (!sws)
      throw Error(where_, std::string("cannot set up the ") + name + " -> yuv420p conversion");
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
    return sws;
  }

  // Converts one packed frame of the encoded size into frame_ and encodes it.
  void encode_packed(SwsContext* sws, const uint8_t* pixels, int stride) {
    check(av_frame_make_writable(frame_), "cannot get a frame buffer");
    const uint8_t* planes[1] = {pixels};
    const int strides[1] = {stride};
    sws_scale(sws, planes, strides, 0, enc_height_, frame_->data, frame_->linesize);
    frame_->pts = next_pts_++;
    encode(frame_);
  }

  // The frame padded to even sizes by repeating its last column and row.
  const ImageRGBA& pad(const ImageRGBA& frame) {
    if (padded_.width != enc_width_ || padded_.height != enc_height_)
      padded_ = ImageRGBA(enc_width_, enc_height_);
    for (int y = 0; y < enc_height_; ++y) {
      const int sy = std::min(y, frame.height - 1);
      std::memcpy(padded_.at(0, y), frame.at(0, sy), size_t(frame.width) * 4);
      for (int x = frame.width; x < enc_width_; ++x)
        std::memcpy(padded_.at(x, y), frame.at(frame.width - 1, sy), 4);
    }
    return padded_;
  }

  void encode(AVFrame* frame) {
    check(avcodec_send_frame(cc_, frame), "cannot encode a frame");
    for (;;) {
      const int got = avcodec_receive_packet(cc_, packet_);
      if (got == AVERROR(EAGAIN) || got == AVERROR_EOF) return;
      check(got, "encoding failed");
      if (packet_->duration <= 0) packet_->duration = 1;
      av_packet_rescale_ts(packet_, cc_->time_base, stream_->time_base);
      packet_->stream_index = stream_->index;
      check(av_interleaved_write_frame(fmt_, packet_), "cannot write (disk full?)");
    }
  }

  void release() {
    if (sws_) sws_freeContext(sws_);
    if (sws_bgra_) sws_freeContext(sws_bgra_);
    sws_ = sws_bgra_ = nullptr;
    av_frame_free(&frame_);
    av_packet_free(&packet_);
    avcodec_free_context(&cc_);
    if (fmt_) {
      if (fmt_->pb && !(fmt_->oformat->flags & AVFMT_NOFILE)) avio_closep(&fmt_->pb);
      avformat_free_context(fmt_);
      fmt_ = nullptr;
    }
  }

  AtomicFile file_;  // first member: outlives the FFmpeg handles, removes the temp if unfinished
  std::string where_;
  VideoFormat format_;
  int width_, height_;
  int enc_width_ = 0, enc_height_ = 0;
  std::string encoder_;
  AVFormatContext* fmt_ = nullptr;
  AVStream* stream_ = nullptr;
  AVCodecContext* cc_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  SwsContext* sws_ = nullptr;       // RGBA frames
  SwsContext* sws_bgra_ = nullptr;  // B, G, R, A frames, made on the first one
  ImageRGBA padded_;
  int64_t next_pts_ = 0;
};

}  // namespace

std::unique_ptr<VideoWriter::Sink> open_ffmpeg_sink(const std::filesystem::path& path,
                                                    VideoFormat format, int width, int height,
                                                    double fps, const VideoOptions& options) {
  return std::make_unique<FfmpegSink>(path, format, width, height, fps, options);
}

bool VideoWriter::h264_available(const std::string& encoder) {
  return avcodec_find_encoder_by_name(encoder.c_str()) != nullptr;
}

}  // namespace occ
