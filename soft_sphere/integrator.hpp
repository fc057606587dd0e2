#pragma once
// The soft engine's sweeps over all balls in a step (docs/model.md §4.6), as pure functions a
// test can call with numbers: velocity Verlet's kicks and drift, and the scan after the drift
// (the displacement since the neighbour list was built, the balls near a wall). The sweeps over
// the pairs are pair_kernels.hpp's. Each in a baseline copy and, on x86-64 with GCC, an AVX2
// copy (4 doubles per instruction instead of SSE2's 2). AVX2 without FMA performs each
// operation of the baseline with the same rounding, so the two give the same bits; a unit test
// holds them to it.
#include "core/loop_copy.hpp"
#include "core/scene.hpp"
#include "soft_sphere/contact_law.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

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

/// The pending kick alone, kick_and_drift's first (the last step's second half kick, the same
/// expression per coordinate, so the same bits): v += kick_v f + g_h, and with friction
/// w += kick_w tq; no drift, f and tq kept. For the end of a run of steps, where no next step's
/// sweep takes it.
void half_kick(std::size_t count3, double* v, const double* f, double* w, const double* tq, double kick_v, double kick_w,
               const Vec3& g_h, bool friction);

/// What the scan after the drift found.
struct DriftScan {
  double max_disp2 = 0;   ///< largest |x - x_build|^2 over the balls [m^2] (0 for none)
  std::size_t near = 0;   ///< balls listed in near_wall
  bool beyond = false;    ///< some ball has |x - x_list|^2 > list_bound2 (a NaN too)
};

/// The scan after the drift, over `count` balls numbered first, first + 1, ... (x, x_build and
/// x_list: 3 coordinates per ball [m]; wall_slots: 3 per ball, side, cap -a, cap +a, -1 where
/// free): lists in near_wall (room for `count`), in ascending order, the balls with a wall
/// contact or not clear_of_walls (core/cavity.hpp) of the vial at (centre, unit axis), finds
/// the largest squared displacement from x_build (none: x_build null, max_disp2 0), and whether
/// any ball moved from x_list by more than sqrt(list_bound2). Throws as kick_and_drift.
DriftScan scan_drifted(std::size_t count, const double* x, const double* x_build, const double* x_list, double list_bound2,
                       const std::int32_t* wall_slots, const Vec3& centre, const Vec3& axis, double side_free,
                       double cap_free, std::int32_t first, std::int32_t* near_wall, LoopCopy copy = LoopCopy::automatic);

/// The largest |x - x_build|^2 over `count` balls [m^2] (0 for none; NaNs passed over), as
/// scan_drifted finds it (once per listing of the pairs within reach: no AVX2 copy, which
/// measured no faster).
double max_displacement2(std::size_t count, const double* x, const double* x_build);

}  // namespace millsim::soft
