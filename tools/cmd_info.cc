// `simslam info DATASET`: what a sequence or pair folder holds, and whether
// every file its manifest lists is there unchanged (exit 0) or not (exit 2,
// simslam's bad-input status, after one line per problem on stderr).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/dataset/info.h"

namespace simslam::cli {

void RegisterInfoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("info",
                                 "Summarise a dataset (manifest, pair, calibration) and check it against its "
                                 "manifest (docs/datasets.md)");
  struct Args {
    std::string dataset;
    bool sizes_only = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("dataset", args->dataset, "sequence or pair folder written by simslam generate")
      ->required();
  cmd->add_flag("--sizes-only", args->sizes_only,
                "check that each listed file exists with its size, without reading it for the hash");
  cmd->callback([args] {
    InfoOptions options;
    options.hashes = !args->sizes_only;
    const InfoReport report = InspectDataset(args->dataset, options);
    std::fputs(report.text.c_str(), stdout);
    std::fflush(stdout);
    for (const std::string& problem : report.problems)
      std::fprintf(stderr, "simslam: %s: %s\n", args->dataset.c_str(), problem.c_str());
    if (!report.complete()) throw CLI::RuntimeError(kExitBadInput);  // each problem has its line
  });
}

}  // namespace simslam::cli
