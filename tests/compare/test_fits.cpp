// The fit and verdict code against synthetic data with a known slope.
#include "compare/fits.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

TEST_SUITE_BEGIN("unit/compare/fits");

using namespace millsim::compare;

namespace {
std::vector<double> power_law(const std::vector<double>& x, double k, double p, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0, noise);
  std::vector<double> y;
  for (double v : x) y.push_back(k * std::pow(v, p) * std::exp(N(rng)));
  return y;
}
const std::vector<double> kMasses{5, 10, 12.5, 20, 25, 50, 5, 10, 12.5, 20, 25, 50};
}  // namespace

TEST_CASE("through-origin fit recovers k and R^2 = 1 on exact data") {
  const std::vector<double> x{1, 2, 3, 4}, y{0.5, 1.0, 1.5, 2.0};
  const OriginFit f = fit_through_origin(x, y);
  CHECK(f.k == doctest::Approx(0.5));
  CHECK(f.r2 == doctest::Approx(1.0));
}

TEST_CASE("log-log slope and verdict: p = 1 passes, p = 0.7 fails") {
  const auto y1 = power_law(kMasses, 0.43, 1.0, 0.03, 1);
  const LogLogFit f1 = fit_log_log(kMasses, y1);
  CHECK(f1.p == doctest::Approx(1.0).epsilon(0.05));
  CHECK(f1.p_lo < 1.0);
  CHECK(f1.p_hi > 1.0);
  CHECK(proportionality_verdict(f1, 0.1).proportional);
  CHECK(proportionality_verdict(f1, 0.1).text.find("PASS") != std::string::npos);

  const auto y7 = power_law(kMasses, 0.43, 0.7, 0.03, 2);
  const LogLogFit f7 = fit_log_log(kMasses, y7);
  CHECK(f7.p == doctest::Approx(0.7).epsilon(0.05));
  CHECK(f7.p_hi < 1.0);
  const Verdict v7 = proportionality_verdict(f7, 0.1);
  CHECK_FALSE(v7.proportional);
  CHECK(v7.text.find("FAIL") != std::string::npos);
  // a slope within tolerance whose interval excludes 1 still fails
  const auto y9 = power_law(kMasses, 0.43, 0.93, 0.001, 3);
  CHECK_FALSE(proportionality_verdict(fit_log_log(kMasses, y9), 0.1).proportional);
}

TEST_CASE("exact power law: interval collapses onto p, noisy data widen it") {
  const auto exact = power_law(kMasses, 2.0, 1.0, 0.0, 4);
  const LogLogFit f = fit_log_log(kMasses, exact);
  CHECK(f.p == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(f.p_hi - f.p_lo < 1e-9);
  const LogLogFit noisy = fit_log_log(kMasses, power_law(kMasses, 2.0, 1.0, 0.2, 5));
  CHECK(noisy.p_hi - noisy.p_lo > 0.05);
  CHECK_THROWS_AS(fit_log_log(std::vector<double>{1, 2}, std::vector<double>{1, -1}), std::invalid_argument);
}

TEST_CASE("the weighted slope follows the precise points: an outlier with a large error barely moves it") {
  const std::vector<double> x{5, 10, 20, 40}, y{2.0, 4.0, 8.0, 24.0};  // the last point 1.5x off p = 1
  const std::vector<double> err{0.02, 0.04, 0.08, 12.0};             // ... with a 50 % error
  const LogLogFit w = fit_log_log(x, y, err), u = fit_log_log(x, y);
  CHECK(w.weighted);
  CHECK_FALSE(u.weighted);
  CHECK(w.p == doctest::Approx(1.0).epsilon(0.02));  // the three precise points lie on p = 1
  CHECK(u.p > 1.15);                                 // unweighted, the outlier pulls
  CHECK(w.p_unweighted == doctest::Approx(u.p).epsilon(1e-12));
  // Two points give a slope but no interval: not testable, never a FAIL.
  const Verdict two = proportionality_verdict(fit_log_log(std::vector<double>{5, 10}, std::vector<double>{2, 4}), 0.1);
  CHECK_FALSE(two.testable);
  CHECK(std::string(two.word()) == "not testable");
}

TEST_SUITE_END();
