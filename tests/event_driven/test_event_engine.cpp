// The event-driven engine against analytic answers (docs/model.md §5, §8).
#include "core/placement.hpp"
#include "run/driver.hpp"
#include "run/session.hpp"
#include "event_driven/event_engine.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <random>

TEST_SUITE_BEGIN("unit/event_driven/event_engine");

using namespace millsim;
using millsim::event::EventDrivenEngine;

namespace {
using test::fmt;

/// The closest two balls come, in diameters, over `advances` equal advances of the engine to
/// t_end, every pair looked at after each.
double closest_pair_over(EventDrivenEngine& eng, double t_end, int advances, test::Collect& sink, double diameter) {
  double closest = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= advances; ++k) {
    eng.advance_to(t_end * k / advances, sink);
    const BallsView b = eng.balls();
    for (std::size_t i = 0; i < b.position.size(); ++i)
      for (std::size_t j = i + 1; j < b.position.size(); ++j) closest = std::min(closest, (b.position[i] - b.position[j]).norm() / diameter);
  }
  return closest;
}

/// An engine counter by name; -1 when the engine reports none of that name.
double counter(const EngineCounters& c, const std::string& name) {
  for (const auto& [key, value] : c.extra)
    if (key == name) return value;
  return -1.0;
}
}  // namespace

TEST_CASE("binary head-on: restitution exactly e, dissipation exactly 1/2 m_eff v^2 (1 - e^2)") {
  for (double e : {0.3, 0.7, 1.0}) {
    CAPTURE(e);
    const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml"),
                                    {"material.restitution=" + fmt(e)}).scene;
    EventDrivenEngine eng(s);
    test::Collect sink;
    eng.advance_to(s.run.duration_s, sink);
    REQUIRE(sink.impacts.size() == 1);
    const BallsView b = eng.balls();
    CHECK((b.velocity[1].x() - b.velocity[0].x()) / 2.0 == doctest::Approx(e).epsilon(1e-13));
    const double meff = 0.5 * s.balls.ball_mass_kg();
    CHECK(sink.impacts[0].dissipated_J == doctest::Approx(0.5 * meff * 4.0 * (1 - e * e)).epsilon(1e-12).scale(1e-18));
    CHECK(sink.impacts[0].duration_s == 0.0);
    // first touch: centres 2r apart, after a (6 - 4.76) mm gap closed at 2 m/s
    CHECK(sink.impacts[0].t == doctest::Approx((6e-3 - 2 * s.balls.radius_m) / 2.0).epsilon(1e-12));
  }
}

namespace {
/// Impact phases of a ball bouncing on the -a cap of a vial vibrating along its vertical axis,
/// z = A sin(w t + theta0), started leaving the cap at phase theta0 with the period-1 orbit's
/// speed pi g / w (docs/model.md §8).
std::vector<double> bouncing_phases(double Gamma, double e, double theta0, double start_offset, int impacts) {
  const double f = 10.0, w = 2 * M_PI * f, g = 9.81, A = Gamma * g / (w * w);
  const double theta_start = theta0 + start_offset;
  const double v_plate = A * w * std::cos(theta_start), v_rel = 2 * e / (1 + e) * M_PI * g / w;
  const Scene s = test::scene_from(
      "[motion]\nfrequency_hz = " + fmt(f) + "\n[[motion.translation]]\naxis = \"z\"\namplitude_mm = " + fmt(A * 1e3) +
      "\nphase_deg = " + fmt(theta_start * 180 / M_PI) +
      "\n[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -26.12]\nvelocity_m_s = [0, 0, " +
      fmt(v_plate + v_rel) + "]\n[material]\nfriction = 0\nrestitution = " + fmt(e) +
      "\n[event_driven]\ntc_model = false\n[run]\nduration_s = 100\nwarmup_s = 0\n");
  EventDrivenEngine eng(s);
  test::Collect sink;
  while (static_cast<int>(sink.impacts.size()) < impacts && eng.time() < 100) eng.advance_to(eng.time() + 0.5, sink);
  std::vector<double> phases;
  for (const Impact& im : sink.impacts) phases.push_back(std::fmod(w * im.t + theta_start, 2 * M_PI));
  return phases;
}
}  // namespace

TEST_CASE("ball on a vibrating cap: the period-1 impact phase is theta* = 0.80547 at Gamma = 1.5116, e = 0.5") {
  const double e = 0.5, Gamma = 1.5116;
  const double theta = std::acos(M_PI * (1 - e) / ((1 + e) * Gamma));
  CHECK(theta == doctest::Approx(0.80547).epsilon(1e-5));
  const auto ph = bouncing_phases(Gamma, e, theta, 0.0, 60);
  REQUIRE(ph.size() >= 60);
  for (std::size_t k = 40; k < ph.size(); ++k) CHECK(std::fabs(ph[k] - 0.80547) < 1e-4);
}

TEST_CASE("ball on a vibrating cap: just above Gamma_pd = 1.52682 the orbit is period-2") {
  const double e = 0.5, Gamma = 1.56;
  const double theta = std::acos(M_PI * (1 - e) / ((1 + e) * Gamma));
  const auto ph = bouncing_phases(Gamma, e, theta, 1e-3, 400);
  REQUIRE(ph.size() >= 400);
  const std::size_t k = ph.size() - 1;
  MESSAGE("period-2 phases: " << ph[k - 1] << ", " << ph[k]);
  CHECK(std::fabs(ph[k] - ph[k - 1]) > 0.02);      // alternates between two phases
  CHECK(std::fabs(ph[k] - ph[k - 2]) < 1e-4);      // and repeats every second impact
  CHECK(std::fabs(ph[k - 1] - ph[k - 3]) < 1e-4);
}

TEST_CASE("elastic gas in a still vial: energy conserved to 1e-9 over 1e6 events") {
  Scene s = test::scene_from("[balls]\ndiameter_mm = 2.36\ncount = 200\n[material]\nfriction = 0\nrestitution = 1.0\n"
                             "[gravity]\nvector_m_s2 = [0, 0, 0]\n[event_driven]\ntc_model = false\n");
  const BallSetup b = place_balls(s, VialMotion(s));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N(0, 1);
  const Vec3 c0 = VialMotion(s).at(0).centre;
  for (std::size_t i = 0; i < b.position.size(); ++i)
    s.balls.explicit_init.push_back({b.position[i] - c0, Vec3(N(rng), N(rng), N(rng)), Vec3::Zero()});
  EventDrivenEngine eng(s);
  test::Collect sink;
  const double e0 = eng.ledger().kinetic_J;
  while (eng.events() < 1'000'000) eng.advance_to(eng.time() + 0.5, sink);
  const double e1 = eng.ledger().kinetic_J;
  MESSAGE("elastic gas: " << eng.events() << " events, " << sink.impacts.size() << " impacts, relative energy change "
                          << (e1 - e0) / e0);
  CHECK(std::fabs(e1 - e0) / e0 < 1e-9);
  CHECK(sink.impacts.size() > 100000);
}

TEST_CASE("event lists: with cell crossings and stale events taken from the lists, no two balls ever pass through each other") {
  // 300 balls in the shaking vial (cell grid, per-ball event lists): a crossing scans only the
  // 9 cells it brings near, a stale event takes the next contact in the ball's list. A contact
  // either shortcut missed would let two balls interpenetrate; every pair is checked after
  // each of 400 short advances.
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"),
                                  {"balls.diameter_mm=2.36", "balls.count=300", "run.duration_s=0.1", "run.warmup_s=0"})
                      .scene;
  EventDrivenEngine eng(s);
  test::Collect sink;
  const double closest = closest_pair_over(eng, 0.1, 400, sink, 2 * s.balls.radius_m);
  const EngineCounters c = eng.counters();
  MESSAGE("event lists: " << c.events << " events, " << counter(c, "cell_crossings") << " crossings, "
                          << counter(c, "stale_events") << " stale; closest pair " << closest << " diameters");
  CHECK(counter(c, "cell_crossings") > 10000);
  CHECK(counter(c, "stale_events") > 1000);
  CHECK(counter(c, "event_list_overflows") == 0);
  CHECK(closest > 1 - 1e-6);
}

TEST_CASE("event lists: a ball with more predicted contacts than its list holds is rescanned in full, and nothing is missed") {
  // 31 balls on a sphere of 10 mm, all moving to its centre (no gravity, elastic, smooth): every
  // pair approaches and would meet, 30 contacts per ball against the list's 24 slots. The
  // overflow must stay in its slots (without the bound the lists run into each other and off
  // the end: a crash), be counted, and the ball be rescanned: no two balls may pass through each
  // other, and the energy stays. (Here the partners' own rescans also find what an overflow
  // leaves out, so this scene alone does not show the rescan is needed.)
  Scene s = test::scene_from("[balls]\ndiameter_mm = 2.36\ncount = 31\n[material]\nfriction = 0\nrestitution = 1.0\n"
                             "[gravity]\nvector_m_s2 = [0, 0, 0]\n[event_driven]\ntc_model = false\n");
  const int n = 31;
  for (int k = 0; k < n; ++k) {  // a Fibonacci sphere: about 6 mm between neighbours
    const double z = 1 - (2 * k + 1.0) / n, rho = std::sqrt(1 - z * z), phi = k * M_PI * (3 - std::sqrt(5.0));
    const Vec3 u(rho * std::cos(phi), rho * std::sin(phi), z);
    s.balls.explicit_init.push_back({0.01 * u, -0.5 * u, Vec3::Zero()});
  }
  EventDrivenEngine eng(s);
  test::Collect sink;
  const double e0 = eng.ledger().kinetic_J;
  const double closest = closest_pair_over(eng, 0.04, 400, sink, 2 * s.balls.radius_m);
  const double overflows = counter(eng.counters(), "event_list_overflows");
  MESSAGE("converging balls: " << sink.impacts.size() << " impacts, " << overflows << " list overflows, closest pair " << closest
                               << " diameters");
  CHECK(overflows > 0);
  CHECK(sink.impacts.size() > 60);
  CHECK(closest > 1 - 1e-6);
  CHECK(std::fabs(eng.ledger().kinetic_J - e0) / e0 < 1e-9);
}

TEST_CASE("the energy ledger closes to 1e-8 on the SPEX scene") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {"run.duration_s=0.1", "run.warmup_s=0.02"}).scene;
  EventDrivenEngine eng(s);
  RunOutcome r = run_engine(eng, s, RunOptions{}, nullptr);
  MESSAGE("event engine SPEX ledger residual: " << r.summary.ledger_residual_rel);
  CHECK(r.summary.ledger_residual_rel < 1e-8);
  CHECK(r.summary.impacts > 1000);
  CHECK(r.summary.engine_value("wall_position_corrections") == 0);
}

TEST_CASE("balls settling on a still floor do not stall the run, and gain no energy") {
  const Scene s = test::scene_from("[motion.precession]\naxis = \"z\"\n[balls]\ndiameter_mm = 4.76\ncount = 20\n"
                                   "[material]\nrestitution = 0.5\n[run]\nduration_s = 0.6\nwarmup_s = 0\n");
  EventDrivenEngine eng(s);
  test::Collect sink;
  const double e0 = eng.ledger().mechanical_J();
  eng.advance_to(0.3, sink);
  const std::uint64_t ev1 = eng.events();
  const double e1 = eng.ledger().mechanical_J();
  eng.advance_to(0.6, sink);
  const double rate = static_cast<double>(eng.events() - ev1) / 0.3;  // once settled
  MESSAGE("settled pile: " << rate << " events per simulated second for 20 balls");
  CHECK(e1 < e0);
  CHECK(eng.ledger().mechanical_J() <= e1 + 1e-12 * std::fabs(e1));
  // bounded: at most a few events per ball per TC time (tc ~ 10 us)
  CHECK(rate < 20 * 4 / 1e-5);
}

TEST_CASE("mu = 0 leaves every spin zero") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {"material.friction=0", "run.duration_s=0.05", "run.warmup_s=0"}).scene;
  EventDrivenEngine eng(s);
  test::Collect sink;
  eng.advance_to(0.05, sink);
  REQUIRE(sink.impacts.size() > 100);
  for (const Vec3& w : eng.balls().spin) CHECK(w.norm() == 0.0);
  for (const Impact& im : sink.impacts) CHECK(im.dissipated_tangential_J == 0.0);
}

TEST_CASE("event engine: same config and seed give a bit-identical impact log") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {"balls.diameter_mm=2.36", "run.duration_s=0.02", "run.warmup_s=0"}).scene;
  auto run = [&](const Scene& sc) {
    EventDrivenEngine eng(sc);
    test::Collect sink;
    eng.advance_to(0.02, sink);
    return sink.impacts;
  };
  const auto a = run(s), b = run(s);
  REQUIRE(a.size() > 1000);
  CHECK(test::identical(a, b));
  Scene s2 = s;
  s2.run.seed = 3;
  CHECK_FALSE(test::identical(a, run(s2)));
}

TEST_CASE("event engine: one thread only, and more is refused by name") {
  EventDrivenEngine eng(load_scene_file(test::source_path("configs/spex8000.toml")).scene);
  eng.set_threads(1);
  CHECK_THROWS_WITH_AS(eng.set_threads(2), doctest::Contains("the event engine runs on one thread (threads = 2"),
                       std::invalid_argument);
}

// Slow (label "slow"): the sanitizer pass leaves it out.
TEST_CASE("a dense bed (literal reading, tilt fixed, 231 balls of 2.36 mm) runs without a collapse stop and dissipates what the soft engine does" *
          doctest::test_suite("slow/event_driven/event_engine")) {
  // The balls pile into a sliding bed on the low side of the tilted vial, where the first TC rule
  // dissipated 0.74 of the soft engine's E_d and the pure pair rule collapsed (docs/model.md §5.6).
  // Soft reference, the full study's cell (same scene, seed and window, 0.2-1.0 s): 2.586 +-
  // 0.018 W (millsim run configs/spex8000_literal.toml --engine soft --set
  // motion.precession.rate_rpm=0 --set balls.diameter_mm=2.36 --set balls.total_mass_g=12.5
  // --duration 1 --warmup 0.2). docs/model.md claims the engines within 3 % in these beds.
  const Scene s = load_scene_file(test::source_path("configs/spex8000_literal.toml"),
                                  {"motion.precession.rate_rpm=0", "balls.diameter_mm=2.36", "balls.total_mass_g=12.5",
                                   "run.duration_s=1.0", "run.warmup_s=0.2"})
                      .scene;
  REQUIRE(s.balls.count == 231);
  EventDrivenEngine eng(s);
  RunOutcome r = run_engine(eng, s, RunOptions{}, nullptr);  // throws on a collapse or a ball outside
  const double E_d = r.summary.E_d_W, soft = 2.586, soft_err = 0.018;
  MESSAGE("dense bed: E_d = " << E_d << " +- " << r.summary.E_d_stderr_W << " W (soft " << soft << " +- " << soft_err << " W), "
                              << r.summary.events << " events, " << r.summary.engine_value("tc_elastic_impacts") << " TC-elastic");
  CHECK(E_d == doctest::Approx(soft).epsilon(0.03));
  CHECK(r.summary.ledger_residual_rel < 1e-9);
  // friction acts in the bed: most of E_d is tangential, as in the soft engine (0.94 there)
  CHECK(r.summary.E_d_tangential_W > 0.8 * E_d);
}

namespace {
// configs/mixer_mm400.toml with a capsule jar (26 x 55 mm) at 3 Hz (0.3 g: the balls roll in the
// jar's round bottom), four balls, seed 2: with a window of 10 contact durations and without the
// hold a ball's chatter against the wall, curved in its direction of travel, stops the run on the
// collapse guard at 0.37 s (with no window, the default, it runs, at 2.6 M events where the hold
// takes 64 k); with the default hold of one contact duration it runs to the end, the ledger
// closed to round-off (docs/enduring_contacts.md).
Scene rolling_capsule(double wall_hold, const std::string& tc_scale = "inf") {
  return load_scene_file(test::source_path("configs/mixer_mm400.toml"),
                         {"balls.count=4", "motion.mixer.frequency_hz=3", "vial.shape=\"capsule\"", "vial.diameter_mm=26", "vial.length_mm=55",
                          "run.seed=2", "run.duration_s=0.6", "run.warmup_s=0.1", "event_driven.wall_hold=" + std::to_string(wall_hold),
                          "event_driven.tc_scale=" + tc_scale})
      .scene;
}
}  // namespace

TEST_CASE("the wall hold (the default) lets four balls rolling together in a capsule run to the end, the ledger closed") {
  const Scene s = rolling_capsule(1.0);
  REQUIRE(s.event.wall_hold == load_scene_file(test::source_path("configs/mixer_mm400.toml"), {}).scene.event.wall_hold);
  EventDrivenEngine eng(s);
  RunOutcome r = run_engine(eng, s, RunOptions{}, nullptr);
  MESSAGE("with the hold: E_d " << r.summary.E_d_W << " W, ledger " << r.summary.ledger_residual_rel);
  CHECK(r.summary.ledger_residual_rel < 1e-12);
  CHECK(r.summary.impacts > 100);
  CHECK(counter(eng.counters(), "wall_holds") > 0);
}

TEST_CASE("a ball riding a capsule's wall round its ends is one enduring contact: the hold's chords are not real impacts") {
  // configs/mixer_mm400.toml with the capsule at 25 Hz, one ball, seed 2: the ball slides along
  // the side wall from end to end and up each end, pressed by up to v^2 / (R - r) ~ 1000 m/s^2.
  // A chord of one contact duration would come back at ~2 cm/s, above v_real (1.8 cm/s), and so
  // count 4 700 real impacts per s over the scene's window, 0.4-2 s (the soft engine: 191 on this
  // seed); capped at v_real / 2 the chords stay below it, and the real impacts are few.
  const Scene s = load_scene_file(test::source_path("configs/mixer_mm400.toml"),
                                  {"balls.count=1", "motion.mixer.frequency_hz=25", "vial.shape=\"capsule\"", "vial.diameter_mm=26",
                                   "vial.length_mm=55", "run.seed=2"})
                      .scene;
  EventDrivenEngine eng(s);
  RunOutcome r = run_engine(eng, s, RunOptions{}, nullptr);
  MESSAGE("riding ball: E_d " << r.summary.E_d_W << " W, real impacts " << r.summary.collision_rate_per_s << " per s, holds "
                              << counter(eng.counters(), "wall_holds"));
  CHECK(counter(eng.counters(), "wall_holds") > 0);
  CHECK(r.summary.collision_rate_per_s < 300);
  CHECK(r.summary.ledger_residual_rel < 1e-12);
}

TEST_CASE("with a window of 10 and without the wall hold the same capsule run stops on the collapse guard" *
          doctest::test_suite("slow/event_driven/event_engine")) {
  // 5 s in Release: the chatter runs 100 000 collisions within the guard's gap before the stop.
  EventDrivenEngine eng(rolling_capsule(0.0, "10"));
  test::Collect sink;
  std::string what;
  try {
    eng.advance_to(0.6, sink);
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  CHECK(what.find("inelastic collapse") != std::string::npos);
  CHECK(what.find("event_driven.wall_hold = 1 (the default)") != std::string::npos);
}

TEST_SUITE_END();
