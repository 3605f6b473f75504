// forecast.npz samples (analysis/forecast_io.h) on a small grid and a 2-step horizon.
#include <cmath>

#include "analysis/forecast_io.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace occ;
  fuzz::expect_only_occ_errors([&] {
    GridSpec spec;
    spec.nx = 4;
    spec.ny = 4;
    spec.nz = 2;
    const Forecast f = parse_forecast(data, size, "forecast.npz", 2, spec);
    fuzz::require(f.steps.size() == 2 && f.ego_trajectory.points.size() == 2,
                  "a forecast of the wrong horizon was accepted");
    for (const auto& g : f.steps) g.validate("forecast.npz");
    for (const auto& p : f.ego_trajectory.points)
      fuzz::require(std::isfinite(p.x()) && std::isfinite(p.y()), "non-finite waypoint accepted");
  });
  return 0;
}
