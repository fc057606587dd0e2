#pragma once
// Walton-Braun contact scales shared by both engines (docs/model.md §4.2, §4.3): the soft engine
// integrates with them, the event-driven engine's TC model (docs/model.md §5.5) uses t_c.
#include "core/scene.hpp"

#include <cmath>

namespace millsim {

/// Loading stiffness K1 = 0.01 pi E r (eq. 3) [N/m].
inline double stiffness_k1(double youngs_modulus_pa, double radius_m) {
  return 0.01 * M_PI * youngs_modulus_pa * radius_m;
}
/// The scene's K1: stiffness_scale x 0.01 pi E r, one ball size, for ball-ball and ball-wall
/// contacts alike (docs/model.md §4.2). Both engines take this one, so the event engine's TC window
/// and short/long contact split are the soft engine's contact durations in the same scene.
inline double scene_k1(const Scene& s) {
  return s.soft.stiffness_scale * stiffness_k1(s.material.youngs_modulus_pa, s.balls.radius_m);
}
/// Unloading stiffness K2 = K1 / e^2, which gives restitution exactly e (docs/model.md §4.1).
inline double stiffness_k2(double k1, double restitution) { return k1 / (restitution * restitution); }
/// Contact duration t_c = (pi/2) sqrt(m_eff/K1) (1 + e) (docs/model.md §4.3) [s].
inline double contact_duration(double m_eff, double k1, double restitution) {
  return 0.5 * M_PI * std::sqrt(m_eff / k1) * (1.0 + restitution);
}
/// Time step dt = pi e sqrt(m/(2 K1)) / n (eq. 2) [s]; m the lightest ball.
inline double soft_time_step(double mass, double k1, double restitution, double steps_per_contact) {
  return M_PI * restitution * std::sqrt(mass / (2.0 * k1)) / steps_per_contact;
}
/// omega_max dt of the soft engine's stiffest spring for equal balls (docs/model.md §4.3): the
/// unloading spring K2 on m_eff = m/2 gives pi/n; the tangential spring K_T0 on the tangential
/// mass m_t = m/7 (1/m_t = 2/m + 2 r^2/I) gives (pi/n) e sqrt(3.5 K_T0/K1). Velocity Verlet is
/// unstable for omega dt >= 2. Independent of E, r and the stiffness scale (dt follows K1).
inline double soft_stability_omega_dt(double restitution, double steps_per_contact, double kt0_over_k1) {
  return M_PI / steps_per_contact * std::fmax(1.0, restitution * std::sqrt(3.5 * kt0_over_k1));
}
/// Reduced mass m_i m_j / (m_i + m_j).
inline double reduced_mass(double mi, double mj) { return mi * mj / (mi + mj); }

}  // namespace millsim
