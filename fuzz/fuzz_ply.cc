// libFuzzer target: the PLY reader and the structure check run before assimp
// gets a file; both must end in data or one InputError.
#include "fuzz_support.h"
#include "simslam/core/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string path = fuzz::WriteScratch("in.ply", fuzz::AsText(data, size));
  fuzz::ExpectReadOrInputError([&] { ReadPly(path); });
  fuzz::ExpectReadOrInputError([&] { CheckPlyStructure(path); });
  return 0;
}
