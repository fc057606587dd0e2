// The Verlet list (docs/model.md §4.6): the cell search finds exactly the pairs an all-pairs
// search finds, in (i, j) order, whatever the balls' numbering.
#include "soft_sphere/neighbor_list.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

TEST_SUITE_BEGIN("unit/soft_sphere/neighbor_list");

using namespace millsim;
using namespace millsim::soft;

namespace {
std::vector<BallPair> all_pairs(const std::vector<Vec3>& x, double cutoff) {
  std::vector<BallPair> out;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if ((x[i] - x[j]).squaredNorm() < cutoff * cutoff) out.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j)});
  return out;
}
bool same(std::span<const BallPair> a, const std::vector<BallPair>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](const BallPair& p, const BallPair& q) {
           return p.i == q.i && p.j == q.j;
         });
}
}  // namespace

TEST_CASE("neighbour list: the cell search gives the all-pairs list in (i, j) order") {
  // Balls of radius 1.18 mm: a dense bed in a slab (many pairs per cell) and a gas filling a
  // box, numbered at random and, for the engine's case, in the cells' order.
  const double d = 2.36e-3, cutoff = 1.1 * d;
  std::mt19937_64 rng(5);
  for (const std::size_t n : {31u, 32u, 33u, 200u, 924u})
    for (const double stretch : {0.25, 2.0}) {  // a bed of a quarter of its width; a gas twice as tall
      const double width = 1.6 * d * std::cbrt(static_cast<double>(n)), height = stretch * width;
      std::uniform_real_distribution<double> u(0, width), h(0, height);
      std::vector<Vec3> x(n);
      for (Vec3& p : x) p = Vec3(u(rng), u(rng), h(rng));
      const std::vector<BallPair> expected = all_pairs(x, cutoff);
      NeighborList list;
      list.build(x, cutoff);
      CAPTURE(n);
      CAPTURE(height);
      CHECK(expected.size() > (stretch < 1 ? n : n / 8));  // the scenes have pairs to find
      CHECK(same(list.pairs(), expected));
      // Numbered in space, as the engine numbers them before each build.
      const std::span<const std::int32_t> order = list.order_in_space(x, cutoff);
      std::vector<Vec3> y(n);
      for (std::size_t s = 0; s < n; ++s) y[s] = x[order[s]];
      list.build(y, cutoff);
      CHECK(same(list.pairs(), all_pairs(y, cutoff)));
      // A second build into the same buffers: nothing left over from the first.
      list.build(x, cutoff);
      CHECK(same(list.pairs(), expected));
    }
}

TEST_CASE("sort_pairs: distinct pairs in (i, j) order, their other members carried along") {
  struct Tagged {
    std::int32_t i, j, tag;
  };
  std::mt19937_64 rng(9);
  for (const std::size_t n : {1u, 2u, 7u, 300u}) {
    std::vector<Tagged> pairs;
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(n); ++i)
      for (std::int32_t j = i + 1; j < static_cast<std::int32_t>(n); ++j)
        if (rng() % 5 == 0 || n < 10) pairs.push_back({i, j, 1000 * i + j});
    std::shuffle(pairs.begin(), pairs.end(), rng);
    std::vector<Tagged> sorted;
    std::vector<std::int32_t> count;
    sort_pairs(pairs, sorted, n, count);
    std::vector<Tagged> expected = pairs;
    std::sort(expected.begin(), expected.end(), [](const Tagged& a, const Tagged& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
    CAPTURE(n);
    REQUIRE(sorted.size() == expected.size());
    for (std::size_t k = 0; k < sorted.size(); ++k) {
      CHECK(sorted[k].i == expected[k].i);
      CHECK(sorted[k].j == expected[k].j);
      CHECK(sorted[k].tag == 1000 * sorted[k].i + sorted[k].j);
    }
  }
}
