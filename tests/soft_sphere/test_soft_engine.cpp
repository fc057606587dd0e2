// The soft-sphere engine against the analytic answers of docs/model.md §4.3 and §8.
#include "core/contact_scales.hpp"
#include "core/placement.hpp"
#include "core/state_archive.hpp"
#include "core/scene_loader.hpp"
#include "run/driver.hpp"
#include "run/session.hpp"
#include "core/vial_motion.hpp"
#include "soft_sphere/soft_engine.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <random>

TEST_SUITE_BEGIN("unit/soft_sphere/soft_engine");

using namespace millsim;
using millsim::soft::SoftSphereEngine;

namespace {

using test::fmt;

// Two 4.76 mm balls approaching head-on at +-v, or one ball flying at a cap, in a still vial
// without gravity or friction.
std::string two_balls(double e, double v) {
  return "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [-3.0, 0.0, 0.0]\nvelocity_m_s = [" + fmt(v) +
         ", 0, 0]\n[[balls.at]]\nposition_mm = [3.0, 0.0, 0.0]\nvelocity_m_s = [" + fmt(-v) +
         ", 0, 0]\n[material]\nfriction = 0\nrestitution = " + fmt(e) +
         "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.002\nwarmup_s = 0\n";
}
std::string ball_at_cap(double e, double v) {
  return "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 25.0]\nvelocity_m_s = [0, 0, " + fmt(v) +
         "]\n[material]\nfriction = 0\nrestitution = " + fmt(e) +
         "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.004\nwarmup_s = 0\n";
}

struct Outcome {
  std::vector<Impact> impacts;
  std::vector<Vec3> v, w;
};
Outcome run_to_end(const Scene& s) {
  SoftSphereEngine eng(s);
  test::Collect sink;
  eng.advance_to(s.run.duration_s, sink);
  eng.flush_open_impacts(sink);
  const BallsView b = eng.balls();
  return {sink.impacts, {b.velocity.begin(), b.velocity.end()}, {b.spin.begin(), b.spin.end()}};
}

}  // namespace

TEST_CASE("binary head-on ball-ball: restitution, dissipation, duration and peak overlap (docs/model.md §4.3, §8)") {
  for (double e : {0.3, 0.6, 0.9}) {
    CAPTURE(e);
    const double v = 1.0;
    const Scene s = test::scene_from(two_balls(e, v));
    const Outcome o = run_to_end(s);
    REQUIRE(o.impacts.size() == 1);
    const Impact& im = o.impacts[0];
    const double m = s.balls.ball_mass_kg(), meff = reduced_mass(m, m);
    const double k1 = stiffness_k1(s.material.youngs_modulus_pa, s.balls.radius_m);
    const double e_meas = (o.v[1].x() - o.v[0].x()) / (2 * v);
    CHECK(std::fabs(e_meas - e) < 2e-3);
    CHECK(im.dissipated_J == test::rel(0.5 * meff * 4 * v * v * (1 - e * e), 0.005));
    CHECK(im.duration_s == test::rel(contact_duration(meff, k1, e), 0.02));
    CHECK(im.max_overlap_m == test::rel(2 * v * std::sqrt(meff / k1), 0.02));
    CHECK(im.kind == ImpactKind::ball_ball);
    CHECK(im.impact_angle_deg == doctest::Approx(0.0));
    CHECK(im.v_n_m_s == doctest::Approx(2 * v).epsilon(1e-3));
    CHECK(im.flags == 0u);
  }
}

TEST_CASE("two balls closing from inside the skin meet on time: the pairs within reach cover twice the largest displacement") {
  // Head-on at +-v from a gap of 0.4 mm, inside the 0.476 mm skin: the pair is in the Verlet
  // list from the start, and the balls touch when each has moved 0.2 mm, before the list is
  // rebuilt (at 0.238 mm). The gap closes at twice the largest displacement, so a reach of one
  // displacement would leave the pair out until the rebuild and let the balls sink 76 um into
  // each other; checked here is the analytic impact instead (docs/model.md §4.3).
  const double e = 0.7, v = 1.0;
  std::string toml = two_balls(e, v);
  for (const char* from : {"[-3.0, 0.0, 0.0]", "[3.0, 0.0, 0.0]"}) {
    const std::string to = from[1] == '-' ? "[-2.58, 0.0, 0.0]" : "[2.58, 0.0, 0.0]";  // centres 5.16 mm apart
    toml.replace(toml.find(from), std::strlen(from), to);
  }
  const Scene s = test::scene_from(toml);
  REQUIRE(s.soft.skin_over_diameter == doctest::Approx(0.1));
  const Outcome o = run_to_end(s);
  REQUIRE(o.impacts.size() == 1);
  const Impact& im = o.impacts[0];
  const double m = s.balls.ball_mass_kg(), meff = reduced_mass(m, m);
  const double k1 = stiffness_k1(s.material.youngs_modulus_pa, s.balls.radius_m);
  CHECK(im.t == test::rel(0.2e-3 / v, 0.01));  // first touch when each moved 0.2 mm
  CHECK(im.max_overlap_m == test::rel(2 * v * std::sqrt(meff / k1), 0.02));
  CHECK((o.v[1].x() - o.v[0].x()) / (2 * v) == doctest::Approx(e).epsilon(3e-3));
}

TEST_CASE("binary head-on ball-wall (cap): restitution, dissipation, duration and peak overlap") {
  for (double e : {0.3, 0.6, 0.9}) {
    CAPTURE(e);
    const double v = 1.5;
    const Scene s = test::scene_from(ball_at_cap(e, v));
    const Outcome o = run_to_end(s);
    REQUIRE(o.impacts.size() == 1);
    const Impact& im = o.impacts[0];
    const double m = s.balls.ball_mass_kg();
    const double k1 = stiffness_k1(s.material.youngs_modulus_pa, s.balls.radius_m);
    CHECK(std::fabs(-o.v[0].z() / v - e) < 2e-3);
    CHECK(im.kind == ImpactKind::ball_cap);
    CHECK(im.j == 2);  // the +a cap
    CHECK(im.dissipated_J == test::rel(0.5 * m * v * v * (1 - e * e), 0.005));
    CHECK(im.duration_s == test::rel(contact_duration(m, k1, e), 0.02));
    CHECK(im.max_overlap_m == test::rel(v * std::sqrt(m / k1), 0.02));
  }
}

TEST_CASE("the contact counters count the steps a contact is handled: its duration over dt, and the step it ends in") {
  // What sets a dense scene's cost per ball-step (millsim bench's contacts per ball-step): one
  // impact is handled on every step of geometric overlap and once more at separation. The overlap
  // outlasts the force (docs/model.md §4.1): from delta0 = delta_max (1 - e^2), where the force
  // ends, the balls part at e times the approach speed.
  for (const bool at_wall : {false, true}) {
    CAPTURE(at_wall);
    const Scene s = test::scene_from(at_wall ? ball_at_cap(0.6, 1.5) : two_balls(0.6, 1.0));
    SoftSphereEngine eng(s);
    test::Collect sink;
    eng.advance_to(s.run.duration_s, sink);
    REQUIRE(sink.impacts.size() == 1);
    double dt = 0, pair_steps = -1, wall_steps = -1;
    for (const auto& [key, value] : eng.numerical_settings())
      if (key == "dt_s") dt = value;
    for (const auto& [key, value] : eng.counters().extra) {
      if (key == "ball_ball_contact_steps") pair_steps = value;
      if (key == "wall_contact_steps") wall_steps = value;
    }
    const Impact& im = sink.impacts[0];
    const double e = s.material.restitution;
    const double parting_s = im.max_overlap_m * (1 - e * e) / (e * im.v_n_m_s);
    const double expected = (im.duration_s + parting_s) / dt + 1;
    CHECK(expected > 40);  // tens of steps per contact: the count is not a trivial 0 or 1
    CHECK(std::fabs((at_wall ? wall_steps : pair_steps) - expected) <= 1.0);
    CHECK((at_wall ? pair_steps : wall_steps) == 0);
  }
}

TEST_CASE("ball-side head-on: the cylinder wall restitutes like the caps") {
  const double e = 0.6, v = 1.0;
  const Scene s = test::scene_from(
      "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [10.0, 0, 0]\nvelocity_m_s = [1.0, 0, 0]\n"
      "[material]\nfriction = 0\nrestitution = 0.6\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.01\nwarmup_s = 0\n");
  const Outcome o = run_to_end(s);
  REQUIRE(o.impacts.size() == 1);
  CHECK(o.impacts[0].kind == ImpactKind::ball_side);
  CHECK(std::fabs(-o.v[0].x() / v - e) < 2e-3);
}

TEST_CASE("head-on against a moving wall: restitution in the wall frame") {
  // The vial translates along its axis, x = 25 mm sin(wt): at t = 0 the -a cap moves at
  // 2.76 m/s towards a ball resting just above it, while the wall's acceleration is ~0.
  for (double e : {0.3, 0.6, 0.9}) {
    CAPTURE(e);
    const Scene s = test::scene_from(
        "[motion]\nfrequency_hz = 17.6\n[[motion.translation]]\naxis = \"z\"\namplitude_mm = 25\n"
        "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -26.115]\n"
        "[material]\nfriction = 0\nrestitution = " + fmt(e) +
        "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.0002\nwarmup_s = 0\n");
    const Outcome o = run_to_end(s);
    REQUIRE(o.impacts.size() == 1);
    const Impact& im = o.impacts[0];
    const VialMotion vm(s);
    const double u_open = vm.at(im.t).velocity.z(), u_close = vm.at(im.t + im.duration_s).velocity.z();
    CHECK(im.v_n_m_s == doctest::Approx(u_open).epsilon(1e-3));
    const double e_meas = (o.v[0].z() - u_close) / u_open;
    CHECK(std::fabs(e_meas - e) < 2e-3);
    const double m = s.balls.ball_mass_kg();
    CHECK(im.dissipated_J == test::rel(0.5 * m * u_open * u_open * (1 - e * e), 0.005));
    // The wall's work = the ball's kinetic energy gain + the dissipation.
    CHECK(im.wall_work_J == test::rel(0.5 * m * o.v[0].squaredNorm() + im.dissipated_J, 1e-3));
  }
}

TEST_CASE("ball released at rest touching the floor: overlap bounds and period (docs/model.md §8)") {
  const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -26.12]\n"
                                   "[material]\nfriction = 0\nrestitution = 0.7\n[run]\nduration_s = 0.01\nwarmup_s = 0\n");
  SoftSphereEngine eng(s);
  test::Collect sink;
  const double m = s.balls.ball_mass_kg(), g = 9.81, r = s.balls.radius_m;
  const double k1 = eng.normal_law().k1(), k2 = eng.normal_law().k2();
  const double floor_z = -0.0285;
  std::vector<double> t, d;
  for (int k = 0; k < 3000; ++k) {
    eng.advance_to(eng.time() + 0.5 * eng.dt(), sink);
    t.push_back(eng.time());
    d.push_back(r - (eng.balls().position[0].z() - floor_z));
  }
  const double dmax = *std::max_element(d.begin(), d.end());
  CHECK(dmax == test::rel(2 * m * g / k1, 0.01));
  // After the first loading the ball oscillates on the K2 branch.
  std::vector<double> minima;
  double dmin = 1;
  for (std::size_t k = 1; k + 1 < d.size(); ++k) {
    if (t[k] < 1e-5) continue;
    if (d[k] < d[k - 1] && d[k] <= d[k + 1]) {
      // parabola through the three samples
      const double a = d[k - 1], b = d[k], c = d[k + 1], h = t[k] - t[k - 1];
      const double denom = a - 2 * b + c;
      minima.push_back(t[k] + (denom > 0 ? 0.5 * h * (a - c) / denom : 0.0));
      dmin = std::fmin(dmin, b - (denom > 0 ? (a - c) * (a - c) / (8 * denom) : 0.0));
    }
  }
  REQUIRE(minima.size() >= 10);
  CHECK(dmin == test::rel(2 * m * g * (1 / k1 - 1 / k2), 0.01));
  const double period = (minima.back() - minima.front()) / static_cast<double>(minima.size() - 1);
  CHECK(period == test::rel(2 * M_PI * std::sqrt(m / k2), 0.01));
}

TEST_CASE("a ball settling on a still floor comes to rest at overlap m g / K1 and gains no energy") {
  const Scene s = test::scene_from(
      "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -25.0]\n"
      "[material]\nrestitution = 0.5\n[run]\nduration_s = 0.1\nwarmup_s = 0\n");
  SoftSphereEngine eng(s);
  test::Collect sink;
  const EnergyLedger l0 = eng.ledger();
  eng.advance_to(0.1, sink);
  const EnergyLedger l1 = eng.ledger();
  CHECK(l1.mechanical_J() + l1.stored_J < l0.mechanical_J());
  CHECK(l1.wall_work_J == 0.0);
  const double m = s.balls.ball_mass_kg();
  const double overlap = s.balls.radius_m - (eng.balls().position[0].z() + 0.0285);
  // Resting on the K2 branch, delta = delta0 + m g/K2 = delta_max (1 - e^2) + m g/K2: carrying
  // the weight needs delta_max >= m g/K1, so delta >= m g/K1 (equality for slow loading,
  // docs/model.md §8), and delta_max never exceeds the first impact's peak overlap.
  REQUIRE(!sink.impacts.empty());
  CHECK(overlap >= m * 9.81 / eng.normal_law().k1() * (1 - 1e-6));
  CHECK(overlap <= sink.impacts.front().max_overlap_m);
  CHECK(std::fabs(eng.balls().velocity[0].z()) < 1e-4);
}

TEST_CASE("oblique frictional impacts: energy never increases, |T| <= mu N over the impact, a sliding impact meets Coulomb's impulse") {
  for (double mu : {0.0, 0.1, 0.4, 1.0}) {
    for (double offset_mm : {0.5, 2.0, 3.5, 4.5}) {
      CAPTURE(mu);
      CAPTURE(offset_mm);
      const Scene s = test::scene_from(
          "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [-2.5, 0, 0]\nvelocity_m_s = [1.0, 0, 0]\n"
          "[[balls.at]]\nposition_mm = [2.5, " + fmt(offset_mm) + ", 0]\nvelocity_m_s = [-1.0, 0, 0]\n"
          "[material]\nrestitution = 0.7\nfriction = " + fmt(mu) +
          "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.004\nwarmup_s = 0\n");
      SoftSphereEngine eng(s);
      test::Collect sink;
      const double e0 = eng.ledger().mechanical_J();
      bool never_gained = true;
      while (eng.time() < 0.004) {
        eng.advance_to(eng.time() + 10 * eng.dt(), sink);
        never_gained &= eng.ledger().mechanical_J() <= e0 * (1 + 1e-12);
      }
      CHECK(never_gained);
      REQUIRE(sink.impacts.size() == 1);
      const Impact& im = sink.impacts[0];
      CHECK(im.dissipated_tangential_J >= 0);
      CHECK(im.dissipated_normal_J > 0);
      const BallsView b = eng.balls();
      CHECK(eng.ledger().mechanical_J() == doctest::Approx(e0 - im.dissipated_J).epsilon(2e-3));
      // Impulse on ball 0: normal part J_n n, tangential J_t; |J_t| <= mu |J_n| since |T| <= mu N.
      const Vec3 J = s.balls.ball_mass_kg() * (b.velocity[0] - Vec3(1, 0, 0));
      // The normal at first touch (the balls move along x only until then); it turns by
      // ~ v_t t_c / d ~ 2e-3 rad during the contact, hence the 5e-3 allowance.
      const double o = offset_mm * 1e-3, d = 2 * s.balls.radius_m;
      const Vec3 n0 = Vec3(-std::sqrt(d * d - o * o), -o, 0) / d;
      const double Jn = std::fabs(J.dot(n0)), Jt = (J - J.dot(n0) * n0).norm();
      CHECK(Jt <= (mu + 5e-3) * Jn);
      // Sliding throughout (tangent of the impact angle above 7/2 mu (1 + e): 0.6 at mu = 0.1,
      // met from offset 3.5 mm, 47 deg): Coulomb's |J_t| = mu |J_n| exactly, and the spin from the
      // tangential impulse's moment about the centre, I w = r |J_t|, 5 |J_t| / (2 m r) (within 3 %:
      // J_t is split off along the normal at first touch, which turns during the contact).
      if (mu == 0.1 && offset_mm >= 3.5) {
        CHECK(Jt == doctest::Approx(mu * Jn).epsilon(0.02));
        CHECK(b.spin[0].norm() == doctest::Approx(5 * Jt / (2 * s.balls.ball_mass_kg() * s.balls.radius_m)).epsilon(0.03));
      }
    }
  }
}

namespace {
double elastic_gas_drift(double steps_per_contact) {
  Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\ncount = 40\n[material]\nfriction = 0\nrestitution = 1.0\n"
                             "[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.05\nwarmup_s = 0\n");
  const BallSetup b = place_balls(s, VialMotion(s));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0, 1.0);
  for (std::size_t i = 0; i < b.position.size(); ++i)
    s.balls.explicit_init.push_back({b.position[i], Vec3(g(rng), g(rng), g(rng)), Vec3::Zero()});
  s.soft.steps_per_contact = steps_per_contact;
  SoftSphereEngine eng(s);
  test::Collect sink;
  const double e0 = eng.ledger().kinetic_J;
  double worst = 0;
  for (int k = 1; k <= 50; ++k) {
    eng.advance_to(1e-3 * k, sink);
    const EnergyLedger l = eng.ledger();
    worst = std::fmax(worst, std::fabs(l.kinetic_J + l.stored_J - e0) / e0);
  }
  CHECK(sink.impacts.size() > 100);
  return worst;
}
}  // namespace

TEST_CASE("elastic gas (e = 1, mu = 0, no gravity, still vial): energy drift bounded, shrinking with dt") {
  const double d40 = elastic_gas_drift(40), d80 = elastic_gas_drift(80);
  MESSAGE("elastic gas energy drift: n=40 " << d40 << ", n=80 " << d80);
  CHECK(d40 < 1e-3);
  CHECK(d80 < 0.5 * d40);
}

TEST_CASE("the energy ledger closes within 2e-4 of the wall work on the SPEX, planetary and mixer scenes (docs/model.md §8)") {
  // Measured 5.2e-5 (SPEX) and 1.1e-5 (planetary, balls rolling on a wall at 13 g) over 0.1 s;
  // the mixer's four balls over 0.5 s, in its flat-ended jar and in a capsule (one smooth wall,
  // core/cavity.hpp). Before the spring's work was booked with the force the balls felt
  // (tangential_update), the planetary scene missed 7e-3 and a dense bed 8e-3, halving with
  // each doubling of the steps per contact.
  const std::vector<std::pair<const char*, std::vector<std::string>>> cases = {
      {"configs/spex8000.toml", {"run.duration_s=0.1"}},
      {"configs/planetary_pm100.toml", {"run.duration_s=0.1"}},
      {"configs/mixer_mm400.toml", {"run.duration_s=0.5", "balls.count=4"}},
      {"configs/mixer_mm400.toml",
       {"run.duration_s=0.5", "balls.count=4", "vial.shape=\"capsule\"", "vial.diameter_mm=26", "vial.length_mm=55"}}};
  for (const auto& [config, sets] : cases) {
    CAPTURE(config);
    CAPTURE(sets.back());
    std::vector<std::string> all = sets;
    all.push_back("run.warmup_s=0.02");
    const Scene s = load_scene_file(test::source_path(config), all).scene;
    SoftSphereEngine eng(s);
    RunOutcome r = run_engine(eng, s, RunOptions{}, nullptr);
    const double rel = r.summary.ledger_residual_rel;
    MESSAGE(std::string(config) << " (" << sets.back() << ") ledger residual: " << rel);
    CHECK(rel < 2e-4);
    CHECK(r.summary.ledger_wall_work_J > 0);
    CHECK(r.summary.impacts > (s.balls.count > 10 ? 1000 : 100));
  }
}

TEST_CASE("same config and seed give a bit-identical impact log") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {"run.duration_s=0.03", "run.warmup_s=0"}).scene;
  const Outcome a = run_to_end(s), b = run_to_end(s);
  REQUIRE(a.impacts.size() > 100);
  CHECK(test::identical(a.impacts, b.impacts));
  Scene s2 = s;
  s2.run.seed = 99;
  const Outcome c = run_to_end(s2);
  CHECK_FALSE(test::identical(a.impacts, c.impacts));
}

TEST_CASE("balls renumbered in space keep their numbers: the view and the log name each ball as the scene placed it") {
  // 40 balls (enough for the neighbour grid, so the engine renumbers them) on a 8 x 5 grid,
  // numbered against the grid's cell order; all at rest without gravity except ball 0, which
  // runs into ball 1 along -x.
  std::string toml = "[balls]\ndiameter_mm = 2.0\n";
  std::vector<Vec3> placed;
  for (int k = 0; k < 40; ++k) {
    const Vec3 p_mm(3.0 * (7 - k % 8) - 10.5, 3.0 * (4 - k / 8) - 6.0, 0.0);
    placed.push_back(1e-3 * p_mm);
    toml += "[[balls.at]]\nposition_mm = [" + fmt(p_mm.x()) + ", " + fmt(p_mm.y()) + ", 0]\nvelocity_m_s = [" +
            (k == 0 ? "-1.0" : "0") + ", 0, 0]\n";
  }
  toml += "[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.002\nwarmup_s = 0\n";
  const Scene s = test::scene_from(toml);
  SoftSphereEngine eng(s);
  test::Collect sink;
  eng.advance_to(0.0004, sink);  // before the contact (1 mm gap at 1 m/s)
  BallsView b = eng.balls();
  REQUIRE(b.position.size() == 40);
  for (int k = 1; k < 40; ++k) {
    CAPTURE(k);
    CHECK(b.position[k] == placed[k]);  // at rest, untouched: bit for bit where placed
  }
  CHECK(b.position[0].x() == test::rel(placed[0].x() - eng.time() * 1.0, 1e-9));
  CHECK(b.velocity[0].x() == -1.0);
  CHECK(sink.impacts.empty());
  eng.advance_to(0.002, sink);
  REQUIRE(!sink.impacts.empty());
  CHECK(sink.impacts.front().kind == ImpactKind::ball_ball);
  CHECK(sink.impacts.front().i == 0);
  CHECK(sink.impacts.front().j == 1);
  b = eng.balls();
  CHECK(b.velocity[1].x() < -0.1);  // ball 1 took the momentum
  for (int k = 9; k < 40; ++k) CHECK(b.position[k] == placed[k]);  // the other rows never moved
}

TEST_CASE("threads: 1, 2 and 3 give the same impact log, balls and ledger bit for bit, and a checkpoint moves between counts") {
  // The literal reading's motion (friction, a precessing vial, contacts opening and closing
  // every step) with 231 balls packed into a vial of 16 x 20 mm (40 % of its volume), springs
  // 100 times softer so that 0.02 s is cheap and contacts last long (about 8000 impacts). With
  // threads, a ball that pairs of two members reach (about 27 of the 231 at 2 threads, more at
  // 3 and 8) has its pair forces summed in the one-thread order from its terms, and the contact
  // slots change after the stages in the one-thread order (soft_engine.hpp, StageLog). Summing
  // such a ball's terms in another order fails this test. Three threads on two cores is the
  // odd split and the oversubscribed team; eight leave some members few balls.
  const Scene s = load_scene_file(test::source_path("configs/spex8000_literal.toml"),
                                  {"balls.diameter_mm=2.36", "balls.total_mass_g=12.5", "vial.diameter_mm=16",
                                   "vial.length_mm=20", "soft_sphere.stiffness_scale=0.01", "run.duration_s=0.02",
                                   "run.warmup_s=0"})
                      .scene;
  struct Run {
    std::vector<Impact> impacts;
    std::vector<Vec3> x, v, w;
    EnergyLedger ledger;
  };
  auto run = [&](unsigned threads, unsigned resume_threads) {
    SoftSphereEngine e(s);
    e.set_threads(threads);
    test::Collect sink;
    e.advance_to(0.75 * s.run.duration_s, sink);  // after the pair list has changed
    SoftSphereEngine f(s);  // the second half on a fresh engine from a checkpoint
    f.set_threads(resume_threads);  // before the state, as millsim run --resume does
    StateWriter out;
    e.save_state(out);
    StateReader in(out.bytes());
    f.load_state(in);
    f.advance_to(s.run.duration_s, sink);
    f.flush_open_impacts(sink);
    const BallsView b = f.balls();
    return Run{sink.impacts, {b.position.begin(), b.position.end()}, {b.velocity.begin(), b.velocity.end()},
               {b.spin.begin(), b.spin.end()}, f.ledger()};
  };
  const Run one = run(1, 1);
  REQUIRE(one.impacts.size() > 6000);
  for (const auto& [threads, resume] : {std::pair{2u, 1u}, std::pair{3u, 2u}, std::pair{8u, 5u}}) {
    CAPTURE(threads);
    CAPTURE(resume);
    const Run r = run(threads, resume);
    CHECK(test::identical(r.impacts, one.impacts));
    CHECK(std::memcmp(r.x.data(), one.x.data(), one.x.size() * sizeof(Vec3)) == 0);
    CHECK(std::memcmp(r.v.data(), one.v.data(), one.v.size() * sizeof(Vec3)) == 0);
    CHECK(std::memcmp(r.w.data(), one.w.data(), one.w.size() * sizeof(Vec3)) == 0);
    CHECK(r.ledger.stored_J == one.ledger.stored_J);
    CHECK(r.ledger.dissipated_J == one.ledger.dissipated_J);
    CHECK(r.ledger.wall_work_J == one.ledger.wall_work_J);
  }
  SoftSphereEngine e(s);
  CHECK_THROWS_WITH_AS(e.set_threads(0), doctest::Contains("at least 1"), std::invalid_argument);
}

TEST_CASE("steps per contact past the integrator's stability limit are refused by the engine, few steps warn") {
  const Scene base = load_scene_file(test::source_path("configs/binary_head_on.toml")).scene;
  auto error_with = [&](const std::string& set) {
    try {
      SoftSphereEngine::validate(test::scene_from(read_scene_text(test::source_path("configs/binary_head_on.toml")), {set}));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error_with("soft_sphere.steps_per_contact=1.5").find("soft_sphere.steps_per_contact gives omega dt") != std::string::npos);
  CHECK(error_with("soft_sphere.steps_per_contact=1.5").find("beyond what the engine supports") != std::string::npos);
  // A very stiff tangential spring is the stiffest one: refused even at the default n = 40.
  CHECK(error_with("soft_sphere.kt0_over_k1=1000").find("soft_sphere.kt0_over_k1 gives omega dt = 3.25") != std::string::npos);
  CHECK(SoftSphereEngine::validate(base).empty());
  const Scene coarse = test::scene_from(read_scene_text(test::source_path("configs/binary_head_on.toml")), {"soft_sphere.steps_per_contact=6"});
  const auto warnings = SoftSphereEngine::validate(coarse);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("fewer than 10 steps") != std::string::npos);
}

TEST_CASE("whole runs with the baseline and the AVX2 copies of the kernels give the same impact log and state, bit for bit") {
  if (!avx2_copy_available()) {
    MESSAGE("this CPU has no AVX2: only the baseline copy runs here");
    return;
  }
  // Friction on and off, a moving vial and a still one, a sparse and a dense bed: every kernel
  // (kick and drift, the drift scan, the touching pairs, the normals, Walton's springs) runs.
  struct Case {
    const char* config;
    std::vector<std::string> sets;
  };
  const Case cases[] = {
      {"configs/spex8000.toml", {"run.duration_s=0.04", "run.warmup_s=0"}},
      {"configs/spex8000_literal.toml",
       {"motion.precession.rate_rpm=0", "balls.diameter_mm=2.36", "balls.total_mass_g=12.5", "run.duration_s=0.02", "run.warmup_s=0"}},
      {"configs/spex8000.toml", {"material.friction=0", "run.duration_s=0.04", "run.warmup_s=0"}},
      {"configs/drop_on_floor.toml", {"run.duration_s=0.1", "run.warmup_s=0"}},
  };
  for (const Case& c : cases) {
    const std::string config = c.config;
    CAPTURE(config);
    const Scene s = load_scene_file(test::source_path(c.config), c.sets).scene;
    std::uint64_t digest[2];
    std::vector<Vec3> x[2], w[2];
    std::size_t impacts[2];
    for (int k = 0; k < 2; ++k) {
      SoftSphereEngine eng(s);
      eng.set_loop_copy(k == 0 ? LoopCopy::baseline : LoopCopy::avx2);
      test::Collect sink;
      eng.advance_to(s.run.duration_s, sink);
      eng.flush_open_impacts(sink);
      digest[k] = test::log_digest(sink.impacts), impacts[k] = sink.impacts.size();
      x[k].assign(eng.balls().position.begin(), eng.balls().position.end());
      w[k].assign(eng.balls().spin.begin(), eng.balls().spin.end());
    }
    MESSAGE(config << ": " << impacts[0] << " impacts in both copies");
    CHECK(impacts[0] > 0);
    CHECK(digest[0] == digest[1]);
    CHECK(x[0] == x[1]);
    CHECK(w[0] == w[1]);
  }
}

TEST_SUITE_END();
