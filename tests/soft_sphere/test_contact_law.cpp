// The Walton-Braun contact law as pure functions (docs/model.md §4.1, §4.4).
#include "soft_sphere/contact_law.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>

TEST_SUITE_BEGIN("unit/soft_sphere/contact_law");

using namespace millsim;
using namespace millsim::soft;

TEST_CASE("normal law: loading on K1, unloading on K2 to zero at delta0, loop area = dissipation") {
  const double e = 0.6, k1 = 1e7;
  const NormalLaw law{k1, k1 / (e * e)};
  double dmax = 0;
  // Load to 1e-5 m in small steps, then unload: integrate the work both ways.
  double w_in = 0, w_out = 0, prev_f = 0, prev_d = 0;
  const int n = 20000;
  for (int k = 1; k <= n; ++k) {
    const double d = 1e-5 * k / n, f = normal_force(d, dmax, law);
    w_in += 0.5 * (f + prev_f) * (d - prev_d);
    prev_f = f, prev_d = d;
  }
  CHECK(dmax == 1e-5);
  CHECK(prev_f == doctest::Approx(k1 * 1e-5));
  const double d0 = law.delta0(dmax);
  CHECK(d0 == test::rel(1e-5 * (1 - e * e), 1e-12));
  for (int k = n - 1; k >= 0; --k) {
    const double d = 1e-5 * k / n, f = normal_force(d, dmax, law);
    w_out += 0.5 * (f + prev_f) * (prev_d - d);
    prev_f = f, prev_d = d;
  }
  CHECK(normal_force(0.5 * d0, dmax, law) == 0.0);           // latched: no force below delta0
  CHECK(w_out / w_in == doctest::Approx(e * e).epsilon(1e-6)); // restitution e
  CHECK(normal_dissipated(dmax, law) == test::rel(w_in - w_out, 1e-6));
  CHECK(normal_stored(dmax, dmax, law) == test::rel(w_out, 1e-6));
  // Reloading below delta_max is elastic along K2 (delta0 fixed), beyond it back on K1.
  CHECK(normal_force(0.9e-5, dmax, law) == doctest::Approx(law.k2() * (0.9e-5 - d0)));
  CHECK(normal_force(1.2e-5, dmax, law) == doctest::Approx(k1 * 1.2e-5));
  CHECK(dmax == 1.2e-5);
}

TEST_CASE("cube root: within one ulp of the exact root over the doubles, exact at 0 and at cubes of powers of two") {
  // The reference: long double's cube root (64-bit mantissa), rounded to double only in the ulp.
  auto ulps_off = [](double a) {
    const long double ref = std::cbrt(static_cast<long double>(a));
    const double ref_d = static_cast<double>(ref);
    const double ulp = std::nextafter(std::fabs(ref_d), INFINITY) - std::fabs(ref_d);
    return static_cast<double>(std::fabs(static_cast<long double>(cube_root(a)) - ref) / ulp);
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0), exponent(-1074.0, 1023.0);
  double worst_unit = 0, worst_wide = 0;
  for (int k = 0; k < 200000; ++k) {
    const double a = unit(rng);  // Walton's 1 - x: [0, 1]
    worst_unit = std::fmax(worst_unit, ulps_off(a));
    const double b = std::exp2(exponent(rng)) * (k % 2 ? -1.0 : 1.0);  // the whole range, subnormals, both signs
    if (b != 0 && std::isfinite(b)) worst_wide = std::fmax(worst_wide, ulps_off(b));
  }
  CHECK(worst_unit <= 1.0);
  CHECK(worst_wide <= 1.0);
  MESSAGE("cube_root: worst error " << worst_unit << " ulp on [0, 1], " << worst_wide << " ulp over the doubles");
  for (const double a : {0x1p-53, 0x1p-1074, DBL_MIN, DBL_MAX, 1.0 - 0x1p-53, 0.5, 1e-300}) CHECK(ulps_off(a) <= 1.0);
  for (int q = -300; q <= 300; ++q) CHECK(cube_root(std::ldexp(1.0, 3 * q)) == std::ldexp(1.0, q));
  CHECK(cube_root(-8.0) == -2.0);
  CHECK(cube_root(0.0) == 0.0);
  CHECK(std::signbit(cube_root(-0.0)));
  CHECK(cube_root(INFINITY) == INFINITY);
  CHECK(cube_root(-INFINITY) == -INFINITY);
  CHECK(std::isnan(cube_root(std::numeric_limits<double>::quiet_NaN())));
}

TEST_CASE("tangential spring: |T| <= mu N at every step, for random slips and varying N, both models") {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0, 1);
  for (bool walton : {true, false}) {
    const TangentialLaw law{2e6, 0.4, walton};
    TangentialSpring sp;
    double work = 0;
    Vec3 n(0, 0, 1);
    for (int k = 0; k < 20000; ++k) {
      n = (n + 0.01 * Vec3(g(rng), g(rng), g(rng))).normalized();
      const double N = 5.0 + 4.0 * std::sin(0.01 * k);
      const Vec3 ds = 1e-7 * Vec3(g(rng), g(rng), g(rng));
      work += tangential_update(sp, n, ds, N, law);
      CHECK(sp.force.norm() <= 0.4 * N * (1 + 1e-12));
      CHECK(std::fabs(sp.force.dot(n)) <= 1e-9 * (1 + sp.force.norm()));
    }
    CHECK(work > 0);  // a random walk of slips dissipates
  }
}

TEST_CASE("tangential spring: the work is that of the force the balls felt, so work less what the spring holds never goes below zero") {
  // The kicks apply the spring force of the last step and of this one, so the balls lose
  // 1/2 (S_before + S_after) . ds_t; the force turned into the new plane and scaled down with a
  // falling N is not what they felt. Over a contact loaded, then unloaded as N falls to zero
  // while it keeps slipping, the work booked is the dissipation: it must end at least at
  // zero and match the balls' loss step by step.
  for (bool walton : {true, false}) {
    CAPTURE(walton);
    const TangentialLaw law{2e6, 0.4, walton};
    TangentialSpring sp;
    const Vec3 n(0, 0, 1);
    double booked = 0, felt = 0;
    for (int k = 0; k <= 400; ++k) {
      const double N = k < 200 ? 5.0 : 5.0 * (400 - k) / 200.0;  // held, then falling to 0
      const Vec3 ds(1e-8, 0.3e-8, 1e-9);                       // slipping on, a little normal part
      const Vec3 before = sp.force;
      const double w = tangential_update(sp, n, ds, N, law);
      const Vec3 ds_t(ds.x(), ds.y(), 0);
      CHECK(w == doctest::Approx(0.5 * (before + sp.force).dot(ds_t)).epsilon(1e-12));
      booked += w, felt += 0.5 * (before + sp.force).dot(ds_t);
      CHECK(booked - tangential_stored(sp, law) >= -1e-18);  // never an energy gain
    }
    CHECK(sp.force.norm() == 0.0);  // N = 0 at the end: the spring has let go of all it held
    CHECK(booked == doctest::Approx(felt).epsilon(1e-12));
    CHECK(booked > 0);
  }
}

TEST_CASE("tangential spring: Coulomb spring is linear up to the cap, Walton's softens towards mu N") {
  const Vec3 n(0, 0, 1), ds(1e-8, 0, 0);
  const TangentialLaw lin{1e6, 0.5, false}, wal{1e6, 0.5, true};
  TangentialSpring a, b;
  for (int k = 0; k < 10; ++k) {
    tangential_update(a, n, ds, 1.0, lin);
    tangential_update(b, n, ds, 1.0, wal);
  }
  CHECK(a.force.x() == doctest::Approx(0.1));  // 1e6 * 1e-7
  CHECK(b.force.x() < a.force.x());            // softened
  CHECK(b.force.x() > 0.08);
  for (int k = 0; k < 2000; ++k) {
    tangential_update(a, n, ds, 1.0, lin);
    tangential_update(b, n, ds, 1.0, wal);
  }
  CHECK(a.force.x() == doctest::Approx(0.5));  // sliding at mu N
  CHECK(b.force.x() == doctest::Approx(0.5).epsilon(1e-3));
  // Reversal: the stiffness is back to K_T0 at once.
  const double before = b.force.x();
  tangential_update(b, n, -ds, 1.0, wal);
  CHECK(before - b.force.x() == doctest::Approx(1e6 * 1e-8).epsilon(1e-9));
}

TEST_CASE("tangential spring: a closed slip cycle at constant N dissipates (Walton's hysteresis)") {
  const Vec3 n(0, 0, 1);
  const TangentialLaw wal{1e6, 0.5, true};
  TangentialSpring sp;
  double work = 0;
  for (int cycle = 0; cycle < 3; ++cycle)
    for (int k = 0; k < 400; ++k) work += tangential_update(sp, n, Vec3((k < 200 ? 1 : -1) * 2e-9, 0, 0), 1.0, wal);
  CHECK(work > 0);
}

TEST_CASE("tangential spring: Walton's loading and unloading curves against their closed forms at constant N") {
  // dT/ds = K_T0 (1 - T/(mu N))^(1/3) from T = 0 integrates to
  //   T(s) = mu N [1 - (1 - 2 K_T0 s / (3 mu N))^(3/2)],  full slip at s = 3 mu N / (2 K_T0);
  // after a reversal at T*, dT/ds' = -K_T0 (1 - (T* - T)/(mu N + T*))^(1/3) integrates to
  //   T(s') = T* - (mu N + T*) [1 - (1 - 2 K_T0 s' / (3 (mu N + T*)))^(3/2)]  (docs/model.md §4.4).
  // The update is explicit in the stiffness, so the steps' error is first order: 4000 steps over
  // the loading leave it under 1e-3 mu N.
  const Vec3 n(0, 0, 1);
  const double kt0 = 1e6, mu = 0.4, N = 10, muN = mu * N;
  const TangentialLaw wal{kt0, mu, true};
  const double s_full = 3 * muN / (2 * kt0), h = s_full / 4000;
  TangentialSpring sp;
  double s = 0, worst = 0, work = 0, work_exact = 0;
  auto loading = [&](double x) { return muN * (1 - std::pow(std::max(0.0, 1 - 2 * kt0 * x / (3 * muN)), 1.5)); };
  const double s_rev = 0.6 * s_full;  // reverse at 60 % of the way to full slip
  while (s < s_rev - 0.5 * h) {
    work += tangential_update(sp, n, Vec3(h, 0, 0), N, wal);
    s += h;
    worst = std::max(worst, std::fabs(sp.force.x() - loading(s)));
  }
  CHECK(worst < 1e-3 * muN);
  CHECK(sp.force.x() == doctest::Approx(loading(s_rev)).epsilon(1e-3));
  // The loading curve's work, integral of T ds, by the closed form's antiderivative:
  //   mu N s - mu N (3 mu N / (5 K_T0)) [1 - (1 - 2 K_T0 s / (3 mu N))^(5/2)].
  work_exact = muN * s_rev - muN * (3 * muN / (5 * kt0)) * (1 - std::pow(1 - 2 * kt0 * s_rev / (3 * muN), 2.5));
  CHECK(work == doctest::Approx(work_exact).epsilon(1e-3));
  const double t_star = sp.force.x();
  auto unloading = [&](double x) {
    return t_star - (muN + t_star) * (1 - std::pow(std::max(0.0, 1 - 2 * kt0 * x / (3 * (muN + t_star))), 1.5));
  };
  double back = 0;
  worst = 0;
  const double s_back = 1.5 * s_rev;  // through T = 0 and on towards -mu N
  while (back < s_back - 0.5 * h) {
    tangential_update(sp, n, Vec3(-h, 0, 0), N, wal);
    back += h;
    worst = std::max(worst, std::fabs(sp.force.x() - unloading(back)));
  }
  MESSAGE("Walton unloading: T = " << sp.force.x() << " N after " << back << " m back, closed form " << unloading(back));
  CHECK(sp.force.x() < 0);  // past zero: the spring pulls the other way
  CHECK(worst < 1e-3 * muN);
}

TEST_SUITE_END();
