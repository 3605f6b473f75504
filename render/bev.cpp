#include "render/bev.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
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

// Heights seen from above, for the overlays' depth test: the voxel or ground height of each
// pixel's column (the base image) and, inside the window the overlays cover, what they drew.
// Keeps the test exact without a full-frame height buffer (4.7 MB at 1080^2).
struct HeightField {
  const std::vector<int>& row_base;    // per pixel row y: i * ny of its grid row i, or -1
  const std::vector<int>& col_j;       // per pixel column x: its grid column j, or -1
  const std::vector<float>& column_z;  // per column i * ny + j: what the base image shows
  float outside_z;                     // pixels off the grid
  int x0 = 0, y0 = 0, w = 0, h = 0;    // overlay window
  std::vector<float> drawn;            // (h, w), -inf where no overlay drew

  float base(int x, int y) const {
    const int r = row_base[y], j = col_j[x];
    return r >= 0 && j >= 0 ? column_z[size_t(r) + size_t(j)] : outside_z;
  }
};

// An overlay mesh with its vertices projected once.
struct ProjectedOverlay {
  const TriangleMesh* mesh;
  Eigen::Vector3f fallback;
  uint8_t pixel_class;
  std::vector<std::optional<Camera::Projected>> screen;  // per vertex
};

// Rasterises triangles (already in world space) over the height field: a pixel takes the
// triangle's colour where the triangle's interpolated height is above what is there.
void rasterise_overlay(const Camera& cam, const ProjectedOverlay& overlay, const LightRig& rig,
                       HeightField& heights, RenderOutput& out) {
  const TriangleMesh& mesh = *overlay.mesh;
  const int W = cam.width, H = cam.height;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    Eigen::Vector3f p[3];
    Eigen::Vector2f s[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      p[k] = mesh.positions[mesh.indices[t + k]];
      const auto& pr = overlay.screen[mesh.indices[t + k]];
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
    const Eigen::Vector3f albedo = mesh.colors.empty() ? overlay.fallback : mesh.colors[t / 3];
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
        // The window covers every projected vertex, so every covered pixel is inside it.
        float& h = heights.drawn[size_t(y - heights.y0) * heights.w + (x - heights.x0)];
        if (z <= h || z <= heights.base(x, y)) continue;
        h = z;
        uint8_t* o = out.color.at(x, y);
        o[0] = rgb[0], o[1] = rgb[1], o[2] = rgb[2], o[3] = 255;
        if (!out.class_id.values.empty()) out.class_id.at(x, y) = overlay.pixel_class;
        if (!out.depth.values.empty()) out.depth.at(x, y) = cam.eye.z() - z;
      }
  }
}

// Per column (i * ny + j): the index of the topmost drawn voxel (-1 for none) and its label.
void column_tops(const RenderScene& scene, std::vector<int16_t>& top_k,
                 std::vector<uint8_t>& top_label) {
  const GridSpec& spec = scene.grid.spec;
  const int nz = spec.nz;
  const size_t columns = size_t(spec.nx) * spec.ny;
  top_k.assign(columns, -1);
  top_label.assign(columns, kLabelEmpty);
  const bool plain =
      !scene.truth && (scene.mask_mode == MaskMode::Show || !scene.grid.has_camera_mask());
  if (plain) {
    // Without a diff or mask the display label is the class itself (display_labels()), so
    // the top is read from the semantics directly: no full label copy of the grid.
    const uint8_t* sem = scene.grid.semantics.data();
    for (size_t c = 0; c < columns; ++c) {
      const uint8_t* col = sem + c * nz;
      for (int k = nz - 1; k >= 0; --k)
        if (col[k] != kFree && col[k] != kLabelEmpty) {
          top_label[c] = col[k];
          top_k[c] = int16_t(k);
          break;
        }
    }
    return;
  }
  const std::vector<uint8_t> labels = display_labels(scene);
  for (size_t c = 0; c < columns; ++c) {
    const uint8_t* col = labels.data() + c * nz;
    for (int k = nz - 1; k >= 0; --k)
      if (col[k] != kLabelEmpty) {
        top_label[c] = col[k];
        top_k[c] = int16_t(k);
        break;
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
  // The buffers are filled row by row in step 3 (appended, so each byte is written once: a fill
  // first would double the memory traffic of a frame that is mostly memory traffic).
  out.color.width = W, out.color.height = H;
  out.color.pixels.reserve(size_t(W) * H * 4);
  if (scene.outputs.depth) {
    out.depth.width = W, out.depth.height = H;
    out.depth.values.reserve(size_t(W) * H);
  }
  if (scene.outputs.class_id) {
    out.class_id.width = W, out.class_id.height = H;
    out.class_id.values.reserve(size_t(W) * H);
  }

  // Step 1: per-column top label and height, from the display labels (diff/mask applied).
  const int nx = spec.nx, ny = spec.ny, nz = spec.nz;
  std::vector<uint8_t> top_label;
  std::vector<int16_t> top_k;
  column_tops(scene, top_k, top_label);

  // Step 2: one colour, class and height per column: the lit top face, darkened where taller
  // neighbours would shade it (a cheap, noise-free occlusion cue that makes heights readable
  // from above). Colours repeat (class, taller neighbours, height, stripe), so each distinct
  // one is shaded once.
  const LightRig rig = make_light_rig(scene.light);
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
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
  const uint32_t empty_rgba = ground_plane ? ground_rgba : bg_rgba;
  const uint8_t empty_class = ground_plane ? kPixelGround : kPixelBackground;
  const float empty_z = ground_plane ? geom.floor_z : -kInf;

  const size_t columns = size_t(nx) * ny;
  std::vector<uint32_t> column_rgba(columns, empty_rgba);
  std::vector<uint8_t> column_class(columns, empty_class);
  std::vector<float> column_z(columns, empty_z);
  std::vector<uint32_t> shade_cache;  // (label, taller, k, stripe) -> rgba, 0 = not yet
  shade_cache.assign(size_t(kNumDisplayLabels) * 5 * nz * 2, 0u);
  const float top_of = spec.origin.z();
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
      const bool stripe = m.pattern == SurfacePattern::Stripes && ((i + j) & 1);
      uint32_t& rgba =
          shade_cache[((size_t(top_label[c]) * 5 + taller) * nz + top_k[c]) * 2 + stripe];
      if (rgba == 0) {
        const float ao = 1.0f - 0.09f * float(taller);
        const float lift = 0.85f + 0.15f * float(top_k[c] + 1) / float(nz);  // higher: brighter
        const Eigen::Vector3f albedo = stripe ? m.albedo2 : m.albedo;
        const Eigen::Vector3f col = shade_surface(rig, albedo, up, 1.0f, ao) * lift;
        rgba = uint32_t(linear_to_srgb8(col.x())) | uint32_t(linear_to_srgb8(col.y())) << 8 |
               uint32_t(linear_to_srgb8(col.z())) << 16 | 0xFF000000u;
      }
      column_rgba[c] = rgba;
      column_class[c] = m.pixel_class;
      column_z[c] = top_of + spec.voxel_size * float(top_k[c] + 1);
    }

  // Step 3: pixels. Each pixel shows its column, so a pixel row is runs of equal columns
  // (about 5 pixels each at 1080^2) filled as spans, and consecutive pixel rows over the same
  // grid row are copies of the first.
  std::vector<float> row_x, col_y;
  pixel_axes(cam, row_x, col_y);
  std::vector<int> col_j(W), row_i(H), row_base(H);
  for (int x = 0; x < W; ++x) col_j[x] = cell(col_y[x], spec.origin.y(), spec.voxel_size, ny);
  for (int y = 0; y < H; ++y) {
    row_i[y] = cell(row_x[y], spec.origin.x(), spec.voxel_size, nx);
    row_base[y] = row_i[y] < 0 ? -1 : row_i[y] * ny;
  }
  struct Span {
    int x0, x1, j;  // pixels [x0, x1) show column j (-1: off the grid)
  };
  std::vector<Span> spans;
  for (int x = 0; x < W;) {
    int e = x + 1;
    while (e < W && col_j[e] == col_j[x]) ++e;
    spans.push_back(Span{x, e, col_j[x]});
    x = e;
  }
  const float eye_z = cam.eye.z();
  std::vector<uint32_t> rgba_row(W);
  std::vector<uint8_t> class_row(W);
  std::vector<float> depth_row(W);
  for (int y = 0; y < H; ++y) {
    if (y == 0 || row_i[y] != row_i[y - 1]) {
      for (const Span& sp : spans) {
        const bool on_grid = row_base[y] >= 0 && sp.j >= 0;
        const size_t c = on_grid ? size_t(row_base[y]) + size_t(sp.j) : 0;
        std::fill(rgba_row.begin() + sp.x0, rgba_row.begin() + sp.x1,
                  on_grid ? column_rgba[c] : empty_rgba);
        std::fill(class_row.begin() + sp.x0, class_row.begin() + sp.x1,
                  on_grid ? column_class[c] : empty_class);
        const float z = on_grid ? column_z[c] : empty_z;
        std::fill(depth_row.begin() + sp.x0, depth_row.begin() + sp.x1,
                  z > -kInf ? eye_z - z : kInf);
      }
    }
    const auto* rgba_bytes = reinterpret_cast<const uint8_t*>(rgba_row.data());  // RGBA order
    out.color.pixels.insert(out.color.pixels.end(), rgba_bytes, rgba_bytes + size_t(W) * 4);
    if (scene.outputs.class_id)
      out.class_id.values.insert(out.class_id.values.end(), class_row.begin(), class_row.end());
    if (scene.outputs.depth)
      out.depth.values.insert(out.depth.values.end(), depth_row.begin(), depth_row.end());
  }

  // Step 4: the ego and the trajectories on top, depth-tested against the base heights and
  // each other inside the window they cover.
  std::vector<TriangleMesh> trajectory_meshes;
  for (const auto& tr : geom.trajectories)
    trajectory_meshes.push_back(triangulate_trajectory(tr, 10));
  std::vector<ProjectedOverlay> overlays;
  if (!geom.ego.indices.empty())
    overlays.push_back(ProjectedOverlay{&geom.ego, geom.ego_color, kPixelEgo, {}});
  for (size_t t = 0; t < trajectory_meshes.size(); ++t)
    overlays.push_back(
        ProjectedOverlay{&trajectory_meshes[t], geom.trajectories[t].color, kPixelTrajectory, {}});
  HeightField heights{row_base, col_j, column_z, empty_z, 0, 0, 0, 0, {}};
  float lo_x = kInf, lo_y = kInf, hi_x = -kInf, hi_y = -kInf;
  for (ProjectedOverlay& o : overlays) {
    o.screen.reserve(o.mesh->positions.size());
    for (const auto& p : o.mesh->positions) {
      o.screen.push_back(cam.project(p));
      if (!o.screen.back()) continue;
      const Eigen::Vector2f& s = o.screen.back()->pixel;
      lo_x = std::min(lo_x, s.x()), hi_x = std::max(hi_x, s.x());
      lo_y = std::min(lo_y, s.y()), hi_y = std::max(hi_y, s.y());
    }
  }
  if (lo_x <= hi_x && lo_y <= hi_y) {
    // The pixel bounds rasterise_overlay uses for a triangle, over all vertices.
    heights.x0 = std::max(0, int(std::floor(lo_x)));
    heights.y0 = std::max(0, int(std::floor(lo_y)));
    const int x1 = std::min(W - 1, int(std::ceil(hi_x))),
              y1 = std::min(H - 1, int(std::ceil(hi_y)));
    if (x1 >= heights.x0 && y1 >= heights.y0) {
      heights.w = x1 - heights.x0 + 1;
      heights.h = y1 - heights.y0 + 1;
      heights.drawn.assign(size_t(heights.w) * heights.h, -kInf);
      for (const ProjectedOverlay& o : overlays) rasterise_overlay(cam, o, rig, heights, out);
    }
  }
  return out;
}

}  // namespace occ
