#include "soft_sphere/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

namespace millsim::soft {

void NeighborList::bin(std::span<const Vec3> x, double cutoff) {
  const auto n = static_cast<std::int32_t>(x.size());
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  // Cells at least `cutoff` wide; at most ~2 cells per ball so empty cells stay cheap.
  double cell = cutoff;
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims_[k] = std::max(1, static_cast<int>(std::floor((hi[k] - lo[k]) / cell)) + 1);
      total *= dims_[k];
    }
    if (total <= 2L * n + 64) break;
    cell *= 1.25;
  }
  lo_ = lo;
  cell_ = cell;
  const int ncell = dims_[0] * dims_[1] * dims_[2];
  cell_of_.resize(static_cast<std::size_t>(n));
  cell_start_.assign(static_cast<std::size_t>(ncell) + 1, 0);
  cell_items_.resize(static_cast<std::size_t>(n));
  for (std::int32_t i = 0; i < n; ++i) {
    const int c = (coord(x[i], 2) * dims_[1] + coord(x[i], 1)) * dims_[0] + coord(x[i], 0);
    cell_of_[i] = c;
    ++cell_start_[c + 1];
  }
  for (int c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  // counting sort of ball ids by cell (stable, so deterministic)
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::int32_t i = 0; i < n; ++i) cell_items_[cursor_[cell_of_[i]]++] = i;
}

std::span<const std::int32_t> NeighborList::order_in_space(std::span<const Vec3> x, double cutoff) {
  if (!uses_grid(x.size())) {
    cell_items_.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) cell_items_[i] = static_cast<std::int32_t>(i);
  } else {
    bin(x, cutoff);
  }
  return cell_items_;
}

void NeighborList::build(std::span<const Vec3> x, double cutoff) {
  pairs_.clear();
  const auto n = static_cast<std::int32_t>(x.size());
  const double c2 = cutoff * cutoff;
  if (!uses_grid(x.size())) {
    for (std::int32_t i = 0; i < n; ++i)
      for (std::int32_t j = i + 1; j < n; ++j)
        if ((x[i] - x[j]).squaredNorm() < c2) pairs_.push_back({i, j});
    return;
  }
  bin(x, cutoff);
  // The balls' positions in cell order, so that a row of three neighbouring cells (x - 1 to
  // x + 1) is one run of xs_. A ball numbered in space (SoftSphereEngine::number_in_space) has
  // cell_items_ = 0, 1, 2, ...: the copy is x itself.
  xs_.resize(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) xs_[k] = x[cell_items_[k]];
  // Each pair once: the ball at place k against the balls after it in its own cell and those of
  // the 13 cells after its cell (of the 26 around it, those later in x-fastest order): the rest
  // of its row (own cell, x + 1), the row y + 1, and the three rows y - 1 to y + 1 at z + 1. The
  // other 13 see it from their side. Half the distance checks of visiting all 27 cells. The
  // order the pairs are found in does not matter: sort_pairs orders them.
  found_.clear();
  auto row_end = [&](int y, int z, int xx) {  // past the row's last cell, x + 1 (clipped)
    return cell_start_[(z * dims_[1] + y) * dims_[0] + std::min(xx + 1, dims_[0] - 1) + 1];
  };
  auto row_begin = [&](int y, int z, int xx) { return cell_start_[(z * dims_[1] + y) * dims_[0] + std::max(xx - 1, 0)]; };
  for (int z = 0; z < dims_[2]; ++z)
    for (int y = 0; y < dims_[1]; ++y)
      for (int xx = 0; xx < dims_[0]; ++xx) {
        const int c = (z * dims_[1] + y) * dims_[0] + xx;
        for (std::int32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const Vec3 xi = xs_[k];
          const std::int32_t i = cell_items_[k];
          auto visit = [&](std::int32_t from, std::int32_t to) {
            for (std::int32_t m = from; m < to; ++m)
              if ((xi - xs_[m]).squaredNorm() < c2) {
                const std::int32_t j = cell_items_[m];
                found_.push_back(i < j ? BallPair{i, j} : BallPair{j, i});
              }
          };
          visit(k + 1, row_end(y, z, xx));
          if (y + 1 < dims_[1]) visit(row_begin(y + 1, z, xx), row_end(y + 1, z, xx));
          if (z + 1 < dims_[2])
            for (int yy = std::max(y - 1, 0); yy <= std::min(y + 1, dims_[1] - 1); ++yy)
              visit(row_begin(yy, z + 1, xx), row_end(yy, z + 1, xx));
        }
      }
  sort_pairs(found_, pairs_, x.size(), cursor_);
}

}  // namespace millsim::soft
