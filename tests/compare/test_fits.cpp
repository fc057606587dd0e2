// The fit and verdict code against synthetic data with a known slope.
#include "compare/fits.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>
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

TEST_CASE("three-way verdicts: an interval inside the band holds, outside it fails, across its edge cannot tell") {
  const auto y1 = power_law(kMasses, 0.43, 1.0, 0.03, 1);
  const LogLogFit f1 = fit_log_log(kMasses, y1);
  CHECK(f1.p == doctest::Approx(1.0).epsilon(0.05));
  CHECK(f1.p_lo < 1.0);
  CHECK(f1.p_hi > 1.0);
  REQUIRE(f1.p_lo > 0.9);
  REQUIRE(f1.p_hi < 1.1);
  const Verdict v1 = proportionality_verdict(f1, 0.1);
  CHECK(v1.outcome == Outcome::holds);
  CHECK(v1.text.find("E_d ∝ m_b: holds") != std::string::npos);
  CHECK(v1.reason.find("lies inside the band [0.9, 1.1]") != std::string::npos);

  const auto y7 = power_law(kMasses, 0.43, 0.7, 0.03, 2);
  const LogLogFit f7 = fit_log_log(kMasses, y7);
  CHECK(f7.p == doctest::Approx(0.7).epsilon(0.05));
  REQUIRE(f7.p_hi < 0.9);
  const Verdict v7 = proportionality_verdict(f7, 0.1);
  CHECK(v7.outcome == Outcome::fails);
  CHECK(v7.reason.find("lies outside") != std::string::npos);
  // A slope within tolerance whose narrow interval excludes 1 holds: the tolerance is the size
  // of a departure that matters.
  const LogLogFit f93 = fit_log_log(kMasses, power_law(kMasses, 0.43, 0.93, 0.001, 3));
  REQUIRE(f93.p_hi < 1.0);
  CHECK(proportionality_verdict(f93, 0.1).outcome == Outcome::holds);
  // Noisy data at p = 1.1: the interval reaches both sides of the band's edge; the data cannot tell.
  const LogLogFit noisy = fit_log_log(kMasses, power_law(kMasses, 0.43, 1.1, 0.25, 6));
  REQUIRE(noisy.p_lo < 1.1);
  REQUIRE(noisy.p_hi > 1.1);
  CHECK(proportionality_verdict(noisy, 0.1).outcome == Outcome::cannot_tell);
  CHECK(std::string(proportionality_verdict(noisy, 0.1).word()) == "cannot tell");
}

TEST_CASE("an interval against a band, and the parts of a finding combined") {
  CHECK(interval_outcome(0.95, 1.05, 0.9, 1.1) == Outcome::holds);
  CHECK(interval_outcome(1.15, 1.3, 0.9, 1.1) == Outcome::fails);
  CHECK(interval_outcome(0.5, 0.85, 0.9, 1.1) == Outcome::fails);
  CHECK(interval_outcome(1.05, 1.2, 0.9, 1.1) == Outcome::cannot_tell);
  CHECK(interval_outcome(0.2, 0.4, 0.0, INFINITY) == Outcome::holds);   // one-sided: "grows"
  CHECK(interval_outcome(-0.4, -0.2, 0.0, INFINITY) == Outcome::fails);
  CHECK(interval_outcome(NAN, NAN, 0.9, 1.1) == Outcome::not_testable);
  CHECK(combined({Outcome::holds, Outcome::holds}) == Outcome::holds);
  CHECK(combined({Outcome::holds, Outcome::cannot_tell}) == Outcome::cannot_tell);
  CHECK(combined({Outcome::cannot_tell, Outcome::fails, Outcome::holds}) == Outcome::fails);
  CHECK(combined({Outcome::holds, Outcome::not_testable}) == Outcome::not_testable);  // holds only when all was tested
  CHECK(combined({Outcome::fails, Outcome::not_testable}) == Outcome::fails);
  CHECK(combined({Outcome::not_testable}) == Outcome::not_testable);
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
  CHECK_FALSE(two.testable());
  CHECK(std::string(two.word()) == "not testable");
}

TEST_SUITE_END();
