// llvmpipe's rasteriser threads, shared by the OSMesa and EGL contexts (both can land on
// llvmpipe). Private to render/gl.
#pragma once

#include <cstdlib>
#include <string>
#include <thread>

namespace occ::gl {

// One thread per core measured best on the 2-core machine (0 and 4 were slower). llvmpipe reads
// LP_NUM_THREADS once, when its first context is created, so this runs before that; an explicit
// LP_NUM_THREADS from the user wins.
inline void configure_llvmpipe_threads() {
  if (std::getenv("LP_NUM_THREADS") != nullptr) return;
  unsigned cores = std::thread::hardware_concurrency();
  if (cores == 0) cores = 1;
  setenv("LP_NUM_THREADS", std::to_string(cores).c_str(), /*overwrite=*/0);
}

}  // namespace occ::gl
