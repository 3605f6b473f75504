// Scene captions from the ground truth (`occ caption --truth`, docs/LANGUAGE.md), as the paper's
// caption set pairs occupancy frames with "the positions, classes, states and future trajectories
// of objects": per frame, the ego's speed and command, the road layout around the ego (from the
// frame's occupancy, where the dataset has it) and the objects in view (scene_graph.h) grouped by
// class, status and sector, nearest first, with distance and future motion. Several phrasings,
// deterministic for a seed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "language/scene_graph.h"
#include "scenes/grid.h"

namespace occ::language {

// Drivable surface and sidewalk around the ego, from the occupancy's BEV columns: four regions
// 5-25 m ahead, behind, left and right (10 m wide).
struct RoadLayout {
  // Share of the region's columns holding drivable surface / sidewalk, indexed ahead, behind,
  // left, right.
  std::array<double, 4> road{}, sidewalk{};
};
RoadLayout road_layout(const OccupancyGrid& grid);

struct CaptionOptions {
  uint64_t seed = 0;
  int max_groups = 8;  // object groups described, nearest first
};

struct Caption {
  std::string sample_token, scene, split;
  std::string text;
  int template_index = 0;
};

// One frame's caption; `layout` is omitted from the text when absent.
Caption caption_frame(const Scene& scene, const Frame& frame,
                      const std::optional<RoadLayout>& layout, const CaptionOptions& options);

// Captions of every frame of the splits (empty: all), reading each frame's labels.npz under
// `root` for the road layout when `with_layout`. Throws occ::Error naming `where` for an unknown
// or empty split.
std::vector<Caption> caption_dataset(const Dataset& dataset, const std::filesystem::path& root,
                                     const std::vector<std::string>& splits, bool with_layout,
                                     const CaptionOptions& options, const std::string& where);

// One JSON object a line: {"sample_token", "scene", "split", "caption", "template"}; atomic.
void write_captions_jsonl(const std::filesystem::path& path, const std::vector<Caption>& captions);
// Reads the "caption" texts back (for the text tokenizer); errors name the file and line.
std::vector<std::string> read_caption_texts(const std::filesystem::path& path);

}  // namespace occ::language
