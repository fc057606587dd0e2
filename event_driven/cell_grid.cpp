#include "event_driven/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace millsim::event {

CellGrid::CellGrid(const Scene& scene, double r, std::uint32_t n) {
  const Vec3 reach = centre_reach_m(scene);
  const double rb = std::hypot(scene.vial.radius_m, 0.5 * scene.vial.length_m);
  cell_size_ = 2 * r * 1.0001;
  long total = 1;
  auto size_up = [&] {
    // a margin of one whole cell around the swept box: a ball inside the vial is never in the
    // grid's outer layer, so its 27 cells are always on the grid (the gathers check no bounds)
    lo_ = -reach - Vec3::Constant(rb + cell_size_);
    const Vec3 hi = reach + Vec3::Constant(rb + cell_size_);
    total = 1;
    for (int k = 0; k < 3; ++k) {
      dims_[k] = std::max(3, static_cast<int>(std::ceil((hi[k] - lo_[k]) / cell_size_)));
      total *= dims_[k];
    }
  };
  size_up();
  while (total > 4'000'000) {  // keep the grid's memory bounded for tiny balls
    cell_size_ *= 1.25;
    size_up();
  }
  head_.assign(static_cast<std::size_t>(total), -1);
  cell_of_.assign(n, -1);
  next_.assign(std::size_t{n} + 1, -1);  // [0]: the end's sentinel (next_of(-1) = -1)
  prev_.assign(n, -1);
}

int CellGrid::cell_of_point(const Vec3& x) const {
  int c[3];
  // Inside the vial a ball is never in the outer layer; a point outside the swept box (a ball
  // escaped, which the engine's guard reports) is kept on the inner cells.
  for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>(std::floor((x[k] - lo_[k]) / cell_size_)), 1, dims_[k] - 2);
  return index(c[0], c[1], c[2]);
}

Vec3 CellGrid::cell_lo(int c) const {
  int at[3];
  coords(c, at);
  return lo_ + cell_size_ * Vec3(at[0], at[1], at[2]);
}

void CellGrid::link(std::uint32_t i, int cell) {
  cell_of_[i] = cell;
  prev_[i] = -1;
  next_of(static_cast<std::int32_t>(i)) = head_[cell];
  if (head_[cell] >= 0) prev_[head_[cell]] = static_cast<std::int32_t>(i);
  head_[cell] = static_cast<std::int32_t>(i);
}

void CellGrid::unlink(std::uint32_t i) {
  const int cell = cell_of_[i];
  const std::int32_t next = next_of(static_cast<std::int32_t>(i));
  if (prev_[i] >= 0) next_of(prev_[i]) = next;
  else head_[cell] = next;
  if (next >= 0) prev_[next] = prev_[i];
}

bool CellGrid::move(std::uint32_t i, int code) {
  const int axis = code / 2, dir = (code % 2) ? 1 : -1;
  int idx[3];
  coords(cell_of_[i], idx);
  idx[axis] += dir;
  if (idx[axis] < 1 || idx[axis] > dims_[axis] - 2) return false;  // into the outer layer: only a ball outside the vial
  unlink(i);
  link(i, index(idx[0], idx[1], idx[2]));
  return true;
}

void CellGrid::save_state(StateWriter& out) const {
  out.put(cell_of_);
  out.put(std::vector<std::int32_t>(next_.begin() + 1, next_.end()));  // the balls' links, without the sentinel
  out.put(prev_);
  std::vector<std::int32_t> heads;  // (cell, first ball) of the occupied cells
  for (std::size_t c = 0; c < head_.size(); ++c)
    if (head_[c] >= 0) heads.insert(heads.end(), {static_cast<std::int32_t>(c), head_[c]});
  out.put(heads);
}

void CellGrid::load_state(StateReader& in, std::uint32_t n) {
  in.get_sized(cell_of_, n, "the cell of each ball");
  std::vector<std::int32_t> links;
  in.get_sized(links, n, "the cell links");
  next_.assign(1, -1);
  next_.insert(next_.end(), links.begin(), links.end());
  in.get_sized(prev_, n, "the cell links");
  std::vector<std::int32_t> heads;
  in.get(heads);
  const auto cells = static_cast<std::int32_t>(head_.size()), balls = static_cast<std::int32_t>(n);
  std::fill(head_.begin(), head_.end(), -1);
  for (std::size_t k = 0; k + 1 < heads.size(); k += 2) {
    if (heads[k] < 0 || heads[k] >= cells || heads[k + 1] < 0 || heads[k + 1] >= balls)
      throw std::runtime_error("checkpoint state: a cell list is out of range (damaged file)");
    head_[static_cast<std::size_t>(heads[k])] = heads[k + 1];
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!inner(cell_of_[i]) || links[i] < -1 || links[i] >= balls || prev_[i] < -1 || prev_[i] >= balls)
      throw std::runtime_error("checkpoint state: a cell link is out of range (damaged file)");
}

}  // namespace millsim::event
