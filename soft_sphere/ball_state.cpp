#include "soft_sphere/ball_state.hpp"

#include <utility>

namespace millsim::soft {

BallState::BallState(BallSetup setup)
    : x(std::move(setup.position)), v(std::move(setup.velocity)), w(std::move(setup.spin)) {
  const std::size_t n = x.size();
  f.assign(n, Vec3::Zero());
  tq.assign(n, Vec3::Zero());
  wall_contact.assign(3 * n, -1);
  id.resize(n);
  for (std::size_t b = 0; b < n; ++b) id[b] = static_cast<std::int32_t>(b);
}

std::span<const std::int32_t> BallState::renumber(std::span<const std::int32_t> order) {
  const std::size_t n = size();
  new_slot_.resize(n);
  for (std::size_t s = 0; s < n; ++s) new_slot_[order[s]] = static_cast<std::int32_t>(s);
  for (std::vector<Vec3>* a : {&x, &v, &w, &f, &tq}) {
    permute_scratch_.resize(n);
    for (std::size_t s = 0; s < n; ++s) permute_scratch_[s] = (*a)[order[s]];
    std::swap(*a, permute_scratch_);
  }
  slot_scratch_.resize(n);
  for (std::size_t s = 0; s < n; ++s) slot_scratch_[s] = id[order[s]];
  std::swap(id, slot_scratch_);
  slot_scratch_.resize(3 * n);
  for (std::size_t s = 0; s < n; ++s)
    for (int k = 0; k < 3; ++k) slot_scratch_[3 * s + k] = wall_contact[3 * order[s] + k];
  std::swap(wall_contact, slot_scratch_);
  return new_slot_;
}

void BallState::by_number(std::vector<Vec3>& x_out, std::vector<Vec3>& v_out, std::vector<Vec3>& w_out) const {
  const std::size_t n = size();
  x_out.resize(n), v_out.resize(n), w_out.resize(n);
  for (std::size_t s = 0; s < n; ++s) {
    x_out[id[s]] = x[s];
    v_out[id[s]] = v[s];
    w_out[id[s]] = w[s];
  }
}

}  // namespace millsim::soft
