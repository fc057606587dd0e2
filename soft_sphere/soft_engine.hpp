#pragma once
// Time-stepped soft-sphere DEM engine with the Walton-Braun contact law (docs/model.md §4).
#include "core/engine.hpp"
#include "core/engine_parts.hpp"
#include "core/vial_motion.hpp"
#include "soft_sphere/contact_law.hpp"
#include "soft_sphere/neighbor_list.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace millsim::soft {

/// Everything one contact (ball-ball or ball-wall) carries from step to step, and the running
/// record of the impact it is part of.
struct ContactState {
  double delta_max = 0;      ///< largest overlap since first touch [m]
  double delta = 0;          ///< overlap at the last step [m]
  TangentialSpring spring;
  Vec3 force_prev = Vec3::Zero();  ///< total contact force on ball i at the last step (wall work)
  // The impact in progress (open while the normal force is positive).
  bool live = false;  ///< slot in use (the pool keeps freed slots)
  bool open = false;
  double t_open = 0, normal_dissipated_at_open = 0, tangential_work = 0, wall_work = 0;
  Approach approach;         ///< at first touch (core/engine_parts.hpp)
  double max_overlap = 0;
  Vec3 contact_body = Vec3::Zero();  ///< contact point at first touch, vial body frame [m]
  std::uint32_t flags = 0;
};

class SoftSphereEngine final : public Engine {
 public:
  explicit SoftSphereEngine(const Scene& scene);
  /// The engine's checks of a scene (make_engine.hpp's validate_scene): time-step stability
  /// (ConfigError naming the key), softness and run length (std::invalid_argument); warnings.
  static std::vector<std::string> validate(const Scene& scene);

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

  double dt() const { return dt_; }
  const NormalLaw& normal_law() const { return normal_; }

 private:
  /// The vial where a step needs it: centre and axis at the step's end, the wall's motion at
  /// mid-step (centre, velocity, angular velocity).
  struct VialFrame {
    Vec3 centre, axis, c_mid, u_mid, omega_mid;
  };
  /// One time step: kick_drift, vial_frame, the neighbour list, pair_forces, wall_forces,
  /// second_kick.
  template <bool kFriction, bool kMovingVial>
  void step();
  template <bool kFriction>
  double kick_drift();
  template <bool kMovingVial>
  VialFrame vial_frame(double t) const;
  template <bool kFriction>
  void pair_forces(double t);
  template <bool kFriction, bool kMovingVial>
  void wall_forces(const VialFrame& vial, double t);
  template <bool kFriction>
  void second_kick();
  template <bool kFriction, bool kWallWork>
  /// g: the contact points' relative velocity (the force law's); g_centres: the centres' (the
  /// impact record's). The contact point is anchor + along_n * n, formed only when an impact opens.
  Vec3 resolve_contact(ContactState& c, double delta, const Vec3& n, const Vec3& g, const Vec3& g_centres, const Vec3& wall_u,
                       const Vec3& anchor, double along_n, double t, ImpactKind kind, std::int32_t i,
                       std::int32_t j);
  void emit(const ContactState& c, double t_close, ImpactKind kind, std::int32_t i, std::int32_t j, std::uint32_t extra_flags);
  void rebuild_neighbors();
  std::int32_t acquire_state();
  void release_state(std::int32_t idx) {
    pool_[idx].live = false;
    free_states_.push_back(idx);
  }
  void check_state(double t) const;

  // Scene constants (SI).
  Scene scene_;
  VialMotion motion_;
  std::size_t n_;
  double r_, m_, inv_m_, inv_inertia_, dt_;
  double R_, half_L_;
  Vec3 gravity_;
  Vec3 still_centre_, still_axis_;  ///< the vial when it does not move
  NormalLaw normal_;
  TangentialLaw tangential_;
  double tc_ball_ball_, tc_ball_wall_;
  double skin_, cutoff_;
  bool friction_;

  // Hot per-ball state (structure of arrays).
  std::vector<Vec3> x_, v_, w_, f_, tq_;
  std::vector<Vec3> x_at_build_;
  // Cold per-ball data for the view.
  std::vector<double> radius_, mass_;

  // Contacts: the Verlet pair list, each pair with an index into the contact pool (-1: none);
  // ball-wall contacts: three slots per ball (side, cap -a, cap +a).
  struct Pair {
    std::int32_t i, j, state;
  };
  NeighborList neighbors_;
  std::vector<Pair> pairs_, pairs_scratch_;
  std::vector<std::int32_t> wall_state_;
  std::vector<ContactState> pool_;
  std::vector<std::int32_t> free_states_;

  // Time and bookkeeping.
  std::uint64_t step_ = 0, rebuilds_ = 0;
  ImpactBuffer pending_;
  double wall_work_ = 0;          ///< cumulative work of the walls on the balls [J]
  double dissipated_closed_ = 0;  ///< dissipation of impacts already closed [J]
  double wall_time_ = 0;
};

}  // namespace millsim::soft
