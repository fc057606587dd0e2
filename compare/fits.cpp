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

Verdict proportionality_verdict(const LogLogFit& fit, double tolerance) {
  Verdict v;
  char buf[256];
  v.testable = fit.n >= 3 && std::isfinite(fit.p_lo);
  if (!v.testable) {
    std::snprintf(buf, sizeof buf, "E_d ∝ m_b: not testable (%d load(s) with a positive E_d; a slope's interval needs 3)", fit.n);
    v.text = buf;
    return v;
  }
  const bool interval_ok = fit.p_lo <= 1.0 && 1.0 <= fit.p_hi;
  v.proportional = interval_ok && std::fabs(fit.p - 1.0) <= tolerance;
  std::snprintf(buf, sizeof buf, "E_d ∝ m_b: %s (p = %.3f%s, 95 %% interval [%.3f, %.3f], unweighted p = %.3f, tolerance %.2f, %d points)",
                v.word(), fit.p, fit.weighted ? " weighted by the errors" : "", fit.p_lo, fit.p_hi, fit.p_unweighted, tolerance, fit.n);
  v.text = buf;
  return v;
}

}  // namespace millsim::compare
