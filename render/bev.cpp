#include "render/bev.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "render/shading.h"
#include "scenes/error.h"

namespace occ {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// floor((v - origin) / voxel) as an index, or -1 outside [0, n).
inline int cell(float v, float origin, float voxel, int n) {
  const float g = (v - origin) / voxel;
  if (!(g >= 0.0f)) return -1;
  const int c = int(g);
  return c < n ? c : -1;
}

// Pixel-centre world coordinates of a top-down camera: x per row, y per column.
void pixel_axes(const Camera& cam, std::vector<float>& row_x, std::vector<float>& col_y) {
  row_x.resize(cam.height);
  col_y.resize(cam.width);
  Eigen::Vector3f o, d;
  for (int y = 0; y < cam.height; ++y) {
    cam.ray(0.5f * float(cam.width), float(y) + 0.5f, o, d);
    row_x[y] = o.x();
  }
  for (int x = 0; x < cam.width; ++x) {
    cam.ray(float(x) + 0.5f, 0.5f * float(cam.height), o, d);
    col_y[x] = o.y();
  }
}

// Rasterises triangles (already in world space) over the height buffer: a pixel takes the
// triangle's colour where the triangle's interpolated height is above what is there.
void rasterise_overlay(const Camera& cam, const TriangleMesh& mesh, const Eigen::Vector3f& fallback,
                       uint8_t pixel_class, const LightRig& rig, std::vector<float>& height,
                       RenderOutput& out) {
  const int W = cam.width, H = cam.height;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    Eigen::Vector3f p[3];
    Eigen::Vector2f s[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      p[k] = mesh.positions[mesh.indices[t + k]];
      const auto pr = cam.project(p[k]);
      if (!pr) {
        ok = false;
        break;
      }
      s[k] = pr->pixel;
    }
    if (!ok) continue;
    const float area =
        (s[1] - s[0]).x() * (s[2] - s[0]).y() - (s[1] - s[0]).y() * (s[2] - s[0]).x();
    if (std::abs(area) < 1e-9f) continue;
    const Eigen::Vector3f n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    if (n.z() <= 0.0f) continue;  // only faces that look up are seen from above
    const Eigen::Vector3f albedo = mesh.colors.empty() ? fallback : mesh.colors[t / 3];
    const Eigen::Vector3f c = shade_surface(rig, albedo, n, 1.0f, 1.0f);
    const uint8_t rgb[3] = {linear_to_srgb8(c.x()), linear_to_srgb8(c.y()), linear_to_srgb8(c.z())};
    const int x0 = std::max(0, int(std::floor(std::min({s[0].x(), s[1].x(), s[2].x()}))));
    const int x1 = std::min(W - 1, int(std::ceil(std::max({s[0].x(), s[1].x(), s[2].x()}))));
    const int y0 = std::max(0, int(std::floor(std::min({s[0].y(), s[1].y(), s[2].y()}))));
    const int y1 = std::min(H - 1, int(std::ceil(std::max({s[0].y(), s[1].y(), s[2].y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2f q(x + 0.5f, y + 0.5f);
        auto edge = [](const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                       const Eigen::Vector2f& c) {
          return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
        };
        const float w0 = edge(s[1], s[2], q) / area, w1 = edge(s[2], s[0], q) / area;
        const float w2 = 1.0f - w0 - w1;
        if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f) continue;
        const float z = w0 * p[0].z() + w1 * p[1].z() + w2 * p[2].z();
        float& h = height[size_t(y) * W + x];
        if (z <= h) continue;
        h = z;
        uint8_t* o = out.color.at(x, y);
        o[0] = rgb[0], o[1] = rgb[1], o[2] = rgb[2], o[3] = 255;
        if (!out.class_id.values.empty()) out.class_id.at(x, y) = pixel_class;
        if (!out.depth.values.empty()) out.depth.at(x, y) = cam.eye.z() - z;
      }
  }
}

}  // namespace

std::optional<Eigen::Vector2i> bev_pixel_column(const Camera& camera, const GridSpec& spec, int px,
                                                int py) {
  Eigen::Vector3f o, d;
  camera.ray(0.5f * float(camera.width), float(py) + 0.5f, o, d);
  const float x = o.x();
  camera.ray(float(px) + 0.5f, 0.5f * float(camera.height), o, d);
  const float y = o.y();
  const int i = cell(x, spec.origin.x(), spec.voxel_size, spec.nx);
  const int j = cell(y, spec.origin.y(), spec.voxel_size, spec.ny);
  if (i < 0 || j < 0) return std::nullopt;
  return Eigen::Vector2i(i, j);
}

RenderOutput render_bev(const RenderScene& scene, const SceneGeometry& geom, const Camera& cam) {
  if (!is_top_down(cam))
    throw Error("camera", "the BEV path needs a top-down orthographic camera (the bev preset)");
  const GridSpec& spec = scene.grid.spec;
  const int W = cam.width, H = cam.height;
  RenderOutput out;
  out.color = ImageRGBA(W, H);
  if (scene.outputs.depth) out.depth = Buffer2D<float>(W, H, kInf);
  if (scene.outputs.class_id) out.class_id = Buffer2D<uint8_t>(W, H, kPixelBackground);

  // Step 1: per-column top label and height, from the display labels (diff/mask applied).
  const std::vector<uint8_t> labels = display_labels(scene);
  const int nx = spec.nx, ny = spec.ny, nz = spec.nz;
  std::vector<uint8_t> top_label(size_t(nx) * ny, kLabelEmpty);
  std::vector<int16_t> top_k(size_t(nx) * ny, -1);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const uint8_t* col = labels.data() + spec.index(i, j, 0);
      for (int k = nz - 1; k >= 0; --k)
        if (col[k] != kLabelEmpty) {
          top_label[size_t(i) * ny + j] = col[k];
          top_k[size_t(i) * ny + j] = int16_t(k);
          break;
        }
    }

  // Step 2: one colour per column: the lit top face, darkened where taller neighbours would
  // shade it (a cheap, noise-free occlusion cue that makes heights readable from above).
  const LightRig rig = make_light_rig(scene.light);
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  std::vector<uint32_t> column_rgba(size_t(nx) * ny);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const size_t c = size_t(i) * ny + j;
      if (top_k[c] < 0) continue;
      const Material& m = geom.materials[top_label[c]];
      int taller = 0;
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int q = 0; q < 4; ++q) {
        const int a = i + di[q], b = j + dj[q];
        if (a >= 0 && b >= 0 && a < nx && b < ny) taller += top_k[size_t(a) * ny + b] > top_k[c];
      }
      const float ao = 1.0f - 0.09f * float(taller);
      const float lift = 0.85f + 0.15f * float(top_k[c] + 1) / float(nz);  // higher is brighter
      Eigen::Vector3f albedo = m.albedo;
      if (m.pattern == SurfacePattern::Stripes && ((i + j) & 1)) albedo = m.albedo2;
      const Eigen::Vector3f col = shade_surface(rig, albedo, up, 1.0f, ao) * lift;
      column_rgba[c] = uint32_t(linear_to_srgb8(col.x())) |
                       uint32_t(linear_to_srgb8(col.y())) << 8 |
                       uint32_t(linear_to_srgb8(col.z())) << 16 | 0xFF000000u;
    }
  const Eigen::Vector3f ground =
      shade_surface(rig, srgb_to_linear(scene.background.ground_color), up, 1.0f, 1.0f);
  const uint32_t ground_rgba = uint32_t(linear_to_srgb8(ground.x())) |
                               uint32_t(linear_to_srgb8(ground.y())) << 8 |
                               uint32_t(linear_to_srgb8(ground.z())) << 16 | 0xFF000000u;
  uint32_t bg_rgba = 0;  // transparent
  if (scene.background.kind != BackgroundKind::Transparent) {
    const Rgb b = scene.background.kind == BackgroundKind::Solid ? scene.background.color
                                                                 : Rgb{236, 240, 245};
    bg_rgba = uint32_t(b.r) | uint32_t(b.g) << 8 | uint32_t(b.b) << 16 | 0xFF000000u;
  }
  const bool ground_plane = scene.background.ground_plane;

  // Step 3: pixels look up their column.
  std::vector<float> row_x, col_y;
  pixel_axes(cam, row_x, col_y);
  std::vector<int> col_j(W);
  for (int x = 0; x < W; ++x) col_j[x] = cell(col_y[x], spec.origin.y(), spec.voxel_size, ny);
  std::vector<float> height(size_t(W) * H, -kInf);
  const float top_of = spec.origin.z();
  for (int y = 0; y < H; ++y) {
    const int i = cell(row_x[y], spec.origin.x(), spec.voxel_size, nx);
    auto* row = reinterpret_cast<uint32_t*>(out.color.at(0, y));
    for (int x = 0; x < W; ++x) {
      const int j = col_j[x];
      uint32_t rgba = ground_plane ? ground_rgba : bg_rgba;
      uint8_t cls = ground_plane ? kPixelGround : kPixelBackground;
      float z = ground_plane ? geom.floor_z : -kInf;
      if (i >= 0 && j >= 0) {
        const size_t c = size_t(i) * ny + j;
        if (top_k[c] >= 0) {
          rgba = column_rgba[c];
          cls = geom.materials[top_label[c]].pixel_class;
          z = top_of + spec.voxel_size * float(top_k[c] + 1);
        }
      }
      row[x] = rgba;  // little-endian RGBA bytes
      height[size_t(y) * W + x] = z;
      if (scene.outputs.class_id) out.class_id.at(x, y) = cls;
      if (scene.outputs.depth && z > -kInf) out.depth.at(x, y) = cam.eye.z() - z;
    }
  }

  // Step 4: the ego and the trajectories on top.
  if (!geom.ego.indices.empty())
    rasterise_overlay(cam, geom.ego, geom.ego_color, kPixelEgo, rig, height, out);
  for (const auto& tr : geom.trajectories)
    rasterise_overlay(cam, triangulate_trajectory(tr, 10), tr.color, kPixelTrajectory, rig, height,
                      out);
  return out;
}

}  // namespace occ
