// A small generated world for the studio's tests: two scenes of eight frames with copy-baseline
// forecasts from every frame, built once into the build folder and shared by the test processes.
#pragma once

#include <filesystem>

namespace occ::test {

struct StudioWorld {
  std::filesystem::path data;  // dataset root
  std::filesystem::path copy;  // forecast folder (method "copy")
};

constexpr int kStudioWorldFrames = 8;
const StudioWorld& studio_world();

}  // namespace occ::test
