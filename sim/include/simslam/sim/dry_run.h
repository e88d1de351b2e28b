// `simslam generate CONFIG --dry-run`: the scene(s), trajectories and pair
// choices generate would make, without rendering the dataset: a top-down
// plan image per set (rooms, obstacles, paths with start, end and loop
// joins, a pair's overlap) and a text summary with estimates of the disk
// size and render time from a few sample frames (docs/generate.md).
#pragma once

#include <string>
#include <vector>

#include "simslam/sim/generate_config.h"

namespace simslam {

struct DryRunOptions {
  std::string plan_dir;  // plan images and plan.txt go here (created)
  // Longest side of the map in a plan image, px: a 10 m flat at ~90 px/m
  // shows 0.3 m furniture and door gaps; bigger scenes scale down to it.
  int map_px = 900;
  // Renders that measure the per-pixel cost (after one untimed warm-up):
  // enough to average over views, few enough to stay within seconds.
  int sample_frames = 3;
  // Sample renders are scaled down to at most this many pixels; time and
  // bytes are then scaled up by the pixel count (cost per pixel).
  int sample_max_pixels = 320 * 240;

  bool IsValid(std::string* why) const;
};

struct DryRunSequence {
  std::string name;  // "first", "second", or "trajectory"
  int frames = 0;
  int planned_frames = 0;  // before --frames cut it
  double length_m = 0.0;
  double duration_s = 0.0;
  std::vector<std::string> rooms_visited;  // tours
  int loop_joins = 0;                      // places the path returns to (see dry_run.cc)
  bool closes_loop = false;                // ends where it started
};

struct DryRunSet {
  std::string name;  // "" for a single dataset, "set_000", ...
  std::string scene_name;
  std::vector<Room> rooms;
  double floor_area_m2 = 0.0;
  std::vector<DryRunSequence> sequences;
  double iou_estimate = -1.0;  // pairs only
  int attempt = -1;            // pairs: the candidate taken
  std::vector<std::string> cut_notes;
  std::string image_path;
  int image_width = 0, image_height = 0;
};

struct DryRunSummary {
  std::vector<DryRunSet> sets;
  int frames_total = 0;
  // Estimates from the sample renders of the first set (see DryRun).
  double bytes_per_frame = 0.0;
  double scene_ply_bytes = 0.0;     // per sequence
  double disk_bytes = 0.0;          // all frames + scene.ply files (GT clouds and grids not counted)
  double render_s_per_frame = 0.0;  // at full size, this machine, the renderer's threads
  double sensor_s_per_frame = 0.0;  // depth and RGB sensor models, one thread (spread like encoding)
  double encode_s_per_frame = 0.0;  // one thread; the pipeline spreads it over the others
  double time_s = 0.0;              // estimated wall time of the render -> write pipeline
  int sample_frames = 0;            // rendered (after a warm-up) at sample_width x sample_height
  int sample_width = 0, sample_height = 0;
  int renders_per_frame = 1;  // motion blur / rolling shutter renders per frame
  int threads = 1;
  double plan_s = 0.0;  // wall time of the dry run itself
  std::string text;     // the summary as printed and written to plan.txt
};

// Plans every set (in parallel), draws its image, renders the sample frames
// and writes plan.txt. InputError for bad input, as generate would give.
DryRunSummary DryRun(const GenerateConfig& config, const DryRunOptions& options);

}  // namespace simslam
