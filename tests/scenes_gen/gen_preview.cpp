// Developer preview of the world generator (not a test): writes PNGs of one scene so a person
// can check that it looks plausible.
//   gen_preview OUT_DIR [seed] [scene] [frame]
// bev_<f>.png: top-down view of the voxel grid (highest occupied voxel per column, shaded by
// height, OccWorld palette); masks_<f>.png: the same with unobserved columns dimmed
// (left: camera, right: LiDAR); town.png: the rasterised map of the whole scene with the ego path.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include "scenes/classes.h"
#include "scenes/gen/scene_builder.h"

using namespace occ;

namespace {

void put(std::vector<uint8_t>& img, int w, int x, int y, Rgb c, double shade = 1.0) {
  uint8_t* p = &img[(size_t(y) * size_t(w) + size_t(x)) * 3];
  p[0] = uint8_t(std::min(255.0, c.r * shade));
  p[1] = uint8_t(std::min(255.0, c.g * shade));
  p[2] = uint8_t(std::min(255.0, c.b * shade));
}

// Image row 0 = +x (forward) at the top, column 0 = +y (left) on the left.
std::vector<uint8_t> bev(const OccupancyGrid& g, const std::vector<uint8_t>* mask, int scale) {
  const int w = g.spec.ny * scale, h = g.spec.nx * scale;
  std::vector<uint8_t> img(size_t(w) * size_t(h) * 3, 30);
  for (int i = 0; i < g.spec.nx; ++i)
    for (int j = 0; j < g.spec.ny; ++j) {
      int top = -1;
      bool seen = false;
      for (int k = g.spec.nz - 1; k >= 0; --k) {
        if (mask && (*mask)[g.spec.index(i, j, k)]) seen = true;
        if (top < 0 && g.occupied(i, j, k)) top = k;
      }
      if (top < 0) continue;
      Rgb c = class_color(g.at(i, j, top), Palette::OccWorld);
      double shade = 0.55 + 0.45 * top / double(g.spec.nz - 1);
      if (mask && !seen) shade *= 0.25;
      for (int a = 0; a < scale; ++a)
        for (int b = 0; b < scale; ++b)
          put(img, w, (g.spec.ny - 1 - j) * scale + b, (g.spec.nx - 1 - i) * scale + a, c, shade);
    }
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: gen_preview OUT_DIR [seed] [scene] [frame]\n");
    return 2;
  }
  const std::filesystem::path out = argv[1];
  std::filesystem::create_directories(out);
  GeneratorOptions opt;
  opt.seed = argc > 2 ? std::stoull(argv[2]) : 0;
  const int scene = argc > 3 ? std::stoi(argv[3]) : 0;
  const int frame = argc > 4 ? std::stoi(argv[4]) : 0;
  opt.frames = std::max(frame + 1, 40);
  const gen::SceneWorld world = gen::build_scene_world(opt, scene);
  // Ego trace: speed per keyframe, and what is closest ahead of it.
  for (size_t f = 0; f < world.traffic.ego.samples.size(); ++f) {
    const auto& e = world.traffic.ego.samples[f];
    double best = 1e9;
    int who = -1;
    for (const auto& t : world.traffic.agents) {
      const gen::Vec2 d = t.samples[f].pos - e.pos;
      const double ahead = d.dot(gen::direction(e.yaw)), side = std::abs(gen::left_normal(gen::direction(e.yaw)).dot(d));
      if (ahead > 0 && side < 2.5 && ahead < best) best = ahead, who = int(&t - &world.traffic.agents[0]);
    }
    std::printf("f%02zu v=%.2f yaw=%.2f ahead=%.1f (%s)\n", f, e.speed, e.yaw, best,
                who >= 0 ? std::string(category_name(world.traffic.agents[size_t(who)].category)).c_str() : "-");
  }
  const OccupancyGrid g = gen::make_grid(world, opt, frame);
  const Frame fr = gen::make_frame(world, opt, scene, frame);

  const std::string tag = std::to_string(frame);
  auto a = bev(g, nullptr, 4);
  stbi_write_png((out / ("bev_" + tag + ".png")).c_str(), 800, 800, 3, a.data(), 800 * 3);
  auto c = bev(g, &g.mask_camera, 2), l = bev(g, &g.mask_lidar, 2);
  std::vector<uint8_t> both(size_t(800) * 400 * 3);
  for (int y = 0; y < 400; ++y) {
    std::copy_n(&c[size_t(y) * 400 * 3], 400 * 3, &both[size_t(y) * 800 * 3]);
    std::copy_n(&l[size_t(y) * 400 * 3], 400 * 3, &both[size_t(y) * 800 * 3 + 400 * 3]);
  }
  stbi_write_png((out / ("masks_" + tag + ".png")).c_str(), 800, 400, 3, both.data(), 800 * 3);

  // Town map: ground class, with columns' top class where something stands, 1 px = 0.6 m.
  const gen::WorldMap& m = world.map;
  const int step = 3, w = m.width() / step, h = m.height() / step;
  std::vector<uint8_t> town(size_t(w) * size_t(h) * 3, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t* col = m.column_at(m.cell_center(x * step, y * step));
      int top = 0;
      for (int k = 15; k >= 0; --k)
        if (col[k] != kFree) {
          top = k;
          break;
        }
      put(town, w, x, h - 1 - y, class_color(col[top] == kFree ? 14 : col[top], Palette::OccWorld), 0.6 + 0.4 * top / 15.0);
    }
  for (size_t f = 0; f < world.traffic.ego.samples.size(); ++f) {
    const auto& p = world.traffic.ego.samples[f].pos;
    const int x = int((p.x() - m.region().min.x()) / (m.cell() * step)), y = int((p.y() - m.region().min.y()) / (m.cell() * step));
    for (int d = -1; d <= 1; ++d)
      if (x + d >= 0 && x + d < w && y >= 0 && y < h) put(town, w, x + d, h - 1 - y, Rgb{255, 0, 0});
  }
  stbi_write_png((out / "town.png").c_str(), w, h, 3, town.data(), w * 3);

  const auto hist = g.histogram();
  std::printf("frame %d token %s speed %.2f m/s command %s agents %zu\nhistogram:", frame, fr.token.c_str(),
              fr.ego_speed, std::string(command_name(fr.command)).c_str(), fr.agents.size());
  for (int k = 0; k < kNumClasses; ++k)
    if (hist[size_t(k)]) std::printf(" %d:%llu", k, (unsigned long long)hist[size_t(k)]);
  size_t cam = 0, lid = 0;
  for (size_t i = 0; i < g.spec.count(); ++i) cam += g.mask_camera[i], lid += g.mask_lidar[i];
  std::printf("\ncamera-visible %zu lidar-observed %zu\n", cam, lid);
  for (int t = 0; t < 6; ++t)
    std::printf("  ego future %d: (%.2f, %.2f)%s\n", t, fr.ego_future.points[size_t(t)].x(), fr.ego_future.points[size_t(t)].y(),
                fr.ego_future.valid[size_t(t)] ? "" : " invalid");
  return 0;
}
