// Frame::rgb from linear radiance with the embree backend's per-pixel curve.
#include <tbb/parallel_for.h>

#include "shading.h"
#include "simslam/core/error.h"
#include "simslam/renderer/sensor.h"

namespace simslam {

namespace stdx = std::experimental;

ImageRgb8 ToneMapToSrgb8(const ImageF32& rgb_linear, bool tone_map) {
  SIMSLAM_CHECK(rgb_linear.channels == 3);
  ImageRgb8 rgb(rgb_linear.width, rgb_linear.height, 3);
  const size_t row_values = static_cast<size_t>(rgb_linear.width) * 3;
  tbb::parallel_for(0, rgb_linear.height, [&](int y) {
    const float* in = rgb_linear.data.data() + y * row_values;
    uint8_t* out = rgb.data.data() + y * row_values;
    // 16 values at a time, the rest of the row one by one.
    constexpr size_t kChunk = 16;
    using Chunk = shading::Lanes<kChunk>;
    size_t i = 0;
    for (; i + kChunk <= row_values; i += kChunk) {
      const Chunk linear(in + i, stdx::element_aligned);
      shading::LinearToSrgbBytes(tone_map ? shading::FilmicToneCurve(linear) : linear, out + i);
    }
    for (; i < row_values; ++i) {
      out[i] = shading::LinearToSrgbByte(tone_map ? shading::FilmicToneCurve(in[i]) : in[i]);
    }
  });
  return rgb;
}

}  // namespace simslam
