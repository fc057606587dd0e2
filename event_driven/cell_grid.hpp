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
  /// Calls f(j) for every ball in the 27 cells around ball i's (i itself included).
  template <class F>
  void for_each_near(std::uint32_t i, F&& f) const {
    int at[3];
    coords(cell_of_[i], at);
    const int cx = at[0], cy = at[1], cz = at[2];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          // on the grid: a ball's cell is never in the outer layer (cell_of_point, move)
          const int X = cx + dx, Y = cy + dy, Z = cz + dz;
          for (std::int32_t j = head_[index(X, Y, Z)]; j >= 0; j = next_[j]) f(static_cast<std::uint32_t>(j));
        }
  }
  /// After ball i moved one cell along `code`: calls f(j) for every ball in the 9 cells that
  /// came within its 27 (the slab beyond its new cell in the direction of the move).
  template <class F>
  void for_each_newly_near(std::uint32_t i, int code, F&& f) const {
    const int axis = code / 2, dir = (code % 2) ? 1 : -1;
    int at[3];
    coords(cell_of_[i], at);
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;  // the slab's two axes
    int idx[3];
    idx[axis] = at[axis] + dir;  // on the grid, as in for_each_near
    for (int dw = -1; dw <= 1; ++dw)
      for (int du = -1; du <= 1; ++du) {
        idx[u] = at[u] + du, idx[w] = at[w] + dw;
        for (std::int32_t j = head_[index(idx[0], idx[1], idx[2])]; j >= 0; j = next_[j]) f(static_cast<std::uint32_t>(j));
      }
  }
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
  Vec3 lo_ = Vec3::Zero();
  double cell_size_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<std::int32_t> cell_of_, head_, next_, prev_;
};

}  // namespace millsim::event
