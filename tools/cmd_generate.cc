// `simslam generate CONFIG.yaml --out DIR`: render a TUM RGB-D dataset (or a
// MAOMaps-like pair, or sets of them) with exact ground truth; with
// --dry-run, plan it (images, summary, estimates) without rendering.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/core/error.h"
#include "simslam/sim/dry_run.h"
#include "simslam/sim/generate.h"

namespace simslam::cli {

void RegisterGenerateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("generate",
                                 "Render a dataset (TUM RGB-D layout + GT cloud, grid, mesh) from a config");
  struct Args {
    std::string config;
    GenerateOptions options;
    ConfigOverrides overrides;
    std::string shard;
    bool quiet = false;
    bool dry_run = false;
    DryRunOptions dry;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("config", args->config, "generate config (configs/demo_pair.yaml, docs/generate.md)")
      ->required();
  cmd->add_option("--out,-o", args->options.out_dir, "output folder (required unless --dry-run)");
  auto* frames = cmd->add_option("--frames", args->overrides.max_frames,
                                 "keep only the first N >= 1 frames of every sequence (a cut tour says so)");
  cmd->add_option("--seed", args->overrides.seed, "seed of scene, trajectory and sensor noise alike");
  cmd->add_option("--shard", args->shard, "i/N: render frames with index % N == i only (then --merge)");
  cmd->add_flag("--merge", args->options.merge, "assemble the frames all shards wrote into the dataset");
  cmd->add_flag("--resume", args->options.resume,
                "keep verified frames of an interrupted run, render the rest");
  cmd->add_flag("--force", args->options.force,
                "write into a folder that holds something else or an old dataset");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress bar");
  cmd->add_flag("--dry-run", args->dry_run,
                "plan without rendering: a plan image per set (rooms, paths, loop joins, a pair's overlap) "
                "and plan.txt (lengths, frames, IoU, disk and time estimates) in --plan");
  cmd->add_option("--plan", args->dry.plan_dir,
                  "--dry-run output folder (default: <config name>.plan; not the dataset's --out, which must "
                  "stay empty for generate)");
  cmd->callback([args, frames] {
    if (frames->count() > 0 && args->overrides.max_frames < 1) {
      throw InputError("--frames: must be >= 1, got " + std::to_string(args->overrides.max_frames) +
                       " (leave it out for all frames)");
    }
    if (args->dry_run) {
      if (!args->shard.empty() || args->options.merge || args->options.resume || args->options.force) {
        throw InputError(
            "--dry-run: plans only; it cannot be combined with --shard, --merge, --resume or --force");
      }
      if (args->dry.plan_dir.empty())
        args->dry.plan_dir = std::filesystem::path(args->config).stem().string() + ".plan";
      const GenerateConfig config = LoadGenerateConfig(args->config, args->overrides);
      const DryRunSummary s = DryRun(config, args->dry);
      std::fputs(s.text.c_str(), stdout);
      std::printf("wrote %s/plan.txt and %zu plan image(s)\n", args->dry.plan_dir.c_str(), s.sets.size());
      return;
    }
    if (!args->dry.plan_dir.empty()) throw InputError("--plan: only with --dry-run");
    if (args->options.out_dir.empty()) throw InputError("--out: required (or --dry-run to plan only)");
    if (!args->shard.empty()) ParseShard(args->shard, &args->options.shard_index, &args->options.shard_count);
    args->options.progress = !args->quiet;
    const GenerateConfig config = LoadGenerateConfig(args->config, args->overrides);
    const GenerateSummary s = Generate(config, args->options);
    const char* what = s.status == GenerateSummary::Status::kShardDone ? "shard done" : "complete";
    std::printf("%s: %s, %d sequence(s), %d frames (%d rendered, %d verified on disk), %zu GT points\n",
                args->options.out_dir.c_str(), what, s.sequences, s.frames_total, s.frames_rendered,
                s.frames_reused, s.gt_points);
    for (const PairSummary& pair : s.pairs) {
      std::printf("pair %s: IoU %.3f (estimate %.3f, attempt %d)%s\n", pair.dir.c_str(), pair.iou,
                  pair.iou_estimate, pair.attempt, pair.in_range ? "" : " OUTSIDE the requested range");
    }
    if (s.frames_rendered > 0 && s.wall_s > 0.0) {
      std::printf(
          "%.1f s, %.1f fps; thread-seconds: render %.1f, sensor %.1f, encode+write %.1f; finalize %.1f s\n",
          s.wall_s, s.frames_rendered / s.wall_s, s.render_s, s.sensor_s, s.write_s, s.finalize_s);
    }
  });
}

}  // namespace simslam::cli
