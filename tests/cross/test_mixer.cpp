// The mixer mill against a closed form, in both engines (docs/model.md §2, [motion.mixer]). One
// ball, no gravity, no friction, moving along the jar's axis while the jar swings in its length:
// between the ends the ball flies freely, and at an end moving at V it leaves at
// v' = (1 + e) V - e v. With the jar's centre at X(t) = A sin(w t) along the axis (an arm of
// 1 km: the arc is straight to 4e-8 m; on a 100 m arm the ends' tilt, theta <= 9e-5 rad, and
// always the same way at each end, pushes the ball across the jar onto the side within a
// second) and the ends at X -+ l/2, l = L - 2r the
// centre's free length, the period-1 orbit hits the +end at phase phi leaving at -u and the -end
// at phi + pi leaving at +u. The end's velocity there, A w cos(phi) = -kappa u with
// kappa = (1 - e) / (1 + e), and the flight, u pi / w = l + 2 A sin(phi), give
//   pi cos(phi) + 2 kappa sin(phi) = -kappa l / A,  u = w (l + 2 A sin(phi)) / pi,
// and the impact speed against the end v_n = (1 + kappa) u. Of its two roots the one with the
// larger u attracts the other (an iterated map of the exact 1-D motion shows it).
//
// The jar has rounded rims (6 mm, so the ball meets them; the ends' flat parts, 8 mm in radius,
// carry the orbit): a capsule's ends would focus the ball like two concave mirrors of radius
// R - r = 9 mm, 30 mm apart, an unstable resonator (stable only below 2 (R - r)), and the
// orbit along its axis would not last.
//
// The closed form is the hard-sphere limit. A soft contact lasts t_c and the end accelerates by
// up to A w^2 meanwhile, which moves the orbit by about A w^2 t_c / u; the balls here are ten
// times stiffer than steel (t_c = 11 us, the shift 1e-3), so that both engines meet 1e-3.
#include "core/engine.hpp"
#include "core/vial_motion.hpp"
#include "engines/make_engine.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>

TEST_SUITE_BEGIN("unit/cross/mixer");

using namespace millsim;

namespace {
using test::fmt;

struct PeriodOne {
  double phi_rad, u_m_s, v_n_m_s;
};

/// The attracting period-1 orbit for free length l, amplitude A, angular frequency w and
/// restitution e (the header's closed form).
PeriodOne period_one(double l, double A, double w, double e) {
  const double kappa = (1 - e) / (1 + e), rho = std::hypot(M_PI, 2 * kappa), delta = std::atan2(2 * kappa, M_PI);
  const double phi = delta + std::acos(-kappa * l / (A * rho));  // the larger u
  const double u = w * (l + 2 * A * std::sin(phi)) / M_PI;
  return {phi, u, (1 + kappa) * u};
}
}  // namespace

TEST_CASE("mixer mill: a ball moving along the jar's axis settles on the period-1 orbit of the closed form, in both engines") {
  const double L = 0.040, r = 0.005, l = L - 2 * r, A = 0.009, f = 25, w = 2 * M_PI * f, e = 0.7, T = 1 / f;
  const PeriodOne orbit = period_one(l, A, w, e);
  MESSAGE("period-1 orbit: phase " << orbit.phi_rad << " rad, ball speed " << orbit.u_m_s << " m/s, impact speed "
                                   << orbit.v_n_m_s << " m/s");
  // [motion.mixer] moves the jar's centre to -arm sin(theta) along x: X(t) = A sin(w t + pi).
  // Start in flight on the orbit a little off it (1 % slower), after the last end impact before
  // t = 0: the +end's at w t + pi = phi, leaving at -u, or the -end's half a cycle later.
  auto X = [&](double t) { return -A * std::sin(w * t); };
  double t_plus = std::remainder((orbit.phi_rad - M_PI) / w, T);
  if (t_plus > 0) t_plus -= T;  // in (-T, 0]
  const double t_minus = t_plus + 0.5 * T > 0 ? t_plus - 0.5 * T : t_plus + 0.5 * T;
  const double u0 = 0.99 * orbit.u_m_s;
  const bool from_plus = t_plus > t_minus;
  const double t_last = from_plus ? t_plus : t_minus, v0 = from_plus ? -u0 : u0;
  const double x0 = X(t_last) + (from_plus ? 0.5 : -0.5) * l + v0 * (0 - t_last);
  REQUIRE(std::fabs(x0) < 0.5 * l);  // in flight at t = 0
  const Scene s = test::scene_from(
      "[vial]\ndiameter_mm = 28\nlength_mm = 40\nshape = \"rounded\"\nfillet_mm = 6\n[motion.mixer]\nfrequency_hz = 25\narm_length_mm = 1e6\n"
      "amplitude_mm = 9\n[balls]\ndiameter_mm = 10\n[[balls.at]]\nposition_mm = [" + fmt(1e3 * x0) +
      ", 0, 0]\nvelocity_m_s = [" + fmt(v0) + ", 0, 0]\n[material]\nyoungs_modulus_gpa = 2000\nfriction = 0\n"
      "restitution = 0.7\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 1.0\nwarmup_s = 0\n");
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    const std::string name = engine_name(kind);
    CAPTURE(name);
    auto eng = make_engine(kind, s);
    test::Collect sink;
    eng->advance_to(1.0, sink);
    int counted[3] = {0, 0, 0};
    double worst_speed = 0, worst_phase = 0;
    for (const Impact& im : sink.impacts) {
      if (im.kind != ImpactKind::ball_cap) MESSAGE(name << ": the side at t = " << im.t << " s");
      REQUIRE(im.kind == ImpactKind::ball_cap);  // never the side: the ball stays on the axis
      if (im.t < 0.4) continue;                  // settled after 10 cycles
      ++counted[im.j];
      // the +end (cap +a, j = 2) at w t + pi = phi, the -end half a cycle later
      const double expected = im.j == 2 ? orbit.phi_rad - M_PI : orbit.phi_rad;
      worst_speed = std::max(worst_speed, std::fabs(im.v_n_m_s / orbit.v_n_m_s - 1));
      worst_phase = std::max(worst_phase, std::fabs(std::remainder(w * im.t - expected, 2 * M_PI)) / (2 * M_PI));
    }
    MESSAGE(name << ": " << counted[1] << " + " << counted[2] << " end impacts, impact speed within " << worst_speed
                 << ", phase within " << worst_phase << " of a cycle");
    CHECK(counted[1] == 15);  // one impact per end per cycle over 0.4 - 1.0 s
    CHECK(counted[2] == 15);
    CHECK(worst_speed < 1e-3);
    CHECK(worst_phase < 1e-3);
  }
}
