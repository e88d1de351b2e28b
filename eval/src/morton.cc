// Morton ordering (see morton.h).
#include "morton.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <limits>

namespace simslam {
namespace {

// Points per TBB task computing codes.
constexpr size_t kCodeGrain = 8192;
// Bits per axis: 1024 cells along the longest side (6 mm in a 6 m room) is
// finer than any cache line of points, and 30-bit codes sort in two radix
// passes, several times faster than a comparison sort of 64-bit codes.
constexpr int kMortonBits = 10;
constexpr int kRadixBits = 15;

// Spreads the low 10 bits of x to every third bit.
uint32_t SpreadBits(uint32_t x) {
  x &= 0x3ff;
  x = (x | x << 16) & 0x030000ff;
  x = (x | x << 8) & 0x0300f00f;
  x = (x | x << 4) & 0x030c30c3;
  x = (x | x << 2) & 0x09249249;
  return x;
}

}  // namespace

std::vector<uint32_t> MortonOrder(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float extent = std::max((hi - lo).maxCoeff(), std::numeric_limits<float>::min());
  const float max_cell = static_cast<float>((1u << kMortonBits) - 1);
  const float scale = max_cell / extent;
  std::vector<uint32_t> codes(points.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), kCodeGrain),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        uint32_t code = 0;
                        for (int a = 0; a < 3; ++a) {
                          // NaN clamps to NaN and casts to an arbitrary cell: harmless for an order.
                          const float c = std::clamp((points[i][a] - lo[a]) * scale, 0.0f, max_cell);
                          code |= SpreadBits(c == c ? static_cast<uint32_t>(c) : 0u) << a;
                        }
                        codes[i] = code;
                      }
                    });
  // LSD radix sort of the indices by code: stable, so ties keep input order.
  std::vector<uint32_t> order(points.size());
  std::vector<uint32_t> scratch(points.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<uint32_t>(i);
  for (int shift = 0; shift < 3 * kMortonBits; shift += kRadixBits) {
    std::vector<size_t> start((size_t{1} << kRadixBits) + 1, 0);
    for (const uint32_t i : order) ++start[((codes[i] >> shift) & ((1u << kRadixBits) - 1)) + 1];
    for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (const uint32_t i : order) scratch[start[(codes[i] >> shift) & ((1u << kRadixBits) - 1)]++] = i;
    order.swap(scratch);
  }
  return order;
}

}  // namespace simslam
