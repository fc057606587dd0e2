#pragma once
// The impact record, docs/model.md §3: one per collision (not per contact step).
#include <cmath>
#include <cstdint>
#include <span>

namespace millsim {

enum class ImpactKind : std::int8_t { ball_ball = 0, ball_side = 1, ball_cap = 2 };

enum ImpactFlag : std::uint32_t {
  kImpactOpenAtEnd = 1u,     ///< still in contact when the run ended: dissipation is partial
  kImpactReload = 2u,        ///< soft: re-loading of a contact that had not separated (delta0 > 0 kept)
  kImpactTcElastic = 4u,     ///< event-driven: made elastic by the TC model (docs/model.md §5.5); pair rule: friction still acts
};

/// One impact: the fields of core/impact_fields.inl, in its order.
struct Impact {
#define MILLSIM_IMPACT_FIELD(type, name, storage, unit, meaning) type name{};
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
};

/// A field of the impact record, for tables generated from impact_fields.inl (the README's,
/// the HDF5 type's).
struct ImpactFieldInfo {
  const char* name;
  const char* storage;  ///< real, int32, uint32 or kind
  const char* unit;     ///< "" for ids, bits and the enum
  const char* meaning;
};
inline constexpr ImpactFieldInfo kImpactFields[] = {
#define MILLSIM_IMPACT_FIELD(type, name, storage, unit, meaning) {#name, #storage, unit, meaning},
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
};

/// A real impact (docs/model.md §3, docs/impact_statistics.md): two surfaces approaching at a normal
/// speed of at least `real_speed_m_s` (real_impact_speed_m_s of the scene, core/scene.hpp). Slower
/// touches are the contacts of balls that ride together: a soft contact breathing under its load,
/// the hard-sphere chatter that stands for it. Their energy counts in E_d, but not in the collision
/// frequency, the spectra or the per-impact averages. One definition for both engines, by the
/// approach alone, so that neither engine's numerical window (the soft step, the event engine's
/// t_c) decides what is counted. The flags (kImpactReload, kImpactTcElastic) say how each engine
/// treated the contact; they are reported, not used here.
inline bool is_real_impact(const Impact& im, double real_speed_m_s) { return im.v_n_m_s >= real_speed_m_s; }

/// Head-on: impact angle below 30 degrees (the paper, docs/model.md §3).
inline constexpr double kHeadOnMaxAngleDeg = 30.0;
inline bool is_head_on(const Impact& im) { return im.impact_angle_deg < kHeadOnMaxAngleDeg; }

/// Impact angle (docs/model.md §3): between the relative velocity and the contact normal, from the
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
