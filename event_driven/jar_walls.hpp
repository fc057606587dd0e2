#pragma once
// The jar's walls as the event engine sees them (docs/model.md §5.3), a part of their own as
// DynamO keeps its walls ("locals") apart from the balls' interactions: the cavity, still or
// moving, each ball's next wall contact (the closed form for a still jar, the conservative
// search for a moving one, cached per arc), and the geometry of a contact when it comes. The
// engine asks for predictions and applies the collision operator; what a still jar does not
// need (the search, its bounds, the frame lattice) it never computes.
#include "core/scene.hpp"
#include "core/state_archive.hpp"
#include "core/vial_motion.hpp"
#include "event_driven/predict.hpp"

#include <cstdint>
#include <vector>

namespace millsim::event {

/// A ball's next wall event: a contact with `wall` at t, or a re-check at t (the search's
/// horizon reached without a contact), or none (t = kNever).
struct WallNext {
  double t = kNever;
  int wall = -1;  ///< 0 side, 1 cap -a, 2 cap +a; -1 for a re-check
};

/// A ball touching a wall at t: the wall's unit normal (from the wall to the ball's centre), the
/// contact point [m] and the wall's velocity there [m/s], and the wall the impact record names
/// (a rounded jar's one surface is named by the part touched, rounded_wall_part).
struct WallTouch {
  Vec3 n, point, wall_velocity;
  int part;
};

class JarWalls {
 public:
  /// The scene's jar for `balls` balls of radius r under gravity g.
  JarWalls(const Scene& scene, std::uint32_t balls, double r, const Vec3& g);

  bool moving() const { return moving_; }
  /// The jar's rounded rims are within the balls' reach: one smooth wall (core/cavity.hpp).
  bool rounded() const { return lim_.rounded; }
  const VialMotion& motion() const { return motion_; }
  /// The moving jar's prediction horizon [s] (an eighth of its fastest motion's period), 0 still.
  double horizon_s() const { return moving_ ? horizon_s_ : 0.0; }

  /// Ball i's next wall event before `before` on its arc (arc_count: the ball's event counter,
  /// which changes with its arc: a search on an unchanged arc resumes where it stopped, and a
  /// contact found stays valid). t_now: the time the prediction is made.
  WallNext next(std::uint32_t i, std::uint64_t arc_count, double t_now, const BallArc& arc, double before);

  /// The contact of a ball at x with `wall` at t. A centre beyond the finder's tolerance
  /// through the wall is put back on it (x changes) and counted.
  WallTouch touch(Vec3& x, int wall, double t);

  /// How far a ball centred at x is through `wall` at t [m] (negative: apart from it). Read at a
  /// free flight's end it measures the load the ball feels against the wall there (the wall hold).
  double overlap(const Vec3& x, int wall, double t) const;

  /// A lab point in the jar's body frame at t.
  Vec3 to_body(const Vec3& p, double t) const { return moving_ ? motion_.to_body(p, t) : still_.to_body(p); }

  /// What the walls counted: centres put back on a wall, root searches and their vial
  /// evaluations, and searches saved by a proof that no wall is near.
  struct Counts {
    std::uint64_t corrections = 0, root_iterations = 0, root_searches = 0, proofs = 0;
  };
  Counts counts;

  /// Checkpoint: the per-ball predictions (a restored run resumes its searches where they were).
  void save(StateWriter& out) const { out.put(cache_); }
  void load(StateReader& in) { in.get_sized(cache_, cache_.size(), "the wall predictions"); }

 private:
  /// The moving jar on a lattice of times k * frame_lattice_s_, one frame remembered: the start
  /// of wall_free_until's proof (a pure function of the time, so runs and restarts agree).
  const VialMotion::AxisFrame& lattice_frame(double t, double& t_k);
  /// The jar's centre and axis at t (the still jar's whatever t).
  VialMotion::AxisFrame frame_at(double t) const;
  /// A ball at cavity coordinates cc through `wall` [m], and the wall's normal towards it: the
  /// rounded jar's one smooth wall, else the cylinder's part `wall` (core/cavity.hpp).
  double overlap_of(const CavityCoords& cc, const Vec3& axis, int wall, Vec3& n) const;

  VialMotion motion_;
  VialState still_;  ///< the jar when it does not move
  bool moving_ = false;
  CavityLimits lim_{};
  double r_ = 0, radius_ = 0, half_length_ = 0, tol_m_ = 0, horizon_s_ = kNever;
  Vec3 g_ = Vec3::Zero();
  GapCurvature bounds_;
  // Wall prediction per ball, kept while the ball's arc is unchanged (cell crossings, stale
  // partners and re-checks do not change it): a found contact stays valid, and a search that
  // found none resumes where it stopped, since no contact lies before that time.
  struct Cache {
    std::uint64_t count = ~std::uint64_t{0};
    double searched_to = 0;
    WallHit hit;
  };
  std::vector<Cache> cache_;
  double frame_lattice_s_ = 0;
  std::int64_t frame_k_ = -1;
  VialMotion::AxisFrame frame_memo_{};
};

}  // namespace millsim::event
