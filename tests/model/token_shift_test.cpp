// shift_tokens: the token-shift baseline's motion on the token grid, against hand-worked cases.
#include <gtest/gtest.h>

#include <cmath>

#include "model/token_shift.h"
#include "scenes/error.h"

namespace {
using occ::GridSpec;
using occ::model::shift_tokens;
using occ::model::TokenGrid;

// 4 x 4 tokens over a 16 x 16 x 2 grid of 1 m voxels from (-8, -8): one token = 4 m.
GridSpec spec() {
  GridSpec s;
  s.nx = s.ny = 16;
  s.nz = 2;
  s.voxel_size = 1.f;
  s.origin = {-8.f, -8.f, -1.f};
  return s;
}
TokenGrid numbered() {
  TokenGrid g;
  g.height = g.width = 4;
  for (int k = 0; k < 16; ++k) g.codes.push_back(k);  // code = 4 i + j
  return g;
}
Eigen::Isometry3d pose(double x, double y, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translate(Eigen::Vector3d(x, y, 0));
  p.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return p;
}

TEST(TokenShift, IdentityKeepsTheGrid) {
  EXPECT_EQ(shift_tokens(numbered(), pose(0, 0, 0), spec()).codes, numbered().codes);
  // Less than half a token of motion keeps every cell's source (centres move 1.9 m of 4).
  EXPECT_EQ(shift_tokens(numbered(), pose(1.9, -1.9, 0), spec()).codes, numbered().codes);
}

TEST(TokenShift, ForwardMotionMovesTheSceneBackAndRepeatsTheFarEdge) {
  // The ego drove one token (4 m) along +x: future cell (i, j) sees current cell (i + 1, j); the
  // last row has no source ahead and repeats the edge row.
  const TokenGrid out = shift_tokens(numbered(), pose(4.0, 0, 0), spec());
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(out.at(i, j), 4 * std::min(i + 1, 3) + j) << i << "," << j;
  // Two tokens left (+y): (i, j) <- (i, j + 2).
  const TokenGrid left = shift_tokens(numbered(), pose(0, 8.0, 0), spec());
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(left.at(i, j), 4 * i + std::min(j + 2, 3)) << i << "," << j;
}

TEST(TokenShift, YawRotatesAboutTheEgo) {
  // Turned 90 degrees left: the future +x axis is the current +y axis, so the future cell ahead
  // (i = 3, j = 1 or 2: centre (6, +-2)) sees the current cell at (-+2, 6): row 1 or 2, column 3.
  const TokenGrid out = shift_tokens(numbered(), pose(0, 0, M_PI / 2), spec());
  EXPECT_EQ(out.at(3, 1), 4 * 2 + 3);  // centre (6, -2) -> (2, 6)
  EXPECT_EQ(out.at(3, 2), 4 * 1 + 3);  // centre (6, 2) -> (-2, 6)
  EXPECT_EQ(out.at(0, 1), 4 * 2 + 0);  // centre (-6, -2) -> (2, -6)
}

TEST(TokenShift, RejectsGridsThatDoNotTile) {
  TokenGrid g = numbered();
  g.codes.pop_back();
  EXPECT_THROW(shift_tokens(g, pose(0, 0, 0), spec()), occ::Error);
  TokenGrid three;
  three.height = three.width = 3;
  three.codes.assign(9, 0);
  EXPECT_THROW(shift_tokens(three, pose(0, 0, 0), spec()), occ::Error);
}

}  // namespace
