#pragma once
// The event engine's lab-frame cell grid over the vial's swept box: cells one ball diameter
// wide, each with an intrusive doubly linked list of its balls (no allocation while running).
// A ball moves cell by a cell-crossing event (cell_exit_time, predict.hpp).
#include "core/scene.hpp"
#include "core/state_archive.hpp"

#include <cstdint>
#include <vector>

namespace millsim::event {

class CellGrid {
 public:
  CellGrid() = default;
  /// The grid over the box swept by the vial of `scene` (centre excursion plus the cavity's
  /// bounding radius, one cell of margin), for n balls of radius r; at most 4 M cells (cells
  /// grow for tiny balls).
  CellGrid(const Scene& scene, double r, std::uint32_t n);
  int cell_of_point(const Vec3& x) const;
  int cell_of(std::uint32_t i) const { return cell_of_[i]; }
  void link(std::uint32_t i, int cell);
  void unlink(std::uint32_t i);
  /// Moves ball i one cell along a crossing code (axis * 2 + (dir > 0)); false (and no move)
  /// at the grid's edge, which its margin keeps balls in the vial from reaching.
  bool move(std::uint32_t i, int code);
  /// The cell's box [lo, lo + size) in the lab frame.
  Vec3 cell_lo(int cell) const;
  double cell_size() const { return cell_size_; }
  /// Writes the balls in the 27 cells around ball i's (i itself included) to `out`, cell by
  /// cell (x fastest, each cell's list in its order), and returns how many. `out` holds at
  /// least max_near() entries. Gathering first and timing the balls in a loop of their own lets
  /// the loads of the balls' arcs overlap instead of waiting on each list link.
  std::uint32_t gather_near(std::uint32_t i, std::uint32_t* __restrict out) const {
    // on the grid: a ball's cell is never in the outer layer (cell_of_point, move)
    const int c = cell_of_[i], sy = dims_[0], sz = dims_[0] * dims_[1];
    const Lists lists = this->lists();
    std::uint32_t count = 0;
#pragma GCC unroll 3
    for (int dz = -1; dz <= 1; ++dz)
#pragma GCC unroll 3
      for (int dy = -1; dy <= 1; ++dy) {
        const int row = c + dz * sz + dy * sy;  // index(x, y + dy, z + dz); x - 1, x, x + 1 follow it
        gather_cell(lists, row - 1, out, count);
        gather_cell(lists, row, out, count);
        gather_cell(lists, row + 1, out, count);
      }
    return count;
  }
  /// After ball i moved one cell along `code`: writes the balls in the 9 cells that came within
  /// its 27 (the slab beyond its new cell in the direction of the move) to `out`, as gather_near.
  std::uint32_t gather_newly_near(std::uint32_t i, int code, std::uint32_t* __restrict out) const {
    const int axis = code / 2, dir = (code % 2) ? 1 : -1;
    const int stride[3] = {1, dims_[0], dims_[0] * dims_[1]};  // index()'s, per axis
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;          // the slab's two axes
    const int slab = cell_of_[i] + dir * stride[axis];         // on the grid, as in gather_near
    const Lists lists = this->lists();
    std::uint32_t count = 0;
#pragma GCC unroll 3
    for (int dw = -1; dw <= 1; ++dw)
#pragma GCC unroll 3
      for (int du = -1; du <= 1; ++du) gather_cell(lists, slab + du * stride[u] + dw * stride[w], out, count);
    return count;
  }
  /// The size of the buffer a gather writes: every ball on the grid, and one entry the
  /// gather may write past the balls it returns (a bound that needs no packing argument).
  std::uint32_t max_near() const { return static_cast<std::uint32_t>(cell_of_.size()) + 1; }
  /// A cell off the grid's outer layer (where every ball's cell is).
  bool inner(int cell) const {
    if (cell < 0) return false;
    int at[3];
    coords(cell, at);
    for (int k = 0; k < 3; ++k)
      if (at[k] < 1 || at[k] > dims_[k] - 2) return false;
    return true;
  }
  /// Checkpoint: the lists link for link (their order decides which of two equal-time
  /// predictions a ball keeps). load_state checks every index against this grid's size.
  void save_state(StateWriter& out) const;
  void load_state(StateReader& in, std::uint32_t balls);

 private:
  /// A cell's three indices, and back: one layout (x fastest) for every use.
  void coords(int cell, int at[3]) const {
    at[0] = cell % dims_[0], at[1] = (cell / dims_[0]) % dims_[1], at[2] = cell / (dims_[0] * dims_[1]);
  }
  int index(int x, int y, int z) const { return (z * dims_[1] + y) * dims_[0] + x; }
  /// The ball after j in its cell's list (-1 at the end), and for j = -1 the sentinel -1.
  std::int32_t& next_of(std::int32_t j) { return next_[static_cast<std::size_t>(j + 1)]; }
  std::int32_t next_of(std::int32_t j) const { return next_[static_cast<std::size_t>(j + 1)]; }
  /// The lists' arrays for a gather: head[cell], and next[j] ball j's successor with
  /// next[-1] = -1 (the sentinel, next_[0]).
  struct Lists {
    const std::int32_t* __restrict head;
    const std::int32_t* __restrict next;
  };
  Lists lists() const { return {head_.data(), next_.data() + 1}; }
  /// Appends a cell's balls to out[count...]. A cell one ball wide holds one or two balls most
  /// of the time, and how many is a coin toss: its first two links are followed without a
  /// branch (each written, and counted when it is a ball; the sentinel makes the link after
  /// the end -1 again), the rest, rare, by a loop.
  static void gather_cell(const Lists& l, int cell, std::uint32_t* __restrict out, std::uint32_t& count) {
    std::int32_t j = l.head[cell];
    out[count] = static_cast<std::uint32_t>(j);
    count += j >= 0;
    j = l.next[j];
    out[count] = static_cast<std::uint32_t>(j);
    count += j >= 0;
    for (j = l.next[j]; j >= 0; j = l.next[j]) out[count++] = static_cast<std::uint32_t>(j);
  }
  Vec3 lo_ = Vec3::Zero();
  double cell_size_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<std::int32_t> cell_of_, head_, prev_;
  std::vector<std::int32_t> next_;  ///< ball j's successor at [j + 1]; [0] the sentinel -1 (next_of)
};

}  // namespace millsim::event
