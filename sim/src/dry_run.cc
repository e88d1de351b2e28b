// The generate dry run (see dry_run.h): plans with the same code as
// generate (PlanSet), draws the plans with OpenCV, and estimates costs from
// sample renders.
#include "simslam/sim/dry_run.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "pair.h"
#include "set_plan.h"
#include "simslam/core/error.h"
#include "simslam/core/fs.h"
#include "simslam/core/image.h"
#include "simslam/core/rng.h"
#include "simslam/scenes/export.h"
#include "simslam/sim/ground_truth.h"

namespace simslam {
namespace {

namespace fs = std::filesystem;
using namespace sim_internal;
using Clock = std::chrono::steady_clock;

// Loop joins: a path point within kJoinRadius of a point at least
// kJoinMinGap of path earlier, sampled every kJoinStep of path length.
// Where SLAM can close a loop (a room circled, a corridor taken back).
constexpr double kJoinRadius = 0.5;  // m
constexpr double kJoinMinGap = 4.0;  // m of path between the two visits
constexpr double kJoinStep = 0.25;   // m
// The band of heights (above the floor) whose geometry the plan draws as
// obstacles: what a robot or a hand-held camera would bump into.
constexpr double kObstacleMin = 0.1, kObstacleMax = 1.8;  // m
constexpr double kFloorBand = 0.15;  // m: up-facing triangles this close to the floor fill it
// Rng stream of the render seed, as generate draws it.
constexpr uint64_t kRenderStream = 1;
// Image layout, px.
constexpr int kMargin = 30;
constexpr int kHeader = 28;
constexpr int kLegendLine = 20;
constexpr double kFontScale = 0.45;

// Colours (RGB).
const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kFloor(238, 232, 220);
const cv::Scalar kWall(60, 60, 60);
const cv::Scalar kWindow(110, 170, 215);
const cv::Scalar kFurniture(170, 170, 170);
const cv::Scalar kRoomEdge(150, 140, 125);
const cv::Scalar kText(30, 30, 30);
const cv::Scalar kJoin(200, 0, 160);
const cv::Scalar kPathColors[] = {cv::Scalar(25, 95, 215), cv::Scalar(225, 95, 20)};
const cv::Scalar kOnlyColors[] = {cv::Scalar(200, 220, 250), cv::Scalar(252, 222, 195)};
const cv::Scalar kBothColor(212, 190, 238);

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

std::string SetName(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "set_%03d", k);
  return name;
}

// Join points: the first point of each stretch that revisits earlier path.
std::vector<Eigen::Vector2d> LoopJoins(const std::vector<StampedPose>& poses) {
  std::vector<Eigen::Vector2d> samples;
  std::vector<double> along;
  double length = 0.0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector2d p = poses[i].T_world_camera.translation().head<2>();
    if (i > 0)
      length += (poses[i].T_world_camera.translation() - poses[i - 1].T_world_camera.translation()).norm();
    if (samples.empty() || length - along.back() >= kJoinStep) {
      samples.push_back(p);
      along.push_back(length);
    }
  }
  std::vector<Eigen::Vector2d> joins;
  bool in_join = false;
  for (size_t k = 0; k < samples.size(); ++k) {
    bool revisit = false;
    for (size_t j = 0; j < k && along[k] - along[j] >= kJoinMinGap; ++j) {
      if ((samples[k] - samples[j]).norm() < kJoinRadius) {
        revisit = true;
        break;
      }
    }
    if (revisit && !in_join) joins.push_back(samples[k]);
    in_join = revisit;
  }
  return joins;
}

// World x-y to image pixels: x to the right, y up, as on a map.
struct MapFrame {
  Eigen::Vector2d min, max;
  double ppm = 50.0;  // px per metre
  int top = kHeader;

  cv::Point ToPixel(const Eigen::Vector2d& p) const {
    return {kMargin + static_cast<int>(std::lround((p.x() - min.x()) * ppm)),
            top + static_cast<int>(std::lround((max.y() - p.y()) * ppm))};
  }
  int Width() const { return static_cast<int>(std::ceil((max.x() - min.x()) * ppm)) + 2 * kMargin; }
  int MapHeight() const { return static_cast<int>(std::ceil((max.y() - min.y()) * ppm)); }
};

// Boxed text whose box's upper left corner is `corner`.
void LabelAt(cv::Mat& image, const std::string& text, cv::Point corner) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
  cv::rectangle(image, corner, corner + cv::Point(size.width + 4, size.height + baseline + 4), kBackground,
                cv::FILLED);
  cv::putText(image, text, corner + cv::Point(2, size.height + 2), cv::FONT_HERSHEY_SIMPLEX, kFontScale,
              kText, 1, cv::LINE_AA);
}

int TextWidth(const std::string& text) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline).width;
}

void Text(cv::Mat& image, const std::string& text, cv::Point origin) {
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, kFontScale, kText, 1, cv::LINE_AA);
}

struct PlanDrawing {
  const SetPlan& plan;
  std::vector<std::vector<uint64_t>> cells;  // pairs: each sequence's estimated observed cells
  double cell_resolution = 0.25;
  std::vector<std::vector<Eigen::Vector2d>> joins;
  std::string title;
  std::vector<std::string> legend;  // one per sequence, then free lines
};

void Project(const MapFrame& frame, const Mesh& mesh, const Eigen::Vector3i& t, cv::Point* points) {
  for (int k = 0; k < 3; ++k) points[k] = frame.ToPixel(mesh.positions[t[k]].head<2>().cast<double>());
}

// Filled, or as lines where it projects to (almost) nothing: a vertical
// wall or pane seen from above.
void DrawTriangle(cv::Mat& image, const cv::Point* p, const cv::Scalar& color, int thickness) {
  const double area2 = std::abs(static_cast<double>(p[1].x - p[0].x) * (p[2].y - p[0].y) -
                                static_cast<double>(p[2].x - p[0].x) * (p[1].y - p[0].y));
  if (area2 >= 2.0 && thickness <= 1) {
    cv::fillConvexPoly(image, p, 3, color, cv::LINE_8);
    return;
  }
  for (int k = 0; k < 3; ++k) cv::line(image, p[k], p[(k + 1) % 3], color, thickness, cv::LINE_8);
}

bool IsWall(SemanticClass c) { return c == SemanticClass::kWall || c == SemanticClass::kDoorFrame; }

// The plan itself. Procedural scenes: the walls' footprint dark, room
// interiors and door openings as floor (rooms tile the building). Mesh
// scenes: the up-facing triangles near the floor.
void DrawFloorPlan(cv::Mat& image, const MapFrame& frame, const Scene& scene, double floor_z) {
  if (!scene.rooms.empty()) {
    Box3 walls;
    for (const Mesh& mesh : scene.meshes) {
      if (!IsWall(mesh.semantic)) continue;
      for (const Eigen::Vector3f& p : mesh.positions) walls.Extend(p);
    }
    if (!walls.Empty()) {
      cv::rectangle(image, frame.ToPixel(walls.min.head<2>().cast<double>()),
                    frame.ToPixel(walls.max.head<2>().cast<double>()), kWall, cv::FILLED);
    }
    for (const Room& room : scene.rooms) {
      cv::rectangle(image, frame.ToPixel(room.min.cast<double>()), frame.ToPixel(room.max.cast<double>()),
                    kFloor, cv::FILLED);
    }
    constexpr double kAcross = 0.26;  // m either side of the wall centre line: any wall_thickness (<= 0.5)
    for (const Door& door : scene.doors) {
      const Eigen::Vector2d c = door.center.cast<double>();
      const Eigen::Vector2d half = door.along_x ? Eigen::Vector2d(0.5 * door.width, kAcross)
                                                : Eigen::Vector2d(kAcross, 0.5 * door.width);
      cv::rectangle(image, frame.ToPixel(c - half), frame.ToPixel(c + half), kFloor, cv::FILLED);
    }
    return;
  }
  for (const Mesh& mesh : scene.meshes) {
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3f& a = mesh.positions[t[0]];
      const Eigen::Vector3f n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
      if (!(n.z() > 0.9f * n.norm()) || std::abs(a.z() - floor_z) > kFloorBand) continue;
      cv::Point points[3];
      Project(frame, mesh, t, points);
      cv::fillConvexPoly(image, points, 3, kFloor, cv::LINE_8);
    }
  }
}

// Furniture and other geometry in the obstacle band (grey), windows (blue);
// walls of mesh scenes dark. Procedural walls are in the floor plan already.
void DrawObstacles(cv::Mat& image, const MapFrame& frame, const Scene& scene, double floor_z) {
  const bool planned = !scene.rooms.empty();
  for (int pass = 0; pass < 2; ++pass) {  // furniture, then walls and windows over it
    for (const Mesh& mesh : scene.meshes) {
      const SemanticClass c = mesh.semantic;
      if (c == SemanticClass::kFloor || c == SemanticClass::kCeiling || (planned && IsWall(c))) continue;
      const bool wall = IsWall(c) || c == SemanticClass::kWindow;
      if (wall != (pass == 1)) continue;
      const cv::Scalar color = c == SemanticClass::kWindow ? kWindow : wall ? kWall : kFurniture;
      const int thickness = c == SemanticClass::kWindow ? 3 : 1;
      for (const Eigen::Vector3i& t : mesh.triangles) {
        float lo = mesh.positions[t[0]].z(), hi = lo;
        for (int k = 1; k < 3; ++k) {
          lo = std::min(lo, mesh.positions[t[k]].z());
          hi = std::max(hi, mesh.positions[t[k]].z());
        }
        if (hi < floor_z + kObstacleMin || lo > floor_z + kObstacleMax) continue;
        cv::Point points[3];
        Project(frame, mesh, t, points);
        DrawTriangle(image, points, color, thickness);
      }
    }
  }
}

cv::Mat DrawPlan(const PlanDrawing& d, int map_px) {
  const Scene& scene = d.plan.scene;
  const Box3 bounds = scene.Bounds();
  MapFrame frame;
  frame.min = bounds.min.head<2>().cast<double>();
  frame.max = bounds.max.head<2>().cast<double>();
  for (const auto& poses : d.plan.poses) {
    for (const StampedPose& p : poses) {
      frame.min = frame.min.cwiseMin(p.T_world_camera.translation().head<2>());
      frame.max = frame.max.cwiseMax(p.T_world_camera.translation().head<2>());
    }
  }
  const double extent = std::max({frame.max.x() - frame.min.x(), frame.max.y() - frame.min.y(), 1.0});
  frame.ppm = std::clamp(map_px / extent, 4.0, 200.0);
  const int legend_lines = static_cast<int>(d.legend.size());
  int text_width = TextWidth(d.title);
  for (const std::string& line : d.legend) text_width = std::max(text_width, TextWidth(line) + 30);
  const int width = std::max(frame.Width(), text_width + 2 * kMargin);
  const int height = kHeader + frame.MapHeight() + kMargin + kLegendLine * legend_lines + 8;
  cv::Mat image(height, width, CV_8UC3, kBackground);

  DrawFloorPlan(image, frame, scene, d.plan.floor_z);
  // A pair's estimated observed floor cells, tinted by who sees them, under the furniture.
  if (d.cells.size() == 2) {
    cv::Mat tint(image.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
    std::vector<std::pair<uint64_t, int>> all;
    for (int k = 0; k < 2; ++k) {
      for (uint64_t c : d.cells[static_cast<size_t>(k)]) all.emplace_back(c, k);
    }
    std::sort(all.begin(), all.end());
    const int64_t offset = int64_t{1} << 31;  // ObservedCells' key offset
    for (size_t i = 0; i < all.size();) {
      const bool both = i + 1 < all.size() && all[i + 1].first == all[i].first;
      const uint64_t key = all[i].first;
      const double x = static_cast<double>(static_cast<int64_t>(key >> 32) - offset) * d.cell_resolution;
      const double y =
          static_cast<double>(static_cast<int64_t>(key & 0xffffffffu) - offset) * d.cell_resolution;
      const cv::Point a = frame.ToPixel({x, y + d.cell_resolution});
      const cv::Point b = frame.ToPixel({x + d.cell_resolution, y});
      const cv::Scalar color = both ? kBothColor : kOnlyColors[all[i].second];
      cv::rectangle(tint, a, cv::Point(b.x - 1, b.y - 1), color, cv::FILLED);
      cv::rectangle(mask, a, cv::Point(b.x - 1, b.y - 1), cv::Scalar(255), cv::FILLED);
      i += both ? 2 : 1;
    }
    // Multiply the tint into the floor and furniture so the geometry stays visible.
    cv::Mat tinted;
    cv::multiply(image, tint, tinted, 1.0 / 255.0);
    tinted.copyTo(image, mask);
  }
  DrawObstacles(image, frame, scene, d.plan.floor_z);
  for (const Room& room : scene.rooms) {
    cv::rectangle(image, frame.ToPixel(room.min.cast<double>()), frame.ToPixel(room.max.cast<double>()),
                  kRoomEdge, 1);
  }
  // Paths, then their markers, then the names on top.
  for (size_t k = 0; k < d.plan.poses.size(); ++k) {
    std::vector<cv::Point> line;
    for (const StampedPose& p : d.plan.poses[k]) {
      const cv::Point q = frame.ToPixel(p.T_world_camera.translation().head<2>());
      if (line.empty() || line.back() != q) line.push_back(q);
    }
    cv::polylines(image, line, false, kPathColors[k % 2], 2, cv::LINE_AA);
  }

  for (size_t k = 0; k < d.plan.poses.size(); ++k) {
    if (d.plan.poses[k].empty()) continue;
    const cv::Scalar& color = kPathColors[k % 2];
    const std::string tag = d.plan.poses.size() > 1 ? std::to_string(k + 1) : "";
    const cv::Point s = frame.ToPixel(d.plan.poses[k].front().T_world_camera.translation().head<2>());
    const cv::Point e = frame.ToPixel(d.plan.poses[k].back().T_world_camera.translation().head<2>());
    // Names beside the markers (start to the right, end to the left), then
    // the markers over them, so a path that ends where it began shows both.
    const std::string end_name = "end" + tag;
    LabelAt(image, "start" + tag, s + cv::Point(11, -9));
    LabelAt(image, end_name, e + cv::Point(-15 - TextWidth(end_name), -9));
    cv::rectangle(image, cv::Point(e.x - 6, e.y - 6), cv::Point(e.x + 6, e.y + 6), color, cv::FILLED);
    cv::rectangle(image, cv::Point(e.x - 6, e.y - 6), cv::Point(e.x + 6, e.y + 6), kText, 1);
    cv::circle(image, s, 7, color, cv::FILLED, cv::LINE_AA);
    cv::circle(image, s, 7, kText, 1, cv::LINE_AA);
  }
  for (size_t k = 0; k < d.plan.poses.size(); ++k) {
    for (const Eigen::Vector2d& j : d.joins[k]) cv::circle(image, frame.ToPixel(j), 9, kJoin, 2, cv::LINE_AA);
  }
  // Room names in their upper left corners, where paths (which keep to the middle) seldom run.
  for (const Room& room : scene.rooms) {
    const Eigen::Vector2f size = room.max - room.min;
    const cv::Point corner = frame.ToPixel(Eigen::Vector2d(room.min.x(), room.max.y())) + cv::Point(5, 5);
    LabelAt(image, room.name + Format(" %.1f m^2", size.x() * size.y()), corner);
  }
  // Scale bar (1 m, or 5 m for big scenes) at the map's lower left.
  const double bar_m = frame.ppm >= 20.0 ? 1.0 : 5.0;
  const int bar_y = kHeader + frame.MapHeight() + 14;
  cv::line(image, cv::Point(kMargin, bar_y), cv::Point(kMargin + static_cast<int>(bar_m * frame.ppm), bar_y),
           kText, 3);
  Text(image, Format("%.0f m", bar_m) + "   x to the right, y up (world z-up, seen from above)",
       cv::Point(kMargin + static_cast<int>(bar_m * frame.ppm) + 8, bar_y + 5));
  Text(image, d.title, cv::Point(kMargin, 19));
  int y = kHeader + frame.MapHeight() + kMargin + 14;
  for (size_t i = 0; i < d.legend.size(); ++i, y += kLegendLine) {
    int x = kMargin;
    if (i < d.plan.poses.size()) {
      cv::line(image, cv::Point(x, y - 4), cv::Point(x + 22, y - 4), kPathColors[i % 2], 3);
      x += 30;
    }
    Text(image, d.legend[i], cv::Point(x, y));
  }
  return image;
}

ImageRgb8 ToImage(const cv::Mat& mat) {
  ImageRgb8 out(mat.cols, mat.rows, 3);
  for (int y = 0; y < mat.rows; ++y)
    std::copy_n(mat.ptr<uint8_t>(y), mat.cols * 3, &out.data[y * mat.cols * 3]);
  return out;
}

// The camera at `scale` of its size (intrinsics scaled about the pixel-centre convention).
CameraModel ScaledCamera(const CameraModel& camera, double scale) {
  CameraModel out = camera;
  out.width = std::max(8, static_cast<int>(std::lround(camera.width * scale)));
  out.height = std::max(8, static_cast<int>(std::lround(camera.height * scale)));
  const double sx = static_cast<double>(out.width) / camera.width;
  const double sy = static_cast<double>(out.height) / camera.height;
  out.fx = camera.fx * sx;
  out.fy = camera.fy * sy;
  out.cx = (camera.cx + 0.5) * sx - 0.5;
  out.cy = (camera.cy + 0.5) * sy - 0.5;
  return out;
}

int RendersPerFrame(const ShutterOptions& shutter) {
  const int blur = shutter.blur() ? shutter.motion_blur.samples : 1;
  if (!shutter.rolling()) return blur;
  return blur * shutter.rolling_shutter.time_samples + 1;  // + the global-shutter ground truth
}

// Renders sample frames of the plan's first sequence at a reduced size and
// encodes them as generate would; fills the per-frame estimates.
void MeasureCosts(const GenerateConfig& config, const DryRunOptions& options, const SetPlan& plan,
                  uint64_t set_seed, const std::string& scratch, DryRunSummary* summary) {
  const CameraModel& full = config.camera;
  const double full_pixels = static_cast<double>(full.width) * full.height;
  const double scale = std::min(1.0, std::sqrt(options.sample_max_pixels / full_pixels));
  const CameraModel camera = ScaledCamera(full, scale);
  const double pixels = static_cast<double>(camera.width) * camera.height;
  summary->sample_width = camera.width;
  summary->sample_height = camera.height;
  RenderOptions render = config.render;
  render.seed = Rng(set_seed).Fork(kRenderStream).NextU64();
  const std::unique_ptr<Renderer> renderer = CreateRenderer(config.backend, plan.scene, render);
  const std::vector<StampedPose>& poses = plan.poses[0];
  const RayTable rays = RayTable::Build(camera);
  Frame frame;
  renderer->Render(camera, poses.front().T_world_camera, &frame);  // warm-up: first-touch costs
  double render_s = 0.0, sensor_s = 0.0, encode_s = 0.0, bytes = 0.0;
  const int n = options.sample_frames;
  for (int i = 0; i < n; ++i) {
    const size_t index = poses.size() * static_cast<size_t>(2 * i + 1) / static_cast<size_t>(2 * n);
    const SE3d& T_world_camera = poses[index].T_world_camera;
    const Clock::time_point start = Clock::now();
    renderer->Render(camera, T_world_camera, &frame);
    const Clock::time_point rendered = Clock::now();
    // The sensor models as generate applies them; noisy depth compresses
    // several times worse than exact depth, so it is encoded, not guessed.
    std::string sensor_png;
    if (config.sensor.depth_enabled()) {
      const ImageF32 noisy = ApplyDepthSensorModel(config.sensor.depth, frame, rays, T_world_camera, index);
      sensor_png = EncodeImage("s.png", EncodeDepth(noisy));
    }
    if (config.sensor.rgb_enabled()) {
      AutoExposure exposure(config.sensor.rgb.auto_exposure);
      ApplyRgbSensorModel(config.sensor.rgb, camera, index,
                          config.sensor.rgb.auto_exposure.enabled ? &exposure : nullptr, &frame);
    }
    const Clock::time_point sensed = Clock::now();
    bytes += static_cast<double>(sensor_png.size());
    bytes += static_cast<double>(EncodeImage("c.png", frame.rgb).size());
    bytes += static_cast<double>(EncodeImage("d.png", EncodeDepth(frame.depth_z)).size());
    if (config.output.range) {
      bytes += static_cast<double>(EncodeImage("r.exr", frame.range, ExrCompression::kNone).size());
    }
    if (config.output.normals) bytes += static_cast<double>(EncodeImage("n.exr", frame.normal).size());
    if (config.output.instance) bytes += static_cast<double>(EncodeImage("i.png", frame.instance).size());
    render_s += std::chrono::duration<double>(rendered - start).count();
    sensor_s += std::chrono::duration<double>(sensed - rendered).count();
    encode_s += std::chrono::duration<double>(Clock::now() - sensed).count();
  }
  const double per_pixel = full_pixels / pixels / n;
  summary->renders_per_frame = RendersPerFrame(config.sensor.shutter);
  summary->render_s_per_frame = render_s * per_pixel * summary->renders_per_frame;
  summary->sensor_s_per_frame = sensor_s * per_pixel;
  summary->encode_s_per_frame = encode_s * per_pixel;
  summary->bytes_per_frame = bytes * per_pixel;
  const std::string ply = (fs::path(scratch) / ".scene_size.ply").string();
  ExportScene(plan.scene, ply);
  std::error_code ec;
  summary->scene_ply_bytes = static_cast<double>(fs::file_size(ply, ec));
  fs::remove(ply, ec);
}

std::string Bytes(double b) {
  if (b >= 1e9) return Format("%.2f GB", b / 1e9);
  if (b >= 1e6) return Format("%.1f MB", b / 1e6);
  return Format("%.0f kB", b / 1e3);
}

std::string Duration(double s) {
  if (s >= 3600.0) return Format("%.1f h", s / 3600.0);
  if (s >= 60.0) return Format("%.1f min", s / 60.0);
  return Format("%.1f s", s);
}

std::string SummaryText(const GenerateConfig& config, const DryRunSummary& s) {
  std::string out;
  const auto line = [&](const std::string& text) { out += text + "\n"; };
  const size_t per_set = s.sets.empty() ? 0 : s.sets[0].sequences.size();
  line("plan of " + config.path + ": " + std::to_string(s.sets.size()) + " set(s) of " +
       (config.pair.enabled ? "a pair" : "one sequence") + ", " + std::to_string(config.camera.width) + "x" +
       std::to_string(config.camera.height) + ", " + config.backend + " " + config.render.preset + ", " +
       Format("%g Hz", config.trajectory.rate_hz));
  for (const DryRunSet& set : s.sets) {
    line((set.name.empty() ? std::string("dataset") : set.name) + ": scene '" + set.scene_name + "', " +
         std::to_string(set.rooms.size()) + " rooms, " + Format("%.1f m^2", set.floor_area_m2) +
         " floor; plan " + set.image_path + " (" + std::to_string(set.image_width) + "x" +
         std::to_string(set.image_height) + ")");
    if (!set.rooms.empty()) {
      std::string rooms = "  rooms:";
      for (const Room& r : set.rooms) {
        char text[160];
        std::snprintf(text, sizeof text, " %s [%.2f,%.2f]-[%.2f,%.2f]", r.name.c_str(), r.min.x(), r.min.y(),
                      r.max.x(), r.max.y());
        rooms += text;
      }
      line(rooms);
    }
    for (const DryRunSequence& q : set.sequences) {
      char text[256];
      std::snprintf(text, sizeof text, "  %s: %d frames, %.1f s, %.1f m, %d loop join(s)%s", q.name.c_str(),
                    q.frames, q.duration_s, q.length_m, q.loop_joins,
                    q.closes_loop ? ", ends at its start" : "");
      std::string rooms;
      for (const std::string& r : q.rooms_visited) rooms += (rooms.empty() ? "" : " > ") + r;
      line(text + (rooms.empty() ? "" : ", rooms " + rooms));
    }
    if (set.iou_estimate >= 0.0) {
      line("  estimated IoU " + Format("%.3f", set.iou_estimate) + " (attempt " +
           std::to_string(set.attempt) + ", rays every " + std::to_string(config.pair.ray_stride) + " px" +
           Format(", %.2f m cells", config.pair.iou_resolution) + ")");
    }
    for (const std::string& note : set.cut_notes) line("  note: " + note);
  }
  line("total: " + std::to_string(s.sets.size() * per_set) + " sequence(s), " +
       std::to_string(s.frames_total) + " frames");
  line("estimated disk: " + Bytes(s.disk_bytes) + " (" + Bytes(s.bytes_per_frame) + " per frame + " +
       Bytes(s.scene_ply_bytes) + " scene.ply per sequence; GT clouds and grids not counted)");
  line("estimated render time: " + Duration(s.time_s) + " on this machine (" +
       Format("%.3f s", s.render_s_per_frame) + " render + " + Format("%.3f s", s.sensor_s_per_frame) +
       " sensor models + " + Format("%.3f s", s.encode_s_per_frame) +
       " encode per frame, sensor and encode spread over " + std::to_string(s.threads) +
       " threads; finalization not counted)");
  line("how: " + std::to_string(s.sample_frames) + " frames of the first sequence rendered at " +
       std::to_string(s.sample_width) + "x" + std::to_string(s.sample_height) +
       " with the config's renderer and sensor models and encoded as generate does; time and bytes scaled by "
       "the pixel count" +
       (s.renders_per_frame > 1
            ? " and by " + std::to_string(s.renders_per_frame) + " renders per frame (shutter)"
            : std::string()));
  line("planned in " + Format("%.1f s", s.plan_s));
  return out;
}

}  // namespace

bool DryRunOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (plan_dir.empty()) return fail("--plan: required");
  if (map_px < 100 || map_px > 8000) return fail("map_px: must be in [100, 8000]");
  if (sample_frames < 1 || sample_frames > 100) return fail("sample_frames: must be in [1, 100]");
  if (sample_max_pixels < 64) return fail("sample_max_pixels: must be >= 64");
  return true;
}

DryRunSummary DryRun(const GenerateConfig& config, const DryRunOptions& options) {
  const Clock::time_point start = Clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (!config.IsValid(&why)) throw InputError(config.path + ": " + why);
  std::error_code ec;
  fs::create_directories(options.plan_dir, ec);
  if (ec) throw InputError(options.plan_dir + ": cannot create directory: " + ec.message());

  const int sets = std::max(1, config.sets);
  DryRunSummary summary;
  summary.sets.resize(static_cast<size_t>(sets));
  std::unique_ptr<SetPlan> first;
  std::vector<std::string> errors(static_cast<size_t>(sets));
  tbb::parallel_for(0, sets, [&](int k) {
    try {
      const auto offset = static_cast<uint64_t>(k);
      auto plan = std::make_unique<SetPlan>(
          PlanSet(config, config.seed + offset, config.scene_seed + offset, config.trajectory.seed + offset));
      DryRunSet& set = summary.sets[static_cast<size_t>(k)];
      set.name = config.sets > 0 ? SetName(k) : "";
      set.scene_name = plan->scene.name;
      set.rooms = plan->scene.rooms;
      set.floor_area_m2 = plan->scene.FloorArea();
      set.cut_notes = plan->cut_notes;
      PlanDrawing drawing{*plan};
      drawing.cell_resolution = config.pair.iou_resolution;
      for (size_t q = 0; q < plan->poses.size(); ++q) {
        const std::vector<StampedPose>& poses = plan->poses[q];
        DryRunSequence seq;
        seq.name = config.pair.enabled ? kSequenceNames[q] : "trajectory";
        seq.frames = static_cast<int>(poses.size());
        seq.planned_frames = plan->full[q].frames;
        seq.length_m = PathLength(poses);
        seq.duration_s = poses.size() > 1 ? NsToSeconds(poses.back().t_ns - poses.front().t_ns) : 0.0;
        seq.rooms_visited = plan->full[q].rooms_visited;
        drawing.joins.push_back(LoopJoins(poses));
        seq.loop_joins = static_cast<int>(drawing.joins.back().size());
        seq.closes_loop =
            poses.size() > 1 &&
            (poses.back().T_world_camera.translation() - poses.front().T_world_camera.translation()).norm() <
                kJoinRadius;
        if (config.pair.enabled)  // the cells behind the pair's IoU estimate
          drawing.cells.push_back(q == 0 ? plan->choice.first_cells : plan->choice.second_cells);
        char legend[512];
        std::snprintf(legend, sizeof legend, "%s: %d frames, %.1f m, %.1f s, %d loop join(s)%s",
                      seq.name.c_str(), seq.frames, seq.length_m, seq.duration_s, seq.loop_joins,
                      seq.closes_loop ? ", back at its start" : "");
        drawing.legend.push_back(legend);
        set.sequences.push_back(std::move(seq));
      }
      if (config.pair.enabled) {
        set.iou_estimate = plan->choice.iou_estimate;
        set.attempt = plan->choice.attempt;
        drawing.legend.push_back(
            "estimated IoU " + Format("%.3f", set.iou_estimate) +
            ": blue = first only, orange = second only, violet = both (seen floor cells)");
      }
      drawing.legend.push_back(
          "circles: loop joins (the path returns within 0.5 m); grey: obstacles 0.1-1.8 m");
      for (const std::string& note : set.cut_notes) drawing.legend.push_back("note: " + note);
      drawing.title = (set.name.empty() ? config.path : config.path + "  " + set.name) + "   scene '" +
                      set.scene_name + "'" +
                      (config.pair.enabled ? ", pair attempt " + std::to_string(set.attempt) : "");
      const cv::Mat image = DrawPlan(drawing, options.map_px);
      set.image_path =
          (fs::path(options.plan_dir) / ((set.name.empty() ? "plan" : set.name) + ".png")).string();
      set.image_width = image.cols;
      set.image_height = image.rows;
      WriteImage(set.image_path, ToImage(image));
      if (k == 0) first = std::move(plan);
    } catch (const InputError& e) {
      errors[static_cast<size_t>(k)] = e.what();
    }
  });
  for (int k = 0; k < sets; ++k) {
    const std::string& e = errors[static_cast<size_t>(k)];
    if (!e.empty()) throw InputError(config.sets > 0 ? SetName(k) + ": " + e : e);
  }
  for (const DryRunSet& set : summary.sets) {
    for (const DryRunSequence& q : set.sequences) summary.frames_total += q.frames;
  }
  summary.threads = std::max(1, tbb::this_task_arena::max_concurrency());
  summary.sample_frames = options.sample_frames;
  MeasureCosts(config, options, *first, config.seed, options.plan_dir, &summary);
  const double sequences = static_cast<double>(sets) * static_cast<double>(summary.sets[0].sequences.size());
  summary.disk_bytes = summary.bytes_per_frame * summary.frames_total + summary.scene_ply_bytes * sequences;
  summary.time_s =
      summary.frames_total * (summary.render_s_per_frame +
                              (summary.sensor_s_per_frame + summary.encode_s_per_frame) / summary.threads);
  summary.plan_s = std::chrono::duration<double>(Clock::now() - start).count();
  summary.text = SummaryText(config, summary);
  WriteFileAtomic((fs::path(options.plan_dir) / "plan.txt").string(), summary.text);
  return summary;
}

}  // namespace simslam
