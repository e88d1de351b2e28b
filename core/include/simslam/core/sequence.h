// Reading a TUM RGB-D layout sequence: the list of associated RGB and depth
// frames (associations file, or rgb.txt + depth.txt
// associated by time as TUM's associate.py does).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "simslam/core/dataset_format.h"  // SequenceCalibration, ReadSequenceCalibration

namespace simslam {

struct SequenceFrame {
  int64_t t_rgb_ns = 0;
  std::string rgb_path;  // joined with the sequence folder
  int64_t t_depth_ns = 0;
  std::string depth_path;
};

// The frames of SEQ_DIR in file order: from `associations_name` when it
// exists ("t_rgb rgb/x.png t_depth depth/x.png" lines), otherwise from rgb.txt
// and `depth_list_name` associated one-to-one by nearest timestamp within
// max_difference_s (greedy by smallest difference, as associate.py). Missing
// lists are an InputError naming the file; malformed lines name file:line.
std::vector<SequenceFrame> ReadSequenceFrames(const std::string& seq_dir,
                                              const std::string& associations_name = "associations.txt",
                                              const std::string& depth_list_name = "depth.txt",
                                              double max_difference_s = 0.02);

// Whether `dir` is a sequence folder (it has associations.txt or rgb.txt).
bool IsSequenceFolder(const std::string& dir);
// The sequence folders at or below `dir` (a sequence, a pair's first/ and
// second/, a set of pairs' set_k/first ...), relative to it ("" for `dir`
// itself), sorted; hidden folders are skipped.
std::vector<std::string> FindSequenceFolders(const std::string& dir);

}  // namespace simslam
