// libFuzzer target: the frame readers (RGB and 16-bit depth/instance PNGs)
// on arbitrary bytes named .png.
#include "fuzz_support.h"
#include "simslam/core/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string path = fuzz::WriteScratch("frame.png", fuzz::AsText(data, size));
  fuzz::ExpectReadOrInputError([&] { ReadImageRgb8(path); });
  fuzz::ExpectReadOrInputError([&] { ReadImageU16(path); });
  return 0;
}
