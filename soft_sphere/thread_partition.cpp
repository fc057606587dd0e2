#include "soft_sphere/thread_partition.hpp"

#include <algorithm>
#include <stdexcept>

namespace millsim::soft {

void ThreadPartition::split_balls(std::size_t n, unsigned members) {
  if (members < 1) throw std::invalid_argument("soft engine: threads must be at least 1 (got 0)");
  n_ = n;
  ball_split_.resize(members + 1);
  for (unsigned k = 0; k <= members; ++k) ball_split_[k] = n * k / members;
  pair_split_.assign(members + 1, 0);
  shared_split_.assign(members + 1, 0);
  shared_balls.clear();
}

void ThreadPartition::index_pairs(std::span<const ContactPair> pairs) {
  const unsigned m_count = members();
  if (m_count < 2) return;
  const std::size_t np = pairs.size();
  auto owner = [&](std::int32_t b) {
    return static_cast<unsigned>(std::upper_bound(ball_split_.begin() + 1, ball_split_.end() - 1, static_cast<std::size_t>(b)) -
                                 (ball_split_.begin() + 1));
  };
  shared_index_.assign(n_, -1);
  for (const ContactPair& p : pairs)
    if (owner(p.i) != owner(p.j)) shared_index_[p.j] = 0;
  shared_balls.clear();
  shared_split_.assign(m_count + 1, 0);
  for (std::size_t b = 0; b < n_; ++b)
    if (shared_index_[b] == 0) {
      shared_index_[b] = static_cast<std::int32_t>(shared_balls.size());
      shared_balls.push_back(static_cast<std::int32_t>(b));
      ++shared_split_[owner(static_cast<std::int32_t>(b)) + 1];
    }
  for (unsigned m = 0; m < m_count; ++m) shared_split_[m + 1] += shared_split_[m];
  entry_begin.assign(shared_balls.size() + 1, 0);
  for (const ContactPair& p : pairs)
    for (const std::int32_t b : {p.i, p.j})
      if (shared_index_[b] >= 0) ++entry_begin[shared_index_[b] + 1];
  for (std::size_t s = 0; s < shared_balls.size(); ++s) entry_begin[s + 1] += entry_begin[s];
  cursor_.assign(entry_begin.begin(), entry_begin.end() - 1);
  entry_of.resize(2 * np);
  for (std::size_t k = 0; k < np; ++k) {  // in pair order, so each ball's entries are in pair order
    const std::int32_t si = shared_index_[pairs[k].i], sj = shared_index_[pairs[k].j];
    entry_of[2 * k] = si >= 0 ? cursor_[si]++ : -1;
    entry_of[2 * k + 1] = sj >= 0 ? cursor_[sj]++ : -1;
  }
  const auto entries = static_cast<std::size_t>(entry_begin.back());
  entry_force.assign(entries, Vec3::Zero());
  entry_torque.assign(entries, Vec3::Zero());
  // Each member's pairs are those whose ball i is in its range of balls: a pair's terms then
  // mostly land in the member's own blocks.
  for (unsigned k = 0; k <= m_count; ++k) {
    const auto first_ball = static_cast<std::int32_t>(ball_split_[k]);
    pair_split_[k] = static_cast<std::size_t>(
        std::lower_bound(pairs.begin(), pairs.end(), first_ball, [](const ContactPair& p, std::int32_t b) { return p.i < b; }) -
        pairs.begin());
  }
}

}  // namespace millsim::soft
