// libFuzzer target: the frame readers (RGB and 16-bit depth/instance PNGs)
// on arbitrary bytes named .png.
#include <OpenImageIO/imageio.h>

#include "fuzz_support.h"
#include "simslam/core/image.h"

// OpenImageIO hands a file its PNG reader rejects to every other format's
// reader (and OpenEXR starts its thread pool): with one thread and no retry
// an input costs milliseconds, not ~0.1 s. The PNG reader is what is fuzzed.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  OIIO::attribute("threads", 1);
  OIIO::attribute("exr_threads", -1);
  OIIO::attribute("try_all_readers", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string path = fuzz::WriteScratch("frame.png", fuzz::AsText(data, size));
  fuzz::ExpectReadOrInputError([&] { ReadImageRgb8(path); });
  fuzz::ExpectReadOrInputError([&] { ReadImageU16(path); });
  return 0;
}
