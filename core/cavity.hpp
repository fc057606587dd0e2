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

/// Cavity volume pi R^2 L [m^3].
inline double cavity_volume(double R, double L) { return M_PI * R * R * L; }

}  // namespace millsim
