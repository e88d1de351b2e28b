// `simslam preview DATASET`: a contact sheet (PNG) or a video (OpenCV's
// VideoWriter) of a dataset's RGB beside its colour-mapped depth.
#pragma once

#include <string>

namespace simslam {

struct PreviewOptions {
  std::string png;  // contact sheet path ("" = none)
  std::string mp4;  // video path ("" = none); at least one of the two
  int tiles = 12;   // frames on the sheet, evenly spaced over each sequence
  int columns = 3;  // tiles per row (a tile is RGB | depth)
  // Tile width of each half in pixels; frames are scaled to it keeping their
  // aspect (320: a 640x480 dataset's sheet stays ~2000 px wide).
  int tile_width = 320;
  // Depth colour map range: 0 m (near, dark blue) to this (far, red);
  // farther and missing depth are black. 0 = the dataset's largest depth.
  double max_depth_m = 0.0;
  // The video's codec: 'mp4v' (MPEG-4 part 2) is what Debian's OpenCV writes
  // through FFmpeg without extra packages.
  std::string fourcc = "mp4v";
  bool IsValid(std::string* why) const;
};

struct PreviewSummary {
  int sheet_width = 0, sheet_height = 0;  // the PNG's size
  int video_frames = 0, video_width = 0, video_height = 0;
  double video_fps = 0.0;
  double max_depth_m = 0.0;  // the colour map's far end
};

PreviewSummary WritePreview(const std::string& dataset_dir, const PreviewOptions& options);

}  // namespace simslam
