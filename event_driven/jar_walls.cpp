#include "event_driven/jar_walls.hpp"

#include "core/cavity.hpp"

#include <algorithm>
#include <cmath>

namespace millsim::event {

JarWalls::JarWalls(const Scene& scene, std::uint32_t balls, double r, const Vec3& g)
    : motion_(scene), still_(motion_.at(0.0)), moving_(!motion_.is_still()) {
  r_ = r;
  radius_ = scene.vial.radius_m;
  half_length_ = 0.5 * scene.vial.length_m;
  lim_ = {radius_ - r, half_length_ - r};
  if (rounded_for(scene.vial, r)) lim_.rounded = true, lim_.rim = rounded_limits(scene.vial, r);
  tol_m_ = scene.event.root_tolerance * r;
  g_ = g;
  // Prediction horizon for the moving jar: an eighth of the fastest motion's period. A still
  // rounded jar has no closed form: the moving jar's search serves it, in windows of 10 ms
  // (a ball at rest on its wall is re-checked a hundred times a second).
  const double fastest = fastest_motion_hz(scene);
  horizon_s_ = fastest > 0 ? 0.125 / fastest : lim_.rounded ? 0.01 : kNever;
  // A lattice step of 1/256 of the horizon: a few hundred events share one frame, and the arcs
  // are extended back by a small fraction of a contact's worth of flight.
  frame_lattice_s_ = horizon_s_ / 256;
  bounds_ = GapCurvature(motion_, lim_, g_);
  cache_.resize(balls);
}

WallNext JarWalls::next(std::uint32_t i, std::uint64_t arc_count, double t_now, const BallArc& arc, double before) {
  Cache& wc = cache_[i];
  if (wc.count != arc_count) wc = Cache{arc_count, t_now, WallHit{}};
  if (!moving_ && !lim_.rounded) {
    if (wc.hit.t == kNever && wc.searched_to != kNever) {
      wc.hit = predict_wall_still(still_.centre, still_.axis, lim_, arc, g_, t_now);
      wc.searched_to = kNever;  // the closed form is complete
    }
  } else {
    const double t_limit = std::min(t_now + horizon_s_, before);
    if (wc.hit.t == kNever && wc.searched_to < t_limit) {
      // A ball away from the walls is proved free of them up to t_limit by one conservative step
      // from a remembered frame, without evaluating the jar (its sines are a fifth of a run).
      double t_k = 0;
      const VialMotion::AxisFrame& frame = lattice_frame(wc.searched_to, t_k);
      const double free_to = wall_free_until(bounds_, frame, t_k, lim_, arc, g_, t_limit, tol_m_);
      if (free_to > wc.searched_to) {
        wc.searched_to = free_to;
        if (free_to >= t_limit) ++counts.proofs;
      }
    }
    if (wc.hit.t == kNever && wc.searched_to < t_limit) {
      const WallHit hit = predict_wall_moving(motion_, bounds_, lim_, arc, g_, wc.searched_to, t_limit, tol_m_);
      counts.root_iterations += static_cast<std::uint64_t>(hit.iterations);
      ++counts.root_searches;
      if (hit.t < kNever && hit.wall >= 0) wc.hit = hit;
      wc.searched_to = hit.t < kNever ? hit.t : t_limit;  // budget spent: resume from there
    }
  }
  if (wc.hit.t < before) return {wc.hit.t, wc.hit.wall};
  if (wc.hit.t == kNever && wc.searched_to < before) return {wc.searched_to, -1};  // horizon reached without a contact
  return {};
}

WallTouch JarWalls::touch(Vec3& x, int wall, double t) {
  Vec3 centre, u_c, omega;
  if (moving_) motion_.velocities(t, centre, u_c, omega);
  else centre = still_.centre, u_c.setZero(), omega.setZero();
  const Vec3 axis = frame_at(t).axis;
  const CavityCoords cc = cavity_coords(centre, axis, x);
  Vec3 n;
  const double overlap = overlap_of(cc, axis, wall, n);
  if (overlap > tol_m_) {  // beyond the finder's tolerance: put the ball back on the wall, and count it
    x += overlap * n;
    ++counts.corrections;
  }
  const Vec3 p = x - r_ * n;
  return {n, p, u_c + omega.cross(p - centre), lim_.rounded ? rounded_wall_part(cc.xi, lim_.rim) : wall};
}

double JarWalls::overlap(const Vec3& x, int wall, double t) const {
  const VialMotion::AxisFrame f = frame_at(t);
  Vec3 n;
  return overlap_of(cavity_coords(f.centre, f.axis, x), f.axis, wall, n);
}

VialMotion::AxisFrame JarWalls::frame_at(double t) const {
  return moving_ ? motion_.axis_frame(t) : VialMotion::AxisFrame{still_.centre, Vec3::Zero(), still_.axis, Vec3::Zero()};
}

double JarWalls::overlap_of(const CavityCoords& cc, const Vec3& axis, int wall, Vec3& n) const {
  return lim_.rounded ? rounded_overlap(cc, axis, lim_.rim, n) : wall_overlap(cc, axis, r_, radius_, half_length_, wall, n);
}

const VialMotion::AxisFrame& JarWalls::lattice_frame(double t, double& t_k) {
  auto k = static_cast<std::int64_t>(std::floor(t / frame_lattice_s_));
  if (static_cast<double>(k) * frame_lattice_s_ > t) --k;  // the division's rounding: never after t
  t_k = static_cast<double>(k) * frame_lattice_s_;
  if (k != frame_k_) frame_memo_ = motion_.axis_frame(t_k), frame_k_ = k;
  return frame_memo_;
}

}  // namespace millsim::event
