// Place recognition on synthetic ORB descriptors: 50 random "places", and
// revisits that keep 70% of a place's descriptors with a few bit flips each
// (the rest replaced), so the right answer of every query is known.
#include "simslam/slam/place_recognition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "simslam/core/rng.h"
#include "test_support.h"

namespace simslam {
namespace {

constexpr int kPlaces = 50;
constexpr int kDescriptorsPerPlace = 500;
constexpr int kFlipsPerDescriptor = 5;  // of 256 bits: a typical ORB re-detection
constexpr double kReplacedFraction = 0.3;
// The tf weights are stored as float, so a keyframe against its own
// descriptors scores 1 to float precision, not double.
constexpr double kSelfScoreTol = 1e-6;
// A revisit must beat the best wrong place clearly, not by luck of the seed.
constexpr double kMinScoreMargin = 3.0;
// Revisit queries get ids far from every keyframe, so exclude_recent does not
// interfere unless a test wants it to.
constexpr int kRevisitIdBase = 1000;

cv::Mat RandomDescriptors(Rng* rng, int count) {
  cv::Mat descriptors(count, 32, CV_8U);
  for (int r = 0; r < count; ++r) {
    for (int c = 0; c < 32; ++c) descriptors.at<uint8_t>(r, c) = static_cast<uint8_t>(rng->NextU64());
  }
  return descriptors;
}

cv::Mat Revisit(const cv::Mat& place, Rng* rng) {
  cv::Mat revisit = place.clone();
  for (int r = 0; r < revisit.rows; ++r) {
    uint8_t* row = revisit.ptr<uint8_t>(r);
    if (rng->Bernoulli(kReplacedFraction)) {
      for (int c = 0; c < 32; ++c) row[c] = static_cast<uint8_t>(rng->NextU64());
      continue;
    }
    // Distinct bits, so the Hamming distance is exactly kFlipsPerDescriptor.
    int flipped[kFlipsPerDescriptor];
    for (int f = 0; f < kFlipsPerDescriptor; ++f) {
      bool repeat = true;
      while (repeat) {
        flipped[f] = static_cast<int>(rng->UniformInt(0, 255));
        repeat = std::find(flipped, flipped + f, flipped[f]) != flipped + f;
      }
      row[flipped[f] / 8] ^= static_cast<uint8_t>(1u << (flipped[f] % 8));
    }
  }
  return revisit;
}

class PlaceRecognitionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(42);
    for (int p = 0; p < kPlaces; ++p) places_.push_back(RandomDescriptors(&rng, kDescriptorsPerPlace));
    Rng revisit_rng(43);
    for (int p = 0; p < kPlaces; ++p) revisits_.push_back(Revisit(places_[p], &revisit_rng));
  }

  // Keyframe id p holds place p.
  PlaceDatabase Database(const PlaceRecognitionOptions& options = {}) const {
    PlaceDatabase database(options);
    for (int p = 0; p < kPlaces; ++p) database.Add(p, places_[p]);
    return database;
  }

  std::vector<cv::Mat> places_;
  std::vector<cv::Mat> revisits_;
};

TEST_F(PlaceRecognitionTest, QueryRanksTheRevisitedPlaceFirst) {
  const PlaceDatabase database = Database();
  ASSERT_EQ(database.size(), static_cast<size_t>(kPlaces));
  for (int p = 0; p < kPlaces; ++p) {
    const std::vector<PlaceCandidate> candidates = database.Query(revisits_[p], kRevisitIdBase + p, 3);
    ASSERT_EQ(candidates.size(), 3u) << "place " << p;
    EXPECT_EQ(candidates[0].keyframe_id, p);
    EXPECT_GT(candidates[0].score, kMinScoreMargin * candidates[1].score) << "place " << p;
    EXPECT_LE(candidates[0].score, 1.0);
    EXPECT_GE(candidates[1].score, candidates[2].score);
  }
}

TEST_F(PlaceRecognitionTest, KeyframeMatchesItselfWithScoreOne) {
  const PlaceDatabase database = Database();
  const std::vector<PlaceCandidate> candidates = database.Query(places_[7], -1, 1);
  ASSERT_EQ(candidates.size(), 1u);
  EXPECT_EQ(candidates[0].keyframe_id, 7);
  EXPECT_NEAR(candidates[0].score, 1.0, kSelfScoreTol);
}

TEST_F(PlaceRecognitionTest, ExcludeRecentSkipsNeighboursButNotRelocalisation) {
  PlaceRecognitionOptions options;
  options.exclude_recent = 20;
  const PlaceDatabase database = Database(options);
  // Query id 35 makes keyframes 15..55 neighbours, place 30 among them.
  const std::vector<PlaceCandidate> candidates = database.Query(revisits_[30], 35, kPlaces);
  ASSERT_FALSE(candidates.empty());
  for (const PlaceCandidate& c : candidates) EXPECT_GT(std::abs(c.keyframe_id - 35), 20) << c.keyframe_id;
  EXPECT_EQ(candidates.size(), 15u);  // ids 0..14 remain, all with some chance word overlap
  // Relocalisation (-1) may match anything.
  EXPECT_EQ(database.Query(revisits_[30], -1, 1).at(0).keyframe_id, 30);
}

TEST_F(PlaceRecognitionTest, DetectLoopWaitsForConsistentQueries) {
  PlaceRecognitionOptions options;
  options.consistency_queries = 3;
  options.consistency_window = 5;
  PlaceDatabase database = Database(options);
  // Keyframes 100, 101, 102 revisit places 10, 11, 12: the best candidates
  // span 2 ids, inside the window, but only the third query completes the run.
  for (int k = 0; k < 3; ++k) {
    const int query_id = 100 + k;
    const std::vector<PlaceCandidate> loop = database.DetectLoop(revisits_[10 + k], query_id);
    if (k < 2) {
      EXPECT_TRUE(loop.empty()) << "query " << k << " reported before the run was complete";
    } else {
      ASSERT_FALSE(loop.empty());
      EXPECT_EQ(loop[0].keyframe_id, 12);
      // The other places are unrelated: none comes near 75% of the best.
      EXPECT_EQ(loop.size(), 1u);
    }
    database.Add(query_id, revisits_[10 + k]);
  }
  // The run goes on while the revisit does.
  const std::vector<PlaceCandidate> next = database.DetectLoop(revisits_[13], 103);
  ASSERT_FALSE(next.empty());
  EXPECT_EQ(next[0].keyframe_id, 13);
}

TEST_F(PlaceRecognitionTest, InconsistentBestCandidatesReportNothing) {
  PlaceDatabase database = Database();
  // Each query alone is a clear revisit, but 10, 40, 11, 41 jump across the
  // map: no three consecutive best candidates lie within 5 ids.
  const int sequence[] = {10, 40, 11, 41, 12};
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(database.DetectLoop(revisits_[sequence[k]], 100 + k).empty()) << "query " << k;
    EXPECT_EQ(database.Query(revisits_[sequence[k]], 100 + k, 1).at(0).keyframe_id, sequence[k]);
  }
}

TEST_F(PlaceRecognitionTest, UnrelatedDescriptorsGiveNoLoop) {
  PlaceDatabase database = Database();
  Rng rng(99);
  double best_unrelated = 0.0;
  for (int k = 0; k < 30; ++k) {
    const cv::Mat unrelated = RandomDescriptors(&rng, kDescriptorsPerPlace);
    const int query_id = 100 + k;
    EXPECT_TRUE(database.DetectLoop(unrelated, query_id).empty()) << "query " << k;
    const std::vector<PlaceCandidate> candidates = database.Query(unrelated, query_id, 1);
    if (!candidates.empty()) best_unrelated = std::max(best_unrelated, candidates[0].score);
    database.Add(query_id, unrelated);
  }
  // Chance word collisions score well below min_score, which is what keeps
  // a run of unrelated queries from ever looking consistent.
  EXPECT_LT(best_unrelated, PlaceRecognitionOptions{}.min_score);
}

TEST_F(PlaceRecognitionTest, SameSeedGivesIdenticalScores) {
  const PlaceDatabase a = Database();
  const PlaceDatabase b = Database();
  PlaceRecognitionOptions other_seed;
  other_seed.seed = 8;
  const PlaceDatabase c = Database(other_seed);
  bool seed_changed_something = false;
  for (int p = 0; p < kPlaces; p += 7) {
    const std::vector<PlaceCandidate> from_a = a.Query(revisits_[p], -1, 5);
    const std::vector<PlaceCandidate> from_b = b.Query(revisits_[p], -1, 5);
    const std::vector<PlaceCandidate> from_c = c.Query(revisits_[p], -1, 5);
    ASSERT_EQ(from_a.size(), from_b.size());
    for (size_t i = 0; i < from_a.size(); ++i) {
      EXPECT_EQ(from_a[i].keyframe_id, from_b[i].keyframe_id);
      EXPECT_EQ(from_a[i].score, from_b[i].score);  // bit-identical, not merely close
    }
    if (from_c.empty() || from_c[0].score != from_a[0].score) seed_changed_something = true;
  }
  EXPECT_TRUE(seed_changed_something) << "the seed does not choose the bit positions";
}

TEST(PlaceDatabase, TiesGoToTheLowerId) {
  Rng rng(5);
  const cv::Mat view = RandomDescriptors(&rng, 100);
  PlaceDatabase database(PlaceRecognitionOptions{});
  database.Add(3, view);
  database.Add(9, view);
  database.Add(12, RandomDescriptors(&rng, 100));
  const std::vector<PlaceCandidate> candidates = database.Query(view, -1, 2);
  ASSERT_EQ(candidates.size(), 2u);
  EXPECT_EQ(candidates[0].keyframe_id, 3);
  EXPECT_EQ(candidates[1].keyframe_id, 9);
  EXPECT_EQ(candidates[0].score, candidates[1].score);
}

TEST(PlaceDatabase, CountsOneWordPerTablePerDistinctDescriptor) {
  Rng rng(6);
  const cv::Mat one = RandomDescriptors(&rng, 1);
  PlaceRecognitionOptions options;
  options.num_tables = 6;
  PlaceDatabase database(options);
  cv::Mat twice;
  cv::vconcat(one, one, twice);
  database.Add(0, twice);
  EXPECT_EQ(database.word_count(), 6u);
  database.Add(1, one);
  EXPECT_EQ(database.word_count(), 6u);
  EXPECT_EQ(database.size(), 2u);
  // In every keyframe, the words carry no information (idf 0): no candidates.
  EXPECT_TRUE(database.Query(one, -1, 5).empty());
}

TEST(PlaceDatabase, EmptyDatabaseOrQueryGivesNoCandidates) {
  Rng rng(7);
  PlaceDatabase database(PlaceRecognitionOptions{});
  EXPECT_TRUE(database.Query(RandomDescriptors(&rng, 10), -1, 3).empty());
  database.Add(0, RandomDescriptors(&rng, 10));
  database.Add(1, RandomDescriptors(&rng, 10));
  EXPECT_TRUE(database.Query(cv::Mat(), -1, 3).empty());
}

TEST(PlaceRecognitionOptions, IsValidRejectsBadOptions) {
  std::string why;
  EXPECT_TRUE(PlaceRecognitionOptions{}.IsValid(&why)) << why;
  const auto rejects = [](auto mutate, const std::string& field) {
    PlaceRecognitionOptions options;
    mutate(options);
    std::string reason;
    EXPECT_FALSE(options.IsValid(&reason)) << field;
    EXPECT_NE(reason.find(field), std::string::npos) << reason;
  };
  rejects([](PlaceRecognitionOptions& o) { o.num_tables = 0; }, "num_tables");
  rejects([](PlaceRecognitionOptions& o) { o.bits_per_word = 0; }, "bits_per_word");
  rejects([](PlaceRecognitionOptions& o) { o.bits_per_word = 33; }, "bits_per_word");
  rejects([](PlaceRecognitionOptions& o) { o.exclude_recent = -1; }, "exclude_recent");
  rejects([](PlaceRecognitionOptions& o) { o.min_relative_score = 1.5; }, "min_relative_score");
  rejects([](PlaceRecognitionOptions& o) { o.min_score = -0.1; }, "min_score");
  rejects([](PlaceRecognitionOptions& o) { o.consistency_queries = 0; }, "consistency_queries");
  rejects([](PlaceRecognitionOptions& o) { o.consistency_window = -1; }, "consistency_window");

  PlaceRecognitionOptions bad;
  bad.num_tables = 0;
  EXPECT_NE(
      test::InputErrorMessage([&] { PlaceDatabase database(bad); }).find("place_recognition.num_tables"),
      std::string::npos);
}

// 1000 keyframes of 500 descriptors, the size the query time is quoted for:
// the revisit still ranks first. Prints the query time; timing is not asserted.
TEST(PlaceDatabase, RanksRevisitFirstAmongThousandKeyframes) {
  constexpr int kKeyframes = 1000;
  Rng rng(11);
  PlaceDatabase database(PlaceRecognitionOptions{});
  cv::Mat target;
  for (int k = 0; k < kKeyframes; ++k) {
    cv::Mat descriptors = RandomDescriptors(&rng, kDescriptorsPerPlace);
    if (k == 500) target = descriptors.clone();
    database.Add(k, descriptors);
  }
  const cv::Mat query = Revisit(target, &rng);
  constexpr int kRepeats = 20;
  std::vector<PlaceCandidate> candidates;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kRepeats; ++i) candidates = database.Query(query, kKeyframes + 100, 3);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("query over %d keyframes x %d descriptors (%zu words): %.3f ms\n", kKeyframes,
              kDescriptorsPerPlace, database.word_count(), ms / kRepeats);
  ASSERT_FALSE(candidates.empty());
  EXPECT_EQ(candidates[0].keyframe_id, 500);
}

}  // namespace
}  // namespace simslam
