// `occ info` (app/cmd_info.cpp), driven through CLI11 as main() does, output captured.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "run_info.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {

using test::run_info;

TEST(CmdInfo, RealFrameSummary) {
  auto sample = test::real_sample();
  if (!std::filesystem::exists(sample)) GTEST_SKIP() << "real sample not found";
  std::string out = run_info({sample.string()});
  EXPECT_NE(out.find("200 x 200 x 16 voxels of 0.40 m"), std::string::npos) << out;
  EXPECT_NE(out.find("occupied   39092 voxels (6.11 %)"), std::string::npos) << out;
  EXPECT_NE(out.find("56601 voxels observed by the LiDAR"), std::string::npos) << out;
  EXPECT_NE(out.find("43355 voxels visible from the cameras"), std::string::npos) << out;
  EXPECT_NE(out.find("16 vegetation                  18699    2.92 %    47.83 %"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("17 free                       600908   93.89 %"), std::string::npos) << out;
  EXPECT_EQ(out.find(" bicycle "), std::string::npos)
      << "classes absent from the frame are not listed";
  // The frame's folder works as well as the file.
  EXPECT_EQ(run_info({sample.parent_path().string()}), out);
}

TEST(CmdInfo, DatasetSummary) {
  test::TempDir dir;
  Dataset ds;
  for (int s = 0; s < 2; ++s) {
    Scene scene;
    scene.name = "scene-000" + std::to_string(s);
    for (int i = 0; i < 4; ++i) {
      Frame f;
      f.token = "t" + std::to_string(s) + std::to_string(i);
      f.timestamp = 0.5 * i;
      f.ego_speed = 2.0 * (i + 1);  // 2, 4, 6, 8 m/s
      f.command = i == 3 ? DrivingCommand::TurnLeft : DrivingCommand::GoStraight;
      AgentBox a;
      a.category = AgentCategory::Pedestrian;
      a.status = i % 2 ? AgentStatus::Moving : AgentStatus::Standing;
      f.agents.push_back(a);
      scene.frames.push_back(f);
      OccupancyGrid g = OccupancyGrid::empty();
      g.at(0, 0, 0) = 4;
      write_labels_npz(frame_labels_path(dir.path(), scene, f), g);
    }
    ds.scenes.push_back(scene);
  }
  ds.splits["train"] = {"scene-0000"};
  ds.splits["val"] = {"scene-0001"};
  write_dataset_info(ds, dir.path());
  std::string out = run_info({dir.path().string(), "--sample", "3"});
  EXPECT_NE(out.find("scenes     2, 8 frames (4.0 per scene)"), std::string::npos) << out;
  EXPECT_NE(out.find("train 1 scenes / 4 frames, val 1 scenes / 4 frames"), std::string::npos)
      << out;
  EXPECT_NE(out.find("mean 5.0 m/s (18 km/h), median 5.0, p95 8.0, max 8.0 m/s"), std::string::npos)
      << out;
  EXPECT_NE(out.find("go straight 75.0 %, turn left 25.0 %, turn right 0.0 %"), std::string::npos)
      << out;
  EXPECT_NE(out.find("speed from recorded 8 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("agents: 8 boxes, 1.0 per frame, 0 without a velocity"), std::string::npos)
      << out;
  EXPECT_NE(out.find("pedestrian                   8             4             4"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("classes over 3 of 8 frames"), std::string::npos) << out;
  EXPECT_NE(out.find(" 4 car                             1    0.00 %   100.00 %"),
            std::string::npos)
      << out;
  // The info file itself names the same dataset.
  EXPECT_EQ(run_info({(dir.path() / kDatasetInfoFile).string(), "--sample", "3"}), out);
}

TEST(CmdInfo, RealismAgainstTheRealSample) {
  const auto sample = test::real_sample();
  ASSERT_TRUE(std::filesystem::exists(sample)) << "the real Occ3D sample is missing: " << sample;
  const std::string out = run_info({sample.string(), "--realism", "--against", sample.string()});
  EXPECT_NE(out.find("BEV pillars with any occupied voxel, %"), std::string::npos) << out;
  EXPECT_NE(out.find("occupied voxels, %                              6.1"), std::string::npos)
      << out;
  EXPECT_NE(out.find("z=0"), std::string::npos) << out;
  EXPECT_NE(out.find("    vegetation                                 47.8"), std::string::npos) << out;
  EXPECT_THROW(run_info({sample.string(), "--against", sample.string()}), occ::Error);
}

TEST(CmdInfo, BadPathsAreErrors) {
  test::TempDir dir;
  EXPECT_THROW(run_info({(dir.path() / "nope").string()}), Error);
  EXPECT_THROW(run_info({dir.path().string()}), Error);  // empty folder
  write_text_atomic(dir.path() / "x.npz", "not a zip");
  try {
    run_info({(dir.path() / "x.npz").string()});
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a zip archive"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_info({}), CLI::ParseError);  // PATH is required
}

}  // namespace
}  // namespace occ
