#pragma once
// The TC model's rule for enduring contacts (docs/model.md §5.5, §5.6; docs/enduring_contacts.md):
// the pair memory and the decision, pure, so that a unit test can call them with numbers. The
// engine only gathers the times and applies what the rule returns.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace millsim::event {

/// What the TC model does to a collision: nothing (an impact: e, mu, beta0 as given); elastic
/// (the same contact going on: e = 1, and Walton's tangential spring gives back what it stored,
/// so a sticking contact is tangentially elastic too, beta = +1, while sliding still dissipates
/// mu |J_n| of slip); or elastic and smooth (the collapse guard: e = 1, mu = 0).
enum class TcChange : std::uint8_t { none, elastic, elastic_smooth };

/// The last kPairMemory partners a ball met (ball j >= 0, wall w as -1 - w) and when. Least
/// recently used out: a partner met again keeps its slot with the new time, and a new partner
/// takes the slot met longest ago, so a wall a ball rides is never forgotten while it keeps
/// meeting it, however many balls pass by. A bed ball touches up to 12 neighbours and a wall or
/// two, so 16 keep every partner of an enduring cluster.
inline constexpr int kPairMemory = 16;
struct PairMemory {
  static constexpr double kNeverMet = -std::numeric_limits<double>::infinity();
  std::array<std::int32_t, kPairMemory> partner;
  std::array<double, kPairMemory> t;
  PairMemory() { partner.fill(std::numeric_limits<std::int32_t>::min()), t.fill(kNeverMet); }
  /// When this ball last met `who`, or -inf; nothing changes.
  double last(std::int32_t who) const {
    for (int k = 0; k < kPairMemory; ++k)
      if (partner[k] == who) return t[k];
    return kNeverMet;
  }
  /// Remember meeting `who` at `when` (its own slot, else the least recently used one, the first
  /// of equal times), and return when this ball last met it before, or -inf.
  double meet(std::int32_t who, double when) {
    int oldest = 0;
    for (int k = 0; k < kPairMemory; ++k) {
      if (partner[k] == who) {
        const double before = t[k];
        t[k] = when;
        return before;
      }
      if (t[k] < t[oldest]) oldest = k;
    }
    partner[oldest] = who, t[oldest] = when;
    return kNeverMet;
  }
};

/// Balls a and b meet at `when`: both memories remember it, and the pair's last meeting before is
/// the later of the two (either ball may have forgotten it first, the one with more partners).
/// The same whichever ball is named first, so the rule does not depend on which owns the event.
inline double meet_pair(PairMemory& a, std::int32_t a_id, PairMemory& b, std::int32_t b_id, double when) {
  const double from_a = a.meet(b_id, when), from_b = b.meet(a_id, when);
  return from_a > from_b ? from_a : from_b;
}

/// What the rule is given about one collision, in seconds.
struct TcInputs {
  double since_pair;  ///< since this pair (or ball and wall) last met; +inf if never (or forgotten)
  double since_any;   ///< since either ball's last collision with anyone
  double window_s;    ///< t_c = tc_scale x the pair's contact duration; 0: TC off; +inf: no window
  double guard_s;     ///< tc_smooth_fraction x the pair's contact duration
  double approach_m_s = 0;  ///< the centres' normal approach speed [m/s]
  /// The scene's real-impact speed v_real (real_impact_speed_m_s, core/scene.hpp) [m/s]: a return
  /// at least this fast is a real impact, not the contact going on. +inf: any return within the
  /// window is the contact going on.
  double real_impact_m_s = std::numeric_limits<double>::infinity();
};

/// The pair rule (docs/model.md §5.6). Symmetric in the pair: it reads only the pair's own last
/// meeting (meet_pair) and both balls' last collisions, whichever ball owns the event.
/// 1. Guard: within guard_s of either ball's last collision: elastic and smooth. A cluster whose
///    collisions come that fast cannot lose energy through them, so it cannot collapse. The guard
///    is a fraction of the contact duration, so a longer window does not widen it.
/// 2. Enduring contact: a return slower than v_real is the contact going on, elastic. With no
///    window (window_s = +inf, the default) that is all; a finite window asks besides that the
///    same pair met within it.
/// 3. Else an impact, a return at v_real or faster included: a real impact (is_real_impact,
///    core/impact.hpp) is always an impact, with e, mu and beta0, so the chatter the window keeps
///    elastic stays below v_real at every window and the collision rate does not grow with it.
///    A ball whose fast returns drain its normal speed while it skims a wall is kept from
///    collapse by the wall hold (EventDrivenSettings::wall_hold).
inline TcChange pair_rule(const TcInputs& in) {
  if (!(in.window_s > 0)) return TcChange::none;
  if (in.since_any < in.guard_s) return TcChange::elastic_smooth;
  const bool within = std::isinf(in.window_s) || in.since_pair < in.window_s;
  return within && in.approach_m_s < in.real_impact_m_s ? TcChange::elastic : TcChange::none;
}

/// The first rule shipped (tc_rule = "ball"): elastic and smooth if either ball collided with
/// anyone within the window.
inline TcChange ball_rule(const TcInputs& in) {
  return in.window_s > 0 && in.since_any < in.window_s ? TcChange::elastic_smooth : TcChange::none;
}

}  // namespace millsim::event
