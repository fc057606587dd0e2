#pragma once
// Verlet neighbour list, docs/model.md §4.6: all pairs closer than a cutoff (contact distance plus a
// skin), found through a cell grid over the balls' bounding box when the ball count makes it
// pay, by all-pairs search otherwise. Buffers are kept between builds: no allocation once
// they have grown to the scene's size.
#include "core/scene.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace millsim::soft {

struct BallPair {
  std::int32_t i, j;  ///< i < j
};

/// The pair lists' order is (i, j) lexicographic: the neighbour list's and the soft engine's
/// (whose merge of contact states and force sums rely on it). sort_pairs puts `in` (distinct
/// pairs, i < j < n) into `out` in that order: a counting sort on i, then
/// each ball's partners by insertion on j (a ball has a handful), in O(pairs + n) where
/// std::sort takes O(pairs log pairs); with distinct keys the order is the same. `count` is a
/// buffer the caller keeps (n + 1 entries).
template <class P>
void sort_pairs(const std::vector<P>& in, std::vector<P>& out, std::size_t n, std::vector<std::int32_t>& count) {
  count.assign(n + 1, 0);
  for (const P& p : in) ++count[p.i + 1];
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  out.resize(in.size());
  for (const P& p : in) out[count[p.i]++] = p;  // count[i] ends as where ball i + 1's pairs start
  std::int32_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::int32_t a = begin + 1; a < count[i]; ++a) {
      const P p = out[a];
      std::int32_t b = a;
      for (; b > begin && out[b - 1].j > p.j; --b) out[b] = out[b - 1];
      out[b] = p;
    }
    begin = count[i];
  }
}

class NeighborList {
 public:
  /// Balls below this count use the all-pairs search (no cell grid).
  static constexpr std::size_t kGridMinBalls = 32;

  /// Rebuild: pairs (i < j) with |x_i - x_j| < cutoff, sorted by (i, j).
  void build(std::span<const Vec3> x, double cutoff);
  std::span<const BallPair> pairs() const { return pairs_; }
  bool uses_grid(std::size_t n) const { return n >= kGridMinBalls; }
  /// The balls in the order of the cells build() would put them in (x fastest, then y, then z;
  /// within a cell by index): numbered in this order, balls near in space are near in memory.
  /// Below kGridMinBalls, 0..n-1.
  std::span<const std::int32_t> order_in_space(std::span<const Vec3> x, double cutoff);

 private:
  /// The cell grid over the balls' bounding box (cells at least `cutoff` wide) and the balls
  /// sorted by cell (cell_items_, stable).
  void bin(std::span<const Vec3> x, double cutoff);
  int coord(const Vec3& p, int k) const { return std::min(dims_[k] - 1, static_cast<int>((p[k] - lo_[k]) / cell_)); }
  std::vector<BallPair> pairs_, found_;  ///< the list; the pairs as the cell search finds them
  std::vector<Vec3> xs_;                 ///< the positions in cell order (cell_items_)
  /// Per ball its cell; per cell its first place in cell_items_; the balls by cell.
  std::vector<std::int32_t> cell_of_, cell_start_, cell_items_, cursor_;
  Vec3 lo_ = Vec3::Zero();
  double cell_ = 1;
  int dims_[3] = {1, 1, 1};
};

}  // namespace millsim::soft
