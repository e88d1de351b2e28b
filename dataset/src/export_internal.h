// What the export files share: number formatting, file copies, the frame
// rate, where a sequence goes, and the MAOMaps writer's entry point.
#pragma once

#include <filesystem>
#include <string>

#include "simslam/dataset/export.h"

namespace simslam::export_internal {

// ORB-SLAM's Camera.bf for RGB-D input: a Kinect-like 8 cm baseline, so its
// ThDepth 40 means "close" below 3.2 m as in TUM1.yaml.
inline constexpr double kOrbSlamBaseline = 0.08;

// Shortest text that reads back as the same double.
std::string Num(double value);
// Integer nanoseconds, as EuRoC names files.
std::string NanoStamp(int64_t t_ns);
// Copies a file, creating the folders; InputError naming both paths.
void CopyInto(const std::string& from, const std::filesystem::path& to);
double RateHz(const DatasetSequence& seq);
std::filesystem::path SequenceRoot(const Dataset& dataset, const DatasetSequence& seq,
                                   const std::filesystem::path& out);

// export_maomaps.cc.
void ExportMaomaps(const Dataset& dataset, const std::filesystem::path& out, ExportSummary* summary);

}  // namespace simslam::export_internal
