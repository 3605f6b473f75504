#include "exports/gif_palette.h"

#include <algorithm>
#include <limits>

namespace occ {

namespace {

constexpr int kBins = 1 << 15;  // 5 bits per channel

inline int bin_of(const uint8_t* p) {
  return (p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3);
}
inline int channel(int bin, int c) {
  return (bin >> (10 - 5 * c)) & 31;
}

struct Histogram {
  std::vector<uint32_t> count = std::vector<uint32_t>(kBins, 0);
  std::vector<std::array<uint64_t, 3>> sum = std::vector<std::array<uint64_t, 3>>(kBins);
};

struct Box {
  std::vector<int> bins;  // non-empty histogram bins
  uint64_t pixels = 0;
  int widest_channel = 0;
  int range = 0;  // of the widest channel, in 5-bit units
};

void measure(Box& box, const Histogram& h) {
  int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
  box.pixels = 0;
  for (int b : box.bins) {
    box.pixels += h.count[b];
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], channel(b, c));
      hi[c] = std::max(hi[c], channel(b, c));
    }
  }
  box.range = -1;
  for (int c = 0; c < 3; ++c)
    if (hi[c] - lo[c] > box.range) {
      box.range = hi[c] - lo[c];
      box.widest_channel = c;
    }
}

std::array<uint8_t, 3> mean_color(const std::vector<int>& bins, const Histogram& h) {
  uint64_t n = 0, s[3] = {0, 0, 0};
  for (int b : bins) {
    n += h.count[b];
    for (int c = 0; c < 3; ++c) s[c] += h.sum[b][c];
  }
  std::array<uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c) out[c] = uint8_t(n ? (s[c] + n / 2) / n : 0);
  return out;
}

// A tiny open-addressing set of 24-bit colours -> palette index, for frames with few colours.
class ColorTable {
 public:
  static constexpr uint32_t kEmpty = 0xFFFFFFFFu;
  // Index of rgb, inserting it when new; -1 when the table already holds `limit` colours.
  int find_or_add(uint32_t rgb, int limit) {
    size_t slot = hash(rgb);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == rgb) return values_[slot];
      slot = (slot + 1) & (kSize - 1);
    }
    if (count_ >= limit) return -1;
    keys_[slot] = rgb;
    values_[slot] = int16_t(count_);
    return count_++;
  }
  int find(uint32_t rgb) const {
    size_t slot = hash(rgb);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == rgb) return values_[slot];
      slot = (slot + 1) & (kSize - 1);
    }
    return -1;
  }

 private:
  static constexpr size_t kSize = 1024;  // > 2 x 256: short probe chains
  static size_t hash(uint32_t v) { return size_t((v * 2654435761u) >> 22) & (kSize - 1); }
  std::vector<uint32_t> keys_ = std::vector<uint32_t>(kSize, kEmpty);
  std::vector<int16_t> values_ = std::vector<int16_t>(kSize, -1);
  int count_ = 0;
};

inline uint32_t rgb24(const uint8_t* p) {
  return uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2];
}

// The frame's distinct colours in order of first appearance, or nothing when there are more.
bool exact_palette(const ImageRGBA& image, int max_colors, GifPalette& out) {
  ColorTable table;
  const size_t n = size_t(image.width) * size_t(image.height);
  const uint8_t* p = image.pixels.data();
  uint32_t last = ColorTable::kEmpty;
  for (size_t i = 0; i < n; ++i, p += 4) {
    const uint32_t c = rgb24(p);
    if (c == last) continue;  // runs of one colour are the norm
    last = c;
    const int before = int(out.colors.size());
    const int idx = table.find_or_add(c, max_colors);
    if (idx < 0) {
      out.colors.clear();
      return false;
    }
    if (idx == before) out.colors.push_back({p[0], p[1], p[2]});
  }
  return true;
}

}  // namespace

GifPalette median_cut_palette(const ImageRGBA& image, int max_colors) {
  max_colors = std::clamp(max_colors, 2, 256);
  GifPalette palette;
  if (exact_palette(image, max_colors, palette)) {
    palette.exact = true;
    while (palette.colors.size() < 2) palette.colors.push_back({0, 0, 0});  // GIF needs 2+
    return palette;
  }
  Histogram h;
  const size_t n = size_t(image.width) * size_t(image.height);
  const uint8_t* p = image.pixels.data();
  for (size_t i = 0; i < n; ++i, p += 4) {
    const int b = bin_of(p);
    ++h.count[b];
    h.sum[b][0] += p[0];
    h.sum[b][1] += p[1];
    h.sum[b][2] += p[2];
  }
  std::vector<Box> boxes(1);
  for (int b = 0; b < kBins; ++b)
    if (h.count[b]) boxes[0].bins.push_back(b);

  if (int(boxes[0].bins.size()) <= max_colors) {
    // Few 15-bit colours: every bin keeps its mean colour.
    for (int b : boxes[0].bins) palette.colors.push_back(mean_color({b}, h));
    return palette;
  }

  // Split the box with the most pixels times extent along its widest channel at the weighted
  // median, until there are max_colors boxes or none can be split.
  measure(boxes[0], h);
  while (int(boxes.size()) < max_colors) {
    int pick = -1;
    double best = 0;
    for (size_t i = 0; i < boxes.size(); ++i) {
      const double score = double(boxes[i].pixels) * boxes[i].range;
      if (boxes[i].bins.size() > 1 && boxes[i].range > 0 && score > best) {
        best = score;
        pick = int(i);
      }
    }
    if (pick < 0) break;
    Box& box = boxes[size_t(pick)];
    const int c = box.widest_channel;
    std::sort(box.bins.begin(), box.bins.end(),
              [c](int a, int b) { return channel(a, c) < channel(b, c); });
    uint64_t acc = 0;
    size_t cut = 1;
    for (size_t i = 0; i + 1 < box.bins.size(); ++i) {
      acc += h.count[box.bins[i]];
      cut = i + 1;
      if (acc * 2 >= box.pixels) break;
    }
    Box other;
    other.bins.assign(box.bins.begin() + long(cut), box.bins.end());
    box.bins.resize(cut);
    measure(box, h);
    measure(other, h);
    boxes.push_back(std::move(other));
  }
  for (const Box& box : boxes) palette.colors.push_back(mean_color(box.bins, h));
  return palette;
}

void map_to_palette(const ImageRGBA& image, const GifPalette& palette, uint8_t* indices,
                    int stride) {
  if (palette.exact) {
    ColorTable table;
    for (size_t i = 0; i < palette.colors.size(); ++i) {
      const auto& c = palette.colors[i];
      const uint8_t px[3] = {c[0], c[1], c[2]};
      table.find_or_add(rgb24(px), 256);
    }
    for (int y = 0; y < image.height; ++y) {
      const uint8_t* p = image.at(0, y);
      uint8_t* out = indices + size_t(y) * size_t(stride);
      uint32_t last = ColorTable::kEmpty;
      int last_idx = 0;
      for (int x = 0; x < image.width; ++x, p += 4) {
        const uint32_t c = rgb24(p);
        if (c != last) {
          last = c;
          last_idx = std::max(0, table.find(c));  // a colour not in the palette maps to entry 0
        }
        out[x] = uint8_t(last_idx);
      }
    }
    return;
  }
  // Nearest entry per 15-bit bin, computed on first use (-1 = not yet).
  std::vector<int16_t> lut(kBins, -1);
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* p = image.at(0, y);
    uint8_t* out = indices + size_t(y) * size_t(stride);
    for (int x = 0; x < image.width; ++x, p += 4) {
      const int b = bin_of(p);
      if (lut[b] < 0) {
        int best = 0, best_d = std::numeric_limits<int>::max();
        const int r = channel(b, 0) * 8 + 4, g = channel(b, 1) * 8 + 4, bl = channel(b, 2) * 8 + 4;
        for (size_t i = 0; i < palette.colors.size(); ++i) {
          const auto& col = palette.colors[i];
          const int dr = r - col[0], dg = g - col[1], db = bl - col[2];
          // Weighted towards green as the eye is; cheap and good enough for flat-shaded renders.
          const int d = 2 * dr * dr + 4 * dg * dg + 3 * db * db;
          if (d < best_d) {
            best_d = d;
            best = int(i);
          }
        }
        lut[b] = int16_t(best);
      }
      out[x] = uint8_t(lut[b]);
    }
  }
}

}  // namespace occ
