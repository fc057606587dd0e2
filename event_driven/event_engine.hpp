#pragma once
// Event-driven hard-sphere engine (docs/model.md §5): balls fly on exact ballistic arcs, each with
// its own local time, and only the balls in an event are advanced. Parts kept apart as in
// DynamO: the collision operator (collision.hpp), the predictors and root finder
// (predict.hpp), the jar's walls (jar_walls.hpp), the lab-frame cell grid (cell_grid.hpp), and
// the scheduler (scheduler.hpp:
// one earliest event per ball, stale events dropped by per-ball counters). This class wires
// them together, keeps each ball's list of predicted contacts (docs/model.md §5.4) and applies
// the TC model.
#include "core/engine.hpp"
#include "core/engine_parts.hpp"
#include "core/vial_motion.hpp"
#include "event_driven/cell_grid.hpp"
#include "event_driven/collision.hpp"
#include "event_driven/jar_walls.hpp"
#include "event_driven/neighbour_scan.hpp"
#include "event_driven/predict.hpp"
#include "event_driven/scheduler.hpp"
#include "event_driven/tc_rule.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace millsim::event {

class EventDrivenEngine final : public Engine {
 public:
  explicit EventDrivenEngine(const Scene& scene);
  /// The engine's checks of a scene (make_engine.hpp's validate_scene): balls too soft for
  /// hard spheres (std::invalid_argument); warnings (none yet).
  static std::vector<std::string> validate(const Scene& scene);
  /// The checkpoint part's name, which is also the model's: it changes when the state's layout or
  /// the TC rule does (the LRU pair memory, the guard of a contact duration, the wall hold's count,
  /// a real impact never kept elastic, no window by default with each ball's last partner for the
  /// hold, the guard of 0.003 contact durations), so a checkpoint or a study cell of an earlier build is refused rather than reused.
  static constexpr const char* kModelTag = "event_driven/6";

  const char* name() const override { return "event"; }
  double time() const override { return time_; }
  void advance_to(double t_end, ImpactSink& sink) override;
  void flush_open_impacts(ImpactSink& sink) override;
  BallsView balls() const override;
  EnergyLedger ledger() const override;
  EngineCounters counters() const override;
  std::vector<std::pair<std::string, double>> numerical_settings() const override;
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;
  double short_contact_s() const override { return 2.0 * contact_ball_ball_; }
  const char* failure_hint() const override { return "missed or corrected wall contacts (event_driven.root_tolerance)"; }

  std::uint64_t events() const { return events_; }

 private:
  /// advance_to without the guard: the events before t_end, then the clock to t_end.
  void advance_events(double t_end, ImpactSink& sink);
  /// What a prediction scans for ball-ball contacts: every neighbour (the ball's arc changed),
  /// only the 9 cells a cell crossing brought near, or nothing (a stale event or a wall
  /// re-check: the ball's list still holds its contacts).
  enum class Rescan : std::uint8_t { all, newly_near, none };
  /// Ball i's next event from its list, its cell exit and its walls, into the scheduler: the
  /// three stages below, each lowering `best` where it finds an earlier event.
  void predict(std::uint32_t i, double t_now, Rescan scan, int cell_code = 0);
  /// Ball-ball contacts: the list's live ones, and the neighbours `scan` asks for timed into it;
  /// a scan also times the ball's exit from its cell.
  void predict_pairs(std::uint32_t i, double t_now, Rescan scan, int cell_code, const BallArc& arc, Event& best);
  /// The time ball i leaves its cell, from its state at t_now.
  void predict_cell_exit(std::uint32_t i, double t_now, const Vec3& x, const Vec3& v);
  /// The walls (JarWalls::next): a contact, or a re-check where the horizon was reached without one.
  void predict_walls(std::uint32_t i, double t_now, const BallArc& arc, Event& best);
  void collide_balls(std::uint32_t i, std::uint32_t j, double t);
  void collide_wall(std::uint32_t i, int wall, double t);
  void stream(std::uint32_t i, double t);
  void record(const Impact& im, ImpactSink& sink);  ///< into the buffer, and its dissipation into the ledger
  /// Collapse guard: counts ball i's collisions in a row within collapse_gap_s_ of the last
  /// one (before t_last_collision_ is updated) and throws with the ball and partner at the limit.
  void count_rapid(std::uint32_t i, double t, std::int32_t partner);
  /// What the TC model does to ball i meeting `partner` (j, or -1 - wall) at t (docs/model.md
  /// §5.5, §5.6, tc_rule.hpp); updates the pair memory of both balls (of i alone for a wall), so
  /// the rule reads the pair's last meeting whichever ball owns the event.
  TcChange tc_change(std::uint32_t i, std::int32_t partner, double t, double approach_m_s);
  /// The collision operator with the TC model's change applied, and its tallies.
  CollisionResult tc_collide(CollisionInput in, TcChange tc);

  Scene scene_;
  std::uint32_t n_;
  double r_, m_, inv_m_, inv_inertia_;
  Vec3 g_;
  double contact_ball_ball_, contact_ball_wall_;  ///< Walton-Braun contact durations of a ball pair, a ball and a wall [s]
  /// The wall hold (EventDrivenSettings::wall_hold): its time [s] (0: off), and how often it
  /// turned a ball.
  double hold_s_ = 0;
  std::uint64_t wall_holds_ = 0;
  double real_impact_m_s_ = 0;  ///< the scene's real-impact speed [m/s]: the pair rule never keeps a return this fast elastic
  double tc_ball_ball_, tc_ball_wall_;  ///< TC windows: tc_scale x contact duration, 0 with TC off
  bool friction_, use_cells_;
  JarWalls walls_;

  // Hot per-ball state (neighbour_scan.hpp): the arcs and event counters.
  std::vector<HotBall> hot_;
  // Colder per-ball state.
  std::vector<Vec3> w_;
  std::vector<double> t_last_collision_;
  std::vector<std::int32_t> last_partner_;  ///< each ball's last collision partner: ball j, wall w as -1 - w; INT32_MIN none
  std::vector<PairMemory> pair_memory_;  ///< pair-wise TC rule with a finite window only
  /// The pair rule with a finite window, the one TC rule that reads pair_memory_ (kept only then).
  bool pair_windowed() const { return !pair_memory_.empty(); }
  TcRule tc_rule_;
  double tc_smooth_fraction_;

  // Per-ball event lists (DynamO's, docs/model.md §5.4): every ball-ball contact predicted on
  // ball i's present arc, with the partner's event counter then. A list holds while i's arc
  // does: a cell crossing adds the newly near balls' contacts, a stale event (its partner moved
  // on) is dropped and the next one takes its place, and only a new arc scans all neighbours.
  struct Candidate {
    double t;
    std::uint64_t partner_count;
    std::int64_t partner;
  };
  /// Ball i's list: kListCapacity slots from candidates_[i * kListCapacity], list_size_[i] of
  /// them used. A list that overflowed (more contacts than slots: not seen in the shipped
  /// scenes) is marked incomplete, and the ball's next prediction scans all its neighbours.
  static constexpr std::uint32_t kListCapacity = 24;
  std::vector<Candidate> candidates_;
  std::vector<std::uint32_t> list_size_;
  std::vector<std::uint8_t> list_incomplete_;
  std::uint64_t list_overflows_ = 0;
  struct CellExit {
    double t = kNever;
    std::int64_t code = 0;  ///< crossing code (axis * 2 + (dir > 0))
  };
  std::vector<CellExit> cell_exit_;  ///< with use_cells_ only
  std::vector<std::uint32_t> near_;  ///< with use_cells_ only: the balls a prediction times (CellGrid::gather_near)
  std::vector<Meeting> meetings_;  ///< a prediction's scratch: the balls on a path to contact (predict's first pass)

  Scheduler scheduler_;
  CellGrid grid_;  ///< with use_cells_ only

  // Time, impacts, counters, ledger terms.
  double time_ = 0;
  ImpactBuffer pending_;
  ImpactSink* sink_ = nullptr;
  std::uint64_t events_ = 0, collisions_ = 0, stale_ = 0, cell_moves_ = 0, rechecks_ = 0, tc_elastic_ = 0;
  double tc_undissipated_ = 0, wall_work_ = 0, dissipated_ = 0, wall_time_ = 0;
  double collapse_gap_s_ = 0;       ///< collapse guard: a collision this soon after the last is "rapid"
  std::vector<std::uint32_t> rapid_;  ///< per ball: rapid collisions in a row

  // View cache (balls streamed to time_).
  mutable std::vector<Vec3> view_x_, view_v_;
  std::vector<double> radius_, mass_;
};

}  // namespace millsim::event
