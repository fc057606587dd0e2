#pragma once
// The soft engine's contacts (docs/model.md §4): what one ball-ball or ball-wall contact carries
// from step to step, and the pool that holds them. A contact takes a slot when it first presses
// and frees it when its overlap ends; freed slots are taken again, the one freed last first, so
// the pool stops growing once a bed has settled into its number of contacts (no allocation in a
// step). Slot numbers are part of a run's state: the pair and wall lists hold them, and a
// checkpoint keeps the pool slot for slot with its free list.
#include "core/engine_parts.hpp"
#include "core/state_archive.hpp"
#include "soft_sphere/contact_law.hpp"

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

namespace millsim::soft {

/// Everything one contact (ball-ball or ball-wall) carries from step to step, and the running
/// record of the impact it is part of.
struct alignas(64) ContactState {
  double delta_max = 0;      ///< largest overlap since first touch [m]
  double delta = 0;          ///< overlap at the last step [m]
  TangentialSpring spring;
  Vec3 force_prev = Vec3::Zero();  ///< total contact force on ball i at the last step (wall work)
  // The impact in progress (open while the normal force is positive).
  bool live = false;  ///< slot in use (the pool keeps freed slots)
  bool open = false;
  double t_open = 0, normal_dissipated_at_open = 0, tangential_work = 0, wall_work = 0;
  Approach approach;         ///< at first touch (core/engine_parts.hpp)
  double max_overlap = 0;
  Vec3 contact_body = Vec3::Zero();  ///< contact point at first touch, vial body frame [m]
  std::uint32_t flags = 0;
};

class ContactPool {
 public:
  /// Room for `slots` contacts without a reallocation.
  void reserve(std::size_t slots) {
    states_.reserve(slots);
    free_.reserve(slots);
  }
  /// A slot for a new contact holding `state`, marked live: the slot freed last, else a new one.
  std::int32_t acquire(const ContactState& state) {
    std::int32_t idx;
    if (!free_.empty()) {
      idx = free_.back();
      free_.pop_back();
    } else {
      idx = static_cast<std::int32_t>(states_.size());
      states_.emplace_back();
    }
    states_[idx] = state;
    states_[idx].live = true;
    return idx;
  }
  /// Frees slot idx (its contact ended): not live, and the next acquire takes it.
  void release(std::int32_t idx) {
    states_[idx].live = false;
    free_.push_back(idx);
  }
  ContactState& operator[](std::int32_t idx) { return states_[idx]; }
  const ContactState& operator[](std::int32_t idx) const { return states_[idx]; }
  /// Every slot ever made, live or freed (the ledger sums the live ones).
  std::span<const ContactState> slots() const { return states_; }
  std::size_t size() const { return states_.size(); }
  /// A slot reference a list may hold: -1 (none) or a slot of this pool.
  bool valid_reference(std::int32_t s) const { return s >= -1 && s < static_cast<std::int32_t>(states_.size()); }

  /// Checkpoint: the slots in their order, then the free list (the order the next contacts
  /// take their slots in).
  void save(StateWriter& out) const {
    out.put(states_);
    out.put(free_);
  }
  /// Reads what save wrote; throws std::runtime_error if the free list names a slot the pool
  /// does not have.
  void load(StateReader& in) {
    in.get(states_);
    in.get(free_);
    for (const std::int32_t s : free_)
      if (s < 0 || s >= static_cast<std::int32_t>(states_.size()))
        throw std::runtime_error("checkpoint state: the contact free list is out of range (damaged file)");
  }

 private:
  std::vector<ContactState> states_;
  std::vector<std::int32_t> free_;
};

}  // namespace millsim::soft
