#include "scenes/voxel_mesh.h"

#include <algorithm>
#include <array>
#include <utility>

#include "scenes/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace occ {
namespace {

// Binary greedy meshing. Occupancy is kept as bit masks: one per voxel column along z (bit k =
// voxel k is occupied), from which the exposed faces of every plane come out as rows of 64-bit
// words (a face is exposed where the voxel is occupied and its neighbour is not). Empty rows and
// runs are skipped a word at a time (ctz), so the time goes to the faces that exist, not to the
// 3.8M face slots of a 200x200x16 frame. The rectangles are exactly those of the classic
// per-cell greedy scan (same order, same sizes): runs along v first, then grown along u while
// the next row holds the same run of the same class.

// A rows x words bit matrix: bit v of row u is word v / 64, bit v % 64.
struct BitRows {
  int rows = 0, words = 0;
  std::vector<uint64_t> bits;

  void reset(int r, int w) {
    rows = r;
    words = w;
    bits.assign(size_t(r) * size_t(w), 0);
  }
  uint64_t* row(int u) { return bits.data() + size_t(u) * words; }
  const uint64_t* row(int u) const { return bits.data() + size_t(u) * words; }
};

inline int words_for(int n) {
  return (n + 63) / 64;
}
inline bool test_bit(const uint64_t* row, int v) {
  return (row[v >> 6] >> (v & 63)) & 1u;
}

// Bits [v, v + w) of a row: all set?
inline bool all_set(const uint64_t* row, int v, int w) {
  while (w > 0) {
    const int b = v & 63, n = std::min(w, 64 - b);
    const uint64_t m = (n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1)) << b;
    if ((row[v >> 6] & m) != m) return false;
    v += n;
    w -= n;
  }
  return true;
}

inline void clear_bits(uint64_t* row, int v, int w) {
  while (w > 0) {
    const int b = v & 63, n = std::min(w, 64 - b);
    const uint64_t m = (n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1)) << b;
    row[v >> 6] &= ~m;
    v += n;
    w -= n;
  }
}

// Length of the run of set bits starting at v (bit v set); bits at and past nv are never set.
inline int run_length(const uint64_t* row, int v, int nv) {
  const int start = v;
  for (;;) {
    const int b = v & 63;
    const uint64_t stops = ~(row[v >> 6] >> b);  // a one where the run ends
    const int n = stops ? __builtin_ctzll(stops) : 64;
    if (n < 64 - b) return std::min(v + n, nv) - start;
    v += 64 - b;
    if (v >= nv) return nv - start;
  }
}

// One merged rectangle of plane `axis` = plane (voxel units) covering [u0, u1) x [v0, v1).
struct Quad {
  uint16_t u0, u1, v0, v1;
  uint16_t plane;
  uint8_t axis_sign;  // axis * 2 + (sign > 0)
  uint8_t label;
};

// The faces of one plane (one axis, side and layer) as bit rows over (u, v), with a view of the
// labels of the layer's voxels at (u, v).
struct PlaneView {
  const uint8_t* layer;  // labels of the owning layer
  size_t su, sv;         // label strides along u and v
  uint8_t label(int u, int v) const { return layer[size_t(u) * su + size_t(v) * sv]; }
};

// Bit v of the result: row[v] == label, for v < n (n <= 64).
inline uint64_t equal_mask(const uint8_t* row, int n, uint8_t label) {
  uint64_t m = 0;
  int v = 0;
#if defined(__SSE2__)
  const __m128i want = _mm_set1_epi8(char(label));
  for (; v + 16 <= n; v += 16) {
    const __m128i got = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + v));
    m |= uint64_t(uint32_t(_mm_movemask_epi8(_mm_cmpeq_epi8(got, want)))) << v;
  }
#endif
  for (; v < n; ++v) m |= uint64_t(row[v] == label) << v;
  return m;
}

// merge_plane for planes whose rows are one word and whose labels are contiguous along v (the x
// and y planes of grids up to 64 high): runs and row tests are word operations on the exposed
// bits ANDed with a class-equality mask, not loops over faces.
void merge_plane_one_word(BitRows& faces, int nv, const PlaneView& view, bool greedy, int plane,
                          uint8_t axis_sign, std::vector<Quad>& quads) {
  const int nu = faces.rows;
  for (int u = 0; u < nu; ++u) {
    uint64_t bits = faces.bits[size_t(u)];
    const uint8_t* labels_u = view.layer + size_t(u) * view.su;
    while (bits) {
      const int v = __builtin_ctzll(bits);
      const uint8_t label = labels_u[v];
      int w = 1, h = 1;
      uint64_t run = uint64_t(1) << v;
      if (greedy) {
        const uint64_t stops = ~((bits & equal_mask(labels_u, nv, label)) >> v);
        w = stops ? __builtin_ctzll(stops) : 64 - v;
        run = (w == 64 ? ~uint64_t(0) : (uint64_t(1) << w) - 1) << v;
        for (; u + h < nu; ++h) {
          uint64_t& next = faces.bits[size_t(u + h)];
          if ((next & run) != run) break;
          const uint8_t* labels_next = view.layer + size_t(u + h) * view.su;
          if ((equal_mask(labels_next, nv, label) & run) != run) break;
          next &= ~run;
        }
      }
      bits &= ~run;
      quads.push_back(Quad{uint16_t(u), uint16_t(u + h), uint16_t(v), uint16_t(v + w),
                           uint16_t(plane), axis_sign, label});
    }
  }
}

// Greedy rectangles of one plane; consumes (clears) `faces`.
void merge_plane(BitRows& faces, int nv, const PlaneView& view, bool greedy, int plane,
                 uint8_t axis_sign, std::vector<Quad>& quads) {
  const int nu = faces.rows;
  for (int u = 0; u < nu; ++u) {
    uint64_t* row = faces.row(u);
    for (int wi = 0; wi < faces.words; ++wi) {
      while (row[wi]) {
        const int v = wi * 64 + __builtin_ctzll(row[wi]);
        const uint8_t label = view.label(u, v);
        int w = 1, h = 1;
        if (greedy) {
          // Along v: the run of exposed faces, cut where the class changes.
          const int run = run_length(row, v, nv);
          while (w < run && view.label(u, v + w) == label) ++w;
          // Along u: rows that hold all of [v, v + w) exposed with the same class.
          for (; u + h < nu; ++h) {
            const uint64_t* next = faces.row(u + h);
            if (!all_set(next, v, w)) break;
            bool same = true;
            for (int t = 0; t < w && same; ++t) same = view.label(u + h, v + t) == label;
            if (!same) break;
          }
          for (int a = 1; a < h; ++a) clear_bits(faces.row(u + a), v, w);
        }
        clear_bits(row, v, w);
        quads.push_back(Quad{uint16_t(u), uint16_t(u + h), uint16_t(v), uint16_t(v + w),
                             uint16_t(plane), axis_sign, label});
      }
    }
  }
}

// Occupancy per column: bit k of row i * ny + j is voxel (i, j, k) occupied.
BitRows column_bits(const GridSpec& spec, const uint8_t* labels, uint8_t empty_label) {
  const int nx = spec.nx, ny = spec.ny, nz = spec.nz;
  const int wz = words_for(nz);
  BitRows columns;  // row i * ny + j
  columns.reset(nx * ny, wz);
  for (int c = 0; c < nx * ny; ++c) {
    const uint8_t* col = labels + size_t(c) * nz;
    uint64_t* bits = columns.row(c);
    for (int k0 = 0; k0 < nz; k0 += 64) {
      const int n = std::min(64, nz - k0);
      uint64_t word = 0;
      int k = 0;
#if defined(__SSE2__)
      // 16 labels per compare: the bytes equal to empty_label, as a 16-bit mask.
      const __m128i empty = _mm_set1_epi8(char(empty_label));
      for (; k + 16 <= n; k += 16) {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(col + k0 + k));
        const uint32_t is_empty = uint32_t(_mm_movemask_epi8(_mm_cmpeq_epi8(v, empty)));
        word |= uint64_t(~is_empty & 0xFFFFu) << k;
      }
#endif
      for (; k < n; ++k) word |= uint64_t(col[k0 + k] != empty_label) << k;
      bits[k0 >> 6] = word;
    }
  }
  return columns;
}

// Step 2a. x and y faces: rows are columns (u = j or i, v = k); a face of column c on side s is
// exposed where c is occupied and the neighbouring column is not (or is outside the grid).
void merge_xy_planes(const GridSpec& spec, const uint8_t* labels, const BitRows& columns,
                     bool greedy, std::vector<Quad>& quads) {
  const int nx = spec.nx, ny = spec.ny, nz = spec.nz, wz = columns.words;
  const size_t sx = size_t(ny) * nz, sy = size_t(nz);
  // Columns in y-major order too, so that the rows of a y plane are contiguous like those of
  // an x plane and a plane's faces come out of one vectorised AND-NOT.
  BitRows transposed;
  transposed.reset(nx * ny, wz);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      std::copy(columns.row(i * ny + j), columns.row(i * ny + j) + wz, transposed.row(j * nx + i));
  BitRows faces;
  for (int axis = 0; axis < 2; ++axis) {
    const int nd = axis == 0 ? nx : ny, nu = axis == 0 ? ny : nx;
    const BitRows& src = axis == 0 ? columns : transposed;  // plane p: rows p * nu on
    const size_t count = size_t(nu) * wz;
    faces.reset(nu, wz);
    for (int sign = -1; sign <= 1; sign += 2) {
      for (int p = 0; p < nd; ++p) {
        const int q = p + sign;
        const uint64_t* self = src.row(p * nu);
        uint64_t* out = faces.bits.data();
        uint64_t any = 0;
        if (q < 0 || q >= nd) {
          for (size_t t = 0; t < count; ++t) any |= out[t] = self[t];
        } else {
          const uint64_t* other = src.row(q * nu);
          for (size_t t = 0; t < count; ++t) any |= out[t] = self[t] & ~other[t];
        }
        if (!any) continue;
        PlaneView view{labels + size_t(p) * (axis == 0 ? sx : sy), axis == 0 ? sy : sx, 1};
        const int plane = sign > 0 ? p + 1 : p;
        const uint8_t axis_sign = uint8_t(axis * 2 + (sign > 0));
        if (wz == 1)
          merge_plane_one_word(faces, nz, view, greedy, plane, axis_sign, quads);
        else
          merge_plane(faces, nz, view, greedy, plane, axis_sign, quads);
      }
    }
  }
}

// Step 2b. z faces: a column's faces facing up (down) are its occupied voxels whose upper (lower)
// neighbour is empty; they are scattered into per-layer planes (u = i, v = j).
void merge_z_planes(const GridSpec& spec, const uint8_t* labels, const BitRows& columns,
                    const VoxelMeshOptions& options, std::vector<Quad>& quads) {
  const int nx = spec.nx, ny = spec.ny, nz = spec.nz, wz = columns.words;
  const size_t sx = size_t(ny) * nz, sy = size_t(nz);
  {
    const int wy = words_for(ny);
    for (int sign = -1; sign <= 1; sign += 2) {
      std::vector<BitRows> layers(nz);
      for (auto& l : layers) l.reset(nx, wy);
      std::vector<char> layer_any(nz, 0);
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
          const uint64_t* col = columns.row(i * ny + j);
          for (int w = 0; w < wz; ++w) {
            // Neighbour bits: k + 1 (up) or k - 1 (down), across word boundaries.
            uint64_t neighbour;
            if (sign > 0)
              neighbour = (col[w] >> 1) | (w + 1 < wz ? col[w + 1] << 63 : 0);
            else
              neighbour = (col[w] << 1) | (w > 0 ? col[w - 1] >> 63 : 0);
            uint64_t exposed = col[w] & ~neighbour;
            while (exposed) {
              const int k = w * 64 + __builtin_ctzll(exposed);
              exposed &= exposed - 1;
              layers[k].row(i)[j >> 6] |= uint64_t(1) << (j & 63);
              layer_any[k] = 1;
            }
          }
        }
      for (int p = 0; p < nz; ++p) {
        if (!layer_any[p]) continue;
        if (p == 0 && sign < 0 && !options.bottom_faces) continue;
        PlaneView view{labels + size_t(p), sx, sy};
        const int plane = sign > 0 ? p + 1 : p;
        merge_plane(layers[p], ny, view, options.greedy, plane, uint8_t(2 * 2 + (sign > 0)), quads);
      }
    }
  }
}

template <int Axis>
void emit_quad(const GridSpec& spec, float seal, const Quad& qd, size_t n, VoxelMesh& mesh) {
  // (u, v) as in the scan: y/z for x planes, x/z for y planes, x/y for z planes.
  constexpr int ua = Axis == 0 ? 1 : 0, va = Axis == 2 ? 1 : 2;
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "positions are packed xyz");
  const float s = spec.voxel_size;
  const int sign = (qd.axis_sign & 1) ? 1 : -1;
  const float u0 = spec.origin[ua] + (qd.u0 * s - seal), u1 = spec.origin[ua] + (qd.u1 * s + seal);
  const float v0 = spec.origin[va] + (qd.v0 * s - seal), v1 = spec.origin[va] + (qd.v1 * s + seal);
  const float d = spec.origin[Axis] + qd.plane * s;
  const float us[4] = {u0, u1, u1, u0}, vs[4] = {v0, v0, v1, v1};
  float* p = mesh.positions[4 * n].data();
  float* nrm = mesh.normals[4 * n].data();
  for (int c = 0; c < 4; ++c) {
    p[3 * c + Axis] = d;
    p[3 * c + ua] = us[c];
    p[3 * c + va] = vs[c];
    nrm[3 * c + Axis] = float(sign);
    nrm[3 * c + ua] = 0.0f;
    nrm[3 * c + va] = 0.0f;
  }
  // When (ua, va, axis) is right-handed, corners 0-1-2-3 wind counter-clockwise seen from
  // +axis; otherwise the order flips.
  constexpr bool right_handed = ua == (Axis + 1) % 3;
  const uint32_t base = uint32_t(4 * n);
  uint32_t* idx = mesh.indices.data() + 6 * n;
  if ((sign > 0) == right_handed) {
    const uint32_t order[6] = {base, base + 1, base + 2, base, base + 2, base + 3};
    std::copy(order, order + 6, idx);
  } else {
    const uint32_t order[6] = {base, base + 2, base + 1, base, base + 3, base + 2};
    std::copy(order, order + 6, idx);
  }
  mesh.triangle_class[2 * n] = mesh.triangle_class[2 * n + 1] = qd.label;
}

// Step 3. Quads [first, last) to vertices and triangles of `mesh`, sized already. Each quad is
// grown by the seal along its plane (see VoxelMeshOptions::seal_epsilon).
void emit_quads(const GridSpec& spec, float seal, const std::vector<Quad>& quads, size_t first,
                size_t last, VoxelMesh& mesh) {
  for (size_t n = first; n < last; ++n) {
    const Quad& qd = quads[n];
    switch (qd.axis_sign >> 1) {
      case 0:
        emit_quad<0>(spec, seal, qd, n, mesh);
        break;
      case 1:
        emit_quad<1>(spec, seal, qd, n, mesh);
        break;
      default:
        emit_quad<2>(spec, seal, qd, n, mesh);
    }
  }
}

}  // namespace

VoxelMesh build_voxel_mesh(const GridSpec& spec, const uint8_t* labels, uint8_t empty_label,
                           const VoxelMeshOptions& options) {
  if (spec.nx <= 0 || spec.ny <= 0 || spec.nz <= 0 || !(spec.voxel_size > 0))
    throw Error("voxel mesh", "grid spec has a non-positive size");
  if (!labels) throw Error("voxel mesh", "no labels given");
  // Quads store coordinates as 16 bits.
  if (spec.nx > 65535 || spec.ny > 65535 || spec.nz > 65535)
    throw Error("voxel mesh", "grid is too large to mesh (more than 65535 voxels along an axis)");

  // Step 1: occupancy per column.
  const BitRows columns = column_bits(spec, labels, empty_label);

  // Step 2: per axis, side and layer, the exposed faces as bit rows, merged into quads. The
  // planes are visited in the same order as the classic scan, so quads keep its order (x and y
  // planes, then z planes). The in-plane axis with the smaller label stride is v.
  // (A second thread for the z planes and half of step 3 measured no faster on the 2-core VM:
  // 5.4-5.7 ms against 5.3-5.4 ms.)
  std::vector<Quad> quads;
  quads.reserve(size_t(spec.nx) * spec.ny);
  merge_xy_planes(spec, labels, columns, options.greedy, quads);
  merge_z_planes(spec, labels, columns, options, quads);

  // Step 3: vertices and triangles, sized exactly once.
  VoxelMesh mesh;
  const size_t nq = quads.size();
  mesh.positions.resize(4 * nq);
  mesh.normals.resize(4 * nq);
  mesh.indices.resize(6 * nq);
  mesh.triangle_class.resize(2 * nq);
  emit_quads(spec, options.seal_epsilon, quads, 0, nq, mesh);
  return mesh;
}

VoxelMesh build_voxel_mesh(const OccupancyGrid& grid, const VoxelMeshOptions& options) {
  if (grid.semantics.size() != grid.spec.count())
    throw Error("voxel mesh", "grid has " + std::to_string(grid.semantics.size()) +
                                  " labels, its spec needs " + std::to_string(grid.spec.count()));
  return build_voxel_mesh(grid.spec, grid.semantics.data(), kFree, options);
}

}  // namespace occ
