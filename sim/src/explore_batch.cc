// The batch protocol of `simslam explore --seeds`: one run per scene seed and
// one table of mean +- std over them (see explore_loop.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/sim/explore_loop.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr size_t kMaxSeeds = 10000;

uint64_t ParseSeed(const std::string& text, const std::string& whole) {
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError("--seeds: '" + whole + "' is not a seed list (e.g. 100-109 or 1,5,7)");
  }
  return std::stoull(text);
}

struct MeanStd {
  double mean = 0.0, std = 0.0;
  int count = 0;
};

// Sample standard deviation (n - 1); 0 for one value.
MeanStd Stats(const std::vector<double>& values) {
  MeanStd s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  for (double v : values) s.mean += v;
  s.mean /= static_cast<double>(values.size());
  if (values.size() > 1) {
    for (double v : values) s.std += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(s.std / static_cast<double>(values.size() - 1));
  }
  return s;
}

std::string Cell(const MeanStd& s, double scale, int digits) {
  if (s.count == 0) return "-";
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "%.*f ± %.*f", digits, scale * s.mean, digits, scale * s.std);
  return buffer;
}

}  // namespace

std::vector<uint64_t> ParseSeedList(const std::string& text) {
  std::vector<uint64_t> seeds;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t comma = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, comma - begin);
    const size_t dash = item.find('-');
    if (dash == std::string::npos) {
      seeds.push_back(ParseSeed(item, text));
    } else {
      const uint64_t lo = ParseSeed(item.substr(0, dash), text), hi = ParseSeed(item.substr(dash + 1), text);
      if (hi < lo || hi - lo >= kMaxSeeds)
        throw InputError("--seeds: range '" + item + "' must be lo-hi with lo <= hi");
      for (uint64_t s = lo; s <= hi; ++s) seeds.push_back(s);
    }
    if (seeds.size() > kMaxSeeds) throw InputError("--seeds: at most 10000 seeds");
    begin = comma + 1;
  }
  return seeds;
}

ExploreBatchSummary RunExploreBatch(const ExploreConfig& config, const std::vector<uint64_t>& seeds,
                                    const ExploreRunOptions& options) {
  if (seeds.empty()) throw InputError("--seeds: no seeds");
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) throw InputError(options.out_dir + ": cannot create: " + ec.message());
  ExploreBatchSummary batch;
  batch.seeds = seeds;
  std::vector<double> coverage, collisions, ate, steps_to_90, iou;
  int never_90 = 0;
  for (const uint64_t seed : seeds) {
    ExploreConfig run_config = config;
    run_config.seed = seed;
    run_config.scene_seed = seed;
    run_config.policy_options.seed = seed;
    ExploreRunOptions run_options = options;
    run_options.out_dir = (fs::path(options.out_dir) / ("seed_" + std::to_string(seed))).string();
    const ExploreSummary s = RunExplore(run_config, run_options);
    batch.runs.push_back(s);
    coverage.push_back(s.coverage);
    collisions.push_back(s.collisions);
    if (config.pose == PoseSource::kSlam) ate.push_back(s.ate_rmse_m);
    iou.push_back(s.grid_iou);
    if (s.steps_to_90 >= 0) {
      steps_to_90.push_back(s.steps_to_90);
    } else {
      ++never_90;
    }
  }
  const MeanStd c = Stats(coverage), k = Stats(collisions), a = Stats(ate), t = Stats(steps_to_90),
                g = Stats(iou);
  Json json;
  json["format"] = "simslam-explore-table";
  json["config"] = fs::path(config.path).filename().string();
  json["policy"] = config.policy;
  json["pose"] = PoseSourceName(config.pose);
  json["depth"] = config.depth_source;
  json["actions"] = ActionModeName(config.actions);
  json["steps_budget"] = config.steps;
  json["seeds"] = seeds;
  const auto stat = [](const MeanStd& s) { return Json{{"mean", s.mean}, {"std", s.std}, {"n", s.count}}; };
  json["coverage"] = stat(c);
  json["collisions"] = stat(k);
  json["ate_rmse_m"] = config.pose == PoseSource::kSlam ? stat(a) : Json(nullptr);
  json["steps_to_90"] = stat(t);
  json["runs_never_90"] = never_90;
  json["grid_iou"] = stat(g);
  Json runs = Json::array();
  for (size_t i = 0; i < seeds.size(); ++i) {
    const ExploreSummary& s = batch.runs[i];
    runs.push_back({{"seed", seeds[i]},
                    {"coverage", s.coverage},
                    {"collisions", s.collisions},
                    {"ate_rmse_m", config.pose == PoseSource::kSlam ? Json(s.ate_rmse_m) : Json(nullptr)},
                    {"steps_to_90", s.steps_to_90 >= 0 ? Json(s.steps_to_90) : Json(nullptr)},
                    {"grid_iou", s.grid_iou}});
  }
  json["runs"] = std::move(runs);
  WriteFileAtomic((fs::path(options.out_dir) / "table.json").string(), json.dump(1) + "\n");

  std::string seed_text = std::to_string(seeds.front());
  if (seeds.size() > 1)
    seed_text += " .. " + std::to_string(seeds.back()) + " (" + std::to_string(seeds.size()) + ")";
  std::string md = "# simslam explore: " + fs::path(config.path).filename().string() + "\n\n";
  md += "policy " + config.policy + ", pose " + PoseSourceName(config.pose) + ", depth " +
        config.depth_source + ", " + ActionModeName(config.actions) + " actions, " +
        std::to_string(config.steps) + " steps, scene seeds " + seed_text + "\n\n";
  md += "| coverage (%) | collisions | ATE (m) | steps to 90 % | grid IoU |\n|---|---|---|---|---|\n";
  md += "| " + Cell(c, 100.0, 1) + " | " + Cell(k, 1.0, 2) + " | " +
        (config.pose == PoseSource::kSlam ? Cell(a, 1.0, 3) : std::string("- (oracle)")) + " | " +
        Cell(t, 1.0, 0) + (never_90 ? " (" + std::to_string(never_90) + " never)" : std::string()) + " | " +
        Cell(g, 1.0, 3) + " |\n";
  WriteFileAtomic((fs::path(options.out_dir) / "table.md").string(), md);
  return batch;
}

}  // namespace simslam
