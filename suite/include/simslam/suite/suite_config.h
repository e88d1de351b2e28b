// The suite file of `simslam suite` (docs/suite.md): scenarios, each a
// dataset spec, a system to run, the metrics to check with thresholds, and
// the tolerances a baseline comparison allows. Parsed strictly: an unknown
// key or a bad threshold is an InputError naming file:line and key.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace simslam {

// A dataset made by `simslam generate CONFIG --seed S --frames F`, generated
// once and kept in the cache (dataset_cache.h).
struct DatasetSpec {
  std::string config_path;  // generate config, resolved against the suite file's folder
  uint64_t seed = 1;        // --seed: scene, trajectory and noise alike
  int frames = 0;           // --frames: first N frames of every sequence; 0 = the config's all
  std::string sequence;     // sub-folder scored, e.g. "first" of a pair; empty = the dataset itself
};

enum class SystemType { kSlam, kExplore, kCommand };

struct SystemSpec {
  SystemType type = SystemType::kSlam;
  // slam: --depth gt|sensor|mono; explore: unused.
  std::string depth = "gt";
  // slam: SLAM parameters (--config); explore: the explore config (required).
  std::string config_path;
  // slam: YAML text of the SLAM parameters the run uses when the suite gives
  // inline `options` (merged over `config`); empty = pass `config` as is.
  std::string slam_config_yaml;
  // Extra arguments appended to `simslam slam` / `simslam explore`.
  std::vector<std::string> args;
  // explore: --seed, --steps, --pose, --policy when set.
  std::optional<uint64_t> seed;
  std::optional<int> steps;
  std::string pose, policy;
  // command: a /bin/sh command template with {sequence} {out} {calibration}
  // {associations} {simslam} placeholders, run with {out} as working folder.
  std::string command;
  // command: the TUM trajectory it writes, relative to {out} (copied to
  // trajectory.txt for `eval run`), and the optional PLY map (to map.ply).
  std::string trajectory = "trajectory.txt";
  std::string map;
  // slam, command: extra arguments of `simslam eval run` (e.g. --visibility fov).
  std::vector<std::string> eval_args;
};

// How far a metric may move from its baseline before it counts as a change:
// allowed = max(abs, rel * |baseline|).
struct Tolerance {
  double abs = 0.0;  // in the metric's unit
  double rel = 0.1;  // fraction of the baseline value
};

enum class Better { kLower, kHigher };

struct MetricCheck {
  std::string key;                 // dotted path into metrics.json ("ate.rmse"), or "wall_s"
  std::optional<double> min, max;  // absolute thresholds on the (mean) value
  Better better = Better::kLower;  // direction of an improvement; from min/max when not given
  Tolerance tolerance;             // the suite's default unless the metric overrides it
};

struct Scenario {
  std::string name;                    // [A-Za-z0-9._-]+, unique: the run folder's name
  std::optional<DatasetSpec> dataset;  // required unless the system is explore
  SystemSpec system;
  std::vector<MetricCheck> metrics;
  int repeat = 1;           // runs; the checks use the mean, the spread is reported
  double timeout_s = 1800;  // per run (system + eval); 0 = none
};

struct Suite {
  std::string name;       // `name:` or the file's stem
  std::string file;       // the suite file as given
  std::string cache_dir;  // `cache:` resolved against the suite file; empty = not set
  double generate_timeout_s = 1800;
  std::vector<Scenario> scenarios;
};

// Parses and checks a suite file; InputError "file:line: key: problem".
Suite LoadSuite(const std::string& path);

// The keys `simslam eval run`'s metrics.json (kind run) and `simslam
// explore`'s metrics.json hold at the top level, and "wall_s": a metric key's
// first component must be one of them for that system.
bool IsKnownMetricKey(SystemType type, const std::string& key, std::string* why);

}  // namespace simslam
