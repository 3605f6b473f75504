// The Occ3D-nuScenes semantic classes (ids 0..17, 17 = free) and the two palettes users expect.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace occ {

constexpr int kNumClasses = 18;          // ids 0..17
constexpr int kNumSemanticClasses = 17;  // ids 0..16, the ones mIoU averages over
constexpr uint8_t kFree = 17;

enum class OccClass : uint8_t {
  Others = 0,
  Barrier = 1,
  Bicycle = 2,
  Bus = 3,
  Car = 4,
  ConstructionVehicle = 5,
  Motorcycle = 6,
  Pedestrian = 7,
  TrafficCone = 8,
  Trailer = 9,
  Truck = 10,
  DriveableSurface = 11,
  OtherFlat = 12,
  Sidewalk = 13,
  Terrain = 14,
  Manmade = 15,
  Vegetation = 16,
  Free = 17,
};

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

// OccWorld: the colours of OccWorld/OccLLaMA figures. NuScenes: the nuScenes devkit lidarseg
// colours used by Occ3D, OpenOccupancy and FB-OCC.
enum class Palette { OccWorld, NuScenes };

// Class name as in Occ3D ("driveable_surface", "free"); "invalid" outside 0..17.
std::string_view class_name(int id);
// Inverse of class_name; nullopt for an unknown name.
std::optional<int> class_id(std::string_view name);
Rgb class_color(int id, Palette palette);
std::string_view palette_name(Palette palette);
// "occworld" or "nuscenes"; nullopt otherwise.
std::optional<Palette> parse_palette(std::string_view name);

// Classes 1..10 are objects that move or can move (the ten nuScenes detection classes);
// 0 and 11..16 are the static world.
inline bool is_object_class(int id) { return id >= 1 && id <= 10; }

}  // namespace occ
