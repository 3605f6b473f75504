// PNG sequences: frame_00000.png ... in a folder. The frames are written into a temporary sibling
// folder that replaces the destination on finish, so a reader never sees a partial sequence and
// an interrupted export leaves the previous one intact.
#include <atomic>
#include <cstdio>
#include <regex>
#include <system_error>

#include <unistd.h>

#include "exports/png.h"
#include "exports/video_sink.h"
#include "scenes/error.h"

namespace occ {

namespace fs = std::filesystem;

namespace {

std::string unique_suffix() {
  static std::atomic<unsigned> counter{0};
  return ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
}

// A folder we may replace: absent, empty, or holding only an earlier frame_NNNNN.png sequence.
bool replaceable(const fs::path& dir, std::string& why) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (!fs::is_directory(dir, ec)) {
    why = "exists and is not a folder";
    return false;
  }
  static const std::regex frame_name(R"(frame_\d+\.png)");
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || !std::regex_match(e.path().filename().string(), frame_name)) {
      why = "already holds other files than a PNG sequence (" + e.path().filename().string() +
            "); choose an empty or new folder";
      return false;
    }
  }
  return true;
}

class PngSequenceSink final : public VideoWriter::Sink {
 public:
  PngSequenceSink(const fs::path& dir, const VideoOptions& options)
      : dest_(dir), where_(dir.string()) {
    png_.compression_level = options.png_compression_level;
    png_.alpha = false;
    std::string why;
    if (!replaceable(dest_, why)) throw Error(where_, why);
    std::error_code ec;
    if (dest_.has_parent_path()) fs::create_directories(dest_.parent_path(), ec);
    temp_ = dest_;
    temp_ += unique_suffix();
    if (!fs::create_directory(temp_, ec) || ec)
      throw Error(where_, "cannot create folder " + temp_.string() + ": " +
                              (ec ? ec.message() : std::string("already exists")));
  }

  ~PngSequenceSink() override {
    if (!done_) {
      std::error_code ec;
      fs::remove_all(temp_, ec);
    }
  }

  using Sink::add;  // B, G, R, A frames: converted by the base
  void add(const ImageRGBA& frame) override {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", next_++);
    write_png(temp_ / name, frame, png_);
  }

  void finish() override {
    std::string why;
    if (!replaceable(dest_, why)) throw Error(where_, why);  // re-check: it may have changed
    std::error_code ec;
    fs::path old;
    if (fs::exists(dest_, ec)) {
      old = dest_;
      old += unique_suffix();
      fs::rename(dest_, old, ec);
      if (ec) throw Error(where_, "cannot move the previous sequence aside: " + ec.message());
    }
    fs::rename(temp_, dest_, ec);
    if (ec) {
      std::error_code ignored;
      if (!old.empty()) fs::rename(old, dest_, ignored);
      throw Error(where_, "cannot rename the finished sequence into place: " + ec.message());
    }
    done_ = true;
    if (!old.empty()) fs::remove_all(old, ec);
  }

  std::string encoder() const override { return "png"; }

 private:
  fs::path dest_, temp_;
  std::string where_;
  PngWriteOptions png_;
  int next_ = 0;
  bool done_ = false;
};

}  // namespace

std::unique_ptr<VideoWriter::Sink> open_png_sequence_sink(const fs::path& path, int width,
                                                          int height, const VideoOptions& options) {
  return std::make_unique<PngSequenceSink>(path, options);
}

}  // namespace occ
