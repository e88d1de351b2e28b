// `simslam preview DATASET --out sheet.png | --mp4 video.mp4`: RGB beside
// colour-mapped depth, as a contact sheet or a video.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "simslam/dataset/preview.h"

namespace simslam::cli {

void RegisterPreviewCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "preview",
      "Contact sheet (PNG) or video (MP4) of a dataset's RGB and colour-mapped depth (docs/datasets.md)");
  struct Args {
    std::string dataset;
    PreviewOptions options;
  };
  auto args = std::make_shared<Args>();
  PreviewOptions& o = args->options;
  cmd->add_option("dataset", args->dataset, "sequence or pair folder")->required();
  cmd->add_option("--out,-o", o.png, "contact sheet PNG");
  cmd->add_option("--mp4", o.mp4, "video of every frame (OpenCV VideoWriter)");
  cmd->add_option("--tiles", o.tiles, "frames on the sheet per sequence, evenly spaced")
      ->capture_default_str();
  cmd->add_option("--columns", o.columns, "tiles per row")->capture_default_str();
  cmd->add_option("--tile-width", o.tile_width, "width of each half (RGB, depth) in pixels")
      ->capture_default_str();
  cmd->add_option("--max-depth", o.max_depth_m,
                  "far end of the depth colour map in metres (0 = the largest depth)")
      ->capture_default_str();
  cmd->add_option("--fourcc", o.fourcc, "video codec")->capture_default_str();
  cmd->callback([args] {
    const PreviewSummary s = WritePreview(args->dataset, args->options);
    if (!args->options.png.empty())
      std::printf("%s: %dx%d contact sheet, depth 0-%.2f m\n", args->options.png.c_str(), s.sheet_width,
                  s.sheet_height, s.max_depth_m);
    if (!args->options.mp4.empty())
      std::printf("%s: %d frames %dx%d at %.3g fps\n", args->options.mp4.c_str(), s.video_frames,
                  s.video_width, s.video_height, s.video_fps);
  });
}

}  // namespace simslam::cli
