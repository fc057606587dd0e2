#include "soft_sphere/pair_lists.hpp"

#include "soft_sphere/pair_kernels.hpp"

#include <algorithm>
#include <cmath>

namespace millsim::soft {

void PairLists::renumber(std::span<const std::int32_t> new_slot, std::size_t n) {
  for (ContactPair& p : pairs_) {
    const std::int32_t a = new_slot[p.i], b = new_slot[p.j];
    p.i = std::min(a, b), p.j = std::max(a, b);
  }
  sort_pairs(pairs_, pairs_scratch_, n, sort_count_);
  std::swap(pairs_, pairs_scratch_);
}

void PairLists::carry_over(std::span<const BallPair> found, ContactPool& pool) {
  // Both lists are sorted by (i, j): one merge.
  pairs_scratch_.clear();
  auto old = pairs_.begin();
  for (const BallPair& bp : found) {
    while (old != pairs_.end() && (old->i < bp.i || (old->i == bp.i && old->j < bp.j))) {
      if (old->state >= 0) pool.release(old->state);
      ++old;
    }
    std::int32_t state = -1;
    if (old != pairs_.end() && old->i == bp.i && old->j == bp.j) state = (old++)->state;
    pairs_scratch_.push_back({bp.i, bp.j, state});
  }
  for (; old != pairs_.end(); ++old)
    if (old->state >= 0) pool.release(old->state);
  std::swap(pairs_, pairs_scratch_);
  enter();
}

void PairLists::enter() {
  pair_entries_.resize(pairs_.size());
  for (std::size_t k = 0; k < pairs_.size(); ++k) pair_entries_[k] = {pairs_[k].i, pairs_[k].j, static_cast<std::int32_t>(k)};
  reach_.reserve(pairs_.size());
  listed_.resize(pairs_.size());
}

void PairLists::list_within_reach(std::span<const Vec3> x, double contact, double skin, double max_disp2,
                                  std::span<const std::size_t> pair_split, LoopCopy copy) {
  static_assert(sizeof(ContactPair) == 3 * sizeof(std::int32_t) && offsetof(ContactPair, state) == 8,
                "pairs_touching reads the pairs' states with a stride of 3 int32");
  static_assert(sizeof(ReachEntry) == 3 * sizeof(std::int32_t) && offsetof(ReachEntry, k) == 8,
                "pairs_touching reads the entries as 3 int32");
  x_at_list_.assign(x.begin(), x.end());
  // A millionth of the skin for the roundings, as below.
  watch_build_ = !(std::sqrt(max_disp2) + slack_ <= 0.5 * skin - 1e-6 * skin);
  // The pair stage's first pass with the contact distance widened by twice the slack: the
  // pairs closer than that, and those with a contact state (a NaN distance too). A margin of a
  // millionth of the skin: the distances and displacements are rounded (by ~1e-19 m), and a
  // pair listed in excess is only checked, never changes a result.
  const double within = contact + 2 * slack_ + 1e-6 * skin;
  reach_.clear();
  const std::size_t count =
      pairs_.empty() ? 0
                     : pairs_touching(pair_entries_.size(), reinterpret_cast<const std::int32_t*>(pair_entries_.data()),
                                      &pairs_.data()->state, x[0].data(), within, listed_.data(), copy);
  for (std::size_t e = 0; e < count; ++e) {
    const ContactPair& p = pairs_[static_cast<std::size_t>(listed_[e])];
    reach_.push_back({p.i, p.j, listed_[e]});
  }
  // Member m's entries: those of its pairs [pair_split[m], pair_split[m + 1]) (reach_ is in pair order).
  const std::size_t members = pair_split.size() > 1 ? pair_split.size() - 1 : 1;
  reach_split_.assign(members + 1, reach_.size());
  reach_split_[0] = 0;
  for (std::size_t m = 1; m < members; ++m)
    reach_split_[m] = static_cast<std::size_t>(
        std::lower_bound(reach_.begin(), reach_.end(), pair_split[m],
                         [](const ReachEntry& e, std::size_t k) { return static_cast<std::size_t>(e.k) < k; }) -
        reach_.begin());
}

}  // namespace millsim::soft
