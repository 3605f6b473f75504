// Streaming video output: MP4 (H.264 yuv420p via libx264, browser-playable), animated GIF, or a
// folder of PNG frames. Frames go to the encoder as they arrive, so memory stays flat however
// long the video. Output is atomic: everything is written under a temporary name and renamed
// into place by close(); a writer destroyed before close() (an exception, Ctrl-C unwinding)
// removes its temporary and leaves any existing file at the destination untouched.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "scenes/image.h"

namespace occ {

enum class VideoFormat { Mp4, Gif, PngSequence };
std::string_view video_format_name(VideoFormat f);  // "mp4", "gif", "png"

// ".mp4" -> Mp4, ".gif" -> Gif, a path ending in '/' or without an extension (or an existing
// directory) -> PngSequence; nullopt for anything else (".avi", ".png", ...).
std::optional<VideoFormat> video_format_for_path(const std::filesystem::path& path);

struct VideoOptions {
  // MP4. crf: x264 constant rate factor (0 = lossless .. 51; 18 looks transparent for renders,
  // 23 is x264's default). preset: x264 speed/size trade-off, "ultrafast" .. "veryslow".
  int crf = 20;
  std::string preset = "veryfast";
  // The H.264 encoder to use; tests name a missing one to exercise the fallback.
  std::string h264_encoder = "libx264";
  // When the H.264 encoder is missing: true writes MPEG-4 Part 2 (mpeg4) into the .mp4 and
  // reports it through on_warning; false throws occ::Error naming the path and the fix.
  bool allow_fallback = true;
  int threads = 0;  // encoder threads, 0 = automatic
  // Receives one-line warnings (the codec fallback); nullptr = print to stderr.
  std::function<void(const std::string&)> on_warning;

  // GIF: loop forever (0) or this many times. Colours are quantised per frame (median cut to 256).
  int gif_loop = 0;

  // PNG sequences: frame_00000.png, frame_00001.png, ... (zlib level as in exports/png.h).
  int png_compression_level = 1;
};

// A frame as B, G, R, A bytes (what a raster Canvas holds: Canvas::raster_pixels), opaque, each
// row `stride` bytes: encoders take it as it is, without a conversion to ImageRGBA first.
struct FrameBgra {
  const uint8_t* pixels = nullptr;
  int width = 0, height = 0, stride = 0;
};

class VideoWriter {
 public:
  VideoWriter();
  ~VideoWriter();  // removes the temporary output unless close() succeeded
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Starts a video of width x height pixels at fps frames per second; the format follows the
  // path (video_format_for_path). MP4 needs even sizes for yuv420p: an odd width or height is
  // padded by repeating the last column/row. Throws occ::Error naming the path for an unknown
  // extension, a path that cannot be written, sizes outside 2..16384, fps outside (0, 240] or a
  // missing encoder (see allow_fallback).
  void open(const std::filesystem::path& path, int width, int height, double fps,
            const VideoOptions& options = {});
  // Encodes one frame; it must be width x height. Throws occ::Error on a size mismatch or a
  // write failure (the writer is then closed and its temporary removed).
  void add_frame(const ImageRGBA& frame);
  // The same for a B, G, R, A frame (MP4: swscale reads it directly).
  void add_frame(const FrameBgra& frame);
  // Flushes the encoder, finalises the file (MP4: moov atom moved to the front, "+faststart")
  // and renames it into place. Throws occ::Error naming the path when no frame was added or the
  // final write fails.
  void close();
  // Drops the output without writing anything (what the destructor does when not closed).
  void abort();

  bool is_open() const;
  int64_t frame_count() const;
  VideoFormat format() const;
  // The encoder actually used: "libx264", "mpeg4" (fallback), "gif" or "png".
  std::string encoder_name() const;
  const std::filesystem::path& path() const;

  // Whether libavcodec here has the named H.264 encoder.
  static bool h264_available(const std::string& encoder = "libx264");

  struct Sink;  // one per format, private to exports/

 private:
  template <class Frame>
  void add_checked(const Frame& frame, bool complete);
  std::unique_ptr<Sink> sink_;
  std::filesystem::path path_;
  std::string encoder_;
  VideoFormat format_ = VideoFormat::Mp4;
  int width_ = 0, height_ = 0;
  int64_t frames_ = 0;
};

}  // namespace occ
