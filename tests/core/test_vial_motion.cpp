// VialMotion (docs/model.md §2): analytic velocities, accelerations and angular velocity against
// finite differences of the pose, for both spin conventions and both shipped readings.
#include "core/scene_loader.hpp"
#include "core/vial_motion.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

TEST_SUITE_BEGIN("unit/core/vial_motion");

using namespace millsim;

namespace {

Vec3 vee(const Mat3& m) { return Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * 0.5; }

void check_against_finite_differences(const VialMotion& vm) {
  const double h = 1e-6;
  for (double t : {0.0, 0.0031, 0.0123, 0.0377, 0.51}) {
    const VialState s = vm.at(t), sp = vm.at(t + h), sm = vm.at(t - h);
    const Vec3 v_fd = (sp.centre - sm.centre) / (2 * h);
    const Vec3 a_fd = (sp.velocity - sm.velocity) / (2 * h);
    CHECK((s.velocity - v_fd).norm() <= 1e-6 * (1 + s.velocity.norm()));
    CHECK((s.acceleration - a_fd).norm() <= 1e-5 * (1 + s.acceleration.norm()));
    // Omega^ = Q' Q^T
    const Mat3 qdot = (sp.rotation - sm.rotation) / (2 * h);
    const Vec3 om_fd = vee(qdot * s.rotation.transpose());
    CHECK((s.omega - om_fd).norm() <= 1e-6 * (1 + s.omega.norm()));
    const Vec3 omdot_fd = (sp.omega - sm.omega) / (2 * h);
    CHECK((s.omega_dot - omdot_fd).norm() <= 1e-5 * (1 + s.omega_dot.norm()));
    CHECK((s.rotation * s.rotation.transpose() - Mat3::Identity()).norm() < 1e-12);
    CHECK((s.axis - s.rotation.col(2)).norm() < 1e-15);
    Vec3 c, u, om;
    vm.velocities(t, c, u, om);
    CHECK((c - s.centre).norm() < 1e-15);
    CHECK((u - s.velocity).norm() < 1e-12);
    CHECK((om - s.omega).norm() < 1e-9);
    const VialMotion::AxisFrame af = vm.axis_frame(t), afp = vm.axis_frame(t + h), afm = vm.axis_frame(t - h);
    CHECK((af.centre - s.centre).norm() < 1e-15);
    CHECK((af.velocity - s.velocity).norm() < 1e-12);
    CHECK((af.axis - s.axis).norm() < 1e-12);
    CHECK((af.axis_rate - s.omega.cross(s.axis)).norm() < 1e-9);
    CHECK(af.axis_rate.norm() <= vm.axis_rate_bound() * (1 + 1e-12));
    // The wall search bounds the axis's second derivative and the centre's acceleration by
    // constants: the finite differences of the frame's rates stay within them.
    const Vec3 axis_accel_fd = (afp.axis_rate - afm.axis_rate) / (2 * h);
    CHECK(axis_accel_fd.norm() <= vm.axis_accel_bound() * (1 + 1e-6) + 1e-6);
    CHECK(((afp.velocity - afm.velocity) / (2 * h)).norm() <= vm.max_acceleration() * (1 + 1e-6) + 1e-6);
    // a lab point into the body frame: the rotated vector equals Q^T (p - c)
    for (const Vec3& lab : {Vec3(0.01, -0.02, 0.005), Vec3(-0.03, 0.001, 0.02)}) {
      const Vec3 q = s.to_body(lab);
      CHECK((vm.to_body(lab, t) - q).norm() <= 1e-15 * (1 + q.norm()));
    }
    // wall velocity of a point fixed in the body = finite difference of its lab position
    const Vec3 body(0.003, -0.01, 0.02);
    const Vec3 p = s.centre + s.rotation * body;
    const Vec3 pdot = ((sp.centre + sp.rotation * body) - (sm.centre + sm.rotation * body)) / (2 * h);
    CHECK((s.wall_velocity(p) - pdot).norm() <= 1e-6 * (1 + pdot.norm()));
  }
}

}  // namespace

TEST_CASE("vial motion matches finite differences of the pose (both readings, spin on and off)") {
  for (const char* cfg : {"configs/spex8000.toml", "configs/spex8000_literal.toml"})
    for (const char* spin : {"false", "true"}) {
      CAPTURE(cfg);
      CAPTURE(spin);
      Scene s = load_scene_file(test::source_path(cfg), {std::string("motion.precession.spin=") + spin}).scene;
      check_against_finite_differences(VialMotion(s));
    }
}

TEST_CASE("the vial axis stays on the cone, and without spin Omega has no component along the axis") {
  Scene s = load_scene_file(test::source_path("configs/spex8000.toml")).scene;
  const VialMotion vm(s);
  const double rate = 2 * M_PI * 17.6;  // locked to the vibration
  for (double t = 0; t < 0.06; t += 0.0037) {
    const VialState st = vm.at(t);
    CHECK(std::acos(st.axis.dot(Vec3::UnitX())) * 180 / M_PI == doctest::Approx(15.0).epsilon(1e-12));
    CHECK(std::fabs(st.omega.dot(st.axis)) < 1e-10);
    CHECK(st.omega.norm() == doctest::Approx(rate * std::sin(15 * M_PI / 180)).epsilon(1e-12));  // ~29 rad/s
  }
  // The paper's ellipse: x = 25 mm sin(wt), y = 6 mm cos(wt).
  const double w = 2 * M_PI * 17.6, t = 0.0042;
  const VialState st = vm.at(t);
  CHECK(st.centre.x() == doctest::Approx(0.025 * std::sin(w * t)));
  CHECK(st.centre.y() == doctest::Approx(0.006 * std::cos(w * t)));
  CHECK(vm.max_speed() == doctest::Approx((0.025 + 0.006) * w));
}

TEST_CASE("translation: each term is A sin(h w t + phase), also where consecutive terms share a harmonic and where they do not") {
  // Terms of harmonics 1, 1, 2, 1: the motion sums the first, second and fourth into one
  // harmonic and keeps the third apart (merged with them, or with a term's phase dropped, the
  // centre is off by millimetres). The reference is the plain formula in long double.
  const std::vector<TranslationTerm> terms = {{Vec3::UnitX(), 0.025, 1, 0.0},
                                              {Vec3::UnitY(), 0.006, 1, 0.5 * M_PI},
                                              {Vec3::UnitZ(), 0.004, 2, 0.3},
                                              {Vec3(0.6, 0.8, 0.0), 0.002, 1, 2.0}};
  const double f = 17.6;
  const VialMotion m(f, terms, Precession{});
  for (double t = 0; t < 1.0; t += 0.0137) {
    Vec3 c_ref = Vec3::Zero(), v_ref = Vec3::Zero(), a_ref = Vec3::Zero();
    for (const TranslationTerm& k : terms) {
      const long double w = k.harmonic * 2 * M_PIl * f, ph = w * t + k.phase_rad;
      c_ref += k.axis * static_cast<double>(k.amplitude_m * std::sin(ph));
      v_ref += k.axis * static_cast<double>(k.amplitude_m * w * std::cos(ph));
      a_ref -= k.axis * static_cast<double>(k.amplitude_m * w * w * std::sin(ph));
    }
    const VialState s = m.at(t);
    CAPTURE(t);
    CHECK((s.centre - c_ref).norm() <= 1e-15);      // [m]; A = 25 mm, so 4e-14 of it
    CHECK((s.velocity - v_ref).norm() <= 1e-12);    // [m/s], of 2.8 m/s
    CHECK((s.acceleration - a_ref).norm() <= 1e-9); // [m/s^2], of 310 m/s^2
    CHECK((m.axis_frame(t).centre - s.centre).norm() == 0.0);  // one formula serves both
  }
}

namespace {
/// The largest difference of the walls' place and velocities between t and t + periods / f,
/// relative to their scales: the axis, Omega, the centre and its velocity. (Not Q itself: a
/// wobble without spin turns the vial by 2 pi (1 - cos alpha) about its own axis per turn, which
/// moves no wall of an axisymmetric vial.)
double periodic_mismatch(const VialMotion& vm, double f, double t, int periods) {
  const VialState a = vm.at(t), b = vm.at(t + periods / f);
  return std::max({(a.axis - b.axis).norm(), (a.omega - b.omega).norm() / 30.0, (a.omega_dot - b.omega_dot).norm() / 900.0,
                   (a.centre - b.centre).norm() / 0.025, (a.velocity - b.velocity).norm() / 2.8});
}
}  // namespace

TEST_CASE("the precession is locked to the vibration unless a scene sets its own rate; phase_deg shifts it") {
  // The paper: 17.6 Hz and 1054 rpm are the same frequency. Locked, the whole motion repeats
  // every 1/f; at 1054 rpm the rotation slips 0.68 deg a period against the shaking.
  for (const char* file : {"configs/spex8000.toml", "configs/spex8000_literal.toml"}) {
    CAPTURE(file);
    const Scene locked = load_scene_file(test::source_path(file)).scene;
    REQUIRE(locked.precession.rate_locked);
    const VialMotion vm(locked);
    for (double t : {0.0, 0.0123, 0.4}) {
      CHECK(periodic_mismatch(vm, 17.6, t, 1) < 1e-9);
      CHECK(periodic_mismatch(vm, 17.6, t, 50) < 1e-9);
    }
    const Scene own = load_scene_file(test::source_path(file), {"motion.precession.rate_rpm=1054"}).scene;
    CHECK_FALSE(own.precession.rate_locked);
    CHECK(own.precession.rate_rad_s == doctest::Approx(1054 * 2 * M_PI / 60).epsilon(1e-15));
    CHECK(periodic_mismatch(VialMotion(own), 17.6, 0.0123, 50) > 0.05);  // 34 deg of slip after 50 periods
  }
  // phase_deg = 90: at t = 0 the axis stands where the unshifted motion's stands a quarter
  // turn later.
  const Scene s0 = load_scene_file(test::source_path("configs/spex8000.toml")).scene;
  const Scene s90 = load_scene_file(test::source_path("configs/spex8000.toml"), {"motion.precession.phase_deg=90"}).scene;
  CHECK(s90.precession.phase_rad == doctest::Approx(M_PI / 2));
  const VialState quarter = VialMotion(s0).at(0.25 / 17.6), shifted = VialMotion(s90).at(0.0);
  CHECK((quarter.axis - shifted.axis).norm() < 1e-12);
  CHECK((quarter.omega - shifted.omega).norm() < 1e-9);
  CHECK((VialMotion(s0).at(0.0).axis - shifted.axis).norm() > 0.1);
}

TEST_CASE("a vial with no amplitude and no rate is still") {
  Scene s = test::scene_from("[balls]\ndiameter_mm = 5\ncount = 1\n");
  const VialMotion vm(s);
  CHECK(vm.is_still());
  const VialState st = vm.at(0.3);
  CHECK(st.velocity.norm() == 0.0);
  CHECK(st.omega.norm() == 0.0);
}

TEST_SUITE_END();

TEST_CASE("planetary mill: the jar's centre goes round the disc's axis at Omega, the jar spins at (1 + ratio) Omega") {
  // configs/planetary_pm100.toml: 400 rpm, the makers' 1 : -2, sun radius 70.5 mm.
  const Scene s = load_scene_file(test::source_path("configs/planetary_pm100.toml")).scene;
  REQUIRE(s.planetary.on);
  const double Omega = 400.0 * 2 * M_PI / 60.0, R = 0.0705;
  CHECK(s.planetary.disc_rad_s() == doctest::Approx(Omega).epsilon(1e-15));
  CHECK(s.planetary.jar_spin_rad_s() == doctest::Approx(-Omega).epsilon(1e-15));
  const VialMotion vm(s);
  CHECK(vm.translates());
  CHECK(vm.rotates());
  for (double t : {0.0, 0.01, 0.0371, 0.5}) {
    const VialState v = vm.at(t);
    CHECK((v.centre - R * Vec3(std::cos(Omega * t), std::sin(Omega * t), 0)).norm() < 1e-15);
    CHECK((v.velocity - Omega * Vec3::UnitZ().cross(v.centre)).norm() < 1e-13);
    CHECK((v.acceleration + Omega * Omega * v.centre).norm() < 1e-11);
    CHECK((v.omega - (-Omega) * Vec3::UnitZ()).norm() < 1e-13);  // 1 - 2 = -1: against the disc
    CHECK((v.axis - Vec3::UnitZ()).norm() < 1e-15);
    // Relative to the disc the jar turns at -2 Omega: a body point's angle in the lab advances
    // by -Omega t, the disc's by +Omega t.
    const Vec3 lab = v.centre + v.rotation * Vec3(0.01, 0, 0);
    const double angle = std::atan2((lab - v.centre).y(), (lab - v.centre).x());
    CHECK(std::remainder(angle - (-Omega * t), 2 * M_PI) == doctest::Approx(0.0).epsilon(1e-12));
  }
  check_against_finite_differences(vm);
  // The wall's speed bound: the two terms' peak speeds R Omega summed (the circle's own speed is
  // R Omega: a bound, not the maximum) plus the jar's spin times its farthest point.
  const double farthest = std::hypot(s.vial.radius_m, 0.5 * s.vial.length_m);
  CHECK(wall_speed_bound_m_s(s) == doctest::Approx(2 * R * Omega + Omega * farthest).epsilon(1e-12));
  double fastest = 0;
  for (double t = 0; t < 0.15; t += 1e-4) {
    const VialState v = vm.at(t);
    for (const Vec3& body : {Vec3(s.vial.radius_m, 0, 0.5 * s.vial.length_m), Vec3(0, -s.vial.radius_m, 0)})
      fastest = std::max(fastest, v.wall_velocity(v.centre + v.rotation * body).norm());
  }
  CHECK(fastest <= wall_speed_bound_m_s(s));
}

TEST_CASE("mixer mill: the jar swings on an arc about its pivot, its axis along the arc's tangent; with other motions composed") {
  const Scene s = test::scene_from("[vial]\ndiameter_mm = 26\nlength_mm = 55\n[motion.mixer]\nfrequency_hz = 25\n"
                                   "arm_length_mm = 100\namplitude_mm = 9\n[balls]\ndiameter_mm = 10\ncount = 1\n");
  const VialMotion vm(s);
  CHECK(vm.translates());
  CHECK(vm.rotates());
  const double w = 2 * M_PI * 25, theta0 = 0.09, arm = 0.1;
  for (double t : {0.0, 0.0031, 0.01, 0.0377}) {
    const VialState v = vm.at(t);
    const double theta = theta0 * std::sin(w * t);
    // the centre on the arm's circle about (0, -arm, 0), at angle theta from +y; the axis turned as much
    CHECK((v.centre - (Vec3(0, -arm, 0) + arm * Vec3(-std::sin(theta), std::cos(theta), 0))).norm() < 1e-16);
    CHECK((v.axis - Vec3(std::cos(theta), std::sin(theta), 0)).norm() < 1e-15);
    CHECK((v.omega - theta0 * w * std::cos(w * t) * Vec3::UnitZ()).norm() < 1e-12);
  }
  check_against_finite_differences(vm);
  // The bounds the wall search uses: the arc's speed theta0 w arm and the axis's rate theta0 w.
  CHECK(vm.max_speed() == doctest::Approx(theta0 * w * arm).epsilon(1e-14));
  CHECK(vm.axis_rate_bound() == doctest::Approx(theta0 * w).epsilon(1e-14));
  double fastest = 0;
  for (double t = 0; t < 0.04; t += 1e-5) {
    const VialState v = vm.at(t);
    for (const Vec3& body : {Vec3(0.013, 0, 0.0275), Vec3(0, -0.013, -0.0275)})
      fastest = std::max(fastest, v.wall_velocity(v.centre + v.rotation * body).norm());
  }
  CHECK(fastest <= wall_speed_bound_m_s(s));
  CHECK(fastest >= 0.9 * theta0 * w * arm);
  // A swing after a translation and a wobbling precession: the composition's derivatives.
  const Swing sw{Vec3(0.01, 0.0, 0.08), Vec3(0.0, 0.6, 0.8), 0.2, 0.4};
  Precession p;
  p.cone_axis = Vec3::UnitX(), p.tilt_rad = 0.26, p.rate_rad_s = 2 * M_PI * 17.6;
  for (bool spin : {false, true}) {
    p.spin = spin;
    CAPTURE(spin);
    check_against_finite_differences(VialMotion(17.6, {{Vec3::UnitX(), 0.025, 1, 0.0}, {Vec3::UnitY(), 0.006, 1, 0.5 * M_PI}}, p, sw));
  }
}
