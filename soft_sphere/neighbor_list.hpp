#pragma once
// Verlet neighbour list, docs/model.md §4.6: all pairs closer than a cutoff (contact distance plus a
// skin), found through a cell grid over the balls' bounding box when the ball count makes it
// pay, by all-pairs search otherwise. Buffers are kept between builds: no allocation once
// they have grown to the scene's size.
#include "core/scene.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace millsim::soft {

struct BallPair {
  std::int32_t i, j;  ///< i < j
};

class NeighborList {
 public:
  /// Balls below this count use the all-pairs search (no cell grid).
  static constexpr std::size_t kGridMinBalls = 32;

  /// Rebuild: pairs (i < j) with |x_i - x_j| < cutoff, sorted by (i, j).
  void build(std::span<const Vec3> x, double cutoff);
  std::span<const BallPair> pairs() const { return pairs_; }
  bool uses_grid(std::size_t n) const { return n >= kGridMinBalls; }

 private:
  std::vector<BallPair> pairs_;
  std::vector<std::int32_t> cell_of_, cell_start_, cell_items_, cursor_;
};

}  // namespace millsim::soft
