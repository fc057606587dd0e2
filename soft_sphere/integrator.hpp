#pragma once
// The soft engine's sweeps over all balls and all pairs in a step (docs/model.md §4.6), as pure
// functions a test can call with numbers: velocity Verlet's kicks and drift, the scan after the
// drift (the displacement since the neighbour list was built, the balls near a wall), and the
// pairs that touch (the pair stage's first pass). Each in a
// baseline copy and, on x86-64 with GCC, an AVX2 copy (4 doubles per instruction instead of
// SSE2's 2). AVX2 without FMA performs each operation of the baseline with the same rounding, so
// the two give the same bits; a unit test holds them to it.
#include "core/loop_copy.hpp"
#include "core/scene.hpp"

#include <cstddef>
#include <cstdint>

namespace millsim::soft {

// LoopCopy and avx2_copy_available(): core/loop_copy.hpp.

/// The kicks and drift of `count3` consecutive coordinates (3 per ball: the Vec3 arrays seen as
/// doubles, x y z x y z ...; count3 a multiple of 3, the first coordinate an x):
/// pending_kick: v += kick_v f + g_h (the last step's second half kick); then this step's first,
/// v += kick_v f + g_h; x += dt v; f = 0; with friction the same for the spin, w += kick_w tq
/// (once or twice), and tq = 0. kick_v = dt/2m [s/kg], kick_w = dt/2I [s/(kg m^2)], g_h = g dt/2
/// [m/s]. Throws std::invalid_argument for LoopCopy::avx2 where avx2_copy_available() is false.
void kick_and_drift(std::size_t count3, double* x, double* v, double* f, double* w, double* tq, double dt, double kick_v,
                    double kick_w, const Vec3& g_h, bool pending_kick, bool friction, LoopCopy copy = LoopCopy::automatic);

/// What the scan after the drift found.
struct DriftScan {
  double max_disp2 = 0;   ///< largest |x - x_build|^2 over the balls [m^2] (0 for none)
  std::size_t near = 0;   ///< balls listed in near_wall
};

/// The scan after the drift, over `count` balls numbered first, first + 1, ... (x and x_build:
/// 3 coordinates per ball [m]; wall_slots: 3 per ball, side, cap -a, cap +a, -1 where free):
/// lists in near_wall (room for `count`), in ascending order, the balls with a wall contact or
/// not clear_of_walls (core/cavity.hpp) of the vial at (centre, unit axis), and finds the
/// largest squared displacement. Throws as kick_and_drift.
DriftScan scan_drifted(std::size_t count, const double* x, const double* x_build, const std::int32_t* wall_slots,
                       const Vec3& centre, const Vec3& axis, double side_free, double cap_free, std::int32_t first,
                       std::int32_t* near_wall, LoopCopy copy = LoopCopy::automatic);

/// The pair stage's first pass over `count` entries of the pairs within reach (reach: 3 int32
/// per entry, ball i, ball j and the pair's index k in the Verlet list; states: the Verlet
/// list's contact states, pair k's at states[3 k] (-1 for none); x: 3 coordinates per ball
/// [m]): lists in touching (room for `count`), in entry order, the k of every entry closer than
/// `contact` [m] (|x_i - x_j|^2 < contact^2, and a NaN distance too) or holding a contact state;
/// returns how many. Throws as kick_and_drift.
std::size_t pairs_touching(std::size_t count, const std::int32_t* reach, const std::int32_t* states, const double* x,
                           double contact, std::int32_t* touching, LoopCopy copy = LoopCopy::automatic);

}  // namespace millsim::soft
