// `simslam depth SEQ --out DIR --model M`: the monocular depth network over a
// sequence's RGB frames, written as a TUM depth folder (DIR/depth/<t>.png,
// 16-bit x5000, and DIR/depth.txt) that `simslam eval depth` scores.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/progress.h"
#include "simslam/core/sequence.h"
#include "simslam/core/tum.h"
#include "simslam/depth/depth_provider.h"

namespace simslam::cli {
namespace {
namespace fs = std::filesystem;

struct DepthArgs {
  std::string seq, out;
  DepthProviderOptions provider;
  bool no_refine = false;
  int max_frames = 0;
  bool force = false;
  bool quiet = false;
};

void RunDepth(DepthArgs& args) {
  args.provider.refine = !args.no_refine;
  const fs::path seq(args.seq), out(args.out);
  std::error_code ec;
  if (!fs::is_directory(seq, ec)) throw InputError(args.seq + ": not a folder");
  if (!fs::is_regular_file(seq / "calibration.yaml", ec))
    throw InputError(args.seq + ": no calibration.yaml");
  const CameraModel camera = ReadSequenceCalibration((seq / "calibration.yaml").string()).camera;
  std::vector<SequenceFrame> frames = ReadSequenceFrames(args.seq);
  if (frames.empty()) throw InputError(args.seq + ": the sequence lists no frames");
  if (args.max_frames > 0 && static_cast<int>(frames.size()) > args.max_frames)
    frames.resize(args.max_frames);
  // Only an earlier output (depth.txt) is overwritten without --force.
  if (fs::exists(out, ec) && !fs::is_empty(out, ec) && !fs::exists(out / "depth.txt", ec) && !args.force) {
    throw InputError(args.out +
                     ": folder is not empty and holds no depth output (depth.txt); "
                     "choose another --out or pass --force");
  }
  const std::unique_ptr<DepthProvider> provider = CreateDepthProvider("mono", camera, args.provider);

  std::string list =
      "# simslam depth: depth_z predicted by " + args.provider.model_path + "\n# timestamp filename\n";
  std::vector<double> ms;
  {
    Progress progress("depth " + seq.filename().string(), static_cast<int>(frames.size()), !args.quiet);
    for (const SequenceFrame& frame : frames) {
      const ImageRgb8 rgb = ReadImageRgb8(frame.rgb_path);
      const auto start = std::chrono::steady_clock::now();
      const ImageF32 depth_z = provider->Depth(rgb, ImageF32());
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      // Named after the RGB frame it was predicted from: in simslam's
      // datasets that is the GT depth's name too, which eval depth matches by.
      const std::string name = "depth/" + fs::path(frame.rgb_path).filename().string();
      WriteImage((out / name).string(), EncodeDepth(depth_z));
      list += FormatStamp(frame.t_rgb_ns) + " " + name + "\n";
      progress.Advance();
    }
  }
  WriteFileAtomic((out / "depth.txt").string(), list);
  std::sort(ms.begin(), ms.end());
  std::printf("%s: %zu frames, median %.1f ms per frame (network + resize%s)\n", args.out.c_str(),
              frames.size(), ms[ms.size() / 2], args.provider.refine ? " + guided filter" : "");
}

}  // namespace

void RegisterDepthCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("depth",
                                 "Predict depth from a sequence's RGB with the monocular network, as a TUM "
                                 "depth folder (docs/depth.md)");
  auto args = std::make_shared<DepthArgs>();
  cmd->add_option("sequence", args->seq, "sequence folder (calibration.yaml + rgb/)")->required();
  cmd->add_option("--out,-o", args->out, "output folder: depth/<t>.png (16-bit, x5000) and depth.txt")
      ->required();
  cmd->add_option("--model,-m", args->provider.model_path, "ONNX model (depth/models/fastdepth_sim.onnx)")
      ->required();
  cmd->add_flag("--no-refine", args->no_refine, "skip the guided-filter edge refinement");
  cmd->add_option("--frames", args->max_frames, "process only the first N frames");
  cmd->add_flag("--force", args->force, "write into a non-empty folder that is not a depth output");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress bar");
  cmd->callback([args] { RunDepth(*args); });
}

}  // namespace simslam::cli
