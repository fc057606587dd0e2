#pragma once
// The soft engine's per-ball state (docs/model.md §4.6), structure of arrays in slots. At every
// neighbour-list rebuild the slots are numbered again in space (renumber): balls near in the bed
// are then near in memory, and each thread's range of slots is a slab of the bed. id[slot] is
// the ball's number (its place in the scene, in the impact log and in the view).
#include "core/placement.hpp"
#include "core/scene.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace millsim::soft {

struct BallState {
  // Hot, per slot.
  std::vector<Vec3> x, v, w;  ///< position [m], velocity [m/s], spin [rad/s]
  std::vector<Vec3> f, tq;    ///< force [N] and torque [N m] summed in the step
  std::vector<Vec3> x_at_build;  ///< positions at the last neighbour-list build [m]
  std::vector<std::int32_t> id;  ///< the ball in each slot, by its number
  /// The ball's wall contacts' slots in the contact pool, three per slot (side, cap -a, cap +a;
  /// -1: none): they move with the ball when the slots are numbered again.
  std::vector<std::int32_t> wall_contact;

  /// The balls as placed, slot b holding ball b, no forces, no wall contact.
  explicit BallState(BallSetup setup = {});
  std::size_t size() const { return x.size(); }

  /// Numbers the slots again: new slot s takes what old slot order[s] held (order a permutation
  /// of the slots); returns new_slot, new_slot[old] = new (valid until the next call).
  std::span<const std::int32_t> renumber(std::span<const std::int32_t> order);

  /// Position, velocity and spin by ball number (into the given arrays, resized to size()).
  void by_number(std::vector<Vec3>& x_out, std::vector<Vec3>& v_out, std::vector<Vec3>& w_out) const;

 private:
  std::vector<std::int32_t> new_slot_, slot_scratch_;
  std::vector<Vec3> permute_scratch_;
};

}  // namespace millsim::soft
