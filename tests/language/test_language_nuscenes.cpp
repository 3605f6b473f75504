// The language commands on a converted real nuScenes info file: a small VAD-style pickle (as
// VAD / OccWorld write them) through scripts/convert_nuscenes_infos.py, then occ qa-generate,
// occ caption --truth and occ actions fit on the result. Real converted infos carry no agent
// statuses, so status-based questions must be skipped, not invented. Needs python3-numpy
// (label "python"); fails, not skips, when it is missing.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.h"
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

  // Converted infos carry no statuses unless the reader derives them (docs/DATA.md): the
  // status rules below are checked for whichever case the reader gives.
  size_t known_statuses = 0;
  for (const Scene& s : read_dataset(root).scenes)
    for (const Frame& f : s.frames)
      for (const AgentBox& a : f.agents) known_statuses += a.status != AgentStatus::None;

  const std::string data = root.string();
  const auto q = run_occ("qa-generate " + data + " -o " + (dir.path() / "qa.json").string());
  ASSERT_EQ(q.status, 0) << q.out;
  if (known_statuses == 0) {
    EXPECT_NE(q.out.find("have no status"), std::string::npos) << q.out;
  }
  const json qa = json::parse(read_file(dir.path() / "qa.json"));
  ASSERT_GT(qa["questions"].size(), 10u);
  std::set<std::string> types;
  for (const json& x : qa["questions"]) {
    types.insert(x["template_type"].get<std::string>());
    EXPECT_TRUE(x["split"] == "train" || x["split"] == "val");
    if (known_statuses) continue;
    EXPECT_NE(x["template_type"], "status") << x;
    // No status is known, so a status filter can only stand where nothing it concerns is in
    // view: it matches nothing.
    if (!x["program"]["target"]["status"].is_null()) {
      EXPECT_TRUE(x["answer"] == "no" || x["answer"] == "0") << x;
    }
  }
  EXPECT_TRUE(types.count("exist") && types.count("count")) << q.out;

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

}  // namespace
}  // namespace occ
