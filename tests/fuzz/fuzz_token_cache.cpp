// Token caches (model/token_io.h): the input is tokens.json followed by tokens.npy, split at the
// .npy magic (which cannot occur in valid JSON); the .npy part is also read as a token grid.
#include <string_view>

#include "model/token_io.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  const std::string_view all = fuzz::as_text(data, size);
  const size_t split = std::min(all.find("\x93NUMPY"), all.size());
  const std::string_view index = all.substr(0, split), array = all.substr(split);
  fuzz::expect_only_occ_errors([&] {
    const model::TokenCache c =
        model::parse_token_cache(index, "tokens.json", array.data(), array.size(), "tokens.npy");
    fuzz::require(c.codes.size() == c.rows() * size_t(c.height) * size_t(c.width),
                  "a cache whose codes do not fill its rows was accepted");
    for (size_t r = 0; r < c.rows(); ++r) c.row(r);
  });
  fuzz::expect_only_occ_errors(
      [&] { model::parse_token_npy(array.data(), array.size(), "tokens.npy"); });
  return 0;
}
