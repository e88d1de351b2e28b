// `simslam suite SUITE.yaml --out DIR`: the headless regression suite for any
// SLAM (docs/suite.md): scenarios run as child processes of this binary,
// metrics checked against thresholds and a baseline, JUnit/JSON/HTML reports.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/suite/report.h"
#include "simslam/suite/run_suite.h"

namespace simslam::cli {

void RegisterSuiteCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "suite", "Run a regression suite: scenarios, metrics, thresholds, baselines, JUnit (docs/suite.md)");
  struct Args {
    std::string suite;
    SuiteOptions options;
    std::string save_baseline;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  SuiteOptions& o = args->options;
  cmd->add_option("suite", args->suite, "suite file (suites/quick.yaml)")->required();
  cmd->add_option("--out,-o", o.out_dir, "output folder: runs/, junit.xml, summary.json, index.html")
      ->required();
  cmd->add_option("-j,--jobs", o.backend_options.parallel, "runs at once (local backend; default 1)");
  std::string backends;
  for (const std::string& name : BackendNames()) backends += (backends.empty() ? "" : ", ") + name;
  cmd->add_option("--backend", o.backend, "where the runs execute: " + backends + " (default local)");
  cmd->add_option("--backend-option", o.backend_options.extra, "KEY=VALUE for the backend (repeatable)");
  cmd->add_option("--cache", o.cache_dir,
                  "dataset cache folder (default: the suite's cache:, else ~/.cache/simslam/datasets)");
  cmd->add_option("--baseline", o.baseline_path, "compare every metric with this baseline file");
  cmd->add_option("--save-baseline", args->save_baseline,
                  "write every metric of this run as a baseline file");
  cmd->add_option("--only", o.only, "run only these scenarios (repeatable)");
  cmd->add_flag("--force", o.force, "write into a non-empty folder that is not a suite's output");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress lines");
  cmd->callback([args] {
    args->options.progress = !args->quiet;
    const Suite suite = LoadSuite(args->suite);
    const SuiteResult result = RunSuite(suite, args->options);
    WriteSuiteReports(result);
    if (!args->save_baseline.empty()) SaveBaseline(MakeBaseline(result), args->save_baseline);
    std::printf("%s", SummaryText(result).c_str());
    std::printf("reports: %s/{index.html,summary.json,junit.xml}\n", result.out_dir.c_str());
    std::fflush(stdout);
    if (const int status = SuiteExitStatus(result); status != 0) std::exit(status);
  });
}

}  // namespace simslam::cli
