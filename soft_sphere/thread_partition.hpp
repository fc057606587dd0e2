#pragma once
// How the soft engine's step is shared among a team of threads so that every thread count gives
// the one-thread run's bits (docs/model.md §4.6). Member m owns a contiguous range of balls
// (balls are numbered in space, so a range is a slab of the bed) and the pairs whose ball i it
// owns. A pair's ball j may belong to a later member: such a ball is shared, and all its pair
// terms (its own member's too) are written to entries of its own, summed afterwards in pair
// order, the order the one-thread pair stage adds them in. A ball that is not shared gets terms
// from its own member only, added straight into the force sums.
#include "core/scene.hpp"
#include "soft_sphere/pair_lists.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace millsim::soft {

class ThreadPartition {
 public:
  /// `members` contiguous ranges of n balls, member m's [n m / M, n (m + 1) / M). Throws
  /// std::invalid_argument for 0 members. The pairs are indexed again by index_pairs.
  void split_balls(std::size_t n, unsigned members);
  unsigned members() const { return static_cast<unsigned>(ball_split_.size() - 1); }
  std::size_t ball_begin(unsigned m) const { return ball_split_[m]; }
  std::size_t ball_end(unsigned m) const { return ball_split_[m + 1]; }

  /// With more than one member: the shared balls, each one's block of entries and each pair's
  /// places in them, and each member's range of pairs, for the Verlet list `pairs` (sorted by
  /// (i, j)). Entries start at zero. One member: nothing to index.
  void index_pairs(std::span<const ContactPair> pairs);
  /// Member m's pairs [pair_split[m], pair_split[m + 1]) of the Verlet list; empty with one member
  /// (it takes them all).
  std::span<const std::size_t> pair_split() const {
    return members() > 1 ? std::span<const std::size_t>(pair_split_) : std::span<const std::size_t>();
  }
  /// Member m's shared balls: [shared_begin(m), shared_end(m)) of shared_balls.
  std::size_t shared_begin(unsigned m) const { return shared_split_[m]; }
  std::size_t shared_end(unsigned m) const { return shared_split_[m + 1]; }

  // The hot loops' arrays (written by index_pairs, read by the pair and ball stages).
  /// Per pair k: the entries of its force and torque on ball i (2k) and on ball j (2k + 1), or
  /// -1 where that ball is not shared.
  std::vector<std::int32_t> entry_of;
  /// The shared balls, ascending; shared ball s's entries [entry_begin[s], entry_begin[s + 1]).
  std::vector<std::int32_t> shared_balls, entry_begin;
  /// The entries [N], [N m]: zero where the pair had no contact this step (adding +0 to a sum
  /// that starts at +0 changes no bit); the ball stage zeroes them again after summing.
  std::vector<Vec3> entry_force, entry_torque;

 private:
  std::size_t n_ = 0;
  std::vector<std::size_t> ball_split_{0, 0};
  std::vector<std::size_t> pair_split_{0, 0};
  std::vector<std::size_t> shared_split_{0, 0};
  std::vector<std::int32_t> shared_index_;  ///< per ball: its index in shared_balls, or -1
  std::vector<std::int32_t> cursor_;
};

}  // namespace millsim::soft
