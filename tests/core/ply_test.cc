// PLY round trips in both encodings, hand-written files from other tools
// (extra properties, quads, big-endian), and clean errors on bad files.
#include "simslam/core/ply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "test_support.h"

namespace simslam {
namespace {

using test::InputErrorMessage;

using ::testing::HasSubstr;

class PlyTest : public test::TempDirTest {};

PlyData SampleMesh() {
  PlyData data;
  data.positions = {
      {0, 0, 0}, {1.5f, -2.25f, 1e-7f}, {3.14159274f, 1e30f, -0.1f}, {-7, 8, 9}, {0.3f, 0.6f, 0.9f}};
  data.colors = {{0, 0, 0}, {255, 255, 255}, {1, 2, 3}, {128, 64, 32}, {254, 0, 127}};
  data.normals = {
      {0, 0, 1}, {1, 0, 0}, {0, -1, 0}, {0.6f, 0.8f, 0}, {0.577350259f, 0.577350259f, 0.577350259f}};
  data.faces = {{0, 1, 2}, {2, 3, 4}, {4, 3, 0}};
  data.comments = {"simslam test", "seed 42"};
  return data;
}

// Both encodings are lossless for float32 (ASCII uses shortest round-trip
// text), so equality is exact, not within a tolerance.
void ExpectSame(const PlyData& a, const PlyData& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.comments, b.comments);
}

TEST_F(PlyTest, BinaryRoundTripWithColorsNormalsAndFaces) {
  const PlyData mesh = SampleMesh();
  WritePly(Path("sub/mesh.ply"), mesh);
  const std::string bytes = ReadFileBytes(Path("sub/mesh.ply"));
  EXPECT_THAT(bytes, HasSubstr("format binary_little_endian 1.0\ncomment simslam test\ncomment seed 42\n"));
  ExpectSame(ReadPly(Path("sub/mesh.ply")), mesh);
}

TEST_F(PlyTest, AsciiRoundTripWithColorsNormalsAndFaces) {
  const PlyData mesh = SampleMesh();
  WritePly(Path("mesh.ply"), mesh, PlyEncoding::kAscii);
  EXPECT_THAT(ReadFileBytes(Path("mesh.ply")),
              HasSubstr("end_header\n0 0 0 0 0 0 0 0 1\n1.5 -2.25 1e-07 255 "));
  ExpectSame(ReadPly(Path("mesh.ply")), mesh);
}

TEST_F(PlyTest, PointCloudWithoutOptionalParts) {
  PlyData cloud;
  cloud.positions = {{1, 2, 3}, {4, 5, 6}};
  for (PlyEncoding encoding : {PlyEncoding::kBinaryLittleEndian, PlyEncoding::kAscii}) {
    WritePly(Path("cloud.ply"), cloud, encoding);
    ExpectSame(ReadPly(Path("cloud.ply")), cloud);
  }
}

TEST_F(PlyTest, HandWrittenAsciiWithExtraPropertiesAndQuad) {
  const std::string path = Write("hand.ply",
                                 "ply\r\n"
                                 "format ascii 1.0\r\n"
                                 "comment made by hand\r\n"
                                 "obj_info not kept\r\n"
                                 "element vertex 4\r\n"
                                 "property float32 x\r\n"
                                 "property uint8 red\r\n"
                                 "property double y\r\n"
                                 "property float z\r\n"
                                 "property uchar green\r\n"
                                 "property uchar blue\r\n"
                                 "property uchar alpha\r\n"
                                 "property list uchar float texcoord\r\n"
                                 "property float confidence\r\n"
                                 "element face 1\r\n"
                                 "property list uint8 int32 vertex_index\r\n"
                                 "property uchar flags\r\n"
                                 "element edge 1\r\n"
                                 "property int vertex1\r\n"
                                 "property int vertex2\r\n"
                                 "end_header\r\n"
                                 "0 10 0 0 20 30 255 2 0.1 0.2 0.5\r\n"
                                 "1 11 0 0 21 31 255 0 0.5\r\n"
                                 "1 12 1 0 22 32 255 1 0.7 0.5\r\n"
                                 "0 13 +1 -0 23 33 0 0 0.5\r\n"
                                 "4 0 1 2 3 7\r\n"
                                 "0 1\r\n");
  const PlyData data = ReadPly(path);
  const std::vector<Eigen::Vector3f> positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  EXPECT_EQ(data.positions, positions);
  const std::vector<std::array<uint8_t, 3>> colors = {{10, 20, 30}, {11, 21, 31}, {12, 22, 32}, {13, 23, 33}};
  EXPECT_EQ(data.colors, colors);
  EXPECT_TRUE(data.normals.empty());
  const std::vector<Eigen::Vector3i> faces = {{0, 1, 2}, {0, 2, 3}};  // the quad as a fan
  EXPECT_EQ(data.faces, faces);
  EXPECT_EQ(data.comments, std::vector<std::string>{"made by hand"});
}

// Appends `value` most significant byte first.
template <typename T>
void AppendBigEndian(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  std::reverse(bytes, bytes + sizeof(T));
  out->append(bytes, sizeof(T));
}

TEST_F(PlyTest, BigEndianBinaryFromAnotherTool) {
  std::string bytes =
      "ply\n"
      "format binary_big_endian 1.0\n"
      "element vertex 3\n"
      "property double nz\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property short intensity\n"
      "property double nx\n"
      "property double ny\n"
      "element face 1\n"
      "property list int ushort vertex_indices\n"
      "end_header\n";
  const float xyz[3][3] = {{1.5f, -2, 3}, {4, 5.25f, -6}, {7, 8, 9.125f}};
  for (int i = 0; i < 3; ++i) {
    AppendBigEndian(&bytes, 1.0);  // nz
    for (float v : xyz[i]) AppendBigEndian(&bytes, v);
    AppendBigEndian(&bytes, static_cast<int16_t>(-300 * i));
    AppendBigEndian(&bytes, 0.0);
    AppendBigEndian(&bytes, -0.5 * i);
  }
  AppendBigEndian(&bytes, int32_t{3});
  for (uint16_t index : {2, 0, 1}) AppendBigEndian(&bytes, index);
  const PlyData data = ReadPly(Write("be.ply", bytes));
  ASSERT_EQ(data.positions.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(data.positions[i], Eigen::Vector3f(xyz[i][0], xyz[i][1], xyz[i][2]));
    EXPECT_EQ(data.normals[i], Eigen::Vector3f(0, -0.5f * i, 1));
  }
  EXPECT_TRUE(data.colors.empty());
  EXPECT_EQ(data.faces, std::vector<Eigen::Vector3i>{Eigen::Vector3i(2, 0, 1)});
}

// Open3D-style doubles and 0..1 float colours take the converting path.
TEST_F(PlyTest, LittleEndianDoublesAndFloatColors) {
  std::string bytes =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "element vertex 2\n"
      "property double x\n"
      "property double y\n"
      "property double z\n"
      "property float red\n"
      "property float green\n"
      "property float blue\n"
      "end_header\n";
  const double xyz[2][3] = {{0.1, -2.5, 1e10}, {3, 4, 5}};
  const float rgb[2][3] = {{0.0f, 1.0f, 0.5f}, {-0.2f, 2.0f, 0.1f}};
  for (int i = 0; i < 2; ++i) {
    bytes.append(reinterpret_cast<const char*>(xyz[i]), sizeof(xyz[i]));
    bytes.append(reinterpret_cast<const char*>(rgb[i]), sizeof(rgb[i]));
  }
  const PlyData data = ReadPly(Write("o3d.ply", bytes));
  const std::vector<Eigen::Vector3f> positions = {{0.1f, -2.5f, 1e10f}, {3, 4, 5}};
  EXPECT_EQ(data.positions, positions);
  // round(v * 255), clamped to 0..255.
  const std::vector<std::array<uint8_t, 3>> colors = {{0, 255, 128}, {0, 255, 26}};
  EXPECT_EQ(data.colors, colors);
}

TEST_F(PlyTest, TruncatedFilesAreCleanInputErrors) {
  WritePly(Path("mesh.ply"), SampleMesh());
  const auto size = std::filesystem::file_size(Path("mesh.ply"));
  std::filesystem::resize_file(Path("mesh.ply"), size - 5);  // inside the last face
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(Path("mesh.ply")); }),
            Path("mesh.ply") + ": truncated: element 'face' ends at record 2 of 3");
  std::filesystem::resize_file(Path("mesh.ply"), size - 3 * 13 - 20);  // inside the vertices
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(Path("mesh.ply")); }),
            Path("mesh.ply") + ": truncated: element 'vertex' ends at record 4 of 5");
  std::filesystem::resize_file(Path("mesh.ply"), 40);  // inside the header
  EXPECT_THAT(InputErrorMessage([&] { ReadPly(Path("mesh.ply")); }), HasSubstr("has no end_header"));

  WritePly(Path("mesh.txt.ply"), SampleMesh(), PlyEncoding::kAscii);
  std::filesystem::resize_file(Path("mesh.txt.ply"), std::filesystem::file_size(Path("mesh.txt.ply")) - 7);
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(Path("mesh.txt.ply")); }),
            Path("mesh.txt.ply") + ": truncated: element 'face' ends at record 2 of 3");
}

TEST_F(PlyTest, HugeElementCountIsRejectedBeforeAllocating) {
  const std::string path = Write("huge.ply",
                                 "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                                 "property float x\nproperty float y\nproperty float z\nend_header\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }),
            path + ": truncated: element 'vertex' ends at record 0 of 1000000000000");
}

TEST_F(PlyTest, OutOfRangeIndexIsRejected) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::string path = Write("a.ply", header + "3 0 1 3\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }),
            path + ": element 'face' record 1: vertex index 3 out of range (3 vertices)");
  path = Write("b.ply", header + "3 0 -1 2\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadPly(path); }), HasSubstr("vertex index -1 out of range"));
  path = Write("c.ply", header + "3 0 x 2\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }), path + ": element 'face' record 1: bad number 'x'");
}

TEST_F(PlyTest, BadHeadersNameTheLine) {
  std::string path = Write("a.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }), path + ":3: property before any element");
  path = Write("b.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nend_header\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }), path + ":4: unknown property type 'float16'");
  path = Write("c.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }),
            path + ":2: unknown PLY format 'binary_middle_endian'");
  path = Write("d.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }), path + ": vertex element lacks x, y and z properties");
  path = Write("e.ply", "solid ascii stl\n");
  EXPECT_EQ(InputErrorMessage([&] { ReadPly(path); }), path + ": not a PLY file (first line is not 'ply')");
  EXPECT_THAT(InputErrorMessage([&] { ReadPly(Path("none.ply")); }), HasSubstr("none.ply: cannot read"));
}

}  // namespace
}  // namespace simslam
