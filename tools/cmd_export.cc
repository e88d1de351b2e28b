// `simslam export FORMAT DATASET --out DIR`: a dataset in the layout MAOMaps,
// ORB-SLAM2/3, RTAB-Map, EuRoC or KITTI tools read (docs/datasets.md).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/dataset/export.h"

namespace simslam::cli {

void RegisterExportCommand(CLI::App& app) {
  std::string formats;
  for (const std::string& f : ExportFormats()) formats += (formats.empty() ? "" : ", ") + f;
  auto* cmd = app.add_subcommand(
      "export", "Write a dataset in another system's layout: " + formats + " (docs/datasets.md)");
  struct Args {
    std::string dataset;
    std::string depth = "gt";
    ExportOptions options;
  };
  auto args = std::make_shared<Args>();
  // No CLI11 check on FORMAT: an unknown one is bad input with the list (exit 2).
  cmd->add_option("format", args->options.format, formats)->required();
  cmd->add_option("dataset", args->dataset, "sequence or pair folder")->required();
  cmd->add_option("--out,-o", args->options.out, "export folder (created; must not hold anything else)")
      ->required();
  cmd->add_option("--depth", args->depth, "gt (exact depth) or sensor (the depth sensor model's output)")
      ->capture_default_str();
  cmd->add_flag("--force", args->options.force, "replace a non-empty --out");
  cmd->callback([args] {
    if (args->depth != "gt" && args->depth != "sensor")
      throw InputError("--depth: gt or sensor, not '" + args->depth + "'");
    args->options.depth = args->depth == "sensor" ? DepthSource::kSensor : DepthSource::kGroundTruth;
    const ExportSummary s = ExportDataset(args->dataset, args->options);
    std::printf("%s: %s export of %d sequence%s, %d frames\n", s.out.c_str(), args->options.format.c_str(),
                s.sequences, s.sequences == 1 ? "" : "s", s.frames);
  });
}

}  // namespace simslam::cli
