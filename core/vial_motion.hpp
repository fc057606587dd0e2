#pragma once
// Prescribed vial motion, docs/model.md §2. A pure function of time; both engines query this one
// implementation, so they can never disagree about where the wall is or how fast it moves.
#include "core/scene.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

namespace millsim {

using Mat3 = Eigen::Matrix3d;

/// The vial's kinematic state at one instant (lab frame).
struct VialState {
  Vec3 centre = Vec3::Zero();        ///< c(t) [m]
  Vec3 velocity = Vec3::Zero();      ///< c'(t) [m/s]
  Vec3 acceleration = Vec3::Zero();  ///< c''(t) [m/s^2]
  Mat3 rotation = Mat3::Identity();  ///< Q(t): body frame -> lab frame; body z is the vial axis
  Vec3 axis{0, 0, 1};                ///< a(t) = Q(t) e_z, unit
  Vec3 omega = Vec3::Zero();         ///< Omega(t) [rad/s]
  Vec3 omega_dot = Vec3::Zero();     ///< dOmega/dt [rad/s^2]

  /// Wall velocity at lab point p: u(p, t) = c' + Omega x (p - c)  (docs/model.md §2).
  Vec3 wall_velocity(const Vec3& p) const { return velocity + omega.cross(p - centre); }
  /// Lab point p in the vial's body frame, Q^T (p - c): z along the axis, origin at the centre.
  Vec3 to_body(const Vec3& p) const { return rotation.transpose() * (p - centre); }
};

class VialMotion {
 public:
  VialMotion(double frequency_hz, std::vector<TranslationTerm> translation, const Precession& precession,
             const Swing& swing = Swing{});
  explicit VialMotion(const Scene& s) : VialMotion(s.frequency_hz, s.translation, s.precession, s.swing) {}

  VialState at(double t) const;
  /// Lab point p in the body frame at t: at(t).to_body(p) to round-off, by rotating the one
  /// vector instead of building Q (the event engine's impact record, once per impact).
  Vec3 to_body(const Vec3& p, double t) const;
  /// Only the centre velocity and the angular velocity (cheaper, for wall velocities).
  void velocities(double t, Vec3& centre, Vec3& velocity, Vec3& omega) const;

  /// Centre and its velocity, vial axis and its rate at t: what a wall search needs (one
  /// sincos per harmonic and one for the cone). Their second derivatives it takes from the
  /// bounds below, so they are not computed.
  struct AxisFrame {
    Vec3 centre, velocity, axis, axis_rate;
  };
  AxisFrame axis_frame(double t) const;
  /// Bounds over all time: |da/dt| = |phi'| sin(alpha), |d2a/dt2| = phi'^2 sin(alpha); with a
  /// swing of peak rate s1 = theta0 w and peak angular acceleration s2 = theta0 w^2, a = R_s a_b
  /// adds s1 to the first and 2 s1 |a_b'| + s2 + s1^2 to the second.
  double axis_rate_bound() const { return axis_rate_bound_; }
  double axis_accel_bound() const { return axis_accel_bound_; }

  bool translates() const { return translates_; }
  bool rotates() const { return (rate_ != 0.0 && (spin_ || tilt_ != 0.0)) || swings_; }
  bool is_still() const { return !translates() && !rotates(); }
  /// Upper bound of |c''| over all time [m/s^2] (sum over the terms of A w^2).
  double max_acceleration() const { return max_acceleration_; }
  /// Upper bound of |c'| over all time [m/s] (sum over the terms of A w).
  double max_speed() const { return max_speed_; }

 private:
  /// c(t), c'(t) and, where `acceleration` is not null, c''(t).
  void translation(double t, Vec3& centre, Vec3& velocity, Vec3* acceleration) const;
  /// The motion before the swing (translation and precession): at(), velocities(), axis_frame().
  VialState base_at(double t) const;
  void base_velocities(double t, Vec3& centre, Vec3& velocity, Vec3& omega) const;
  AxisFrame base_axis_frame(double t) const;
  /// The swing at t: theta, theta', theta'' and Rot(u, theta).
  struct SwingState {
    double rate, accel;
    Mat3 rotation;
  };
  SwingState swing_at(double t) const;
  /// The swing applied to the unswung centre and its velocity: c = p + R_s (c_b - p),
  /// c' = R_s c_b' + theta' u x (c - p).
  void swing_centre(const SwingState& sw, Vec3& centre, Vec3& velocity) const;
  /// The terms of one harmonic together: their sum is sin_part sin(w t) + cos_part cos(w t)
  /// (A sin(w t + phase) = A cos(phase) sin(w t) + A sin(phase) cos(w t)), one sincos and two
  /// vector terms however many terms share w.
  struct Harmonic {
    double w;       ///< harmonic * 2 pi f [rad/s]
    Vec3 sin_part;  ///< sum of axis A cos(phase) [m]
    Vec3 cos_part;  ///< sum of axis A sin(phase) [m]
  };
  /// The vial centre's part from harmonic h at t, given sin(w t) and cos(w t).
  static Vec3 centre_part(const Harmonic& h, double s, double c) { return h.sin_part * s + h.cos_part * c; }
  double omega0_;  // 2 pi f
  std::vector<Harmonic> harmonics_;  ///< in the order of their first term
  double max_speed_ = 0, max_acceleration_ = 0;  ///< sums over the terms of A w and A w^2
  Vec3 k_;
  double tilt_, rate_, phase_;
  /// The precession angle phi(t) = phi-dot t + phase (docs/model.md §2); with phase 0 it is
  /// phi-dot t to the bit.
  double phi(double t) const { return rate_ * t + phase_; }
  double cos_tilt_;  ///< cos(tilt_), once: the wobble's spin-back rate factor, needed at every impact (to_body)
  bool spin_;
  bool translates_;
  bool swings_;
  Swing swing_;
  double swing_w_;  ///< 2 pi f of the swing [rad/s]
  double axis_rate_bound_, axis_accel_bound_;
  Mat3 q_tilt_;
  Vec3 axis_par_, axis_perp_, axis_kxp_;  // a(t) = par + cos(phi) perp + sin(phi) k x perp
};

/// Rotation matrix about unit axis u by angle [rad].
Mat3 rotation_about(const Vec3& u, double angle);

}  // namespace millsim
