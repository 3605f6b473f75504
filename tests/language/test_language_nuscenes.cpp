// The language commands on converted real nuScenes info files: small VAD / OccWorld-style
// pickles through scripts/convert_nuscenes_infos.py, then occ qa-generate, occ caption --truth
// and occ actions fit on the result. Such infos carry no nuScenes attributes: the reader derives
// statuses from class and velocity (docs/DATA.md), so status questions are asked, about the
// derived statuses. Also the bad input a user can bring (unknown class or attribute, an empty
// split, a malformed QA file): a clear occ::Error naming the file, nothing written. Needs
// python3-numpy (label "python"); fails, not skips, when it is missing.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "language/actions.h"
#include "scenes/atomic_file.h"
#include "scenes/classes.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::run_occ;

const char* kMakePickle = R"PY(
import sys, pickle, collections, numpy as np
d = sys.argv[1]
rng = np.random.default_rng(7)
names = ['car', 'truck', 'bus', 'trailer', 'construction_vehicle', 'pedestrian', 'motorcycle',
         'bicycle', 'traffic_cone', 'barrier']
def scene(name, n, speed, turn):
    out = []
    boxes = np.stack([rng.uniform(-35, 35, 14), rng.uniform(-35, 35, 14), np.full(14, -1.0),
                      np.full(14, 1.9), np.full(14, 4.5), np.full(14, 1.6),
                      rng.uniform(-3, 3, 14)], axis=1)
    boxes[13, :2] = [60.0, 0.0]  # outside the grid
    agent_names = np.array([names[i % 10] for i in range(14)])
    for i in range(n):
        b = boxes.copy()
        b[:, 1] -= speed * 0.5 * i  # the world slides back as the ego drives (LiDAR y forward)
        fut = np.tile(np.array([[turn * (k + 1), speed * 0.5] for k in range(6)]), (1, 1))
        out.append(collections.OrderedDict(
            token='%s-%02d' % (name, i), scene_token='st-' + name, scene_name=name,
            timestamp=np.int64(1533151603547590 + 500000 * i),
            ego2global_translation=[411.3, 1180.9 + speed * 0.5 * i, 0.0],
            ego2global_rotation=[0.7071, 0.0, 0.0, 0.7071],
            lidar2ego_translation=[0.985793, 0.0, 1.84019],
            lidar2ego_rotation=[0.7071, 0.0, 0.0, -0.7071],
            gt_ego_fut_trajs=fut.astype(np.float64),
            gt_ego_fut_masks=np.ones(6, dtype=np.float32),
            gt_ego_fut_cmd=np.array([0, 0, 1], dtype=np.float32),
            gt_boxes=b, gt_names=agent_names,
            gt_velocity=rng.uniform(-3, 3, (14, 2)),
            gt_agent_fut_trajs=np.tile(np.array([0.0, 1.0]), (14, 6)),
            gt_agent_fut_masks=np.ones((14, 6)),
            gt_ins_tokens=np.array(['%s-i%d' % (name, k) for k in range(14)]),
            num_lidar_pts=np.full(14, 20),
            can_bus=np.concatenate([np.zeros(13), [speed, 0.0, 0.0], np.zeros(2)])))
    return out
train = {'infos': scene('scene-0101', 10, 8.0, 0.05) + scene('scene-0102', 10, 4.0, -0.1),
         'metadata': {'version': 'v1.0-trainval'}}
val = {'infos': scene('scene-0103', 6, 6.0, 0.0)}
pickle.dump(train, open(d + '/train.pkl', 'wb'), protocol=4)
pickle.dump(val, open(d + '/val.pkl', 'wb'), protocol=4)
)PY";

TEST(LanguageNuscenes, CommandsWorkOnConvertedRealInfos) {
  ASSERT_TRUE(fs::exists("/usr/bin/python3")) << "python3 is needed (label python)";
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1"), 0)
      << "python3-numpy is needed (label python)";
  test::LanguageTempDir dir;
  write_text_atomic(dir.path() / "make.py", kMakePickle);
  ASSERT_EQ(std::system(("/usr/bin/python3 " + (dir.path() / "make.py").string() + " " +
                         dir.path().string())
                            .c_str()),
            0);
  const fs::path root = dir.path() / "nus";
  const std::string conv =
      "/usr/bin/python3 " + std::string(OCC_SOURCE_DIR) +
      "/scripts/convert_nuscenes_infos.py --split train=" + (dir.path() / "train.pkl").string() +
      " --split val=" + (dir.path() / "val.pkl").string() + " -o " +
      (root / kDatasetInfoFile).string() + " > " + (dir.path() / "conv.out").string() + " 2>&1";
  ASSERT_EQ(std::system(conv.c_str()), 0) << read_file(dir.path() / "conv.out");
  // Occupancy for the converted frames (the infos hold none): a road across the grid.
  OccupancyGrid road = OccupancyGrid::empty();
  for (int i = 0; i < road.spec.nx; ++i)
    for (int j = 90; j < 110; ++j) road.at(i, j, 2) = uint8_t(OccClass::DriveableSurface);
  for (auto [scene, frames] : {std::pair{"scene-0101", 10}, {"scene-0102", 10}, {"scene-0103", 6}})
    for (int i = 0; i < frames; ++i) {
      char token[32];
      std::snprintf(token, sizeof token, "%s-%02d", scene, i);
      write_labels_npz(root / "gts" / scene / token / "labels.npz", road);
    }

  // No attributes in these infos: every status is derived from class and velocity.
  size_t derived = 0, read = 0;
  for (const Scene& s : read_dataset(root).scenes)
    for (const Frame& f : s.frames)
      for (const AgentBox& a : f.agents) {
        derived += a.status_derived;
        read += !a.status_derived && a.status != AgentStatus::None;
      }
  EXPECT_GT(derived, 100u);
  EXPECT_EQ(read, 0u);

  const std::string data = root.string();
  const auto q = run_occ("qa-generate " + data + " -o " + (dir.path() / "qa.json").string());
  ASSERT_EQ(q.status, 0) << q.out;
  EXPECT_NE(q.out.find("derived from class and velocity"), std::string::npos) << q.out;
  const json qa = json::parse(read_file(dir.path() / "qa.json"));
  ASSERT_GT(qa["questions"].size(), 10u);
  EXPECT_GT(qa["generator"]["derived_statuses"].get<size_t>(), 0u);
  std::set<std::string> types;
  for (const json& x : qa["questions"]) {
    types.insert(x["template_type"].get<std::string>());
    EXPECT_TRUE(x["split"] == "train" || x["split"] == "val");
  }
  EXPECT_TRUE(types.count("exist") && types.count("count") && types.count("status")) << q.out;

  const auto c = run_occ("caption " + data + " --truth -o " + (dir.path() / "cap.jsonl").string());
  ASSERT_EQ(c.status, 0) << c.out;
  EXPECT_NE(c.out.find("Wrote 26 captions"), std::string::npos) << c.out;
  EXPECT_NE(read_file(dir.path() / "cap.jsonl").find("road runs straight ahead"),
            std::string::npos);

  const auto a =
      run_occ("actions fit " + data + " --bins 16 -o " + (dir.path() / "a.json").string());
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_NE(a.out.find("16 per axis"), std::string::npos) << a.out;
}

// "traffic_cone" -> "traffic cone", as questions and answers spell classes and statuses.
std::string words(std::string_view name) {
  std::string s(name);
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

// ---- The real-infos fixture of tests/scenes/test_real_infos.cpp -----------------------------

// tests/data/nuscenes_mini_infos.py (no attributes) converted, with a road in every frame's
// occupancy; returns the dataset root.
fs::path convert_mini_infos(const fs::path& dir) {
  const std::string py = "/usr/bin/python3";
  const fs::path pkl = dir / "mini.pkl", root = dir / "mini";
  const std::string make = py + " " + OCC_TEST_DATA_DIR + "/nuscenes_mini_infos.py " +
                           pkl.string() + " plain > " + (dir / "make.out").string() + " 2>&1";
  EXPECT_EQ(std::system(make.c_str()), 0) << read_file(dir / "make.out");
  const std::string conv =
      py + " " + OCC_SOURCE_DIR + "/scripts/convert_nuscenes_infos.py --split val=" + pkl.string() +
      " -o " + (root / kDatasetInfoFile).string() + " > " + (dir / "conv.out").string() + " 2>&1";
  EXPECT_EQ(std::system(conv.c_str()), 0) << read_file(dir / "conv.out");
  OccupancyGrid road = OccupancyGrid::empty();
  for (int i = 0; i < road.spec.nx; ++i)
    for (int j = 90; j < 110; ++j) road.at(i, j, 2) = uint8_t(OccClass::DriveableSurface);
  for (const char* scene : {"scene-0103", "scene-0916"})
    for (int i = 0; i < 6; ++i) {
      const std::string token = std::string(scene).substr(6) + "-0" + std::to_string(i);
      write_labels_npz(root / "gts" / scene / token / "labels.npz", road);
    }
  return root;
}

class LanguageRealInfos : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::LanguageTempDir;
    if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0)
      root_ = new fs::path(convert_mini_infos(dir_->path()));
  }
  // Every test fails (never skips) when the fixture could not be made.
  void SetUp() override {
    ASSERT_TRUE(root_) << "/usr/bin/python3 with numpy is needed to write the fixture (label "
                          "python; scripts/install-deps.sh installs python3-numpy)";
    ASSERT_TRUE(fs::exists(*root_ / kDatasetInfoFile)) << "the fixture was not converted";
  }
  static void TearDownTestSuite() {
    delete root_;
    delete dir_;
  }
  static fs::path path(const std::string& name) { return dir_->path() / name; }
  static std::string data() { return root_->string(); }
  // A copy of the converted dataset with its occ_infos.json edited by `edit`.
  static fs::path edited(const std::string& name, const std::function<void(json&)>& edit) {
    const fs::path copy = path(name);
    fs::copy(*root_, copy, fs::copy_options::recursive);
    json info = json::parse(read_file(copy / kDatasetInfoFile));
    edit(info);
    write_text_atomic(copy / kDatasetInfoFile, info.dump());
    return copy;
  }
  static test::LanguageTempDir* dir_;
  static fs::path* root_;
};
test::LanguageTempDir* LanguageRealInfos::dir_ = nullptr;
fs::path* LanguageRealInfos::root_ = nullptr;

// The status question about a unique object of a class must answer that object's derived status.
TEST_F(LanguageRealInfos, QaGenerateAsksAboutDerivedStatuses) {
  const Dataset d = read_dataset(data());
  std::map<std::string, const Frame*> frames;
  for (const Scene& s : d.scenes)
    for (const Frame& f : s.frames) frames[f.token] = &f;

  const auto q = run_occ("qa-generate " + data() + " --seed 3 -o " + path("qa.json").string());
  ASSERT_EQ(q.status, 0) << q.out;
  EXPECT_NE(q.out.find("derived from class and velocity"), std::string::npos) << q.out;
  const json qa = json::parse(read_file(path("qa.json")));
  std::map<std::string, size_t> per_type;
  size_t checked = 0;
  const std::set<std::string> status_words = {
      "moving", "stopped", "parked", "standing", "not standing", "with rider", "without rider"};
  for (const json& x : qa["questions"]) {
    const std::string type = x["template_type"];
    ++per_type[type];
    EXPECT_EQ(x["split"], "val");
    if (type != "status") continue;
    EXPECT_TRUE(status_words.count(x["answer"].get<std::string>())) << x;
    const json& p = x["program"];
    if (p["hop"] != 0 || p["target"]["class"].is_null() || !p["target"]["status"].is_null())
      continue;
    // Hop 0, "the <class>": the frame holds exactly one box of that class with a status.
    const Frame& f = *frames.at(x["sample_token"].get<std::string>());
    const AgentBox* only = nullptr;
    int n = 0;
    for (const AgentBox& a : f.agents)
      if (words(category_name(a.category)) == p["target"]["class"].get<std::string>()) {
        only = &a;
        ++n;
      }
    ASSERT_EQ(n, 1) << x;
    EXPECT_TRUE(only->status_derived) << x;
    EXPECT_EQ(x["answer"], words(status_name(only->status))) << x;
    ++checked;
  }
  EXPECT_GT(per_type["status"], 5u) << q.out;
  EXPECT_GT(per_type["exist"], 5u) << q.out;
  EXPECT_GT(per_type["count"], 5u) << q.out;
  EXPECT_GT(checked, 0u) << q.out;
  EXPECT_GT(qa["generator"]["derived_statuses"].get<size_t>(), 50u);
  // The file goes through occ eval --qa.
  json perfect = json::array();
  for (const json& x : qa["questions"])
    perfect.push_back({{"sample_token", x["sample_token"]},
                       {"question", x["question"]},
                       {"answer", x["answer"]}});
  write_text_atomic(path("perfect.json"), json{{"predictions", perfect}}.dump());
  const auto e = run_occ("eval --qa " + path("qa.json").string() + " --qa-answers " +
                         path("perfect.json").string() + " -o " + path("eval").string());
  ASSERT_EQ(e.status, 0) << e.out;
  EXPECT_NE(e.out.find("100.0"), std::string::npos) << e.out;
}

TEST_F(LanguageRealInfos, CaptionsNameDerivedStatusesAndActionsFit) {
  const auto c =
      run_occ("caption " + data() + " --truth --seed 1 -o " + path("cap.jsonl").string());
  ASSERT_EQ(c.status, 0) << c.out;
  EXPECT_NE(c.out.find("Wrote 12 captions"), std::string::npos) << c.out;
  const std::string text = read_file(path("cap.jsonl"));
  // Scene A's bus stands still (stopped by the rule), its motorcycle is without rider.
  EXPECT_NE(text.find("stopped bus"), std::string::npos) << text;
  EXPECT_NE(text.find("without a rider"), std::string::npos) << text;
  EXPECT_NE(text.find("road runs straight ahead"), std::string::npos) << text;
  EXPECT_NE(text.find("5.0 m/s"), std::string::npos) << text;  // speed from the poses
  // Scene A has nine boxes in view, one more than --max-groups' default 8 groups.
  EXPECT_NE(text.find("1 more object is farther away."), std::string::npos) << text;

  const auto a = run_occ("actions fit " + data() + " --split val --check-split '' --bins 8 -o " +
                         path("a.json").string());
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_NE(a.out.find("8 per axis"), std::string::npos) << a.out;
  const language::ActionBins bins = language::read_action_bins(path("a.json"));
  EXPECT_EQ(bins.split, "val");
  EXPECT_EQ(bins.samples, 12u * 6u);  // 12 frames x 6 valid steps
}

// Bad input: a clear error naming the file, and nothing written.
TEST_F(LanguageRealInfos, BadInputNamesTheFile) {
  struct Case {
    std::string name;
    std::function<void(json&)> edit;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"class", [](json& j) { j["scenes"][0]["frames"][2]["gt_names"][1] = "spaceship"; },
       "unknown category 'spaceship'"},
      {"attribute",
       [](json& j) {
         json& f = j["scenes"][1]["frames"][0];
         f["gt_attrs"] = json::array();
         for (size_t i = 0; i < f["gt_names"].size(); ++i)
           f["gt_attrs"].push_back("vehicle.moving");
         f["gt_attrs"][1] = "vehicle.flying";
       },
       "unknown attribute 'vehicle.flying'"},
  };
  for (const Case& k : cases) {
    const fs::path root = edited("bad-" + k.name, k.edit);
    const std::string info = (root / kDatasetInfoFile).string();
    for (const std::string& cmd :
         {"qa-generate " + root.string() + " -o " + path("x.json").string(),
          "caption " + root.string() + " --truth -o " + path("x.jsonl").string(),
          "actions fit " + root.string() + " --split val -o " + path("xa.json").string()}) {
      const auto r = run_occ(cmd);
      EXPECT_EQ(r.status, 1) << cmd << "\n" << r.out;
      EXPECT_NE(r.out.find(info), std::string::npos) << cmd << "\n" << r.out;
      EXPECT_NE(r.out.find(k.message), std::string::npos) << cmd << "\n" << r.out;
    }
  }
  // An empty split.
  const fs::path empty =
      edited("empty-split", [](json& j) { j["splits"]["test"] = json::array(); });
  const std::string info = (empty / kDatasetInfoFile).string();
  for (const std::string& cmd :
       {"qa-generate " + empty.string() + " --split test -o " + path("x.json").string(),
        "caption " + empty.string() + " --truth --split test -o " + path("x.jsonl").string(),
        "actions fit " + empty.string() + " --split test -o " + path("xa.json").string()}) {
    const auto r = run_occ(cmd);
    EXPECT_EQ(r.status, 1) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find(info), std::string::npos) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find("split 'test'"), std::string::npos) << cmd << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(path("x.json")));
  EXPECT_FALSE(fs::exists(path("x.jsonl")));
  EXPECT_FALSE(fs::exists(path("xa.json")));

  // Malformed QA files: cut short, and a question without an answer.
  ASSERT_EQ(run_occ("qa-generate " + data() + " -q -o " + path("good.json").string()).status, 0);
  const std::string good = read_file(path("good.json"));
  write_text_atomic(path("cut.json"), good.substr(0, good.size() / 2));
  json no_answer = json::parse(good);
  no_answer["questions"][3].erase("answer");
  write_text_atomic(path("no_answer.json"), no_answer.dump());
  write_text_atomic(path("answers.json"), "[]");
  const auto cut = run_occ("eval --qa " + path("cut.json").string() + " --qa-answers " +
                           path("answers.json").string() + " -o " + path("ev").string());
  EXPECT_EQ(cut.status, 1) << cut.out;
  EXPECT_NE(cut.out.find(path("cut.json").string() + ": not valid JSON"), std::string::npos)
      << cut.out;
  const auto na = run_occ("eval --qa " + path("no_answer.json").string() + " --qa-answers " +
                          path("answers.json").string() + " -o " + path("ev").string());
  EXPECT_EQ(na.status, 1) << na.out;
  EXPECT_NE(na.out.find("no_answer.json question 3"), std::string::npos) << na.out;
  const auto tt = run_occ("train text-tokenizer -q " + path("cut.json").string() + " -o " +
                          path("t.model").string());
  EXPECT_EQ(tt.status, 1) << tt.out;
  EXPECT_NE(tt.out.find(path("cut.json").string()), std::string::npos) << tt.out;
  EXPECT_FALSE(fs::exists(path("t.model")));
}

}  // namespace
}  // namespace occ
