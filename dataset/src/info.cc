// The human summary of a dataset and its completeness check (see info.h).
#include "simslam/dataset/info.h"

#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "simslam/core/dataset_format.h"
#include "simslam/core/error.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

[[gnu::format(printf, 2, 3)]] void Add(std::string* text, const char* format, ...) {
  char line[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(line, sizeof line, format, args);
  va_end(args);
  *text += line;
}

std::string Entries(const std::vector<CalibrationEntry>& entries) {
  std::string out;
  for (const CalibrationEntry& entry : entries) {
    if (entry.key == "seed") continue;
    if (!out.empty()) out += ", ";
    out += entry.key + " ";
    if (entry.list) out += "[";
    for (size_t i = 0; i < entry.values.size(); ++i) out += (i ? ", " : "") + entry.values[i];
    if (entry.list) out += "]";
  }
  return out;
}

std::string Count(const std::optional<int64_t>& value) {
  return value ? std::to_string(*value) : std::string("(not recorded)");
}

void DescribeSequence(const fs::path& dir, const std::string& indent, std::string* text) {
  const DatasetManifest m = ReadDatasetManifest(dir.string());
  Add(text, "%ssimslam %s, made by %s%s%s\n", indent.c_str(), m.version.c_str(), m.source.c_str(),
      m.config_file.empty() ? "" : " from ", m.config_file.c_str());
  if (m.seed) {
    Add(text, "%sseed %llu", indent.c_str(), static_cast<unsigned long long>(*m.seed));
    if (!m.scene_name.empty()) {
      Add(text, "; scene '%s'", m.scene_name.c_str());
      if (m.scene_seed) Add(text, " (seed %llu)", static_cast<unsigned long long>(*m.scene_seed));
      if (m.scene_triangles) Add(text, ", %lld triangles", static_cast<long long>(*m.scene_triangles));
    }
    *text += "\n";
  }
  if (m.frames) {
    Add(text, "%sframes: %lld", indent.c_str(), static_cast<long long>(*m.frames));
    if (m.duration_s && *m.duration_s > 0.0 && *m.frames > 1) {
      Add(text, " at %.3g Hz over %.2f s", static_cast<double>(*m.frames - 1) / *m.duration_s, *m.duration_s);
    }
    if (m.length_m) Add(text, ", path %.2f m", *m.length_m);
    if (m.camera_height_m) Add(text, ", camera height %.2f m", *m.camera_height_m);
    *text += "\n";
  }
  const fs::path calibration_path = dir / "calibration.yaml";
  std::error_code ec;
  if (fs::is_regular_file(calibration_path, ec)) {
    const SequenceCalibration c = ReadSequenceCalibration(calibration_path.string());
    Add(text, "%scamera: %dx%d, fx %s fy %s cx %s cy %s, distortion %s\n", indent.c_str(), c.camera.width,
        c.camera.height, FormatShortest(c.camera.fx).c_str(), FormatShortest(c.camera.fy).c_str(),
        FormatShortest(c.camera.cx).c_str(), FormatShortest(c.camera.cy).c_str(),
        DistortionModelName(c.camera.distortion));
    Add(text, "%sdepth: depth/ depth_z x%s (exact)", indent.c_str(), FormatShortest(c.depth_scale).c_str());
    if (c.has_range) *text += "; range/ Euclidean range EXR (exact)";
    if (c.has_depth_sensor) *text += "; depth_sensor/ depth_z from the sensor model";
    if (c.max_range_m) Add(text, " (max range %s m)", FormatShortest(*c.max_range_m).c_str());
    *text += "\n";
    if (!c.depth_sensor.empty())
      Add(text, "%sdepth sensor model: %s\n", indent.c_str(), Entries(c.depth_sensor).c_str());
    if (!c.rgb_sensor.empty())
      Add(text, "%sRGB sensor model: %s\n", indent.c_str(), Entries(c.rgb_sensor).c_str());
  }
  Add(text, "%sGT cloud: %s points", indent.c_str(), Count(m.gt_cloud_points).c_str());
  if (m.gt_surface_points && *m.gt_surface_points > 0)
    Add(text, "; surface samples %lld", static_cast<long long>(*m.gt_surface_points));
  if (m.grid_occupied_cells)
    Add(text, "; GT grid %s occupied, %s free cells", Count(m.grid_occupied_cells).c_str(),
        Count(m.grid_free_cells).c_str());
  Add(text, "\n%smanifest lists %zu files\n", indent.c_str(), m.files.size());
}

}  // namespace

InfoReport InspectDataset(const std::string& dir, const InfoOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder");
  InfoReport report;
  report.problems = CheckDataset(dir, options.hashes);
  const fs::path root(dir);
  std::string& text = report.text;
  const bool pair = IsPairFolder(dir);
  Add(&text, "%s: simslam %s\n", dir.c_str(), pair ? "MAOMaps-like pair" : "sequence");
  // What can be said is said even when parts are missing: each block reads
  // what it needs and the problems list says what was not there.
  auto guarded = [&](const std::function<void()>& describe) {
    try {
      describe();
    } catch (const InputError& e) {
      Add(&text, "  (%s)\n", e.what());
    }
  };
  if (pair) {
    guarded([&] {
      const PairInfo p = ReadPairInfo(dir);
      Add(&text,
          "  IoU %.3f of observed floor cells at %s m (estimate %.3f, wanted [%.2f, %.2f]: %s), attempt %d\n",
          p.iou, FormatShortest(p.iou_resolution_m).c_str(), p.iou_estimate, p.iou_min, p.iou_max,
          p.iou_in_range ? "in range" : "OUT OF RANGE", p.attempt);
      Add(&text, "  first %lld frames, %.2f m; second %lld frames, %.2f m; merged GT cloud %lld points\n",
          static_cast<long long>(p.first.frames), p.first.length_m, static_cast<long long>(p.second.frames),
          p.second.length_m, static_cast<long long>(p.merged_gt_cloud_points));
    });
    for (const char* name : {"first", "second"}) {
      Add(&text, "%s/:\n", name);
      guarded([&] { DescribeSequence(root / name, "  ", &text); });
    }
  } else {
    guarded([&] { DescribeSequence(root, "  ", &text); });
  }
  if (report.complete()) {
    Add(&text, "complete: every file the manifest%s is present with its %s\n", pair ? "s list" : " lists",
        options.hashes ? "size and FNV-1a hash" : "size (hashes not checked: --sizes-only)");
  } else {
    Add(&text, "INCOMPLETE: %zu problem%s (listed on stderr)\n", report.problems.size(),
        report.problems.size() == 1 ? "" : "s");
  }
  return report;
}

}  // namespace simslam
