#pragma once
// The soft engine's pair lists (docs/model.md §4.6): the Verlet list of pairs closer than the
// cutoff, each with its contact's slot in the pool, and the pairs within reach. The pairs within
// reach are the Verlet pairs whose gap |x_i - x_j| - 2r was at most twice the slack when they
// were listed. While no ball has moved more than the slack since (the scan after the drift
// checks), no other pair can touch: its distance shrank by at most twice that. So the pair
// stage's first pass reads these only, and its touching list, with all that follows, is the
// one the whole list gives. A contact state is held only by a pair that touched at the last
// step, so it is listed. They are listed again when a ball moves beyond the slack, and the
// Verlet list is built again when one moves half the skin (the engine's stage 3): a small slack
// keeps the list short (in a bed most Verlet pairs are a few um apart, not touching) at the cost
// of listing more often.
#include "core/loop_copy.hpp"
#include "core/scene.hpp"
#include "soft_sphere/contact_pool.hpp"
#include "soft_sphere/neighbor_list.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace millsim::soft {

/// A Verlet pair (slots i < j) and its contact's slot in the pool (-1: none).
struct ContactPair {
  std::int32_t i, j, state;
};
/// A pair within reach: its slots and its index k in the Verlet list.
struct ReachEntry {
  std::int32_t i, j, k;
};

class PairLists {
 public:
  /// slack: how far a ball may move before the pairs within reach are listed again [m].
  explicit PairLists(double slack = 0) : slack_(slack) {}

  /// The Verlet list, sorted by (i, j), and its contacts' slots (the pair stage writes these).
  std::vector<ContactPair>& pairs() { return pairs_; }
  const std::vector<ContactPair>& pairs() const { return pairs_; }
  /// The pairs within reach, in pair order, and member m's share [split[m], split[m + 1]).
  const std::vector<ReachEntry>& reach() const { return reach_; }
  std::span<const std::size_t> reach_split() const { return reach_split_; }
  /// The positions at the last listing [m], and the slack [m].
  const std::vector<Vec3>& x_at_list() const { return x_at_list_; }
  double slack() const { return slack_; }
  /// Whether the scan after the drift follows the displacements since the Verlet build (for
  /// the rebuild at half the skin). Not while every ball is within the slack of its place at
  /// the listing and those places are within half the skin less the slack of the build's: then
  /// none has moved half the skin, and the scan's third set of coordinates is saved.
  bool watch_build() const { return watch_build_; }

  /// The pairs in new slot numbers (new_slot[old] = new, n balls), i < j, sorted again: the
  /// balls were numbered in space, and the list must follow them before the merge.
  void renumber(std::span<const std::int32_t> new_slot, std::size_t n);
  /// The new Verlet list `found` (sorted by (i, j), in the slots of renumber) with the contact
  /// states carried over from the present list; a pair that left the list frees its slot in
  /// `pool` (a contact can only leave after separating, cutoff > contact distance, when its
  /// state was freed already: defensive). Then enter().
  void carry_over(std::span<const BallPair> found, ContactPool& pool);
  /// After a build or a load: the listing's view of the Verlet list, room for its listings
  /// (the listings until the next build take no allocation).
  void enter();
  /// The pairs within reach for positions x (n balls): the Verlet pairs closer than
  /// contact + 2 slack (their gap may close by twice the slack before a listing again), and
  /// every pair holding a contact state; member m's share those of its pairs
  /// [pair_split[m], pair_split[m + 1]) (pair_split.size() - 1 members; one member takes all).
  /// max_disp2: the balls' largest squared displacement since the Verlet build [m^2], for
  /// watch_build; skin: the Verlet skin [m].
  void list_within_reach(std::span<const Vec3> x, double contact, double skin, double max_disp2,
                         std::span<const std::size_t> pair_split, LoopCopy copy);

 private:
  std::vector<ContactPair> pairs_, pairs_scratch_;
  std::vector<std::int32_t> sort_count_;  ///< sort_pairs' buffer
  std::vector<ReachEntry> pair_entries_;  ///< every Verlet pair as (i, j, k), for the listing
  std::vector<ReachEntry> reach_;
  std::vector<std::int32_t> listed_;      ///< the listing's pairs k
  std::vector<Vec3> x_at_list_;
  std::vector<std::size_t> reach_split_{0, 0};
  double slack_;
  bool watch_build_ = true;
};

}  // namespace millsim::soft
