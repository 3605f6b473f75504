#include "scenes/classes.h"

namespace occ {
namespace {

constexpr std::array<std::string_view, kNumClasses> kNames = {
    "others",     "barrier", "bicycle",           "bus",        "car",
    "construction_vehicle", "motorcycle", "pedestrian", "traffic_cone", "trailer",
    "truck",      "driveable_surface", "other_flat", "sidewalk",   "terrain",
    "manmade",    "vegetation", "free"};

// FACTS.md section 1.
constexpr std::array<Rgb, kNumClasses> kOccWorld = {{{0, 0, 0},
                                                     {255, 120, 50},
                                                     {255, 192, 203},
                                                     {255, 255, 0},
                                                     {0, 150, 245},
                                                     {0, 255, 255},
                                                     {255, 127, 0},
                                                     {255, 0, 0},
                                                     {255, 240, 150},
                                                     {135, 60, 0},
                                                     {160, 32, 240},
                                                     {255, 0, 255},
                                                     {139, 137, 137},
                                                     {75, 0, 75},
                                                     {150, 240, 80},
                                                     {230, 230, 250},
                                                     {0, 175, 0},
                                                     {255, 255, 255}}};

// nuScenes devkit lidarseg colormap, by class name.
constexpr std::array<Rgb, kNumClasses> kNuScenes = {{{0, 0, 0},
                                                     {112, 128, 144},
                                                     {220, 20, 60},
                                                     {255, 127, 80},
                                                     {255, 158, 0},
                                                     {233, 150, 70},
                                                     {255, 61, 99},
                                                     {0, 0, 230},
                                                     {47, 79, 79},
                                                     {255, 140, 0},
                                                     {255, 99, 71},
                                                     {0, 207, 191},
                                                     {175, 0, 75},
                                                     {75, 0, 75},
                                                     {112, 180, 60},
                                                     {222, 184, 135},
                                                     {0, 175, 0},
                                                     {255, 255, 255}}};

}  // namespace

std::string_view class_name(int id) {
  if (id < 0 || id >= kNumClasses) return "invalid";
  return kNames[id];
}

std::optional<int> class_id(std::string_view name) {
  for (int i = 0; i < kNumClasses; ++i)
    if (kNames[i] == name) return i;
  if (name == "empty") return int(kFree);
  return std::nullopt;
}

Rgb class_color(int id, Palette palette) {
  if (id < 0 || id >= kNumClasses) return {255, 255, 255};
  return palette == Palette::OccWorld ? kOccWorld[id] : kNuScenes[id];
}

std::string_view palette_name(Palette palette) {
  return palette == Palette::OccWorld ? "occworld" : "nuscenes";
}

std::optional<Palette> parse_palette(std::string_view name) {
  if (name == "occworld") return Palette::OccWorld;
  if (name == "nuscenes") return Palette::NuScenes;
  return std::nullopt;
}

}  // namespace occ
