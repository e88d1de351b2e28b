// report.html: a small SVG builder (axes with nice ticks, polylines, dot
// clouds as one path per colour) and the page around the plots.
#include "simslam/eval/report_html.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>

namespace simslam {
namespace {

// Plot size in SVG user units; the CSS scales the SVGs to the card width.
constexpr double kPlotWidth = 560.0;
constexpr double kPlotHeight = 400.0;
constexpr double kMarginLeft = 64.0;
constexpr double kMarginRight = 16.0;
// The top margin holds the legend, the right one of the map plot its colour bar.
constexpr double kMarginTop = 30.0;
constexpr double kColourBarMargin = 92.0;
constexpr double kMarginBottom = 44.0;
// About this many ticks per axis, rounded to steps of 1, 2 or 5 x 10^k.
constexpr double kTargetTicks = 6.0;
constexpr int kHistogramBins = 30;
constexpr double kGapSteps = 3.0;
// The map colours quantised to this many bins: one SVG path per bin keeps
// the file small (a point costs ~14 bytes).
constexpr int kColourBins = 32;
// The colour scale ends at this quantile of the errors so that a few outliers
// do not turn the whole map dark; larger errors show the top colour.
constexpr double kColourQuantile = 0.95;

const char* const kGtColour = "#3a3a3a";
const char* const kEstColour = "#e8590c";
const char* const kCloudColour = "#b8b8b8";
// Light: in a top-down view the unscored floor and ceiling would otherwise
// hide the walls that were scored.
const char* const kUnscoredColour = "#f4b6cf";

std::string Fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

// Coordinates to 0.1 user unit: invisible on screen, a third of the bytes of %g.
std::string Coord(double v) { return Fixed(v, 1); }

struct Range {
  double lo = 0.0;
  double hi = 1.0;
  double span() const { return hi - lo; }
};

// The smallest range over the values, widened by `pad` of its span (and to
// a minimum span so a constant series still gets an axis).
Range RangeOf(const std::vector<double>& values, double pad, double min_span) {
  Range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    r.lo = std::min(r.lo, v);
    r.hi = std::max(r.hi, v);
  }
  if (r.lo > r.hi) return Range{0.0, 1.0};
  const double centre = 0.5 * (r.lo + r.hi);
  const double half = 0.5 * std::max(r.span() * (1.0 + 2.0 * pad), min_span);
  return Range{centre - half, centre + half};
}

double NiceStep(double span) {
  const double raw = span / kTargetTicks;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * magnitude >= raw) return m * magnitude;
  }
  return 10.0 * magnitude;
}

int DecimalsFor(double step) { return std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9))); }

class Svg {
 public:
  void Add(std::string_view element) {
    body_ += element;
    body_ += '\n';
  }
  void Line(double x1, double y1, double x2, double y2, std::string_view cls) {
    Add("<line x1=\"" + Coord(x1) + "\" y1=\"" + Coord(y1) + "\" x2=\"" + Coord(x2) + "\" y2=\"" + Coord(y2) +
        "\" class=\"" + std::string(cls) + "\"/>");
  }
  void Polyline(const std::vector<Eigen::Vector2d>& pixels, std::string_view colour, double width) {
    std::string points;
    for (const Eigen::Vector2d& p : pixels) points += Coord(p.x()) + "," + Coord(p.y()) + " ";
    Add("<polyline fill=\"none\" stroke=\"" + std::string(colour) + "\" stroke-width=\"" + Fixed(width, 1) +
        "\" stroke-linejoin=\"round\" points=\"" + points + "\"/>");
  }
  void Rect(double x, double y, double w, double h, std::string_view fill) {
    Add("<rect x=\"" + Coord(x) + "\" y=\"" + Coord(y) + "\" width=\"" + Coord(w) + "\" height=\"" +
        Coord(h) + "\" fill=\"" + std::string(fill) + "\"/>");
  }
  void Circle(double x, double y, double r, std::string_view fill) {
    Add("<circle cx=\"" + Coord(x) + "\" cy=\"" + Coord(y) + "\" r=\"" + Coord(r) + "\" fill=\"" +
        std::string(fill) + "\"/>");
  }
  void Text(double x, double y, const std::string& text, std::string_view anchor = "start",
            std::string_view extra = "") {
    Add("<text x=\"" + Coord(x) + "\" y=\"" + Coord(y) + "\" text-anchor=\"" + std::string(anchor) + "\"" +
        std::string(extra) + ">" + EscapeHtml(text) + "</text>");
  }
  // Zero-length subpaths with round caps render as dots: one element for
  // thousands of points.
  void Dots(const std::vector<Eigen::Vector2d>& pixels, std::string_view colour, double size) {
    if (pixels.empty()) return;
    std::string d;
    d.reserve(pixels.size() * 14);
    for (const Eigen::Vector2d& p : pixels) d += "M" + Coord(p.x()) + " " + Coord(p.y()) + "h0";
    Add("<path stroke=\"" + std::string(colour) + "\" stroke-width=\"" + Fixed(size, 1) +
        "\" stroke-linecap=\"round\" fill=\"none\" d=\"" + d + "\"/>");
  }
  struct LegendItem {
    std::string_view colour;
    bool dot = false;  // a dot swatch, else a line
    std::string label;
  };
  // One row of swatches and labels in the top margin.
  void Legend(const std::vector<LegendItem>& items) {
    constexpr double kCharWidth = 6.2;  // of the 11 px label font, for spacing only
    double x = kMarginLeft;
    const double y = 19.0;
    for (const LegendItem& item : items) {
      if (item.dot) {
        Circle(x + 9.0, y - 4.0, 3.5, item.colour);
      } else {
        Add("<line x1=\"" + Coord(x) + "\" y1=\"" + Coord(y - 4.0) + "\" x2=\"" + Coord(x + 18.0) +
            "\" y2=\"" + Coord(y - 4.0) + "\" stroke=\"" + std::string(item.colour) +
            "\" stroke-width=\"2.5\"/>");
      }
      Text(x + 24.0, y, item.label);
      x += 24.0 + kCharWidth * static_cast<double>(item.label.size()) + 18.0;
    }
  }
  std::string Finish(const std::string& label) const {
    // No xmlns: inline SVG in HTML5 takes its namespace from the parser.
    return "<svg viewBox=\"0 0 " + Coord(kPlotWidth) + " " + Coord(kPlotHeight) +
           "\" role=\"img\" aria-label=\"" + EscapeHtml(label) + "\">\n" + body_ + "</svg>\n";
  }

 private:
  std::string body_;
};

// Data coordinates to SVG coordinates inside the plot margins; with
// `equal_scale` one metre is as long on both axes (maps and trajectories
// must not look stretched) and the ranges grow to fill the area.
class Axes {
 public:
  Axes(Range x, Range y, bool equal_scale, double margin_right = kMarginRight)
      : x_(x), y_(y), margin_right_(margin_right) {
    const double w = kPlotWidth - kMarginLeft - margin_right_;
    const double h = kPlotHeight - kMarginTop - kMarginBottom;
    if (equal_scale) {
      const double scale = std::min(w / x_.span(), h / y_.span());
      const double cx = 0.5 * (x_.lo + x_.hi);
      const double cy = 0.5 * (y_.lo + y_.hi);
      x_ = Range{cx - 0.5 * w / scale, cx + 0.5 * w / scale};
      y_ = Range{cy - 0.5 * h / scale, cy + 0.5 * h / scale};
    }
  }

  Eigen::Vector2d Map(double x, double y) const {
    const double w = kPlotWidth - kMarginLeft - margin_right_;
    const double h = kPlotHeight - kMarginTop - kMarginBottom;
    return {kMarginLeft + (x - x_.lo) / x_.span() * w, kMarginTop + (y_.hi - y) / y_.span() * h};
  }

  void Draw(Svg* svg, const std::string& x_label, const std::string& y_label) const {
    const double left = kMarginLeft;
    const double right = kPlotWidth - margin_right_;
    const double top = kMarginTop;
    const double bottom = kPlotHeight - kMarginBottom;
    const double x_step = NiceStep(x_.span());
    for (double v = std::ceil(x_.lo / x_step) * x_step; v <= x_.hi + 1e-9 * x_step; v += x_step) {
      const double px = Map(v, 0.0).x();
      svg->Line(px, top, px, bottom, "grid");
      svg->Text(px, bottom + 16.0, Fixed(v + 0.0, DecimalsFor(x_step)), "middle");
    }
    const double y_step = NiceStep(y_.span());
    for (double v = std::ceil(y_.lo / y_step) * y_step; v <= y_.hi + 1e-9 * y_step; v += y_step) {
      const double py = Map(0.0, v).y();
      svg->Line(left, py, right, py, "grid");
      svg->Text(left - 6.0, py + 4.0, Fixed(v + 0.0, DecimalsFor(y_step)), "end");
    }
    svg->Add("<rect x=\"" + Coord(left) + "\" y=\"" + Coord(top) + "\" width=\"" + Coord(right - left) +
             "\" height=\"" + Coord(bottom - top) + "\" class=\"frame\"/>");
    svg->Text(0.5 * (left + right), kPlotHeight - 8.0, x_label, "middle", " class=\"label\"");
    svg->Text(14.0, 0.5 * (top + bottom), y_label, "middle",
              " class=\"label\" transform=\"rotate(-90 14 " + Coord(0.5 * (top + bottom)) + ")\"");
  }

 private:
  Range x_;
  Range y_;
  double margin_right_;
};

// Viridis at five stops, linearly interpolated: perceptually ordered and
// readable for colour-blind viewers.
std::string Viridis(double u) {
  static constexpr std::array<std::array<double, 3>, 5> kStops = {
      {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  const double s = std::clamp(u, 0.0, 1.0) * (kStops.size() - 1);
  const size_t i = std::min(static_cast<size_t>(s), kStops.size() - 2);
  const double f = s - static_cast<double>(i);
  char buffer[8];
  const auto channel = [&](int c) {
    return static_cast<int>(std::lround(kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c])));
  };
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", channel(0), channel(1), channel(2));
  return buffer;
}

std::vector<double> Xs(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                       int axis) {
  std::vector<double> out;
  out.reserve(a.size() + b.size());
  for (const auto* v : {&a, &b}) {
    for (const Eigen::Vector2d& p : *v) out.push_back(p[axis]);
  }
  return out;
}

std::vector<Eigen::Vector2d> ToDouble(const std::vector<Eigen::Vector2f>& points) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (const Eigen::Vector2f& p : points) out.push_back(p.cast<double>());
  return out;
}

// Plot ranges of a top-down view: 5% padding, at least 1 m.
constexpr double kTopDownPad = 0.05;
constexpr double kTopDownMinSpan_m = 1.0;

std::string TrajectoryPlot(const ReportData& data) {
  const Axes axes(RangeOf(Xs(data.gt_xy, data.est_xy, 0), kTopDownPad, kTopDownMinSpan_m),
                  RangeOf(Xs(data.gt_xy, data.est_xy, 1), kTopDownPad, kTopDownMinSpan_m), true);
  Svg svg;
  axes.Draw(&svg, "x [m]", "y [m]");
  const auto pixels = [&](const std::vector<Eigen::Vector2d>& xy) {
    std::vector<Eigen::Vector2d> out;
    for (const Eigen::Vector2d& p : xy) out.push_back(axes.Map(p.x(), p.y()));
    return out;
  };
  svg.Polyline(pixels(data.gt_xy), kGtColour, 2.0);
  svg.Polyline(pixels(data.est_xy), kEstColour, 1.5);
  const Eigen::Vector2d start = axes.Map(data.gt_xy.front().x(), data.gt_xy.front().y());
  svg.Circle(start.x(), start.y(), 4.0, kGtColour);
  svg.Legend({{kGtColour, false, "ground truth"},
              {kEstColour, false, "estimate (aligned)"},
              {kGtColour, true, "start"}});
  return svg.Finish("Top-down trajectories");
}

std::string AtePlot(const ReportData& data) {
  std::vector<double> y = data.ate_m;
  y.push_back(0.0);
  Range yr = RangeOf(y, 0.0, 1e-3);
  yr = Range{0.0, yr.hi * 1.05};
  const Axes axes(RangeOf(data.ate_t_s, 0.0, 1e-3), yr, false);
  Svg svg;
  axes.Draw(&svg, "time since first matched frame [s]", "ATE [m]");
  // Frames the run did not track leave a gap instead of a straight line
  // across: a step over kGapSteps median frame intervals breaks the line.
  std::vector<double> steps;
  for (size_t i = 1; i < data.ate_t_s.size(); ++i) steps.push_back(data.ate_t_s[i] - data.ate_t_s[i - 1]);
  double median_step = std::numeric_limits<double>::infinity();
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                     steps.end());
    median_step = steps[steps.size() / 2];
  }
  std::vector<Eigen::Vector2d> line;
  for (size_t i = 0; i < data.ate_m.size(); ++i) {
    if (i > 0 && data.ate_t_s[i] - data.ate_t_s[i - 1] > kGapSteps * median_step) {
      svg.Polyline(line, kEstColour, 1.5);
      line.clear();
    }
    line.push_back(axes.Map(data.ate_t_s[i], data.ate_m[i]));
  }
  svg.Polyline(line, kEstColour, 1.5);
  return svg.Finish("ATE per frame over time");
}

std::string Histogram(const std::vector<double>& values, const std::string& x_label,
                      const std::string& label) {
  double hi = 0.0;
  for (const double v : values) hi = std::max(hi, v);
  if (!(hi > 0.0)) hi = 1e-3;
  std::array<size_t, kHistogramBins> counts{};
  for (const double v : values) {
    const int b = std::min(kHistogramBins - 1, static_cast<int>(v / hi * kHistogramBins));
    ++counts[static_cast<size_t>(std::max(0, b))];
  }
  const size_t peak = *std::max_element(counts.begin(), counts.end());
  const Axes axes(Range{0.0, hi}, Range{0.0, std::max<double>(1.0, static_cast<double>(peak)) * 1.05}, false);
  Svg svg;
  axes.Draw(&svg, x_label, "count");
  for (int b = 0; b < kHistogramBins; ++b) {
    const Eigen::Vector2d top_left = axes.Map(hi * b / kHistogramBins, static_cast<double>(counts[b]));
    const Eigen::Vector2d bottom_right = axes.Map(hi * (b + 1) / kHistogramBins, 0.0);
    svg.Rect(top_left.x() + 0.5, top_left.y(), bottom_right.x() - top_left.x() - 1.0,
             bottom_right.y() - top_left.y(), kEstColour);
  }
  return svg.Finish(label);
}

std::string MapPlot(const ReportData& data) {
  const std::vector<Eigen::Vector2d> cloud = ToDouble(data.gt_cloud_xy);
  const std::vector<Eigen::Vector2d> map = ToDouble(data.map_xy);
  const bool coloured = !data.map_error_m.empty();
  const Axes axes(RangeOf(Xs(cloud, map, 0), kTopDownPad, kTopDownMinSpan_m),
                  RangeOf(Xs(cloud, map, 1), kTopDownPad, kTopDownMinSpan_m), true,
                  coloured ? kColourBarMargin : kMarginRight);
  std::vector<float> finite;
  for (const float e : data.map_error_m) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  double top = 1e-3;
  if (!finite.empty()) {
    const size_t k = static_cast<size_t>(kColourQuantile * static_cast<double>(finite.size() - 1));
    std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
    top = std::max(top, static_cast<double>(finite[k]));
  }

  Svg svg;
  axes.Draw(&svg, "x [m]", "y [m]");
  std::vector<Eigen::Vector2d> pixels;
  for (const Eigen::Vector2d& p : cloud) pixels.push_back(axes.Map(p.x(), p.y()));
  svg.Dots(pixels, kCloudColour, 1.6);
  if (!coloured) {
    // No view-based errors (no intrinsics or GT surface): positions only.
    pixels.clear();
    for (const Eigen::Vector2d& p : map) pixels.push_back(axes.Map(p.x(), p.y()));
    svg.Dots(pixels, kEstColour, 2.0);
    svg.Legend({{kEstColour, true, "estimated map"}, {kCloudColour, true, "GT cloud"}});
    return svg.Finish("Top-down map over the GT cloud");
  }
  // Bins drawn from low to high error so the worst points end up on top.
  std::vector<std::vector<Eigen::Vector2d>> bins(kColourBins + 1);
  for (size_t i = 0; i < map.size(); ++i) {
    const float e = data.map_error_m[i];
    const size_t b =
        std::isfinite(e)
            ? static_cast<size_t>(std::min(kColourBins - 1, static_cast<int>(e / top * kColourBins)))
            : kColourBins;
    bins[b].push_back(axes.Map(map[i].x(), map[i].y()));
  }
  svg.Dots(bins[kColourBins], kUnscoredColour, 2.0);
  for (int b = 0; b < kColourBins; ++b) svg.Dots(bins[b], Viridis((b + 0.5) / kColourBins), 2.0);

  // Colour bar in the right margin.
  const double bar_x = kPlotWidth - kColourBarMargin + 14.0;
  const double bar_y = kMarginTop + 6.0;
  const double bar_h = 160.0;
  for (int b = 0; b < kColourBins; ++b) {
    const double y = bar_y + bar_h * (kColourBins - 1 - b) / kColourBins;
    svg.Rect(bar_x, y, 14.0, bar_h / kColourBins + 0.5, Viridis((b + 0.5) / kColourBins));
  }
  const int decimals = DecimalsFor(top / 4.0) + 1;
  svg.Text(bar_x + 18.0, bar_y + 8.0, "\u2265 " + Fixed(top, decimals));
  svg.Text(bar_x + 18.0, bar_y + 0.5 * bar_h + 4.0, Fixed(0.5 * top, decimals));
  svg.Text(bar_x + 18.0, bar_y + bar_h, "0");
  svg.Text(bar_x, bar_y + bar_h + 18.0, "error [m]");
  svg.Legend(
      {{kCloudColour, true, "GT cloud"}, {kUnscoredColour, true, "not scored (never seen / no GT hit)"}});
  return svg.Finish("Top-down map coloured by view-based error");
}

const char* const kCss = R"(
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #212529;
       background: #f1f3f5; margin: 0; }
main { max-width: 1240px; margin: 0 auto; padding: 24px; }
header { margin-bottom: 16px; }
h1 { font-size: 22px; margin: 0 0 4px; }
h2 { font-size: 16px; margin: 0 0 10px; }
.names { font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: 13px; color: #495057; }
.sub { color: #495057; }
.card { background: #fff; border-radius: 8px; box-shadow: 0 1px 3px rgba(0,0,0,.12); padding: 16px;
        margin-bottom: 16px; }
.tables { display: grid; grid-template-columns: repeat(auto-fit, minmax(460px, 1fr)); gap: 16px; }
.plots { display: grid; grid-template-columns: repeat(auto-fit, minmax(520px, 1fr)); gap: 16px; }
table { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
th, td { padding: 4px 8px; text-align: right; border-bottom: 1px solid #e9ecef; white-space: nowrap; }
th:first-child, td:first-child { text-align: left; }
th { background: #f8f9fa; font-weight: 600; }
tbody tr:nth-child(even) { background: #fbfbfc; }
figure { margin: 0; }
figcaption { color: #495057; margin-top: 6px; }
svg { width: 100%; height: auto; display: block; }
svg text { font: 11px system-ui, sans-serif; fill: #343a40; }
svg text.label { font-size: 12px; }
svg .grid { stroke: #e9ecef; stroke-width: 1; }
svg .frame { fill: none; stroke: #adb5bd; stroke-width: 1; }
.notes li { color: #862e9c; }
)";

std::string TableHtml(const ReportTable& table) {
  std::string html = "<section class=\"card\"><h2>" + EscapeHtml(table.title) + "</h2>\n<table>\n";
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const char* cell = r == 0 ? "th" : "td";
    if (r == 0) html += "<thead>";
    if (r == 1) html += "<tbody>";
    html += "<tr>";
    for (const std::string& value : table.rows[r]) {
      html += std::string("<") + cell + ">" + EscapeHtml(value) + "</" + cell + ">";
    }
    html += "</tr>";
    if (r == 0) html += "</thead>\n";
    html += "\n";
  }
  if (table.rows.size() > 1) html += "</tbody>";
  return html + "</table></section>\n";
}

std::string Figure(const std::string& title, const std::string& svg, const std::string& caption) {
  return "<figure class=\"card\"><h2>" + EscapeHtml(title) + "</h2>\n" + svg + "<figcaption>" +
         EscapeHtml(caption) + "</figcaption></figure>\n";
}

}  // namespace

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string RenderReportHtml(const ReportData& data) {
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>simslam eval: " +
      EscapeHtml(data.run) + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n<main>\n<header>\n" +
      "<h1>simslam evaluation report</h1>\n<div class=\"names\">sequence " + EscapeHtml(data.sequence) +
      "<br>run " + EscapeHtml(data.run) + "</div>\n<div class=\"sub\">" + EscapeHtml(data.subtitle) +
      "</div>\n</header>\n";
  if (!data.notes.empty()) {
    html += "<section class=\"card notes\"><h2>Notes</h2><ul>\n";
    for (const std::string& note : data.notes) html += "<li>" + EscapeHtml(note) + "</li>\n";
    html += "</ul></section>\n";
  }
  html += "<div class=\"tables\">\n";
  for (const ReportTable& table : data.tables) html += TableHtml(table);
  html += "</div>\n<div class=\"plots\">\n";
  if (!data.gt_xy.empty()) {
    html += Figure("Trajectory (top-down)", TrajectoryPlot(data),
                   "Camera positions of the matched frames, x-y plane of the GT world, equal axis scales.");
  }
  if (!data.ate_m.empty()) {
    html += Figure("ATE over time", AtePlot(data), "Position error of each matched frame after alignment.");
    html += Figure("ATE histogram", Histogram(data.ate_m, "ATE [m]", "Histogram of ATE per frame"),
                   "Distribution of the per-frame position errors.");
  }
  if (!data.map_xy.empty() && data.map_error_m.empty()) {
    html += Figure("Map (top-down)", MapPlot(data),
                   "Estimated map points (aligned) over the GT cloud in grey; subsampled.");
  } else if (!data.map_xy.empty()) {
    html += Figure("Map error (top-down)", MapPlot(data),
                   "Estimated map points (aligned) coloured by their view-based error (mean over the "
                   "frames that saw them) over the GT cloud in grey; subsampled.");
    std::vector<double> errors;
    for (const float e : data.map_error_m) {
      if (std::isfinite(e)) errors.push_back(e);
    }
    if (!errors.empty()) {
      html += Figure("Map error histogram",
                     Histogram(errors, "view-based error [m]", "Histogram of per-point view-based error"),
                     "Per-point view-based error (pick all) of the plotted map points.");
    }
  }
  html += "</div>\n</main>\n</body>\n</html>\n";
  return html;
}

}  // namespace simslam
