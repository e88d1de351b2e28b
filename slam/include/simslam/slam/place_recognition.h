// Appearance-based place recognition for loop closure and relocalisation: an
// incremental bag of binary words (no pre-trained vocabulary exists here),
// with an inverted index, tf-idf scoring and a temporal-consistency check.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace simslam {

struct PlaceRecognitionOptions {
  // Words come from locality-sensitive hashing of the 256-bit ORB
  // descriptors: each of `num_tables` tables reads `bits_per_word` fixed,
  // seeded bit positions, so similar descriptors (small Hamming distance)
  // share words in most tables. The vocabulary grows as keyframes arrive.
  int num_tables = 4;
  int bits_per_word = 16;
  uint64_t seed = 7;  // which bit positions the tables read
  // Query: keyframes whose id is within `exclude_recent` of the query's are
  // never candidates for a loop (they are its neighbours, not a revisit).
  int exclude_recent = 20;
  // A candidate's score must reach this fraction of the best score in the
  // query, and this absolute tf-idf cosine similarity.
  double min_relative_score = 0.75;
  double min_score = 0.02;
  // Temporal consistency: a loop is reported only after this many
  // consecutive queries whose best candidates lie within `consistency_window`
  // keyframe ids of each other (ORB-SLAM's covisibility-group check, by id).
  int consistency_queries = 3;
  int consistency_window = 5;

  bool IsValid(std::string* why) const;
};

struct PlaceCandidate {
  int keyframe_id = -1;
  double score = 0.0;  // tf-idf cosine similarity in [0, 1]
};

class PlaceDatabase {
 public:
  // Throws InputError for options that fail IsValid.
  explicit PlaceDatabase(const PlaceRecognitionOptions& options);
  ~PlaceDatabase();
  PlaceDatabase(PlaceDatabase&&) noexcept;
  PlaceDatabase& operator=(PlaceDatabase&&) noexcept;

  // Adds a keyframe's ORB descriptors (CV_8U, N x 32); ids must be >= 0 and
  // increase (both checked).
  void Add(int keyframe_id, const cv::Mat& descriptors);
  // The best `max_results` keyframes by score, best first; keyframes with
  // |id - query_id| <= exclude_recent are skipped when query_id >= 0 (pass
  // -1 for relocalisation, which may match any keyframe).
  std::vector<PlaceCandidate> Query(const cv::Mat& descriptors, int query_id, int max_results) const;
  // Query plus the temporal-consistency filter and score thresholds: the
  // candidates to verify geometrically for keyframe `query_id`, or empty.
  // Call once per new keyframe, in order.
  std::vector<PlaceCandidate> DetectLoop(const cv::Mat& descriptors, int query_id, int max_results = 3);

  size_t size() const;        // keyframes added
  size_t word_count() const;  // distinct words seen so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simslam
