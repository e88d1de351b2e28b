// `simslam info DATASET`: what manifest.json, pair.json and calibration.yaml
// say, in a human form, and the folder checked against its manifest.
#pragma once

#include <string>
#include <vector>

namespace simslam {

struct InfoOptions {
  // Read every listed file and compare its FNV-1a hash with the manifest's
  // (catches a file replaced by one of the same size); false checks that
  // each file exists with its listed size only, which is instant on a
  // multi-gigabyte dataset.
  bool hashes = true;
};

struct InfoReport {
  std::string text;                   // the human summary, several lines
  std::vector<std::string> problems;  // one line each: "first/rgb/0.100000.png: missing"
  bool complete() const { return problems.empty(); }
};

// InputError only when DIR is not a folder; everything else that is wrong
// with it is a problem in the report.
InfoReport InspectDataset(const std::string& dir, const InfoOptions& options = {});

}  // namespace simslam
