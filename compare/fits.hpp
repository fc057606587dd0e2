#pragma once
// Proportionality fits for a study (millsim compare): E_d = k m_b through the origin
// (GSL gsl_fit_mul) with R^2, and the log-log slope p of E_d against m_b with its 95 %
// interval: weighted by the points' errors (gsl_fit_wlinear on logs) with the unweighted slope
// (gsl_fit_linear) beside it. Pure functions on numbers.
#include <span>
#include <string>

namespace millsim::compare {

struct OriginFit {
  double k = 0;        ///< slope of y = k x [units of y / x]
  double k_stderr = 0;
  double r2 = 0;       ///< 1 - SS_res / SS_tot (about the mean)
  int n = 0;
};

struct LogLogFit {
  double p = 0;          ///< slope of log y against log x (weighted when errors are given)
  double p_lo = 0, p_hi = 0;  ///< 95 % confidence interval of p (NaN with fewer than 3 points)
  double intercept = 0;  ///< log y at log x = 0
  int n = 0;
  double p_unweighted = 0;  ///< the unweighted slope, for comparison (= p without errors)
  bool weighted = false;
};

struct Verdict {
  bool testable = false;      ///< enough points for an interval (3 or more)
  bool proportional = false;  ///< testable, the interval contains 1 and |p - 1| <= tolerance
  std::string text;           ///< plain sentence: "E_d ∝ m_b: PASS (p = ...)" or "... not testable (...)"
  /// "PASS", "FAIL" or "not testable".
  const char* word() const { return !testable ? "not testable" : proportional ? "PASS" : "FAIL"; }
};

OriginFit fit_through_origin(std::span<const double> x, std::span<const double> y);
/// Points with x <= 0 or y <= 0 are refused (std::invalid_argument): logs need positive data.
/// With y_err (one per point, > 0 and finite for all) the fit weights each point by
/// (y / y_err)^2, the inverse variance of log y; the interval's scale is then the weighted
/// scatter about the line (chi^2 / (n - 2)), as for the unweighted fit.
LogLogFit fit_log_log(std::span<const double> x, std::span<const double> y, std::span<const double> y_err = {});
Verdict proportionality_verdict(const LogLogFit& fit, double tolerance);

}  // namespace millsim::compare
