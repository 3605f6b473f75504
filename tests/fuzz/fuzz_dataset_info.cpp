// occ_infos.json in both dialects (scenes/dataset_json.cpp ours, scenes/vad_infos.cpp VAD's).
#include "scenes/occ3d_io.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    const Dataset ds = parse_dataset_info(fuzz::as_text(data, size), "occ_infos.json");
    for (const auto& [split, names] : ds.splits) ds.split(split);  // every split resolves
  });
  return 0;
}
