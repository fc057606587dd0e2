#include "soft_sphere/soft_engine.hpp"

#include "core/cavity.hpp"
#include "core/contact_scales.hpp"
#include "core/placement.hpp"
#include "core/scene_loader.hpp"
#include "soft_sphere/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace millsim::soft {

std::vector<std::string> SoftSphereEngine::validate(const Scene& scene) {
  std::vector<std::string> warnings;
  const SoftSphereSettings& soft = scene.soft;
  const auto fmt = [](double x) {
    std::ostringstream o;
    o << std::setprecision(17) << x;
    return o.str();
  };
  // Velocity Verlet on the stiffest spring is unstable for omega dt >= 2 (docs/model.md §4.3); we
  // refuse above pi/2 (n < 2 with the default springs: a contact is then barely sampled) and
  // warn above pi/10 (n < 10: the restitution error exceeds a few per cent, see docs/tradeoff).
  const double wdt = soft_stability_omega_dt(scene.material.restitution, soft.steps_per_contact, soft.kt0_over_k1);
  if (wdt > M_PI / 2) {
    const bool tangential = scene.material.restitution * std::sqrt(3.5 * soft.kt0_over_k1) > 1.0;
    throw ConfigError(std::string("soft_sphere.") + (tangential ? "kt0_over_k1" : "steps_per_contact") + " gives omega dt = " +
                      fmt(wdt) + " for the stiffest contact spring (steps_per_contact = " + fmt(soft.steps_per_contact) +
                      ", kt0_over_k1 = " + fmt(soft.kt0_over_k1) +
                      "), beyond what the engine supports (pi/2; velocity Verlet is unstable at 2): " +
                      (tangential ? "use a softer tangential spring or more steps per contact" : "use n >= 10 (40 is the paper's)"));
  }
  if (wdt > M_PI / 10)
    warnings.push_back("soft_sphere.steps_per_contact = " + fmt(soft.steps_per_contact) + " gives omega dt = " + fmt(wdt) +
                       " (fewer than 10 steps per contact): restitution and dissipation will be off by several per cent");
  const double m = scene.balls.ball_mass_kg(), e = scene.material.restitution, r = scene.balls.radius_m;
  const double k1 = scene_k1(scene);
  const double dt = soft_time_step(m, k1, e, soft.steps_per_contact);
  // The clock is step x dt, exact in steps up to 2^53: refuse runs beyond 1e15 steps, which
  // only absurdly stiff balls or long runs reach (a thousand years of compute at 1e-8 s a step).
  if (const double steps = scene.run.duration_s / dt; !(dt > 0) || !(steps < 1e15)) {
    std::ostringstream o;
    o << "soft engine: run.duration_s = " << scene.run.duration_s << " s at a time step of " << dt << " s needs " << steps
      << " steps, beyond the 1e15 the engine's clock resolves; shorten the run, or soften the balls "
         "(material.youngs_modulus_gpa, soft_sphere.stiffness_scale) or use fewer soft_sphere.steps_per_contact";
    throw std::invalid_argument(o.str());
  }
  // Balls so soft that gravity alone presses a resting contact a tenth of a radius deep, or a
  // step longer than a twentieth of the vial's period, are outside what the contact law models.
  const double sag_m = m * scene.gravity_m_s2.norm() / k1, period_s = scene.period_s();
  if (!(sag_m < 0.1 * r) || !(dt < period_s / 20)) {
    std::ostringstream o;
    o << "soft engine: the balls are too soft for this scene (K1 = " << k1 << " N/m): gravity presses a resting contact "
      << sag_m << " m deep (the limit is a tenth of the radius, " << 0.1 * r << " m) and the time step is " << dt
      << " s (the limit is a twentieth of the vial period); raise material.youngs_modulus_gpa or soft_sphere.stiffness_scale";
    throw std::invalid_argument(o.str());
  }
  return warnings;
}

SoftSphereEngine::SoftSphereEngine(const Scene& scene)
    : scene_(scene), motion_(scene), n_(static_cast<std::size_t>(scene.balls.count)) {
  r_ = scene.balls.radius_m;
  m_ = scene.balls.ball_mass_kg();
  inv_m_ = 1.0 / m_;
  inv_inertia_ = 1.0 / scene.balls.inertia_kg_m2();
  R_ = scene.vial.radius_m;
  half_L_ = 0.5 * scene.vial.length_m;
  vial_ = scene.vial;
  rounded_ = rounded_for(vial_, r_);
  rounded_lim_ = rounded_limits(vial_, r_);
  // A ball in the end zones beyond the straight side may touch a rounded rim however far from
  // the caps: the scan lists them all, and the wall stage measures each.
  cap_free_ = rounded_ ? std::fmin(half_L_ - r_, rounded_lim_.core_half_length) : half_L_ - r_;
  gravity_ = scene.gravity_m_s2;
  const double e = scene.material.restitution;
  // One ball size: K1 from the ball radius for ball-ball and ball-wall contacts (docs/model.md §4.2),
  // times the user's stiffness scale (1 = the paper's eq. 3).
  const double k1 = scene_k1(scene);
  normal_ = {k1, stiffness_k2(k1, e)};
  dt_ = soft_time_step(m_, k1, e, scene.soft.steps_per_contact);  // eq. 2, docs/model.md §4.3
  validate(scene);
  tc_ball_ball_ = contact_duration(reduced_mass(m_, m_), k1, e);
  tc_ball_wall_ = contact_duration(m_, k1, e);
  tangential_ = {scene.soft.kt0_over_k1 * k1, scene.material.friction,
                 scene.soft.tangential_model == TangentialModel::walton};
  friction_ = scene.material.friction > 0;
  skin_ = scene.soft.skin_over_diameter * 2 * r_;
  lists_ = PairLists(skin_ / 64);  // a small slack: few pairs listed as within reach, rescanned only when a ball moves beyond it
  cutoff_ = 2 * r_ + skin_;

  const VialState v0 = motion_.at(0.0);
  still_centre_ = v0.centre;
  still_axis_ = v0.axis;
  balls_ = BallState(place_balls(scene, motion_));
  radius_.assign(n_, r_);
  mass_.assign(n_, m_);
  logs_[0].near_wall.resize(n_);
  logs_[0].near_frames.resize(n_);
  part_.split_balls(n_, 1);
  pool_.reserve(4 * n_ + 16);
  rebuild_neighbors();
}

void SoftSphereEngine::number_in_space() {
  const std::span<const std::int32_t> order = neighbors_.order_in_space(balls_.x, cutoff_);  // new slot -> old slot
  lists_.renumber(balls_.renumber(order), n_);  // the old pair list in the new numbers, for the merge
}

void SoftSphereEngine::rebuild_neighbors() {
  number_in_space();
  neighbors_.build(balls_.x, cutoff_);
  lists_.carry_over(neighbors_.pairs(), pool_);
  balls_.x_at_build = balls_.x;
  ++rebuilds_;
  part_.index_pairs(lists_.pairs());
  list_within_reach(0);
}

double SoftSphereEngine::max_disp2_from_build() const {
  return n_ == 0 ? 0.0 : max_displacement2(n_, balls_.x[0].data(), balls_.x_at_build[0].data());
}

void SoftSphereEngine::list_within_reach(double max_disp2) {
  lists_.list_within_reach(balls_.x, 2 * r_, skin_, max_disp2, part_.pair_split(), loop_copy_);
}

Impact SoftSphereEngine::impact_of(const ContactState& c, double t_close, ImpactKind kind, std::int32_t i, std::int32_t j,
                                   std::uint32_t extra_flags) const {
  Impact im = impact_at_touch(c.t_open, kind, i, j, c.contact_body, c.approach);
  set_dissipation(im, normal_dissipated(c.delta_max, normal_) - c.normal_dissipated_at_open, c.tangential_work);
  im.duration_s = t_close - c.t_open;
  im.max_overlap_m = c.max_overlap;
  im.wall_work_J = c.wall_work;
  im.flags = c.flags | extra_flags;
  return im;
}

// One contact for one step, in two halves around the springs' update: normal force, tangential
// spring, the impact's record. Walton-Braun normal law (docs/model.md §4.1), Walton's friction
// (§4.4, update_springs), contact-point velocity g (§4.5). Dissipation per impact is the work
// of the contact force on g (docs/model.md §3): exact hysteresis-loop area for the normal part,
// trapezoid sum for the tangential part.
// The step's common part inline; the opening, once per impact, out of line.
[[gnu::always_inline]] inline double SoftSphereEngine::open_contact(ContactState& c, double delta, const Vec3& n,
                                                                    const Vec3& g, double gn, const Vec3& g_centres,
                                                                    const Vec3& anchor, double along_n, double t) {
  const double delta_max_before = c.delta_max;
  const double N = normal_force(delta, c.delta_max, normal_);
  c.delta = delta;
  if (N > 0 && !c.open) record_opening(c, delta, delta_max_before, n, g, gn, g_centres, anchor, along_n, t);
  return N;
}

// The impact opens: its first-touch quantities (docs/model.md §3), from the contact's largest
// overlap before this step.
void SoftSphereEngine::record_opening(ContactState& c, double delta, double delta_max_before, const Vec3& n, const Vec3& g,
                                      double gn, const Vec3& g_centres, const Vec3& anchor, double along_n, double t) {
  const double dissipated_before = normal_dissipated(delta_max_before, normal_);
  c.open = true;
  c.approach = approach_of(n, g_centres, g);
  // First touch interpolated inside the step from the approach speed.
  const double v_n = gn < 0 ? -gn : 0.0;
  c.t_open = t - (v_n > 0 ? std::fmin(dt_, (delta - normal_.delta0(delta_max_before)) / v_n) : 0.0);
  c.normal_dissipated_at_open = dissipated_before;
  c.tangential_work = 0;
  c.wall_work = 0;
  c.max_overlap = delta;
  c.flags = dissipated_before > 0 ? kImpactReload : 0u;
  c.contact_body = motion_.at(t).to_body(anchor + along_n * n);  // once per impact, not per step
}

template <bool kFriction>
std::int32_t SoftSphereEngine::queue_spring(ContactState& c, const Vec3& n, const Vec3& g, double gn, double N,
                                            TangentialBatch& springs) {
  if constexpr (kFriction) {
    // Updated while the contact presses (N > 0), and once more at N = 0, where the cap mu N
    // zeroes it (docs/model.md §4.4); its slip this step is the tangential part of g dt.
    if (N > 0 || c.spring.force.squaredNorm() > 0)
      return static_cast<std::int32_t>(springs.add(c.spring, n, (g - gn * n) * dt_, N));
  } else {
    (void)c, (void)n, (void)g, (void)gn, (void)N, (void)springs;
  }
  return -1;
}

template <bool kFriction, bool kWallWork>
[[gnu::always_inline]] inline Vec3 SoftSphereEngine::close_contact(const StageLog::Touch& touch, const TangentialBatch& springs,
                                                                   double t, ImpactKind kind, std::int32_t i, std::int32_t j,
                                                                   StageLog& log) {
  ContactState& c = *touch.c;
  Vec3 F = touch.N * touch.n;
  if constexpr (kFriction) {
    if (touch.spring >= 0) {
      c.tangential_work += springs.work(static_cast<std::size_t>(touch.spring));
      F -= c.spring.force;
    }
  }
  if constexpr (kWallWork) {
    // Work of the moving wall on the ball, trapezoid in time (docs/model.md §3 ledger).
    const double dw = 0.5 * (c.force_prev + F).dot(touch.wall_u) * dt_;
    c.wall_work += dw;
    log.wall_work.push_back(dw);
    c.force_prev = F;
  }
  if (c.open) {
    if (touch.delta > c.max_overlap) c.max_overlap = touch.delta;
    if (touch.N == 0) {  // the impact closes where the force returns to zero, interpolated in the step
      const double vs = touch.gn > 0 ? touch.gn : 0.0;
      const double over = normal_.delta0(c.delta_max) - touch.delta;
      log.closed.push_back(impact_of(c, t - (vs > 0 ? std::fmin(dt_, over / vs) : 0.0), kind, i, j, 0));
      c.open = false;
    }
  }
  return F;
}

// The step's stages (velocity Verlet, docs/model.md §4.6), named as Box2D names its solver stages.

// Stage 1: half kicks and drift of balls [begin, end) (kick_and_drift, soft_sphere/integrator);
// returns their largest squared displacement since the neighbour list was built. The second
// half kick of the last step comes first (kPendingKick), with the force and torque it left, then
// this step's first from the same ones: the operations of the two kicks in their order, one
// sweep instead of two. The force and torque are spent then: zeroed, for the pair stage to add
// into. Then the scan of the drifted balls (list_near_wall).
template <bool kFriction, bool kPendingKick>
double SoftSphereEngine::kick_drift(std::size_t begin, std::size_t end, const Vec3& centre, const Vec3& axis,
                                    MemberLog& log) {
  const double h = 0.5 * dt_;
  auto flat = [begin](std::vector<Vec3>& a) { return a[0].data() + 3 * begin; };
  kick_and_drift(3 * (end - begin), flat(balls_.x), flat(balls_.v), flat(balls_.f), flat(balls_.w), flat(balls_.tq), dt_,
                 h * inv_m_, h * inv_inertia_, h * gravity_, kPendingKick, kFriction, loop_copy_);
  return list_near_wall(begin, end, centre, axis, log);
}

// The scan after the drift (scan_drifted, soft_sphere/integrator): the balls with a wall
// contact or closer to a wall than their radius, the only ones the wall stage visits.
double SoftSphereEngine::list_near_wall(std::size_t begin, std::size_t end, const Vec3& centre, const Vec3& axis,
                                        MemberLog& log) {
  const DriftScan scan = scan_drifted(
      end - begin, balls_.x[0].data() + 3 * begin, lists_.watch_build() ? balls_.x_at_build[0].data() + 3 * begin : nullptr,
      lists_.x_at_list()[0].data() + 3 * begin, lists_.slack() * lists_.slack(), &balls_.wall_contact[3 * begin], centre, axis,
      R_ - r_, cap_free_, static_cast<std::int32_t>(begin), log.near_wall.data(), loop_copy_);
  log.near_wall_count = scan.near;
  log.beyond_reach = scan.beyond;
  return scan.max_disp2;
}

// The second half kick alone (half_kick, soft_sphere/integrator: kick_and_drift's pending kick).
void SoftSphereEngine::finish_half_kick() {
  const double h = 0.5 * dt_;
  if (n_ > 0)
    half_kick(3 * n_, balls_.v[0].data(), balls_.f[0].data(), balls_.w[0].data(), balls_.tq[0].data(), h * inv_m_,
              h * inv_inertia_, h * gravity_, friction_);
  half_kick_pending_ = false;
}

// Stage 2: the vial's centre and axis at the new time; wall velocities at mid-step, where the
// ball velocities are.
template <bool kMovingVial>
SoftSphereEngine::VialFrame SoftSphereEngine::vial_frame(double t) const {
  VialFrame f{still_centre_, still_axis_, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  if constexpr (kMovingVial) {
    const VialMotion::AxisFrame af = motion_.axis_frame(t);
    f.centre = af.centre;
    f.axis = af.axis;
    motion_.velocities(t - 0.5 * dt_, f.c_mid, f.u_mid, f.omega_mid);
  }
  return f;
}

// Stage 4a: the ball-ball contacts over pairs [begin, end) of the pairs within reach, their
// first half: pairs_touching (soft_sphere/pair_kernels) lists the pairs that touch or hold a
// contact state, four at a time and without a branch (in a bed, whether a listed pair touches
// is a coin toss), and the loop below opens those. A pair without a contact state that comes
// into contact starts from a fresh state in the log, and one whose contact ends frees its slot
// through the log (StageLog: slots change after the stages).
template <bool kFriction>
void SoftSphereEngine::pair_touches(std::size_t begin, std::size_t end, double t, MemberLog& member) {
  StageLog& log = member.pairs;
  const double contact = 2 * r_;
  const Vec3 no_wall = Vec3::Zero();
  // Unaliased pointers, as in kick_drift (the contact law touches none of these arrays).
  const Vec3* __restrict x = balls_.x.data();
  const Vec3* __restrict v = balls_.v.data();
  const Vec3* __restrict w = balls_.w.data();
  static_assert(sizeof(ContactPair) == 3 * sizeof(std::int32_t) && offsetof(ContactPair, j) == 4,
                "pair_normals reads the pairs' balls with a stride of 3 int32");
  if (begin == end) return;  // no pair within reach (nor, then, any pair's state to point at)
  if (member.touching.size() < end - begin) {  // after a rebuild, if at all
    member.touching.resize(end - begin);
    for (auto* a : {&member.touch_dist, &member.touch_n[0], &member.touch_n[1], &member.touch_n[2]}) a->resize(end - begin);
  }
  const std::size_t count =
      pairs_touching(end - begin, reinterpret_cast<const std::int32_t*>(lists_.reach().data() + begin),
                     &lists_.pairs().data()->state, balls_.x[0].data(), contact, member.touching.data(), loop_copy_);
  // The first pass's distance again, for the touching pairs only (a fraction of the list):
  // cheaper than keeping every pair's offset from the first pass.
  double* const normal[3] = {member.touch_n[0].data(), member.touch_n[1].data(), member.touch_n[2].data()};
  pair_normals(count, member.touching.data(), &lists_.pairs().data()->i, balls_.x[0].data(), member.touch_dist.data(), normal,
               loop_copy_);
  // Each touching pair's slot changes and normal force, its spring queued. The fresh states are
  // addressed until the stages end: room for all is made first.
  log.fresh.reserve(log.fresh.size() + count);
  member.springs.reserve(count);
  for (std::size_t e = 0; e < count; ++e) {
    const auto k = static_cast<std::size_t>(member.touching[e]);
    const ContactPair& p = lists_.pairs()[k];
    const double dist = member.touch_dist[e];
    const Vec3 n(normal[0][e], normal[1][e], normal[2][e]);
    if (p.state < 0) log.changes.push_back({static_cast<std::int32_t>(k), static_cast<std::int32_t>(log.fresh.size())});
    ContactState& c = p.state >= 0 ? pool_[p.state] : log.fresh.emplace_back();
    const Vec3 g_centres = v[p.i] - v[p.j];
    Vec3 g = g_centres;
    if constexpr (kFriction) g -= r_ * (w[p.i] + w[p.j]).cross(n);
    const double delta = contact - dist;
    const double gn = g.dot(n);
    const double N = open_contact(c, delta, n, g, gn, g_centres, x[p.j], 0.5 * dist, t);
    const std::int32_t spring = queue_spring<kFriction>(c, n, g, gn, N, member.springs);
    log.touches.push_back({&c, n, no_wall, N, delta, gn, spring, static_cast<std::int32_t>(k), 0});
    if (delta <= 0) log.changes.push_back({static_cast<std::int32_t>(k), -1});  // a fresh contact has delta > 0
  }
}

// Stage 4c: the springs of both stages' contacts, together (the member's one batch).
template <bool kFriction>
void SoftSphereEngine::spring_updates(MemberLog& member) {
  if constexpr (kFriction) {
    if (member.springs.size() > 0) update_springs(member.springs, tangential_, loop_copy_);
  } else {
    (void)member;
  }
}

// Stage 4d: the ball-ball contacts' second half: forces, torques, impacts closed, in pair order.
template <bool kFriction, bool kSplit>
void SoftSphereEngine::pair_forces(double t, MemberLog& member) {
  StageLog& log = member.pairs;
  Vec3* __restrict f = balls_.f.data();
  Vec3* __restrict tq = balls_.tq.data();
  for (const StageLog::Touch& touch : log.touches) {
    const auto k = static_cast<std::size_t>(touch.a);
    const ContactPair& p = lists_.pairs()[k];
    const Vec3 F =
        close_contact<kFriction, false>(touch, member.springs, t, ImpactKind::ball_ball, first_id(p), second_id(p), log);
    Vec3 torque = Vec3::Zero();
    if constexpr (kFriction) torque = r_ * touch.n.cross(touch.c->spring.force);  // tau = (-r n) x F_t, F_t = -S (docs/model.md §4.4)
    if constexpr (kSplit) {
      const std::int32_t at_i = part_.entry_of[2 * k], at_j = part_.entry_of[2 * k + 1];
      if (at_i >= 0) {
        part_.entry_force[at_i] = F;
        if constexpr (kFriction) part_.entry_torque[at_i] = torque;
      } else {
        f[p.i] += F;
        if constexpr (kFriction) tq[p.i] += torque;
      }
      if (at_j >= 0) {
        part_.entry_force[at_j] = -F;  // f - F is f + (-F), bit for bit
        if constexpr (kFriction) part_.entry_torque[at_j] = torque;
      } else {
        f[p.j] -= F;
        if constexpr (kFriction) tq[p.j] += torque;
      }
    } else {
      f[p.i] += F;
      f[p.j] -= F;
      if constexpr (kFriction) {
        tq[p.i] += torque;
        tq[p.j] += torque;
      }
    }
  }
}

// Stage 4e, with threads: the pair terms of the member's shared balls [begin, end) of
// part_.shared_balls summed in pair order (the order the one-thread pair stage adds them in; the
// other balls' pair forces are in balls_.f already), their entries zero again for the next step.
template <bool kFriction>
void SoftSphereEngine::shared_sums(std::size_t begin, std::size_t end) {
  Vec3* __restrict f = balls_.f.data();
  Vec3* __restrict tq = balls_.tq.data();
  for (std::size_t s = begin; s < end; ++s) {
    Vec3 f_sum = Vec3::Zero(), tq_sum = Vec3::Zero();
    for (std::int32_t e = part_.entry_begin[s]; e < part_.entry_begin[s + 1]; ++e) {
      f_sum += part_.entry_force[e];
      part_.entry_force[e] = Vec3::Zero();
      if constexpr (kFriction) {
        tq_sum += part_.entry_torque[e];
        part_.entry_torque[e] = Vec3::Zero();
      }
    }
    const auto i = static_cast<std::size_t>(part_.shared_balls[s]);
    f[i] = f_sum;
    if constexpr (kFriction) tq[i] = tq_sum;
  }
}

// Stage 4b: the wall contacts (side, cap -a, cap +a) of the balls kick_drift found near a wall
// (MemberLog::near_wall), their first half as pair_touches'.
template <bool kFriction, bool kMovingVial>
void SoftSphereEngine::wall_touches(const VialFrame vial, double t, MemberLog& member) {
  const std::span<const std::int32_t> near_wall(member.near_wall.data(), member.near_wall_count);
  // Unaliased pointers, as in kick_drift (the contact law touches none of these arrays).
  const Vec3* __restrict x = balls_.x.data();
  const Vec3* __restrict v = balls_.v.data();
  const Vec3* __restrict w = balls_.w.data();
  // Each ball's place in the vial and side normal first, in a short loop of their own: the
  // square root and divisions of one ball then overlap with the next ball's, where inside the
  // contact loop below they would wait on each other.
  NearBall* const frames = member.near_frames.data();
  for (std::size_t e = 0; e < near_wall.size(); ++e) {
    const CavityCoords cc = cavity_coords(vial.centre, vial.axis, x[near_wall[e]]);
    frames[e] = {cc, wall_normal(cc, vial.axis, kWallSide)};
  }
  // As pair_touches: normal forces and slot changes, the springs queued.
  StageLog& log = member.walls;
  log.fresh.reserve(log.fresh.size() + 3 * near_wall.size());
  member.springs.reserve(3 * near_wall.size());
  for (std::size_t e = 0; e < near_wall.size(); ++e) {
    const std::int32_t i = near_wall[e];
    std::int32_t* slot = &balls_.wall_contact[3 * static_cast<std::size_t>(i)];
    const CavityCoords& cc = frames[e].cc;
    for (int wall = 0; wall < (rounded_ ? 1 : 3); ++wall) {
      Vec3 n;
      double delta;
      if (rounded_) {
        delta = rounded_overlap(cc, vial.axis, rounded_lim_, n);  // the one smooth surface, slot 0
        if (delta <= 0 && slot[wall] < 0) continue;
      } else {
        delta = wall_depth(cc, r_, R_, half_L_, wall);
        if (delta <= 0 && slot[wall] < 0) continue;
        n = wall == kWallSide ? frames[e].side_normal : wall_normal(cc, vial.axis, wall);  // only where it touches
      }
      const auto where = static_cast<std::int32_t>(-1 - (3 * static_cast<std::int64_t>(i) + wall));
      if (slot[wall] < 0) log.changes.push_back({where, static_cast<std::int32_t>(log.fresh.size())});
      ContactState& c = slot[wall] >= 0 ? pool_[slot[wall]] : log.fresh.emplace_back();
      Vec3 u = Vec3::Zero();
      const double along_n = -(r_ - delta);  // the wall surface point is x + along_n n
      if constexpr (kMovingVial) u = vial.u_mid + vial.omega_mid.cross(x[i] + along_n * n - vial.c_mid);
      const Vec3 g_centres = v[i] - u;
      Vec3 g = g_centres;
      if constexpr (kFriction) g -= r_ * w[i].cross(n);
      const double gn = g.dot(n);
      const double N = open_contact(c, delta, n, g, gn, g_centres, x[i], along_n, t);
      const std::int32_t spring = queue_spring<kFriction>(c, n, g, gn, N, member.springs);
      log.touches.push_back({&c, n, u, N, delta, gn, spring, i, wall});
      if (delta <= 0) log.changes.push_back({where, -1});
    }
  }
}

// Stage 4f: the wall contacts' second half, after the pair sums (shared_sums). The second half
// kick waits for the next kick_drift (or finish_half_kick).
template <bool kFriction, bool kMovingVial>
void SoftSphereEngine::wall_forces(double t, MemberLog& member) {
  StageLog& log = member.walls;
  Vec3* __restrict f = balls_.f.data();
  Vec3* __restrict tq = balls_.tq.data();
  for (const StageLog::Touch& touch : log.touches) {
    const std::int32_t i = touch.a;
    ImpactKind kind;
    std::int32_t wall;
    wall_part(*touch.c, touch.b, kind, wall);
    const Vec3 F = close_contact<kFriction, kMovingVial>(touch, member.springs, t, kind, balls_.id[i], wall, log);
    f[i] += F;
    if constexpr (kFriction) tq[i] += r_ * touch.n.cross(touch.c->spring.force);
  }
}

void SoftSphereEngine::wall_part(const ContactState& c, int wall, ImpactKind& kind, std::int32_t& j) const {
  if (rounded_) {
    // Where it was first touched, the contact point's z in the vial frame (along the axis).
    wall = rounded_wall_part(c.contact_body.z(), rounded_lim_);
  }
  kind = wall == kWallSide ? ImpactKind::ball_side : ImpactKind::ball_cap;
  j = wall;
}

void SoftSphereEngine::apply_logs() {
  auto apply = [&](StageLog& log) {
    for (const StageLog::SlotChange& ch : log.changes) {
      std::int32_t& slot = ch.where >= 0 ? lists_.pairs()[ch.where].state : balls_.wall_contact[-1 - ch.where];
      if (ch.fresh >= 0) {
        slot = pool_.acquire(log.fresh[ch.fresh]);
      } else {
        pool_.release(slot);
        slot = -1;
      }
    }
    for (const Impact& im : log.closed) {
      pending_.push(im);
      dissipated_closed_ += im.dissipated_J;
    }
    for (const double dw : log.wall_work) wall_work_ += dw;
    log.clear();
  };
  for (MemberLog& m : logs_) apply(m.pairs);  // the pair stage's order: all pairs, then all walls
  for (MemberLog& m : logs_) apply(m.walls), m.springs.clear();
}

template <bool kFriction, bool kMovingVial>
void SoftSphereEngine::step() {
  const unsigned members = static_cast<unsigned>(logs_.size());
  const bool split = members > 1;
  const double t = static_cast<double>(step_ + 1) * dt_;  // the step's end, time() after it
  const VialFrame vial = vial_frame<kMovingVial>(t);
  const bool pending = half_kick_pending_;
  auto drift = [&](unsigned k) {
    const std::size_t b = part_.ball_begin(k), e = part_.ball_end(k);
    logs_[k].max_disp2 = pending ? kick_drift<kFriction, true>(b, e, vial.centre, vial.axis, logs_[k])
                                 : kick_drift<kFriction, false>(b, e, vial.centre, vial.axis, logs_[k]);
  };
  team_ ? team_->run(drift) : drift(0);
  half_kick_pending_ = true;
  ++step_;
  double max_disp2 = 0;
  bool beyond_reach = false;
  for (const MemberLog& m : logs_) {
    max_disp2 = m.max_disp2 > max_disp2 ? m.max_disp2 : max_disp2;
    beyond_reach |= m.beyond_reach;
  }
  // A ball beyond its slack may have moved half the skin since the build: measured now, as a
  // scan watching the build would have.
  if (beyond_reach && !lists_.watch_build()) max_disp2 = max_disp2_from_build();
  if (max_disp2 > 0.25 * skin_ * skin_) {  // Stage 3: the neighbour list
    rebuild_neighbors();
    for (unsigned k = 0; k < members; ++k)  // the lists hold slots, which the rebuild renumbered
      list_near_wall(part_.ball_begin(k), part_.ball_end(k), vial.centre, vial.axis, logs_[k]);
  } else if (beyond_reach) {  // a ball left its slack: the pairs within reach listed again
    list_within_reach(max_disp2);
  }
  // Stage 4: the contacts. Each member's touches (its pairs, then its balls' walls), its springs
  // in one batch, its pair forces; then, after the pair sums of the shared balls, its wall forces.
  // A force stage with no touches is not entered (with few balls, most steps).
  auto touches = [&](unsigned k, std::size_t pair_begin, std::size_t pair_end) {
    pair_touches<kFriction>(pair_begin, pair_end, t, logs_[k]);
    wall_touches<kFriction, kMovingVial>(vial, t, logs_[k]);
    spring_updates<kFriction>(logs_[k]);
  };
  if (split) {
    auto pairs = [&](unsigned k) {
      touches(k, lists_.reach_split()[k], lists_.reach_split()[k + 1]);
      if (!logs_[k].pairs.touches.empty()) pair_forces<kFriction, true>(t, logs_[k]);
    };
    team_->run(pairs);
    auto balls = [&](unsigned k) {
      shared_sums<kFriction>(part_.shared_begin(k), part_.shared_end(k));
      if (!logs_[k].walls.touches.empty()) wall_forces<kFriction, kMovingVial>(t, logs_[k]);
    };
    team_->run(balls);
  } else {
    touches(0, 0, lists_.reach().size());
    if (!logs_[0].pairs.touches.empty()) pair_forces<kFriction, false>(t, logs_[0]);
    if (!logs_[0].walls.touches.empty()) wall_forces<kFriction, kMovingVial>(t, logs_[0]);
  }
  for (const MemberLog& m : logs_) pair_contact_steps_ += m.pairs.touches.size(), wall_contact_steps_ += m.walls.touches.size();
  apply_logs();
}

void SoftSphereEngine::set_loop_copy(LoopCopy copy) {
  use_avx2(copy, "soft engine");  // refuses an AVX2 copy this build or CPU does not have
  loop_copy_ = copy;
}

void SoftSphereEngine::set_threads(unsigned threads) {
  if (threads < 1) throw std::invalid_argument("soft engine: threads must be at least 1 (got 0)");
  team_ = threads > 1 ? std::make_unique<WorkerTeam>(threads) : nullptr;
  logs_.assign(threads, MemberLog{});
  for (MemberLog& m : logs_) m.near_wall.resize(n_ / threads + 1), m.near_frames.resize(n_ / threads + 1);
  for (MemberLog& m : logs_)
    for (StageLog* l : {&m.pairs, &m.walls}) {
      l->changes.reserve(64), l->fresh.reserve(64), l->closed.reserve(64), l->wall_work.reserve(n_ / threads + 16);
    }
  part_.split_balls(n_, threads);
  part_.index_pairs(lists_.pairs());
  list_within_reach(max_disp2_from_build());  // each member's share
}

void SoftSphereEngine::check_state(double t) const {
  auto cause = [&] {
    std::ostringstream o;
    o << "a time step too large for this stiffness (dt = " << dt_ << " s, soft_sphere.steps_per_contact = "
      << scene_.soft.steps_per_contact << ")";
    return o.str();
  };
  // Centres must stay inside the cavity (radius 0): a ball's own overlap with a wall is its contact.
  const BallsView b = balls();  // by ball number, so that the message names the ball
  check_balls_inside("soft-sphere", motion_.at(t), vial_, b.position, b.velocity, b.spin, 0.0, 0.0, t, cause);
}

void SoftSphereEngine::advance_to(double t_end, ImpactSink& sink) {
  {
    const ScopedStopwatch watch(wall_time_);  // the steps only, not the guard
    const bool moving = !motion_.is_still();
    while (time() < t_end) {
      if (friction_) {
        if (moving) step<true, true>();
        else step<true, false>();
      } else {
        if (moving) step<false, true>();
        else step<false, false>();
      }
      if (pending_.full()) pending_.flush(sink);
    }
    if (half_kick_pending_) finish_half_kick();
    pending_.flush(sink);
  }
  check_state(time());
}

void SoftSphereEngine::flush_open_impacts(ImpactSink& sink) {
  const double t = time();
  for (const ContactPair& p : lists_.pairs())
    if (p.state >= 0 && pool_[p.state].open)
      pending_.push(impact_of(pool_[p.state], t, ImpactKind::ball_ball, first_id(p), second_id(p), kImpactOpenAtEnd));
  for (std::size_t i = 0; i < n_; ++i)
    for (int w = 0; w < 3; ++w) {
      const std::int32_t s = balls_.wall_contact[3 * i + w];
      if (s >= 0 && pool_[s].open) {
        ImpactKind kind;
        std::int32_t wall;
        wall_part(pool_[s], w, kind, wall);
        pending_.push(impact_of(pool_[s], t, kind, balls_.id[i], wall, kImpactOpenAtEnd));
      }
    }
  pending_.flush(sink);
}

// Checkpoint. Besides the balls, the contact pool is saved slot for slot with its
// free list and the pair list in its order: the order of contacts fixes the order of the force
// sums, and a resumed run must add them in the same order to stay bit-identical.
void SoftSphereEngine::save_state(StateWriter& out) const {
  out.tag(kModelTag);
  out.put(step_);
  out.put(rebuilds_);
  out.put(pair_contact_steps_), out.put(wall_contact_steps_);
  for (double x : {wall_work_, dissipated_closed_, wall_time_}) out.put(x);
  for (const auto* a : {&balls_.x, &balls_.v, &balls_.w, &balls_.f, &balls_.tq, &balls_.x_at_build}) out.put(*a);
  out.put(balls_.id);
  out.put(lists_.pairs());
  out.put(balls_.wall_contact);
  pool_.save(out);
}

void SoftSphereEngine::load_state(StateReader& in) {
  if (!pending_.empty()) throw std::logic_error("soft engine: load_state with impacts pending");
  half_kick_pending_ = false;  // advance_to leaves none, and a checkpoint is taken between its calls
  in.tag(kModelTag);
  in.get(step_);
  in.get(rebuilds_);
  in.get(pair_contact_steps_), in.get(wall_contact_steps_);
  for (double* x : {&wall_work_, &dissipated_closed_, &wall_time_}) in.get(*x);
  for (auto* a : {&balls_.x, &balls_.v, &balls_.w, &balls_.f, &balls_.tq, &balls_.x_at_build}) in.get_sized(*a, n_, "a ball array");
  in.get_sized(balls_.id, n_, "the ball numbers");
  std::vector<char> seen(n_, 0);
  for (std::int32_t b : balls_.id) {
    if (b < 0 || static_cast<std::size_t>(b) >= n_ || seen[b])
      throw std::runtime_error("checkpoint state: the soft-sphere ball numbers are not a permutation (damaged file)");
    seen[b] = 1;
  }
  in.get(lists_.pairs());
  in.get_sized(balls_.wall_contact, 3 * n_, "the wall contacts");
  pool_.load(in);
  auto bad = [&](std::int32_t s) { return !pool_.valid_reference(s); };
  for (const ContactPair& p : lists_.pairs())
    if (p.i < 0 || p.j <= p.i || static_cast<std::size_t>(p.j) >= n_ || bad(p.state))
      throw std::runtime_error("checkpoint state: a soft-sphere contact pair is out of range (damaged file)");
  for (std::int32_t s : balls_.wall_contact)
    if (bad(s)) throw std::runtime_error("checkpoint state: a soft-sphere wall contact is out of range (damaged file)");
  part_.index_pairs(lists_.pairs());  // the loaded pair list's blocks of terms (with threads)
  // The pairs within reach are not in the checkpoint: listed for the positions now, they give
  // the same touching pairs as the run without a break did.
  lists_.enter();
  list_within_reach(max_disp2_from_build());
}

BallsView SoftSphereEngine::balls() const {
  balls_.by_number(view_x_, view_v_, view_w_);
  return {view_x_, view_v_, view_w_, radius_, mass_};
}

EnergyLedger SoftSphereEngine::ledger() const {
  EnergyLedger l;
  add_ball_energies(l, balls_.x, balls_.v, balls_.w, m_, scene_.balls.inertia_kg_m2(), gravity_);
  l.wall_work_J = wall_work_;
  l.dissipated_J = dissipated_closed_;
  for (const ContactState& c : pool_.slots()) {
    if (!c.live) continue;
    const double stored_t = friction_ ? tangential_stored(c.spring, tangential_) : 0.0;
    l.stored_J += normal_stored(c.delta, c.delta_max, normal_) + stored_t;
    if (c.open)
      l.dissipated_J += normal_dissipated(c.delta_max, normal_) - c.normal_dissipated_at_open + c.tangential_work - stored_t;
  }
  return l;
}

EngineCounters SoftSphereEngine::counters() const {
  EngineCounters c;
  c.steps = step_;
  c.wall_time_s = wall_time_;
  c.extra = {{"neighbor_rebuilds", static_cast<double>(rebuilds_)},
             {"neighbor_pairs", static_cast<double>(lists_.pairs().size())},
             {"contact_pool_size", static_cast<double>(pool_.size())},
             {"ball_ball_contact_steps", static_cast<double>(pair_contact_steps_)},
             {"wall_contact_steps", static_cast<double>(wall_contact_steps_)}};
  return c;
}

std::vector<std::pair<std::string, double>> SoftSphereEngine::numerical_settings() const {
  return {{"dt_s", dt_},
          {"steps_per_contact", scene_.soft.steps_per_contact},
          {"stiffness_scale", scene_.soft.stiffness_scale},
          {"k1_N_m", normal_.k1()},
          {"k2_N_m", normal_.k2()},
          {"kt0_N_m", tangential_.kt0},
          {"tangential_model_walton", tangential_.walton ? 1.0 : 0.0},
          {"contact_time_ball_ball_s", tc_ball_ball_},
          {"contact_time_ball_wall_s", tc_ball_wall_},
          {"steps_per_ball_ball_contact", tc_ball_ball_ / dt_},
          {"neighbor_skin_m", skin_},
          {"cell_grid", neighbors_.uses_grid(n_) ? 1.0 : 0.0}};
}

}  // namespace millsim::soft
