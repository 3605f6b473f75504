#include "exports/video_writer.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <system_error>

#include "exports/pixel_swizzle.h"
#include "exports/video_sink.h"
#include "scenes/error.h"

namespace occ {

namespace fs = std::filesystem;

std::string_view video_format_name(VideoFormat f) {
  switch (f) {
    case VideoFormat::Mp4:
      return "mp4";
    case VideoFormat::Gif:
      return "gif";
    case VideoFormat::PngSequence:
      return "png";
  }
  return "?";
}

std::optional<VideoFormat> video_format_for_path(const fs::path& path) {
  const std::string s = path.string();
  if (s.empty()) return std::nullopt;
  if (s.back() == '/') return VideoFormat::PngSequence;
  std::error_code ec;
  if (fs::is_directory(path, ec)) return VideoFormat::PngSequence;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext.empty()) return VideoFormat::PngSequence;
  if (ext == ".mp4") return VideoFormat::Mp4;
  if (ext == ".gif") return VideoFormat::Gif;
  return std::nullopt;
}

VideoWriter::VideoWriter() = default;
VideoWriter::~VideoWriter() = default;  // an unfinished sink removes its temporary
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;

void VideoWriter::open(const fs::path& path, int width, int height, double fps,
                       const VideoOptions& options) {
  if (sink_) throw Error(path_.string(), "video writer is already open");
  fs::path dest = path;
  if (!dest.empty() && !dest.has_filename()) dest = dest.parent_path();  // "frames/" -> "frames"
  const std::string where = path.string();
  const std::optional<VideoFormat> format = video_format_for_path(path);
  if (!format)
    throw Error(where, "unknown video format '" + path.extension().string() +
                           "'; use .mp4, .gif or a folder (ending in /) for PNG frames");
  if (width < 2 || height < 2 || width > 16384 || height > 16384)
    throw Error(where, "video size " + std::to_string(width) + "x" + std::to_string(height) +
                           " is outside 2..16384");
  if (!(fps > 0 && fps <= 240) || !std::isfinite(fps))
    throw Error(where, "frame rate " + std::to_string(fps) + " is outside (0, 240]");
  if (*format == VideoFormat::Mp4 && (options.crf < 0 || options.crf > 51))
    throw Error(where, "crf " + std::to_string(options.crf) + " is outside 0..51");

  if (*format == VideoFormat::PngSequence)
    sink_ = open_png_sequence_sink(dest, width, height, options);
  else
    sink_ = open_ffmpeg_sink(dest, *format, width, height, fps, options);
  path_ = dest;
  encoder_ = sink_->encoder();
  format_ = *format;
  width_ = width;
  height_ = height;
  frames_ = 0;
}

void VideoWriter::Sink::add(const FrameBgra& frame) {
  if (converted_.width != frame.width || converted_.height != frame.height)
    converted_ = ImageRGBA(frame.width, frame.height);
  for (int y = 0; y < frame.height; ++y)
    swap_red_blue(frame.pixels + size_t(y) * size_t(frame.stride), converted_.at(0, y),
                  frame.width);
  add(converted_);
}

template <class Frame>
void VideoWriter::add_checked(const Frame& frame, bool complete) {
  if (!sink_) throw Error(path_.string(), "add_frame() on a video writer that is not open");
  if (frame.width != width_ || frame.height != height_ || !complete) {
    const std::string what = "frame " + std::to_string(frames_) + " is " +
                             std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                             ", the video is " + std::to_string(width_) + "x" +
                             std::to_string(height_);
    sink_.reset();  // the video can't be completed as asked; leave nothing half-written
    throw Error(path_.string(), what);
  }
  try {
    sink_->add(frame);
  } catch (...) {
    sink_.reset();  // a failed write leaves nothing behind
    throw;
  }
  ++frames_;
}

void VideoWriter::add_frame(const ImageRGBA& frame) {
  add_checked(frame, frame.pixels.size() == size_t(width_) * size_t(height_) * 4);
}

void VideoWriter::add_frame(const FrameBgra& frame) {
  add_checked(frame, frame.pixels != nullptr && frame.stride >= 4 * frame.width);
}

void VideoWriter::close() {
  if (!sink_) throw Error(path_.string(), "close() on a video writer that is not open");
  if (frames_ == 0) {
    sink_.reset();
    throw Error(path_.string(), "no frames were added; nothing written");
  }
  std::unique_ptr<Sink> sink = std::move(sink_);
  sink->finish();  // on failure the sink's destructor removes the temporary
}

void VideoWriter::abort() {
  sink_.reset();
}

bool VideoWriter::is_open() const {
  return sink_ != nullptr;
}
int64_t VideoWriter::frame_count() const {
  return frames_;
}
VideoFormat VideoWriter::format() const {
  return format_;
}
std::string VideoWriter::encoder_name() const {
  return encoder_;
}
const fs::path& VideoWriter::path() const {
  return path_;
}

}  // namespace occ
