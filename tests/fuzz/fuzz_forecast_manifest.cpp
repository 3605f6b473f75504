// forecast.json (analysis/forecast_io.h).
#include "analysis/forecast_io.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    const ForecastManifest m = parse_forecast_manifest(fuzz::as_text(data, size), "forecast.json");
    fuzz::require(
        m.horizon >= 1 && m.horizon <= 64 && m.grid.nx > 0 && m.grid.ny > 0 && m.grid.nz > 0,
        "a manifest outside the documented ranges was accepted");
  });
  return 0;
}
