#pragma once
// The scene: everything a run needs, in SI units (docs/model.md §1). The loader converts from the
// config's units (mm, g, GPa, rpm, deg) at the edge; nothing inside sees those units.
#include <Eigen/Geometry>  // Vec3::cross
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace millsim {

using Vec3 = Eigen::Vector3d;

/// One harmonic term of the vial centre's translation (docs/model.md §2):
/// c(t) += axis * amplitude * sin(harmonic * omega * t + phase).
struct TranslationTerm {
  Vec3 axis{1, 0, 0};        ///< unit vector in the lab frame
  double amplitude_m = 0.0;  ///< [m]
  int harmonic = 1;          ///< frequency multiple of motion.frequency_hz, >= 1
  double phase_rad = 0.0;    ///< [rad]
};

/// The vial axis on a cone of half-angle tilt about cone_axis, going round at rate (docs/model.md §2).
struct Precession {
  Vec3 cone_axis{0, 0, 1};   ///< unit vector k in the lab frame; the vial axis when tilt = 0
  double tilt_rad = 0.0;     ///< cone half-angle alpha [rad]
  double rate_rad_s = 0.0;   ///< phi-dot [rad/s]
  /// phi-dot set by the vibration, 2 pi f (the scene gives no rate_rpm): the paper's one
  /// frequency for the shaking and the rotation. phi = phi-dot t + phase.
  bool rate_locked = false;
  double phase_rad = 0.0;    ///< phi at t = 0 [rad] (scene key phase_deg, default 0)
  bool spin = false;         ///< true: rigid rotation about k; false: wobble without own spin
};

/// A planetary mill's motion in its makers' terms ([motion.planetary], docs/model.md §2): the jar
/// on a sun disc turning at Omega about the lab's z axis, its centre sun_radius from the disc's
/// axis, and spinning about its own axis (parallel to z) at speed_ratio x Omega relative to the
/// disc: the makers' "1 : -2" is speed_ratio = -2, and a jar fixed to the disc has 0. In the lab
/// the jar spins at (1 + speed_ratio) Omega. When on, the scene's translation (the centre's
/// circle, two harmonic terms at Omega) and precession (the spin, tilt 0) are derived from it.
struct PlanetaryMotion {
  bool on = false;
  double disc_rpm = 0.0;      ///< sun disc speed Omega [rpm], as the scene gives it (the scene file's unit)
  double speed_ratio = -2.0;  ///< the jar's spin relative to the disc over the disc's speed [-]
  double sun_radius_m = 0.0;  ///< from the disc's axis to the jar's axis [m]
  /// Omega [rad/s].
  double disc_rad_s() const { return disc_rpm * 2 * std::numbers::pi / 60.0; }
  /// The jar's spin in the lab, (1 + speed_ratio) Omega [rad/s].
  double jar_spin_rad_s() const { return (1.0 + speed_ratio) * disc_rad_s(); }
};

/// A swing of the whole jar about a fixed pivot axis by a harmonic angle (docs/model.md §2):
/// theta(t) = amplitude sin(2 pi f t + phase), f the motion's frequency_hz. Composed after the
/// translation and the precession: a lab point x of the jar they place goes to
/// pivot + Rot(axis, theta) (x - pivot). A mixer mill's arm ([motion.mixer]) is such a swing.
struct Swing {
  Vec3 pivot_m = Vec3::Zero();  ///< a point on the pivot axis, lab frame [m]
  Vec3 axis{0, 0, 1};           ///< the pivot axis, unit, lab frame
  double amplitude_rad = 0.0;   ///< theta0 [rad], >= 0; 0: no swing
  double phase_rad = 0.0;       ///< [rad]
  bool on() const { return amplitude_rad > 0; }
};

/// A mixer mill's motion in its makers' terms ([motion.mixer], docs/model.md §2): the jar lies
/// horizontal (its axis along the lab's x) at the end of an arm that swings about a vertical
/// pivot axis (the lab's z through (0, -arm_length, 0)); its centre moves on an arc of half-length
/// amplitude about the origin, tangent to the jar's axis, at frequency_hz. When on, the scene's
/// frequency, swing and precession (the jar's orientation, tilt 0 and no rate) are derived from it.
struct MixerMotion {
  bool on = false;
  double frequency_hz = 0.0;   ///< [Hz] (3 - 30 on the Retsch MM 400)
  /// From the pivot axis to the jar's centre, and the jar centre's half arc (the swing's
  /// amplitude x the arm) [mm], as the scene gives them (the scene file's unit, so that the
  /// scene written back reads back to the bit).
  double arm_length_mm = 0.0, amplitude_mm = 0.0;
  double arm_length_m() const { return 1e-3 * arm_length_mm; }
  double amplitude_m() const { return 1e-3 * amplitude_mm; }
};

/// The jar's inner shape (docs/model.md §1): a cylinder of radius R and length L whose cap-side
/// rims are rounded with a fillet of radius f, 0 <= f <= min(R, L/2): the points within f of the
/// core cylinder of radius R - f and length L - 2f. f = 0 is the flat-capped cylinder (the
/// default), f = R the capsule (hemispherical ends; L is then its whole inner length).
struct VialGeometry {
  double radius_m = 0.019;   ///< inner radius R_v [m]
  double length_m = 0.057;   ///< inner length L_v [m], end to end
  double fillet_m = 0.0;     ///< the rims' fillet radius f [m]; 0: flat caps, sharp rims
  bool is_capsule() const { return fillet_m > 0 && fillet_m == radius_m; }
};

struct Material {
  double youngs_modulus_pa = 200e9;  ///< E [Pa]
  double friction = 0.4;             ///< Coulomb coefficient mu [-], >= 0
  double restitution = 0.7;          ///< normal restitution e, in (0, 1]
};

/// An explicitly placed ball (validation scenes); lab frame at t = 0.
struct BallInit {
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  Vec3 spin_rad_s = Vec3::Zero();
};

struct Balls {
  double radius_m = 0.00238;         ///< [m]
  double density_kg_m3 = 7860.0;     ///< [kg/m^3]
  int count = 0;                     ///< number of balls (from total_mass_g or count)
  std::vector<BallInit> explicit_init; ///< if non-empty, count == size and no random placement
  double ball_mass_kg() const;
  /// Moment of inertia of a solid sphere, I = 2/5 m r^2 (docs/model.md §1) [kg m^2].
  double inertia_kg_m2() const { return 0.4 * ball_mass_kg() * radius_m * radius_m; }
  double total_mass_kg() const { return ball_mass_kg() * count; }
};

enum class TangentialModel { walton, coulomb_spring };

/// Numerical settings of the soft-sphere engine (docs/model.md §4). Units and defaults documented in
/// configs/README.md; these are the defaults.
struct SoftSphereSettings {
  double steps_per_contact = 40.0;   ///< n of eq. 2, dt = pi e sqrt(m/2K1)/n [-]
  /// K1 = stiffness_scale x 0.01 pi E r [-]. Below 1 is the classic "softer springs for speed"
  /// trick: dt grows as 1/sqrt(scale); contacts last longer and overlap more (docs/model.md §4.2).
  double stiffness_scale = 1.0;
  TangentialModel tangential_model = TangentialModel::walton;
  double kt0_over_k1 = 2.0 / 7.0;    ///< initial tangential stiffness K_T0 / K1 [-]
  double skin_over_diameter = 0.1;   ///< Verlet skin of the neighbour list / ball diameter [-]
};

/// Which collisions the TC model makes elastic (docs/model.md §5.5, §5.6; docs/enduring_contacts.md).
enum class TcRule {
  /// An impact is elastic in its normal part if the *same* pair (or ball and the same wall) met
  /// less than t_c ago: the hard-sphere image of Walton-Braun reloading along K2. Friction acts
  /// in every collision, so sliding balls roll.
  pair,
  /// The first rule shipped: elastic and smooth if *either* ball collided with anyone within t_c.
  ball
};
/// The rule's name in scene files and labels: "pair" or "ball".
inline const char* tc_rule_name(TcRule r) { return r == TcRule::pair ? "pair" : "ball"; }
/// The rule named `name`; false if it names none.
inline bool parse_tc_rule(const std::string& name, TcRule& out) {
  if (name == "pair") out = TcRule::pair;
  else if (name == "ball") out = TcRule::ball;
  else return false;
  return true;
}
/// Each rule's default tc_scale (docs/enduring_contacts.md): for the pair rule +inf, no window:
/// a return slower than the real-impact speed is the contact going on however late it comes, so
/// the rule has no numerical time scale (a finite tc_scale restricts it to returns within t_c);
/// 1 for the ball rule (as first shipped), which needs a finite window.
inline double default_tc_scale(TcRule r) {
  return r == TcRule::pair ? std::numeric_limits<double>::infinity() : 1.0;
}

/// Numerical and model settings of the event-driven engine (docs/model.md §5).
struct EventDrivenSettings {
  /// Walton's tangential restitution beta0 in [-1, 1] for sticking impacts: g_t' = -beta0 g_t
  /// (-1: smooth spheres, +1: perfectly rough). The default matches the soft-sphere engine's
  /// Walton friction with K_T0 = 2/7 K1 (measured, see configs/README.md).
  double tangential_restitution = 0.54;
  bool tc_model = true;           ///< TC model against inelastic collapse (docs/model.md §5.5)
  /// t_c = tc_scale x Walton-Braun contact duration of the pair [-], > 0, or +inf (TOML `inf`):
  /// no window; default_tc_scale(tc_rule).
  double tc_scale = default_tc_scale(TcRule::pair);
  TcRule tc_rule = TcRule::pair;  ///< which collisions TC makes elastic
  /// Pair rule: a collision within this fraction of the pair's contact duration (not of t_c: the
  /// guard does not grow with tc_scale) of either ball's last collision with anyone is elastic
  /// and smooth: the guard against collapse in packed clusters [-], in [0, 1].
  /// 0.003: the results converge as the guard shrinks (docs/enduring_contacts.md, "The guard"),
  /// and 0.03 was not converged where the collisions come fast (a planetary mill at 650 rpm).
  double tc_smooth_fraction = 0.003;
  double root_tolerance = 1e-9;   ///< wall-contact root tolerance, relative to the ball radius [-]
  /// The wall hold (docs/enduring_contacts.md), in wall contact durations [-], >= 0; default 1,
  /// 0: off. After a collision with a wall that the TC model changed (a return slower than the
  /// real-impact speed, or the guard) and that follows the ball's last collision with the same
  /// wall (chatter), a ball leaving slower than the speed that keeps it off the wall this long
  /// under the load it feels there (measured: the jar's acceleration, the wall's curvature under
  /// the ball's slide, gravity) is turned, its speed against the wall kept, to leave at that
  /// speed, at most half the real-impact speed (a heavier load makes the chord shorter): chatter
  /// along a wall then has the contact's time scale, not the window's, and is never a real impact.
  double wall_hold = 1.0;
};

struct RunSettings {
  double duration_s = 1.0;  ///< end time of the run [s] (the measuring window ends here)
  double warmup_s = 0.1;    ///< start of the measuring window [s]
  std::uint64_t seed = 1;   ///< placement seed
};

struct Scene {
  std::string source_name;  ///< file the scene came from (for messages and HDF5 attributes)
  VialGeometry vial;
  double frequency_hz = 0.0;                 ///< base frequency f of the motion [Hz]
  /// Period 1/f of the base motion [s]; infinite for a still vial (f = 0).
  double period_s() const { return frequency_hz > 0 ? 1 / frequency_hz : INFINITY; }
  std::vector<TranslationTerm> translation;  ///< sum of harmonic terms
  Precession precession;
  PlanetaryMotion planetary;                 ///< on: translation and precession derived from it
  Swing swing;                               ///< after the translation and precession; off by default
  MixerMotion mixer;                         ///< on: frequency, swing and precession derived from it
  Balls balls;
  Material material;
  double powder_mass_kg = 0.0;               ///< m_p [kg]; 0 = no powder given
  /// [powder] milling_time_min: the milling time the energy dose is given for [s]; 0: not given
  /// (the summary then gives the dose per hour of milling only).
  double milling_time_s = 0.0;
  Vec3 gravity_m_s2{0, 0, -9.81};
  RunSettings run;
  /// [statistics] real_impact_speed_mm_s: the normal approach speed from which a contact is a real
  /// impact (docs/impact_statistics.md) [m/s]; 0 (the default): real_impact_speed_m_s derives it.
  double real_impact_speed_set_m_s = 0.0;
  SoftSphereSettings soft;
  EventDrivenSettings event;
};

/// A bound on the speed of any point of the vial's wall [m/s]: the translation terms' peak
/// speeds A h omega summed, plus the largest angular rate (the precession rate with spin, its
/// rate x sin(tilt) for the wobble) times the wall's farthest point from the centre, plus the
/// swing's peak rate theta0 2 pi f times the wall's farthest point from the pivot axis.
double wall_speed_bound_m_s(const Scene& s);
/// A bound on |c(t)| of the translation alone, its amplitudes summed [m] (the swing's arm reaches
/// that much further than its pivot's distance).
double translation_reach_m(const std::vector<TranslationTerm>& terms);
/// The largest frequency in the jar's motion [Hz]: the translation's harmonics, the swing's f and
/// the precession's rate / 2 pi; 0 for a still jar.
double fastest_motion_hz(const Scene& s);
/// The period of the motion's error blocks [s] (whole periods, docs/impact_statistics.md): 1/f of
/// the translation or swing, else of the precession; 0 for a still jar.
double motion_period_s(const Scene& s);
/// A bound on the jar centre's distance from its place at t = 0, per lab axis [m]: where the
/// event engine's cell grid must reach.
Vec3 centre_reach_m(const Scene& s);
/// The vibration's angular frequency 2 pi f [rad/s]: the translation's, and the locked
/// precession's rate, one expression so the two are the same double.
inline double vibration_rad_s(double frequency_hz) { return 2 * std::numbers::pi * frequency_hz; }
/// The speed scale of the scene's impacts [m/s]: the wall's speed bound, or for a still vial the
/// speed of a fall along the vial's length, sqrt(2 |g| L) (at least that of a 1 mm fall).
double impact_speed_scale_m_s(const Scene& s);
/// Share of impact_speed_scale_m_s from which a contact is a real impact (docs/impact_statistics.md).
inline constexpr double kRealImpactSpeedFraction = 0.01;
/// The normal approach speed from which a contact is a real impact, the same for both engines
/// (docs/impact_statistics.md) [m/s]: the scene's own [statistics] value, else
/// kRealImpactSpeedFraction x impact_speed_scale_m_s.
double real_impact_speed_m_s(const Scene& s);

/// The scene as TOML text in the config's units, every key written out (defaults resolved).
/// Stored in every HDF5 file so a run can be repeated; also a stable key for caching.
std::string scene_to_toml(const Scene& s);

}  // namespace millsim
