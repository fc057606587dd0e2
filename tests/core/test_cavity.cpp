// The jar's shapes (core/cavity.hpp, docs/model.md §1): the rounded wall's overlap and normal
// against the distance to its boundary found by brute force, the flat cylinder as its f = 0
// case, the cavity volume against a numerical integral, and the part an impact is booked to.
#include "core/cavity.hpp"

#include <doctest/doctest.h>

#include <cmath>

TEST_SUITE_BEGIN("unit/core/cavity");

using namespace millsim;

namespace {

/// The boundary of the centre's free region in the (rho, xi >= 0) half-plane, densely sampled:
/// the straight side rho = a + tube, the quarter circle about (a, b), the cap xi = b + tube.
/// Returns the distance from (rho, xi) to it and the nearest boundary point.
double boundary_distance(double rho, double xi, const RoundedLimits& k, double& near_rho, double& near_xi) {
  double best = INFINITY;
  auto consider = [&](double pr, double px) {
    const double d = std::hypot(rho - pr, xi - px);
    if (d < best) best = d, near_rho = pr, near_xi = px;
  };
  const int n = 20000;
  for (int q = 0; q <= n; ++q) {
    const double s = static_cast<double>(q) / n;
    consider(k.core_radius + k.tube, s * k.core_half_length);                                     // side
    consider(k.core_radius + k.tube * std::cos(0.5 * M_PI * s), k.core_half_length + k.tube * std::sin(0.5 * M_PI * s));  // fillet
    consider(s * k.core_radius, k.core_half_length + k.tube);                                     // cap
  }
  return best;
}

}  // namespace

TEST_CASE("rounded wall: overlap and normal from the core cylinder equal the distance to the free region's boundary") {
  for (const VialGeometry v : {VialGeometry{0.019, 0.057, 0.008}, VialGeometry{0.013, 0.055, 0.013}}) {
    const double r = 0.003;
    CAPTURE(v.fillet_m);
    REQUIRE(rounded_for(v, r));
    const RoundedLimits k = rounded_limits(v, r);
    for (int q = 0; q < 400; ++q) {
      // points near the wall all round the half-plane, inside and a little outside
      const double s = (q + 0.5) / 400.0;
      const double angle = 0.5 * M_PI * s, reach = 1.0 + 0.02 * std::sin(37.0 * q);  // within 2 % of the wall
      const double rho = reach * (k.core_radius + k.tube) * std::cos(angle), xi = reach * (k.core_half_length + k.tube) * std::sin(angle);
      for (double sign : {1.0, -1.0}) {
        const Vec3 axis = Vec3::UnitZ(), x(rho * std::cos(1.0), rho * std::sin(1.0), sign * xi);
        const CavityCoords cc = cavity_coords(Vec3::Zero(), axis, x);
        Vec3 n;
        const double overlap = rounded_overlap(cc, axis, k, n);
        double nr = 0, nx = 0;
        const double d = boundary_distance(rho, xi, k, nr, nx);
        const bool outside = overlap > 0;
        // within the sampling's resolution h: the distance to h^2 / d, the direction to 2 h / d
        const double h = std::max({k.core_half_length, k.core_radius, 0.5 * M_PI * k.tube}) / 20000;
        // (Deep inside, beside the core's corner as well as its side and cap, the overlap is
        // -tube, a gap, not the distance: only its sign and its zero matter there.)
        REQUIRE(overlap >= -k.tube);
        if (overlap == -k.tube) continue;
        CHECK(std::fabs(std::fabs(overlap) - d) <= 1e-12 + h * h / d);
        // the normal points from the boundary's nearest point into the region
        const Vec3 from_wall = (outside ? -1.0 : 1.0) * (x - Vec3(nr * std::cos(1.0), nr * std::sin(1.0), sign * nx));
        CHECK((n - from_wall.normalized()).norm() <= 2 * h / d);
        // the part: the straight side up to b, else the cap on xi's side
        CHECK(rounded_wall_part(cc.xi, k) == (xi <= k.core_half_length ? kWallSide : sign > 0 ? kWallCapPlus : kWallCapMinus));
        CHECK(max_wall_overlap(cc, axis, r, v) == overlap);
      }
    }
  }
}

TEST_CASE("a ball larger than the fillet meets the flat walls; the flat cylinder is the fillet-0 case") {
  const VialGeometry flat{0.019, 0.057, 0.0}, small_fillet{0.019, 0.057, 0.002};
  const double r = 0.003;
  CHECK_FALSE(rounded_for(flat, r));
  CHECK_FALSE(rounded_for(small_fillet, r));
  // At the rim the ball's point nearest the corner lies outside the 2 mm fillet's solid: the
  // corner square's distance to the fillet's centre (R - f, L/2 - f) is within f.
  const double corner = r * (1 - M_SQRT1_2);  // that point's distance in from each wall
  CHECK(std::hypot(small_fillet.fillet_m - corner, small_fillet.fillet_m - corner) <= small_fillet.fillet_m);
  const Vec3 axis = Vec3::UnitZ(), x(0.019 - r, 0.0, 0.0285 - r);
  const CavityCoords cc = cavity_coords(Vec3::Zero(), axis, x);
  CHECK(max_wall_overlap(cc, axis, r, small_fillet) == doctest::Approx(0.0).scale(1e-12));
}

TEST_CASE("cavity volume by shape: pi R^2 L flat, the capsule's cylinder and sphere, a rounded rim against a numerical integral") {
  CHECK(cavity_volume(VialGeometry{0.019, 0.057, 0.0}) == M_PI * 0.019 * 0.019 * 0.057);
  const double R = 0.013, L = 0.055;
  CHECK(cavity_volume(VialGeometry{R, L, R}) == doctest::Approx(M_PI * R * R * (L - 2 * R) + 4.0 / 3.0 * M_PI * R * R * R).epsilon(1e-14));
  // Rounded: the solid of revolution, 2 pi rho over the (rho, xi) region, by the midpoint rule.
  const VialGeometry v{0.019, 0.057, 0.008};
  const double a = v.radius_m - v.fillet_m, b = 0.5 * v.length_m - v.fillet_m, f = v.fillet_m;
  const int n = 2000;
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double rho = (i + 0.5) / n * v.radius_m, xi = (j + 0.5) / n * 0.5 * v.length_m;
      if (std::hypot(std::max(rho - a, 0.0), std::max(xi - b, 0.0)) <= f) sum += 2 * M_PI * rho;
    }
  const double integral = 2 * sum * (v.radius_m / n) * (0.5 * v.length_m / n);  // both halves
  CHECK(cavity_volume(v) == doctest::Approx(integral).epsilon(2e-4));
  CHECK(cavity_volume(v) < M_PI * v.radius_m * v.radius_m * v.length_m);
}
