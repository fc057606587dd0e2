// The planetary mill against a closed form, in both engines (docs/planetary_mill.md). A jar fixed
// to the sun disc (speed ratio 0) is a centrifuge: in the jar's frame a ball feels the disc's
// R Omega^2 as a uniform "gravity" b pointing away from the disc's axis, and the jar's spin only
// presses it on the side wall (centrifugal and Coriolis forces are radial there). A ball rolling
// without slip on the side wall is then a pendulum of length rho = R_jar - r whose inertia is
// 7/5 m (I = 2/5 m r^2): psi'' = -(5 b / 7 rho) sin psi, psi the ball's angle from the direction
// away from the disc. From rest in the jar at psi_0 its period is 4 K(sin^2(psi_0 / 2)) / w_p,
// w_p^2 = 5 b / (7 rho). A ball that slid without friction would swing at w^2 = b / rho: the 5/7
// is the rolling. The wall presses with N = m (rho (Omega - psi')^2 + b cos psi) > 0 and friction
// must give (2/7) m b |sin psi| <= mu N: mu = 0.4 holds it with room at psi_0 = 20 deg.
//
// At a speed ratio k the same holds, the "gravity" turning in the jar's frame at -k Omega: from
// rest in the jar, psi' starts at -k Omega, and the ball is carried round with the jar (psi
// circulates) when 1/2 k^2 Omega^2 > (5 b / 7 rho)(1 + cos psi_0), else it rocks. From
// psi_0 = 90 deg the critical ratio is k_c = sqrt(10 R / (7 rho)). The wall must keep pressing
// all along, N = m (rho (Omega - psi')^2 + b cos psi) > 0, on the swing back too, where psi'
// turns against Omega: with a sun radius R of 5 mm (k_c = 0.469) the least N along the orbit is
// m x 15 m/s^2 at 0.98 k_c, and friction needs mu >= 0.16 (integrated along the orbit); mu = 1
// is given. At R = 15 mm the ball would leave the wall on its way back.
#include "core/engine.hpp"
#include "core/scene_loader.hpp"
#include "core/vial_motion.hpp"
#include "engines/make_engine.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <gsl/gsl_sf_ellint.h>

#include <cmath>
#include <vector>

TEST_SUITE_BEGIN("unit/cross/planetary");

using namespace millsim;

namespace {
using test::fmt;

constexpr double kDiscRpm = 400, kSunRadius = 0.0705, kJarRadius = 0.0375, kBallRadius = 0.005;

/// One 10 mm ball in a jar of 75 mm on a disc at 400 rpm (sun radius R, speed ratio k), no
/// gravity, set at psi_0 from the direction away from the disc, at rest in the jar (moving and
/// spinning with it), a micrometre off the side wall (hard spheres cannot start touching with no
/// approach).
Scene planetary(double psi0, double k = 0, double sun_radius = kSunRadius, double mu = 0.4) {
  const double Omega = kDiscRpm * 2 * M_PI / 60, jar_spin = (1 + k) * Omega, rho = kJarRadius - kBallRadius - 1e-6;
  const Vec3 at = rho * Vec3(std::cos(psi0), std::sin(psi0), 0);  // from the jar centre, which is at (R, 0, 0)
  const Vec3 v = Omega * Vec3::UnitZ().cross(Vec3(sun_radius, 0, 0)) + jar_spin * Vec3::UnitZ().cross(at);
  return test::scene_from("[vial]\ndiameter_mm = 75\nlength_mm = 57\n[motion.planetary]\ndisc_rpm = " + fmt(kDiscRpm) +
                          "\nspeed_ratio = " + fmt(k) + "\nsun_radius_mm = " + fmt(1e3 * sun_radius) +
                          "\n[balls]\ndiameter_mm = 10\n[[balls.at]]\nposition_mm = [" + fmt(1e3 * at.x()) + ", " +
                          fmt(1e3 * at.y()) + ", 0]\nvelocity_m_s = [" + fmt(v.x()) + ", " + fmt(v.y()) +
                          ", 0]\nspin_rad_s = [0, 0, " + fmt(jar_spin) + "]\n[material]\nfriction = " + fmt(mu) + "\n"
                          "[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.6\nwarmup_s = 0\n");
}

struct PendulumSwing {
  double period_s, amplitude_rad;
  bool circulates;  ///< psi went round: the ball was carried round with the jar
};

/// The ball's angle from the direction away from the disc, sampled every 0.1 ms over 0.6 s: the
/// mean period between its downward zero crossings, its largest |angle| after 0.15 s, and
/// whether it went round.
PendulumSwing swing_of(EngineKind kind, const Scene& s) {
  auto eng = make_engine(kind, s);
  const VialMotion motion(s);
  test::Collect sink;
  std::vector<double> down;  // times the angle crosses zero going down
  double prev = NAN, t_prev = 0, amplitude = 0;
  bool circulates = false;
  for (int k = 1; k <= 6000; ++k) {
    const double t = 1e-4 * k;
    eng->advance_to(t, sink);
    const Vec3 c = motion.at(t).centre, d = eng->balls().position[0] - c;
    const double psi = std::atan2(c.cross(d).z(), c.dot(d));
    if (prev > 0 && psi <= 0 && prev - psi < M_PI) down.push_back(t_prev + (t - t_prev) * prev / (prev - psi));
    circulates |= std::fabs(psi - prev) > M_PI;  // through the top, from +pi to -pi or back
    if (t > 0.15) amplitude = std::max(amplitude, std::fabs(psi));
    prev = psi, t_prev = t;
  }
  const double period = down.size() >= 2 ? (down.back() - down.front()) / static_cast<double>(down.size() - 1) : NAN;
  return {period, amplitude, circulates};
}
}  // namespace

TEST_CASE("a ball rolling on the wall of a jar fixed to the sun disc swings with the rolling pendulum's period, in both engines") {
  const double psi0 = 20 * M_PI / 180;
  const double Omega = kDiscRpm * 2 * M_PI / 60, b = Omega * Omega * kSunRadius, rho = kJarRadius - kBallRadius;
  const double w_p = std::sqrt(5 * b / (7 * rho));
  const double period = 4 * gsl_sf_ellint_Kcomp(std::sin(psi0 / 2), GSL_PREC_DOUBLE) / w_p;  // GSL's K takes k, m = k^2
  const double sliding = 4 * gsl_sf_ellint_Kcomp(std::sin(psi0 / 2), GSL_PREC_DOUBLE) / std::sqrt(b / rho);
  MESSAGE("rolling pendulum: period " << period << " s (a frictionless slider: " << sliding << " s)");
  const Scene s = planetary(psi0);
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    const std::string name = engine_name(kind);
    CAPTURE(name);
    const PendulumSwing w = swing_of(kind, s);
    MESSAGE(name << ": period " << w.period_s << " s, amplitude " << w.amplitude_rad * 180 / M_PI << " deg");
    CHECK_FALSE(w.circulates);
    CHECK(w.period_s == test::rel(period, 2e-3));  // measured within 1e-5 in both
    CHECK(w.amplitude_rad == test::rel(psi0, 0.01));  // rolling without slip loses (almost) nothing
  }
}

TEST_CASE("above the critical speed ratio the jar carries the ball round, below it the ball rocks: both engines within 2 %") {
  const double R = 0.005, rho = kJarRadius - kBallRadius;
  const double k_c = std::sqrt(10 * R / (7 * rho));
  MESSAGE("critical speed ratio from rest at 90 deg: " << k_c);
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    const std::string name = engine_name(kind);
    CAPTURE(name);
    const PendulumSwing below = swing_of(kind, planetary(M_PI / 2, 0.98 * k_c, R, 1.0));
    const PendulumSwing above = swing_of(kind, planetary(M_PI / 2, 1.02 * k_c, R, 1.0));
    MESSAGE(name << ": at 0.98 k_c it rocks to " << below.amplitude_rad * 180 / M_PI << " deg (the closed form: "
                 << std::acos(-0.98 * 0.98) * 180 / M_PI << "), at 1.02 k_c carried round: " << above.circulates);
    CHECK_FALSE(below.circulates);
    CHECK(above.circulates);
    CHECK(below.amplitude_rad == test::rel(std::acos(-0.98 * 0.98), 0.01));  // cos psi_max = -(k / k_c)^2
  }
}
