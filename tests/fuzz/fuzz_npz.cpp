// .npz zip containers (scenes/npz.cpp, libzip + libdeflate) and the Occ3D labels.npz checks
// (scenes/occ3d_io.h) on a small grid, so that seeds stay small.
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] { parse_npz(data, size, "fuzz.npz"); });
  fuzz::expect_only_occ_errors([&] {
    GridSpec spec;
    spec.nx = 4;
    spec.ny = 4;
    spec.nz = 2;
    const OccupancyGrid g = parse_labels_npz(data, size, "labels.npz", spec);
    fuzz::require(g.semantics.size() == spec.count(), "labels of the wrong size accepted");
    g.validate("labels.npz");  // what was accepted must be a valid grid
  });
  return 0;
}
