// Occ3D labels.npz frames: the real sample, round trips, every bad-input path, grid geometry and
// trajectory offsets.
#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"
#include "test_util.h"

namespace occ {
namespace {

// The real Occ3D frame (FACTS.md section 1), token 29796060110c4163b07f06eff4af0753.
TEST(Occ3dIo, RealSampleHistogramAndMasks) {
  auto path = test::real_sample();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real sample not found at " << path;
  OccupancyGrid g = read_labels_npz(path);
  ASSERT_EQ(g.semantics.size(), 640000u);
  const std::map<int, uint64_t> expected = {{0, 169},   {1, 82},     {3, 974},    {4, 1749},
                                            {6, 83},    {11, 8433},  {13, 2610},  {14, 1007},
                                            {15, 5286}, {16, 18699}, {17, 600908}};
  ClassHistogram h = g.histogram();
  for (int c = 0; c < kNumClasses; ++c) {
    uint64_t want = expected.count(c) ? expected.at(c) : 0;
    EXPECT_EQ(h[size_t(c)], want) << "class " << c << " (" << class_name(c) << ")";
  }
  ASSERT_TRUE(g.has_lidar_mask());
  ASSERT_TRUE(g.has_camera_mask());
  size_t lidar = 0, camera = 0;
  for (size_t n = 0; n < g.semantics.size(); ++n) {
    lidar += g.mask_lidar[n];
    camera += g.mask_camera[n];
  }
  EXPECT_EQ(lidar, 56601u);
  EXPECT_EQ(camera, 43355u);
}

TEST(Occ3dIo, RealSampleRewriteIsIdentical) {
  auto path = test::real_sample();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real sample not found";
  test::TempDir dir;
  OccupancyGrid g = read_labels_npz(path);
  write_labels_npz(dir.path() / "labels.npz", g);
  OccupancyGrid back = read_labels_npz(dir.path() / "labels.npz");
  EXPECT_EQ(back.semantics, g.semantics);
  EXPECT_EQ(back.mask_lidar, g.mask_lidar);
  EXPECT_EQ(back.mask_camera, g.mask_camera);
}

OccupancyGrid pattern_grid(bool masks) {
  OccupancyGrid g = OccupancyGrid::empty();
  for (int i = 0; i < g.spec.nx; ++i)
    for (int j = 0; j < g.spec.ny; ++j) g.at(i, j, 2) = uint8_t((i + 3 * j) % 17);
  if (masks) {
    g.mask_lidar.assign(g.spec.count(), 0);
    g.mask_camera.assign(g.spec.count(), 0);
    for (size_t n = 0; n < g.spec.count(); n += 3) g.mask_lidar[n] = 1;
    for (size_t n = 0; n < g.spec.count(); n += 7) g.mask_camera[n] = 1;
  }
  return g;
}

TEST(Occ3dIo, WriteReadRoundTripWithAndWithoutMasks) {
  test::TempDir dir;
  for (bool masks : {true, false}) {
    OccupancyGrid g = pattern_grid(masks);
    auto path = dir.path() / "gts" / (masks ? "m" : "n") / "labels.npz";
    write_labels_npz(path, g);
    OccupancyGrid back = read_labels_npz(path);
    EXPECT_EQ(back.semantics, g.semantics);
    EXPECT_EQ(back.has_lidar_mask(), masks);
    EXPECT_EQ(back.has_camera_mask(), masks);
    EXPECT_EQ(back.mask_lidar, g.mask_lidar);
    EXPECT_EQ(back.mask_camera, g.mask_camera);
    auto members = read_npz(path);
    EXPECT_EQ(members.size(), masks ? 3u : 1u);
    EXPECT_EQ(members.at("semantics").descr, "|u1");
    EXPECT_EQ(members.at("semantics").shape, (std::vector<size_t>{200, 200, 16}));
  }
}

TEST(Occ3dIo, WriteRejectsInvalidGridsAndLeavesNothing) {
  test::TempDir dir;
  auto path = dir.path() / "labels.npz";
  OccupancyGrid g = pattern_grid(false);
  g.semantics[5] = 18;
  EXPECT_THROW(write_labels_npz(path, g), Error);
  g.semantics[5] = 0;
  g.mask_lidar.assign(10, 1);  // wrong size
  EXPECT_THROW(write_labels_npz(path, g), Error);
  g.mask_lidar.assign(g.spec.count(), 2);  // not 0/1
  EXPECT_THROW(write_labels_npz(path, g), Error);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path())) << "temporary files were left behind";
}

void expect_labels_error(const std::filesystem::path& path, const std::string& fragment) {
  try {
    read_labels_npz(path);
    ADD_FAILURE() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Occ3dIo, RejectsBadFrames) {
  test::TempDir dir;
  const std::vector<size_t> shape = {200, 200, 16};
  auto write = [&](const std::string& name, std::map<std::string, NpyArray> m) {
    auto p = dir.path() / name;
    write_npz(p, m);
    return p;
  };
  std::vector<uint8_t> free_voxels(640000, kFree);

  // Missing semantics member (masks only).
  expect_labels_error(write("nosem.npz", {{"mask_lidar", make_u8_array(shape, free_voxels)}}),
                      "missing member semantics.npy");
  // Wrong dtype.
  expect_labels_error(
      write("f4.npz",
            {{"semantics", NpyArray{"<f4", shape, false, std::vector<uint8_t>(640000 * 4)}}}),
      "dtype <f4");
  // Wrong shape.
  expect_labels_error(
      write("shape.npz",
            {{"semantics", make_u8_array({200, 200, 15}, std::vector<uint8_t>(600000, 17))}}),
      "shape (200, 200, 15)");
  expect_labels_error(write("flat.npz", {{"semantics", make_u8_array({640000}, free_voxels)}}),
                      "shape (640000,)");
  // Label > 17, at a voxel the message names.
  auto bad = free_voxels;
  bad[(10 * 200 + 20) * 16 + 3] = 18;
  expect_labels_error(write("label.npz", {{"semantics", make_u8_array(shape, bad)}}),
                      "value 18 at voxel (10, 20, 3)");
  // Mask not 0/1.
  expect_labels_error(write("mask.npz", {{"semantics", make_u8_array(shape, free_voxels)},
                                         {"mask_camera", make_u8_array(shape, bad)}}),
                      "masks must be 0 or 1");
}

TEST(Occ3dIo, FortranOrderIsConvertedToCOrder) {
  test::TempDir dir;
  OccupancyGrid g = pattern_grid(false);
  g.at(1, 2, 3) = 4;
  g.at(199, 0, 15) = 9;
  // The same array stored column-major, as np.asfortranarray + np.savez would.
  std::vector<uint8_t> f(g.semantics.size());
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j)
      for (int k = 0; k < 16; ++k) f[size_t((k * 200 + j) * 200 + i)] = g.at(i, j, k);
  write_npz(dir.path() / "f.npz", {{"semantics", NpyArray{"|u1", {200, 200, 16}, true, f}}});
  OccupancyGrid back = read_labels_npz(dir.path() / "f.npz");
  EXPECT_EQ(back.semantics, g.semantics);
}

TEST(Occ3dIo, NotAZipAndTruncatedFile) {
  auto sample = test::real_sample();
  test::TempDir dir;
  write_text_atomic(dir.path() / "labels.npz", "{\"not\": \"a zip\"}");
  expect_labels_error(dir.path() / "labels.npz", "not a zip archive");
  if (!std::filesystem::exists(sample)) GTEST_SKIP() << "real sample not found";
  std::string bytes = read_file(sample);
  write_text_atomic(dir.path() / "cut.npz", bytes.substr(0, bytes.size() - 100));
  expect_labels_error(dir.path() / "cut.npz", "truncated");
}

// Every truncation is an error naming the file; corrupted bytes are an error or (in fields that
// carry no data, such as timestamps) harmless, never a crash.
TEST(Occ3dIo, TruncatedOrCorruptedAnywhere) {
  auto sample = test::real_sample();
  if (!std::filesystem::exists(sample)) GTEST_SKIP() << "real sample not found";
  test::TempDir dir;
  const std::string bytes = read_file(sample);
  const auto path = dir.path() / "labels.npz";
  for (int n = 0; n < 48; ++n) {
    size_t cut = bytes.size() * size_t(n) / 48;
    write_text_atomic(path, bytes.substr(0, cut));
    EXPECT_THROW(read_labels_npz(path), Error) << "cut at " << cut;
  }
  size_t errors = 0;
  for (int n = 0; n < 48; ++n) {
    std::string bad = bytes;
    size_t at = (bytes.size() * size_t(n)) / 48 + 7;
    bad[at] = char(bad[at] ^ 0xA5);
    write_text_atomic(path, bad);
    try {
      OccupancyGrid g = read_labels_npz(path);
      EXPECT_EQ(g.semantics.size(), 640000u);
    } catch (const Error& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(errors, 40u) << "most corruptions must be detected (CRC, inflate, headers)";
}

TEST(GridSpec, VoxelMetricConversions) {
  GridSpec s = GridSpec::occ3d();
  // FACTS.md: voxel (i, j, k) has its centre at (-40 + 0.4 (i + 0.5), ...).
  Eigen::Vector3f c = s.voxel_center(0, 0, 0);
  EXPECT_NEAR(c.x(), -39.8f, 1e-5f);
  EXPECT_NEAR(c.y(), -39.8f, 1e-5f);
  EXPECT_NEAR(c.z(), -0.8f, 1e-5f);
  Eigen::Vector3f top = s.voxel_center(199, 199, 15);
  EXPECT_NEAR(top.x(), 39.8f, 1e-4f);
  EXPECT_NEAR(top.z(), 5.2f, 1e-4f);
  EXPECT_NEAR(s.max_corner().z(), 5.4f, 1e-4f);
  // The ego (0, 0, 0) sits at the corner of voxels 99/100; half-open cells put it in 100.
  auto ego = s.locate(Eigen::Vector3f(0.0f, 0.0f, 0.0f));
  ASSERT_TRUE(ego);
  EXPECT_EQ(*ego, Eigen::Vector3i(100, 100, 2));
  for (int i : {0, 57, 199})
    for (int k : {0, 7, 15}) {
      auto v = s.locate(s.voxel_center(i, 199 - i, k));
      ASSERT_TRUE(v);
      EXPECT_EQ(*v, Eigen::Vector3i(i, 199 - i, k));
    }
  EXPECT_TRUE(s.locate(Eigen::Vector3f(-40.0f, -40.0f, -1.0f)));
  EXPECT_FALSE(s.locate(Eigen::Vector3f(40.0f, 0.0f, 0.0f)));
  EXPECT_FALSE(s.locate(Eigen::Vector3f(0.0f, -40.01f, 0.0f)));
  EXPECT_FALSE(s.locate(Eigen::Vector3f(0.0f, 0.0f, 5.4f)));
  // C order over (x, y, z), as numpy ravels shape (200, 200, 16).
  EXPECT_EQ(s.index(0, 0, 1), 1u);
  EXPECT_EQ(s.index(0, 1, 0), 16u);
  EXPECT_EQ(s.index(1, 0, 0), 3200u);
  EXPECT_EQ(s.index(199, 199, 15), 639999u);
}

TEST(Trajectory, OffsetsRoundTrip) {
  std::vector<Eigen::Vector2d> offsets = {{1.0, 0.1}, {1.2, 0.2}, {1.4, 0.4},
                                          {1.5, 0.7}, {1.5, 1.0}, {1.4, 1.3}};
  Trajectory t = Trajectory::from_offsets(offsets, CoordFrame::Lidar);
  EXPECT_EQ(t.frame, CoordFrame::Lidar);
  ASSERT_EQ(t.points.size(), 6u);
  EXPECT_EQ(t.valid, std::vector<bool>(6, true));
  EXPECT_NEAR(t.points[5].x(), 8.0, 1e-12);
  EXPECT_NEAR(t.points[5].y(), 3.7, 1e-12);
  auto back = t.offsets();
  for (size_t i = 0; i < offsets.size(); ++i) EXPECT_LT((back[i] - offsets[i]).norm(), 1e-12);
  // Command from the final cumulative lateral offset (ego frame, y left).
  EXPECT_EQ(command_from_final_offset({10, 3.7}), DrivingCommand::TurnLeft);
  EXPECT_EQ(command_from_final_offset({10, -2.0}), DrivingCommand::TurnRight);
  EXPECT_EQ(command_from_final_offset({10, 1.99}), DrivingCommand::GoStraight);
}

}  // namespace
}  // namespace occ
