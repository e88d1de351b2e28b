// report.html of `simslam eval run`: one self-contained page (inline CSS and
// SVG plots drawn from the data, no scripts, no external resources).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace simslam {

// A table of preformatted cells; the first row is the header.
struct ReportTable {
  std::string title;
  std::vector<std::vector<std::string>> rows;
};

struct ReportData {
  std::string sequence;  // shown in the header
  std::string run;
  std::string subtitle;  // one line under the names: alignment, counts
  std::vector<ReportTable> tables;
  std::vector<std::string> notes;  // what was skipped and why

  // Top-down (x, y) camera positions of the matched frames: the ground truth
  // and the estimate after alignment.
  std::vector<Eigen::Vector2d> gt_xy;
  std::vector<Eigen::Vector2d> est_xy;
  // ATE per matched frame against seconds since the first matched frame.
  std::vector<double> ate_t_s;
  std::vector<double> ate_m;

  // Top-down map overlay: a subsample of the GT cloud (grey) and of the
  // aligned estimated map with each point's view-based error in metres (NaN:
  // never seen or no GT hit; empty when the view metric did not run).
  std::vector<Eigen::Vector2f> gt_cloud_xy;
  std::vector<Eigen::Vector2f> map_xy;
  std::vector<float> map_error_m;
};

// The page; plots whose data are empty are left out.
std::string RenderReportHtml(const ReportData& data);

// `text` with &, <, >, " and ' escaped for HTML text and attribute values.
std::string EscapeHtml(const std::string& text);

}  // namespace simslam
