// Running a suite (run_suite.h): datasets first (from the cache or generated
// once), then every run of every scenario through the backend, then the
// metric checks. Each run's folder is removed and rebuilt before it starts.
#include "simslam/suite/run_suite.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/suite/dataset_cache.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kMarker = ".simslam-suite";  // marks a folder as a suite's output

std::string Abs(const std::string& path) { return fs::absolute(path).lexically_normal().string(); }

std::string Relative(const std::string& path, const std::string& base) {
  return fs::path(path).lexically_relative(base).string();
}

std::string DefaultCacheDir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::string(xdg) + "/simslam/datasets";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::string(home) + "/.cache/simslam/datasets";
  return "";
}

std::string SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the simslam binary (/proc/self/exe): " + ec.message());
  return self.string();
}

// Single-quoted for /bin/sh unless it is made of plainly safe characters.
std::string ShellQuote(const std::string& s) {
  bool safe = !s.empty();
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) &&
        std::string_view("/._-+=:,@%").find(c) == std::string_view::npos) {
      safe = false;
    }
  }
  if (safe) return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string Expand(std::string text, const std::map<std::string, std::string>& values) {
  for (const auto& [name, value] : values) {
    const std::string token = "{" + name + "}";
    const std::string quoted = ShellQuote(value);
    for (size_t pos = text.find(token); pos != std::string::npos;
         pos = text.find(token, pos + quoted.size())) {
      text.replace(pos, token.size(), quoted);
    }
  }
  return text;
}

// The last non-empty line of a log, so a failure says what the child said.
std::string LastLogLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos && line.rfind("$ ", 0) != 0) last = line;
  }
  if (last.size() > 300) last = last.substr(0, 300) + "...";
  return last;
}

void PrepareOutDir(const std::string& out_dir, bool force) {
  std::error_code ec;
  if (fs::exists(out_dir) && !fs::is_directory(out_dir))
    throw InputError(out_dir + ": exists and is not a folder");
  if (fs::is_directory(out_dir) && !fs::is_empty(out_dir) && !fs::exists(fs::path(out_dir) / kMarker) &&
      !force) {
    throw InputError(out_dir + ": not empty and not a suite's output folder (pass --force to write into it)");
  }
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir + ": cannot create: " + ec.message());
  // Reports of an earlier run must not stand beside this run's folders.
  for (const char* old : {"summary.json", "junit.xml", "index.html"}) fs::remove(fs::path(out_dir) / old, ec);
  WriteFileAtomic((fs::path(out_dir) / kMarker).string(), "simslam suite output folder\n");
}

struct RunPlan {
  size_t scenario;
  int repeat;  // 1-based
  std::string dir, run_dir, report_dir, metrics_json, report_html;
};

Job MakeRunJob(const Scenario& s, const RunPlan& plan, const std::string& simslam,
               const std::string& sequence) {
  Job job;
  job.name = s.name + "#" + std::to_string(plan.repeat);
  job.work_dir = plan.run_dir;
  job.log_path = plan.dir + "/log.txt";
  job.timeout_s = s.timeout_s;
  const SystemSpec& sys = s.system;
  auto eval = [&] {
    std::vector<std::string> e = {simslam, "eval", "run", sequence, plan.run_dir, "--out", plan.report_dir};
    e.insert(e.end(), sys.eval_args.begin(), sys.eval_args.end());
    return e;
  };
  switch (sys.type) {
    case SystemType::kSlam: {
      std::vector<std::string> c = {simslam,   "slam",    sequence,  "--out",  plan.run_dir,
                                    "--depth", sys.depth, "--quiet", "--force"};
      if (!sys.slam_config_yaml.empty()) {
        const std::string config = plan.dir + "/slam_config.yaml";
        WriteFileAtomic(config, sys.slam_config_yaml);
        c.insert(c.end(), {"--config", config});
      } else if (!sys.config_path.empty()) {
        c.insert(c.end(), {"--config", Abs(sys.config_path)});
      }
      c.insert(c.end(), sys.args.begin(), sys.args.end());
      job.commands = {c, eval()};
      break;
    }
    case SystemType::kExplore: {
      std::vector<std::string> c = {simslam,   "explore", Abs(sys.config_path), "--out", plan.run_dir,
                                    "--quiet", "--force"};
      if (sys.seed) c.insert(c.end(), {"--seed", std::to_string(*sys.seed)});
      if (sys.steps) c.insert(c.end(), {"--steps", std::to_string(*sys.steps)});
      if (!sys.pose.empty()) c.insert(c.end(), {"--pose", sys.pose});
      if (!sys.policy.empty()) c.insert(c.end(), {"--policy", sys.policy});
      c.insert(c.end(), sys.args.begin(), sys.args.end());
      job.commands = {c};
      break;
    }
    case SystemType::kCommand: {
      const std::string line = Expand(sys.command, {{"sequence", sequence},
                                                    {"out", plan.run_dir},
                                                    {"calibration", sequence + "/calibration.yaml"},
                                                    {"associations", sequence + "/associations.txt"},
                                                    {"simslam", simslam}});
      job.commands = {{"/bin/sh", "-c", line}};
      if (sys.trajectory != "trajectory.txt") {
        job.commands.push_back(
            {"/bin/cp", "-f", plan.run_dir + "/" + sys.trajectory, plan.run_dir + "/trajectory.txt"});
      }
      if (!sys.map.empty() && sys.map != "map.ply") {
        job.commands.push_back({"/bin/cp", "-f", plan.run_dir + "/" + sys.map, plan.run_dir + "/map.ply"});
      }
      job.commands.push_back(eval());
      break;
    }
  }
  return job;
}

void Progress(bool enabled, const std::string& line) {
  if (enabled) std::fprintf(stderr, "%s\n", line.c_str());
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

SuiteResult RunSuite(const Suite& suite, const SuiteOptions& options) {
  const Clock::time_point start = Clock::now();
  SuiteResult result;
  result.name = suite.name;
  result.suite_file = suite.file;
  result.out_dir = Abs(options.out_dir);
  result.backend = options.backend;
  result.parallel = options.backend_options.parallel;
  result.baseline_path = options.baseline_path;

  std::vector<const Scenario*> scenarios;
  for (const std::string& name : options.only) {
    bool found = false;
    for (const Scenario& s : suite.scenarios) found = found || s.name == name;
    if (!found) throw InputError("--only: no scenario '" + name + "' in " + suite.file);
  }
  for (const Scenario& s : suite.scenarios) {
    if (options.only.empty() ||
        std::find(options.only.begin(), options.only.end(), s.name) != options.only.end()) {
      scenarios.push_back(&s);
    }
  }
  std::optional<Baseline> baseline;
  if (!options.baseline_path.empty()) baseline = LoadBaseline(options.baseline_path);
  std::string cache_dir = !options.cache_dir.empty() ? options.cache_dir : suite.cache_dir;
  if (cache_dir.empty()) cache_dir = DefaultCacheDir();
  if (cache_dir.empty()) cache_dir = result.out_dir + "/cache";
  cache_dir = Abs(cache_dir);
  const std::string simslam = options.simslam_path.empty() ? SelfPath() : Abs(options.simslam_path);
  std::unique_ptr<Backend> backend = CreateBackend(options.backend, options.backend_options);

  PrepareOutDir(result.out_dir, options.force);
  std::error_code ec;
  fs::create_directories(cache_dir, ec);
  if (ec) throw InputError(cache_dir + ": cannot create the dataset cache: " + ec.message());
  fs::create_directories(result.out_dir + "/datasets");

  // Datasets: each distinct spec once.
  std::map<std::string, const DatasetSpec*> needed;
  std::vector<std::string> keys(scenarios.size());
  for (size_t i = 0; i < scenarios.size(); ++i) {
    if (!scenarios[i]->dataset) continue;
    keys[i] = DatasetCacheKey(*scenarios[i]->dataset, options.version);
    needed.emplace(keys[i], &*scenarios[i]->dataset);
  }
  int runs_total = 0;
  for (const Scenario* s : scenarios) runs_total += s->repeat;
  Progress(options.progress, "suite " + suite.name + ": " + std::to_string(scenarios.size()) +
                                 " scenario(s), " + std::to_string(runs_total) + " run(s), " +
                                 std::to_string(needed.size()) + " dataset(s) in " + cache_dir +
                                 "; backend " + backend->Name() + " -j " +
                                 std::to_string(options.backend_options.parallel));
  std::map<std::string, std::string> dataset_error;  // key -> why it is missing
  std::set<std::string> generated;
  {
    std::map<int, std::string> pending;  // job id -> key
    for (const auto& [key, spec] : needed) {
      if (IsCached(cache_dir, key)) {
        ++result.datasets_cached;
        Progress(options.progress, "dataset " + key + ": cached");
        continue;
      }
      const std::string tmp = PendingDatasetDir(cache_dir, key);
      fs::remove_all(tmp, ec);
      Job job;
      job.name = "generate " + key;
      job.work_dir = cache_dir;
      job.log_path = result.out_dir + "/datasets/" + key + ".log";
      fs::remove(job.log_path, ec);
      job.timeout_s = suite.generate_timeout_s;
      std::vector<std::string> c = {simslam,  "generate", Abs(spec->config_path),     "--out",
                                    tmp,      "--seed",   std::to_string(spec->seed), "--quiet",
                                    "--force"};
      if (spec->frames > 0) c.insert(c.end(), {"--frames", std::to_string(spec->frames)});
      job.commands = {c};
      pending[backend->Submit(job)] = key;
      Progress(options.progress, "dataset " + key + ": generating");
    }
    while (!pending.empty()) {
      auto [id, r] = backend->WaitAny();
      const std::string key = pending.at(id);
      pending.erase(id);
      const std::string tmp = PendingDatasetDir(cache_dir, key);
      const std::string log = result.out_dir + "/datasets/" + key + ".log";
      if (r.ok) {
        fs::rename(tmp, CachedDatasetDir(cache_dir, key), ec);
        if (ec && !IsCached(cache_dir, key)) {
          dataset_error[key] = "cannot move the generated dataset into the cache: " + ec.message();
        }
        fs::remove_all(tmp, ec);  // another suite may have cached it meanwhile
        generated.insert(key);
        ++result.datasets_generated;
        Progress(options.progress, "dataset " + key + ": generated in " + Fixed(r.wall_s, 1) + " s");
      } else {
        fs::remove_all(tmp, ec);
        dataset_error[key] = "dataset generation failed (" + r.message + "): " + LastLogLine(log) + " [" +
                             Relative(log, result.out_dir) + "]";
        Progress(options.progress, "dataset " + key + ": FAILED: " + dataset_error[key]);
      }
    }
  }

  // Runs.
  result.scenarios.resize(scenarios.size());
  std::map<int, RunPlan> plans;
  int finished = 0;
  std::vector<std::vector<std::map<std::string, double>>> numbers(scenarios.size());
  for (size_t i = 0; i < scenarios.size(); ++i) {
    const Scenario& s = *scenarios[i];
    ScenarioResult& sr = result.scenarios[i];
    sr.name = s.name;
    sr.dataset_key = keys[i];
    sr.dataset_generated = generated.contains(keys[i]);
    sr.in_baseline = baseline && baseline->scenarios.contains(s.name);
    const std::string scenario_dir = result.out_dir + "/runs/" + s.name;
    fs::remove_all(scenario_dir, ec);
    std::string sequence;
    if (s.dataset) {
      if (dataset_error.contains(keys[i])) {
        sr.status = Outcome::kFailedToRun;
        sr.message = dataset_error[keys[i]];
        continue;
      }
      sequence = CachedDatasetDir(cache_dir, keys[i]);
      if (!s.dataset->sequence.empty()) sequence += "/" + s.dataset->sequence;
      if (!fs::is_regular_file(sequence + "/groundtruth.txt")) {
        sr.status = Outcome::kFailedToRun;
        sr.message = "dataset " + keys[i] + " has no sequence '" + s.dataset->sequence +
                     "' (no groundtruth.txt there; a pair has first/ and second/)";
        continue;
      }
    }
    for (int k = 1; k <= s.repeat; ++k) {
      RunPlan plan;
      plan.scenario = i;
      plan.repeat = k;
      plan.dir = scenario_dir + "/" + std::to_string(k);
      plan.run_dir = plan.dir + "/run";
      plan.report_dir = plan.dir + "/report";
      const bool explore = s.system.type == SystemType::kExplore;
      plan.metrics_json = (explore ? plan.run_dir : plan.report_dir) + "/metrics.json";
      plan.report_html = (explore ? plan.run_dir : plan.report_dir) + "/report.html";
      fs::create_directories(plan.run_dir);
      plans[backend->Submit(MakeRunJob(s, plan, simslam, sequence))] = plan;
    }
  }
  std::vector<std::vector<RunRecord>> records(scenarios.size());
  while (!plans.empty()) {
    auto [id, r] = backend->WaitAny();
    const RunPlan plan = plans.at(id);
    plans.erase(id);
    const Scenario& s = *scenarios[plan.scenario];
    RunRecord rec;
    rec.dir = Relative(plan.dir, result.out_dir);
    rec.log = Relative(plan.dir + "/log.txt", result.out_dir);
    if (fs::is_regular_file(plan.report_html)) rec.report_html = Relative(plan.report_html, result.out_dir);
    std::string line = "[" + std::to_string(++finished) + "/" + std::to_string(runs_total) + "] " + s.name +
                       " #" + std::to_string(plan.repeat) + ": ";
    if (r.ok) {
      try {
        const nlohmann::json doc = nlohmann::json::parse(ReadFileBytes(plan.metrics_json));
        std::map<std::string, double> flat = FlattenNumbers(doc);
        flat["wall_s"] = r.command_wall_s.empty() ? r.wall_s : r.command_wall_s[0];
        numbers[plan.scenario].push_back(std::move(flat));
        line += "done in " + Fixed(r.wall_s, 1) + " s";
      } catch (const std::exception& e) {
        r.ok = false;
        r.message = Relative(plan.metrics_json, result.out_dir) + ": cannot read metrics: " + e.what();
      }
    }
    if (!r.ok) {
      const std::string said = LastLogLine(plan.dir + "/log.txt");
      r.message += said.empty() ? "" : ": " + said;
      line += "FAILED to run: " + r.message;
    }
    Progress(options.progress, line);
    rec.job = std::move(r);
    records[plan.scenario].push_back(std::move(rec));
  }

  // Checks.
  for (size_t i = 0; i < scenarios.size(); ++i) {
    const Scenario& s = *scenarios[i];
    ScenarioResult& sr = result.scenarios[i];
    std::sort(records[i].begin(), records[i].end(),
              [](const RunRecord& a, const RunRecord& b) { return a.dir < b.dir; });
    sr.runs = std::move(records[i]);
    for (const RunRecord& rec : sr.runs) {
      sr.wall_s += rec.job.wall_s;
      if (!rec.job.ok && sr.status != Outcome::kFailedToRun) {
        sr.status = Outcome::kFailedToRun;
        sr.message = rec.dir + ": " + rec.job.message;
      }
    }
    // Every number every successful run reported, for the baseline.
    const auto& runs = numbers[i];
    if (!runs.empty()) {
      for (const auto& [key, unused] : runs[0]) {
        std::vector<double> values;
        for (const auto& run : runs) {
          if (auto it = run.find(key); it != run.end()) values.push_back(it->second);
        }
        if (values.size() == runs.size()) sr.all_numbers[key] = Summarize(values);
      }
    }
    for (const MetricCheck& check : s.metrics) {
      MetricResult m;
      m.check = check;
      if (auto it = sr.all_numbers.find(check.key); it != sr.all_numbers.end()) {
        m.present = true;
        m.value = it->second;
        std::optional<double> base;
        if (sr.in_baseline) {
          const auto& bs = baseline->scenarios.at(s.name);
          if (auto b = bs.find(check.key); b != bs.end()) base = b->second.mean;
        }
        m.verdict = CheckMetric(check, m.value.mean, base);
      } else {
        m.verdict.outcome = Outcome::kFailedToRun;
        m.verdict.message =
            runs.empty() ? "no run finished" : check.key + ": not a number in metrics.json (absent or null)";
      }
      if (static_cast<int>(m.verdict.outcome) > static_cast<int>(sr.status)) {
        sr.status = m.verdict.outcome;
        sr.message = m.verdict.message;
      }
      sr.metrics.push_back(std::move(m));
    }
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

int SuiteExitStatus(const SuiteResult& result) {
  for (const ScenarioResult& s : result.scenarios) {
    if (IsFailure(s.status)) return 1;
  }
  return 0;
}

Baseline MakeBaseline(const SuiteResult& result) {
  Baseline b;
  b.suite = result.name;
  b.version = SIMSLAM_VERSION;
  for (const ScenarioResult& s : result.scenarios) {
    if (s.status == Outcome::kFailedToRun || s.all_numbers.empty()) continue;
    b.scenarios[s.name] = s.all_numbers;
  }
  return b;
}

}  // namespace simslam
