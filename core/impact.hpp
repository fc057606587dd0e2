#pragma once
// The impact record, DESIGN §3: one per collision (not per contact step).
#include <cmath>
#include <cstdint>
#include <span>

namespace millsim {

enum class ImpactKind : std::int8_t { ball_ball = 0, ball_side = 1, ball_cap = 2 };

enum ImpactFlag : std::uint32_t {
  kImpactOpenAtEnd = 1u,     ///< still in contact when the run ended: dissipation is partial
  kImpactReload = 2u,        ///< soft: re-loading of a contact that had not separated (delta0 > 0 kept)
  kImpactTcElastic = 4u,     ///< event-driven: made elastic by the TC model (DESIGN §5.5); pair rule: friction still acts
};

struct Impact {
  double t = 0;                        ///< start time (first touch) [s]
  double dissipated_J = 0;             ///< normal + tangential [J]
  double dissipated_normal_J = 0;      ///< [J]
  double dissipated_tangential_J = 0;  ///< [J]
  double impact_angle_deg = 0;         ///< angle of relative velocity to the normal at first touch, [0, 90]
  double v_n = 0;                      ///< normal approach speed at first touch [m/s], >= 0
  double v_t = 0;                      ///< tangential relative speed at first touch [m/s]
  double duration_s = 0;               ///< force-contact duration (0 for hard spheres) [s]
  double max_overlap_m = 0;            ///< largest overlap during the impact (soft) [m]
  double wall_work_J = 0;              ///< work of the wall on the ball during the impact [J]
  /// Contact point at first touch in the vial's body frame (origin at the vial centre, z along
  /// its axis; DESIGN §2's Q(t)^T (p - c(t))) [m]: where on the vial, or in it, the impact was.
  double contact_x_m = 0, contact_y_m = 0, contact_z_m = 0;
  std::int32_t i = 0;                  ///< ball id
  std::int32_t j = 0;                  ///< partner ball id, or wall id (0 side, 1 cap -a, 2 cap +a)
  std::uint32_t flags = 0;             ///< ImpactFlag bits
  ImpactKind kind = ImpactKind::ball_ball;
};

/// Head-on: impact angle below 30 degrees (the paper, DESIGN §3).
inline constexpr double kHeadOnMaxAngleDeg = 30.0;
inline bool is_head_on(const Impact& im) { return im.impact_angle_deg < kHeadOnMaxAngleDeg; }

/// Impact angle (DESIGN §3): between the relative velocity and the contact normal, from the
/// tangential speed and the normal component; 0 head-on, 90 grazing [deg].
inline double impact_angle_deg(double v_t, double v_normal) {
  return std::atan2(v_t, std::fabs(v_normal)) * (180.0 / 3.14159265358979323846);
}

/// Receives impacts in batches (one virtual call per batch, not per impact).
class ImpactSink {
 public:
  virtual ~ImpactSink() = default;
  virtual void consume(std::span<const Impact> impacts) = 0;
};

}  // namespace millsim
