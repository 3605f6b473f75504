// safetensors files (model/safetensors.h, torch-free): parse, and serialize -> parse round trip.
#include "model/safetensors.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    const model::SafeTensors st = model::parse_safetensors(data, size, "fuzz.safetensors");
    const std::vector<uint8_t> image = model::serialize_safetensors(st);
    const model::SafeTensors back =
        model::parse_safetensors(image.data(), image.size(), "fuzz.safetensors (rewritten)");
    fuzz::require(back.metadata == st.metadata && back.tensors.size() == st.tensors.size(),
                  "serialize_safetensors does not round-trip the header");
    for (const auto& [name, t] : st.tensors) {
      const auto it = back.tensors.find(name);
      fuzz::require(it != back.tensors.end() && it->second.dtype == t.dtype &&
                        it->second.shape == t.shape && it->second.bytes == t.bytes,
                    "serialize_safetensors does not round-trip a tensor");
    }
  });
  return 0;
}
