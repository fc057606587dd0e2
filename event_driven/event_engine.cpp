#include "event_driven/event_engine.hpp"

#include "core/cavity.hpp"
#include "core/contact_scales.hpp"
#include "core/placement.hpp"
#include "event_driven/collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace millsim::event {

namespace {
constexpr std::size_t kGridMinBalls = 32;  // below: all-pairs prediction, no cells
/// Inelastic-collapse guard (docs/model.md §5.5): a ball with this many collisions in a row, each
/// within kCollapseGapOverContact contact durations of the previous one (and of a tenth of the
/// TC window when TC is on), is resting on or riding a wall by infinitely many impacts, frozen
/// or crawling: a collapse the run cannot leave. TC-on chatter keeps its gaps near t_c.
constexpr std::uint32_t kCollapseCollisions = 100000;
constexpr double kCollapseGapOverContact = 0.01;
/// The impact record of an instantaneous collision (docs/model.md §3): duration 0, the approach from
/// the relative velocities before the impact.
Impact impact_record(const CollisionResult& c, const Approach& a, double t, ImpactKind kind, std::uint32_t i, std::int32_t j,
                     bool tc, double wall_work, const Vec3& contact_body) {
  Impact im = impact_at_touch(t, kind, static_cast<std::int32_t>(i), j, contact_body, a);
  set_dissipation(im, c.dissipated_normal_J, c.dissipated_tangential_J);
  im.wall_work_J = wall_work;
  im.flags = tc ? kImpactTcElastic : 0u;
  return im;
}

}  // namespace

std::vector<std::string> EventDrivenEngine::validate(const Scene& scene) {
  const double m = scene.balls.ball_mass_kg(), e = scene.material.restitution;
  const double k1 = scene_k1(scene);  // the soft engine's K1, stiffness scale included
  // Hard spheres stand for impacts far shorter than the vial's motion. Balls so soft that a wall
  // contact lasts a twentieth of the period are refused, as the soft engine refuses such a step;
  // their TC window would also make most impacts elastic (docs/model.md §5.5), and E_d a TC artefact.
  const double period_s = scene.period_s(), wall_contact_s = contact_duration(m, k1, e);
  if (!(wall_contact_s < period_s / 20) || !std::isfinite(wall_contact_s)) {
    std::ostringstream o;
    o << "event engine: the balls are too soft for this scene (K1 = " << k1 << " N/m): a wall contact lasts "
      << wall_contact_s << " s, and hard spheres need it well under the vial period (the limit is a twentieth, "
      << period_s / 20 << " s); raise material.youngs_modulus_gpa or soft_sphere.stiffness_scale (the event engine takes the soft engine's K1)";
    throw std::invalid_argument(o.str());
  }
  return {};
}

EventDrivenEngine::EventDrivenEngine(const Scene& scene)
    : scene_(scene),
      n_(static_cast<std::uint32_t>(scene.balls.count)),
      walls_(scene, n_, scene.balls.radius_m, scene.gravity_m_s2) {
  r_ = scene.balls.radius_m;
  m_ = scene.balls.ball_mass_kg();
  inv_m_ = 1.0 / m_;
  inv_inertia_ = 1.0 / scene.balls.inertia_kg_m2();
  g_ = scene.gravity_m_s2;
  const double e = scene.material.restitution;
  const double k1 = scene_k1(scene);  // the soft engine's K1, stiffness scale included
  validate(scene);
  const double wall_contact_s = contact_duration(m_, k1, e);
  // TC model (docs/model.md §5.5): t_c = the Walton-Braun contact duration of the pair (§4.3).
  contact_ball_ball_ = contact_duration(reduced_mass(m_, m_), k1, e);
  contact_ball_wall_ = wall_contact_s;
  const double tc = scene.event.tc_model ? scene.event.tc_scale : 0.0;
  tc_ball_ball_ = tc * contact_ball_ball_;
  tc_ball_wall_ = tc * wall_contact_s;
  hold_s_ = scene.event.tc_model ? scene.event.wall_hold * wall_contact_s : 0.0;
  real_impact_m_s_ = real_impact_speed_m_s(scene);
  collapse_gap_s_ = kCollapseGapOverContact * contact_ball_ball_;
  if (tc_ball_ball_ > 0) collapse_gap_s_ = std::min(collapse_gap_s_, 0.1 * tc_ball_ball_);
  friction_ = scene.material.friction > 0;
  BallSetup setup = place_balls(scene, walls_.motion());
  hot_.resize(n_);
  for (std::uint32_t i = 0; i < n_; ++i) hot_[i] = {setup.position[i], setup.velocity[i], 0.0, 0};
  w_ = std::move(setup.spin);
  if (!friction_) std::fill(w_.begin(), w_.end(), Vec3::Zero());  // spin plays no part without friction
  t_last_collision_.assign(n_, -kNever);
  last_partner_.assign(n_, std::numeric_limits<std::int32_t>::min());
  tc_rule_ = scene.event.tc_rule;
  tc_smooth_fraction_ = scene.event.tc_smooth_fraction;
  // The pair memory serves a finite window only: with none, no return needs its pair's last meeting.
  if (tc_rule_ == TcRule::pair && std::isfinite(tc_ball_ball_) && tc_ball_ball_ > 0) pair_memory_.assign(n_, PairMemory{});
  rapid_.assign(n_, 0);
  radius_.assign(n_, r_);
  mass_.assign(n_, m_);

  use_cells_ = n_ >= kGridMinBalls;
  if (use_cells_) {
    grid_ = CellGrid(scene, r_, n_);
    for (std::uint32_t i = 0; i < n_; ++i) grid_.link(i, grid_.cell_of_point(hot_[i].x0));
  }
  candidates_.resize(std::size_t{n_} * kListCapacity);
  list_size_.assign(n_, 0);
  list_incomplete_.assign(n_, 0);
  if (use_cells_) cell_exit_.resize(n_), near_.resize(grid_.max_near());
  meetings_.resize(use_cells_ ? grid_.max_near() : n_, Meeting{{0, 0, 0}, 0});
  scheduler_.reset(n_);
  for (std::uint32_t i = 0; i < n_; ++i) predict(i, 0.0, Rescan::all);
}

void EventDrivenEngine::stream(std::uint32_t i, double t) {
  HotBall& b = hot_[i];
  b.x0 = b.position(t, g_);
  b.v0 = b.velocity(t, g_);
  b.t0 = t;
}

void EventDrivenEngine::predict(std::uint32_t i, double t_now, Rescan scan, int cell_code) {
  const BallArc arc{hot_[i].x0, hot_[i].v0, hot_[i].t0};
  Event best{kNever, i, EventType::none, -1, 0};
  predict_pairs(i, t_now, scan, cell_code, arc, best);
  if (use_cells_ && cell_exit_[i].t < best.t)
    best = {cell_exit_[i].t, i, EventType::cell, static_cast<std::int32_t>(cell_exit_[i].code), 0};
  predict_walls(i, t_now, arc, best);
  scheduler_.push(best);
}

void EventDrivenEngine::predict_pairs(std::uint32_t i, double t_now, Rescan scan, int cell_code, const BallArc& arc, Event& best) {
  Candidate* const list = candidates_.data() + std::size_t{i} * kListCapacity;
  std::uint32_t& size = list_size_[i];
  if (list_incomplete_[i]) scan = Rescan::all;  // contacts were left out: find them again
  // The earliest live contact in the list (the first of equal times). What this call scans is
  // live; contacts kept from before whose partner has moved on since are dropped.
  auto take = [&](const Candidate& c) {
    if (c.t < best.t) best = {c.t, i, EventType::ball_ball, static_cast<std::int32_t>(c.partner), c.partner_count};
  };
  if (scan == Rescan::all) {
    size = 0;
    list_incomplete_[i] = 0;
  } else {
    std::uint32_t kept = 0;
    for (std::uint32_t k = 0; k < size; ++k) {
      const Candidate c = list[k];
      if (hot_[static_cast<std::size_t>(c.partner)].count != c.partner_count) continue;
      take(c);
      list[kept++] = c;
    }
    size = kept;
  }
  if (scan == Rescan::none) return;
  const Vec3 x = arc.position(t_now, g_), v = arc.velocity(t_now, g_);
  const double sigma = 2 * r_;
  // The balls to time, gathered first (all of them without cells), then timed in their order
  // (cell by cell, each cell's list in order: that order breaks exact ties).
  std::uint32_t* const near = near_.data();
  std::uint32_t count = n_;
  if (use_cells_) count = scan == Rescan::all ? grid_.gather_near(i, near) : grid_.gather_newly_near(i, cell_code, near);
  // Two passes: whether a neighbour approaches on a
  // path that reaches contact is a coin toss, so the first pass keeps those that do by
  // counting, without a branch; the second times only them, in the same order.
  const HotBall* __restrict const hot = hot_.data();
  const std::uint32_t met = meeting_balls(count, use_cells_ ? near : nullptr, hot, t_now, x, v, g_, sigma, meetings_.data());
  const Meeting* __restrict const meets = meetings_.data();
  for (std::uint32_t k = 0; k < met; ++k) {
    const std::uint32_t j = meets[k].ball;
    const Candidate c{t_now + meets[k].approach.time(), hot[j].count, static_cast<std::int64_t>(j)};
    take(c);
    if (size < kListCapacity) list[size++] = c;
    else list_incomplete_[i] = 1, ++list_overflows_;
  }
  if (use_cells_) predict_cell_exit(i, t_now, x, v);
}

void EventDrivenEngine::predict_cell_exit(std::uint32_t i, double t_now, const Vec3& x, const Vec3& v) {
  const Vec3 lo = grid_.cell_lo(grid_.cell_of(i)), hi = lo + Vec3::Constant(grid_.cell_size());
  int axis = 0, dir = 1;
  const double s = cell_exit_time(x, v, g_, lo, hi, axis, dir);
  cell_exit_[i] = {t_now + s, axis * 2 + (dir > 0 ? 1 : 0)};
}

void EventDrivenEngine::predict_walls(std::uint32_t i, double t_now, const BallArc& arc, Event& best) {
  const WallNext w = walls_.next(i, hot_[i].count, t_now, arc, best.t);
  if (w.t < best.t) best = {w.t, i, w.wall >= 0 ? EventType::wall : EventType::recheck, w.wall, 0};
}

void EventDrivenEngine::record(const Impact& im, ImpactSink& sink) {
  pending_.push(im);
  dissipated_ += im.dissipated_J;
  if (pending_.full()) pending_.flush(sink);
}

TcChange EventDrivenEngine::tc_change(std::uint32_t i, std::int32_t partner, double t, double approach_m_s) {
  const bool ball = partner >= 0;
  const double other_last = ball ? t_last_collision_[static_cast<std::size_t>(partner)] : -kNever;
  const double contact_s = ball ? contact_ball_ball_ : contact_ball_wall_;
  TcInputs in{kNever, std::min(t - t_last_collision_[i], t - other_last), ball ? tc_ball_ball_ : tc_ball_wall_,
              tc_smooth_fraction_ * contact_s};
  if (tc_rule_ == TcRule::ball) return ball_rule(in);
  if (pair_windowed()) {
    const double met = ball ? meet_pair(pair_memory_[i], static_cast<std::int32_t>(i),
                                        pair_memory_[static_cast<std::size_t>(partner)], partner, t)
                           : pair_memory_[i].meet(partner, t);
    in.since_pair = t - met;
  }
  in.approach_m_s = approach_m_s;
  in.real_impact_m_s = real_impact_m_s_;
  return pair_rule(in);
}

CollisionResult EventDrivenEngine::tc_collide(CollisionInput in, TcChange tc) {
  if (tc == TcChange::none) return collide(in);
  // TC (docs/model.md §5.5): the ball rule makes the collision elastic and smooth; the pair rule only
  // elastic in its normal part (Walton-Braun reloading along K2 restores what it stored), and
  // friction acts, so a sliding ball comes to roll (docs/model.md §5.6).
  const CollisionResult would = collide(in);
  in.restitution = 1.0;
  in.beta0 = 1.0;  // the tangential spring of a contact going on gives back what it stored; sliding still dissipates
  if (tc == TcChange::elastic_smooth) in.friction = 0.0;
  const CollisionResult c = collide(in);
  tc_undissipated_ += (would.dissipated_normal_J + would.dissipated_tangential_J) -
                      (c.dissipated_normal_J + c.dissipated_tangential_J);
  ++tc_elastic_;
  return c;
}

void EventDrivenEngine::collide_balls(std::uint32_t i, std::uint32_t j, double t) {
  stream(i, t);
  stream(j, t);
  const Vec3 n = (hot_[i].x0 - hot_[j].x0).normalized();
  const Vec3 g_centres = hot_[i].v0 - hot_[j].v0;
  Vec3 g = g_centres;
  if (friction_) g -= r_ * (w_[i] + w_[j]).cross(n);
  const Approach approach = approach_of(n, g_centres, g);
  CollisionInput in{n, g, inv_m_, inv_m_, r_, r_, inv_inertia_, inv_inertia_, scene_.material.restitution,
                    scene_.material.friction, scene_.event.tangential_restitution};
  const TcChange tc = tc_change(i, static_cast<std::int32_t>(j), t, -approach.g_n);
  count_rapid(i, t, static_cast<std::int32_t>(j));
  count_rapid(j, t, static_cast<std::int32_t>(i));
  const CollisionResult c = tc_collide(in, tc);
  hot_[i].v0 += c.dv_i;
  hot_[j].v0 += c.dv_j;
  if (friction_) w_[i] += c.dw_i, w_[j] += c.dw_j;
  ++hot_[i].count;
  ++hot_[j].count;
  t_last_collision_[i] = t_last_collision_[j] = t;
  last_partner_[i] = static_cast<std::int32_t>(j), last_partner_[j] = static_cast<std::int32_t>(i);
  ++collisions_;
  record(impact_record(c, approach, t, ImpactKind::ball_ball, i, static_cast<std::int32_t>(j), tc != TcChange::none, 0.0,
                       walls_.to_body(hot_[j].x0 + r_ * n, t)),
         *sink_);
}

void EventDrivenEngine::collide_wall(std::uint32_t i, int wall, double t) {
  stream(i, t);
  const WallTouch touch = walls_.touch(hot_[i].x0, wall, t);
  const Vec3& n = touch.n;
  const Vec3& p = touch.point;
  const Vec3& u = touch.wall_velocity;
  const Vec3 g_centres = hot_[i].v0 - u;
  Vec3 g = g_centres;
  if (friction_) g -= r_ * w_[i].cross(n);
  const Approach approach = approach_of(n, g_centres, g);
  CollisionInput in{n, g, inv_m_, 0.0, r_, 0.0, inv_inertia_, 0.0, scene_.material.restitution,
                    scene_.material.friction, scene_.event.tangential_restitution};
  const TcChange tc = tc_change(i, -1 - wall, t, -approach.g_n);
  count_rapid(i, t, -1 - wall);
  CollisionResult c = tc_collide(in, tc);
  if (hold_s_ > 0 && tc != TcChange::none && last_partner_[i] == -1 - wall) {
    // The wall hold (docs/enduring_contacts.md), for chatter only: a collision the TC rule changed
    // whose ball last collided with this same wall (a ball arriving from a flight or from another
    // ball is not held). Leave at least at the speed that keeps the ball off the wall for hold_s_
    // under the load it feels here and now. The load is measured, not bounded: a flight of
    // hold_s_ along the wall (its normal speed 0) ends through it by a_n hold_s_^2 / 2, a_n the
    // wall's acceleration towards the ball, its curvature under the ball's slide and gravity
    // together; leaving at a_n hold_s_ / 2 brings it back after hold_s_,
    // at most at half the real-impact speed (hold_departure_speed: sooner under a heavier load).
    // The turn keeps the ball's speed against the wall; its impulse's work J.u is the wall's.
    const Vec3 g_out = g_centres + c.dv_i;
    const Vec3 slide = g_out - g_out.dot(n) * n;
    const Vec3 x_end = hot_[i].x0 + (u + slide) * hold_s_ + (0.5 * hold_s_ * hold_s_) * g_;
    const double v_min = hold_departure_speed(walls_.overlap(x_end, wall, t + hold_s_), hold_s_, real_impact_m_s_);
    const Vec3 turn = hold_departure(g_out, n, v_min) - g_out;
    if (turn.squaredNorm() > 0) {
      c.dv_i += turn;
      c.impulse += m_ * turn;
      ++wall_holds_;
    }
  }
  hot_[i].v0 += c.dv_i;
  if (friction_) w_[i] += c.dw_i;
  ++hot_[i].count;
  t_last_collision_[i] = t;
  last_partner_[i] = -1 - wall;
  ++collisions_;
  const double work = c.impulse.dot(u);  // the wall's work J.u (docs/model.md §5.1)
  wall_work_ += work;
  record(impact_record(c, approach, t, touch.part == kWallSide ? ImpactKind::ball_side : ImpactKind::ball_cap, i, touch.part,
                       tc != TcChange::none, work,
                       walls_.to_body(p, t)),
         *sink_);
}

void EventDrivenEngine::advance_to(double t_end, ImpactSink& sink) {
  advance_events(t_end, sink);
  // Guard: every ball finite and inside the cavity (to the root finder's tolerance, far below
  // what a missed wall contact gives).
  const BallsView b = balls();
  auto cause = [&] {
    std::ostringstream o;
    o << "a missed wall contact (event_driven.root_tolerance = " << scene_.event.root_tolerance << ")";
    return o.str();
  };
  check_balls_inside("event-driven", walls_.motion().at(time_), scene_.vial, b.position, b.velocity,
                     b.spin, r_, 1e-6 * r_, time_, cause);
}

void EventDrivenEngine::advance_events(double t_end, ImpactSink& sink) {
  const ScopedStopwatch watch(wall_time_);
  sink_ = &sink;
  while (!scheduler_.empty() && scheduler_.top().t < t_end) {
    const Event e = scheduler_.top();
    ++events_;
    switch (e.type) {
      case EventType::ball_ball: {
        const auto j = static_cast<std::uint32_t>(e.partner);
        if (Scheduler::stale(e, hot_[j].count)) {  // the partner moved on (lazy invalidation): the next in the list
          ++stale_;
          predict(e.ball, e.t, Rescan::none);
          break;
        }
        collide_balls(e.ball, j, e.t);
        predict(e.ball, e.t, Rescan::all);
        predict(j, e.t, Rescan::all);
        break;
      }
      case EventType::wall:
        collide_wall(e.ball, e.partner, e.t);
        predict(e.ball, e.t, Rescan::all);
        break;
      case EventType::cell:
        ++cell_moves_;
        if (grid_.move(e.ball, e.partner)) predict(e.ball, e.t, Rescan::newly_near, e.partner);
        else predict(e.ball, e.t, Rescan::all);
        break;
      case EventType::recheck:
        ++rechecks_;
        predict(e.ball, e.t, Rescan::none);
        break;
      case EventType::none:
        throw std::logic_error("event engine: a ball with no event reached the top of the queue");
    }
  }
  time_ = std::max(time_, t_end);
  pending_.flush(sink);
}

void EventDrivenEngine::count_rapid(std::uint32_t i, double t, std::int32_t partner) {
  if (t - t_last_collision_[i] >= collapse_gap_s_) {
    rapid_[i] = 0;
    return;
  }
  if (++rapid_[i] < kCollapseCollisions) return;
  std::ostringstream o;
  o << "event-driven engine: inelastic collapse at t = " << t << " s: ball " << i << " had " << kCollapseCollisions
    << " collisions in a row, each within " << collapse_gap_s_ << " s of the last (the last with "
    << (partner >= 0 ? "ball " + std::to_string(partner)
        : walls_.rounded() ? std::string("the jar's rounded wall")
                           : std::string(-1 - partner == kWallSide ? "the side wall" : -1 - partner == kWallCapMinus ? "the -a cap" : "the +a cap"));
  if (scene_.event.tc_model && scene_.event.tc_scale >= 1)
    o << "); with the TC model on (tc_scale = " << scene_.event.tc_scale
      << ") this is chatter the guard keeps elastic but cannot space out: a ball sliding along a wall that curves in its "
         "direction of travel, or squeezed between a ball and a wall (docs/enduring_contacts.md)"
      << (scene_.event.wall_hold > 0 ? "" : "; event_driven.wall_hold = 1 (the default) gives such chatter a time scale of its own");
  else
    o << "); the likely cause is the TC model switched off or too short a t_c (event_driven.tc_model = "
      << (scene_.event.tc_model ? "true" : "false") << ", tc_scale = " << scene_.event.tc_scale
      << "): with constant restitution a ball resting on or riding a wall collides infinitely often (docs/model.md §5.5)";
  o
    << (t == 0 ? "; at t = 0 it may also be a ball set down exactly touching a wall or a ball with no approach "
                 "speed, which hard spheres cannot hold: start it a little apart"
               : "");
  throw std::runtime_error(o.str());
}

// Checkpoint: the balls, the TC memories, the wall predictions, the scheduler's events and
// the cell lists (scheduler.hpp and cell_grid.hpp say why each restores exactly).
void EventDrivenEngine::save_state(StateWriter& out) const {
  out.tag(kModelTag);
  out.put(time_);
  const JarWalls::Counts& wc = walls_.counts;
  for (std::uint64_t c : {events_, collisions_, stale_, cell_moves_, rechecks_, tc_elastic_, wall_holds_, wc.corrections,
                          wc.root_iterations, wc.root_searches, wc.proofs})
    out.put(c);
  for (double x : {tc_undissipated_, wall_work_, dissipated_, wall_time_}) out.put(x);
  out.put(hot_);
  out.put(w_);
  out.put(t_last_collision_);
  out.put(last_partner_);
  out.put(pair_memory_);
  out.put(rapid_);
  walls_.save(out);
  out.put(scheduler_.events());
  // the event lists: their lengths and flags, then their contacts in order (the order breaks exact ties)
  std::vector<Candidate> contacts;
  for (std::uint32_t i = 0; i < n_; ++i) {
    const auto from = candidates_.begin() + static_cast<std::ptrdiff_t>(std::size_t{i} * kListCapacity);
    contacts.insert(contacts.end(), from, from + list_size_[i]);
  }
  out.put(list_size_);
  out.put(list_incomplete_);
  out.put(list_overflows_);
  out.put(contacts);
  out.put(cell_exit_);
  if (use_cells_) grid_.save_state(out);
}

void EventDrivenEngine::load_state(StateReader& in) {
  if (!pending_.empty()) throw std::logic_error("event engine: load_state with impacts pending");
  in.tag(kModelTag);
  in.get(time_);
  JarWalls::Counts& wc = walls_.counts;
  for (std::uint64_t* c : {&events_, &collisions_, &stale_, &cell_moves_, &rechecks_, &tc_elastic_, &wall_holds_,
                           &wc.corrections, &wc.root_iterations, &wc.root_searches, &wc.proofs})
    in.get(*c);
  for (double* x : {&tc_undissipated_, &wall_work_, &dissipated_, &wall_time_}) in.get(*x);
  in.get_sized(hot_, n_, "the balls");
  in.get_sized(w_, n_, "the spins");
  in.get_sized(t_last_collision_, n_, "the last collision times");
  in.get_sized(last_partner_, n_, "the last partners");
  in.get_sized(pair_memory_, pair_windowed() ? n_ : 0, "the TC pair memory");
  in.get_sized(rapid_, n_, "the collapse counters");
  walls_.load(in);
  std::vector<Event> events;
  in.get_sized(events, n_, "the event queue");
  std::vector<Candidate> contacts;
  in.get_sized(list_size_, n_, "the event lists");
  in.get_sized(list_incomplete_, n_, "the event lists' flags");
  in.get(list_overflows_);
  in.get(contacts);
  std::size_t at = 0;
  for (std::uint32_t i = 0; i < n_; ++i) {
    if (list_size_[i] > kListCapacity || list_size_[i] > contacts.size() - at)
      throw std::runtime_error("checkpoint state: the event lists are damaged");
    for (std::uint32_t k = 0; k < list_size_[i]; ++k, ++at) {
      if (contacts[at].partner < 0 || contacts[at].partner >= static_cast<std::int64_t>(n_))
        throw std::runtime_error("checkpoint state: an event list names a ball out of range (damaged file)");
      candidates_[std::size_t{i} * kListCapacity + k] = contacts[at];
    }
  }
  if (at != contacts.size()) throw std::runtime_error("checkpoint state: the event lists are damaged");
  in.get_sized(cell_exit_, use_cells_ ? n_ : 0, "the cell exits");
  if (use_cells_) grid_.load_state(in, n_);
  scheduler_.restore(events, n_);
}

void EventDrivenEngine::flush_open_impacts(ImpactSink& sink) { pending_.flush(sink); }

BallsView EventDrivenEngine::balls() const {
  view_x_.resize(n_);
  view_v_.resize(n_);
  for (std::uint32_t i = 0; i < n_; ++i) {
    view_x_[i] = hot_[i].position(time_, g_);
    view_v_[i] = hot_[i].velocity(time_, g_);
  }
  return {view_x_, view_v_, w_, radius_, mass_};
}

EnergyLedger EventDrivenEngine::ledger() const {
  EnergyLedger l;
  const BallsView b = balls();  // every ball streamed to the current time
  add_ball_energies(l, b.position, b.velocity, b.spin, m_, scene_.balls.inertia_kg_m2(), g_);
  l.wall_work_J = wall_work_;
  l.dissipated_J = dissipated_;
  return l;
}

EngineCounters EventDrivenEngine::counters() const {
  EngineCounters c;
  c.events = events_;
  c.wall_time_s = wall_time_;
  const JarWalls::Counts& wc = walls_.counts;
  c.extra = {{"collisions", static_cast<double>(collisions_)},
             {"stale_events", static_cast<double>(stale_)},
             {"cell_crossings", static_cast<double>(cell_moves_)},
             {"rechecks", static_cast<double>(rechecks_)},
             {"tc_elastic_impacts", static_cast<double>(tc_elastic_)},
             {"wall_holds", static_cast<double>(wall_holds_)},
             {"tc_undissipated_J", tc_undissipated_},
             {"wall_position_corrections", static_cast<double>(wc.corrections)},
             {"wall_root_searches", static_cast<double>(wc.root_searches)},
             {"wall_free_proofs", static_cast<double>(wc.proofs)},
             {"event_list_overflows", static_cast<double>(list_overflows_)},
             // evaluations of the vial per search: the conservative steps and the contact's polish
             {"root_iterations_per_search",
              wc.root_searches ? static_cast<double>(wc.root_iterations) / static_cast<double>(wc.root_searches) : 0.0},
             // per wall prediction of a moving vial, a proof or a search: the vial evaluations the proof saves
             {"root_iterations_per_wall_prediction",
              wc.root_searches + wc.proofs
                  ? static_cast<double>(wc.root_iterations) / static_cast<double>(wc.root_searches + wc.proofs)
                  : 0.0}};
  return c;
}

std::vector<std::pair<std::string, double>> EventDrivenEngine::numerical_settings() const {
  return {{"tangential_restitution", scene_.event.tangential_restitution},
          {"tc_model", scene_.event.tc_model ? 1.0 : 0.0},
          {"tc_scale", scene_.event.tc_scale},
          {"tc_rule_pair", tc_rule_ == TcRule::pair ? 1.0 : 0.0},
          {"tc_smooth_fraction", tc_rule_ == TcRule::pair ? tc_smooth_fraction_ : 1.0},  // ball rule: all of t_c
          {"tc_ball_ball_s", tc_ball_ball_},
          {"tc_ball_wall_s", tc_ball_wall_},
          {"wall_hold", hold_s_ > 0 ? scene_.event.wall_hold : 0.0},
          {"root_tolerance", scene_.event.root_tolerance},
          {"prediction_horizon_s", walls_.horizon_s()},
          {"cell_grid", use_cells_ ? 1.0 : 0.0}};
}

}  // namespace millsim::event
