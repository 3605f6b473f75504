// views/frame_ref.h: every spelling of a frame reference resolves to the same frame, and every
// bad reference is an occ::Error that names it.
#include <gtest/gtest.h>

#include <filesystem>

#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "synthetic_world.h"
#include "views/frame_ref.h"

namespace occ::views {
namespace {

namespace fs = std::filesystem;
using occ::testing::TempDir;

// A dataset of two 14-frame scenes (scene-1000, scene-1001) in a folder whose name has a ':'.
class FrameRefTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = dir_.path() / "runs:v1" / "ds";
    dataset_ = occ::testing::write_synthetic_dataset(root_, 2);
  }
  std::string root() const { return root_.string(); }
  std::string message_of(const std::string& text, const fs::path& data = {}) {
    try {
      load_frame(parse_frame_ref(text, data));
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  TempDir dir_;
  fs::path root_;
  Dataset dataset_;
};

TEST_F(FrameRefTest, DatasetSceneIndexAndToken) {
  const FrameRef by_index = parse_frame_ref(root() + ":scene-1001:3");
  EXPECT_EQ(by_index.dataset, root_);  // the ':' in the folder name stays in the dataset part
  EXPECT_EQ(by_index.scene, "scene-1001");
  EXPECT_EQ(by_index.frame, "3");
  EXPECT_FALSE(by_index.is_labels_file());
  const LoadedFrame a = load_frame(by_index);
  const LoadedFrame b = load_frame(parse_frame_ref(root() + ":scene-1001:scene-1001_f3"));
  ASSERT_NE(a.frame(), nullptr);
  EXPECT_EQ(a.frame()->token, "scene-1001_f3");
  EXPECT_EQ(a.scene()->name, "scene-1001");
  EXPECT_EQ(a.frame_index, 3);
  EXPECT_EQ(b.frame_index, 3);
  EXPECT_EQ(a.grid.semantics, b.grid.semantics);
}

TEST_F(FrameRefTest, DatasetSceneNamesAWholeScene) {
  const FrameRef ref = parse_frame_ref(root() + ":scene-1000");
  EXPECT_EQ(ref.dataset, root_);
  EXPECT_EQ(ref.scene, "scene-1000");
  EXPECT_TRUE(ref.frame.empty());
  EXPECT_FALSE(ref.names_frame());
  const ResolvedRef r = resolve_frame_ref(ref, dataset_);
  EXPECT_EQ(r.scene->name, "scene-1000");
  EXPECT_EQ(r.frame, -1);
  EXPECT_NE(message_of(root() + ":scene-1000").find("names a whole scene"), std::string::npos);
}

TEST_F(FrameRefTest, LabelsFileAndItsFolderFindTheirFrameRecord) {
  const fs::path folder = root_ / "gts" / "scene-1001" / "scene-1001_f5";
  for (const fs::path& p : {folder / "labels.npz", folder}) {
    const FrameRef ref = parse_frame_ref(p.string());
    EXPECT_TRUE(ref.is_labels_file());
    EXPECT_EQ(ref.labels, folder / "labels.npz");
    EXPECT_EQ(ref.scene, "scene-1001");
    EXPECT_EQ(ref.frame, "scene-1001_f5");
    const LoadedFrame f = load_frame(ref);
    ASSERT_NE(f.frame(), nullptr) << p;
    EXPECT_EQ(f.frame_index, 5);
  }
}

TEST_F(FrameRefTest, LoneLabelsFileHasNoFrameRecord) {
  const fs::path lone = dir_.path() / "lone" / "labels.npz";
  fs::create_directories(lone.parent_path());
  fs::copy_file(root_ / "gts" / "scene-1000" / "scene-1000_f0" / "labels.npz", lone);
  const LoadedFrame f = load_frame(parse_frame_ref(lone.string()));
  EXPECT_TRUE(f.ref.dataset.empty());
  EXPECT_EQ(f.frame(), nullptr);
  EXPECT_EQ(f.scene(), nullptr);
  EXPECT_EQ(f.grid.spec.nx, 200);
}

TEST_F(FrameRefTest, OlderSpellingsWithData) {
  // occ figure --sample SCENE/FRAME, occ export-mesh SCENE/FRAME --data, SCENE:FRAME, SCENE.
  for (const std::string text : {"scene-1001/4", "scene-1001:4", "scene-1001/scene-1001_f4"}) {
    const FrameRef ref = parse_frame_ref(text, root_);
    EXPECT_EQ(ref.dataset, root_) << text;
    EXPECT_EQ(ref.scene, "scene-1001") << text;
    EXPECT_EQ(ref.text, text);
    EXPECT_EQ(load_frame(ref).frame_index, 4) << text;
  }
  const FrameRef scene_only = parse_frame_ref("scene-1000", root_);
  EXPECT_EQ(scene_only.scene, "scene-1000");
  EXPECT_TRUE(scene_only.frame.empty());
  // occ video --data D --scene S [--anchor N].
  const FrameRef parts = frame_ref_from_parts(root_, "scene-1000", "2");
  EXPECT_EQ(parts.text, root() + ":scene-1000:2");
  EXPECT_EQ(load_frame(parts).frame_index, 2);
}

TEST_F(FrameRefTest, ErrorsNameTheReference) {
  std::string m = message_of(root() + ":scene-9999:1");
  EXPECT_EQ(m.rfind(root() + ":scene-9999:1: ", 0), 0u) << m;
  EXPECT_NE(m.find("no scene 'scene-9999'"), std::string::npos) << m;
  EXPECT_NE(m.find("scene-1000, scene-1001"), std::string::npos) << "lists the scenes: " << m;

  m = message_of(root() + ":scene-1000:14");
  EXPECT_EQ(m.rfind(root() + ":scene-1000:14: ", 0), 0u) << m;
  EXPECT_NE(m.find("has 14 frames; index 14 is out of range"), std::string::npos) << m;

  m = message_of(root() + ":scene-1000:nope");
  EXPECT_NE(m.find("no frame 'nope'"), std::string::npos) << m;
  m = message_of(root() + ":scene-1000:99999999999999999999");
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;

  m = message_of("/no/such/dir:scene-1000:1");
  EXPECT_EQ(m.rfind("/no/such/dir:scene-1000:1: ", 0), 0u) << m;
  EXPECT_NE(m.find("DATASET:SCENE:FRAME"), std::string::npos) << "says the forms: " << m;

  m = message_of((dir_.path() / "missing.npz").string());
  EXPECT_NE(m.find("missing.npz: no such file"), std::string::npos) << m;
  m = message_of(root() + "::3");
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
  m = message_of("");
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
  m = message_of("scene-1000/", root_);
  EXPECT_NE(m.find("scene-1000/: expected SCENE/FRAME"), std::string::npos) << m;
  m = message_of("scene-7/1", root_);
  EXPECT_EQ(m.rfind("scene-7/1: ", 0), 0u) << m;
  EXPECT_NE(m.find("no scene 'scene-7'"), std::string::npos) << m;
}

}  // namespace
}  // namespace occ::views
