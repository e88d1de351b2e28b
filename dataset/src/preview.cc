// Contact sheet and video of a dataset (see preview.h).
#include "simslam/dataset/preview.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "simslam/core/cv_view.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/tum.h"
#include "simslam/dataset/dataset_reader.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

constexpr int kLabelHeight = 18;  // px strip above each tile for the stamp

cv::Mat ToBgr(const ImageRgb8& rgb) {
  cv::Mat bgr;
  cv::cvtColor(CvView(rgb), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// Turbo colour map over [0, max_depth]; no measurement and beyond: black.
cv::Mat ColourDepth(const ImageF32& depth, double max_depth) {
  cv::Mat grey(depth.height, depth.width, CV_8UC1);
  cv::Mat valid(depth.height, depth.width, CV_8UC1);
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.data[static_cast<size_t>(y) * depth.width + x];
      const bool ok = d > 0.0f && d <= max_depth;
      valid.at<uint8_t>(y, x) = ok ? 255 : 0;
      grey.at<uint8_t>(y, x) = ok ? static_cast<uint8_t>(std::lround(255.0 * d / max_depth)) : 0;
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  cv::Mat out = cv::Mat::zeros(colour.size(), colour.type());
  colour.copyTo(out, valid);
  return out;
}

// RGB | depth, scaled to `width` per half.
cv::Mat Tile(const DatasetFrame& frame, double depth_scale, double max_depth, int width) {
  const cv::Mat rgb = ToBgr(ReadImageRgb8(frame.rgb_path));
  const cv::Mat depth = ColourDepth(DecodeDepth(ReadImageU16(frame.depth_path), depth_scale), max_depth);
  const int height =
      std::max(1, static_cast<int>(std::lround(static_cast<double>(width) * rgb.rows / rgb.cols)));
  cv::Mat a, b, tile;
  cv::resize(rgb, a, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  cv::resize(depth, b, cv::Size(width, height), 0, 0, cv::INTER_NEAREST);
  cv::hconcat(a, b, tile);
  return tile;
}

double LargestDepth(const Dataset& dataset) {
  // From a few frames per sequence: the colour map needs a range, not a maximum to the millimetre.
  double largest = 0.0;
  for (const DatasetSequence& seq : dataset.sequences) {
    const size_t step = std::max<size_t>(1, seq.frames.size() / 8);
    for (size_t i = 0; i < seq.frames.size(); i += step) {
      const ImageF32 d = DecodeDepth(ReadImageU16(seq.frames[i].depth_path), seq.calibration.depth_scale);
      for (float v : d.data) largest = std::max(largest, static_cast<double>(v));
    }
  }
  return largest > 0.0 ? largest : 1.0;
}

}  // namespace

bool PreviewOptions::IsValid(std::string* why) const {
  if (png.empty() && mp4.empty()) {
    *why = "give --out SHEET.png and/or --mp4 VIDEO.mp4";
    return false;
  }
  if (tiles < 1 || tiles > 400) {
    *why = "--tiles: must be in [1, 400]";
    return false;
  }
  if (columns < 1 || columns > 20) {
    *why = "--columns: must be in [1, 20]";
    return false;
  }
  if (tile_width < 16 || tile_width > 4096) {
    *why = "--tile-width: must be in [16, 4096] px";
    return false;
  }
  if (!(max_depth_m >= 0.0) || max_depth_m > 1000.0) {
    *why = "--max-depth: must be in [0, 1000] m (0 = the dataset's largest depth)";
    return false;
  }
  if (fourcc.size() != 4) {
    *why = "--fourcc: four characters (mp4v)";
    return false;
  }
  return true;
}

PreviewSummary WritePreview(const std::string& dataset_dir, const PreviewOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const Dataset dataset = ReadDataset(dataset_dir);
  PreviewSummary summary;
  summary.max_depth_m = options.max_depth_m > 0.0 ? options.max_depth_m : LargestDepth(dataset);
  if (!options.png.empty()) {
    std::vector<cv::Mat> rows;
    for (const DatasetSequence& seq : dataset.sequences) {
      const size_t n = seq.frames.size();
      const size_t count = std::min<size_t>(options.tiles, n);
      std::vector<cv::Mat> tiles;
      for (size_t k = 0; k < count; ++k) {
        const DatasetFrame& frame = seq.frames[count == 1 ? 0 : k * (n - 1) / (count - 1)];
        cv::Mat tile = Tile(frame, seq.calibration.depth_scale, summary.max_depth_m, options.tile_width);
        cv::Mat labelled(tile.rows + kLabelHeight, tile.cols, CV_8UC3, cv::Scalar(32, 32, 32));
        tile.copyTo(labelled(cv::Rect(0, kLabelHeight, tile.cols, tile.rows)));
        const std::string label =
            (dataset.is_pair ? seq.name + " " : std::string()) + FormatStamp(frame.t_ns) + " s";
        cv::putText(labelled, label, cv::Point(4, kLabelHeight - 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                    cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
        tiles.push_back(labelled);
      }
      const cv::Mat blank = cv::Mat::zeros(tiles.front().size(), CV_8UC3);
      for (size_t start = 0; start < tiles.size(); start += options.columns) {
        std::vector<cv::Mat> row;
        for (int c = 0; c < options.columns; ++c)
          row.push_back(start + c < tiles.size() ? tiles[start + c] : blank);
        cv::Mat joined;
        cv::hconcat(row, joined);
        rows.push_back(joined);
      }
    }
    cv::Mat sheet;
    cv::vconcat(rows, sheet);
    std::vector<uchar> png;
    if (!cv::imencode(".png", sheet, png)) throw InputError(options.png + ": PNG encoding failed");
    WriteFileAtomic(options.png, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    summary.sheet_width = sheet.cols;
    summary.sheet_height = sheet.rows;
  }
  if (!options.mp4.empty()) {
    const DatasetSequence& first = dataset.sequences.front();
    const double span = NsToSeconds(first.frames.back().t_ns - first.frames.front().t_ns);
    const double fps = first.frames.size() > 1 && span > 0.0 ? (first.frames.size() - 1) / span : 10.0;
    EnsureParentDirectory(options.mp4);
    const std::string temp = TempPathFor(options.mp4);
    cv::VideoWriter writer;
    cv::Size size;
    for (const DatasetSequence& seq : dataset.sequences) {
      for (const DatasetFrame& frame : seq.frames) {
        cv::Mat tile = Tile(frame, seq.calibration.depth_scale, summary.max_depth_m, options.tile_width);
        if (!writer.isOpened()) {
          // Even sizes: MPEG-4 encoders want them.
          size = cv::Size(tile.cols & ~1, tile.rows & ~1);
          const std::string& f = options.fourcc;
          if (!writer.open(temp, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]), fps, size)) {
            throw InputError(options.mp4 + ": OpenCV cannot write a '" + f +
                             "' video here (its FFmpeg backend missing?); use --out for a PNG sheet");
          }
        }
        writer.write(tile(cv::Rect(0, 0, size.width, size.height)));
        ++summary.video_frames;
      }
    }
    writer.release();
    CommitTempFile(temp, options.mp4);
    summary.video_width = size.width;
    summary.video_height = size.height;
    summary.video_fps = fps;
  }
  return summary;
}

}  // namespace simslam
