// Internal to occ_scenes (not a public header): reading a VAD/OccWorld-style info sample (nuScenes
// LiDAR frame, per-step offsets, one-hot command) into a Frame in our ego frame. The field list
// and conventions are in docs/DATA.md, "The VAD / OccWorld dialect in the same file".
#pragma once

#include <optional>
#include <string>
#include <unordered_map>

#include "scenes/info_json_fields.h"
#include "scenes/scene.h"

namespace occ::info_json {

// How VAD-style gt_boxes encode size and yaw.
enum class BoxFormat {
  WlhSecond,  // mmdet3d < 1.0 (VAD, OccWorld): (x, y, z, w, l, h, -yaw - pi/2)
  Lwh,        // mmdet3d >= 1.0: (x, y, z, l, w, h, yaw)
};

// Per-scene state of the VAD reader: instance tokens become small stable track ids, timestamps
// count from the scene's first frame.
struct VadSceneState {
  std::unordered_map<std::string, int> track_ids;
  std::optional<double> first_timestamp_us;
};

// What the sample leaves for info_derive.h to fill in.
struct VadGaps {
  bool speed = false;     // no ego_speed and no usable can_bus
  bool statuses = false;  // no attributes (gt_attrs)
};

Frame read_vad_frame(Value f, BoxFormat box_format, VadSceneState& state, const Context& ctx,
                     VadGaps& gaps);

}  // namespace occ::info_json
