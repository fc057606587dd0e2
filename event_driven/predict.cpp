#include "event_driven/predict.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_poly.h>
#include <gsl/gsl_roots.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace millsim::event {

namespace {

/// GSL's Brent solver on a bracket [lo, hi] with f(lo) <= 0 < f(hi). One solver per thread,
/// allocated once: no allocation in the event loop.
template <class F>
double brent(const F& fn, double lo, double hi) {
  struct SolverDeleter {
    void operator()(gsl_root_fsolver* s) const { gsl_root_fsolver_free(s); }
  };
  thread_local std::unique_ptr<gsl_root_fsolver, SolverDeleter> solver(gsl_root_fsolver_alloc(gsl_root_fsolver_brent));
  gsl_function gf;
  gf.function = [](double x, void* p) { return (*static_cast<const F*>(p))(x); };
  gf.params = const_cast<F*>(&fn);
  gsl_set_error_handler_off();
  gsl_root_fsolver* s = solver.get();
  gsl_root_fsolver_set(s, &gf, lo, hi);
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(s);
    if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 0.0, 4e-16) != GSL_CONTINUE)
      break;
  }
  // The bracket's end on the inside (f <= 0): the ball is never placed beyond the wall.
  const double a = gsl_root_fsolver_x_lower(s);
  return fn(a) <= 0 ? a : gsl_root_fsolver_root(s);
}

/// Smallest s in [0, s_max] where P(s) (a polynomial of degree <= 4 with ascending
/// coefficients c, evaluated accurately by `eval`) crosses from <= 0 to > 0. Splits [0, s_max]
/// at the real roots of P' into monotone pieces.
template <class Eval>
double first_up_crossing(const std::array<double, 5>& c, Eval&& eval, double s_max) {
  const double p0 = eval(0.0), d0 = c[1];
  if (p0 > 0) {
    if (d0 > 0) return 0.0;  // outside and moving out: contact now
  }
  std::array<double, 5> br{};
  int nb = 0;
  br[nb++] = 0.0;
  // roots of P'(s) = c1 + 2 c2 s + 3 c3 s^2 + 4 c4 s^3
  double r[3];
  int nr = 0;
  const double a3 = 4 * c[4], a2 = 3 * c[3], a1 = 2 * c[2], a0 = c[1];
  if (a3 != 0) {
    nr = gsl_poly_solve_cubic(a2 / a3, a1 / a3, a0 / a3, &r[0], &r[1], &r[2]);
  } else if (a2 != 0 || a1 != 0) {
    nr = gsl_poly_solve_quadratic(a2, a1, a0, &r[0], &r[1]);
  }
  std::sort(r, r + nr);
  for (int k = 0; k < nr; ++k)
    if (r[k] > 0 && r[k] < s_max) br[nb++] = r[k];
  br[nb++] = s_max;
  double prev = p0;
  for (int k = 0; k + 1 < nb; ++k) {
    const double hi = eval(br[k + 1]);
    if (prev <= 0 && hi > 0) return brent(eval, br[k], br[k + 1]);
    prev = hi;
  }
  return kNever;
}

/// The contact on a bracket [lo, hi] where a gap surely closes (predict_wall_moving): f(lo) =
/// f_lo > 0 with rate_lo < 0, f(hi) <= 0 by the curvature bound (not evaluated), and f falling
/// throughout, so the root is unique. Newton's steps from the last point evaluated, with the
/// gap's exact rate, kept inside the bracket (a step that leaves it bisects instead), until
/// |f| <= eps, or the bracket is down to adjacent doubles (then its inside end). A point
/// past the root by at most eps may be returned: eps is a thousandth of the contact tolerance.
/// `eval(t, f, rate)` writes the gap and its rate at t; `evaluations` counts its calls.
template <class Eval>
double polish_contact(const Eval& eval, double lo, double hi, double f_lo, double rate_lo, double eps, int& evaluations) {
  double a = lo, b = hi, x = lo, f = f_lo, rate = rate_lo;
  for (int it = 0; it < 200; ++it) {
    if (std::fabs(f) <= eps) return x;
    double next = rate < 0 ? x + f / -rate : a + 0.5 * (b - a);
    if (!(next > a && next < b)) next = a + 0.5 * (b - a);
    if (!(next > a && next < b)) return a;  // no double strictly inside: a is the inside end
    x = next;
    eval(x, f, rate);
    ++evaluations;
    (f > 0 ? a : b) = x;
  }
  return a;
}

/// Conservative step: the first root of f + r s - M s^2/2 (f >= 0), computed without
/// cancellation.
double safe_step(double f, double r, double M) {
  if (M <= 0) return r < 0 ? f / -r : kNever;
  const double disc = std::sqrt(r * r + 2 * M * f);
  return r < 0 ? 2 * f / (disc - r) : (r + disc) / M;
}

}  // namespace

void wall_gaps(const VialMotion::AxisFrame& f, const CavityLimits& lim, const Vec3& x, const Vec3& v, double gap[3],
               double rate[3]) {
  const Vec3 d = x - f.centre, dd = v - f.velocity;
  const double xi = d.dot(f.axis), xi_rate = dd.dot(f.axis) + d.dot(f.axis_rate);
  if (lim.rounded) {
    // tube^2 - u^2 - w^2 with u = (rho - a)+, w = (|xi| - b)+: the squared distance from the core
    // cylinder against the tube's (core/cavity.hpp), one smooth wall. u u' = (1 - a / rho) (rho^2)' / 2
    // (no division at the capsule's a = 0), w w' = w sign(xi) xi'.
    const double rho2 = d.squaredNorm() - xi * xi, rho2_rate = 2.0 * (d.dot(dd) - xi * xi_rate);
    const double rho = std::sqrt(std::max(rho2, 0.0)), a = lim.rim.core_radius;
    const auto [u, w] = rounded_excess(rho, xi, lim.rim);
    const double uu_rate = rho > a ? (1 - a / rho) * 0.5 * rho2_rate : 0.0;
    const double ww_rate = w > 0 ? w * (xi < 0 ? -xi_rate : xi_rate) : 0.0;
    gap[0] = lim.rim.tube * lim.rim.tube - u * u - w * w;
    rate[0] = -2.0 * (uu_rate + ww_rate);
    gap[1] = gap[2] = kNever;
    rate[1] = rate[2] = 0.0;
    return;
  }
  gap[0] = lim.side * lim.side - (d.squaredNorm() - xi * xi);
  rate[0] = -2.0 * (d.dot(dd) - xi * xi_rate);
  gap[1] = lim.cap + xi;
  rate[1] = xi_rate;
  gap[2] = lim.cap - xi;
  rate[2] = -xi_rate;
}

WallHit predict_wall_still(const Vec3& centre, const Vec3& axis, const CavityLimits& lim, const BallArc& arc,
                           const Vec3& g, double t_from) {
  const Vec3 d0 = arc.position(t_from, g) - centre, v = arc.velocity(t_from, g);
  const double xi0 = d0.dot(axis), xi1 = v.dot(axis), xi2 = g.dot(axis);
  const double s_max = 1e3;  // [s]; a ball under gravity reaches a wall long before
  WallHit hit;
  auto consider = [&](double s, int wall) {
    if (s < kNever && t_from + s < hit.t) hit = {t_from + s, wall, 0};
  };
  // caps: xi(s) - h crosses up (cap +a), -xi(s) - h crosses up (cap -a)
  consider(first_up_crossing({xi0 - lim.cap, xi1, 0.5 * xi2, 0, 0},
                             [&](double s) { return xi0 + xi1 * s + 0.5 * xi2 * s * s - lim.cap; }, s_max),
           2);
  consider(first_up_crossing({-xi0 - lim.cap, -xi1, -0.5 * xi2, 0, 0},
                             [&](double s) { return -(xi0 + xi1 * s + 0.5 * xi2 * s * s) - lim.cap; }, s_max),
           1);
  // side: |p0 + p1 s + q s^2|^2 - (R - r)^2 with p the radial part
  const Vec3 p0 = d0 - xi0 * axis, p1 = v - xi1 * axis, q = 0.5 * (g - xi2 * axis);
  const std::array<double, 5> c{p0.squaredNorm() - lim.side * lim.side, 2 * p0.dot(p1),
                                p1.squaredNorm() + 2 * p0.dot(q), 2 * p1.dot(q), q.squaredNorm()};
  consider(first_up_crossing(
               c, [&](double s) { return (p0 + s * p1 + (s * s) * q).squaredNorm() - lim.side * lim.side; }, s_max),
           0);
  return hit;
}

GapCurvature::GapCurvature(const VialMotion& motion, const CavityLimits& lim, const Vec3& g)
    : gnorm(g.norm()),
      A(gnorm + motion.max_acceleration()),
      w1(motion.axis_rate_bound()),
      w2(motion.axis_accel_bound()),
      D(std::hypot(lim.side, lim.cap)),  // |x - c| while the ball is inside
      max_speed(motion.max_speed()),
      tube(lim.rounded ? lim.rim.tube : -1.0) {}

double wall_free_until(const GapCurvature& bounds, const VialMotion::AxisFrame& frame, double t_k, const CavityLimits& lim,
                       const BallArc& arc, const Vec3& g, double t_to, double tol_m) {
  // The arc is a polynomial valid at any time; back at t_k the ball may be outside (it came
  // off a wall after t_k): then a gap is negative and nothing is proved. With every gap above
  // its tolerance at t_k, each stays positive until its conservative step (the bounds hold
  // while the ball is inside), so none closes before the earliest of the steps.
  const Vec3 x = arc.position(t_k, g), v = arc.velocity(t_k, g);
  double gap[3], rate[3], M[3];
  wall_gaps(frame, lim, x, v, gap, rate);
  bounds.curvature(v.norm(), std::max(0.0, t_to - t_k), M);
  double tol[3];
  gap_tolerances(lim, tol_m, tol);
  double step = kNever;
  for (int k = 0; k < 3; ++k) {
    if (!(gap[k] > tol[k])) return t_k;
    step = std::min(step, safe_step(gap[k], rate[k], M[k]));
  }
  return std::min(t_k + step, t_to);
}

WallHit predict_wall_moving(const VialMotion& motion, const CavityLimits& lim, const BallArc& arc, const Vec3& g,
                            double t_from, double t_to, double tol_m) {
  return predict_wall_moving(motion, GapCurvature(motion, lim, g), lim, arc, g, t_from, t_to, tol_m);
}

WallHit predict_wall_moving(const VialMotion& motion, const GapCurvature& bounds, const CavityLimits& lim, const BallArc& arc,
                            const Vec3& g, double t_from, double t_to, double tol_m) {
  constexpr int kMaxIterations = 100000;
  double tol[3];
  gap_tolerances(lim, tol_m, tol);
  WallHit hit;
  double t = t_from;
  for (int it = 0; it < kMaxIterations && t <= t_to; ++it) {
    ++hit.iterations;  // one evaluation of the vial per step (and the polish adds its own)
    const VialMotion::AxisFrame f = motion.axis_frame(t);
    const Vec3 x = arc.position(t, g), v = arc.velocity(t, g);
    double gap[3], rate[3];
    wall_gaps(f, lim, x, v, gap, rate);
    // No contact can occur before the conservative step below; compute the bounds first.
    double M[3];
    bounds.curvature(v.norm(), std::max(0.0, t_to - t), M);
    // A gap that surely closes: f + f' s + M s^2/2 (an upper bound) reaches 0 at s* while
    // f' + M s < 0 on [0, s*], so f falls monotonically and has exactly one root in [t, t + s*]:
    // the contact, polished on that bracket (polish_contact). A gap within tolerance that
    // does not surely close is a graze: the step below moves past it (it cannot sink deeper
    // than a few tolerances).
    // Every wall's safe step: its own conservative step, or, for a wall within tolerance that
    // does not surely close (a graze, or the wall just left), the time a gap of tol needs to
    // close at the curvature bound (it cannot sink deeper than a few tolerances meanwhile).
    double safe[3];
    for (int k = 0; k < 3; ++k) {
      safe[k] = safe_step(std::max(gap[k], 0.0), rate[k], M[k]);
      if (safe[k] < 1e-15) safe[k] = std::sqrt(2 * tol[k] / M[k]);
    }
    double best = kNever;
    int best_wall = -1;
    bool candidate[3] = {false, false, false};  // surely closing: root found
    for (int k = 0; k < 3; ++k) {
      // A gap that surely closes, however far it is still open: its root is bracketed by the
      // two parabolas (docs/model.md §5.3) and polished at once, instead of stepping up to the
      // wall first (7 conservative steps a contact on average in the dense bed, then GSL's Brent,
      // about ten evaluations on a wide bracket, as measured in the dense bed).
      if (!(rate[k] < 0)) continue;
      const double f0 = std::max(gap[k], 0.0);
      const double disc = rate[k] * rate[k] - 2 * M[k] * f0;
      if (disc <= 0) continue;
      double root = t;
      if (f0 > 0) {
        const double s_star = 2 * f0 / (-rate[k] + std::sqrt(disc));  // smaller root, no cancellation
        auto gap_k = [&, k](double tt, double& f, double& r) {
          const VialMotion::AxisFrame ff = motion.axis_frame(tt);
          double gg[3], rr[3];
          wall_gaps(ff, lim, arc.position(tt, g), arc.velocity(tt, g), gg, rr);
          f = gg[k], r = rr[k];
        };
        root = polish_contact(gap_k, t, t + s_star, f0, rate[k], 1e-3 * tol[k], hit.iterations);
      }
      candidate[k] = true;
      if (root < best) best = root, best_wall = k;
    }
    // The other walls cannot be reached before t + their safe step: a root beyond that may lie
    // behind another wall (near the rim where a cap meets the side), so it is returned only
    // within every other wall's safe step; else the finder steps that far and looks again (the
    // closing wall stays within tolerance and closing, its root unique and still ahead). Another
    // candidate's root is later than best, so it never bounds.
    double others = kNever;
    for (int k = 0; k < 3; ++k)
      if (!candidate[k]) others = std::min(others, safe[k]);  // best_wall is a candidate
    if (best_wall >= 0 && best - t <= others) {
      hit.t = best;
      hit.wall = best_wall;
      return hit;
    }
    // No contact yet, or one that another wall may come before: step to the earliest time any
    // wall could close.
    const double step = best_wall >= 0 ? others : std::min({safe[0], safe[1], safe[2]});
    t += step;
  }
  if (t <= t_to) hit.t = t;  // iteration budget spent: the caller re-checks from t (counted)
  return hit;
}

double cell_exit_time(const Vec3& x, const Vec3& v, const Vec3& g, const Vec3& lo, const Vec3& hi, int& axis,
                      int& dir) {
  // Per axis: the first s > 0 with x + v s + g s^2 / 2 on a face, leaving through it (moving up
  // through hi, down through lo). Roots without cancellation; inline (called for every event).
  double best = kNever;
  auto consider = [&](double s, int k, int side) {
    if (!(s > 0) || s >= best) return;
    const double vel = v[k] + g[k] * s;
    if (side > 0 ? vel > 0 : vel < 0) best = s, axis = k, dir = side;
  };
  for (int k = 0; k < 3; ++k) {
    const double a = 0.5 * g[k], b = v[k];
    if (a == 0) {
      // A straight path leaves only through the face it moves towards: the other face's time
      // is never positive with an outward velocity, so it is not computed (one division).
      if (b != 0) {
        const int side = b > 0 ? 1 : -1;
        consider(-(x[k] - (side > 0 ? hi[k] : lo[k])) / b, k, side);
      }
      continue;
    }
    for (int side : {-1, 1}) {
      const double c = x[k] - (side > 0 ? hi[k] : lo[k]);
      const double disc = b * b - 4 * a * c;
      if (disc < 0) continue;
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      if (q != 0) consider(c / q, k, side);
      consider(q / a, k, side);
    }
  }
  return best;
}

}  // namespace millsim::event
