#include "compare/fits.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace millsim::compare {

OriginFit fit_through_origin(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size() || x.empty()) throw std::invalid_argument("fit_through_origin: need equal, non-empty x and y");
  OriginFit f;
  f.n = static_cast<int>(x.size());
  double cov = 0, sumsq = 0;
  gsl_fit_mul(x.data(), 1, y.data(), 1, x.size(), &f.k, &cov, &sumsq);
  f.k_stderr = std::sqrt(cov);
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double ss_tot = 0;
  for (double v : y) ss_tot += (v - mean) * (v - mean);
  f.r2 = ss_tot > 0 ? 1.0 - sumsq / ss_tot : (sumsq == 0 ? 1.0 : 0.0);
  return f;
}

LogLogFit fit_log_log(std::span<const double> x, std::span<const double> y, std::span<const double> y_err) {
  if (x.size() != y.size() || x.size() < 2) throw std::invalid_argument("fit_log_log: need at least 2 points");
  std::vector<double> lx, ly, w;
  bool weighted = y_err.size() == y.size();
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!(x[k] > 0) || !(y[k] > 0)) throw std::invalid_argument("fit_log_log: x and y must be positive");
    lx.push_back(std::log(x[k]));
    ly.push_back(std::log(y[k]));
    if (weighted) {
      const double rel = y_err[k] / y[k];  // the error of log y
      weighted = rel > 0 && std::isfinite(rel);
      w.push_back(weighted ? 1.0 / (rel * rel) : 0.0);
    }
  }
  LogLogFit f;
  f.n = static_cast<int>(lx.size());
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(lx.data(), 1, ly.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  f.p_unweighted = c1;
  if (weighted) {
    double chisq;
    gsl_fit_wlinear(lx.data(), 1, w.data(), 1, ly.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &chisq);
    // The errors set the points' relative weights, the scatter about the line the scale: block
    // errors over windows shorter than two motion periods overstate the noise many times
    // (tallies.hpp), and a power law need not hold exactly.
    if (f.n >= 3) cov11 *= chisq / (f.n - 2);
    f.weighted = true;
  }
  f.p = c1;
  f.intercept = c0;
  if (f.n >= 3) {
    // gsl_fit_linear's covariance is from the residual variance (n - 2 dof): t interval.
    const double t = gsl_cdf_tdist_Pinv(0.975, f.n - 2);
    f.p_lo = c1 - t * std::sqrt(cov11);
    f.p_hi = c1 + t * std::sqrt(cov11);
  } else {
    f.p_lo = f.p_hi = NAN;
  }
  return f;
}

const char* outcome_word(Outcome o) {
  switch (o) {
    case Outcome::holds: return "holds";
    case Outcome::fails: return "fails";
    case Outcome::cannot_tell: return "cannot tell";
    case Outcome::not_testable: break;
  }
  return "not testable";
}

Outcome interval_outcome(double lo, double hi, double band_lo, double band_hi) {
  if (!(lo <= hi)) return Outcome::not_testable;  // NaN: no interval
  if (band_lo <= lo && hi <= band_hi) return Outcome::holds;
  if (hi < band_lo || lo > band_hi) return Outcome::fails;
  return Outcome::cannot_tell;
}

Outcome combined(const std::vector<Outcome>& parts) {
  bool untested = parts.empty(), all_hold = true;
  for (Outcome o : parts) {
    if (o == Outcome::fails) return Outcome::fails;
    untested |= o == Outcome::not_testable;
    all_hold &= o == Outcome::holds;
  }
  return untested ? Outcome::not_testable : all_hold ? Outcome::holds : Outcome::cannot_tell;
}
Outcome combined(std::initializer_list<Outcome> parts) { return combined(std::vector<Outcome>(parts)); }

std::string interval_reason(Outcome o, double lo, double hi, double band_lo, double band_hi, const char* what) {
  char band[96], b[256];
  if (std::isinf(band_lo)) std::snprintf(band, sizeof band, "the band below %.3g", band_hi);
  else if (std::isinf(band_hi)) std::snprintf(band, sizeof band, "the band above %.3g", band_lo);
  else std::snprintf(band, sizeof band, "the band [%.3g, %.3g]", band_lo, band_hi);
  const char* rel = o == Outcome::holds ? "lies inside" : o == Outcome::fails ? "lies outside" : "reaches both inside and outside";
  if (o == Outcome::not_testable) return "no interval";
  std::snprintf(b, sizeof b, "the %s [%.3g, %.3g] %s %s", what, lo, hi, rel, band);
  return b;
}

Verdict proportionality_verdict(const LogLogFit& fit, double tolerance, const char* what) {
  Verdict v;
  char buf[400];
  if (fit.n < 3 || !std::isfinite(fit.p_lo)) {
    v.reason = std::to_string(fit.n) + " load(s) with a positive E_d; a slope's interval needs 3";
    std::snprintf(buf, sizeof buf, "%s: not testable (%s)", what, v.reason.c_str());
    v.text = buf;
    return v;
  }
  v.outcome = interval_outcome(fit.p_lo, fit.p_hi, 1.0 - tolerance, 1.0 + tolerance);
  v.reason = interval_reason(v.outcome, fit.p_lo, fit.p_hi, 1.0 - tolerance, 1.0 + tolerance, "slope's 95 % interval");
  std::snprintf(buf, sizeof buf, "%s: %s (p = %.3f%s, 95 %% interval [%.3f, %.3f], unweighted p = %.3f, %d points: %s)", what,
                v.word(), fit.p, fit.weighted ? " weighted by the errors" : "", fit.p_lo, fit.p_hi, fit.p_unweighted, fit.n,
                v.reason.c_str());
  v.text = buf;
  return v;
}

}  // namespace millsim::compare
