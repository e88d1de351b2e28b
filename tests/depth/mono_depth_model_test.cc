// The shipped depth network through cv::dnn: it reproduces the training
// script's torch output, and broken model files fail with one line.
#include "simslam/depth/mono_depth_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "simslam/core/fs.h"
#include "test_support.h"

namespace simslam {
namespace {

using ::testing::HasSubstr;

// tools/train_depth.py refuses to write a model whose cv2.dnn output differs
// from torch's by this much; the C++ side must stay within it too.
constexpr double kParityTolerance = 1e-4;

const std::string kModel = std::string(SIMSLAM_SOURCE_DIR) + "/depth/models/fastdepth_sim.onnx";
const std::string kData = std::string(SIMSLAM_SOURCE_DIR) + "/tests/depth/data/";

class MonoDepthModelTest : public test::TempDirTest {};

TEST(MonoDepthModel, MatchesTheTorchOutputOfTheTrainingScript) {
  MonoDepthModel model(kModel, 2);
  const ImageRgb8 rgb = ReadImageRgb8(kData + "parity_rgb.png");
  ASSERT_EQ(rgb.width, model.input_width());
  ASSERT_EQ(rgb.height, model.input_height());
  const ImageF32 y = model.Forward(rgb);
  const std::string bytes = ReadFileBytes(kData + "parity_output.bin");
  ASSERT_EQ(bytes.size(), y.data.size() * sizeof(float));
  std::vector<float> expected(y.data.size());
  std::memcpy(expected.data(), bytes.data(), bytes.size());
  double max_diff = 0.0;
  for (size_t i = 0; i < expected.size(); ++i) {
    max_diff = std::max(max_diff, static_cast<double>(std::abs(y.data[i] - expected[i])));
  }
  EXPECT_LT(max_diff, kParityTolerance);
}

TEST(MonoDepthModel, ReadsTheShippedModelsShapeAndMetadata) {
  MonoDepthModel model(kModel, 2);
  EXPECT_EQ(model.input_width(), 128);
  EXPECT_EQ(model.input_height(), 96);
  EXPECT_DOUBLE_EQ(model.ref_focal_px(), 96.0);
  EXPECT_DOUBLE_EQ(model.max_depth_m(), 10.0);
}

TEST_F(MonoDepthModelTest, MissingFileIsOneLine) {
  const std::string path = Path("nowhere.onnx");
  EXPECT_EQ(test::InputErrorMessage([&] { MonoDepthModel(path, 2); }), path + ": no such model file");
}

TEST_F(MonoDepthModelTest, CorruptFileIsNotAModel) {
  const std::string path = Write("corrupt.onnx", std::string(1000, '\xff'));
  EXPECT_THAT(test::InputErrorMessage([&] { MonoDepthModel(path, 2); }), HasSubstr("not an ONNX model"));
}

TEST_F(MonoDepthModelTest, TruncatedModelIsRefused) {
  const std::string bytes = ReadFileBytes(kModel);
  const std::string path = Write("truncated.onnx", bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT(test::InputErrorMessage([&] { MonoDepthModel(path, 2); }), HasSubstr(path + ": "));
}

TEST(MonoDepthModel, WrongInputShapeNamesTheShape) {
  const std::string path = kData + "wrong_input_shape.onnx";
  EXPECT_EQ(
      test::InputErrorMessage([&] { MonoDepthModel(path, 2); }),
      path + ": model input is 1x1x96x128, simslam needs a fixed 1x3xHxW RGB input (H, W multiples of 16)");
}

}  // namespace
}  // namespace simslam
