#pragma once
// The first pass of a ball's neighbour scan (docs/model.md §5.4), as a pure function a test can
// call with numbers: for each ball near ball i, the terms of the pair's contact equation at the
// scan's time, and the balls on a path to contact kept. In a baseline copy and, on x86-64 with
// GCC, an AVX2 copy (four neighbours at a time; core/loop_copy.hpp says why the bits agree).
#include "core/loop_copy.hpp"
#include "event_driven/predict.hpp"

#include <cstdint>

namespace millsim::event {

/// A ball's arc (position and velocity at its local time t0) and its event counter: the event
/// engine's hot per-ball state, one cache line per ball, read together for every neighbour a
/// prediction looks at.
struct alignas(64) HotBall {
  Vec3 x0, v0;
  double t0;
  std::uint64_t count;
  Vec3 position(double t, const Vec3& g) const { return BallArc{x0, v0, t0}.position(t, g); }
  Vec3 velocity(double t, const Vec3& g) const { return BallArc{x0, v0, t0}.velocity(t, g); }
};

/// A neighbour on a path to contact: the pair's terms and the neighbour.
struct Meeting {
  PairApproach approach;
  std::uint32_t ball;
};

/// For the balls near[0..count) (or 0..count when near is null), of arcs hot[], against a ball
/// at position x and velocity v at time t_now (gravity g [m/s^2], contact distance sigma [m]):
/// appends to `out` (room for `count`), in their order, those whose PairApproach at t_now
/// (dx = x - x_j(t_now), dv = v - v_j(t_now)) meets(); returns how many. A ball of the same arc
/// as (x, v) has dx = dv = 0 and does not meet. Throws as core/loop_copy.hpp's use_avx2.
std::uint32_t meeting_balls(std::uint32_t count, const std::uint32_t* near, const HotBall* hot, double t_now, const Vec3& x,
                            const Vec3& v, const Vec3& g, double sigma, Meeting* out, LoopCopy copy = LoopCopy::automatic);

}  // namespace millsim::event
