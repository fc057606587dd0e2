#pragma once
// Velocity Verlet's kicks and drift over the balls' coordinates (docs/model.md §4.6): a pure
// function a test can call with numbers, in a baseline copy and, on x86-64 with GCC, an AVX2
// copy (4 coordinates per instruction instead of SSE2's 2). AVX2 without FMA performs each
// operation of the baseline with the same rounding, so the two give the same bits; a unit test
// holds them to it.
#include "core/scene.hpp"

#include <cstddef>

namespace millsim::soft {

/// Which copy of the loop runs: `automatic` takes AVX2 where the CPU has it (decided once).
enum class KickPath { automatic, baseline, avx2 };

/// True if this build has the AVX2 copy and this CPU runs it.
bool kick_avx2_available();

/// The kicks and drift of `count3` consecutive coordinates (3 per ball: the Vec3 arrays seen as
/// doubles, x y z x y z ...; count3 a multiple of 3, the first coordinate an x):
/// pending_kick: v += kick_v f + g_h (the last step's second half kick); then this step's first,
/// v += kick_v f + g_h; x += dt v; f = 0; with friction the same for the spin, w += kick_w tq
/// (once or twice), and tq = 0. kick_v = dt/2m [s/kg], kick_w = dt/2I [s/(kg m^2)], g_h = g dt/2
/// [m/s]. Throws std::invalid_argument for KickPath::avx2 where kick_avx2_available() is false.
void kick_and_drift(std::size_t count3, double* x, double* v, double* f, double* w, double* tq, double dt, double kick_v,
                    double kick_w, const Vec3& g_h, bool pending_kick, bool friction, KickPath path = KickPath::automatic);

}  // namespace millsim::soft
