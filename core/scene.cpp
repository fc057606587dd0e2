#include "core/scene.hpp"

#include "core/number_text.hpp"
#include "core/units.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <iomanip>

namespace millsim {

double Balls::ball_mass_kg() const {
  return density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * radius_m * radius_m * radius_m;
}

namespace {
std::string as_float(std::string s) {
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep TOML floats floats
  return s;
}
std::string num(double x) { return as_float(shortest_text(x)); }  // 4.76, not 4.7599999999999998
/// A value the loader converts from the file's unit with to_si (core/units.hpp): the text that
/// converts back to the same double (unit_text), so the resolved scene runs bit for bit.
template <class ToSi>
std::string num(double si, ToSi to_si) {
  return as_float(unit_text(si, to_si));
}
template <class... ToSi>
std::string vec(const Vec3& v, ToSi... to_si) {
  std::ostringstream o;
  o << '[' << num(v.x(), to_si...) << ", " << num(v.y(), to_si...) << ", " << num(v.z(), to_si...) << ']';
  return o.str();
}
}  // namespace

double translation_reach_m(const std::vector<TranslationTerm>& terms) {
  double r = 0;
  for (const auto& t : terms) r += std::fabs(t.amplitude_m);
  return r;
}

double wall_speed_bound_m_s(const Scene& s) {
  const double omega = vibration_rad_s(s.frequency_hz);
  double v = 0;
  for (const auto& t : s.translation) v += std::fabs(t.amplitude_m) * t.harmonic * omega;
  const Precession& p = s.precession;
  const double rate = std::fabs(p.rate_rad_s) * (p.spin ? 1.0 : std::fabs(std::sin(p.tilt_rad)));
  const double farthest = std::hypot(s.vial.radius_m, 0.5 * s.vial.length_m);
  v += rate * farthest;
  // The swing turns the whole jar about its pivot: a wall point is at most the pivot's distance
  // from the origin, the translation's reach and the farthest point from the jar's centre away.
  if (s.swing.on()) v += s.swing.amplitude_rad * omega * (s.swing.pivot_m.norm() + translation_reach_m(s.translation) + farthest);
  return v;
}

double fastest_motion_hz(const Scene& s) {
  double fastest = 0;
  for (const auto& t : s.translation) fastest = std::max(fastest, t.harmonic * s.frequency_hz);
  if (s.swing.on()) fastest = std::max(fastest, s.frequency_hz);
  return std::max(fastest, std::fabs(s.precession.rate_rad_s) / (2 * std::numbers::pi));
}

double motion_period_s(const Scene& s) {
  const double f = s.frequency_hz > 0 && (!s.translation.empty() || s.swing.on())
                       ? s.frequency_hz
                       : std::fabs(s.precession.rate_rad_s) / (2 * std::numbers::pi);
  return f > 0 ? 1 / f : 0.0;
}

Vec3 centre_reach_m(const Scene& s) {
  Vec3 reach = Vec3::Zero();
  for (const auto& t : s.translation) reach += t.amplitude_m * t.axis.cwiseAbs();
  if (s.swing.on()) {
    // c = p + Rot(theta) (c_b - p) is at most 2 sin(theta0 / 2) |c_b - p| from the unswung c_b.
    const double chord = 2 * std::sin(0.5 * std::min(s.swing.amplitude_rad, std::numbers::pi));
    reach = Vec3::Constant(reach.norm() + chord * (s.swing.pivot_m.norm() + translation_reach_m(s.translation)));
  }
  return reach;
}

double impact_speed_scale_m_s(const Scene& s) {
  const double wall = wall_speed_bound_m_s(s);
  if (wall > 0) return wall;
  return std::sqrt(2 * s.gravity_m_s2.norm() * std::max(s.vial.length_m, 1e-3));
}

double real_impact_speed_m_s(const Scene& s) {
  return s.real_impact_speed_set_m_s > 0 ? s.real_impact_speed_set_m_s : kRealImpactSpeedFraction * impact_speed_scale_m_s(s);
}

namespace {
void write_motion(std::ostringstream& o, const Scene& s) {
  o << "\n[motion]\nfrequency_hz = " << num(s.frequency_hz) << "\n";
  for (const auto& t : s.translation)
    o << "\n[[motion.translation]]\naxis = " << vec(t.axis) << "\namplitude_mm = " << num(t.amplitude_m, units::mm)
      << "\nphase_deg = " << num(t.phase_rad, units::deg) << "\nharmonic = " << t.harmonic << "\n";
  o << "\n[motion.precession]\naxis = " << vec(s.precession.cone_axis) << "\ntilt_deg = " << num(s.precession.tilt_rad, units::deg)
    << (s.precession.rate_locked ? "\n# rate_rpm not given: locked to the vibration, frequency_hz x 60 = " +
                                        num(60 * s.frequency_hz) + " rpm"
                                  : "\nrate_rpm = " + num(s.precession.rate_rad_s, units::rpm))
    << "\nphase_deg = " << num(s.precession.phase_rad, units::deg) << "\nspin = " << (s.precession.spin ? "true" : "false") << "\n";
  // Written only when on: a scene without it keeps its text, which is a study cell's key.
  if (s.swing.on())
    o << "\n[motion.swing]\npivot_mm = " << vec(s.swing.pivot_m, units::mm) << "\naxis = " << vec(s.swing.axis)
      << "\namplitude_deg = " << num(s.swing.amplitude_rad, units::deg) << "\nphase_deg = " << num(s.swing.phase_rad, units::deg) << "\n";
}

void write_rest(std::ostringstream& o, const Scene& s) {
  o << "\n[balls]\ndiameter_mm = " << num(s.balls.radius_m, units::radius_of_diameter_mm);
  if (s.balls.explicit_init.empty()) o << "\ncount = " << s.balls.count;  // else the count is that of [[balls.at]]
  o << "\ndensity_kg_m3 = " << num(s.balls.density_kg_m3) << "\n";
  for (const auto& b : s.balls.explicit_init)
    o << "\n[[balls.at]]\nposition_mm = " << vec(b.position_m, units::mm) << "\nvelocity_m_s = " << vec(b.velocity_m_s)
      << "\nspin_rad_s = " << vec(b.spin_rad_s) << "\n";
  o << "\n[material]\nyoungs_modulus_gpa = " << num(s.material.youngs_modulus_pa, units::gpa)
    << "\nfriction = " << num(s.material.friction) << "\nrestitution = " << num(s.material.restitution) << "\n";
  o << "\n[powder]\nmass_g = " << num(s.powder_mass_kg, units::gram) << "\n";
  // Written only when given: a scene without it keeps its text, which is a study cell's key.
  if (s.milling_time_s > 0) o << "milling_time_min = " << num(s.milling_time_s, units::minute) << "\n";
  o << "\n[gravity]\nvector_m_s2 = " << vec(s.gravity_m_s2) << "\n";
  o << "\n[run]\nduration_s = " << num(s.run.duration_s) << "\nwarmup_s = " << num(s.run.warmup_s)
    << "\nseed = " << s.run.seed << "\n";
  o << "\n[statistics]\nreal_impact_speed_mm_s = " << num(s.real_impact_speed_set_m_s, units::mm) << "\n";
  o << "\n[soft_sphere]\nsteps_per_contact = " << num(s.soft.steps_per_contact) << "\nstiffness_scale = " << num(s.soft.stiffness_scale) << "\ntangential_model = \""
    << (s.soft.tangential_model == TangentialModel::walton ? "walton" : "coulomb_spring")
    << "\"\nkt0_over_k1 = " << num(s.soft.kt0_over_k1) << "\nskin_over_diameter = " << num(s.soft.skin_over_diameter)
    << "\n";
  o << "\n[event_driven]\ntangential_restitution = " << num(s.event.tangential_restitution)
    << "\ntc_model = " << (s.event.tc_model ? "true" : "false") << "\ntc_scale = " << num(s.event.tc_scale)
    << "\ntc_rule = \"" << tc_rule_name(s.event.tc_rule) << "\""
    << "\ntc_smooth_fraction = " << num(s.event.tc_smooth_fraction)
    << "\nroot_tolerance = " << num(s.event.root_tolerance)
    << "\nwall_hold = " << num(s.event.wall_hold) << "\n";  // written when 0 too: the resolved scene runs the same
}
}  // namespace

std::string scene_to_toml(const Scene& s) {
  std::ostringstream o;
  o << "[vial]\ndiameter_mm = " << num(s.vial.radius_m, units::radius_of_diameter_mm) << "\nlength_mm = " << num(s.vial.length_m, units::mm) << "\n";
  // Written only when not the flat cylinder: a scene without it keeps its text (a study cell's key).
  if (s.vial.is_capsule()) o << "shape = \"capsule\"\n";
  else if (s.vial.fillet_m > 0) o << "shape = \"rounded\"\nfillet_mm = " << num(s.vial.fillet_m, units::mm) << "\n";
  if (s.planetary.on) {  // the makers' terms, which the translation and precession are made from
    o << "\n[motion.planetary]\ndisc_rpm = " << num(s.planetary.disc_rpm) << "\nspeed_ratio = " << num(s.planetary.speed_ratio)
      << "\nsun_radius_mm = " << num(s.planetary.sun_radius_m, units::mm) << "\n";
  } else if (s.mixer.on) {
    o << "\n[motion.mixer]\nfrequency_hz = " << num(s.mixer.frequency_hz) << "\narm_length_mm = " << num(s.mixer.arm_length_mm)
      << "\namplitude_mm = " << num(s.mixer.amplitude_mm) << "\n";
  } else {
    write_motion(o, s);
  }
  write_rest(o, s);
  return o.str();
}


}  // namespace millsim
