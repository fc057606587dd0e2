#pragma once
// Proportionality fits for a study (millsim compare): E_d = k m_b through the origin
// (GSL gsl_fit_mul) with R^2, and the log-log slope p of E_d against m_b with its 95 %
// interval: weighted by the points' errors (gsl_fit_wlinear on logs) with the unweighted slope
// (gsl_fit_linear) beside it. Pure functions on numbers.
#include <initializer_list>
#include <span>
#include <vector>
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

/// A finding's verdict against the data (docs/model.md §9): it **holds** when the 95 % interval
/// of the quantity lies inside the band the finding allows, **fails** when the interval lies
/// wholly outside the band (it excludes what the finding says), and **cannot tell** otherwise
/// (the interval reaches both in and out: more data would decide); **not testable** when the
/// study has no interval to give (fewer than 3 points, one ball size).
enum class Outcome { holds, fails, cannot_tell, not_testable };
const char* outcome_word(Outcome o);  ///< "holds", "fails", "cannot tell", "not testable"

/// The interval [lo, hi] against the band [band_lo, band_hi] (either end may be infinite).
Outcome interval_outcome(double lo, double hi, double band_lo, double band_hi);
/// Several parts of one finding: fails if any part fails; else not testable if a part is (a
/// finding holds only when every part of it was tested); holds if every part holds; else
/// cannot tell.
Outcome combined(std::initializer_list<Outcome> parts);
Outcome combined(const std::vector<Outcome>& parts);

struct Verdict {
  Outcome outcome = Outcome::not_testable;
  std::string reason;  ///< why, in words: "the 95 % interval [0.93, 1.05] lies inside the band [0.9, 1.1]"
  std::string text;    ///< plain sentence: "E_d ∝ m_b: holds (p = ..., ...)"
  const char* word() const { return outcome_word(outcome); }
  bool testable() const { return outcome != Outcome::not_testable; }
};

/// The reason an interval gives its outcome, e.g. "the 95 % interval [0.93, 1.05] lies inside
/// the band [0.90, 1.10]".
std::string interval_reason(Outcome o, double lo, double hi, double band_lo, double band_hi, const char* what = "95 % interval");

OriginFit fit_through_origin(std::span<const double> x, std::span<const double> y);
/// Points with x <= 0 or y <= 0 are refused (std::invalid_argument): logs need positive data.
/// With y_err (one per point, > 0 and finite for all) the fit weights each point by
/// (y / y_err)^2, the inverse variance of log y; the interval's scale is then the weighted
/// scatter about the line (chi^2 / (n - 2)), as for the unweighted fit.
LogLogFit fit_log_log(std::span<const double> x, std::span<const double> y, std::span<const double> y_err = {});
/// "E_d ∝ m_b": the slope's interval against 1 ± tolerance (the size of a departure that
/// matters: an interval inside it holds even where it excludes 1 itself).
Verdict proportionality_verdict(const LogLogFit& fit, double tolerance, const char* what = "E_d ∝ m_b");

}  // namespace millsim::compare
