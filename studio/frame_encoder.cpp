#include "studio/frame_encoder.h"

#include <turbojpeg.h>

#include "scenes/error.h"

namespace occ::studio {

JpegEncoder::JpegEncoder() : handle_(tjInitCompress()) {
  if (handle_ == nullptr) throw Error("turbojpeg", tjGetErrorStr());
}

JpegEncoder::~JpegEncoder() {
  if (handle_ != nullptr) tjDestroy(handle_);
}

std::string JpegEncoder::encode(const uint8_t* rgba, int width, int height, bool bottom_up,
                                int quality) {
  unsigned char* out = nullptr;
  unsigned long size = 0;
  const int flags = TJFLAG_FASTDCT | (bottom_up ? TJFLAG_BOTTOMUP : 0);
  if (tjCompress2(handle_, rgba, width, 0, height, TJPF_RGBA, &out, &size, TJSAMP_420, quality,
                  flags) != 0) {
    const std::string why = tjGetErrorStr2(handle_);
    tjFree(out);
    throw Error("turbojpeg", "cannot encode a " + std::to_string(width) + "x" +
                                 std::to_string(height) + " frame: " + why);
  }
  std::string bytes(reinterpret_cast<const char*>(out), size);
  tjFree(out);
  return bytes;
}

}  // namespace occ::studio
