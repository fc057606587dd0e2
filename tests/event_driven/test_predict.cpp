// Prediction (docs/model.md §5.3): the wall root finder against brute-force fine sampling on random
// ballistic arcs in the moving, tilted vial (grazing and near-tangent included), the closed
// forms for the still vial, ball-ball and cell crossings.
#include "core/scene_loader.hpp"
#include "event_driven/predict.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <random>

TEST_SUITE_BEGIN("unit/event_driven/predict");

using namespace millsim;
using namespace millsim::event;

namespace {

/// Smallest distance-like gap over the three walls (m): side R-r-rho, caps h -+ xi; for a
/// rounded jar, the tube less the centre's distance from the core cylinder (core/cavity.hpp).
double min_gap(const VialMotion& vm, const CavityLimits& lim, const BallArc& arc, const Vec3& g, double t) {
  const auto f = vm.axis_frame(t);
  const Vec3 d = arc.position(t, g) - f.centre;
  const double xi = d.dot(f.axis), rho = std::sqrt(std::max(0.0, d.squaredNorm() - xi * xi));
  if (lim.rounded)
    return lim.rim.tube - std::hypot(std::max(rho - lim.rim.core_radius, 0.0), std::max(std::fabs(xi) - lim.rim.core_half_length, 0.0));
  return std::min({lim.side - rho, lim.cap - xi, lim.cap + xi});
}

/// First time the gap goes negative, by sampling at step h and bisecting the bracket.
double brute_force(const VialMotion& vm, const CavityLimits& lim, const BallArc& arc, const Vec3& g, double t0,
                   double t1, double h) {
  double prev = t0;
  for (double t = t0 + h; t <= t1; t += h) {
    if (min_gap(vm, lim, arc, g, t) < 0) {
      double a = prev, b = t;
      for (int k = 0; k < 80; ++k) {
        const double m = 0.5 * (a + b);
        (min_gap(vm, lim, arc, g, m) < 0 ? b : a) = m;
      }
      return b;
    }
    prev = t;
  }
  return kNever;
}

struct Setup {
  Scene scene;
  VialMotion vm;
  CavityLimits lim;
  double r;
  Setup(const std::string& cfg, const std::vector<std::string>& sets)
      : scene(load_scene_file(test::source_path(cfg), sets).scene),
        vm(scene),
        lim{scene.vial.radius_m - scene.balls.radius_m, 0.5 * scene.vial.length_m - scene.balls.radius_m},
        r(scene.balls.radius_m) {
    if (rounded_for(scene.vial, r)) lim.rounded = true, lim.rim = rounded_limits(scene.vial, r);
  }
};

}  // namespace

TEST_CASE("moving-vial root finder returns the earliest contact (random, grazing and near-tangent arcs)") {
  // Both readings of the paper's kinematics (the axis geometry differs; spin does not change it),
  // and the swinging mixer mill's jar as a capsule and with rounded rims.
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"configs/spex8000.toml", {}},
      {"configs/spex8000_literal.toml", {}},
      {"configs/mixer_mm400.toml", {}},
      {"configs/spex8000.toml", {"vial.shape=\"rounded\"", "vial.fillet_mm=6"}},
      {"configs/mixer_mm400.toml", {"vial.shape=\"capsule\"", "vial.length_mm=55", "vial.diameter_mm=26"}},
      {"configs/mixer_mm400.toml", {"vial.shape=\"rounded\"", "vial.fillet_mm=8"}}};
  for (const auto& [cfg, sets] : cases) {
    CAPTURE(cfg);
    CAPTURE(sets.size() > 0 ? sets[0] : std::string());
    Setup s(cfg, sets);
    const Vec3 g = s.scene.gravity_m_s2;
    const double tol = 1e-9 * s.r;
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> U(0, 1);
    std::normal_distribution<double> N(0, 1);
    int found = 0, grazing = 0;
    for (int k = 0; k < 1500; ++k) {
      const double t0 = 0.1 * U(rng);
      const auto f = s.vm.axis_frame(t0);
      // A point inside the cavity, in the vial's frame; every third arc starts near the side
      // wall moving almost tangentially (grazing).
      const Vec3 e1 = f.axis.unitOrthogonal(), e2 = f.axis.cross(e1);
      const bool graze = k % 3 == 0;
      const double rho = graze ? s.lim.side * (1 - 1e-4 * U(rng)) : s.lim.side * std::sqrt(U(rng));
      const double phi = 2 * M_PI * U(rng), xi = s.lim.cap * (2 * U(rng) - 1);
      const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      const Vec3 x = f.centre + xi * f.axis + rho * radial;
      Vec3 v = f.velocity + 1.5 * Vec3(N(rng), N(rng), N(rng));
      if (graze) v = f.velocity + 2.0 * (f.axis.cross(radial) + 1e-3 * N(rng) * radial);
      const BallArc arc{x, v, t0};
      if (min_gap(s.vm, s.lim, arc, g, t0) < 0) continue;
      const double t1 = t0 + 0.01;
      const WallHit hit = predict_wall_moving(s.vm, s.lim, arc, g, t0, t1, tol);
      const double bf = brute_force(s.vm, s.lim, arc, g, t0, t1, 2e-6);
      // Never later than the true first contact; where both see it, the same time.
      if (bf < kNever) {
        REQUIRE(hit.t < kNever);
        CHECK(hit.t <= bf + 1e-9);
        if (hit.t < bf - 1e-6) {
          ++grazing;  // a dip shallower than the sampling resolves: the finder's must be a real touch
        } else {
          CHECK(std::fabs(hit.t - bf) < 1e-9);
        }
      }
      if (hit.t < kNever && hit.wall >= 0) {
        ++found;
        // a genuine contact: touching within tolerance, never beyond the wall
        const double gap = min_gap(s.vm, s.lim, arc, g, hit.t);
        CHECK(gap <= 10 * tol);
        CHECK(gap >= -10 * tol);
        // and nothing before it dips below the wall
        for (int q = 1; q <= 200; ++q) CHECK(min_gap(s.vm, s.lim, arc, g, t0 + (hit.t - t0) * q / 201.0) >= -tol);
      }
    }
    MESSAGE(cfg << ": " << found << " contacts found, " << grazing << " grazing touches below sampling");
    CHECK(found > 800);
  }
}

TEST_CASE("near the cap-side edge the root finder returns the wall hit first, never one behind another") {
  // Arcs that start at the rim where a cap meets the side, heading out into it. The finder may
  // return the root of a wall within tolerance only if it lies within every other wall's safe
  // step; before that rule it returned a later wall and let the ball through the earlier one.
  for (const std::string cfg : {"configs/spex8000.toml", "configs/spex8000_literal.toml"}) {
    CAPTURE(cfg);
    Setup s(cfg, {});
    const Vec3 g = s.scene.gravity_m_s2;
    const double tol = 1e-9 * s.r;
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> U(0, 1);
    int hits = 0, behind = 0;
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
      const double t0 = 0.1 * U(rng);
      const auto f = s.vm.axis_frame(t0);
      const Vec3 e1 = f.axis.unitOrthogonal(), e2 = f.axis.cross(e1);
      const double phi = 2 * M_PI * U(rng), side = U(rng) < 0.5 ? -1.0 : 1.0;
      const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      // One wall within the tolerance and closing slowly, the other up to 10 nm away and
      // closing fast: the far wall is often hit first.
      const bool cap_touching = k % 2 == 0;
      const double near = tol * U(rng), far = 1e-12 * std::pow(1e4, U(rng));  // [m]
      const double rho = s.lim.side - (cap_touching ? far : near), xi = side * (s.lim.cap - (cap_touching ? near : far));
      const Vec3 x = f.centre + xi * f.axis + rho * radial;
      const double slow = 1e-6 * std::pow(1e3, U(rng)), fast = 0.01 + 0.5 * U(rng);  // [m/s]
      const Vec3 v = f.velocity + (cap_touching ? slow : fast) * side * f.axis + (cap_touching ? fast : slow) * radial;
      const BallArc arc{x, v, t0};
      if (min_gap(s.vm, s.lim, arc, g, t0) < 0) continue;
      const WallHit hit = predict_wall_moving(s.vm, s.lim, arc, g, t0, t0 + 0.01, tol);
      REQUIRE(hit.t < kNever);
      if (hit.wall < 0) continue;
      ++hits;
      // nothing before the returned contact, and no wall beyond tolerance at it
      double deepest = 0;
      for (int q = 1; q <= 400; ++q) deepest = std::min(deepest, min_gap(s.vm, s.lim, arc, g, t0 + (hit.t - t0) * q / 400.0));
      if (deepest < -tol) ++behind, worst = std::min(worst, deepest);
    }
    MESSAGE(cfg << ": " << hits << " edge contacts, " << behind << " behind another wall (deepest " << worst << " m)");
    CHECK(hits > 1500);
    CHECK(behind == 0);
  }
}

TEST_CASE("wall_free_until proves a wall-free time from an earlier frame, never past a contact") {
  // Random arcs (interior, near a wall, grazing), each started at t0 and proved from the vial's
  // frame at an earlier t_k along the arc extended back: no wall may be touched before the
  // returned time (brute force), and the interior balls must get a proof. The paper's two
  // readings, and the swinging capsule.
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"configs/spex8000.toml", {}},
      {"configs/spex8000_literal.toml", {}},
      {"configs/mixer_mm400.toml", {"vial.shape=\"capsule\"", "vial.length_mm=55", "vial.diameter_mm=26"}}};
  for (const auto& [cfg, sets] : cases) {
    CAPTURE(cfg);
    Setup s(cfg, sets);
    const Vec3 g = s.scene.gravity_m_s2;
    const double tol = 1e-9 * s.r;
    const GapCurvature bounds(s.vm, s.lim, g);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(0, 1);
    std::normal_distribution<double> N(0, 1);
    int proved = 0, interior = 0, interior_proved = 0, wrong = 0;
    for (int k = 0; k < 1500; ++k) {
      const double t0 = 0.1 * U(rng), t_k = t0 - 3e-5 * U(rng), t_to = t0 + 0.002 * U(rng);
      const auto f = s.vm.axis_frame(t0);
      const Vec3 e1 = f.axis.unitOrthogonal(), e2 = f.axis.cross(e1);
      const double depth = std::pow(U(rng), 3);  // 0 on the wall, 1 at the axis
      const double rho = s.lim.side * (1 - depth), phi = 2 * M_PI * U(rng), xi = s.lim.cap * (2 * U(rng) - 1);
      const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      const BallArc arc{f.centre + xi * f.axis + rho * radial, f.velocity + 0.8 * Vec3(N(rng), N(rng), N(rng)), t0};
      if (min_gap(s.vm, s.lim, arc, g, t0) < 0) continue;
      const double free_to = wall_free_until(bounds, s.vm.axis_frame(t_k), t_k, s.lim, arc, g, t_to, tol);
      REQUIRE(free_to <= t_to);
      const bool inside = depth > 0.2 && std::fabs(xi) < 0.5 * s.lim.cap;
      interior += inside;
      if (free_to <= t0) continue;
      ++proved;
      interior_proved += inside;
      // nothing touched on [t0, free_to]: brute force at 1 us and the root finder agree
      if (brute_force(s.vm, s.lim, arc, g, t0, free_to, 1e-6) < kNever) ++wrong;
      const WallHit hit = predict_wall_moving(s.vm, s.lim, arc, g, t0, t_to, tol);
      if (hit.t < free_to) ++wrong;
    }
    MESSAGE(cfg << ": " << proved << " proofs, " << interior_proved << " of " << interior << " interior arcs proved");
    CHECK(wrong == 0);
    CHECK(interior_proved > 0.9 * interior);
  }
}

TEST_CASE("the root finder does not re-find the contact just processed") {
  Setup s("configs/spex8000.toml", {});
  const Vec3 g = s.scene.gravity_m_s2;
  const double t0 = 0.0123;
  const auto f = s.vm.axis_frame(t0);
  // On the +a cap, moving away from it (relative to the moving wall).
  const Vec3 x = f.centre + s.lim.cap * f.axis + 0.002 * f.axis.unitOrthogonal();
  const Vec3 v = f.velocity - 0.3 * f.axis;
  const WallHit hit = predict_wall_moving(s.vm, s.lim, BallArc{x, v, t0}, g, t0, t0 + 0.01, 1e-9 * s.r);
  CHECK((hit.t == kNever || hit.t > t0 + 1e-4));
}

TEST_CASE("still vial: closed-form wall prediction against brute force, and no re-find") {
  Scene sc = load_scene_file(test::source_path("configs/spex8000.toml"),
                             {"motion.frequency_hz=0", "motion.precession.rate_rpm=0", "motion.translation.0.amplitude_mm=0",
                              "motion.translation.1.amplitude_mm=0"})
                 .scene;
  const VialMotion vm(sc);
  REQUIRE(vm.is_still());
  const VialState v0 = vm.at(0);
  const CavityLimits lim{sc.vial.radius_m - sc.balls.radius_m, 0.5 * sc.vial.length_m - sc.balls.radius_m};
  const Vec3 g = sc.gravity_m_s2;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 x = v0.centre + Vec3(lim.cap * U(rng), 0.7 * lim.side * U(rng), 0.7 * lim.side * U(rng));
    const Vec3 v(2 * U(rng), 2 * U(rng), 2 * U(rng));
    const BallArc arc{x, v, 0.0};
    if (min_gap(vm, lim, arc, g, 0) < 0) continue;
    const WallHit hit = predict_wall_still(v0.centre, v0.axis, lim, arc, g, 0.0);
    const double bf = brute_force(vm, lim, arc, g, 0.0, 0.5, 1e-5);
    REQUIRE(bf < kNever);
    CHECK(std::fabs(hit.t - bf) < 1e-9);
    CHECK(std::fabs(min_gap(vm, lim, arc, g, hit.t)) < 1e-12);
    // bounce it inwards off that wall and predict again: the next contact is a different time
    const Vec3 xh = arc.position(hit.t, g), vh = arc.velocity(hit.t, g);
    Vec3 n = hit.wall == 0 ? Vec3(-(xh - v0.centre - (xh - v0.centre).dot(v0.axis) * v0.axis).normalized())
                           : (hit.wall == 1 ? v0.axis : Vec3(-v0.axis));
    const Vec3 vb = vh - 2 * vh.dot(n) * n;
    const WallHit next = predict_wall_still(v0.centre, v0.axis, lim, BallArc{xh, vb, hit.t}, g, hit.t);
    CHECK(next.t > hit.t + 1e-6);
  }
}

TEST_CASE("ball-ball contact time solves |dx + dv s| = sigma, receding pairs never meet") {
  const double s = ball_ball_time(Vec3(-0.01, 0.001, 0), Vec3(2.0, 0, 0), 0.004);
  CHECK((Vec3(-0.01, 0.001, 0) + s * Vec3(2.0, 0, 0)).norm() == doctest::Approx(0.004).epsilon(1e-14));
  CHECK(ball_ball_time(Vec3(0.01, 0, 0), Vec3(1.0, 0, 0), 0.004) == kNever);
  CHECK(ball_ball_time(Vec3(-0.01, 0.005, 0), Vec3(1.0, 0, 0), 0.004) == kNever);  // passes by
  CHECK(ball_ball_time(Vec3(-0.0039, 0, 0), Vec3(1.0, 0, 0), 0.004) == 0.0);     // overlapping, approaching
}

TEST_CASE("cell exit time under gravity: through the ceiling, or back down through the floor") {
  int axis = -1, dir = 0;
  const double s = cell_exit_time(Vec3(0.5, 0.5, 0.5), Vec3(0, 0, 1), Vec3(0, 0, -9.81), Vec3::Zero(), Vec3::Ones(), axis, dir);
  // 1 m/s up does not reach 0.5 m higher (needs 3.13 m/s): it falls back through the floor
  CHECK(axis == 2);
  CHECK(dir == -1);
  CHECK(std::fabs(0.5 + s - 0.5 * 9.81 * s * s) < 1e-12);
  const double s2 = cell_exit_time(Vec3(0.5, 0.5, 0.0), Vec3(0, 0, 1), Vec3(0, 0, -9.81), Vec3::Zero(), Vec3::Ones(), axis, dir);
  CHECK(s2 == doctest::Approx(2 / 9.81));  // just entered through the floor: leaves through it again
}

TEST_CASE("regression: a ball leaving the side wall almost tangentially still finds the cap it is heading for") {
  // Found in the paper study (literal reading, 2.36 mm, 10 g): the side gap was 0 and opening
  // at 1.5e-8 m^2/s when a cap was 0.5 mm away and closing at 0.14 m/s. The polish bracket of
  // the grazing side gap once reached far into the future and returned a later side contact.
  Setup s("configs/spex8000_literal.toml", {"balls.diameter_mm=2.36", "balls.total_mass_g=10"});
  const Vec3 g = s.scene.gravity_m_s2;
  const BallArc arc{Vec3(0.0068972234158938741, -0.014375890489947868, 0.030151891998625585),
                    Vec3(-3.3686627912270253, -1.4948511558273281, -0.14363197284290125), 0.99455423304584145};
  const WallHit hit = predict_wall_moving(s.vm, s.lim, arc, g, arc.t0, arc.t0 + 0.0071, 1e-9 * s.r);
  const double bf = brute_force(s.vm, s.lim, arc, g, arc.t0 + 1e-6, arc.t0 + 0.0071, 2e-6);
  CHECK(hit.wall == 2);
  CHECK(std::fabs(hit.t - bf) < 1e-9);
}

TEST_SUITE_END();
