#include "analysis/realism.h"

#include <algorithm>
#include <cstdio>

#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ {
namespace {

bool is_ground(uint8_t c) {
  return c >= uint8_t(OccClass::DriveableSurface) && c <= uint8_t(OccClass::Terrain);
}

RealismStat stat_of(const std::vector<FrameRealism>& frames, double FrameRealism::*field) {
  RealismStat s;
  if (frames.empty()) return s;
  s.min = s.max = frames[0].*field;
  for (const FrameRealism& f : frames) {
    s.mean += f.*field;
    s.min = std::min(s.min, f.*field);
    s.max = std::max(s.max, f.*field);
  }
  s.mean /= double(frames.size());
  return s;
}

}  // namespace

FrameRealism frame_realism(const OccupancyGrid& g) {
  const GridSpec& s = g.spec;
  FrameRealism r;
  uint64_t occupied = 0, enclosed = 0, pillars = 0, ground_pillars = 0;
  std::vector<uint64_t> ground_per_layer(size_t(s.nz), 0);
  const uint8_t* sem = g.semantics.data();
  const size_t sx = size_t(s.ny) * size_t(s.nz), sy = size_t(s.nz);
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      bool any = false, ground = false;
      for (int k = 0; k < s.nz; ++k) {
        const size_t at = s.index(i, j, k);
        const uint8_t c = sem[at];
        ++r.classes[c];
        if (c == kFree) continue;
        ++occupied;
        any = true;
        if (is_ground(c)) ground = true, ++ground_per_layer[size_t(k)];
        const bool inner = i > 0 && j > 0 && k > 0 && i + 1 < s.nx && j + 1 < s.ny && k + 1 < s.nz;
        if (inner && sem[at - sx] != kFree && sem[at + sx] != kFree && sem[at - sy] != kFree &&
            sem[at + sy] != kFree && sem[at - 1] != kFree && sem[at + 1] != kFree)
          ++enclosed;
      }
      pillars += any;
      ground_pillars += ground;
    }
  const double columns = double(s.nx) * double(s.ny);
  r.occupied_pct = 100.0 * double(occupied) / double(s.count());
  r.pillars_pct = 100.0 * double(pillars) / columns;
  r.ground_pillars_pct = 100.0 * double(ground_pillars) / columns;
  r.enclosed_pct = occupied ? 100.0 * double(enclosed) / double(occupied) : 0.0;
  uint64_t best = 0;
  for (int k = 0; k < s.nz; ++k)
    if (ground_per_layer[size_t(k)] > best) best = ground_per_layer[size_t(k)], r.ground_layer = k;
  return r;
}

RealismSummary summarise(const std::vector<FrameRealism>& frames) {
  RealismSummary s;
  s.frames = frames.size();
  s.occupied_pct = stat_of(frames, &FrameRealism::occupied_pct);
  s.pillars_pct = stat_of(frames, &FrameRealism::pillars_pct);
  s.ground_pillars_pct = stat_of(frames, &FrameRealism::ground_pillars_pct);
  s.enclosed_pct = stat_of(frames, &FrameRealism::enclosed_pct);
  std::array<uint64_t, kNumClasses> classes{};
  for (const FrameRealism& f : frames) {
    if (f.ground_layer >= 0 && size_t(f.ground_layer) < s.ground_layer_frames.size())
      ++s.ground_layer_frames[size_t(f.ground_layer)];
    for (int c = 0; c < kNumClasses; ++c) classes[size_t(c)] += f.classes[size_t(c)];
  }
  uint64_t occupied = 0;
  for (int c = 0; c < kNumClasses; ++c)
    if (c != kFree) occupied += classes[size_t(c)];
  for (int c = 0; c < kNumClasses; ++c)
    if (c != kFree && occupied)
      s.class_share_pct[size_t(c)] = 100.0 * double(classes[size_t(c)]) / double(occupied);
  return s;
}

int typical_ground_layer(const RealismSummary& s) {
  int best = -1;
  size_t n = 0;
  for (size_t k = 0; k < s.ground_layer_frames.size(); ++k)
    if (s.ground_layer_frames[k] > n) n = s.ground_layer_frames[k], best = int(k);
  return best;
}

std::vector<FrameRealism> realism_of_path(const std::filesystem::path& path, int sample) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path.string(), "no such file or folder");
  if (fs::is_regular_file(path, ec) && path.filename() != kDatasetInfoFile)
    return {frame_realism(read_labels_npz(path))};
  const fs::path root = fs::is_regular_file(path, ec) ? path.parent_path() : path;
  if (!fs::is_regular_file(root / kDatasetInfoFile, ec) &&
      fs::is_regular_file(root / "labels.npz", ec))
    return {frame_realism(read_labels_npz(root / "labels.npz"))};
  const Dataset ds = read_dataset(root);
  std::vector<std::pair<const Scene*, const Frame*>> all;
  for (const Scene& s : ds.scenes)
    for (const Frame& f : s.frames) all.emplace_back(&s, &f);
  if (all.empty()) throw Error(root.string(), "the dataset holds no frames");
  const size_t n = std::min(all.size(), size_t(std::max(sample, 1)));
  std::vector<FrameRealism> out;
  for (size_t i = 0; i < n; ++i) {
    const auto& [scene, frame] = all[i * all.size() / n];
    out.push_back(frame_realism(read_labels_npz(frame_labels_path(root, *scene, *frame))));
  }
  return out;
}

std::string format_realism(const RealismSummary& data, const std::string& data_name,
                           const RealismSummary* against, const std::string& against_name) {
  std::string out;
  char buf[256];
  auto cell = [&](const RealismSummary& s, const RealismStat RealismSummary::*f) {
    const RealismStat& st = s.*f;
    if (s.frames > 1)
      std::snprintf(buf, sizeof(buf), "%6.1f (%.1f-%.1f)", st.mean, st.min, st.max);
    else
      std::snprintf(buf, sizeof(buf), "%6.1f", st.mean);
    return std::string(buf);
  };
  auto layers = [&](const RealismSummary& s) {
    std::string l;
    for (size_t k = 0; k < s.ground_layer_frames.size(); ++k)
      if (s.ground_layer_frames[k]) {
        if (!l.empty()) l += ", ";
        l += "z=" + std::to_string(k) +
             (s.frames > 1 ? " " + std::to_string(s.ground_layer_frames[k]) : "");
      }
    return l.empty() ? std::string("none") : l;
  };
  auto row = [&](const char* name, const std::string& a, const std::string& b) {
    std::snprintf(buf, sizeof(buf), "  %-44s %-24s %s\n", name, a.c_str(), b.c_str());
    out += buf;
  };
  std::snprintf(buf, sizeof(buf), "%s (%zu frames)", data_name.c_str(), data.frames);
  std::string head_a = buf, head_b;
  if (against) {
    std::snprintf(buf, sizeof(buf), "%s (%zu frames)", against_name.c_str(), against->frames);
    head_b = buf;
  }
  out += "Realism, per frame: mean (min-max over frames)\n";
  row("statistic", head_a, head_b);
  struct Line {
    const char* name;
    RealismStat RealismSummary::*field;
  };
  for (const Line& l :
       {Line{"occupied voxels, %", &RealismSummary::occupied_pct},
        Line{"BEV pillars with any occupied voxel, %", &RealismSummary::pillars_pct},
        Line{"BEV pillars with ground, %", &RealismSummary::ground_pillars_pct},
        Line{"occupied with all 6 neighbours occupied, %", &RealismSummary::enclosed_pct}})
    row(l.name, cell(data, l.field), against ? cell(*against, l.field) : "");
  row("layer holding most ground (frames)", layers(data), against ? layers(*against) : "");
  out += "  class shares of occupied voxels, %\n";
  for (int c = 0; c < kNumClasses; ++c) {
    if (c == kFree) continue;
    const double a = data.class_share_pct[size_t(c)],
                 b = against ? against->class_share_pct[size_t(c)] : 0;
    if (a == 0 && b == 0) continue;
    std::snprintf(buf, sizeof(buf), "%6.1f", a);
    std::string sa = buf, sb;
    if (against) std::snprintf(buf, sizeof(buf), "%6.1f", b), sb = buf;
    row(("    " + std::string(class_name(c))).c_str(), sa, sb);
  }
  return out;
}

}  // namespace occ
