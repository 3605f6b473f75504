// One way to name a frame (or a whole scene) on every command line:
//
//   DATASET:SCENE:FRAME   a frame of a dataset; FRAME is a 0-based index or a sample token
//   DATASET:SCENE         a whole scene (occ video; FRAME then names the anchor)
//   PATH/labels.npz       a lone frame (or the folder holding it); inside a dataset
//                         (ROOT/gts/SCENE/TOKEN/labels.npz) it finds its frame record itself
//
// The reference is split from the right, so DATASET may contain ':'; it is the part that is a
// dataset root (holds occ_infos.json). Older spellings stay as aliases: with --data DATASET,
// SCENE/FRAME and SCENE:FRAME (occ figure --sample, occ export-mesh) and --scene SCENE
// (occ video). Errors name the reference as the user wrote it.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ::views {

struct FrameRef {
  std::string text;               // as written (aliases: as given), for error messages
  std::filesystem::path labels;   // a labels.npz reference: the file; else empty
  std::filesystem::path dataset;  // the dataset root; empty for a lone labels.npz
  std::string scene;              // empty for a lone labels.npz
  std::string frame;              // index or token; empty = the whole scene
  bool is_labels_file() const { return !labels.empty(); }
  bool names_frame() const { return is_labels_file() || !frame.empty(); }
};

// Parses a reference (see above). `data` is the --data folder of the older spellings (empty:
// none). Looks at the file system only to tell files and dataset roots apart. Throws occ::Error
// naming `text` when it is none of the forms.
FrameRef parse_frame_ref(const std::string& text, const std::filesystem::path& data = {});

// Builds the reference of the older flags (--data D --scene S / --sample S/F): "D:S[:F]".
FrameRef frame_ref_from_parts(const std::filesystem::path& dataset, const std::string& scene,
                              const std::string& frame = {});

// A reference looked up in its dataset: the scene, and the frame index (-1 when it names the
// scene only).
struct ResolvedRef {
  const Scene* scene = nullptr;
  int frame = -1;
};
// Throws occ::Error naming ref.text when the scene or frame does not exist (listing the scenes
// the dataset has, or the frame count).
ResolvedRef resolve_frame_ref(const FrameRef& ref, const Dataset& dataset);

// A frame with everything a view needs: the grid, and for dataset frames the dataset, scene and
// index (for the ego's future path and the neighbouring frames).
struct LoadedFrame {
  FrameRef ref;
  OccupancyGrid grid;
  std::optional<Dataset> dataset;  // set for dataset frames
  int scene_index = -1;            // into dataset->scenes
  int frame_index = -1;            // into that scene's frames
  const Scene* scene() const;      // nullptr for a lone labels.npz
  const Frame* frame() const;
};
// Reads the frame a reference names; throws occ::Error for a scene-only reference.
LoadedFrame load_frame(const FrameRef& ref);

}  // namespace occ::views
