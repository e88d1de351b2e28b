// libFuzzer target: eval's trajectory reader in each format (auto-detected,
// TUM, KITTI with and without times.txt, EuRoC).
#include "fuzz_support.h"
#include "simslam/eval/trajectory_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace simslam;
  const std::string_view text = fuzz::AsText(data, size);
  const std::string path = fuzz::WriteScratch("trajectory.txt", text);
  for (const TrajectoryFormat format : {TrajectoryFormat::kAuto, TrajectoryFormat::kTum,
                                        TrajectoryFormat::kKitti, TrajectoryFormat::kEuroc}) {
    TrajectoryReadOptions options;
    options.format = format;
    fuzz::ExpectReadOrInputError([&] { ReadTrajectory(path, options); });
  }
  // KITTI poses against times.txt: the input is both (first half poses).
  const std::string poses =
      fuzz::WriteScratch("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n");
  TrajectoryReadOptions kitti;
  kitti.format = TrajectoryFormat::kKitti;
  kitti.kitti_times_path = path;
  fuzz::ExpectReadOrInputError([&] { ReadTrajectory(poses, kitti); });
  return 0;
}
