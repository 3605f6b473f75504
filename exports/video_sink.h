// The per-format back ends of VideoWriter (private to exports/). A sink writes under a temporary
// name; finish() renames it into place, and destroying an unfinished sink removes the temporary.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "exports/video_writer.h"

namespace occ {

struct VideoWriter::Sink {
 public:
  virtual ~Sink() = default;
  virtual void add(const ImageRGBA& frame) = 0;  // frame is exactly the opened size
  // The default converts to RGBA and calls add(); a sink that reads BGRA directly overrides it.
  virtual void add(const FrameBgra& frame);
  virtual void finish() = 0;
  virtual std::string encoder() const = 0;

 private:
  ImageRGBA converted_;
};

// MP4 (H.264 or the mpeg4 fallback) and GIF through libavformat/libavcodec.
std::unique_ptr<VideoWriter::Sink> open_ffmpeg_sink(const std::filesystem::path& path,
                                                    VideoFormat format, int width, int height,
                                                    double fps, const VideoOptions& options);
// frame_%05d.png files in a folder.
std::unique_ptr<VideoWriter::Sink> open_png_sequence_sink(const std::filesystem::path& path,
                                                          int width, int height,
                                                          const VideoOptions& options);

}  // namespace occ
