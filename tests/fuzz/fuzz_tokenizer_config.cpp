// Tokenizer config JSON (model/tokenizer_config.h): parse + validate, and to_json round trip.
#include <string>

#include "model/tokenizer_config.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    const std::string text(fuzz::as_text(data, size));
    const model::TokenizerConfig c = model::TokenizerConfig::from_json(text, "config.json");
    const std::string printed = c.to_json();
    const model::TokenizerConfig back = model::TokenizerConfig::from_json(printed, "printed");
    fuzz::require(back.to_json() == printed, "to_json does not round-trip");
    fuzz::require(back.architecture_difference(c).empty(), "round trip changed the architecture");
  });
  return 0;
}
