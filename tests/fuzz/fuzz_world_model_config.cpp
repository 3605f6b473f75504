// World-model config JSON and Hugging Face config.json (model/world_model_config.h): parse +
// validate, and the to_json round trip.
#include <string>

#include "model/world_model_config.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  const std::string text(fuzz::as_text(data, size));
  fuzz::expect_only_occ_errors([&] {
    const model::WorldModelConfig c = model::WorldModelConfig::from_json(text, "wm.json");
    const std::string printed = c.to_json();
    const model::WorldModelConfig back = model::WorldModelConfig::from_json(printed, "printed");
    fuzz::require(back.to_json() == printed, "to_json does not round-trip");
    fuzz::require(back.decoder_difference(c).empty(), "round trip changed the decoder");
  });
  fuzz::expect_only_occ_errors(
      [&] { model::world_model_config_from_hf_text(text, "config.json", "hf-fuzz"); });
  return 0;
}
