// `simslam explore CONFIG --out RUN`: closed-loop exploration with the SLAM in
// the loop (or the oracle pose), scored against the ground truth; with
// --seeds, one run per scene seed and a table (docs/explore.md).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/sim/explore_loop.h"

namespace simslam::cli {

void RegisterExploreCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("explore",
                                 "Explore a scene in closed loop: render, SLAM, policy, motion; scored live "
                                 "against the ground truth (docs/explore.md)");
  struct Args {
    std::string config;
    ExploreRunOptions options;
    ExploreOverrides overrides;
    std::string policy, agent, pose, actions, seeds, depth, depth_model;
    int steps = 0;
    uint64_t seed = 0;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("config", args->config, "explore config (configs/explore/small_apartment.yaml)")
      ->required();
  cmd->add_option("--out,-o", args->options.out_dir,
                  "run folder (with --seeds: one seed_<s>/ per seed and the table)")
      ->required();
  auto* policy =
      cmd->add_option("--policy", args->policy, "frontier, random or external (default: the config's)");
  auto* agent =
      cmd->add_option("--agent", args->agent, "the external policy's command line (run by /bin/sh -c)");
  auto* pose = cmd->add_option("--pose", args->pose,
                               "slam (the SLAM's pose and grid) or oracle (true pose, GT-depth grid)");
  auto* steps = cmd->add_option("--steps", args->steps, "step budget (default: the config's, 1000)");
  auto* seed = cmd->add_option("--seed", args->seed, "run seed and procedural scene seed alike");
  auto* actions = cmd->add_option("--actions", args->actions,
                                  "discrete (0.25 m / 10 deg) or continuous (v/omega at 10 Hz)");
  auto* depth = cmd->add_option("--depth", args->depth,
                                "what the SLAM sees: gt, sensor (the config's sensor.depth model) or mono");
  auto* depth_model =
      cmd->add_option("--depth-model", args->depth_model,
                      "--depth mono: the ONNX depth network (depth/models/fastdepth_sim.onnx)");
  cmd->add_option("--seeds", args->seeds,
                  "batch: scene seeds, e.g. 100-109 or 1,5,7; writes table.md and table.json");
  cmd->add_flag("--record", args->options.record, "also write RUN/sequence, a TUM-layout dataset of the run");
  cmd->add_flag("--force", args->options.force, "write into a non-empty folder that is not an explore run");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress line");
  cmd->callback([args, policy, agent, pose, steps, seed, actions, depth, depth_model] {
    ExploreOverrides& o = args->overrides;
    if (*policy) o.policy = args->policy;
    if (*agent) o.agent = args->agent;
    if (*pose) o.pose = args->pose;
    if (*steps) o.steps = args->steps;
    if (*seed) o.seed = args->seed;
    if (*actions) o.actions = args->actions;
    if (*depth) o.depth = args->depth;
    if (*depth_model) o.depth_model = args->depth_model;
    args->options.progress = !args->quiet;
    const ExploreConfig config = LoadExploreConfig(args->config, o);
    const auto print = [&](const std::string& dir, const ExploreSummary& s) {
      std::printf("%s: %d steps (%s), coverage %.1f %% of %.1f m2, %d collision(s), path %.1f m", dir.c_str(),
                  s.steps, s.reason.c_str(), 100.0 * s.coverage, s.explorable_m2, s.collisions,
                  s.path_length_m);
      if (config.pose == PoseSource::kSlam) std::printf(", ATE %.3f m", s.ate_rmse_m);
      std::printf(", grid IoU %.3f; %.1f steps/s\n", s.grid_iou, s.steps_per_s);
    };
    if (!args->seeds.empty()) {
      if (*seed) throw InputError("--seeds: give --seed or --seeds, not both");
      const ExploreBatchSummary batch = RunExploreBatch(config, ParseSeedList(args->seeds), args->options);
      for (size_t i = 0; i < batch.runs.size(); ++i) {
        print(args->options.out_dir + "/seed_" + std::to_string(batch.seeds[i]), batch.runs[i]);
      }
      std::printf("table: %s/table.md\n", args->options.out_dir.c_str());
      return;
    }
    print(args->options.out_dir, RunExplore(config, args->options));
  });
}

}  // namespace simslam::cli
