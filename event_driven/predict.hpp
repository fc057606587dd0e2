#pragma once
// Event prediction for hard spheres (docs/model.md §5.3): ball-ball exactly (a quadratic), ball-wall
// against the still vial in closed form (polynomials), against the moving vial by a root
// finder that provably returns the earliest contact. Pure functions of the ball's arc and the
// vial motion, so a test can compare them with brute force.
#include "core/cavity.hpp"
#include "core/scene.hpp"
#include "core/vial_motion.hpp"

#include <cmath>
#include <limits>

namespace millsim::event {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

/// A ball's free flight: x(t) = x0 + v0 (t - t0) + 1/2 g (t - t0)^2.
struct BallArc {
  Vec3 x0, v0;
  double t0;
  Vec3 position(double t, const Vec3& g) const {
    const double s = t - t0;
    return x0 + s * v0 + (0.5 * s * s) * g;
  }
  Vec3 velocity(double t, const Vec3& g) const { return v0 + (t - t0) * g; }
};

/// The terms of the pair's contact equation |dx + dv s|^2 = sigma^2 (gravity cancels in the
/// relative motion): b = dx.dv, c = |dx|^2 - sigma^2 and disc = b^2 - |dv|^2 c.
struct PairApproach {
  double b, c, disc;
  static PairApproach of(const Vec3& dx, const Vec3& dv, double sigma) {
    const double b = dx.dot(dv), c = dx.squaredNorm() - sigma * sigma;
    return {b, c, b * b - dv.squaredNorm() * c};
  }
  /// Whether the balls touch in the future: approaching (b < 0), and overlapping (c <= 0) or
  /// on a path that reaches contact (disc >= 0). Without && or ||, so that a scan can use it as
  /// a count rather than a branch (whether a neighbour approaches is a coin toss).
  bool meets() const { return (b < 0) & ((c <= 0) | (disc >= 0)); }
  /// The time to contact when meets(): 0 when overlapping, else the smaller root
  /// c / (-b + sqrt(disc)), without cancellation.
  double time() const { return c <= 0 ? 0.0 : c / (-b + std::sqrt(disc)); }
};

/// Time from now until two balls touch (|dx + dv s| = sigma, approaching), or kNever.
/// Overlapping and approaching: 0.
inline double ball_ball_time(const Vec3& dx, const Vec3& dv, double sigma) {
  const PairApproach p = PairApproach::of(dx, dv, sigma);
  return p.meets() ? p.time() : kNever;
}

/// The cavity as the ball centre sees it: free region |xi| <= h, rho <= s; in a jar whose
/// rounded rims the ball touches (core/cavity.hpp, rounded_for), also within `rim.tube` of the
/// core cylinder, and that one smooth surface is the only wall (wall 0; the caps' gaps are +inf).
struct CavityLimits {
  double side;  ///< R - r [m]
  double cap;   ///< L/2 - r [m]
  bool rounded = false;
  RoundedLimits rim{};
};

struct WallHit {
  double t = kNever;   ///< absolute time of contact; kNever if none before `t_to`
  int wall = -1;       ///< 0 side, 1 cap -a, 2 cap +a
  int iterations = 0;  ///< root-finder iterations spent: the moving finder's evaluations of the vial (steps and polish)
};

/// Earliest first contact with a still vial (centre c, axis a) after t_from, in closed form:
/// the caps by a quadratic in time, the side by the first upward crossing of the quartic
/// rho^2(t) - (R - r)^2, split at the real roots of its derivative (a cubic) into monotone
/// pieces and polished with GSL's Brent solver. A wall the ball is leaving (gap ~ 0, moving
/// inwards) is not found again.
WallHit predict_wall_still(const Vec3& centre, const Vec3& axis, const CavityLimits& lim, const BallArc& arc,
                           const Vec3& g, double t_from);

/// Earliest first contact with the moving vial in [t_from, t_to]. Conservative advancement:
/// over the window each gap f_k (caps: L/2 - r -+ xi; side: (R-r)^2 - rho^2) obeys
/// |f_k''| <= M_k (bounds from the vial's speed, acceleration and axis rates, the ball's speed
/// and the cavity size), so f_k(t + s) >= f_k + f_k' s - M_k s^2 / 2 and no contact can occur
/// before the first root of that parabola; the finder steps there, never past a contact. When
/// a gap surely closes (the bound's upper parabola reaches zero while the gap still falls), its
/// root, unique on that bracket, is polished by bracketed Newton steps to tol_m / 1000.
/// tol_m is the contact tolerance [m] (root_tolerance x r).
WallHit predict_wall_moving(const VialMotion& motion, const CavityLimits& lim, const BallArc& arc, const Vec3& g,
                            double t_from, double t_to, double tol_m);

/// Each gap's contact tolerance for a tolerance tol_m [m] on the ball's centre: [0] side (in
/// the squared gap's units, 2 (R - r) tol_m; rounded, 2 tube tol_m), [1] and [2] caps (tol_m).
inline void gap_tolerances(const CavityLimits& lim, double tol_m, double tol[3]) {
  tol[0] = 2 * (lim.rounded ? lim.rim.tube : lim.side) * tol_m;
  tol[1] = tol[2] = tol_m;
}

/// The constants of the bounds M_k on |f_k''| of predict_wall_moving (docs/model.md §5.3), fixed by
/// the vial motion, the cavity and gravity; curvature() gives the M_k for a ball of speed
/// `speed` at a window's start and a window of `window` seconds: [0] side [m^2/s^2], [1] and [2]
/// caps [m/s^2]. One definition for the root finder and for wall_free_until.
struct GapCurvature {
  double gnorm = 0, A = 0, w1 = 0, w2 = 0, D = 0, max_speed = 0;
  double tube = -1;  ///< the rounded wall's tube f - r [m]; < 0: flat walls
  GapCurvature() = default;
  GapCurvature(const VialMotion& motion, const CavityLimits& lim, const Vec3& g);
  void curvature(double speed, double window, double M[3]) const {
    const double V = speed + max_speed + gnorm * window;  // the ball's speed relative to the vial, over the window
    const double M_cap = A + 2 * V * w1 + D * w2;
    M[0] = 2 * (V * V + D * A) + 2 * ((V + D * w1) * (V + D * w1) + D * M_cap);
    M[1] = M[2] = M_cap;
    if (tube >= 0) {
      // The rounded gap tube^2 - u^2 - w^2, u = (rho - a)+, w = (|xi| - b)+ (docs/model.md §5.3):
      // |(w^2)''| = |2 w'^2 + 2 w xi''| <= 2 (V + D w1)^2 + 2 tube M_cap (w <= tube inside), and
      // (u^2)'' = (rho^2)'' - 2 a rho'' with 2 a |rho''| <= (a / rho) |(rho^2)''| + 2 a rho'^2 / rho
      // <= M[0] + 2 |d_perp'|^2, |d_perp'| <= 2 (V + D w1): |(u^2)''| <= 2 M[0] + 8 (V + D w1)^2.
      const double s = V + D * w1;
      M[0] = 2 * M[0] + 10 * s * s + 2 * tube * M_cap;
      M[1] = M[2] = 0;  // the caps' gaps are +inf
    }
  }
};

/// predict_wall_moving with its bounds given: GapCurvature(motion, lim, g), fixed by the scene,
/// which the engine keeps instead of computing it for every search (it takes powers and sines).
WallHit predict_wall_moving(const VialMotion& motion, const GapCurvature& bounds, const CavityLimits& lim, const BallArc& arc,
                            const Vec3& g, double t_from, double t_to, double tol_m);

/// A cheap proof that a ball meets no wall before some time, without evaluating the vial at
/// the ball's time: one conservative step (predict_wall_moving's, with the same bounds) from
/// `frame`, the vial at an earlier time t_k, along the ball's arc extended back to t_k. Returns
/// the time up to which no wall contact can occur, at most t_to; t_k when it proves nothing
/// (a gap at t_k within tol_m of its wall, or behind it).
double wall_free_until(const GapCurvature& bounds, const VialMotion::AxisFrame& frame, double t_k, const CavityLimits& lim,
                       const BallArc& arc, const Vec3& g, double t_to, double tol_m);

/// The three gaps (>= 0 inside) and their time derivatives for a ball at (x, v) and the vial
/// frame `f`: [0] side (R-r)^2 - rho^2 [m^2], [1] cap -a: h + xi, [2] cap +a: h - xi [m].
void wall_gaps(const VialMotion::AxisFrame& f, const CavityLimits& lim, const Vec3& x, const Vec3& v, double gap[3],
               double rate[3]);

/// First time s > 0 at which a ball leaves its cell along one lab axis: min over axes of the
/// crossing of [lo_k, hi_k] by x_k + v_k s + g_k s^2/2. Returns kNever if it never does;
/// `axis` gets 0..2 and `dir` +-1.
double cell_exit_time(const Vec3& x, const Vec3& v, const Vec3& g, const Vec3& lo, const Vec3& hi, int& axis, int& dir);

}  // namespace millsim::event
