// sin_cos (core/sin_cos.hpp): within one ulp of the exact sine and cosine, against long double.
#include "core/sin_cos.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

TEST_SUITE_BEGIN("unit/core/sin_cos");

using namespace millsim;

namespace {
// |got - exact| in units of the last place of the exact value rounded to double. The reference is
// long double's sinl/cosl (64-bit mantissa, its own argument reduction).
double ulps_off(double got, long double exact) {
  const double e = std::fabs(static_cast<double>(exact));
  const double ulp = e > 0 ? std::nextafter(e, INFINITY) - e : std::numeric_limits<double>::denorm_min();
  return static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / ulp);
}
}  // namespace

TEST_CASE("sin_cos: within 1 ulp of the exact values, on random angles and next to multiples of pi/2") {
  double worst_sin = 0, worst_cos = 0;
  auto check = [&](double x) {
    const SinCos r = sin_cos(x);
    worst_sin = std::fmax(worst_sin, ulps_off(r.sin, std::sin(static_cast<long double>(x))));
    worst_cos = std::fmax(worst_cos, ulps_off(r.cos, std::cos(static_cast<long double>(x))));
  };
  std::mt19937_64 rng(11);
  // One quarter turn (no reduction), the vial's phases over a few seconds, and the fast range.
  std::uniform_real_distribution<double> quarter(-M_PI / 4, M_PI / 4), run(-1000.0, 1000.0), wide(-32768.0, 32768.0);
  for (int k = 0; k < 300000; ++k) check(quarter(rng)), check(run(rng)), check(wide(rng));
  // Next to k pi/2 the reduced angle cancels to a few bits: the second and third parts of pi/2
  // carry it (without them sin(k pi) would be off by thousands of ulps).
  for (int k = -20860; k <= 20860; ++k) {
    const double x = k * (M_PI / 2);
    check(x), check(std::nextafter(x, -INFINITY)), check(std::nextafter(x, INFINITY));
  }
  MESSAGE("sin_cos: worst error sin " << worst_sin << " ulp, cos " << worst_cos << " ulp");
  CHECK(worst_sin <= 1.0);
  CHECK(worst_cos <= 1.0);
}

TEST_CASE("sin_cos: exact where the values are, and the library's beyond the fast range") {
  CHECK(sin_cos(0.0).sin == 0.0);
  CHECK(!std::signbit(sin_cos(0.0).sin));
  CHECK(std::signbit(sin_cos(-0.0).sin));
  CHECK(sin_cos(-0.0).cos == 1.0);
  CHECK(sin_cos(1e-300).sin == 1e-300);  // sin x = x below half an ulp of x^3/6
  CHECK(sin_cos(1e-300).cos == 1.0);
  CHECK(sin_cos(-0x1p-1074).sin == -0x1p-1074);
  // Odd and even: the reduction and the quadrant's signs are symmetric.
  for (const double x : {0.3, 2.0, 4.0, 123.456, 30000.0}) {
    CHECK(sin_cos(-x).sin == -sin_cos(x).sin);
    CHECK(sin_cos(-x).cos == sin_cos(x).cos);
  }
  // From 2^15 rad on, the library's, bit for bit (the fast path would be off by more than an
  // ulp at a few 10^5 rad, and it would differ from the library's in some of these last bits).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> beyond(15.0, 20.0);
  int differ = 0;
  for (int k = 0; k < 2000; ++k) {
    const double x = std::exp2(beyond(rng)) * (k % 2 ? -1.0 : 1.0);
    differ += sin_cos(x).sin != std::sin(x) || sin_cos(x).cos != std::cos(x);
  }
  CHECK(differ == 0);
  for (const double x : {0x1p15, -0x1p15, 1e300}) {
    CHECK(sin_cos(x).sin == std::sin(x));
    CHECK(sin_cos(x).cos == std::cos(x));
  }
  CHECK(std::isnan(sin_cos(INFINITY).sin));
  CHECK(std::isnan(sin_cos(-INFINITY).cos));
  CHECK(std::isnan(sin_cos(std::numeric_limits<double>::quiet_NaN()).sin));
  CHECK(std::isnan(sin_cos(std::numeric_limits<double>::quiet_NaN()).cos));
}

TEST_SUITE_END();
