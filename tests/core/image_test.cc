// Image I/O round trips (PNG 8/16-bit, EXR float, compressed or not), encoded
// bytes equal to the written file's, format checks on read, and the TUM depth
// encoding's known answers.
#include "simslam/core/image.h"

#include <OpenImageIO/imageio.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "test_support.h"

namespace simslam {
namespace {

using test::InputErrorMessage;

using ::testing::HasSubstr;

class ImageTest : public test::TempDirTest {};

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST_F(ImageTest, Rgb8PngRoundTripIsExact) {
  ImageRgb8 image(5, 3, 3);
  for (size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<uint8_t>((i * 37) % 256);
  image.at(0, 0, 0) = 0;
  image.at(4, 2, 2) = 255;
  const std::string path = Path("rgb/a.png");  // parent directory created by the writer
  WriteImage(path, image);
  EXPECT_EQ(ReadImageRgb8(path), image);
}

TEST_F(ImageTest, WriterLeavesNoTemporaryFile) {
  WriteImage(Path("a.png"), ImageRgb8(2, 2, 3, 7));
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(ImageTest, U16PngRoundTripKeepsExtremes) {
  ImageU16 image(4, 2, 1);
  const uint16_t values[] = {0, 1, 65535, 65534, 5000, 12345, 256, 255};
  std::copy(std::begin(values), std::end(values), image.data.begin());
  WriteImage(Path("d.png"), image);
  EXPECT_EQ(ReadImageU16(Path("d.png")), image);
}

TEST_F(ImageTest, F32ExrRoundTripIsBitExact) {
  ImageF32 image(3, 2, 1);
  const float values[] = {0.0f,
                          1e-7f,
                          123.456f,
                          -5.5f,
                          std::numeric_limits<float>::max(),
                          std::numeric_limits<float>::denorm_min()};
  std::copy(std::begin(values), std::end(values), image.data.begin());
  WriteImage(Path("r.exr"), image);
  EXPECT_EQ(ReadImageF32(Path("r.exr")), image);
}

TEST_F(ImageTest, F32ThreeChannelExrRoundTrip) {
  ImageF32 normals(2, 2, 3);
  for (size_t i = 0; i < normals.data.size(); ++i) normals.data[i] = -1.0f + 0.17f * static_cast<float>(i);
  WriteImage(Path("n.exr"), normals);
  EXPECT_EQ(ReadImageF32(Path("n.exr"), 3), normals);
  EXPECT_THAT(InputErrorMessage([&] { ReadImageF32(Path("n.exr"), 1); }),
              HasSubstr("expected a float 1-channel image, got 32-bit float 3-channel"));
}

TEST_F(ImageTest, UncompressedExrRoundTripIsBitExact) {
  ImageF32 range(7, 5, 1);
  for (size_t i = 0; i < range.data.size(); ++i) range.data[i] = 0.3f + 1e-7f * static_cast<float>(i * i);
  range.data[3] = std::numeric_limits<float>::denorm_min();
  WriteImage(Path("r.exr"), range, ExrCompression::kNone);
  EXPECT_EQ(ReadImageF32(Path("r.exr")), range);
  ImageF32 normals(3, 2, 3, -0.25f);
  WriteImage(Path("n.exr"), normals, ExrCompression::kNone);
  EXPECT_EQ(ReadImageF32(Path("n.exr"), 3), normals);
}

// Frames are hashed from the encoded bytes instead of being read back, so
// the bytes must be the file's, and the same for the same image.
TEST_F(ImageTest, EncodedBytesAreTheWrittenFileAndRepeat) {
  ImageRgb8 rgb(17, 9, 3);
  for (size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<uint8_t>((i * 131) % 251);
  ImageU16 depth(17, 9, 1);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = static_cast<uint16_t>(5000 + 37 * i);
  ImageF32 range(17, 9, 1);
  for (size_t i = 0; i < range.data.size(); ++i) range.data[i] = 1.0f + 0.001f * static_cast<float>(i);
  WriteImage(Path("rgb.png"), rgb);
  WriteImage(Path("depth.png"), depth);
  WriteImage(Path("range.exr"), range, ExrCompression::kNone);
  WriteImage(Path("zip.exr"), range);
  EXPECT_EQ(EncodeImage(Path("rgb.png"), rgb), ReadFileBytes(Path("rgb.png")));
  EXPECT_EQ(EncodeImage(Path("depth.png"), depth), ReadFileBytes(Path("depth.png")));
  EXPECT_EQ(EncodeImage(Path("range.exr"), range, ExrCompression::kNone), ReadFileBytes(Path("range.exr")));
  EXPECT_EQ(EncodeImage(Path("zip.exr"), range), ReadFileBytes(Path("zip.exr")));
  EXPECT_NE(ReadFileBytes(Path("zip.exr")), ReadFileBytes(Path("range.exr")));
  EXPECT_EQ(ReadImageU16(Path("depth.png")), depth);
  EXPECT_EQ(ReadImageF32(Path("zip.exr")), range);
}

// OpenImageIO stamped the wall-clock time into EXR headers, so datasets
// differed between identical runs.
TEST_F(ImageTest, ExrBytesDoNotDependOnWallClockTime) {
  ImageF32 image(3, 2, 1, 1.25f);
  WriteImage(Path("a.exr"), image);
  sleep(1);  // the header's time has one-second resolution
  WriteImage(Path("b.exr"), image);
  EXPECT_EQ(ReadFileBytes(Path("a.exr")), ReadFileBytes(Path("b.exr")));
}

TEST_F(ImageTest, WrongBitDepthIsRejectedWithBothDescriptions) {
  const std::string path = Path("x.png");
  WriteImage(path, ImageRgb8(2, 2, 3));
  EXPECT_EQ(InputErrorMessage([&] { ReadImageU16(path); }),
            path + ": expected a 16-bit single-channel image, got 8-bit 3-channel");
  WriteImage(path, ImageU16(2, 2, 1));
  EXPECT_EQ(InputErrorMessage([&] { ReadImageRgb8(path); }),
            path + ": expected an 8-bit grey, RGB or RGBA image, got 16-bit 1-channel");
  // Integer depth PNGs are in units, not metres: refused rather than converted.
  EXPECT_THAT(InputErrorMessage([&] { ReadImageF32(path); }), HasSubstr("got 16-bit 1-channel"));
}

TEST_F(ImageTest, FloatImageToPngIsRefusedNotQuantised) {
  EXPECT_THAT(InputErrorMessage([&] { WriteImage(Path("depth.png"), ImageF32(2, 2, 1, 1.5f)); }),
              HasSubstr("cannot store float pixels without loss"));
  EXPECT_FALSE(std::filesystem::exists(Path("depth.png")));
}

TEST_F(ImageTest, GreyAndRgbaConvertToRgbKeepingStoredColours) {
  const auto write_raw = [&](const std::string& path, int channels, const std::vector<uint8_t>& pixels) {
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, OIIO::ImageSpec(1, 1, channels, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    ASSERT_TRUE(out->close());
  };
  write_raw(Path("grey.png"), 1, {77});
  EXPECT_EQ(ReadImageRgb8(Path("grey.png")).data, (std::vector<uint8_t>{77, 77, 77}));
  // Alpha 0 must not premultiply the colour away.
  write_raw(Path("rgba.png"), 4, {200, 100, 50, 0});
  EXPECT_EQ(ReadImageRgb8(Path("rgba.png")).data, (std::vector<uint8_t>{200, 100, 50}));
}

TEST_F(ImageTest, MissingCorruptAndTruncatedFilesAreInputErrors) {
  EXPECT_EQ(InputErrorMessage([&] { ReadImageRgb8(Path("none.png")); }),
            Path("none.png") + ": cannot read image: no such file");

  WriteBytes(Path("junk.png"), "this is not a png");
  EXPECT_THAT(InputErrorMessage([&] { ReadImageRgb8(Path("junk.png")); }),
              HasSubstr(Path("junk.png") + ": "));

  ImageU16 big(64, 64, 1);
  for (size_t i = 0; i < big.data.size(); ++i) big.data[i] = static_cast<uint16_t>(i * 7919);
  WriteImage(Path("cut.png"), big);
  const auto size = std::filesystem::file_size(Path("cut.png"));
  std::filesystem::resize_file(Path("cut.png"), size / 2);
  const std::string message = InputErrorMessage([&] { ReadImageU16(Path("cut.png")); });
  // Cut inside a chunk: the chunk check says so before libpng reads it.
  EXPECT_THAT(message, HasSubstr(Path("cut.png") + ": corrupt PNG: chunk at byte "));
  // OpenImageIO stacks libpng's lines; the report must stay one line.
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST_F(ImageTest, UnknownExtensionNamesTheTargetNotTheTemporary) {
  EXPECT_EQ(InputErrorMessage([&] { WriteImage(Path("a.xyz"), ImageRgb8(1, 1, 3)); }),
            Path("a.xyz") + ": cannot write image: unknown image format '.xyz'");
}

TEST(DepthEncodingTest, KnownAnswers) {
  ImageF32 depth(9, 1, 1);
  depth.data = {1.0f,     13.107f,  14.0f,   0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(),
                INFINITY, 2.00009f, 2.00011f};
  const ImageU16 encoded = EncodeDepth(depth);
  // 13.107 m is the largest depth that fits; 2.00009/2.00011 pin round-to-nearest.
  EXPECT_EQ(encoded.data, (std::vector<uint16_t>{5000, 65535, 0, 0, 0, 0, 0, 10000, 10001}));
  EXPECT_EQ(EncodeDepth(depth, 1000.0).at(2, 0), 14000);
}

TEST(DepthEncodingTest, DecodeInvertsEncodeForEveryUnit) {
  ImageU16 all(65536, 1, 1);
  for (int u = 0; u < 65536; ++u) all.data[u] = static_cast<uint16_t>(u);
  const ImageF32 metres = DecodeDepth(all);
  EXPECT_EQ(metres.at(0, 0), 0.0f);
  EXPECT_EQ(metres.at(5000, 0), 1.0f);
  EXPECT_EQ(metres.at(65535, 0), static_cast<float>(13.107));
  EXPECT_EQ(EncodeDepth(metres), all);
}

// Regression (issue 16 hardening): a 68-byte PNG whose header claims
// 100000x100000 pixels made OpenImageIO allocate 30 GB (bad_alloc, exit 1).
// Regression (fuzz_png timeout): a 317-byte PNG whose tEXt chunk claims
// 1023410269 bytes made libpng allocate and clear 1 GB (52 s under ASan).
TEST_F(ImageTest, ChunkLongerThanTheFileIsRefusedBeforeLibpng) {
  const std::string path = std::string(SIMSLAM_SOURCE_DIR) + "/tests/data/fuzz/png/text_chunk_claims_1GB.png";
  EXPECT_THAT(InputErrorMessage([&] { ReadImageRgb8(path); }),
              HasSubstr(": corrupt PNG: chunk at byte 54 claims 1023410269 bytes, the file has 255 left"));
}

TEST_F(ImageTest, HeaderClaimingAHugeImageIsRefusedBeforeAllocating) {
  const std::string path =
      std::string(SIMSLAM_SOURCE_DIR) + "/tests/data/fuzz/png/header_claims_100000x100000.png";
  EXPECT_THAT(InputErrorMessage([&] { ReadImageRgb8(path); }),
              HasSubstr(": image size 100000x100000 is beyond what simslam reads"));
}

}  // namespace
}  // namespace simslam
