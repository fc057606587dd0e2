// Numerical stability at the parameter extremes users push to: each test names the
// extreme and asserts a fact, for both engines where it applies.
#include "core/cavity.hpp"
#include "core/contact_scales.hpp"
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_file.hpp"
#include "io/vial_mesh.hpp"
#include "run/driver.hpp"
#include "run/session.hpp"
#include "core/scene_loader.hpp"
#include "core/vial_motion.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>

#include <filesystem>

TEST_SUITE_BEGIN("unit/cross/extremes");

using namespace millsim;

namespace {

using test::fmt;
constexpr EngineKind kBoth[] = {EngineKind::soft, EngineKind::event};

struct Ran {
  std::vector<Impact> impacts;
  std::vector<Vec3> x, v, w;
  EnergyLedger start, end;
  std::unique_ptr<Engine> engine;
};

/// Runs `s` to its duration with the engine's own loop and returns the final state.
Ran run_plain(EngineKind kind, const Scene& s) {
  Ran r;
  r.engine = make_engine(kind, s);
  r.start = r.engine->ledger();
  test::Collect sink;
  r.engine->advance_to(s.run.duration_s, sink);
  r.engine->flush_open_impacts(sink);
  r.impacts = std::move(sink.impacts);
  const BallsView b = r.engine->balls();
  r.x.assign(b.position.begin(), b.position.end());
  r.v.assign(b.velocity.begin(), b.velocity.end());
  r.w.assign(b.spin.begin(), b.spin.end());
  r.end = r.engine->ledger();
  return r;
}

/// Two 4.76 mm balls head-on at +-v (no gravity, still vial), or one ball at the +a cap.
std::string head_on(double e, double v, const std::string& extra = "") {
  return "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [-3.0, 0.0, 0.0]\nvelocity_m_s = [" + fmt(v) +
         ", 0, 0]\n[[balls.at]]\nposition_mm = [3.0, 0.0, 0.0]\nvelocity_m_s = [" + fmt(-v) +
         ", 0, 0]\n[material]\nfriction = 0\nrestitution = " + fmt(e) +
         "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.002\nwarmup_s = 0\n" + extra;
}
double measured_restitution(const Ran& r, double v) { return (r.v[1].x() - r.v[0].x()) / (2 * v); }

/// The total mass [g] of `count` steel balls of diameter d_mm (the loader rounds mass to a count).
std::string mass_of(int count, double d_mm) {
  Balls steel;  // the default density
  steel.radius_m = 0.5e-3 * d_mm;
  return fmt(count * steel.ball_mass_kg() * 1e3);
}

/// Every ball inside the cavity (within `slack` of the walls) at the engine's time, all finite.
bool all_inside(const Engine& eng, const Scene& s, double slack) {
  const VialMotion motion(s);
  const VialState vs = motion.at(eng.time());
  const BallsView b = eng.balls();
  for (std::size_t i = 0; i < b.position.size(); ++i) {
    if (!b.position[i].allFinite() || !b.velocity[i].allFinite() || !b.spin[i].allFinite()) return false;
    if (max_wall_overlap(cavity_coords(vs.centre, vs.axis, b.position[i]), s.balls.radius_m, s.vial.radius_m,
                         0.5 * s.vial.length_m) > slack)
      return false;
  }
  return true;
}

/// Ledger limits of the two engines (docs/model.md §3): soft integrates, event is exact.
double ledger_limit(EngineKind k) { return k == EngineKind::soft ? 0.01 : 1e-8; }

struct Driven {
  RunSummary summary;
  bool inside = false;
};
Driven drive(EngineKind kind, const Scene& s) {
  auto eng = make_engine(kind, s);
  RunOutcome out = run_engine(*eng, s, RunOptions{}, nullptr);
  // Soft balls overlap walls by up to their peak contact overlap; hard spheres never.
  return {out.summary, all_inside(*eng, s, kind == EngineKind::soft ? 0.2 * s.balls.radius_m : 1e-9)};
}

}  // namespace

TEST_CASE("restitution 0.05 and 1.0: both engines restitute e in a head-on impact") {
  for (double e : {0.05, 1.0})
    for (EngineKind k : kBoth) {
      CAPTURE(e);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const Ran r = run_plain(k, test::scene_from(head_on(e, 1.0)));
      const double got = measured_restitution(r, 1.0);
      MESSAGE(std::string(engine_name(k)) << " e = " << e << ": measured " << got);
      CHECK(got == doctest::Approx(e).epsilon(k == EngineKind::soft ? 5e-3 : 1e-12));
      CHECK(r.end.kinetic_J <= r.start.kinetic_J * (1 + 1e-9));
    }
}

TEST_CASE("Young's modulus x1e-3 and x1e3: the soft step follows, restitution stays e in both engines") {
  double dt_default = 0;
  for (double E_gpa : {200.0, 0.2, 200000.0})
    for (EngineKind k : kBoth) {
      CAPTURE(E_gpa);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const Scene s = test::scene_from(head_on(0.7, 1.0), {"material.youngs_modulus_gpa=" + fmt(E_gpa)});
      const Ran r = run_plain(k, s);
      CHECK(measured_restitution(r, 1.0) == doctest::Approx(0.7).epsilon(k == EngineKind::soft ? 3e-3 : 1e-12));
      if (k == EngineKind::soft) {
        double dt = 0;
        for (const auto& [name, value] : r.engine->numerical_settings())
          if (name == "dt_s") dt = value;
        if (E_gpa == 200.0) dt_default = dt;
        else CHECK(dt / dt_default == doctest::Approx(std::sqrt(200.0 / E_gpa)).epsilon(1e-9));  // dt ~ K1^-1/2
      }
    }
}

TEST_CASE("steps per contact at the stability limit: n = 2 stays finite and dissipative, n = 10 restitutes within 3 %") {
  for (double n : {2.0, 3.0, 5.0, 10.0}) {
    CAPTURE(n);
    const Scene s = test::scene_from(head_on(0.7, 1.0), {"soft_sphere.steps_per_contact=" + fmt(n)});
    const Ran r = run_plain(EngineKind::soft, s);
    const double got = measured_restitution(r, 1.0);
    MESSAGE("soft n = " << n << ": measured restitution " << got << " for e = 0.7");
    CHECK(std::isfinite(got));
    CHECK(r.end.kinetic_J < r.start.kinetic_J);  // never an energy gain, however coarse the step
    if (n >= 10) CHECK(got == doctest::Approx(0.7).epsilon(0.03));
  }
  // Below the limit the engine refuses (tests/soft_sphere/test_soft_engine.cpp) rather than run.
  CHECK_THROWS_AS(make_engine(EngineKind::soft, test::scene_from(head_on(0.7, 1.0), {"soft_sphere.steps_per_contact=1.5"})),
                  ConfigError);
}

TEST_CASE("friction 0, 1 and 1e6 at a 45 deg wall impact: no energy gain, huge friction sticks alike in both engines") {
  double gt_stuck[2] = {NAN, NAN};  // the contact point's tangential velocity after a sticking impact, per engine
  for (double mu : {0.0, 1.0, 1e6})
    for (EngineKind k : kBoth) {
      CAPTURE(mu);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 25.0]\n"
                                       "velocity_m_s = [1, 0, 1]\n[material]\nrestitution = 0.7\nfriction = " + fmt(mu) +
                                       "\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.004\nwarmup_s = 0\n");
      const Ran r = run_plain(k, s);
      REQUIRE(r.impacts.size() == 1);
      CHECK(r.end.mechanical_J() < r.start.mechanical_J());
      CHECK(r.impacts[0].dissipated_J > 0);
      const double rad = s.balls.radius_m;
      // Contact-point tangential velocity after the impact (cap normal -z): v_t - r w x n.
      const double gt_after = r.v[0].x() - rad * r.w[0].cross(Vec3(0, 0, -1)).x();
      if (mu == 0) CHECK(r.w[0].norm() == 0);
      if (mu == 1e6) gt_stuck[k == EngineKind::soft ? 0 : 1] = gt_after;
    }
  // Stuck, the tangential contact velocity reverses (Walton's spring in the soft engine, beta0 in
  // the event engine) and the two agree: beta within 0.07. The soft engine's beta runs from 0.60
  // (fully stuck, as here) down to 0.49 (30 deg at mu = 0.4, test_cross_engine.cpp); the
  // event engine's one beta0 = 0.54 is their middle.
  MESSAGE("45 deg, mu = 1e6: g_t after / before: soft " << gt_stuck[0] << ", event " << gt_stuck[1]);
  CHECK(gt_stuck[0] < 0);
  CHECK(gt_stuck[1] < 0);
  CHECK(std::fabs(gt_stuck[0] - gt_stuck[1]) < 0.07);
}

TEST_CASE("tangential restitution -1 and +1 with e = 1: elastic rough and smooth spheres conserve energy") {
  for (double beta : {-1.0, 1.0}) {
    CAPTURE(beta);
    Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\ncount = 40\n[material]\nfriction = 1e6\nrestitution = 1.0\n"
                               "[gravity]\nvector_m_s2 = [0, 0, 0]\n[motion.precession]\naxis = \"z\"\n"
                               "[event_driven]\ntc_model = false\ntangential_restitution = " + fmt(beta) + "\n");
    auto eng = make_engine(EngineKind::event, s);
    // Give the placed balls random velocities and spins through a fresh scene.
    const BallsView b = eng->balls();
    std::uint64_t state = 7;
    auto uni = [&] { state = state * 6364136223846793005ULL + 1442695040888963407ULL; return (state >> 11) * 0x1p-53 - 0.5; };
    for (std::size_t i = 0; i < b.position.size(); ++i)
      s.balls.explicit_init.push_back({b.position[i] - VialMotion(s).at(0).centre, Vec3(uni(), uni(), uni()) * 4.0,
                                       Vec3(uni(), uni(), uni()) * 2000.0});
    auto gas = make_engine(EngineKind::event, s);
    test::Collect sink;
    const double e0 = gas->ledger().kinetic_J + gas->ledger().rotational_J;
    gas->advance_to(2.0, sink);
    const double e1 = gas->ledger().kinetic_J + gas->ledger().rotational_J;
    MESSAGE("beta0 = " << beta << ": " << sink.impacts.size() << " impacts, relative energy change " << (e1 - e0) / e0);
    CHECK(sink.impacts.size() > 10000);
    CHECK(std::fabs(e1 - e0) / e0 < 1e-10);
  }
}

TEST_CASE("one ball and two balls in the shaking SPEX vial: both engines stay inside, close the ledger, use no cell grid") {
  for (int count : {1, 2})
    for (EngineKind k : kBoth) {
      CAPTURE(count);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const Scene s = test::spex_scene({"balls.total_mass_g=" + mass_of(count, 4.76), "run.duration_s=0.3", "run.warmup_s=0.05"});
      REQUIRE(s.balls.count == count);
      const Driven d = drive(k, s);
      CHECK(d.inside);
      CHECK(d.summary.impacts > 10);
      CHECK(d.summary.ledger_residual_rel < ledger_limit(k));
      CHECK(d.summary.engine_value("cell_grid") == 0);
    }
}

TEST_CASE("a dense load (40 % of the vial by volume), 9.52 mm balls, and 2.36 mm at 50 g: both engines stay stable") {
  struct Load { const char* name; double d_mm, mass_g, duration_s; };
  // 40 % fill: 458 balls of 4.76 mm (0.444 g each) in the 64.6 cm^3 cavity.
  for (const Load& L : {Load{"dense 40 %", 4.76, 458 * 0.443827, 0.01}, Load{"9.52 mm / 50 g", 9.52, 50, 0.2},
                        Load{"2.36 mm / 50 g", 2.36, 50, 0.008}})
    for (EngineKind k : kBoth) {
      const std::string load = L.name;
      CAPTURE(load);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const Scene s = test::spex_scene({"balls.diameter_mm=" + fmt(L.d_mm), "balls.total_mass_g=" + fmt(L.mass_g),
                            "run.duration_s=" + fmt(L.duration_s), "run.warmup_s=0"});
      if (load == "dense 40 %") {
        const double ball_volume = 4.0 / 3 * M_PI * std::pow(s.balls.radius_m, 3);
        CHECK(s.balls.count * ball_volume / (M_PI * s.vial.radius_m * s.vial.radius_m * s.vial.length_m) >= 0.4);
      }
      const Driven d = drive(k, s);
      MESSAGE(load << ", " << std::string(engine_name(k)) << ": " << s.balls.count << " balls, " << d.summary.impacts
                     << " impacts, ledger " << d.summary.ledger_residual_rel);
      CHECK(d.inside);
      CHECK(d.summary.ledger_residual_rel < ledger_limit(k));
      CHECK(d.summary.E_d_W > 0);
    }
}

TEST_CASE("a vial at 100 Hz and 10x the amplitude (1e4 g): both engines stay inside and close the ledger") {
  for (EngineKind k : kBoth) {
    const std::string engine = engine_name(k);
      CAPTURE(engine);
    const Scene s = test::spex_scene({"motion.frequency_hz=100", "motion.translation.0.amplitude_mm=250",
                          "motion.translation.1.amplitude_mm=60", "run.duration_s=0.03", "run.warmup_s=0"});
    const double accel_g = VialMotion(s).max_acceleration() / 9.81;  // the overrides took effect
    CHECK(accel_g > 1e4);
    const Driven d = drive(k, s);
    MESSAGE(std::string(engine_name(k)) << " at " << accel_g << " g: E_d " << d.summary.E_d_W << " W, ledger "
                           << d.summary.ledger_residual_rel);
    CHECK(d.inside);
    CHECK(d.summary.ledger_residual_rel < ledger_limit(k));
    if (k == EngineKind::event) CHECK(d.summary.engine_value("wall_position_corrections") == 0);
  }
}

TEST_CASE("grazing ball-ball impacts (angle -> 90 deg): recorded near 90 deg, never an energy gain") {
  for (double offset : {0.99, 0.9999})
    for (EngineKind k : kBoth) {
      CAPTURE(offset);
      const std::string engine = engine_name(k);
      CAPTURE(engine);
      const double d = 4.76;  // ball 1 passes ball 0 with its centre offset * d to the side
      const Scene s = test::scene_from(
          "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 0]\n[[balls.at]]\nposition_mm = [-8, " +
          fmt(offset * d) + ", 0]\nvelocity_m_s = [1, 0, 0]\n[material]\nfriction = 0.4\nrestitution = 0.7\n"
          "[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.02\nwarmup_s = 0\n");
      const Ran r = run_plain(k, s);
      REQUIRE(r.impacts.size() == 1);
      const double expected = std::asin(offset) * 180 / M_PI;  // angle between the velocity and the normal
      MESSAGE(std::string(engine_name(k)) << " offset " << offset << ": impact angle " << r.impacts[0].impact_angle_deg << " deg (geometry "
                             << expected << ")");
      CHECK(r.impacts[0].impact_angle_deg == doctest::Approx(expected).epsilon(0.01));
      CHECK(r.impacts[0].dissipated_J >= 0);
      CHECK(r.end.mechanical_J() <= r.start.mechanical_J() * (1 + 1e-12));
    }
}

TEST_CASE("exactly simultaneous impacts: Newton's cradle and a symmetric pincer, momentum and energy as theory says") {
  // e = 1, mu = 0, no gravity, still vial. Cradle: ball 0 at 1 m/s hits 1, which touches 2.
  // Pincer: balls 0 and 2 hit ball 1 from both sides at the same instant.
  const double d = 4.76;
  const std::string common = "[material]\nfriction = 0\nrestitution = 1.0\n[gravity]\nvector_m_s2 = [0, 0, 0]\n"
                             "[run]\nduration_s = 0.01\nwarmup_s = 0\n[balls]\ndiameter_mm = 4.76\n";
  auto ball = [](double x, double v) {
    return "[[balls.at]]\nposition_mm = [" + fmt(x) + ", 0, 0]\nvelocity_m_s = [" + fmt(v) + ", 0, 0]\n";
  };
  const Scene cradle = test::scene_from(common + ball(-8, 1) + ball(0, 0) + ball(d, 0));
  const Scene pincer = test::scene_from(common + ball(-8, 1) + ball(0, 0) + ball(8, -1));
  for (EngineKind k : kBoth) {
    const std::string engine = engine_name(k);
      CAPTURE(engine);
    for (const Scene* s : {&cradle, &pincer}) {
      const Ran a = run_plain(k, *s), b = run_plain(k, *s);
      CHECK(test::identical(a.impacts, b.impacts));  // deterministic order
      const double p0 = s == &cradle ? 1.0 : 0.0;
      const double p = a.v[0].x() + a.v[1].x() + a.v[2].x();
      CHECK(p == doctest::Approx(p0).epsilon(1e-12).scale(1));
      CHECK(a.end.kinetic_J == test::rel(a.start.kinetic_J, k == EngineKind::soft ? 2e-3 : 1e-12));
      MESSAGE(std::string(engine_name(k)) << (s == &cradle ? " cradle" : " pincer") << ": v = " << a.v[0].x() << ", " << a.v[1].x()
                             << ", " << a.v[2].x());
      if (k == EngineKind::event) {
        // Hard spheres resolve the impacts one after the other, which for equal elastic balls
        // is the textbook answer: the cradle passes the velocity through, the pincer reflects.
        const Vec3 want = s == &cradle ? Vec3(0, 0, 1) : Vec3(-1, 0, 1);
        CHECK(Vec3(a.v[0].x(), a.v[1].x(), a.v[2].x()).isApprox(want, 1e-12));
      }
    }
  }
}

// Slow (label "slow"): the sanitizer pass leaves it out.
TEST_CASE("1e7 soft steps and 1e7 events keep the ledger, every ball inside, nothing NaN" * doctest::test_suite("slow/cross/extremes")) {
  {
    const Scene s = test::spex_scene({"balls.diameter_mm=9.52", "balls.total_mass_g=" + mass_of(3, 9.52), "run.duration_s=4.3", "run.warmup_s=0.1"});
    auto eng = make_engine(EngineKind::soft, s);
    RunOutcome out = run_engine(*eng, s, RunOptions{}, nullptr);
    MESSAGE("soft: " << out.summary.steps << " steps, ledger " << out.summary.ledger_residual_rel);
    CHECK(out.summary.steps >= 1e7);
    CHECK(out.summary.ledger_residual_rel < 0.01);
    CHECK(all_inside(*eng, s, 0.2 * s.balls.radius_m));
  }
  {
    const Scene s = test::spex_scene({"balls.diameter_mm=4.76", "balls.total_mass_g=25", "run.duration_s=100", "run.warmup_s=0"});
    auto eng = make_engine(EngineKind::event, s);
    test::Collect sink;
    const EnergyLedger a = eng->ledger();
    while (eng->counters().events < 10'000'000) {
      eng->advance_to(eng->time() + 0.05, sink);
      sink.impacts.clear();
    }
    MESSAGE("event: " << eng->counters().events << " events over " << eng->time() << " s, ledger "
                      << ledger_residual_rel(a, eng->ledger()));
    CHECK(ledger_residual_rel(a, eng->ledger()) < 1e-8);
    CHECK(all_inside(*eng, s, 1e-9));
  }
}

namespace {
/// An engine whose energy appears from nowhere: the run driver's ledger guard must stop it.
struct LeakyEngine final : Engine {
  double t = 0;
  std::vector<Vec3> x{Vec3::Zero(), Vec3::Zero()}, v{Vec3::Zero(), Vec3(3, 0, 0)}, w{Vec3::Zero(), Vec3::Zero()};
  std::vector<double> r{0.001, 0.001}, m{0.001, 0.001};
  const char* name() const override { return "soft"; }
  double time() const override { return t; }
  void advance_to(double t_end, ImpactSink&) override { t = t_end; }
  void flush_open_impacts(ImpactSink&) override {}
  BallsView balls() const override { return {x, v, w, r, m}; }
  EnergyLedger ledger() const override {
    EnergyLedger l;
    l.kinetic_J = 1e-3 * t;  // grows with no wall work and no dissipation
    return l;
  }
  EngineCounters counters() const override { return {}; }
  std::vector<std::pair<std::string, double>> numerical_settings() const override { return {}; }
  double short_contact_s() const override { return 1e-5; }
  const char* failure_hint() const override { return "a time step too large for this stiffness (test engine)"; }
  void save_state(StateWriter& out) const override { out.put(t); }
  void load_state(StateReader& in) override { in.get(t); }
};
bool h5_has(const std::string& file, const char* path) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  const bool yes = H5Lexists(f, "failure", H5P_DEFAULT) > 0 && H5Lexists(f, path, H5P_DEFAULT) > 0;
  H5Fclose(f);
  return yes;
}
std::string guard_message(Engine& eng, const Scene& s, const std::string& h5) {
  H5RunWriter writer(h5, RunAttributes{{"test", eng.name(), ""}, "", 1});
  try {
    run_engine(eng, s, RunOptions{}, &writer);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("guards: a ledger blow-up, a ball driven out of the cavity and an inelastic collapse stop with a clear error and the state in the HDF5 file") {
  const std::string dir = (std::filesystem::temp_directory_path() / "millsim_test_guards").string();
  std::filesystem::create_directories(dir);
  {
    LeakyEngine eng;
    const Scene s = test::scene_from("[balls]\ndiameter_mm = 2\ncount = 2\n[run]\nduration_s = 1\nwarmup_s = 0\n");
    const std::string msg = guard_message(eng, s, dir + "/ledger.h5");
    CHECK(msg.find("the energy ledger does not close") != std::string::npos);
    CHECK(msg.find("the fastest ball is 1") != std::string::npos);
    CHECK(msg.find("time step too large for this stiffness") != std::string::npos);
    CHECK(h5_has(dir + "/ledger.h5", "/failure/balls/x_m"));
  }
  {  // soft: 2000 m/s into the cap, far beyond what the contact can stop in one ball radius
    const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 20]\n"
                                     "velocity_m_s = [0, 0, 2000]\n[gravity]\nvector_m_s2 = [0, 0, 0]\n"
                                     "[run]\nduration_s = 0.001\nwarmup_s = 0\n");
    auto eng = make_engine(EngineKind::soft, s);
    const std::string msg = guard_message(*eng, s, dir + "/escape.h5");
    CHECK(msg.find("ball 0 left the cavity") != std::string::npos);
    CHECK(msg.find("time step too large for this stiffness") != std::string::npos);
    CHECK(h5_has(dir + "/escape.h5", "/failure/message"));
  }
  {  // event: TC off, a ball settling on the floor collapses
    const Scene s = load_scene_file(test::source_path("configs/drop_on_floor.toml"), {"event_driven.tc_model=false", "run.duration_s=0.5"}).scene;
    auto eng = make_engine(EngineKind::event, s);
    const std::string msg = guard_message(*eng, s, dir + "/collapse.h5");
    CHECK(msg.find("inelastic collapse") != std::string::npos);
    CHECK(msg.find("ball 0 had 100000 collisions in a row") != std::string::npos);
    CHECK(msg.find("the last with the -a cap") != std::string::npos);
    CHECK(msg.find("event_driven.tc_model = false") != std::string::npos);
    CHECK(h5_has(dir + "/collapse.h5", "/failure/balls/vz_m_s"));
  }
}

TEST_SUITE_END();
