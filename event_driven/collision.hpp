#pragma once
// Instantaneous hard-sphere collision operator with Walton's three parameters e, mu, beta0
// (docs/model.md §5.1). A pure function: a unit test can call it with numbers. A wall is a partner
// of infinite mass and inertia (inv_mass_j = inv_inertia_j = 0) whose contact-point velocity
// enters g.
#include "core/scene.hpp"

#include <cmath>

namespace millsim::event {

/// The wall hold's departure speed [m/s] (docs/enduring_contacts.md): the normal speed that
/// brings a ball under load back to the wall after hold_s, from the overlap a flight of hold_s
/// along the wall ends with (a_n hold_s^2 / 2 gives a_n hold_s / 2), but never above half the
/// scene's real-impact speed v_real. The chord's return stands for the contact going on, so it
/// must come back slower than a real impact under any load: a heavier load makes the chord
/// shorter (v_real / a_n), not faster. v_real <= 0 (a scene with none): no cap.
inline double hold_departure_speed(double overlap_end_m, double hold_s, double real_impact_m_s) {
  const double v = std::fmax(0.0, overlap_end_m) / hold_s;
  return real_impact_m_s > 0 ? std::fmin(v, 0.5 * real_impact_m_s) : v;
}

/// The wall hold's departure (docs/enduring_contacts.md): the ball's velocity against the wall
/// after a collision, g_out (n from the wall to the ball), turned towards n in the plane of n and
/// its tangential part so that it leaves at v_min with |g_out| kept (the wall's frame keeps the
/// ball's kinetic energy; the tangential part pays for the normal). Unchanged when it leaves at
/// v_min or faster, or when its tangential part cannot pay (a ball at rest on the wall).
inline Vec3 hold_departure(const Vec3& g_out, const Vec3& n, double v_min) {
  const double gn = g_out.dot(n);
  if (!(gn < v_min)) return g_out;
  const Vec3 gt = g_out - gn * n;
  const double gt2 = gt.squaredNorm(), need = v_min * v_min - gn * gn;
  if (!(gt2 > need)) return g_out;
  return std::sqrt(1 - need / gt2) * gt + v_min * n;
}

struct CollisionInput {
  Vec3 n;               ///< unit normal from j (or the wall) towards i
  Vec3 g;               ///< contact-point relative velocity of i against j (docs/model.md §4.5) [m/s]
  double inv_mass_i, inv_mass_j;        ///< [1/kg]; j = 0 for a wall
  double r_i, r_j;                      ///< lever arms [m]; r_j unused for a wall
  double inv_inertia_i, inv_inertia_j;  ///< [1/(kg m^2)]; j = 0 for a wall
  double restitution;   ///< e
  double friction;      ///< mu
  double beta0;         ///< tangential restitution for sticking, in [-1, 1]
};

struct CollisionResult {
  Vec3 impulse;          ///< J on ball i (-J on j) [N s]
  Vec3 dv_i, dv_j;       ///< velocity changes [m/s]
  Vec3 dw_i, dw_j;       ///< spin changes [rad/s]
  double g_n;            ///< normal relative velocity before (< 0 approaching) [m/s]
  double g_t;            ///< tangential relative speed before [m/s]
  double beta;           ///< effective tangential restitution (= beta0 when sticking)
  bool sliding;
  double dissipated_normal_J, dissipated_tangential_J;
};

/// J_n = -(1+e) m_eff (g.n) n; sticking J_t = -(1+beta0) m_t g_t, sliding if
/// (1+beta0) m_t |g_t| > mu |J_n|, then J_t = -mu |J_n| g_t/|g_t|;
/// 1/m_t = 1/m_eff + r_i^2/I_i + r_j^2/I_j. Dissipated (1-e^2)/2 m_eff g_n^2 + (1-beta^2)/2 m_t |g_t|^2.
inline CollisionResult collide(const CollisionInput& in) {
  CollisionResult out;
  const double inv_meff = in.inv_mass_i + in.inv_mass_j;
  const double inv_mt = inv_meff + in.r_i * in.r_i * in.inv_inertia_i + in.r_j * in.r_j * in.inv_inertia_j;
  const double meff = 1.0 / inv_meff, mt = 1.0 / inv_mt;
  out.g_n = in.g.dot(in.n);
  const Vec3 gt = in.g - out.g_n * in.n;
  out.g_t = gt.norm();
  const double jn = -(1.0 + in.restitution) * meff * out.g_n;  // > 0 for an approach
  Vec3 Jt = Vec3::Zero();
  out.sliding = false;
  out.beta = in.beta0;
  if (out.g_t > 0) {
    const double stick = (1.0 + in.beta0) * mt * out.g_t;
    if (stick > in.friction * std::fabs(jn)) {
      out.sliding = true;
      Jt = -(in.friction * std::fabs(jn) / out.g_t) * gt;
      out.beta = in.friction * std::fabs(jn) / (mt * out.g_t) - 1.0;
    } else {
      Jt = -(1.0 + in.beta0) * mt * gt;
    }
  }
  out.impulse = jn * in.n + Jt;
  out.dv_i = in.inv_mass_i * out.impulse;
  out.dv_j = -in.inv_mass_j * out.impulse;
  const Vec3 nxJ = in.n.cross(out.impulse);
  out.dw_i = -(in.r_i * in.inv_inertia_i) * nxJ;
  out.dw_j = -(in.r_j * in.inv_inertia_j) * nxJ;
  out.dissipated_normal_J = 0.5 * (1.0 - in.restitution * in.restitution) * meff * out.g_n * out.g_n;
  out.dissipated_tangential_J = 0.5 * (1.0 - out.beta * out.beta) * mt * out.g_t * out.g_t;
  return out;
}

}  // namespace millsim::event
