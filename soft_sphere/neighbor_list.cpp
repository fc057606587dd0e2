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
  place_.resize(static_cast<std::size_t>(n));
  for (std::int32_t i = 0; i < n; ++i) {
    place_[i] = cursor_[cell_of_[i]]++;
    cell_items_[place_[i]] = i;
  }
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
  // Each pair once: ball i against the balls after it in its own cell and all balls of the 13
  // cells after its cell (of the 26 around it, those later in x-fastest order). The other 13
  // see i from their side. Half the distance checks of visiting all 27 cells.
  found_.clear();
  for (std::int32_t i = 0; i < n; ++i) {
    const Vec3& xi = x[i];
    const int cx = coord(xi, 0), cy = coord(xi, 1), cz = coord(xi, 2);
    auto visit = [&](int from, int to) {
      for (int k = from; k < to; ++k) {
        const std::int32_t j = cell_items_[k];
        if ((xi - x[j]).squaredNorm() < c2) found_.push_back(i < j ? BallPair{i, j} : BallPair{j, i});
      }
    };
    const int own = cell_of_[i];
    visit(place_[i] + 1, cell_start_[own + 1]);
    for (int dz = 0; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z >= dims_[2]) continue;
      for (int dy = dz == 0 ? 0 : -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= dims_[1]) continue;
        for (int dx = (dz == 0 && dy == 0) ? 1 : -1; dx <= 1; ++dx) {
          const int xx = cx + dx;
          if (xx < 0 || xx >= dims_[0]) continue;
          const int c = (z * dims_[1] + y) * dims_[0] + xx;
          visit(cell_start_[c], cell_start_[c + 1]);
        }
      }
    }
  }
  sort_pairs(found_, pairs_, x.size(), cursor_);
}

}  // namespace millsim::soft
