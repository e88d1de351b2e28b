// libFuzzer target: core's TUM trajectory reader and the sequence lists
// (rgb.txt + depth.txt associated by time, associations.txt), which share
// its timestamp reader.
#include "fuzz_support.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string_view text = fuzz::AsText(data, size);
  const std::string path = fuzz::WriteScratch("groundtruth.txt", text);
  fuzz::ExpectReadOrInputError([&] { ReadTumTrajectory(path); });
  // The same bytes as an associations file, then as both frame lists.
  const std::string seq = (fuzz::ScratchDir() / "seq").string();
  std::filesystem::create_directories(seq);
  fuzz::WriteScratch("seq/associations.txt", text);
  fuzz::ExpectReadOrInputError([&] { ReadSequenceFrames(seq); });
  std::filesystem::remove(fuzz::ScratchDir() / "seq/associations.txt");
  fuzz::WriteScratch("seq/rgb.txt", text);
  fuzz::WriteScratch("seq/depth.txt", text);
  fuzz::ExpectReadOrInputError([&] { ReadSequenceFrames(seq); });
  return 0;
}
