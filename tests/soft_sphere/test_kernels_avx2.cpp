// The AVX2 kernels (soft_sphere/kernels_avx2.hpp) against their scalar twins of contact_law.hpp,
// lane by lane, bit for bit, on special values: zeros, subnormals, infinities, NaN, the extremes.
#include "core/loop_copy.hpp"
#include "soft_sphere/contact_law.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#if MILLSIM_HAS_AVX2_COPY
#include "soft_sphere/kernels_avx2.hpp"
#endif

TEST_SUITE_BEGIN("unit/soft_sphere/kernels_avx2");

using namespace millsim;
using namespace millsim::soft;

#if MILLSIM_HAS_AVX2_COPY
namespace {
[[gnu::target("avx2")]] void cube_root_four(const double* in, double* out) {
  _mm256_storeu_pd(out, v4::cube_root(_mm256_loadu_pd(in)));
}
}  // namespace

TEST_CASE("v4::cube_root gives the scalar cube_root's bits in every lane, special values included") {
  if (!avx2_copy_available()) {
    MESSAGE("this CPU has no AVX2: the vector copy cannot run here");
    return;
  }
  constexpr double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> x = {0.0,     -0.0,      inf,       -inf,     nan,          -nan,        DBL_MIN,    -DBL_MIN,
                           DBL_MAX, -DBL_MAX,  DBL_TRUE_MIN, -DBL_TRUE_MIN, 0x1p-1050, -0x1p-1070, 1e-310, 0x1.fffffffffffffp-1023,
                           1.0,     -1.0,      8.0,       -27.0,    0x1p-1022 * 3, 1e-300,   1e300,      0.5,
                           2.0,     4.0,       1.0 - 0x1p-53, 0x1p-51, 7.0, 1e-20, 0.999999, 3.3e-5};
  std::mt19937_64 rng(5);
  for (int k = 0; k < 4000; ++k) x.push_back(std::bit_cast<double>(rng()));  // every exponent, NaNs and all
  while (x.size() % 4) x.push_back(1.0);
  std::vector<double> y(x.size());
  for (std::size_t k = 0; k < x.size(); k += 4) cube_root_four(&x[k], &y[k]);
  int mismatches = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double s = cube_root(x[k]);
    const bool same = std::isnan(s) ? std::isnan(y[k]) : std::bit_cast<std::uint64_t>(s) == std::bit_cast<std::uint64_t>(y[k]);
    if (!same && ++mismatches <= 5) MESSAGE("lane " << k << ": x = " << x[k] << ", scalar " << s << ", vector " << y[k]);
  }
  CHECK(mismatches == 0);
  // The special values as they are, the sign kept.
  CHECK(std::bit_cast<std::uint64_t>(y[1]) == std::bit_cast<std::uint64_t>(-0.0));
  CHECK(y[2] == inf);
  CHECK(y[3] == -inf);
  CHECK(std::isnan(y[4]));
  CHECK(y[10] > 0);  // the smallest subnormal's root, 2^(-1074/3), is a normal double
  CHECK(y[10] == doctest::Approx(std::cbrt(DBL_TRUE_MIN)).epsilon(1e-15));
  CHECK(y[19] == -3.0);
}
#endif

TEST_SUITE_END();
