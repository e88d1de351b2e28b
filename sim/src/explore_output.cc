// Coverage plot, top-down image and report of an exploration run (see
// explore_output.h). Drawn with OpenCV's primitives into memory, written
// through core's image encoder, so the bytes depend on the run only.
#include "explore_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"

namespace simslam::sim_internal {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(150, 150, 150), kLight(225, 225, 225);
// BGR colours.
const cv::Scalar kBlue(200, 90, 20), kRed(40, 40, 220), kGreen(60, 160, 60), kOrange(0, 140, 255);

void WritePng(const std::string& path, const cv::Mat& bgr) {
  ImageRgb8 image(bgr.cols, bgr.rows, 3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = row[x][2 - c];
    }
  }
  WriteFileAtomic(path, EncodeImage(path, image));
}

void Text(cv::Mat* image, const std::string& text, cv::Point at, double size = 0.4,
          const cv::Scalar& color = kBlack) {
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, size, color, 1, cv::LINE_AA);
}

// A "nice" tick spacing (1, 2 or 5 x 10^k) giving about `count` ticks over span.
double TickStep(double span, int count) {
  const double raw = span / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * magnitude >= raw) return m * magnitude;
  }
  return 10.0 * magnitude;
}

const char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string Base64(const std::string& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 2]);
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kBase64[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kBase64[v & 63] : '=';
  }
  return out;
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string CoverageCsv(const std::vector<CoverageRow>& rows) {
  std::string csv = "step,t_s,coverage_m2,coverage_pct,collisions,path_m\n";
  char line[160];
  for (const CoverageRow& r : rows) {
    std::snprintf(line, sizeof line, "%d,%.3f,%.4f,%.3f,%d,%.4f\n", r.step, r.t_s, r.coverage_m2,
                  100.0 * r.coverage, r.collisions, r.path_m);
    csv += line;
  }
  return csv;
}

void WriteCoveragePlot(const std::string& path, const std::vector<CoverageRow>& rows) {
  constexpr int kWidth = 640, kHeight = 400, kLeft = 60, kRight = 20, kTop = 30, kBottom = 50;
  cv::Mat image(kHeight, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  const int plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  const int max_step = std::max(1, rows.empty() ? 1 : rows.back().step);
  const auto px = [&](double step, double pct) {
    return cv::Point(kLeft + static_cast<int>(std::lround(step / max_step * plot_w)),
                     kTop + plot_h - static_cast<int>(std::lround(pct / 100.0 * plot_h)));
  };
  // Grid lines and ticks.
  const double x_step = TickStep(max_step, 8);
  for (double s = 0.0; s <= max_step + 1e-9; s += x_step) {
    cv::line(image, px(s, 0), px(s, 100), kLight);
    cv::line(image, px(s, 0), px(s, 0) + cv::Point(0, 5), kBlack);
    char label[32];
    std::snprintf(label, sizeof label, "%g", s);
    Text(&image, label, px(s, 0) + cv::Point(-10, 20));
  }
  for (int pct = 0; pct <= 100; pct += 10) {
    cv::line(image, px(0, pct), px(max_step, pct), kLight);
    cv::line(image, px(0, pct), px(0, pct) - cv::Point(5, 0), kBlack);
    Text(&image, std::to_string(pct), px(0, pct) + cv::Point(-35, 5));
  }
  for (const int mark : {50, 90}) cv::line(image, px(0, mark), px(max_step, mark), kGrey, 1);
  cv::rectangle(image, px(0, 100), px(max_step, 0), kBlack);
  std::vector<cv::Point> curve;
  for (const CoverageRow& r : rows) curve.push_back(px(r.step, 100.0 * r.coverage));
  if (curve.size() >= 2) cv::polylines(image, curve, false, kBlue, 2, cv::LINE_AA);
  Text(&image, "step", cv::Point(kLeft + plot_w / 2 - 15, kHeight - 12), 0.5);
  Text(&image, "coverage of the explorable area (%)", cv::Point(kLeft, kTop - 10), 0.5);
  WritePng(path, image);
}

void WriteTopDown(const std::string& path, const TopDownLayers& layers, int scale) {
  SIMSLAM_CHECK(layers.gt != nullptr && layers.explorable != nullptr && layers.seen != nullptr);
  const OccupancyGrid& grid = *layers.gt;
  cv::Mat image(grid.height * scale, grid.width * scale, CV_8UC3);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const size_t i = static_cast<size_t>(y) * grid.width + x;
      cv::Scalar color = kGrey;
      if (grid.cells[i] == OccupancyGrid::kOccupied) color = cv::Scalar(40, 40, 40);
      if (grid.cells[i] == OccupancyGrid::kFree) color = cv::Scalar(235, 235, 235);
      if ((*layers.explorable)[i])
        color = (*layers.seen)[i] ? cv::Scalar(150, 220, 150) : cv::Scalar(250, 250, 250);
      const int row = grid.height - 1 - y;  // north up
      cv::rectangle(image, cv::Rect(x * scale, row * scale, scale, scale), color, cv::FILLED);
    }
  }
  const auto to_px = [&](const Eigen::Vector2d& p_world) {
    const Eigen::Vector2d c = (p_world - grid.origin.head<2>()) / grid.resolution * scale;
    return cv::Point(static_cast<int>(std::lround(c.x())),
                     grid.height * scale - static_cast<int>(std::lround(c.y())));
  };
  for (const auto& frontier : layers.frontiers) {
    for (const Eigen::Vector2d& c : frontier)
      cv::circle(image, to_px(c), std::max(1, scale / 2), kOrange, cv::FILLED);
  }
  const auto draw = [&](const std::vector<Eigen::Vector2d>& path_xy, const cv::Scalar& color) {
    std::vector<cv::Point> points;
    for (const Eigen::Vector2d& p : path_xy) points.push_back(to_px(p));
    if (points.size() >= 2) cv::polylines(image, points, false, color, 1, cv::LINE_AA);
  };
  draw(layers.estimated_path, kRed);
  draw(layers.true_path, kBlue);
  if (!layers.true_path.empty()) cv::circle(image, to_px(layers.true_path.front()), 2 * scale, kGreen, 2);
  Text(&image, "blue: true path  red: SLAM path  green: explored  orange: frontiers", cv::Point(4, 14), 0.4);
  WritePng(path, image);
}

void WriteReport(const std::string& path, const std::string& title,
                 const std::vector<std::pair<std::string, std::string>>& metrics,
                 const std::vector<std::string>& png_paths) {
  std::string html = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + HtmlEscape(title) +
                     "</title>\n<style>body{font-family:sans-serif;margin:2em}td{padding:2px 12px}"
                     "img{max-width:100%;border:1px solid #ccc;margin:8px 0}</style></head><body>\n";
  html += "<h1>" + HtmlEscape(title) + "</h1>\n<table>\n";
  for (const auto& [key, value] : metrics)
    html += "<tr><td>" + HtmlEscape(key) + "</td><td>" + HtmlEscape(value) + "</td></tr>\n";
  html += "</table>\n";
  for (const std::string& png : png_paths) {
    const std::string name = png.substr(png.find_last_of('/') + 1);  // the folder differs run to run
    html += "<div><img alt=\"" + HtmlEscape(name) + "\" src=\"data:image/png;base64," +
            Base64(ReadFileBytes(png)) + "\"></div>\n";
  }
  html += "</body></html>\n";
  WriteFileAtomic(path, html);
}

}  // namespace simslam::sim_internal
