// TUM-layout sequence reading (see sequence.h).
#include "simslam/core/sequence.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "simslam/core/error.h"
#include "simslam/core/tum.h"

namespace simslam {
namespace {
namespace fs = std::filesystem;

struct StampedFile {
  int64_t t_ns = 0;
  std::string path;
};

// Data lines of a TUM list file, split into fields; '#' comments skipped.
std::vector<std::pair<int, std::vector<std::string>>> DataLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open");
  std::vector<std::pair<int, std::vector<std::string>>> lines;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> parts;
    for (std::string part; fields >> part;) parts.push_back(part);
    lines.emplace_back(number, std::move(parts));
  }
  return lines;
}

std::string Where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::vector<StampedFile> ReadFileList(const fs::path& seq, const std::string& name) {
  const std::string path = (seq / name).string();
  std::vector<StampedFile> files;
  StampReader stamps;
  for (const auto& [line, parts] : DataLines(path)) {
    if (parts.size() != 2) {
      throw InputError(path + ":" + std::to_string(line) + ": expected 'timestamp filename', got " +
                       std::to_string(parts.size()) + " fields");
    }
    files.push_back({stamps.Read(parts[0], Where(path, line)), (seq / parts[1]).string()});
  }
  return files;
}

}  // namespace

std::vector<SequenceFrame> ReadSequenceFrames(const std::string& seq_dir,
                                              const std::string& associations_name,
                                              const std::string& depth_list_name, double max_difference_s) {
  const fs::path seq(seq_dir);
  std::vector<SequenceFrame> frames;
  std::error_code ec;
  if (fs::is_regular_file(seq / associations_name, ec)) {
    const std::string path = (seq / associations_name).string();
    StampReader stamps;
    for (const auto& [line, parts] : DataLines(path)) {
      if (parts.size() != 4) {
        throw InputError(path + ":" + std::to_string(line) +
                         ": expected 't_rgb rgb_file t_depth depth_file', got " +
                         std::to_string(parts.size()) + " fields");
      }
      const int64_t t_rgb_ns = stamps.Read(parts[0], Where(path, line));
      const int64_t t_depth_ns = stamps.Read(parts[2], Where(path, line));
      frames.push_back({t_rgb_ns, (seq / parts[1]).string(), t_depth_ns, (seq / parts[3]).string()});
    }
    return frames;
  }
  if (!fs::is_regular_file(seq / "rgb.txt", ec) || !fs::is_regular_file(seq / depth_list_name, ec)) {
    throw InputError(seq_dir + ": no " + associations_name + " and no rgb.txt + " + depth_list_name +
                     ": not a TUM RGB-D sequence folder");
  }
  const std::vector<StampedFile> rgb = ReadFileList(seq, "rgb.txt");
  const std::vector<StampedFile> depth = ReadFileList(seq, depth_list_name);
  // associate.py: all pairs within the limit, taken greedily by difference.
  const int64_t max_difference_ns = SecondsToNs(max_difference_s);
  std::vector<std::tuple<int64_t, size_t, size_t>> pairs;
  size_t lo = 0;
  for (size_t i = 0; i < rgb.size(); ++i) {
    while (lo < depth.size() && depth[lo].t_ns < rgb[i].t_ns - max_difference_ns) ++lo;
    for (size_t j = lo; j < depth.size() && depth[j].t_ns <= rgb[i].t_ns + max_difference_ns; ++j) {
      pairs.emplace_back(std::llabs(depth[j].t_ns - rgb[i].t_ns), i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> rgb_used(rgb.size()), depth_used(depth.size());
  std::vector<std::pair<size_t, size_t>> matches;
  for (const auto& [difference, i, j] : pairs) {
    if (rgb_used[i] || depth_used[j]) continue;
    rgb_used[i] = depth_used[j] = true;
    matches.emplace_back(i, j);
  }
  std::sort(matches.begin(), matches.end());
  for (const auto& [i, j] : matches)
    frames.push_back({rgb[i].t_ns, rgb[i].path, depth[j].t_ns, depth[j].path});
  return frames;
}

bool IsSequenceFolder(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / "associations.txt", ec) ||
         fs::is_regular_file(fs::path(dir) / "rgb.txt", ec);
}

std::vector<std::string> FindSequenceFolders(const std::string& dir) {
  if (IsSequenceFolder(dir)) return {""};
  std::vector<std::string> found;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_directory(ec)) continue;
    const std::string name = it->path().filename().string();
    if (!name.empty() && name[0] == '.') {
      it.disable_recursion_pending();
    } else if (IsSequenceFolder(it->path().string())) {
      found.push_back(fs::relative(it->path(), dir).generic_string());
      it.disable_recursion_pending();
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace simslam
