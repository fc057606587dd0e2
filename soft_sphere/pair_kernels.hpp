#pragma once
// The soft engine's sweeps over the pairs in a step (docs/model.md §4.6), as pure functions a test
// can call with numbers: the pairs that touch (the pair stage's first pass), their distances and
// normals, and the tangential springs of a stage (update_springs). Each in a baseline copy and an
// AVX2 copy giving the same bits, as the integrator's sweeps (integrator.hpp).
#include "core/loop_copy.hpp"
#include "core/scene.hpp"
#include "soft_sphere/contact_law.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace millsim::soft {

/// The pair stage's first pass over `count` entries of the pairs within reach (reach: 3 int32
/// per entry, ball i, ball j and the pair's index k in the Verlet list; states: the Verlet
/// list's contact states, pair k's at states[3 k] (-1 for none); x: 3 coordinates per ball
/// [m]): lists in touching (room for `count`), in entry order, the k of every entry closer than
/// `contact` [m] (|x_i - x_j|^2 < contact^2, and a NaN distance too) or holding a contact state;
/// returns how many. Throws std::invalid_argument for LoopCopy::avx2 where avx2_copy_available() is false.
std::size_t pairs_touching(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                           double contact, std::int32_t* touching, LoopCopy copy = LoopCopy::automatic);

/// The pair stage's geometry for `count` touching pairs (pairs: the Verlet list as 3 int32 per
/// pair, ball i, ball j and the state; touching: the pairs' indices k; x: 3 coordinates per ball
/// [m]): dist[e] = |x_i - x_j| [m] and the unit normal n = (x_i - x_j) / dist into n[0][e],
/// n[1][e], n[2][e], with the operations of the Vec3 forms (d.squaredNorm(), std::sqrt, d /
/// dist) in their order. The AVX2 copy takes four pairs at a time: their roots and divisions
/// overlap where one pair's wait for the next. Throws std::invalid_argument for LoopCopy::avx2 where avx2_copy_available() is false.
void pair_normals(std::size_t count, const std::int32_t* touching, const std::int32_t* pairs, const double* x, double* dist,
                  double* const* n, LoopCopy copy = LoopCopy::automatic);

/// The tangential springs a stage updates in one step, gathered while it walks its contacts
/// and updated together by update_springs: Walton's step is a long chain of divisions and
/// roots per contact, and four contacts side by side in AVX2 lanes run it about as fast as one.
/// Structure of arrays, one entry per contact; the storage grows when a stage meets more
/// contacts than ever before and is kept (no allocation in a step otherwise).
class TangentialBatch {
 public:
  void clear() { size_ = 0; }
  /// Room for `count` entries after the current ones.
  void reserve(std::size_t count) {
    if (size_ + count > spring_.size()) {
      const std::size_t room = 2 * (size_ + count);
      spring_.resize(room);
      for (auto* a : {&n_[0], &n_[1], &n_[2], &ds_[0], &ds_[1], &ds_[2], &normal_, &work_}) a->resize(room);
    }
  }
  /// Queues spring s for tangential_update(s, n, ds, N) and returns its entry; reserve first.
  std::size_t add(TangentialSpring& s, const Vec3& n, const Vec3& ds, double normal_force) {
    const std::size_t e = size_++;
    spring_[e] = &s;
    for (int c = 0; c < 3; ++c) n_[c][e] = n[c], ds_[c][e] = ds[c];
    normal_[e] = normal_force;
    return e;
  }
  std::size_t size() const { return size_; }
  /// Entry e's return value of tangential_update after update_springs [J].
  double work(std::size_t e) const { return work_[e]; }

 private:
  friend void update_springs(TangentialBatch& batch, const TangentialLaw& law, LoopCopy copy);
  std::size_t size_ = 0;
  std::vector<TangentialSpring*> spring_;
  std::vector<double> n_[3], ds_[3];  ///< unit normal; slip increment [m]
  std::vector<double> normal_, work_;  ///< normal force N [N]; the work returned [J]
};

/// tangential_update for every entry of the batch, in any order (the entries' springs are
/// distinct), bit for bit: the AVX2 copy runs Walton's law (walton, gamma = 1/3) four entries
/// at a time with the baseline's operations lane by lane; other laws and the last entries take
/// tangential_update itself. Throws std::invalid_argument for LoopCopy::avx2 where avx2_copy_available() is false.
void update_springs(TangentialBatch& batch, const TangentialLaw& law, LoopCopy copy = LoopCopy::automatic);

}  // namespace millsim::soft
