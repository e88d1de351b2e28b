// Incremental bag of binary words (LSH on ORB bits), inverted index and
// tf-idf cosine scoring with a temporal-consistency filter (see
// place_recognition.h).
#include "simslam/slam/place_recognition.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>
#include <utility>

#include "simslam/core/error.h"
#include "simslam/core/rng.h"

namespace simslam {
namespace {

constexpr int kDescriptorBytes = 32;
constexpr int kDescriptorBits = 8 * kDescriptorBytes;
// A word is (table << 32 | key), so a key must fit in 32 bits.
constexpr int kMaxBitsPerWord = 32;
// Enough tables to push recall near 1 at a few bit flips; more only cost time.
constexpr int kMaxTables = 64;

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// One distinct word of a keyframe or query and how often it occurs there.
struct WordCount {
  uint64_t word = 0;
  int count = 0;
};

struct Posting {
  int keyframe = 0;  // index into Impl::keyframes, not the caller's id
  float tf = 0.0f;   // count / total words of the keyframe
};

// Better first: higher score, then lower id, so equal scores come out in a
// fixed order whatever the traversal order was.
bool Better(const PlaceCandidate& a, const PlaceCandidate& b) {
  if (a.score != b.score) return a.score > b.score;
  return a.keyframe_id < b.keyframe_id;
}

}  // namespace

bool PlaceRecognitionOptions::IsValid(std::string* why) const {
  if (num_tables < 1 || num_tables > kMaxTables) {
    return Fail(why, "num_tables: must be in [1, " + std::to_string(kMaxTables) + "]");
  }
  if (bits_per_word < 1 || bits_per_word > kMaxBitsPerWord) {
    return Fail(why, "bits_per_word: must be in [1, " + std::to_string(kMaxBitsPerWord) + "]");
  }
  if (exclude_recent < 0) return Fail(why, "exclude_recent: must be >= 0");
  if (!(min_relative_score >= 0.0 && min_relative_score <= 1.0)) {
    return Fail(why, "min_relative_score: must be in [0, 1]");
  }
  if (!(min_score >= 0.0 && min_score <= 1.0)) return Fail(why, "min_score: must be in [0, 1]");
  if (consistency_queries < 1) return Fail(why, "consistency_queries: must be >= 1");
  if (consistency_window < 0) return Fail(why, "consistency_window: must be >= 0");
  return true;
}

struct PlaceDatabase::Impl {
  struct Keyframe {
    int id = 0;
    // |d|^2 = sum_w tf_w^2 (log N - log n_w)^2 expanded in log N, so the norm
    // under the current idf costs O(1) per keyframe at query time:
    // |d|^2 = L^2 a - 2 L b + c with a = sum tf^2, b = sum tf^2 log n,
    // c = sum tf^2 (log n)^2. b and c change only when a word the keyframe
    // has gains a keyframe, which Add visits anyway.
    double a = 0.0;
    double b = 0.0;
    double c = 0.0;
  };

  explicit Impl(const PlaceRecognitionOptions& o) : options(o) {
    std::string why;
    if (!options.IsValid(&why)) throw InputError("place_recognition." + why);
    Rng rng(options.seed);
    bit_positions.resize(static_cast<size_t>(options.num_tables) * options.bits_per_word);
    for (int t = 0; t < options.num_tables; ++t) {
      // Distinct positions within a table (partial Fisher-Yates): a repeated
      // bit would only shorten the word.
      int all[kDescriptorBits];
      for (int i = 0; i < kDescriptorBits; ++i) all[i] = i;
      for (int i = 0; i < options.bits_per_word; ++i) {
        const int j = static_cast<int>(rng.UniformInt(i, kDescriptorBits - 1));
        std::swap(all[i], all[j]);
        bit_positions[static_cast<size_t>(t) * options.bits_per_word + i] = all[i];
      }
    }
  }

  // The distinct words of `descriptors`, sorted by word, with counts.
  std::vector<WordCount> Words(const cv::Mat& descriptors) const {
    std::vector<WordCount> bag;
    if (descriptors.empty()) return bag;
    SIMSLAM_CHECK(descriptors.type() == CV_8U && descriptors.cols == kDescriptorBytes);
    std::vector<uint64_t> words;
    words.reserve(static_cast<size_t>(descriptors.rows) * options.num_tables);
    for (int r = 0; r < descriptors.rows; ++r) {
      const uint8_t* row = descriptors.ptr<uint8_t>(r);
      const int* position = bit_positions.data();
      for (int t = 0; t < options.num_tables; ++t) {
        uint64_t key = 0;
        for (int i = 0; i < options.bits_per_word; ++i, ++position) {
          key = (key << 1) | ((row[*position >> 3] >> (*position & 7)) & 1u);
        }
        words.push_back((static_cast<uint64_t>(t) << 32) | key);
      }
    }
    std::sort(words.begin(), words.end());
    for (uint64_t w : words) {
      if (bag.empty() || bag.back().word != w) bag.push_back({w, 0});
      ++bag.back().count;
    }
    return bag;
  }

  double NormSquared(const Keyframe& kf, double log_n) const {
    return std::max(0.0, log_n * log_n * kf.a - 2.0 * log_n * kf.b + kf.c);
  }

  void Add(int keyframe_id, const cv::Mat& descriptors) {
    // Non-negative ids leave -1 free to mean "none" (relocalisation queries,
    // recent_best).
    SIMSLAM_CHECK(keyframe_id >= 0 && (keyframes.empty() || keyframe_id > keyframes.back().id));
    const std::vector<WordCount> bag = Words(descriptors);
    const int index = static_cast<int>(keyframes.size());
    Keyframe kf;
    kf.id = keyframe_id;
    const double total =
        descriptors.empty() ? 1.0 : static_cast<double>(descriptors.rows) * options.num_tables;
    for (const WordCount& wc : bag) {
      auto [it, inserted] = word_index.try_emplace(wc.word, static_cast<int>(postings.size()));
      if (inserted) postings.emplace_back();
      std::vector<Posting>& list = postings[it->second];
      const double log_old = list.empty() ? 0.0 : std::log(static_cast<double>(list.size()));
      const double log_new = std::log(static_cast<double>(list.size() + 1));
      for (const Posting& p : list) {
        Keyframe& other = keyframes[p.keyframe];
        const double tf2 = static_cast<double>(p.tf) * p.tf;
        other.b += tf2 * (log_new - log_old);
        other.c += tf2 * (log_new * log_new - log_old * log_old);
      }
      const float tf = static_cast<float>(wc.count / total);
      list.push_back({index, tf});
      const double tf2 = static_cast<double>(tf) * tf;
      kf.a += tf2;
      kf.b += tf2 * log_new;
      kf.c += tf2 * log_new * log_new;
    }
    keyframes.push_back(kf);
  }

  std::vector<PlaceCandidate> Query(const cv::Mat& descriptors, int query_id, int max_results) const {
    SIMSLAM_CHECK(max_results >= 0);
    std::vector<PlaceCandidate> top;
    if (keyframes.empty() || max_results == 0) return top;
    const std::vector<WordCount> bag = Words(descriptors);
    if (bag.empty()) return top;
    const double total = static_cast<double>(descriptors.rows) * options.num_tables;
    const double log_n = std::log(static_cast<double>(keyframes.size()));
    std::vector<double> dot(keyframes.size(), 0.0);
    double query_norm2 = 0.0;
    for (const WordCount& wc : bag) {
      const auto it = word_index.find(wc.word);
      if (it == word_index.end()) {
        // A word no keyframe has is weighted like one that a single keyframe
        // has (idf log N): it matches nothing but still counts in |q|, so a
        // view that is mostly new scores low. Leaving it out scored random
        // views up to 0.031 against 0.02 with it (50 random places, see the
        // test), against >= 0.45 for a revisit either way.
        const double unseen_weight = wc.count / total * log_n;
        query_norm2 += unseen_weight * unseen_weight;
        continue;
      }
      const std::vector<Posting>& list = postings[it->second];
      const double idf = log_n - std::log(static_cast<double>(list.size()));
      if (idf <= 0.0) continue;  // in every keyframe: no information
      const double query_weight = wc.count / total * idf;
      query_norm2 += query_weight * query_weight;
      const double factor = query_weight * idf;
      for (const Posting& p : list) dot[p.keyframe] += factor * p.tf;
    }
    if (query_norm2 <= 0.0) return top;
    const double query_norm = std::sqrt(query_norm2);
    // A heap ordered by Better has the worst kept candidate on top, so the
    // best `max_results` are kept without sorting every keyframe.
    top.reserve(static_cast<size_t>(max_results) + 1);
    for (size_t i = 0; i < keyframes.size(); ++i) {
      if (dot[i] <= 0.0) continue;
      const Keyframe& kf = keyframes[i];
      if (query_id >= 0 && std::abs(kf.id - query_id) <= options.exclude_recent) continue;
      const double norm2 = NormSquared(kf, log_n);
      if (norm2 <= 0.0) continue;
      // Rounding can lift a perfect match a few ulps above 1.
      const PlaceCandidate candidate{kf.id, std::min(1.0, dot[i] / (query_norm * std::sqrt(norm2)))};
      if (static_cast<int>(top.size()) == max_results) {
        if (!Better(candidate, top.front())) continue;
        std::pop_heap(top.begin(), top.end(), Better);
        top.pop_back();
      }
      top.push_back(candidate);
      std::push_heap(top.begin(), top.end(), Better);
    }
    std::sort(top.begin(), top.end(), Better);
    return top;
  }

  std::vector<PlaceCandidate> DetectLoop(const cv::Mat& descriptors, int query_id, int max_results) {
    SIMSLAM_CHECK(max_results >= 1);
    std::vector<PlaceCandidate> candidates = Query(descriptors, query_id, max_results);
    const bool has_best = !candidates.empty() && candidates.front().score >= options.min_score;
    // A query without a passing candidate breaks the chain of consistent ones.
    recent_best.push_back(has_best ? candidates.front().keyframe_id : -1);
    while (static_cast<int>(recent_best.size()) > options.consistency_queries) recent_best.pop_front();
    if (!has_best || static_cast<int>(recent_best.size()) < options.consistency_queries) return {};
    const auto [lo, hi] = std::minmax_element(recent_best.begin(), recent_best.end());
    if (*lo < 0 || *hi - *lo > options.consistency_window) return {};
    const double threshold =
        std::max(options.min_score, options.min_relative_score * candidates.front().score);
    std::erase_if(candidates, [threshold](const PlaceCandidate& c) { return c.score < threshold; });
    return candidates;
  }

  PlaceRecognitionOptions options;
  // bits_per_word positions per table, table-major.
  std::vector<int> bit_positions;
  std::unordered_map<uint64_t, int> word_index;  // word -> index into postings
  std::vector<std::vector<Posting>> postings;    // the inverted index
  std::vector<Keyframe> keyframes;               // in Add order, ids increasing
  // Best candidate id of each recent DetectLoop call, -1 where none passed.
  std::deque<int> recent_best;
};

PlaceDatabase::PlaceDatabase(const PlaceRecognitionOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
PlaceDatabase::~PlaceDatabase() = default;
PlaceDatabase::PlaceDatabase(PlaceDatabase&&) noexcept = default;
PlaceDatabase& PlaceDatabase::operator=(PlaceDatabase&&) noexcept = default;

void PlaceDatabase::Add(int keyframe_id, const cv::Mat& descriptors) { impl_->Add(keyframe_id, descriptors); }

std::vector<PlaceCandidate> PlaceDatabase::Query(const cv::Mat& descriptors, int query_id,
                                                 int max_results) const {
  return impl_->Query(descriptors, query_id, max_results);
}

std::vector<PlaceCandidate> PlaceDatabase::DetectLoop(const cv::Mat& descriptors, int query_id,
                                                      int max_results) {
  return impl_->DetectLoop(descriptors, query_id, max_results);
}

size_t PlaceDatabase::size() const { return impl_->keyframes.size(); }
size_t PlaceDatabase::word_count() const { return impl_->word_index.size(); }

}  // namespace simslam
