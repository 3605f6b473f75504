#include "scenes/voxel_mesh.h"

#include <array>
#include <utility>

#include "scenes/error.h"

namespace occ {
namespace {

constexpr int16_t kNoFace = -1;

// Emits one rectangle of the plane `axis` = plane_coord (voxel units) covering [u0, u1] x [v0, v1]
// on the in-plane axes ua, va, facing `sign` along axis.
struct QuadEmitter {
  const GridSpec& spec;
  float seal;  // metres
  VoxelMesh& mesh;

  void emit(int axis, int ua, int va, int sign, int plane_coord, int u0, int u1, int v0, int v1,
            uint8_t label) {
    const float s = spec.voxel_size;
    std::array<float, 4> us = {u0 * s - seal, u1 * s + seal, u1 * s + seal, u0 * s - seal};
    std::array<float, 4> vs = {v0 * s - seal, v0 * s - seal, v1 * s + seal, v1 * s + seal};
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();
    normal[axis] = float(sign);
    const uint32_t base = uint32_t(mesh.positions.size());
    for (int c = 0; c < 4; ++c) {
      Eigen::Vector3f p;
      p[axis] = spec.origin[axis] + plane_coord * s;
      p[ua] = spec.origin[ua] + us[c];
      p[va] = spec.origin[va] + vs[c];
      mesh.positions.push_back(p);
      mesh.normals.push_back(normal);
    }
    // When (ua, va, axis) is right-handed, corners 0-1-2-3 wind counter-clockwise seen from
    // +axis; otherwise the order flips.
    const bool right_handed = ua == (axis + 1) % 3;
    if ((sign > 0) == right_handed) {
      mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    } else {
      mesh.indices.insert(mesh.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
    mesh.triangle_class.push_back(label);
    mesh.triangle_class.push_back(label);
  }
};

}  // namespace

VoxelMesh build_voxel_mesh(const GridSpec& spec, const uint8_t* labels, uint8_t empty_label,
                           const VoxelMeshOptions& options) {
  if (spec.nx <= 0 || spec.ny <= 0 || spec.nz <= 0 || !(spec.voxel_size > 0))
    throw Error("voxel mesh", "grid spec has a non-positive size");
  if (!labels) throw Error("voxel mesh", "no labels given");

  VoxelMesh mesh;
  mesh.positions.reserve(16384);
  mesh.normals.reserve(16384);
  mesh.indices.reserve(24576);
  mesh.triangle_class.reserve(8192);
  QuadEmitter emitter{spec, options.seal_epsilon, mesh};

  const std::array<int, 3> dims = {spec.nx, spec.ny, spec.nz};
  const std::array<size_t, 3> strides = {size_t(spec.ny) * spec.nz, size_t(spec.nz), 1};
  std::vector<int16_t> mask;

  for (int axis = 0; axis < 3; ++axis) {
    // The in-plane axis with the smaller stride runs fastest (v), so mask building reads memory
    // mostly in order.
    int ua = (axis + 1) % 3, va = (axis + 2) % 3;
    if (strides[ua] < strides[va]) std::swap(ua, va);
    const int nd = dims[axis], nu = dims[ua], nv = dims[va];
    const size_t sd = strides[axis], su = strides[ua], sv = strides[va];
    mask.assign(size_t(nu) * nv, kNoFace);
    for (int sign = -1; sign <= 1; sign += 2) {
      for (int p = 0; p < nd; ++p) {
        const int q = p + sign;  // neighbour layer
        const bool neighbour_outside = q < 0 || q >= nd;
        if (neighbour_outside && sign < 0 && axis == 2 && !options.bottom_faces) continue;
        // Step 1: the mask of exposed faces of layer p on this side, indexed [u * nv + v].
        bool any = false;
        const uint8_t* layer = labels + size_t(p) * sd;
        const uint8_t* next = neighbour_outside ? nullptr : labels + size_t(q) * sd;
        for (int u = 0; u < nu; ++u) {
          int16_t* row = mask.data() + size_t(u) * nv;
          const size_t off_u = size_t(u) * su;
          for (int v = 0; v < nv; ++v) {
            const size_t off = off_u + size_t(v) * sv;
            const uint8_t label = layer[off];
            const bool exposed =
                label != empty_label && (neighbour_outside || next[off] == empty_label);
            row[v] = exposed ? int16_t(label) : kNoFace;
            any |= exposed;
          }
        }
        if (!any) continue;
        // Step 2: greedy rectangles; grow along v (contiguous) first, then along u.
        const int plane = sign > 0 ? p + 1 : p;
        for (int u = 0; u < nu; ++u) {
          int16_t* row = mask.data() + size_t(u) * nv;
          for (int v = 0; v < nv;) {
            const int16_t label = row[v];
            if (label == kNoFace) {
              ++v;
              continue;
            }
            int w = 1;
            int h = 1;
            if (options.greedy) {
              while (v + w < nv && row[v + w] == label) ++w;
              for (; u + h < nu; ++h) {
                const int16_t* r = mask.data() + size_t(u + h) * nv + v;
                bool same = true;
                for (int t = 0; t < w && same; ++t) same = r[t] == label;
                if (!same) break;
              }
              for (int a = 1; a < h; ++a) {
                int16_t* r = mask.data() + size_t(u + a) * nv + v;
                for (int t = 0; t < w; ++t) r[t] = kNoFace;
              }
            }
            emitter.emit(axis, ua, va, sign, plane, u, u + h, v, v + w, uint8_t(label));
            v += w;
          }
        }
      }
    }
  }
  return mesh;
}

VoxelMesh build_voxel_mesh(const OccupancyGrid& grid, const VoxelMeshOptions& options) {
  if (grid.semantics.size() != grid.spec.count())
    throw Error("voxel mesh", "grid has " + std::to_string(grid.semantics.size()) +
                                  " labels, its spec needs " + std::to_string(grid.spec.count()));
  return build_voxel_mesh(grid.spec, grid.semantics.data(), kFree, options);
}

}  // namespace occ
