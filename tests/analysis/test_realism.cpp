// Realism statistics: hand-made grids with known answers, and the real Occ3D sample frame whose
// figures issue 14 quotes (6.1 % occupied, 39 % of pillars, 7.3 % enclosed, ground in layer 0,
// terrain 2.6 % of occupied). The real frame must be present: the test fails, not skips.
#include <filesystem>

#include <gtest/gtest.h>

#include "analysis/realism.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

using namespace occ;

TEST(Realism, HandMadeGrid) {
  OccupancyGrid g = OccupancyGrid::empty();
  // A 3 x 3 x 3 block of manmade: one voxel (the centre) has all six neighbours occupied.
  for (int i = 10; i < 13; ++i)
    for (int j = 10; j < 13; ++j)
      for (int k = 4; k < 7; ++k) g.at(i, j, k) = uint8_t(OccClass::Manmade);
  // Road in layer 2 over a 10 x 10 patch, and 4 voxels of sidewalk in layer 0.
  for (int i = 50; i < 60; ++i)
    for (int j = 50; j < 60; ++j) g.at(i, j, 2) = uint8_t(OccClass::DriveableSurface);
  for (int j = 0; j < 4; ++j) g.at(100, j, 0) = uint8_t(OccClass::Sidewalk);
  const FrameRealism r = frame_realism(g);
  const double occupied = 27 + 100 + 4;
  EXPECT_NEAR(r.occupied_pct, 100.0 * occupied / 640000.0, 1e-9);
  EXPECT_NEAR(r.pillars_pct, 100.0 * (9 + 100 + 4) / 40000.0, 1e-9);
  EXPECT_NEAR(r.ground_pillars_pct, 100.0 * 104 / 40000.0, 1e-9);
  EXPECT_NEAR(r.enclosed_pct, 100.0 / occupied, 1e-9);
  EXPECT_EQ(r.ground_layer, 2);
  EXPECT_EQ(r.classes[uint8_t(OccClass::Manmade)], 27u);

  // Summaries pool class shares and spread the per-frame figures.
  const FrameRealism empty = frame_realism(OccupancyGrid::empty());
  EXPECT_EQ(empty.ground_layer, -1);
  const RealismSummary s = summarise({r, empty});
  EXPECT_EQ(s.frames, 2u);
  EXPECT_NEAR(s.occupied_pct.mean, r.occupied_pct / 2, 1e-9);
  EXPECT_EQ(s.occupied_pct.min, 0.0);
  EXPECT_NEAR(s.class_share_pct[uint8_t(OccClass::DriveableSurface)], 100.0 * 100 / occupied, 1e-9);
  EXPECT_EQ(s.ground_layer_frames[2], 1u);
  EXPECT_EQ(typical_ground_layer(s), 2);
  const std::string table = format_realism(s, "made", &s, "again");
  EXPECT_NE(table.find("BEV pillars with any occupied voxel"), std::string::npos) << table;
  EXPECT_NE(table.find("z=2"), std::string::npos) << table;
}

TEST(Realism, RealOcc3DSampleFrame) {
  const std::filesystem::path sample =
      std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz";
  ASSERT_TRUE(std::filesystem::exists(sample)) << "the real Occ3D sample is missing: " << sample;
  const std::vector<FrameRealism> frames = realism_of_path(sample, 1);
  ASSERT_EQ(frames.size(), 1u);
  const FrameRealism& r = frames[0];
  EXPECT_NEAR(r.occupied_pct, 6.1, 0.05);
  EXPECT_NEAR(r.pillars_pct, 39.0, 0.5);
  EXPECT_NEAR(r.enclosed_pct, 7.3, 0.05);
  EXPECT_EQ(r.ground_layer, 0);
  EXPECT_NEAR(summarise(frames).class_share_pct[uint8_t(OccClass::Terrain)], 2.6, 0.05);
  // Its folder reads the same.
  EXPECT_EQ(realism_of_path(sample.parent_path(), 1)[0].occupied_pct, r.occupied_pct);
}

TEST(Realism, BadPathsAreErrors) {
  EXPECT_THROW(realism_of_path("/nonexistent/labels.npz", 4), occ::Error);
  EXPECT_THROW(realism_of_path(std::filesystem::temp_directory_path(), 4), occ::Error);
}
