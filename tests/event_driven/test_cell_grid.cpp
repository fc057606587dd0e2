// The event engine's cell grid (docs/model.md §5.4): the gathers against the cells' definition
// (every ball whose cell is within one cell of the ball's on each axis, or in the slab a move
// brings near), with cells of three and four balls for the gather's loop past its first two
// links, and the lists kept whole by moves.
#include "event_driven/cell_grid.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

TEST_SUITE_BEGIN("unit/event_driven/cell_grid");

using namespace millsim;
using namespace millsim::event;

namespace {

constexpr double kGridRadius = 1.18e-3;  // [m]

/// Balls at random points of the vial's middle, and clusters of 3 and 4 in single cells.
struct GridScene {
  CellGrid grid;
  std::vector<Vec3> x;
  GridScene(std::uint32_t random_balls, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-6e-3, 6e-3);
    for (std::uint32_t k = 0; k < random_balls; ++k) x.emplace_back(u(rng), u(rng), u(rng));
    const double h = 0.1 * kGridRadius;  // well inside one cell (two radii wide)
    for (int k = 0; k < 3; ++k) x.push_back(Vec3(2e-3, 2e-3, 2e-3) + Vec3(h * k, 0, 0));
    for (int k = 0; k < 4; ++k) x.push_back(Vec3(-3e-3, 1e-3, 0) + Vec3(0, h * k, 0));
    grid = CellGrid(test::spex_scene(), kGridRadius, static_cast<std::uint32_t>(x.size()));
    for (std::uint32_t i = 0; i < x.size(); ++i) grid.link(i, grid.cell_of_point(x[i]));
  }
  std::uint32_t n() const { return static_cast<std::uint32_t>(x.size()); }
  /// Cell offset of ball j's cell from ball i's along each axis, in cells.
  Vec3 offset(std::uint32_t i, std::uint32_t j) const {
    return (grid.cell_lo(grid.cell_of(j)) - grid.cell_lo(grid.cell_of(i))) / grid.cell_size();
  }
  std::vector<std::uint32_t> near(std::uint32_t i) const {
    std::vector<std::uint32_t> out(grid.max_near());
    out.resize(grid.gather_near(i, out.data()));
    return out;
  }
};

std::vector<std::uint32_t> sorted(std::vector<std::uint32_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST_CASE("gather_near returns every ball in the 27 cells around a ball's, once, itself included") {
  GridScene sc(300, 5);
  std::size_t clustered = 0;
  for (std::uint32_t i = 0; i < sc.n(); ++i) {
    std::vector<std::uint32_t> want;
    for (std::uint32_t j = 0; j < sc.n(); ++j)
      if ((sc.offset(i, j).array().abs() < 1.5).all()) want.push_back(j);
    const std::vector<std::uint32_t> got = sc.near(i);
    CAPTURE(i);
    CHECK(sorted(got) == want);  // sorted: want is in ball order, got cell by cell
    clustered += want.size() >= 4;
  }
  CHECK(clustered >= 7);  // the clusters were gathered (a cell of 3 and one of 4)
}

TEST_CASE("after a move, gather_newly_near returns the balls of the slab the move brought near, and the lists stay whole") {
  GridScene sc(300, 9);
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 400; ++trial) {
    const auto i = static_cast<std::uint32_t>(rng() % sc.n());
    const int code = static_cast<int>(rng() % 6), axis = code / 2, dir = (code % 2) ? 1 : -1;
    if (!sc.grid.move(i, code)) continue;  // the grid's edge: not reached from the vial's middle
    std::vector<std::uint32_t> want;
    for (std::uint32_t j = 0; j < sc.n(); ++j) {
      const Vec3 d = sc.offset(i, j);
      bool in = std::fabs(d[axis] - dir) < 0.5;
      for (int k = 0; k < 3; ++k)
        if (k != axis) in = in && std::fabs(d[k]) < 1.5;
      if (in) want.push_back(j);
    }
    std::vector<std::uint32_t> got(sc.grid.max_near());
    got.resize(sc.grid.gather_newly_near(i, code, got.data()));
    CAPTURE(trial);
    CHECK(sorted(got) == want);
  }
  // every ball still in exactly one list: its own gather finds it once
  for (std::uint32_t i = 0; i < sc.n(); ++i) {
    const std::vector<std::uint32_t> got = sc.near(i);
    CHECK(std::count(got.begin(), got.end(), i) == 1);
  }
}
