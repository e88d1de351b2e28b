// libFuzzer target: SEQ/calibration.yaml through ReadSequenceCalibration
// (YAML syntax, types, ranges of the camera and depth keys).
#include "fuzz_support.h"
#include "simslam/core/sequence.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string path = fuzz::WriteScratch("calibration.yaml", fuzz::AsText(data, size));
  fuzz::ExpectReadOrInputError([&] { ReadSequenceCalibration(path); });
  return 0;
}
