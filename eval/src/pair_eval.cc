// Pair scoring: every sequence of a MAOMaps-like pair against its run, and
// the sessions' maps together against the merged GT cloud (see run_eval.h).
#include <filesystem>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/eval/cloud_io.h"
#include "simslam/eval/report_json.h"
#include "simslam/eval/run_eval.h"

namespace simslam {
namespace fs = std::filesystem;

bool IsPairFolder(const std::string& dir) {
  const std::vector<std::string> sequences = FindSequenceFolders(dir);
  return sequences.size() > 1 || (sequences.size() == 1 && !sequences.front().empty());
}

PairEvalResult EvaluatePair(const std::string& pair_dir, const std::string& run_dir,
                            const RunEvalOptions& options) {
  PairEvalResult result;
  result.sequences = FindSequenceFolders(pair_dir);
  nlohmann::json sequences = nlohmann::json::object();
  std::vector<std::string> notes;
  std::vector<Eigen::Vector3f> merged_map;
  for (const std::string& relative : result.sequences) {
    const fs::path run = fs::path(run_dir) / relative;
    std::error_code ec;
    if (!fs::is_directory(run, ec)) {
      throw InputError(run.string() + ": no run for the pair's sequence '" + relative +
                       "' (run `simslam slam " + pair_dir + " --out " + run_dir + "` first)");
    }
    RunEvalResult r = EvaluateRun((fs::path(pair_dir) / relative).string(), run.string(), options);
    const nlohmann::json& m = r.metrics;
    sequences[relative] = {
        {"ate", m["ate"]},
        {"tracked_fraction", m["tracked_fraction"]},
        {"ame_nn", m["ame_nn"]},
        {"ame_nn_no_floor", m["ame_nn_no_floor"]},
        {"ame_view_all", m["ame_view"].is_null() ? nlohmann::json() : m["ame_view"]["all"]}};
    merged_map.insert(merged_map.end(), r.map_aligned.begin(), r.map_aligned.end());
    result.runs.push_back(std::move(r));
  }
  nlohmann::json merged = nullptr;
  const fs::path gt_merged = fs::path(pair_dir) / "gt_cloud_merged.ply";
  std::error_code ec;
  if (merged_map.empty()) {
    notes.push_back(run_dir + ": no session has a map.ply: no merged-map score");
  } else if (!fs::is_regular_file(gt_merged, ec)) {
    notes.push_back(pair_dir + ": no gt_cloud_merged.ply: no merged-map score");
  } else {
    MapEvalOptions map_options = options.map;
    const MapEvalResult map = EvaluateMap(ReadPointCloud(gt_merged.string()), merged_map, map_options);
    merged = {{"gt", "gt_cloud_merged.ply"},
              {"source", "union of the sessions' maps, each under its own alignment"},
              {"ame_nn", ErrorStatisticsToJson(map.ame_nn)},
              {"ame_nn_no_floor",
               map.floor_removed ? ErrorStatisticsToJson(map.ame_nn_no_floor) : nlohmann::json()},
              {"points", map.est_points}};
    notes.push_back(
        "the SLAM does not merge sessions yet: the merged map is the union of each session's map under its "
        "own "
        "alignment, and there is no inter-session transform to score");
  }
  result.metrics = {{"schema", kEvalJsonSchema},
                    {"kind", "pair"},
                    {"pair", pair_dir},
                    {"run", run_dir},
                    {"sequences", sequences},
                    {"merged_map", merged},
                    {"inter_session_transform", nullptr},
                    {"notes", notes}};
  return result;
}

void WritePairReport(const std::string& report_dir, const PairEvalResult& result) {
  for (size_t i = 0; i < result.runs.size(); ++i)
    WriteRunReport((fs::path(report_dir) / result.sequences[i]).string(), result.runs[i]);
  WriteFileAtomic((fs::path(report_dir) / "metrics.json").string(), result.metrics.dump(2) + "\n");
}

}  // namespace simslam
