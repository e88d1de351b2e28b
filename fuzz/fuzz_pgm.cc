// libFuzzer target: a map_server grid whose PGM image is the input (binary
// P5 and ASCII P2, any maxval) read through ReadMapServerGrid.
#include "fuzz_support.h"
#include "simslam/core/grid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  static const std::string yaml =
      fuzz::WriteScratch("map.yaml", "image: map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n");
  fuzz::WriteScratch("map.pgm", fuzz::AsText(data, size));
  fuzz::ExpectReadOrInputError([&] { ReadMapServerGrid(yaml); });
  return 0;
}
