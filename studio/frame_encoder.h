// Frames for the page: JPEG through libturbojpeg for the stream, from the GL read-back (which
// comes bottom row first). PNG stills go through exports/png.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace occ::studio {

class JpegEncoder {
 public:
  JpegEncoder();  // throws occ::Error when turbojpeg cannot start
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;

  // RGBA pixels, `bottom_up` when the first row in memory is the image's bottom row (GL).
  // quality 1..100; 4:2:0 chroma. Throws occ::Error on failure.
  std::string encode(const uint8_t* rgba, int width, int height, bool bottom_up, int quality);

 private:
  void* handle_ = nullptr;  // tjhandle
};

}  // namespace occ::studio
