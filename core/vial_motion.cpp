#include "core/vial_motion.hpp"

#include "core/sin_cos.hpp"

#include <algorithm>
#include <cmath>

namespace millsim {

Mat3 rotation_about(const Vec3& u, double angle) {
  // Rodrigues: R = cos I + sin [u]x + (1 - cos) u u^T, with the motion's one sine and cosine.
  const SinCos a = sin_cos(angle);
  Mat3 ux;
  ux << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return a.cos * Mat3::Identity() + a.sin * ux + (1 - a.cos) * (u * u.transpose());
}

VialMotion::VialMotion(double frequency_hz, std::vector<TranslationTerm> translation, const Precession& p,
                       const Swing& swing)
    : omega0_(vibration_rad_s(frequency_hz)),
      k_(p.cone_axis.normalized()),
      tilt_(p.tilt_rad),
      rate_(p.rate_rad_s),
      phase_(p.phase_rad),
      cos_tilt_(sin_cos(p.tilt_rad).cos),
      spin_(p.spin) {
  translates_ = false;
  for (const TranslationTerm& t : translation) {
    const double w = t.harmonic * omega0_;
    const SinCos phase = sin_cos(t.phase_rad);
    auto same = std::find_if(harmonics_.begin(), harmonics_.end(), [w](const Harmonic& h) { return h.w == w; });
    if (same == harmonics_.end()) same = harmonics_.insert(harmonics_.end(), {w, Vec3::Zero(), Vec3::Zero()});
    same->sin_part += t.axis * (t.amplitude_m * phase.cos);
    same->cos_part += t.axis * (t.amplitude_m * phase.sin);
    max_speed_ += t.amplitude_m * w;
    max_acceleration_ += t.amplitude_m * std::pow(w, 2);
    translates_ |= (t.amplitude_m > 0 && omega0_ > 0);
  }
  // Q_tilt: body z onto k, then tilted by alpha about a fixed direction perpendicular to k
  // (chosen from the lab axis least aligned with k, so the choice is deterministic).
  const Mat3 align = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), k_).toRotationMatrix();
  const Vec3 ref = std::fabs(k_.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 u = k_.cross(ref).normalized();
  q_tilt_ = rotation_about(u, tilt_) * align;
  const Vec3 a0 = q_tilt_.col(2);
  axis_par_ = k_.dot(a0) * k_;
  axis_perp_ = a0 - axis_par_;
  axis_kxp_ = k_.cross(axis_perp_);
  axis_rate_bound_ = std::fabs(rate_) * std::sin(tilt_);
  axis_accel_bound_ = rate_ * rate_ * std::sin(tilt_);
  swing_ = swing;
  swing_.axis = swing.axis.normalized();
  swing_w_ = omega0_;
  swings_ = swing.on() && omega0_ > 0;
  if (swings_) {
    // c = p + R_s (c_b - p): c' = R_s c_b' + theta' u x (c - p) and
    // c'' = R_s c_b'' + 2 theta' u x (R_s c_b') + theta'' u x (c - p) + theta'^2 u x (u x (c - p)),
    // with |c - p| <= |p| + the translation's reach (docs/model.md §2).
    const double arm = swing_.pivot_m.norm() + translation_reach_m(translation);
    const double s1 = swing_.amplitude_rad * swing_w_, s2 = swing_.amplitude_rad * swing_w_ * swing_w_;
    max_acceleration_ += 2 * s1 * max_speed_ + (s2 + s1 * s1) * arm;
    max_speed_ += s1 * arm;
    axis_accel_bound_ += 2 * s1 * axis_rate_bound_ + s2 + s1 * s1;
    axis_rate_bound_ += s1;
    translates_ |= arm > 0;
  }
}

void VialMotion::swing_centre(const SwingState& sw, Vec3& centre, Vec3& velocity) const {
  const Vec3 arm = sw.rotation * (centre - swing_.pivot_m);
  centre = swing_.pivot_m + arm;
  velocity = sw.rotation * velocity + sw.rate * swing_.axis.cross(arm);
}

VialMotion::SwingState VialMotion::swing_at(double t) const {
  const SinCos a = sin_cos(swing_w_ * t + swing_.phase_rad);
  const double theta0 = swing_.amplitude_rad;
  return {theta0 * swing_w_ * a.cos, -theta0 * swing_w_ * swing_w_ * a.sin, rotation_about(swing_.axis, theta0 * a.sin)};
}

VialState VialMotion::at(double t) const {
  VialState b = base_at(t);
  if (!swings_) return b;
  const SwingState sw = swing_at(t);
  const Vec3& u = swing_.axis;
  VialState s = b;
  swing_centre(sw, s.centre, s.velocity);
  const Vec3 arm = s.centre - swing_.pivot_m, vel_b = sw.rotation * b.velocity;
  s.acceleration = sw.rotation * b.acceleration + 2 * sw.rate * u.cross(vel_b) + sw.accel * u.cross(arm) +
                   (sw.rate * sw.rate) * u.cross(u.cross(arm));
  s.rotation = sw.rotation * b.rotation;
  s.axis = sw.rotation * b.axis;
  const Vec3 omega_b = sw.rotation * b.omega;
  s.omega = sw.rate * u + omega_b;
  s.omega_dot = sw.accel * u + sw.rate * u.cross(omega_b) + sw.rotation * b.omega_dot;
  return s;
}

// c(t) = sum of axis A sin(h w t + phase) and its two derivatives (docs/model.md §2), one
// harmonic at a time: sin_part sin(w t) + cos_part cos(w t). Besides one sincos per harmonic
// (the shipped scenes' x = A sin(wt), y = A cos(wt) take one, not two), the phase is not added
// to w t before the sine, where its rounding (half an ulp of w t, 7e-15 rad at t = 1 s in the
// SPEX scene) would be the argument's error.
void VialMotion::translation(double t, Vec3& centre, Vec3& velocity, Vec3* acceleration) const {
  centre.setZero();
  velocity.setZero();
  if (acceleration) acceleration->setZero();
  for (const Harmonic& h : harmonics_) {
    const SinCos wt = sin_cos(h.w * t);
    const Vec3 part = centre_part(h, wt.sin, wt.cos);
    centre += part;
    velocity += h.w * centre_part(h, wt.cos, -wt.sin);
    if (acceleration) *acceleration -= (h.w * h.w) * part;
  }
}

VialState VialMotion::base_at(double t) const {
  VialState s;
  translation(t, s.centre, s.velocity, &s.acceleration);
  const double phi = this->phi(t);
  if (spin_) {
    // Rigid rotation about k: Q = Rot(k, phi) Q_tilt, Omega = phi' k.
    s.rotation = rotation_about(k_, phi) * q_tilt_;
    s.axis = s.rotation.col(2);
    s.omega = rate_ * k_;
  } else {
    // Wobble without spin about the own axis (docs/model.md §2):
    // Q = Rot(k, phi) Q_tilt Rot(e_z, -phi cos(alpha)), Omega = phi' (k - (k.a) a),
    // dOmega/dt = -phi'^2 cos(alpha) (k x a).
    const double ca = cos_tilt_;
    s.rotation = rotation_about(k_, phi) * q_tilt_ * rotation_about(Vec3::UnitZ(), -phi * ca);
    s.axis = s.rotation.col(2);
    s.omega = rate_ * (k_ - k_.dot(s.axis) * s.axis);
    s.omega_dot = -rate_ * rate_ * ca * k_.cross(s.axis);
  }
  return s;
}

namespace {
/// v rotated about unit axis u by an angle of cosine c and sine s (Rodrigues).
Vec3 rotated(const Vec3& u, double c, double s, const Vec3& v) { return c * v + s * u.cross(v) + ((1 - c) * u.dot(v)) * u; }
}  // namespace

Vec3 VialMotion::to_body(const Vec3& p, double t) const {
  // Q^T (p - c), with Q as in at(): Q^T = [Rot(e_z, phi cos(alpha))] Q_tilt^T Rot(k, -phi),
  // applied right to left to the one vector, after the swing's inverse.
  Vec3 d = p;
  if (swings_) {
    const SinCos a = sin_cos(swing_w_ * t + swing_.phase_rad);
    const SinCos th = sin_cos(swing_.amplitude_rad * a.sin);
    d = swing_.pivot_m + rotated(swing_.axis, th.cos, -th.sin, p - swing_.pivot_m);
  }
  for (const Harmonic& h : harmonics_) {
    const SinCos wt = sin_cos(h.w * t);
    d -= centre_part(h, wt.sin, wt.cos);
  }
  const double phi = this->phi(t);
  const SinCos cone = sin_cos(phi);
  d = q_tilt_.transpose() * rotated(k_, cone.cos, -cone.sin, d);
  if (!spin_) {
    const SinCos psi = sin_cos(phi * cos_tilt_);
    d = rotated(Vec3::UnitZ(), psi.cos, psi.sin, d);
  }
  return d;
}

void VialMotion::velocities(double t, Vec3& centre, Vec3& velocity, Vec3& omega) const {
  base_velocities(t, centre, velocity, omega);
  if (!swings_) return;
  const SwingState sw = swing_at(t);
  swing_centre(sw, centre, velocity);
  omega = sw.rate * swing_.axis + sw.rotation * omega;
}

void VialMotion::base_velocities(double t, Vec3& centre, Vec3& velocity, Vec3& omega) const {
  translation(t, centre, velocity, nullptr);
  if (spin_) {
    omega = rate_ * k_;
  } else if (rate_ != 0.0 && tilt_ != 0.0) {
    const SinCos p = sin_cos(phi(t));
    const Vec3 a = axis_par_ + p.cos * axis_perp_ + p.sin * axis_kxp_;
    omega = rate_ * (k_ - k_.dot(a) * a);
  } else {
    omega.setZero();
  }
}

VialMotion::AxisFrame VialMotion::axis_frame(double t) const {
  AxisFrame f = base_axis_frame(t);
  if (!swings_) return f;
  const SwingState sw = swing_at(t);
  swing_centre(sw, f.centre, f.velocity);
  f.axis = sw.rotation * f.axis;
  f.axis_rate = sw.rotation * f.axis_rate + sw.rate * swing_.axis.cross(f.axis);
  return f;
}

VialMotion::AxisFrame VialMotion::base_axis_frame(double t) const {
  AxisFrame f;
  translation(t, f.centre, f.velocity, nullptr);
  // a(t) = Rot(k, phi) a0 = (k.a0) k + cos(phi) a0_perp + sin(phi) k x a0_perp: the same for
  // spin true and false (the spin convention changes Omega, not the axis).
  const SinCos p = sin_cos(phi(t));
  const double sp = p.sin, cp = p.cos;
  f.axis = axis_par_ + cp * axis_perp_ + sp * axis_kxp_;
  f.axis_rate = rate_ * (-sp * axis_perp_ + cp * axis_kxp_);
  return f;
}

}  // namespace millsim
