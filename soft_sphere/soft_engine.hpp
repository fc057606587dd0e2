#pragma once
// Time-stepped soft-sphere DEM engine with the Walton-Braun contact law (docs/model.md §4).
#include "core/cavity.hpp"
#include "core/engine.hpp"
#include "core/engine_parts.hpp"
#include "core/vial_motion.hpp"
#include "soft_sphere/ball_state.hpp"
#include "soft_sphere/contact_law.hpp"
#include "soft_sphere/contact_pool.hpp"
#include "soft_sphere/integrator.hpp"
#include "soft_sphere/pair_kernels.hpp"
#include "soft_sphere/neighbor_list.hpp"
#include "soft_sphere/pair_lists.hpp"
#include "soft_sphere/thread_partition.hpp"
#include "soft_sphere/worker_team.hpp"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace millsim::soft {

class SoftSphereEngine final : public Engine {
 public:
  explicit SoftSphereEngine(const Scene& scene);
  /// The engine's checks of a scene (make_engine.hpp's validate_scene): time-step stability
  /// (ConfigError naming the key), softness and run length (std::invalid_argument); warnings.
  static std::vector<std::string> validate(const Scene& scene);
  /// The checkpoint part's name, which is also the model's: a change of the state's layout or of
  /// the contact model changes it, so a checkpoint or a study cell of an earlier build is refused.
  static constexpr const char* kModelTag = "soft_sphere";

  const char* name() const override { return "soft"; }
  double time() const override { return static_cast<double>(step_) * dt_; }
  void advance_to(double t_end, ImpactSink& sink) override;
  void flush_open_impacts(ImpactSink& sink) override;
  BallsView balls() const override;
  EnergyLedger ledger() const override;
  EngineCounters counters() const override;
  std::vector<std::pair<std::string, double>> numerical_settings() const override;
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;
  double short_contact_s() const override { return 2.0 * tc_ball_ball_; }
  const char* failure_hint() const override {
    return "a time step too large for this stiffness (soft_sphere.steps_per_contact)";
  }

  /// Threads for the step's stages (1 = none started; the results are bit for bit the same
  /// for every count: see StageLog). Throws std::invalid_argument for 0.
  void set_threads(unsigned threads) override;
  /// Which copy of the step's kernels runs (core/loop_copy.hpp; default automatic): both give
  /// the same bits, which a test holds on whole runs. Throws std::invalid_argument for
  /// LoopCopy::avx2 where this build or CPU has no AVX2 copy.
  void set_loop_copy(LoopCopy copy);

  double dt() const { return dt_; }
  const NormalLaw& normal_law() const { return normal_; }

 private:
  /// The vial where a step needs it: centre and axis at the step's end, the wall's motion at
  /// mid-step (centre, velocity, angular velocity).
  struct VialFrame {
    Vec3 centre, axis, c_mid, u_mid, omega_mid;
  };
  /// What one team member's share of a stage (pairs or walls) changes outside its own contacts
  /// and balls, kept in the order met and applied after the stages by apply_logs(), members in
  /// order: contact slots taken and freed (so the pool's slot numbers), impacts closed (so the
  /// log and the dissipation sum), the walls' work terms (summed one by one). A member's share
  /// is a contiguous range of pairs or balls, so the concatenation is the one-thread order and
  /// every thread count gives the same bits.
  struct StageLog {
    struct SlotChange {
      std::int32_t where;  ///< pair index k >= 0, or -1 - (3 ball + wall) for a wall contact
      std::int32_t fresh;  ///< index into `fresh` for a new contact, -1 for a freed one
    };
    std::vector<SlotChange> changes;
    std::vector<ContactState> fresh;  ///< new contacts' states, given pool slots afterwards
    std::vector<Impact> closed;
    std::vector<double> wall_work;  ///< dW of every wall contact this step [J], ball order
    /// The stage's contacts this step, in order, between its halves: the normal force and
    /// the opening (open_contact), the springs (update_springs on the member's `springs`), the
    /// forces and the closing (close_contact).
    struct Touch {
      ContactState* c;
      Vec3 n;                  ///< unit normal, from ball j (or the wall) to ball i
      Vec3 wall_u;             ///< the wall's velocity at the contact point [m/s] (zero for a pair)
      double N, delta, gn;     ///< normal force [N], overlap [m], normal relative speed g.n [m/s]
      std::int32_t spring;     ///< the contact's entry in the member's `springs`, -1 if its spring is not updated
      std::int32_t a, b;       ///< the pair's index k (b unused), or ball slot i and wall
    };
    std::vector<Touch> touches;
    void clear() { changes.clear(), fresh.clear(), closed.clear(), wall_work.clear(), touches.clear(); }
  };
  struct NearBall {
    CavityCoords cc;
    Vec3 side_normal;  ///< wall_normal(cc, axis, kWallSide)
  };
  struct MemberLog {
    StageLog pairs, walls;
    /// The tangential springs of both stages' contacts this step, updated together between the
    /// touches and the forces (spring_updates): one batch, so one short scalar tail a step
    /// where two stages' batches left two (Walton's step is a chain of roots and divisions, and
    /// a tail of one to three springs costs about one chain).
    TangentialBatch springs;
    double max_disp2 = 0;
    bool beyond_reach = false;  ///< a ball of the member moved more than the pair lists' slack since the listing
    /// The member's balls that need the wall stage this step (a wall contact, or closer to a
    /// wall than their radius), in ascending order: written by list_near_wall (after the drift,
    /// and again after a rebuild renumbers the slots), read by wall_forces.
    std::vector<std::int32_t> near_wall;
    std::size_t near_wall_count = 0;
    /// wall_forces' first pass: each near-wall ball's place in the vial and its side wall's
    /// normal, entry by entry of near_wall.
    std::vector<NearBall> near_frames;
    /// pair_forces' list of the member's pairs that touch or hold a contact state this step,
    /// and their distances [m] and unit normals (pair_normals), entry by entry.
    std::vector<std::int32_t> touching;
    std::vector<double> touch_dist, touch_n[3];
  };
  /// One time step: vial_frame, kick_drift (the previous step's second half kick, this step's
  /// first, the drift, the balls near a wall), the neighbour list (number_in_space at a
  /// rebuild), pair_touches, wall_touches, spring_updates, pair_forces, with threads
  /// shared_sums (the pairs' sums of the shared balls), wall_forces, apply_logs. The stages over
  /// balls and pairs run on the team, each member on its own contiguous range. The second half
  /// kick of a step waits for the next step's kick_drift (one sweep over the balls instead of
  /// two; the same operations in the same order), and advance_to gives it with
  /// finish_half_kick() before it returns.
  template <bool kFriction, bool kMovingVial>
  void step();
  /// kPendingKick: the last step's second half kick is still due (every step of advance_to
  /// but its first).
  template <bool kFriction, bool kPendingKick>
  double kick_drift(std::size_t begin, std::size_t end, const Vec3& centre, const Vec3& axis, MemberLog& log);
  /// The second half kick of the last step (velocity Verlet, docs/model.md §4.6) for every ball.
  void finish_half_kick();
  /// The scan after the drift of balls [begin, end) (scan_drifted): their near_wall list in
  /// `log` for the vial at (centre, axis); returns their largest squared displacement since the
  /// neighbour list was built. Also after a rebuild, which renumbers the slots.
  double list_near_wall(std::size_t begin, std::size_t end, const Vec3& centre, const Vec3& axis, MemberLog& log);
  template <bool kMovingVial>
  VialFrame vial_frame(double t) const;
  /// The first half of the pair stage over pairs [begin, end) of the pairs within reach: the
  /// pairs that touch or hold a contact state, their normal forces and slot changes, their
  /// springs queued in member.springs.
  template <bool kFriction>
  void pair_touches(std::size_t begin, std::size_t end, double t, MemberLog& member);
  /// The same for the wall contacts (side, cap -a, cap +a, or the one rounded surface) of the
  /// member's near-wall balls (MemberLog::near_wall). The vial by value: each member reads its
  /// own copy, not a line of the caller's stack that the caller keeps writing (the loop
  /// reloads it for every ball).
  template <bool kFriction, bool kMovingVial>
  void wall_touches(const VialFrame vial, double t, MemberLog& member);
  /// Both stages' springs, together (update_springs).
  template <bool kFriction>
  void spring_updates(MemberLog& member);
  /// The second half of the pair stage: the forces and torques of the member's touching pairs,
  /// impacts closed, in pair order. kSplit (threads): a pair's force and torque on a shared
  /// ball into its entry (ThreadPartition), summed per ball later in pair order (shared_sums);
  /// on any other ball straight into its force and torque (the same sums in the same order).
  template <bool kFriction, bool kSplit>
  void pair_forces(double t, MemberLog& member);
  /// With threads: the pair terms of shared balls [begin, end) (ThreadPartition), summed in pair order.
  template <bool kFriction>
  void shared_sums(std::size_t begin, std::size_t end);
  /// The second half of the wall stage, after the pair sums: forces, torques, the walls' work,
  /// impacts closed.
  template <bool kFriction, bool kMovingVial>
  void wall_forces(double t, MemberLog& member);
  /// The members' logs in order: slots, impacts, dissipation and wall work (StageLog).
  void apply_logs();
  /// A contact's first half in a step: the normal force (returned) and, where the impact
  /// opens, its first-touch record. g: the contact points' relative velocity (the force law's);
  /// g_centres: the centres' (the impact record's); gn = g.n. The contact point is anchor +
  /// along_n * n, formed only when an impact opens.
  double open_contact(ContactState& c, double delta, const Vec3& n, const Vec3& g, double gn, const Vec3& g_centres,
                      const Vec3& anchor, double along_n, double t);
  /// open_contact's rare part: the first-touch record of an impact that opens this step.
  [[gnu::noinline]] void record_opening(ContactState& c, double delta, double delta_max_before, const Vec3& n, const Vec3& g,
                                        double gn, const Vec3& g_centres, const Vec3& anchor, double along_n, double t);
  /// The contact's spring into `springs` if it is to be updated this step (friction, and a
  /// normal force or a spring force left): its entry, else -1.
  template <bool kFriction>
  std::int32_t queue_spring(ContactState& c, const Vec3& n, const Vec3& g, double gn, double N, TangentialBatch& springs);
  /// Its second half, after the springs: the contact force on ball i (returned), the spring's
  /// work (touch.spring >= 0), the wall's work term into log.wall_work (kWallWork), and the
  /// impact into log.closed where it closes.
  template <bool kFriction, bool kWallWork>
  Vec3 close_contact(const StageLog::Touch& touch, const TangentialBatch& springs, double t, ImpactKind kind, std::int32_t i,
                     std::int32_t j, StageLog& log);
  Impact impact_of(const ContactState& c, double t_close, ImpactKind kind, std::int32_t i, std::int32_t j,
                   std::uint32_t extra_flags) const;
  void rebuild_neighbors();
  /// Renumbers the slots in the neighbour grid's cell order (BallState::renumber) and carries
  /// the pair list over (neighbours then sit near each other in memory, so the pair loops read
  /// the positions in order).
  void number_in_space();
  /// The pairs within reach for the positions now (PairLists::list_within_reach), each member's share.
  void list_within_reach(double max_disp2);
  void check_state(double t) const;

  // Scene constants (SI).
  Scene scene_;
  VialMotion motion_;
  std::size_t n_;
  double r_, m_, inv_m_, inv_inertia_, dt_;
  double R_, half_L_;
  VialGeometry vial_;
  /// A jar whose rounded rims this ball size touches (rounded_for): one smooth wall surface,
  /// contact slot 0 (the caps' slots stay free), its part for the impact record from where it
  /// was first touched (rounded_wall_part).
  bool rounded_ = false;
  RoundedLimits rounded_lim_{};
  double cap_free_ = 0;  ///< the near-wall scan's axial clearance: L/2 - r, or the straight part's b when rounded
  /// The impact record's kind and wall id of contact c in slot `wall`.
  void wall_part(const ContactState& c, int wall, ImpactKind& kind, std::int32_t& j) const;
  Vec3 gravity_;
  Vec3 still_centre_, still_axis_;  ///< the vial when it does not move
  NormalLaw normal_;
  TangentialLaw tangential_;
  double tc_ball_ball_, tc_ball_wall_;
  double skin_, cutoff_;
  bool friction_;

  // The parts: the balls in slots numbered in space, the pair lists, the contact pool and the
  // threads' partition of the step (one file each, soft_sphere/).
  BallState balls_;
  // Cold per-ball data for the view, by ball number.
  std::vector<double> radius_, mass_;
  mutable std::vector<Vec3> view_x_, view_v_, view_w_;
  /// A pair's two balls by number, smaller first (the impact record's i < j).
  std::int32_t first_id(const ContactPair& p) const { return std::min(balls_.id[p.i], balls_.id[p.j]); }
  std::int32_t second_id(const ContactPair& p) const { return std::max(balls_.id[p.i], balls_.id[p.j]); }
  NeighborList neighbors_;
  PairLists lists_;
  ContactPool pool_;  ///< the contacts' states (the pair list and the balls' wall contacts hold their slots)
  /// The largest squared displacement since the build, as the scan computes it [m^2].
  double max_disp2_from_build() const;

  // Threads (set_threads): the team, one log per member and the partition of balls and pairs
  // among them (ThreadPartition: every thread count gives the one-thread bits).
  std::unique_ptr<WorkerTeam> team_;
  LoopCopy loop_copy_ = LoopCopy::automatic;  ///< set_loop_copy
  std::vector<MemberLog> logs_{1};
  ThreadPartition part_;

  // Time and bookkeeping.
  std::uint64_t step_ = 0, rebuilds_ = 0;
  /// Ball-ball and wall contacts handled, summed over the steps: with the steps and the balls,
  /// the contacts per ball-step that set a dense scene's cost per ball-step (docs/performance.md).
  std::uint64_t pair_contact_steps_ = 0, wall_contact_steps_ = 0;
  bool half_kick_pending_ = false;  ///< inside advance_to: the last step's second half kick is due
  ImpactBuffer pending_;
  double wall_work_ = 0;          ///< cumulative work of the walls on the balls [J]
  double dissipated_closed_ = 0;  ///< dissipation of impacts already closed [J]
  double wall_time_ = 0;
};

}  // namespace millsim::soft
