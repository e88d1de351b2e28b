// `simslam generate`: config -> TUM RGB-D dataset(s) with exact ground truth,
// rendered and encoded in parallel, atomic per file, resumable, shardable
// across processes and merged back byte for byte (docs/generate.md).
#pragma once

#include <string>
#include <vector>

#include "simslam/sim/generate_config.h"

namespace simslam {

struct GenerateOptions {
  std::string out_dir;  // the dataset (or pair / set-of-pairs) folder
  int shard_index = 0;  // --shard i/N: render frames with index % N == i of every sequence, finalize nothing
  int shard_count = 1;
  bool merge = false;   // --merge: assemble finished shards (all frames must be on disk) into the dataset
  bool resume = false;  // --resume: keep verified frames of an interrupted or complete run, render the rest
  bool force = false;   // --force: write into a folder that holds something else, replacing simslam's outputs
  bool progress = true;  // progress bar on stderr (a line per 10 % when stderr is not a terminal)
  // Test hook: behave as if killed after this many frames were committed by
  // this process (no finalization; status kStopped). 0 = never.
  int stop_after_frames = 0;

  bool IsValid(std::string* why) const;
};

// Parses "i/N" (0 <= i < N); InputError "--shard: ..." otherwise.
void ParseShard(const std::string& text, int* index, int* count);

struct PairSummary {
  std::string dir;
  double iou = 0.0;           // observed floor cells (at pair.iou_resolution) of the two GT clouds
  double iou_estimate = 0.0;  // the ray-cast estimate the pair was chosen by
  bool in_range = false;      // iou within [iou_min, iou_max]
  int attempt = 0;            // which candidate was taken (0-based)
};

struct GenerateSummary {
  enum class Status { kComplete, kShardDone, kStopped };
  Status status = Status::kComplete;
  int sequences = 0;        // sequences written or checked
  int frames_total = 0;     // frames of all sequences
  int frames_rendered = 0;  // rendered by this process
  int frames_reused = 0;    // found complete and verified on disk
  size_t gt_points = 0;     // points of all gt_cloud.ply files
  std::vector<PairSummary> pairs;
  // Seconds; render, sensor and write sum over threads (they overlap).
  double render_s = 0.0;
  double sensor_s = 0.0;
  double write_s = 0.0;     // PNG/EXR encoding, writing, hashing, per-frame markers
  double pipeline_s = 0.0;  // wall time in the render -> write pipeline (its frames / this = throughput)
  double finalize_s = 0.0;  // GT cloud, grid, surface samples, text files, scene.ply, manifest
  double wall_s = 0.0;
};

// Runs the whole thing; InputError for bad input, refused folders, full disks.
GenerateSummary Generate(const GenerateConfig& config, const GenerateOptions& options);

}  // namespace simslam
