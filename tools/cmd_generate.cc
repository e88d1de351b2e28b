// `simslam generate CONFIG.yaml --out DIR`: render a TUM RGB-D dataset (or a
// MAOMaps-like pair, or sets of them) with exact ground truth.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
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
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("config", args->config, "generate config (configs/demo_pair.yaml, docs/generate.md)")
      ->required();
  cmd->add_option("--out,-o", args->options.out_dir, "output folder")->required();
  cmd->add_option("--frames", args->overrides.max_frames, "keep only the first N frames of every sequence");
  cmd->add_option("--seed", args->overrides.seed, "seed of scene, trajectory and sensor noise alike");
  cmd->add_option("--shard", args->shard, "i/N: render frames with index % N == i only (then --merge)");
  cmd->add_flag("--merge", args->options.merge, "assemble the frames all shards wrote into the dataset");
  cmd->add_flag("--resume", args->options.resume,
                "keep verified frames of an interrupted run, render the rest");
  cmd->add_flag("--force", args->options.force,
                "write into a folder that holds something else or an old dataset");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress bar");
  cmd->callback([args] {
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
