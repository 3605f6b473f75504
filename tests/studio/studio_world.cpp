#include "studio_world.h"

#include <unistd.h>

#include <fstream>
#include <string>

#include "analysis/baselines.h"
#include "analysis/forecast_io.h"
#include "scenes/generator.h"
#include "scenes/occ3d_io.h"

namespace occ::test {

namespace fs = std::filesystem;

const StudioWorld& studio_world() {
  static const StudioWorld w = [] {
    const fs::path root = fs::path(OCC_BINARY_DIR) / "test_data" / "studio_world_v1";
    if (!fs::exists(root / "complete")) {
      // Built in a temporary folder renamed into place: CTest runs tests in parallel processes.
      const fs::path tmp = root.string() + ".tmp." + std::to_string(::getpid());
      fs::remove_all(tmp);
      GeneratorOptions gen;
      gen.scenes = 2;
      gen.frames = kStudioWorldFrames;
      gen.seed = 5;
      gen.val_ratio = 0.5;
      gen.lidar_mask = false;
      gen.threads = 2;
      const Dataset ds = generate_dataset(gen, tmp / "data");
      for (const Scene& scene : ds.scenes) {
        BaselineOptions opt;
        opt.method = BaselineMethod::Copy;
        for (int n = 0; n < int(scene.frames.size()); ++n) {
          const OccupancyGrid last =
              read_labels_npz(frame_labels_path(tmp / "data", scene, scene.frames[size_t(n)]));
          write_forecast(tmp / "copy", baseline_forecast(scene, n, last, opt));
        }
      }
      ForecastManifest m;
      m.method = "copy";
      write_forecast_manifest(tmp / "copy", m);
      std::ofstream(tmp / "complete") << "ok\n";
      std::error_code ec;
      fs::create_directories(root.parent_path());
      fs::rename(tmp, root, ec);  // another test process may have won the race: fine
      if (ec) fs::remove_all(tmp);
    }
    return StudioWorld{root / "data", root / "copy"};
  }();
  return w;
}

}  // namespace occ::test
