// Export speed: a real Occ3D frame to GLB / glTF / PLY / OBJ (voxel mesh included), and the
// layout + encoding of a paper figure of 4 x 6 panels to PNG / PDF / SVG (rendering excluded:
// see bench/render for that). Run: build/bin/bench_exports_fig
#include <filesystem>

#include <benchmark/benchmark.h>

#include "exports/figure.h"
#include "exports/mesh_export.h"
#include "scenes/occ3d_io.h"
#include "scenes/voxel_mesh.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

const fs::path kOut = fs::temp_directory_path() / "occ_bench_exports_fig";

const OccupancyGrid& real_frame() {
  static OccupancyGrid g = read_labels_npz(fs::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz");
  return g;
}

void BM_MeshExport(benchmark::State& state, const char* name) {
  fs::create_directories(kOut);
  VoxelMeshOptions o;
  o.seal_epsilon = 0;
  std::vector<MeshPolyline> traj{{"ego_future", {{0, 0, -0.3f}, {3, 0, -0.3f}, {6, 0.5f, -0.3f}, {9, 1.5f, -0.3f}}}};
  size_t triangles = 0;
  for (auto _ : state) {
    VoxelMesh mesh = build_voxel_mesh(real_frame(), o);
    triangles = export_mesh(kOut / name, mesh, traj).triangles;
  }
  state.counters["triangles"] = double(triangles);
  state.counters["MB"] = double(fs::file_size(kOut / name)) / 1e6;
}
BENCHMARK_CAPTURE(BM_MeshExport, glb, "frame.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MeshExport, gltf, "frame.gltf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MeshExport, ply, "frame.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MeshExport, obj, "frame.obj")->Unit(benchmark::kMillisecond);

void BM_VoxelMeshOnly(benchmark::State& state) {
  VoxelMeshOptions o;
  o.seal_epsilon = 0;
  for (auto _ : state) benchmark::DoNotOptimize(build_voxel_mesh(real_frame(), o));
}
BENCHMARK(BM_VoxelMeshOnly)->Unit(benchmark::kMillisecond);

// Panels as occ figure makes them for a 7 in page at 300 dpi (6 columns: ~330 x 250 px).
FigureSpec figure_spec() {
  FigureSpec spec;
  spec.title = "Occupancy forecasts of scene-0001";
  spec.subtitle = "sample 0123456789ab · copy, warp vs ground truth";
  const char* labels[] = {"Ground truth", "copy", "warp", "Diff: copy"};
  for (int c = 0; c < 6; ++c) spec.column_titles.push_back("t = +" + std::to_string(c) + ".5 s");
  for (int r = 0; r < 4; ++r) {
    FigureRow row{labels[r], {}, r == 3};
    for (int c = 0; c < 6; ++c) {
      ImageRGBA img(330, 250, 0x00000000);
      // Noisy content, like a render (compresses like one, unlike a flat colour).
      for (int y = 20; y < 230; ++y)
        for (int x = 10; x < 320; ++x) {
          uint8_t* p = img.at(x, y);
          p[0] = uint8_t((x * 7 + y * 3 + r) & 255), p[1] = uint8_t((x ^ y) & 255), p[2] = uint8_t(c * 40), p[3] = 255;
        }
      row.cells.push_back({img, "mIoU 23.4 · ego 7.3 m"});
    }
    spec.rows.push_back(row);
  }
  spec.legend = class_legend_items({0, 1, 3, 4, 11, 13, 14, 15, 16}, Palette::OccWorld);
  return spec;
}

void BM_FigureWrite(benchmark::State& state, const char* name) {
  fs::create_directories(kOut);
  FigureSpec spec = figure_spec();
  for (auto _ : state) write_figure(kOut / name, spec);
  state.counters["MB"] = double(fs::file_size(kOut / name)) / 1e6;
}
BENCHMARK_CAPTURE(BM_FigureWrite, png_300dpi, "figure.png")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FigureWrite, pdf, "figure.pdf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FigureWrite, svg, "figure.svg")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace occ

BENCHMARK_MAIN();
