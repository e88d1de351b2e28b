// Parsing and checking of suite files (suite_config.h, docs/suite.md).
#include "simslam/suite/suite_config.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "simslam/core/config.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;

const std::set<std::string> kStatsKeys = {"rmse", "mean", "median", "std", "min", "max", "n"};
// metrics.json of `eval run` (kind run): statistics objects, statistics per
// view-metric pick, plain numbers, and objects whose inside is free-form.
const std::set<std::string> kRunStats = {
    "ate", "rpe_trans", "rpe_rot_deg", "e_trans", "e_rot_deg_per_m", "ame_nn", "ame_nn_no_floor"};
const std::set<std::string> kRunViewStats = {"ame_view", "rme_view", "rme_literal_view"};
const std::set<std::string> kRunNumbers = {
    "gt_poses",  "est_poses",      "matched", "tracked_fraction", "run_reported_tracked_fraction",
    "keyframes", "e_skipped_steps"};
const std::set<std::string> kRunObjects = {"kitti", "map", "view", "depth", "alignment"};
// metrics.json of `simslam explore`: plain numbers.
const std::set<std::string> kExploreNumbers = {
    "steps",         "sim_time_s",  "explorable_m2",    "coverage_m2",  "coverage",      "coverage_per_s_m2",
    "steps_to_50",   "steps_to_90", "time_to_50_s",     "time_to_90_s", "collisions",    "path_length_m",
    "tracked_steps", "ate_rmse_m",  "ate_final_rmse_m", "grid_iou",     "grid_iou_free", "grid_iou_occupied",
    "grid_iou_cells"};
// Keys where a larger value is the better one (used when a metric has no
// `better` and its thresholds do not say).
const std::set<std::string> kHigherIsBetter = {"tracked_fraction",  "run_reported_tracked_fraction",
                                               "matched",           "keyframes",
                                               "coverage",          "coverage_m2",
                                               "coverage_per_s_m2", "grid_iou",
                                               "grid_iou_free",     "grid_iou_occupied",
                                               "tracked_steps"};

std::vector<std::string> SplitKey(const std::string& key) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

std::string JoinNames(const std::set<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

double FiniteNumber(const ConfigNode& node, const char* what) {
  const double v = node.As<double>();
  if (!std::isfinite(v)) node.Fail(std::string(what) + " must be a finite number");
  return v;
}

Tolerance ParseTolerance(const ConfigNode& node, Tolerance fallback) {
  node.ExpectKeys({"abs", "rel"});
  if (node.Has("abs")) fallback.abs = FiniteNumber(node["abs"], "abs");
  if (node.Has("rel")) fallback.rel = FiniteNumber(node["rel"], "rel");
  if (fallback.abs < 0.0) node["abs"].Fail("must be >= 0");
  if (fallback.rel < 0.0) node["rel"].Fail("must be >= 0");
  return fallback;
}

std::vector<std::string> StringList(const ConfigNode& node) {
  if (!node.IsSequence()) node.Fail("expected a list of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < node.size(); ++i) out.push_back(node[i].As<std::string>());
  return out;
}

DatasetSpec ParseDataset(const ConfigNode& node) {
  node.ExpectMap();
  node.ExpectKeys({"config", "seed", "frames", "sequence"});
  DatasetSpec d;
  d.config_path = node.ResolvePath(node.Require<std::string>("config"));
  if (!fs::is_regular_file(d.config_path)) {
    node["config"].Fail("'" + d.config_path + "' is not a file (paths are relative to the suite file)");
  }
  d.seed = node.Get<uint64_t>("seed", d.seed);
  d.frames = node.Get<int>("frames", d.frames);
  if (d.frames < 0) node["frames"].Fail("must be >= 0 (0 = every frame)");
  d.sequence = node.Get<std::string>("sequence", "");
  if (d.sequence.find("..") != std::string::npos || (!d.sequence.empty() && d.sequence[0] == '/')) {
    node["sequence"].Fail("must be a folder inside the dataset, e.g. 'first'");
  }
  return d;
}

// Deep merge of `over` onto `base` (maps merged key by key, anything else replaced).
YAML::Node Merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key] ? Merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

SystemSpec ParseSystem(const ConfigNode& node, const YAML::Node& raw, std::vector<std::string> eval_args) {
  node.ExpectMap();
  const std::string type = node.Require<std::string>("type");
  SystemSpec s;
  s.eval_args = std::move(eval_args);
  if (type == "slam") {
    s.type = SystemType::kSlam;
    node.ExpectKeys({"type", "depth", "config", "options", "args", "eval_args"});
    s.depth = node.Get<std::string>("depth", "gt");
    if (s.depth != "gt" && s.depth != "sensor" && s.depth != "mono") {
      node["depth"].Fail("unknown depth source '" + s.depth + "' (gt, sensor or mono)");
    }
    YAML::Node base;
    if (node.Has("config")) {
      s.config_path = node.ResolvePath(node["config"].As<std::string>());
      if (!fs::is_regular_file(s.config_path)) node["config"].Fail("'" + s.config_path + "' is not a file");
      try {
        base = YAML::LoadFile(s.config_path);
      } catch (const YAML::Exception& e) {
        node["config"].Fail("cannot parse '" + s.config_path + "': " + e.what());
      }
    }
    if (node.Has("options")) {
      if (!node["options"].IsMap()) node["options"].Fail("expected a map of SLAM parameters (docs/slam.md)");
      YAML::Emitter out;
      out << Merge(base.IsMap() ? base : YAML::Node(YAML::NodeType::Map), raw["options"]);
      s.slam_config_yaml = std::string(out.c_str()) + "\n";
    }
  } else if (type == "explore") {
    s.type = SystemType::kExplore;
    node.ExpectKeys({"type", "config", "seed", "steps", "pose", "policy", "args"});
    s.config_path = node.ResolvePath(node.Require<std::string>("config"));
    if (!fs::is_regular_file(s.config_path)) node["config"].Fail("'" + s.config_path + "' is not a file");
    if (node.Has("seed")) s.seed = node["seed"].As<uint64_t>();
    if (node.Has("steps")) {
      s.steps = node["steps"].As<int>();
      if (*s.steps <= 0) node["steps"].Fail("must be > 0");
    }
    s.pose = node.Get<std::string>("pose", "");
    s.policy = node.Get<std::string>("policy", "");
  } else if (type == "command") {
    s.type = SystemType::kCommand;
    node.ExpectKeys({"type", "run", "trajectory", "map", "eval_args"});
    s.command = node.Require<std::string>("run");
    if (s.command.find_first_not_of(" \t") == std::string::npos) node["run"].Fail("empty command");
    s.trajectory = node.Get<std::string>("trajectory", s.trajectory);
    s.map = node.Get<std::string>("map", "");
  } else {
    node["type"].Fail("unknown system type '" + type + "' (slam, explore or command)");
  }
  if (node.Has("args")) s.args = StringList(node["args"]);
  if (node.Has("eval_args")) s.eval_args = StringList(node["eval_args"]);
  return s;
}

MetricCheck ParseMetric(const std::string& key, const ConfigNode& node, SystemType type,
                        Tolerance tolerance) {
  std::string why;
  if (!IsKnownMetricKey(type, key, &why)) node.Fail(why);
  node.ExpectMap();
  node.ExpectKeys({"min", "max", "better", "tolerance"});
  MetricCheck m;
  m.key = key;
  if (node.Has("min")) m.min = FiniteNumber(node["min"], "min");
  if (node.Has("max")) m.max = FiniteNumber(node["max"], "max");
  if (m.min && m.max && *m.min > *m.max)
    node.Fail("min " + std::to_string(*m.min) + " > max " + std::to_string(*m.max));
  const std::string first = SplitKey(key)[0];
  if (node.Has("better")) {
    const std::string b = node["better"].As<std::string>();
    if (b != "lower" && b != "higher") node["better"].Fail("must be 'lower' or 'higher'");
    m.better = b == "lower" ? Better::kLower : Better::kHigher;
  } else if (m.min && !m.max) {
    m.better = Better::kHigher;
  } else if (m.max && !m.min) {
    m.better = Better::kLower;
  } else {
    m.better = kHigherIsBetter.contains(first) ? Better::kHigher : Better::kLower;
  }
  m.tolerance = node.Has("tolerance") ? ParseTolerance(node["tolerance"], tolerance) : tolerance;
  return m;
}

bool ValidName(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') return false;
  }
  return true;
}

}  // namespace

bool IsKnownMetricKey(SystemType type, const std::string& key, std::string* why) {
  const std::vector<std::string> parts = SplitKey(key);
  auto fail = [&](const std::string& message) {
    *why = "metric '" + key + "': " + message;
    return false;
  };
  for (const std::string& p : parts) {
    if (p.empty()) return fail("empty component (dotted path into metrics.json, e.g. ate.rmse)");
  }
  const std::string& first = parts[0];
  if (first == "wall_s") return parts.size() == 1 ? true : fail("wall_s has no sub-keys");
  if (type == SystemType::kExplore) {
    if (!kExploreNumbers.contains(first)) {
      return fail("not a key of explore's metrics.json (" + JoinNames(kExploreNumbers) + ", wall_s)");
    }
    return parts.size() == 1 ? true : fail("'" + first + "' is a number, it has no sub-keys");
  }
  if (kRunNumbers.contains(first)) {
    return parts.size() == 1 ? true : fail("'" + first + "' is a number, it has no sub-keys");
  }
  if (kRunStats.contains(first)) {
    if (parts.size() != 2 || !kStatsKeys.contains(parts[1])) {
      return fail("'" + first + "' is a statistics object: name one of " + JoinNames(kStatsKeys) + " (e.g. " +
                  first + ".rmse)");
    }
    return true;
  }
  if (kRunViewStats.contains(first)) {
    static const std::set<std::string> picks = {"first", "last", "closest", "all"};
    if (parts.size() != 3 || !picks.contains(parts[1]) || !kStatsKeys.contains(parts[2])) {
      return fail("expected " + first + ".PICK.STAT, PICK one of " + JoinNames(picks) + " (e.g. " + first +
                  ".all.rmse)");
    }
    return true;
  }
  if (kRunObjects.contains(first)) {
    return parts.size() >= 2 ? true : fail("'" + first + "' is an object: name a number inside it");
  }
  std::set<std::string> all = kRunNumbers;
  all.insert(kRunStats.begin(), kRunStats.end());
  all.insert(kRunViewStats.begin(), kRunViewStats.end());
  all.insert(kRunObjects.begin(), kRunObjects.end());
  return fail("not a key of eval run's metrics.json (" + JoinNames(all) + ", wall_s)");
}

Suite LoadSuite(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  YAML::Node raw;
  try {
    raw = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": " + e.what());
  }
  root.ExpectMap();
  root.ExpectKeys({"name", "cache", "generate_timeout_s", "defaults", "datasets", "scenarios"});
  Suite suite;
  suite.file = path;
  suite.name = root.Get<std::string>("name", fs::path(path).stem().string());
  if (root.Has("cache")) suite.cache_dir = root.ResolvePath(root["cache"].As<std::string>());
  suite.generate_timeout_s = root.Get<double>("generate_timeout_s", suite.generate_timeout_s);
  if (!(suite.generate_timeout_s >= 0.0)) root["generate_timeout_s"].Fail("must be >= 0 (0 = no limit)");

  const ConfigNode defaults = root["defaults"];
  defaults.ExpectMap();
  defaults.ExpectKeys({"repeat", "timeout_s", "tolerance", "eval_args"});
  Tolerance default_tolerance;
  if (defaults.Has("tolerance")) default_tolerance = ParseTolerance(defaults["tolerance"], default_tolerance);
  const int default_repeat = defaults.Get<int>("repeat", 1);
  const double default_timeout = defaults.Get<double>("timeout_s", 1800.0);
  const std::vector<std::string> default_eval_args =
      defaults.Has("eval_args") ? StringList(defaults["eval_args"]) : std::vector<std::string>{};

  std::map<std::string, DatasetSpec> datasets;
  const ConfigNode dataset_nodes = root["datasets"];
  dataset_nodes.ExpectMap();
  for (const std::string& key : dataset_nodes.Keys()) datasets[key] = ParseDataset(dataset_nodes[key]);

  const ConfigNode scenarios = root["scenarios"];
  if (!scenarios.IsSequence() || scenarios.size() == 0)
    scenarios.Fail("expected a non-empty list of scenarios");
  std::set<std::string> names;
  for (size_t i = 0; i < scenarios.size(); ++i) {
    const ConfigNode node = scenarios[i];
    node.ExpectMap();
    node.ExpectKeys({"name", "dataset", "system", "metrics", "repeat", "timeout_s", "tolerance"});
    Scenario s;
    s.name = node.Require<std::string>("name");
    if (!ValidName(s.name)) node["name"].Fail("'" + s.name + "': use letters, digits, '.', '_' and '-' only");
    if (!names.insert(s.name).second) node["name"].Fail("duplicate scenario name '" + s.name + "'");
    s.system = ParseSystem(node["system"], raw["scenarios"][i]["system"], default_eval_args);
    if (node.Has("dataset")) {
      const ConfigNode d = node["dataset"];
      if (d.IsMap()) {
        s.dataset = ParseDataset(d);
      } else {
        const std::string ref = d.As<std::string>();
        auto it = datasets.find(ref);
        if (it == datasets.end()) d.Fail("no dataset '" + ref + "' under datasets:");
        s.dataset = it->second;
      }
      if (s.system.type == SystemType::kExplore)
        d.Fail("an explore scenario makes its own world: no dataset");
    } else if (s.system.type != SystemType::kExplore) {
      node.Fail("missing required key 'dataset' (a name under datasets: or {config, seed, frames})");
    }
    s.repeat = node.Get<int>("repeat", default_repeat);
    if (s.repeat < 1 || s.repeat > 100) node["repeat"].Fail("must be in 1..100");
    s.timeout_s = node.Get<double>("timeout_s", default_timeout);
    if (!(s.timeout_s >= 0.0)) node["timeout_s"].Fail("must be >= 0 (0 = no limit)");
    const Tolerance tolerance =
        node.Has("tolerance") ? ParseTolerance(node["tolerance"], default_tolerance) : default_tolerance;
    const ConfigNode metrics = node["metrics"];
    if (!metrics.IsMap() || metrics.size() == 0) {
      metrics.Fail("expected a map of metrics to check, e.g. 'ate.rmse: {max: 0.05}'");
    }
    for (const std::string& key : metrics.Keys()) {
      s.metrics.push_back(ParseMetric(key, metrics[key], s.system.type, tolerance));
    }
    suite.scenarios.push_back(std::move(s));
  }
  return suite;
}

}  // namespace simslam
