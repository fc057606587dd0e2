#pragma once
// Cavity geometry queries, docs/model.md §1: the closed cylinder |xi| <= L/2, rho <= R in the vial
// frame. Small inline functions: the soft-sphere engine calls them per ball per step, the
// event-driven engine and the placement use the same ones.
#include "core/vial_motion.hpp"

#include <cmath>

namespace millsim {

enum WallId : int { kWallSide = 0, kWallCapMinus = 1, kWallCapPlus = 2 };

/// A ball's position in the vial frame: axial coordinate xi and radial vector/length rho.
struct CavityCoords {
  double xi;     ///< (x - c) . a [m]
  Vec3 radial;   ///< (x - c) - xi a [m]
  double rho;    ///< |radial| [m]
};

inline CavityCoords cavity_coords(const Vec3& centre, const Vec3& axis, const Vec3& x) {
  const Vec3 d = x - centre;
  const double xi = d.dot(axis);
  const Vec3 radial = d - xi * axis;
  return {xi, radial, radial.norm()};
}

/// Overlap of a ball of radius r with wall `wall` (>0: penetrating) (docs/model.md §4: delta =
/// r + rho - R or r + |xi| - L/2).
inline double wall_depth(const CavityCoords& cc, double r, double R, double half_L, int wall) {
  switch (wall) {
    case kWallSide: return r + cc.rho - R;
    case kWallCapMinus: return r - cc.xi - half_L;
    default: return r + cc.xi - half_L;
  }
}

/// The unit normal of wall `wall` towards the ball centre. Apart from wall_depth, because a
/// ball near one wall is tested against all three and needs the normal (three divisions for
/// the side) only where it touches.
inline Vec3 wall_normal(const CavityCoords& cc, const Vec3& axis, int wall) {
  switch (wall) {
    case kWallSide: return cc.rho > 0 ? Vec3(-cc.radial / cc.rho) : Vec3(Vec3::Zero());
    case kWallCapMinus: return axis;
    default: return -axis;
  }
}

/// wall_depth and wall_normal at once.
inline double wall_overlap(const CavityCoords& cc, const Vec3& axis, double r, double R, double half_L, int wall,
                           Vec3& normal) {
  normal = wall_normal(cc, axis, wall);
  return wall_depth(cc, r, R, half_L, wall);
}

/// True if a ball centre at offset d = x - centre (by components) is farther than its radius
/// from every wall: rho <= R - r and |xi| <= L/2 - r for the unit axis a, tested without a
/// square root and without a branch (`&`, not `&&`: for the balls of a bed against the wall the
/// outcome is a coin toss, and a mispredicted branch costs more than the second test). The sums
/// in Eigen's order for a Vec3 (x and y first), so the Vec3 form below gives the same bits.
inline bool clear_of_walls(double dx, double dy, double dz, double ax, double ay, double az, double side_free,
                           double cap_free) {
  const double xi = (dx * ax + dy * ay) + dz * az;
  const double d2 = (dx * dx + dy * dy) + dz * dz;
  return (std::fabs(xi) <= cap_free) & (d2 - xi * xi <= side_free * side_free);
}
inline bool clear_of_walls(const Vec3& centre, const Vec3& axis, const Vec3& x, double side_free, double cap_free) {
  const Vec3 d = x - centre;
  return clear_of_walls(d.x(), d.y(), d.z(), axis.x(), axis.y(), axis.z(), side_free, cap_free);
}

/// Largest overlap of a ball with any wall (<= 0: fully inside the cavity).
inline double max_wall_overlap(const CavityCoords& cc, double r, double R, double half_L) {
  return std::fmax(r + cc.rho - R, r + std::fabs(cc.xi) - half_L);
}

/// The rounded jar (VialGeometry::fillet_m) as a ball of radius r sees it: its centre stays
/// within tube = f - r of the core cylinder (radius a = R - f, half-length b = L/2 - f). Only
/// where f > r (rounded_for): a ball no larger than the fillet touches it; a larger one meets
/// the side and the cap before the fillet (its nearest point to the rim, at (R - 0.29 r,
/// L/2 - 0.29 r) in the corner, is outside the fillet's solid when f < r), so the flat walls
/// bound it.
struct RoundedLimits {
  double core_radius;       ///< a = R - f [m]
  double core_half_length;  ///< b = L/2 - f [m]
  double tube;              ///< f - r [m]
};
inline bool rounded_for(const VialGeometry& v, double r) { return v.fillet_m > r; }
inline RoundedLimits rounded_limits(const VialGeometry& v, double r) {
  return {v.radius_m - v.fillet_m, 0.5 * v.length_m - v.fillet_m, v.fillet_m - r};
}

/// How far a centre at (rho, xi) lies beyond the core cylinder, radially (u = (rho - a)+) and
/// axially (w = (|xi| - b)+): its distance from the core is hypot(u, w). One computation for
/// the overlap below and the event engine's gap (event_driven/predict.cpp).
struct RoundedExcess {
  double u, w;
};
inline RoundedExcess rounded_excess(double rho, double xi, const RoundedLimits& k) {
  return {std::fmax(rho - k.core_radius, 0.0), std::fmax(std::fabs(xi) - k.core_half_length, 0.0)};
}

/// Overlap of a ball with the rounded wall, one smooth surface from side to cap (>0:
/// penetrating): the centre's distance from the core, minus the tube. `normal` gets the unit
/// normal towards the centre (from the core's nearest point), zero deep inside the core. On the
/// straight side (|xi| <= b) it is wall_depth's side, on a cap's flat part (rho <= a) its cap.
inline double rounded_overlap(const CavityCoords& cc, const Vec3& axis, const RoundedLimits& k, Vec3& normal) {
  const auto [u, w] = rounded_excess(cc.rho, cc.xi, k);
  const double dist = std::hypot(u, w);
  normal = Vec3::Zero();
  if (dist > 0) {
    if (u > 0) normal -= (u / (dist * cc.rho)) * cc.radial;
    if (w > 0) normal -= (std::copysign(w, cc.xi) / dist) * axis;
  }
  return dist - k.tube;
}

/// Which part of the rounded wall a contact belongs to, for the impact record (its kind and wall
/// id), from the axial coordinate xi of the ball's centre or of the contact point (|xi| passes b
/// at the same place for both, the normal being radial there): the side where |xi| <= b (the
/// straight part), else the cap on xi's side (its flat part and the fillet).
inline int rounded_wall_part(double xi, const RoundedLimits& k) {
  return std::fabs(xi) <= k.core_half_length ? kWallSide : (xi < 0 ? kWallCapMinus : kWallCapPlus);
}

/// Largest overlap of a ball of radius r with the jar's walls, whatever its shape (<= 0: inside).
inline double max_wall_overlap(const CavityCoords& cc, const Vec3& axis, double r, const VialGeometry& v) {
  if (!rounded_for(v, r)) return max_wall_overlap(cc, r, v.radius_m, 0.5 * v.length_m);
  Vec3 n;
  return rounded_overlap(cc, axis, rounded_limits(v, r), n);
}

/// Cavity volume of the rounded jar [m^3] by Steiner's formula for the core cylinder K
/// (radius a, length h) grown by f: V + S f + M f^2 + 4/3 pi f^3, S = 2 pi a^2 + 2 pi a h its
/// surface, M = pi h + pi^2 a its integrated mean curvature. f = 0: pi R^2 L; a = 0: the capsule.
inline double cavity_volume(const VialGeometry& v) {
  const double f = v.fillet_m, a = v.radius_m - f, h = v.length_m - 2 * f;
  return M_PI * a * a * h + (2 * M_PI * a * a + 2 * M_PI * a * h) * f + (M_PI * h + M_PI * M_PI * a) * f * f +
         4.0 / 3.0 * M_PI * f * f * f;
}

}  // namespace millsim
