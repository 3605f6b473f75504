#include "render/scene_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "render/camera.h"
#include "render/renderer.h"
#include "render/shading.h"
#include "scenes/error.h"

namespace occ {
namespace {

constexpr float kPi = 3.14159265358979f;

// Appends a convex "frustum" box: bottom rectangle at z0, top rectangle at z1 (x/y ranges may
// differ, giving sloped sides), with flat per-face normals.
void add_frustum(TriangleMesh& m, float bx0, float bx1, float by0, float by1, float z0, float tx0,
                 float tx1, float ty0, float ty1, float z1, const Eigen::Vector3f& color) {
  const Eigen::Vector3f c[8] = {{bx0, by0, z0}, {bx1, by0, z0}, {bx1, by1, z0}, {bx0, by1, z0},
                                {tx0, ty0, z1}, {tx1, ty0, z1}, {tx1, ty1, z1}, {tx0, ty1, z1}};
  // Faces as corner loops, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                           {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (const auto& f : faces) {
    const Eigen::Vector3f n = (c[f[1]] - c[f[0]]).cross(c[f[2]] - c[f[0]]).normalized();
    const uint32_t base = uint32_t(m.positions.size());
    for (int k = 0; k < 4; ++k) {
      m.positions.push_back(c[f[k]]);
      m.normals.push_back(n);
    }
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    m.colors.push_back(color);
    m.colors.push_back(color);
  }
}

// A closed cylinder from a to b (flat-shaded caps, smooth sides).
void add_cylinder(TriangleMesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, float r,
                  int sides, const Eigen::Vector3f& color) {
  const Eigen::Vector3f axis = (b - a).normalized();
  Eigen::Vector3f t =
      std::abs(axis.z()) < 0.9f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX();
  const Eigen::Vector3f u = axis.cross(t).normalized(), v = axis.cross(u);
  const uint32_t base = uint32_t(m.positions.size());
  for (int s = 0; s < sides; ++s) {
    const float ang = 2.0f * kPi * s / sides;
    const Eigen::Vector3f n = std::cos(ang) * u + std::sin(ang) * v;
    m.positions.push_back(a + r * n);
    m.normals.push_back(n);
    m.positions.push_back(b + r * n);
    m.normals.push_back(n);
  }
  for (int s = 0; s < sides; ++s) {
    const uint32_t i0 = base + 2 * s, i1 = base + 2 * ((s + 1) % sides);
    m.indices.insert(m.indices.end(), {i0, i1, i1 + 1, i0, i1 + 1, i0 + 1});
    m.colors.push_back(color);
    m.colors.push_back(color);
  }
  // Caps: a fan around a centre vertex each.
  for (int end = 0; end < 2; ++end) {
    const Eigen::Vector3f centre = end ? b : a;
    const Eigen::Vector3f n = end ? axis : Eigen::Vector3f(-axis);
    const uint32_t c = uint32_t(m.positions.size());
    m.positions.push_back(centre);
    m.normals.push_back(n);
    for (int s = 0; s < sides; ++s) {
      const float ang = 2.0f * kPi * s / sides;
      m.positions.push_back(centre + r * (std::cos(ang) * u + std::sin(ang) * v));
      m.normals.push_back(n);
    }
    for (int s = 0; s < sides; ++s) {
      const uint32_t p0 = c + 1 + s, p1 = c + 1 + (s + 1) % sides;
      if (end)
        m.indices.insert(m.indices.end(), {c, p0, p1});
      else
        m.indices.insert(m.indices.end(), {c, p1, p0});
      m.colors.push_back(color);
    }
  }
}

void add_sphere(TriangleMesh& m, const Eigen::Vector3f& centre, float r, int slices,
                const Eigen::Vector3f& color) {
  const int stacks = std::max(4, slices / 2);
  const uint32_t base = uint32_t(m.positions.size());
  for (int i = 0; i <= stacks; ++i) {
    const float th = kPi * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const float ph = 2.0f * kPi * j / slices;
      const Eigen::Vector3f n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              std::cos(th));
      m.positions.push_back(centre + r * n);
      m.normals.push_back(n);
    }
  }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = base + i * (slices + 1) + j, b = a + slices + 1;
      m.indices.insert(m.indices.end(), {a, b, a + 1, a + 1, b, b + 1});
      m.colors.push_back(color);
      m.colors.push_back(color);
    }
}

// Fits a mesh into `size` uniformly: centred on x/y, bottom at z = 0.
void fit_to_size(TriangleMesh& m, const Eigen::Vector3f& size, const std::string& where) {
  if (m.positions.empty()) throw Error(where, "model has no triangles");
  Eigen::Vector3f lo = m.positions[0], hi = m.positions[0];
  for (const auto& p : m.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f ext = hi - lo;
  float scale = std::numeric_limits<float>::max();
  for (int a = 0; a < 3; ++a)
    if (ext[a] > 1e-9f) scale = std::min(scale, size[a] / ext[a]);
  if (!std::isfinite(scale) || scale == std::numeric_limits<float>::max())
    throw Error(where, "model is degenerate (zero extent)");
  const Eigen::Vector3f shift(-0.5f * (lo.x() + hi.x()), -0.5f * (lo.y() + hi.y()), -lo.z());
  for (auto& p : m.positions) p = (p + shift) * scale;
}

}  // namespace

void TriangleMesh::append(const TriangleMesh& other) {
  const uint32_t base = uint32_t(positions.size());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  for (uint32_t i : other.indices) indices.push_back(base + i);
  colors.insert(colors.end(), other.colors.begin(), other.colors.end());
}

std::vector<uint8_t> display_labels(const RenderScene& scene) {
  const OccupancyGrid& grid = scene.grid;
  const size_t n = grid.spec.count();
  // Diff views take visibility from the ground truth's mask (what could be seen at all).
  const std::vector<uint8_t>* mask = nullptr;
  if (scene.truth && scene.truth->has_camera_mask())
    mask = &scene.truth->mask_camera;
  else if (grid.has_camera_mask())
    mask = &grid.mask_camera;
  if (scene.mask_mode == MaskMode::Show) mask = nullptr;
  constexpr int kValues = 32;  // classes 0..16 and free (17); larger values count as themselves
  std::vector<uint8_t> labels(n);
  // Through raw pointers: a byte store through labels[v] may alias the vector's own pointer.
  uint8_t* out = labels.data();
  const uint8_t* f = grid.semantics.data();
  const uint8_t* m = mask ? mask->data() : nullptr;

  if (!scene.truth) {
    // A single grid (every video panel but the diff): selects, written as masks rather than
    // ternaries so that the loops vectorise (GCC keeps branches there). Outside the mask a label
    // is ORed with kLabelDimmed, or with 255 (= kLabelEmpty) to hide it; kLabelEmpty stays itself.
    static_assert(kLabelEmpty == 255);
    const uint8_t outside_bits = scene.mask_mode == MaskMode::Hide ? kLabelEmpty : kLabelDimmed;
    auto label_of = [](uint8_t value) {
      value = std::min<uint8_t>(value, kValues - 1);
      return uint8_t(value | uint8_t(-uint8_t(value == kFree)));  // free -> kLabelEmpty
    };
    if (!m)
      for (size_t v = 0; v < n; ++v) out[v] = label_of(f[v]);
    else
      for (size_t v = 0; v < n; ++v)
        out[v] = uint8_t(label_of(f[v]) | (outside_bits & uint8_t(-uint8_t(m[v] == 0))));
    return labels;
  }

  // A diff, table-driven (a branchy per-voxel loop was ~1 ms a frame): the label of each
  // (forecast, truth) pair of values, then what a label becomes outside the mask.
  const bool errors_only = scene.diff_mode == DiffMode::ErrorsOnly;
  auto clamp_value = [](uint8_t v) { return std::min<int>(v, kValues - 1); };
  std::array<uint8_t, kValues * kValues> pair_label{};
  for (int fv = 0; fv < kValues; ++fv)
    for (int tv = 0; tv < kValues; ++tv) {
      uint8_t label = kLabelEmpty;
      const bool fo = fv != kFree, to = tv != kFree;
      if (fo && to)
        label = fv == tv ? (errors_only ? kLabelEmpty : uint8_t(fv)) : kPixelWrongClass;
      else if (fo)
        label = kPixelFalsePositive;
      else if (to)
        label = kPixelFalseNegative;
      pair_label[size_t(fv * kValues + tv)] = label;
    }
  std::array<uint8_t, 256> outside_mask{};
  for (int l = 0; l < 256; ++l)
    outside_mask[size_t(l)] = l == kLabelEmpty || scene.mask_mode == MaskMode::Hide
                                  ? kLabelEmpty
                                  : uint8_t(l | kLabelDimmed);
  const uint8_t* t = scene.truth->semantics.data();
  for (size_t v = 0; v < n; ++v) {
    const uint8_t label = pair_label[size_t(clamp_value(f[v]) * kValues + clamp_value(t[v]))];
    out[v] = m && !m[v] ? outside_mask[label] : label;
  }
  return labels;
}

Rgb diff_color(uint8_t diff_label) {
  switch (diff_label) {
    case kPixelWrongClass:
      return {240, 228, 66};  // Okabe-Ito yellow
    case kPixelFalsePositive:
      return {213, 94, 0};  // vermillion
    case kPixelFalseNegative:
      return {0, 114, 178};  // blue
    default:
      return {128, 128, 128};
  }
}

MaterialTable make_materials(const RenderScene& scene) {
  MaterialTable table;
  for (int label = 0; label < kNumDisplayLabels; ++label) {
    Material& m = table[label];
    const int base = label & ~int(kLabelDimmed);
    if (base < kNumSemanticClasses) {
      m.albedo = srgb_to_linear(class_color(base, scene.palette));
      // "others" is black in the OccWorld palette; keep it a readable charcoal.
      m.albedo = m.albedo.cwiseMax(Eigen::Vector3f::Constant(0.025f));
      m.pixel_class = uint8_t(base);
    } else if (base >= kPixelWrongClass && base <= kPixelFalseNegative) {
      m.albedo = srgb_to_linear(diff_color(uint8_t(base)));
      m.pixel_class = uint8_t(base);
      // Patterns make the categories distinct without relying on hue alone.
      if (base == kPixelWrongClass) {
        m.pattern = SurfacePattern::Stripes;
        m.albedo2 = srgb_to_linear(Rgb{230, 159, 0});  // orange stripes
      } else if (base == kPixelFalseNegative) {
        m.pattern = SurfacePattern::Stripes;
        m.albedo2 = srgb_to_linear(Rgb{86, 180, 233});  // sky-blue stripes
      }
    } else {
      m.pixel_class = kPixelBackground;
    }
    if (label & kLabelDimmed) {
      // Outside the camera mask: washed out towards light grey, pattern kept.
      const Eigen::Vector3f grey = Eigen::Vector3f::Constant(0.55f);
      m.albedo = 0.3f * m.albedo + 0.7f * grey;
      m.albedo2 = 0.3f * m.albedo2 + 0.7f * grey;
    }
  }
  return table;
}

TriangleMesh builtin_car_mesh(const Eigen::Vector3f& size) {
  const float L = size.x(), W = size.y(), H = size.z();
  const Eigen::Vector3f paint(0.80f, 0.80f, 0.84f);
  const Eigen::Vector3f glass(0.05f, 0.07f, 0.10f);
  const Eigen::Vector3f tyre(0.02f, 0.02f, 0.02f);
  const Eigen::Vector3f light(1.0f, 0.85f, 0.4f);
  TriangleMesh m;
  const float hx = 0.5f * L, hy = 0.5f * W;
  // Body: from above the wheels' centres to the belt line, slightly tapered at the top.
  add_frustum(m, -hx, hx, -hy, hy, 0.16f * H, -hx + 0.02f * L, hx - 0.05f * L, -hy + 0.03f * W,
              hy - 0.03f * W, 0.52f * H, paint);
  // Cabin (glass) and roof.
  add_frustum(m, -0.36f * L, 0.20f * L, -0.44f * W, 0.44f * W, 0.52f * H, -0.30f * L, 0.02f * L,
              -0.38f * W, 0.38f * W, 0.90f * H, glass);
  add_frustum(m, -0.30f * L, 0.02f * L, -0.38f * W, 0.38f * W, 0.90f * H, -0.29f * L, 0.01f * L,
              -0.37f * W, 0.37f * W, 1.0f * H, paint);
  // Head lights, so the heading reads in a top view too.
  for (float s : {-1.0f, 1.0f})
    add_frustum(m, hx - 0.02f * L, hx + 0.005f * L, s * 0.30f * W - 0.09f * W,
                s * 0.30f * W + 0.09f * W, 0.36f * H, hx - 0.05f * L, hx - 0.01f * L,
                s * 0.30f * W - 0.09f * W, s * 0.30f * W + 0.09f * W, 0.46f * H, light);
  // Wheels: axis along y.
  const float r = 0.2f * H;
  for (float sx : {-1.0f, 1.0f})
    for (float sy : {-1.0f, 1.0f}) {
      const float x = sx * 0.31f * L, y0 = sy * (hy - 0.01f * W), y1 = sy * (hy - 0.14f * W);
      add_cylinder(m, {x, y1, r}, {x, y0, r}, r, 14, tyre);
    }
  return m;
}

TriangleMesh load_vehicle_model(const std::string& path, const Eigen::Vector3f& size) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path, "vehicle model file does not exist or is not a regular file");
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                  aiProcess_PreTransformVertices | aiProcess_JoinIdenticalVertices);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw Error(path, std::string("cannot read vehicle model: ") + importer.GetErrorString());
  TriangleMesh m;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* mesh = scene->mMeshes[mi];
    Eigen::Vector3f color(0.7f, 0.7f, 0.72f);
    aiColor4D diffuse;
    if (mesh->mMaterialIndex < scene->mNumMaterials &&
        aiGetMaterialColor(scene->mMaterials[mesh->mMaterialIndex], AI_MATKEY_COLOR_DIFFUSE,
                           &diffuse) == AI_SUCCESS)
      color = Eigen::Vector3f(diffuse.r, diffuse.g, diffuse.b);
    const uint32_t base = uint32_t(m.positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      m.positions.emplace_back(p.x, p.y, p.z);
      if (mesh->HasNormals()) {
        const aiVector3D& n = mesh->mNormals[v];
        m.normals.emplace_back(n.x, n.y, n.z);
      } else {
        m.normals.emplace_back(0.0f, 0.0f, 1.0f);
      }
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      m.indices.insert(m.indices.end(),
                       {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
      m.colors.push_back(color);
    }
  }
  if (m.indices.empty()) throw Error(path, "vehicle model has no triangles");
  fit_to_size(m, size, path);
  return m;
}

TriangleMesh triangulate_trajectory(const TrajectoryGeometry& tr, int sides) {
  TriangleMesh m;
  for (const auto& seg : tr.segments) {
    if ((seg[1] - seg[0]).norm() < 1e-5f) continue;
    add_cylinder(m, seg[0], seg[1], tr.radius, sides, tr.color);
    add_sphere(m, seg[1], tr.radius, sides, tr.color);
  }
  for (const auto& p : tr.markers) add_sphere(m, p, tr.marker_radius, sides + 4, tr.color);
  return m;
}

float estimate_ego_ground(const OccupancyGrid& grid) {
  const GridSpec& s = grid.spec;
  std::vector<float> tops;
  const int ci = s.nx / 2, cj = s.ny / 2;
  const int reach = std::max(1, int(std::lround(6.0f / s.voxel_size)));
  for (int i = std::max(0, ci - reach); i < std::min(s.nx, ci + reach); ++i)
    for (int j = std::max(0, cj - reach); j < std::min(s.ny, cj + reach); ++j)
      for (int k = s.nz - 1; k >= 0; --k) {
        const uint8_t c = grid.at(i, j, k);
        if (c >= 11 && c <= 14) {
          tops.push_back(s.origin.z() + s.voxel_size * float(k + 1));
          break;
        }
      }
  if (tops.empty()) return s.origin.z();
  std::nth_element(tops.begin(), tops.begin() + tops.size() / 2, tops.end());
  return tops[tops.size() / 2];
}

SceneGeometry build_scene_geometry(const RenderScene& scene, bool voxel_mesh) {
  scene.validate();
  SceneGeometry g;
  if (voxel_mesh) {
    const std::vector<uint8_t> labels = display_labels(scene);
    VoxelMeshOptions mesh_options;
    mesh_options.bottom_faces = false;
    g.voxels = build_voxel_mesh(scene.grid.spec, labels.data(), kLabelEmpty, mesh_options);
  }
  g.materials = make_materials(scene);
  g.floor_z = scene.grid.spec.origin.z();
  const OccupancyGrid& ground_source = scene.truth ? *scene.truth : scene.grid;
  g.ground_z =
      std::isfinite(scene.ego.ground_z) ? scene.ego.ground_z : estimate_ego_ground(ground_source);

  if (scene.ego.visible) {
    g.ego = scene.ego.model_path.empty() ? builtin_car_mesh(scene.ego.size)
                                         : load_vehicle_model(scene.ego.model_path, scene.ego.size);
    const float c = std::cos(scene.ego.yaw_rad), s = std::sin(scene.ego.yaw_rad);
    Eigen::Matrix3f rot;
    rot << c, -s, 0, s, c, 0, 0, 0, 1;
    const Eigen::Vector3f t(scene.ego.position.x(), scene.ego.position.y(), g.ground_z);
    for (auto& p : g.ego.positions) p = rot * p + t;
    for (auto& n : g.ego.normals) n = rot * n;
    g.ego_color = srgb_to_linear(scene.ego.color);
    // The built-in car's paint follows the requested colour.
    if (scene.ego.model_path.empty())
      for (auto& col : g.ego.colors)
        if (col.isApprox(Eigen::Vector3f(0.80f, 0.80f, 0.84f))) col = g.ego_color;
  }

  for (const auto& tr : scene.trajectories) {
    TrajectoryGeometry tg;
    tg.radius = tr.radius;
    tg.marker_radius = 2.0f * tr.radius;
    tg.color = srgb_to_linear(tr.color);
    const float z = g.ground_z + tr.height;
    std::vector<Eigen::Vector3f> pts;
    pts.emplace_back(tr.start.x(), tr.start.y(), z);
    for (const auto& p : tr.points) pts.emplace_back(p.x(), p.y(), z);
    if (tr.markers)
      for (size_t i = 1; i < pts.size(); ++i) tg.markers.push_back(pts[i]);
    if (tr.style == TrajectoryStyle::Solid) {
      for (size_t i = 0; i + 1 < pts.size(); ++i) tg.segments.push_back({pts[i], pts[i + 1]});
    } else {
      // Dashes of 0.9 m with 0.6 m gaps, measured along the whole polyline.
      const float dash = 0.9f, period = 1.5f;
      float along = 0.0f;
      for (size_t i = 0; i + 1 < pts.size(); ++i) {
        const Eigen::Vector3f a = pts[i], b = pts[i + 1];
        const float len = (b - a).norm();
        float t = 0.0f;
        while (t < len) {
          const float phase = std::fmod(along + t, period);
          const float step =
              phase < dash ? std::min(dash - phase, len - t) : std::min(period - phase, len - t);
          if (phase < dash && step > 1e-4f)
            tg.segments.push_back({a + (b - a) * (t / len), a + (b - a) * ((t + step) / len)});
          t += std::max(step, 1e-4f);
        }
        along += len;
      }
    }
    g.trajectories.push_back(std::move(tg));
  }
  return g;
}

std::shared_ptr<const PreparedScene> prepare_scene(RenderScene scene, const Camera& camera) {
  auto prepared = std::make_shared<PreparedScene>();
  prepared->voxel_mesh = !(scene.quality.fast_bev && is_top_down(camera));
  prepared->geometry = build_scene_geometry(scene, prepared->voxel_mesh);  // validates the scene
  prepared->scene = std::move(scene);
  return prepared;
}

}  // namespace occ
