// Real nuScenes infos open (issue 14): a small OccWorld-style val info pickle, written by the test
// with what real nuScenes-mini infos hold (boxes without a velocity, an all-zero can_bus, no
// attributes), converted by scripts/convert_nuscenes_infos.py and opened by read_dataset and
// `occ info`. Label "python": needs Debian's python3-numpy (fails, not skips, without it).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>

#include "run_info.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {
namespace fs = std::filesystem;

// The fixture (tests/data/nuscenes_mini_infos.py): two scenes of six 2 Hz keyframes. Scene A
// drives 5 m/s, scene B 3 m/s; the can_bus is all zeros as in OccWorld's infos. Box velocities
// are in the LiDAR frame (y forward); NaN marks the three boxes nuScenes has no velocity for.
struct Converted {
  fs::path root;
  std::string output;
};

// Writes the pickle, converts it under umask 027 and writes gts/ for every frame.
Converted convert_fixture(const std::string& python, const fs::path& dir, bool with_attrs) {
  const std::string tag = with_attrs ? "attrs" : "plain";
  // The pickle: tests/data/nuscenes_mini_infos.py (shared with the language tests).
  const fs::path made_log = dir / ("make_" + tag + ".out");
  const std::string make = python + " " + OCC_TEST_DATA_DIR + "/nuscenes_mini_infos.py " +
                           (dir / (tag + ".pkl")).string() + " " + tag + " >" + made_log.string() +
                           " 2>&1";
  EXPECT_EQ(std::system(make.c_str()), 0) << read_file(made_log);
  Converted c{dir / tag, ""};
  const fs::path log = dir / (tag + ".out");
  const std::string cmd =
      "umask 027; " + python + " " + OCC_SOURCE_DIR +
      "/scripts/convert_nuscenes_infos.py --split val=" + (dir / (tag + ".pkl")).string() + " -o " +
      (c.root / kDatasetInfoFile).string() + " >" + log.string() + " 2>&1";
  EXPECT_EQ(std::system(("sh -c '" + cmd + "'").c_str()), 0) << read_file(log);
  c.output = read_file(log);
  for (const char* scene : {"scene-0103", "scene-0916"})
    for (int i = 0; i < 6; ++i) {
      const std::string token = std::string(scene).substr(6) + "-0" + std::to_string(i);
      write_labels_npz(c.root / "gts" / scene / token / "labels.npz", OccupancyGrid::empty());
    }
  return c;
}

TEST(RealInfos, NuScenesMiniStyleInfosOpen) {
  const std::string python = test::python_with_numpy();
  ASSERT_FALSE(python.empty()) << "/usr/bin/python3 with numpy not available "
                                  "(scripts/install-deps.sh installs python3-numpy)";
  test::TempDir dir;
  Converted c = convert_fixture(python, dir.path(), false);
  EXPECT_NE(c.output.find("2 scenes, 12 frames"), std::string::npos) << c.output;

  // The converter honours the umask (027 -> 0640), not mkstemp's 0600.
  struct stat st {};
  ASSERT_EQ(::stat((c.root / kDatasetInfoFile).c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);

  // Opens as a whole: boxes without a velocity are "velocity unknown".
  Dataset ds = read_dataset(c.root);
  ASSERT_EQ(ds.scenes.size(), 2u);
  size_t unknown = 0, boxes = 0;
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames)
      for (const auto& a : f.agents) {
        ++boxes;
        unknown += !a.velocity_known;
        if (!a.velocity_known) {
          EXPECT_EQ(a.velocity_ego, Eigen::Vector2d::Zero());
        }
      }
  EXPECT_EQ(boxes, 6u * 9 + 6u * 2);
  EXPECT_EQ(unknown, 3u);
  const Scene* a = ds.find_scene("scene-0103");
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->frames[1].agents[3].velocity_known);
  EXPECT_TRUE(a->frames[2].agents[3].velocity_known);
  EXPECT_NEAR(a->frames[2].agents[3].velocity_ego.norm(), 0.9, 1e-3);

  // The can_bus is all zeros: the speed comes from the poses, and says so.
  for (const auto& s : ds.scenes)
    for (const auto& f : s.frames) {
      EXPECT_EQ(f.ego_speed_source, EgoSpeedSource::Poses) << f.token;
      EXPECT_NEAR(f.ego_speed, s.name == "scene-0103" ? 5.0 : 3.0, 1e-6) << f.token;
    }

  // And `occ info` reports both.
  std::string out = test::run_info({c.root.string(), "--sample", "2"});
  EXPECT_NE(out.find("scenes     2, 12 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("mean 4.0 m/s (14 km/h)"), std::string::npos) << out;
  EXPECT_NE(out.find("speed from poses 12 frames"), std::string::npos) << out;
  EXPECT_NE(out.find("agents: 66 boxes, 5.5 per frame, 3 without a velocity"), std::string::npos)
      << out;

  // No attributes: statuses derived from class and velocity, marked as derived. Not derived:
  // the traffic cones (no nuScenes attribute) and the three boxes without a velocity.
  using S = AgentStatus;
  const std::vector<S> frame0 = {S::Moving,    S::Parked,       S::Stopped, S::Moving, S::Standing,
                                 S::WithRider, S::WithoutRider, S::None,    S::Stopped};
  for (size_t k = 0; k < frame0.size(); ++k) {
    EXPECT_EQ(a->frames[0].agents[k].status, frame0[k]) << k;
    EXPECT_EQ(a->frames[0].agents[k].status_derived, frame0[k] != S::None) << k;
  }
  EXPECT_EQ(a->frames[4].agents[2].status, S::Moving);  // the stopped car drives off
  EXPECT_EQ(a->frames[1].agents[3].status, S::None);    // no velocity, no status
  EXPECT_FALSE(a->frames[1].agents[3].status_derived);
  EXPECT_NE(out.find("statuses   0 read from the info, 57 derived from class and velocity"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("9 none"), std::string::npos) << out;
}

// The same infos with nuScenes attributes (gt_attrs): statuses are read, none derived.
TEST(RealInfos, AttributesAreRead) {
  const std::string python = test::python_with_numpy();
  ASSERT_FALSE(python.empty()) << "/usr/bin/python3 with numpy not available "
                                  "(scripts/install-deps.sh installs python3-numpy)";
  test::TempDir dir;
  Converted c = convert_fixture(python, dir.path(), true);
  Dataset ds = read_dataset(c.root);
  const Scene* a = ds.find_scene("scene-0103");
  ASSERT_TRUE(a);
  using S = AgentStatus;
  const std::vector<S> want = {S::Moving,    S::Parked,       S::Stopped, S::Moving, S::NotStanding,
                               S::WithRider, S::WithoutRider, S::None,    S::Stopped};
  for (const auto& f : a->frames)
    for (size_t k = 0; k < want.size(); ++k) {
      EXPECT_EQ(f.agents[k].status, want[k]) << f.token << " box " << k;
      EXPECT_FALSE(f.agents[k].status_derived);
    }
  std::string out = test::run_info({c.root.string(), "--sample", "1"});
  EXPECT_NE(out.find("statuses   60 read from the info, 0 derived from class and velocity"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace occ
