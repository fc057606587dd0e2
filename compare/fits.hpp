#pragma once
// Proportionality fits for a study (millsim compare): E_d = k m_b through the origin
// (GSL gsl_fit_mul) with R^2, and the log-log slope p of E_d against m_b with its 95 %
// interval (gsl_fit_linear on logs, Student t quantile). Pure functions on numbers.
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
  double p = 0;          ///< slope of log y against log x
  double p_lo = 0, p_hi = 0;  ///< 95 % confidence interval of p (NaN with fewer than 3 points)
  double intercept = 0;  ///< log y at log x = 0
  int n = 0;
};

struct Verdict {
  bool proportional = false;  ///< the interval contains 1 and |p - 1| <= tolerance
  std::string text;           ///< plain sentence: "E_d ∝ m_b: PASS (p = ...)"
};

OriginFit fit_through_origin(std::span<const double> x, std::span<const double> y);
/// Points with x <= 0 or y <= 0 are refused (std::invalid_argument): logs need positive data.
LogLogFit fit_log_log(std::span<const double> x, std::span<const double> y);
Verdict proportionality_verdict(const LogLogFit& fit, double tolerance);

}  // namespace millsim::compare
