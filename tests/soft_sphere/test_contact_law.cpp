// The Walton-Braun contact law as pure functions (docs/model.md §4.1, §4.4).
#include "soft_sphere/contact_law.hpp"

#include <doctest/doctest.h>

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
  CHECK(d0 == doctest::Approx(1e-5 * (1 - e * e)));
  for (int k = n - 1; k >= 0; --k) {
    const double d = 1e-5 * k / n, f = normal_force(d, dmax, law);
    w_out += 0.5 * (f + prev_f) * (prev_d - d);
    prev_f = f, prev_d = d;
  }
  CHECK(normal_force(0.5 * d0, dmax, law) == 0.0);           // latched: no force below delta0
  CHECK(w_out / w_in == doctest::Approx(e * e).epsilon(1e-6)); // restitution e
  CHECK(normal_dissipated(dmax, law) == doctest::Approx(w_in - w_out).epsilon(1e-6));
  CHECK(normal_stored(dmax, dmax, law) == doctest::Approx(w_out).epsilon(1e-6));
  // Reloading below delta_max is elastic along K2 (delta0 fixed), beyond it back on K1.
  CHECK(normal_force(0.9e-5, dmax, law) == doctest::Approx(law.k2() * (0.9e-5 - d0)));
  CHECK(normal_force(1.2e-5, dmax, law) == doctest::Approx(k1 * 1.2e-5));
  CHECK(dmax == 1.2e-5);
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

TEST_SUITE_END();
