// Tests for the seeded RNG: reproducibility, stream independence and the
// moments of its distributions.
#include "simslam/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace simslam {
namespace {

// Sample size for the moment tests; the seed is fixed, so the checks are
// deterministic, and the tolerances are 5 standard errors wide.
constexpr int kSamples = 1'000'000;
// Uniform[0, 1): mean 1/2, variance 1/12; standard errors sqrt(1/12 / N) =
// 2.9e-4 for the mean and sqrt((1/80 - 1/144) / N) = 7.5e-5 for the variance.
constexpr double kUniformMeanTol = 1.5e-3;
constexpr double kUniformVarianceTol = 3.8e-4;
// Normal(3, 2): standard errors 2 / sqrt(N) = 2e-3 (mean), 2 / sqrt(2N) =
// 1.4e-3 (standard deviation).
constexpr double kNormalMeanTol = 1e-2;
constexpr double kNormalStdTol = 7.1e-3;
// Frequency of one face of a 7-sided die over N draws: sqrt(p (1 - p) / N) = 3.5e-4.
constexpr double kFrequencyTol = 1.8e-3;

std::vector<uint64_t> Draw(Rng rng, int n) {
  std::vector<uint64_t> values;
  for (int i = 0; i < n; ++i) values.push_back(rng.NextU64());
  return values;
}

TEST(Rng, SequenceIsPinned) {
  // xoshiro256** seeded by splitmix64, from an independent implementation of
  // the reference algorithms: a change here changes every dataset's bytes.
  EXPECT_EQ(Draw(Rng(42), 3),
            (std::vector<uint64_t>{0x15780b2e0c2ec716ull, 0x6104d9866d113a7eull, 0xae17533239e499a1ull}));
}

TEST(Rng, SameSeedSameSequence) { EXPECT_EQ(Draw(Rng(7), 1000), Draw(Rng(7), 1000)); }

TEST(Rng, DifferentSeedsDiffer) {
  const std::vector<uint64_t> a = Draw(Rng(7), 1000);
  const std::vector<uint64_t> b = Draw(Rng(8), 1000);
  int equal = 0;
  for (size_t i = 0; i < a.size(); ++i) equal += a[i] == b[i];
  EXPECT_EQ(equal, 0);
}

TEST(Rng, ForkStreamsDifferAndAreReproducible) {
  const Rng parent(123);
  const std::vector<uint64_t> stream0 = Draw(parent.Fork(0), 100);
  const std::vector<uint64_t> stream1 = Draw(parent.Fork(1), 100);
  EXPECT_NE(stream0, stream1);
  EXPECT_NE(stream0, Draw(parent, 100));
  EXPECT_EQ(stream0, Draw(Rng(123).Fork(0), 100));
  // Forking reads the parent's state without advancing it.
  Rng used(123);
  const std::vector<uint64_t> before = Draw(used.Fork(5), 100);
  EXPECT_EQ(Draw(used, 100), Draw(Rng(123), 100));
  EXPECT_EQ(before, Draw(used.Fork(5), 100));
  // A parent that has moved on forks different streams.
  used.NextU64();
  EXPECT_NE(before, Draw(used.Fork(5), 100));
}

TEST(Rng, UniformMomentsAndRange) {
  Rng rng(2024);
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
  }
  const double mean = sum / kSamples;
  EXPECT_NEAR(mean, 0.5, kUniformMeanTol);
  EXPECT_NEAR(sum_sq / kSamples - mean * mean, 1.0 / 12.0, kUniformVarianceTol);

  for (int i = 0; i < 10000; ++i) {
    const double u = rng.Uniform(-2.0, 3.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 3.0);
  }
}

TEST(Rng, NormalMeanAndStandardDeviation) {
  Rng rng(99);
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const double x = rng.Normal(3.0, 2.0);
    sum += x;
    sum_sq += x * x;
  }
  const double mean = sum / kSamples;
  EXPECT_NEAR(mean, 3.0, kNormalMeanTol);
  EXPECT_NEAR(std::sqrt(sum_sq / kSamples - mean * mean), 2.0, kNormalStdTol);
}

TEST(Rng, UniformIntBoundsAreInclusiveAndFacesAreEven) {
  Rng rng(5);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < kSamples; ++i) {
    const int64_t v = rng.UniformInt(-3, 3);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 3);
    ++counts[static_cast<size_t>(v + 3)];
  }
  for (int count : counts) EXPECT_NEAR(static_cast<double>(count) / kSamples, 1.0 / 7.0, kFrequencyTol);
  EXPECT_EQ(rng.UniformInt(4, 4), 4);
}

TEST(Rng, BernoulliFrequency) {
  Rng rng(11);
  int hits = 0;
  for (int i = 0; i < kSamples; ++i) hits += rng.Bernoulli(0.3);
  // sqrt(0.3 * 0.7 / N) = 4.6e-4; 5 standard errors.
  constexpr double kBernoulliTol = 2.3e-3;
  EXPECT_NEAR(static_cast<double>(hits) / kSamples, 0.3, kBernoulliTol);
}

}  // namespace
}  // namespace simslam
