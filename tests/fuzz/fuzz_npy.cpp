// .npy header and data (scenes/npy.h): both parse_npy overloads, and serialize -> parse round trip.
#include <vector>

#include "scenes/npy.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    const NpyArray a = parse_npy(data, size, "fuzz.npy");
    const NpyArray b = parse_npy(std::vector<uint8_t>(data, data + size), "fuzz.npy");
    fuzz::require(a.descr == b.descr && a.shape == b.shape && a.data == b.data &&
                      a.fortran_order == b.fortran_order,
                  "the copying and the moving parse_npy disagree");
    const std::vector<uint8_t> image = serialize_npy(a);
    const NpyArray c = parse_npy(image.data(), image.size(), "fuzz.npy (rewritten)");
    fuzz::require(c.descr == a.descr && c.shape == a.shape && c.data == a.data &&
                      c.fortran_order == a.fortran_order,
                  "serialize_npy does not round-trip what parse_npy accepted");
  });
  return 0;
}
