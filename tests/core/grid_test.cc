// Occupancy grid geometry and the map_server PGM + YAML format: round trip,
// image orientation, P2 files from other tools, thresholds and YAML errors.
#include "simslam/core/grid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "test_support.h"

namespace simslam {
namespace {

using test::InputErrorMessage;

using ::testing::HasSubstr;

constexpr double kGeometryTolerance = 1e-12;

class GridTest : public test::TempDirTest {};

TEST(OccupancyGridTest, WorldToCellAndCellCenter) {
  const OccupancyGrid grid(10, 5, 0.5, Eigen::Vector2d(-1.0, 2.0));
  EXPECT_EQ(grid.cells.size(), 50u);
  EXPECT_EQ(grid.at(3, 4), OccupancyGrid::kUnknown);
  int cx = -1;
  int cy = -1;
  ASSERT_TRUE(grid.WorldToCell(Eigen::Vector2d(0.1, 2.6), &cx, &cy));
  EXPECT_EQ(cx, 2);
  EXPECT_EQ(cy, 1);
  EXPECT_TRUE(grid.CellCenter(2, 1).isApprox(Eigen::Vector2d(0.25, 2.75), kGeometryTolerance));
  ASSERT_TRUE(grid.WorldToCell(Eigen::Vector2d(3.99, 4.49), &cx, &cy));
  EXPECT_EQ(cx, 9);
  EXPECT_EQ(cy, 4);
  EXPECT_FALSE(grid.WorldToCell(Eigen::Vector2d(4.0, 3.0), &cx, &cy));    // x = right edge
  EXPECT_FALSE(grid.WorldToCell(Eigen::Vector2d(-1.01, 3.0), &cx, &cy));  // left of the grid
  EXPECT_FALSE(grid.WorldToCell(Eigen::Vector2d(0.0, 1e300), &cx, &cy));
  EXPECT_FALSE(grid.WorldToCell(Eigen::Vector2d(NAN, 3.0), &cx, &cy));
}

TEST(OccupancyGridTest, YawRotatesTheGridAboutItsOrigin) {
  OccupancyGrid grid(2, 2, 1.0, Eigen::Vector2d(1.0, 0.0));
  grid.origin.z() = std::numbers::pi / 2;
  // Cell (1, 0) is one cell along the grid's x axis, which points along world +y.
  const Eigen::Vector2d center = grid.CellCenter(1, 0);
  EXPECT_NEAR(center.x(), 0.5, kGeometryTolerance);
  EXPECT_NEAR(center.y(), 1.5, kGeometryTolerance);
  int cx = -1;
  int cy = -1;
  ASSERT_TRUE(grid.WorldToCell(center, &cx, &cy));
  EXPECT_EQ(cx, 1);
  EXPECT_EQ(cy, 0);
}

OccupancyGrid SampleGrid() {
  OccupancyGrid grid(4, 3, 0.05, Eigen::Vector2d(-10.25, 3.1));
  const int8_t pattern[] = {0, 100, -1, 0, 0, 0, 100, -1, -1, 0, 0, 100};
  std::copy(std::begin(pattern), std::end(pattern), grid.cells.begin());
  return grid;
}

TEST_F(GridTest, RoundTrip) {
  const OccupancyGrid grid = SampleGrid();
  WriteMapServerGrid(Path("maps/gt_grid.yaml"), grid);
  EXPECT_EQ(ReadMapServerGrid(Path("maps/gt_grid.yaml")), grid);
  EXPECT_EQ(ReadFileBytes(Path("maps/gt_grid.yaml")),
            "image: gt_grid.pgm\n"
            "mode: trinary\n"
            "resolution: 0.05\n"
            "origin: [-10.25, 3.1, 0]\n"
            "negate: 0\n"
            "occupied_thresh: 0.65\n"
            "free_thresh: 0.196\n");
}

TEST_F(GridTest, TopRightCellIsFirstRowLastColumnOfTheImage) {
  OccupancyGrid grid(3, 2, 0.1, Eigen::Vector2d(0, 0));
  std::fill(grid.cells.begin(), grid.cells.end(), OccupancyGrid::kFree);
  grid.at(2, 1) = OccupancyGrid::kOccupied;  // max x, max y
  grid.at(0, 0) = OccupancyGrid::kUnknown;   // min x, min y
  WriteMapServerGrid(Path("g.yaml"), grid);
  const std::string pgm = ReadFileBytes(Path("g.pgm"));
  const std::string header = "P5\n3 2\n255\n";
  ASSERT_EQ(pgm.size(), header.size() + 6);
  EXPECT_EQ(pgm.substr(0, header.size()), header);
  const std::string pixels = pgm.substr(header.size());
  EXPECT_EQ(pixels, std::string("\xfe\xfe\x00\xcd\xfe\xfe", 6));  // 254 254 0 / 205 254 254
}

TEST_F(GridTest, PercentCellsAreWrittenWithTheThresholds) {
  OccupancyGrid grid(3, 1, 0.1, Eigen::Vector2d(0, 0));
  grid.cells = {10, 50, 90};
  WriteMapServerGrid(Path("g.yaml"), grid);
  const OccupancyGrid read = ReadMapServerGrid(Path("g.yaml"));
  EXPECT_EQ(read.cells,
            (std::vector<int8_t>{OccupancyGrid::kFree, OccupancyGrid::kUnknown, OccupancyGrid::kOccupied}));
}

TEST_F(GridTest, ReadsP2WithCommentsAndNegate) {
  Write("ascii.pgm",
        "P2\n"
        "# CREATOR: hand\n"
        "3 2 # width height\n"
        "255\n"
        "0 254 205\n"
        "50 240\n128\n");
  Write("map.yaml",
        "image: ascii.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  const OccupancyGrid grid = ReadMapServerGrid(Path("map.yaml"));
  ASSERT_EQ(grid.width, 3);
  ASSERT_EQ(grid.height, 2);
  EXPECT_EQ(grid.resolution, 0.1);
  EXPECT_EQ(grid.origin, Eigen::Vector3d(1, 2, 0));
  // p = (255 - v) / 255: 0 -> 1, 254 -> 0.004, 205 -> 0.196 (just above
  // free_thresh), 50 -> 0.80, 240 -> 0.06, 128 -> 0.50. The top image row is y = 1.
  using G = OccupancyGrid;
  EXPECT_EQ(grid.cells,
            (std::vector<int8_t>{G::kOccupied, G::kFree, G::kUnknown, G::kOccupied, G::kFree, G::kUnknown}));

  Write("negated.yaml", "image: ascii.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 1\n");
  // p = v / 255: 0 -> 0, 254 -> 0.996, 205 -> 0.80, 50 -> 0.196, 240 -> 0.94, 128 -> 0.50.
  EXPECT_EQ(
      ReadMapServerGrid(Path("negated.yaml")).cells,
      (std::vector<int8_t>{G::kUnknown, G::kOccupied, G::kUnknown, G::kFree, G::kOccupied, G::kOccupied}));
}

TEST_F(GridTest, BadYamlFieldsNameFileAndLine) {
  Write("m.pgm", "P5\n1 1\n255\n\xfe");
  const std::string head = "image: m.pgm\n";
  std::string path = Write("a.yaml", head + "origin: [0, 0, 0]\nresolution: -0.05\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            path + ":3: resolution: must be a finite number > 0");
  path = Write("b.yaml", head + "resolution: 0.05\norigin: [0, 0]\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            path + ":3: origin: expected a list of 3 numbers, got 2");
  path = Write("c.yaml", head + "resolution: 0.05\norigin: [0, 0, 0]\nmode: scale\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            path + ":4: mode: only 'trinary' is supported, got 'scale'");
  path = Write("d.yaml", head + "resolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }), path + ":4: negate: must be 0 or 1");
  path = Write("e.yaml", head + "resolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 1.5\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }), path + ":4: free_thresh: must be in [0, 1]");
  path = Write("f.yaml", head + "resolution: 0.05\norigin: [0, 0, 0]\nresolutoin: 1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadMapServerGrid(path); }),
              HasSubstr(path + ":4: resolutoin: unknown key"));
  path = Write("g.yaml", "resolution: 0.05\norigin: [0, 0, 0]\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadMapServerGrid(path); }), HasSubstr("missing required key 'image'"));
}

TEST_F(GridTest, BadPgmFilesAreInputErrors) {
  const std::string yaml = "resolution: 0.05\norigin: [0, 0, 0]\n";
  Write("cut.pgm", "P5\n4 4\n255\n\xfe\xfe\xfe");
  std::string path = Write("a.yaml", "image: cut.pgm\n" + yaml);
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            Path("cut.pgm") + ": truncated PGM pixel data (expected 16 bytes)");
  Write("deep.pgm", "P5\n1 1\n65535\n\xff\xff");
  path = Write("b.yaml", "image: deep.pgm\n" + yaml);
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            Path("deep.pgm") + ": PGM maxval 65535 not supported (expected 255)");
  Write("color.ppm", "P6\n1 1\n255\n\xff\xff\xff");
  path = Write("c.yaml", "image: color.ppm\n" + yaml);
  EXPECT_EQ(InputErrorMessage([&] { ReadMapServerGrid(path); }),
            Path("color.ppm") + ": not a PGM image (magic 'P6', expected P5 or P2)");
  path = Write("d.yaml", "image: missing.pgm\n" + yaml);
  EXPECT_THAT(InputErrorMessage([&] { ReadMapServerGrid(path); }), HasSubstr("missing.pgm: cannot read"));
}

}  // namespace
}  // namespace simslam
