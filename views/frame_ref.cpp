#include "views/frame_ref.h"

#include <system_error>

#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::views {
namespace fs = std::filesystem;

namespace {

bool is_dataset_root(const fs::path& p) {
  std::error_code ec;
  return !p.empty() && fs::is_regular_file(p / kDatasetInfoFile, ec);
}

constexpr const char* kForms =
    "expected DATASET:SCENE:FRAME (FRAME a 0-based index or a token), DATASET:SCENE, or a "
    "labels.npz (or a folder holding one)";

// A labels.npz, or a folder holding one; inside a dataset it also names its scene and token.
std::optional<FrameRef> labels_file_ref(const std::string& text, const fs::path& data) {
  std::error_code ec;
  fs::path path(text);
  if (fs::is_directory(path, ec) && fs::is_regular_file(path / "labels.npz", ec))
    path /= "labels.npz";
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  FrameRef ref;
  ref.text = text;
  ref.labels = path;
  // ROOT/gts/SCENE/TOKEN/labels.npz (ROOT = --data when given).
  const fs::path token_dir = fs::absolute(path).parent_path();
  const fs::path root = data.empty() ? token_dir.parent_path().parent_path().parent_path() : data;
  if (is_dataset_root(root)) {
    ref.dataset = root;
    ref.scene = token_dir.parent_path().filename().string();
    ref.frame = token_dir.filename().string();
  }
  return ref;
}

}  // namespace

FrameRef parse_frame_ref(const std::string& text, const fs::path& data) {
  if (text.empty()) throw Error("frame reference", std::string("is empty; ") + kForms);
  if (auto file = labels_file_ref(text, data)) return *file;

  FrameRef ref;
  ref.text = text;
  if (!data.empty()) {
    // Alias: SCENE/FRAME, SCENE:FRAME or SCENE, relative to --data.
    ref.dataset = data;
    const size_t cut = text.find('/') != std::string::npos ? text.find('/') : text.rfind(':');
    ref.scene = text.substr(0, cut);
    if (cut != std::string::npos) ref.frame = text.substr(cut + 1);
    if (ref.scene.empty() || (cut != std::string::npos && ref.frame.empty()))
      throw Error(text,
                  "expected SCENE/FRAME or SCENE with --data (FRAME a 0-based index or a "
                  "token)");
    return ref;
  }

  // DATASET:SCENE:FRAME, then DATASET:SCENE: the dataset is what is left of the last colons.
  const size_t last = text.rfind(':');
  if (last != std::string::npos && last > 0) {
    const size_t before = text.rfind(':', last - 1);
    if (before != std::string::npos && before > 0 && is_dataset_root(text.substr(0, before))) {
      ref.dataset = text.substr(0, before);
      ref.scene = text.substr(before + 1, last - before - 1);
      ref.frame = text.substr(last + 1);
      if (ref.scene.empty() || ref.frame.empty())
        throw Error(text, std::string("the scene or frame is empty; ") + kForms);
      return ref;
    }
    if (is_dataset_root(text.substr(0, last))) {
      ref.dataset = text.substr(0, last);
      ref.scene = text.substr(last + 1);
      if (ref.scene.empty()) throw Error(text, std::string("the scene is empty; ") + kForms);
      return ref;
    }
  }
  throw Error(text, std::string("no such file, and no dataset (a folder holding ") +
                        kDatasetInfoFile + ") before a ':'; " + kForms);
}

FrameRef frame_ref_from_parts(const fs::path& dataset, const std::string& scene,
                              const std::string& frame) {
  FrameRef ref;
  ref.dataset = dataset;
  ref.scene = scene;
  ref.frame = frame;
  ref.text = dataset.string() + ":" + scene + (frame.empty() ? "" : ":" + frame);
  return ref;
}

ResolvedRef resolve_frame_ref(const FrameRef& ref, const Dataset& dataset) {
  ResolvedRef r;
  r.scene = dataset.find_scene(ref.scene);
  if (r.scene == nullptr) {
    std::string known;
    for (size_t i = 0; i < dataset.scenes.size() && i < 8; ++i)
      known += (i ? ", " : "") + dataset.scenes[i].name;
    if (dataset.scenes.size() > 8) known += ", ...";
    throw Error(ref.text, "dataset " + dataset.root + " has no scene '" + ref.scene + "' (it has " +
                              (known.empty() ? "none" : known) + ")");
  }
  if (r.scene->frames.empty()) throw Error(ref.text, "scene '" + ref.scene + "' has no frames");
  if (ref.frame.empty()) return r;
  const std::vector<Frame>& frames = r.scene->frames;
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i].token == ref.frame) r.frame = int(i);
  if (r.frame < 0 && ref.frame.find_first_not_of("0123456789") == std::string::npos) {
    if (ref.frame.size() > 9 || std::stoul(ref.frame) >= frames.size())
      throw Error(ref.text, "scene '" + ref.scene + "' has " + std::to_string(frames.size()) +
                                " frames; index " + ref.frame + " is out of range");
    r.frame = int(std::stoul(ref.frame));
  }
  if (r.frame < 0)
    throw Error(ref.text, "scene '" + ref.scene + "' has no frame '" + ref.frame +
                              "' (give a 0-based index or a sample token)");
  return r;
}

const Scene* LoadedFrame::scene() const {
  return dataset && scene_index >= 0 ? &dataset->scenes[size_t(scene_index)] : nullptr;
}

const Frame* LoadedFrame::frame() const {
  const Scene* s = scene();
  return s && frame_index >= 0 ? &s->frames[size_t(frame_index)] : nullptr;
}

LoadedFrame load_frame(const FrameRef& ref) {
  LoadedFrame out;
  out.ref = ref;
  if (!ref.names_frame())
    throw Error(ref.text, "names a whole scene; give a frame too (DATASET:SCENE:FRAME)");
  if (!ref.dataset.empty()) {
    out.dataset = read_dataset(ref.dataset);
    if (ref.is_labels_file()) {
      // A labels.npz inside a dataset: its frame record when the dataset lists it.
      if (const Scene* s = out.dataset->find_scene(ref.scene))
        for (size_t i = 0; i < s->frames.size(); ++i)
          if (s->frames[i].token == ref.frame) {
            out.scene_index = int(s - out.dataset->scenes.data());
            out.frame_index = int(i);
          }
    } else {
      const ResolvedRef r = resolve_frame_ref(ref, *out.dataset);
      out.scene_index = int(r.scene - out.dataset->scenes.data());
      out.frame_index = r.frame;
    }
  }
  out.grid = ref.is_labels_file()
                 ? read_labels_npz(ref.labels)
                 : read_labels_npz(frame_labels_path(ref.dataset, *out.scene(), *out.frame()));
  return out;
}

}  // namespace occ::views
