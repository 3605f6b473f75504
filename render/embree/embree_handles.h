// RAII owners of Embree handles (private to render/embree/).
#pragma once

#include <embree3/rtcore.h>

#include <memory>
#include <string>

#include "scenes/error.h"

namespace occ::embree {

struct DeviceDeleter {
  void operator()(RTCDevice d) const {
    if (d) rtcReleaseDevice(d);
  }
};
struct SceneDeleter {
  void operator()(RTCScene s) const {
    if (s) rtcReleaseScene(s);
  }
};
using DevicePtr = std::unique_ptr<std::remove_pointer_t<RTCDevice>, DeviceDeleter>;
using ScenePtr = std::unique_ptr<std::remove_pointer_t<RTCScene>, SceneDeleter>;

// Throws occ::Error("embree", ...) with the device's last error, if any.
inline void check(RTCDevice device, const char* step) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE)
    throw Error("embree", std::string(step) + " failed (error " + std::to_string(int(err)) + ")");
}

}  // namespace occ::embree
