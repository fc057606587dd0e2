// The hard-sphere collision operator (docs/model.md §5.1, §5.2, §8) over many random impacts.
#include "event_driven/collision.hpp"

#include <doctest/doctest.h>

#include <random>

TEST_SUITE_BEGIN("unit/event_driven/collision");

using namespace millsim;
using namespace millsim::event;

namespace {
struct Body {
  Vec3 v, w;
  double m, r, I;
};
double energy(const Body& b) { return 0.5 * b.m * b.v.squaredNorm() + 0.5 * b.I * b.w.squaredNorm(); }
Vec3 contact_velocity(const Body& i, const Body& j, const Vec3& n, bool wall, const Vec3& u) {
  return wall ? Vec3(i.v - i.r * i.w.cross(n) - u) : Vec3(i.v - j.v - (i.r * i.w + j.r * j.w).cross(n));
}
}  // namespace

TEST_CASE("collision operator invariants to round-off over random ball-ball and ball-wall impacts") {
  std::mt19937_64 rng(1234);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 1);
  int sliding = 0, sticking = 0;
  for (int k = 0; k < 20000; ++k) {
    const bool wall = k % 3 == 0;
    const double mi = 1e-4 * (1 + U(rng)), ri = 1e-3 * (1 + U(rng));
    const double mj = 1e-4 * (1 + U(rng)), rj = 1e-3 * (1 + U(rng));
    Body bi{Vec3(N(rng), N(rng), N(rng)), 500 * Vec3(N(rng), N(rng), N(rng)), mi, ri, 0.4 * mi * ri * ri};
    Body bj{Vec3(N(rng), N(rng), N(rng)), 500 * Vec3(N(rng), N(rng), N(rng)), mj, rj, 0.4 * mj * rj * rj};
    const Vec3 u = wall ? Vec3(N(rng), N(rng), N(rng)) : Vec3::Zero();
    const Vec3 n = Vec3(N(rng), N(rng), N(rng)).normalized();
    Vec3 g = contact_velocity(bi, bj, n, wall, u);
    if (g.dot(n) > 0) bi.v -= 2 * g.dot(n) * n;  // make it an approach
    g = contact_velocity(bi, bj, n, wall, u);
    const double e = U(rng), mu = 2 * U(rng), beta0 = 2 * U(rng) - 1;
    const CollisionInput in{n, g, 1 / mi, wall ? 0.0 : 1 / mj, ri, rj, 1 / bi.I, wall ? 0.0 : 1 / bj.I, e, mu, beta0};
    const CollisionResult c = collide(in);
    (c.sliding ? sliding : sticking)++;
    Body ai = bi, aj = bj;
    ai.v += c.dv_i, ai.w += c.dw_i;
    if (!wall) aj.v += c.dv_j, aj.w += c.dw_j;
    const double scale = energy(bi) + (wall ? 0 : energy(bj)) + 0.5 * mi * u.squaredNorm();
    // linear momentum (ball-ball) and each ball's angular momentum about the contact point
    if (!wall) CHECK((mi * c.dv_i + mj * c.dv_j).norm() <= 1e-13 * mi * (bi.v.norm() + bj.v.norm() + 1));
    CHECK((bi.I * c.dw_i + mi * ri * n.cross(c.dv_i)).norm() <= 1e-13 * bi.I * (bi.w.norm() + 1e3));
    if (!wall) CHECK((bj.I * c.dw_j - mj * rj * n.cross(c.dv_j)).norm() <= 1e-13 * bj.I * (bj.w.norm() + 1e3));
    // normal restitution
    const Vec3 ga = contact_velocity(ai, aj, n, wall, u);
    CHECK(ga.dot(n) == doctest::Approx(-e * g.dot(n)).epsilon(1e-9).scale(1e-12));
    // dissipated >= 0 and equal to the energy lost (for a wall: in the wall frame, E - J.u)
    const double work = wall ? c.impulse.dot(u) : 0.0;
    const double lost = energy(bi) + (wall ? 0 : energy(bj)) - energy(ai) - (wall ? 0 : energy(aj)) + work;
    const double diss = c.dissipated_normal_J + c.dissipated_tangential_J;
    CHECK(c.dissipated_normal_J >= 0);
    CHECK(c.dissipated_tangential_J >= -1e-15 * scale);
    CHECK(lost == doctest::Approx(diss).epsilon(1e-9).scale(scale));
    if (!c.sliding) CHECK(((ga - ga.dot(n) * n) + beta0 * (g - g.dot(n) * n)).norm() <= 1e-9 * g.norm());
  }
  CHECK(sliding > 1000);
  CHECK(sticking > 1000);
}

TEST_CASE("e = 1 and beta0 = -1 conserve energy") {
  const Vec3 n(0, 0, 1), g(1.0, -0.5, -2.0);
  const CollisionResult c = collide({n, g, 1e4, 1e4, 1e-3, 1e-3, 1e10, 1e10, 1.0, 0.5, -1.0});
  CHECK(c.dissipated_normal_J == 0.0);
  CHECK(c.dissipated_tangential_J == 0.0);
  CHECK(c.impulse.x() == 0.0);
  CHECK(c.impulse.y() == 0.0);
}

TEST_CASE("oblique impact on a wall: sticking gives v_t' = 3/7 v_t and r w' = 10/7 v_t, sliding dv_t = mu (1+e) v_n") {
  const double m = 1e-3, r = 2e-3, I = 0.4 * m * r * r, vt = 0.7, vn = 2.0, e = 0.6;
  const Vec3 n(0, 0, 1), g(vt, 0, -vn);
  const CollisionResult stick = collide({n, g, 1 / m, 0, r, 0, 1 / I, 0, e, 100.0, 1.0});
  CHECK_FALSE(stick.sliding);
  CHECK(vt + stick.dv_i.x() == doctest::Approx(3.0 / 7.0 * vt));
  CHECK(r * stick.dw_i.norm() == doctest::Approx(10.0 / 7.0 * vt));
  CHECK(stick.dv_i.z() == doctest::Approx((1 + e) * vn));
  const double mu = 0.1;
  const CollisionResult slide = collide({n, g, 1 / m, 0, r, 0, 1 / I, 0, e, mu, 1.0});
  CHECK(slide.sliding);
  CHECK(-slide.dv_i.x() == doctest::Approx(mu * (1 + e) * vn));
}

TEST_SUITE_END();

TEST_CASE("the wall hold's departure leaves at v_min with the speed against the wall kept, and only where it can") {
  const Vec3 n(0, 0, 1);
  // A ball skimming the wall: 2 m/s along it, leaving at 1e-5 m/s; turned to leave at 1 mm/s.
  const Vec3 g(2.0, 0.3, 1e-5);
  const Vec3 h = hold_departure(g, n, 1e-3);
  CHECK(h.dot(n) == doctest::Approx(1e-3).epsilon(1e-12));
  CHECK(h.norm() == doctest::Approx(g.norm()).epsilon(1e-15));                        // the wall frame keeps its energy
  CHECK(((h - h.dot(n) * n).normalized() - Vec3(2.0, 0.3, 0).normalized()).norm() < 1e-15);  // the slide's direction kept
  // Already leaving fast enough: unchanged; approaching (a repeat still closing): turned as well.
  CHECK(hold_departure(Vec3(2.0, 0.0, 2e-3), n, 1e-3) == Vec3(2.0, 0.0, 2e-3));
  CHECK(hold_departure(Vec3(2.0, 0.0, -1e-4), n, 1e-3).dot(n) == doctest::Approx(1e-3).epsilon(1e-12));
  // At rest on the wall there is no tangential motion to pay with: unchanged (no energy made).
  CHECK(hold_departure(Vec3(1e-4, 0.0, 1e-6), n, 1e-3) == Vec3(1e-4, 0.0, 1e-6));
  CHECK(hold_departure(Vec3::Zero(), n, 1e-3) == Vec3::Zero());
}

TEST_CASE("the wall hold's departure speed brings the ball back after the hold under a light load, and never as a real impact") {
  // A flight of tau = 30 us along the wall ends 1e-10 m into it: a_n = 2 d / tau^2 = 0.22 m/s^2;
  // leaving at d / tau = a_n tau / 2 it comes back after tau.
  const double tau = 30e-6, v_real = 0.0184;
  CHECK(hold_departure_speed(1e-10, tau, v_real) == doctest::Approx(1e-10 / tau).epsilon(1e-15));
  // A ball sliding round a capsule's end at 3 m/s, 8 mm from its centre: a_n = 1125 m/s^2; the
  // chord of tau would come back at a_n tau / 2 = 1.7 cm/s, at v_real nearly. Capped at half of
  // it, the ball comes back after 2 v / a_n = v_real / a_n (16 us), at v_real / 2.
  const double a_n = 3.0 * 3.0 / 0.008, d = 0.5 * a_n * tau * tau;
  const double v = hold_departure_speed(d, tau, v_real);
  CHECK(v == 0.5 * v_real);
  CHECK(2 * v / a_n < tau);
  // A scene with no real-impact speed (a still jar without gravity): no cap. The flight ends off
  // the wall (the wall pulls away faster than the ball falls): no push.
  CHECK(hold_departure_speed(d, tau, 0.0) == doctest::Approx(d / tau).epsilon(1e-15));
  CHECK(hold_departure_speed(-1e-9, tau, v_real) == 0.0);
}
