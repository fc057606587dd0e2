#pragma once
// The Engine interface, docs/model.md §6: virtual at engine granularity only; hot loops use concrete
// types inside each engine. core knows nothing of the engines; make_engine (engines/) does.
#include "core/impact.hpp"
#include "core/scene.hpp"
#include "core/state_archive.hpp"

#include <cmath>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace millsim {

/// Energy terms of the ledger (docs/model.md §3). Cumulative quantities count from t = 0.
struct EnergyLedger {
  double wall_work_J = 0;    ///< work done by the moving walls on the balls, cumulative
  double kinetic_J = 0;      ///< sum 1/2 m v^2, now
  double rotational_J = 0;   ///< sum 1/2 I w^2, now
  double potential_J = 0;    ///< sum -m g.x, now
  double dissipated_J = 0;   ///< dissipated in contacts, cumulative (open contacts included)
  double stored_J = 0;       ///< elastic energy in open contacts, now
  double mechanical_J() const { return kinetic_J + rotational_J + potential_J; }
};

/// Ledger residual over [a, b]: |W - dE_mech - dissipated - stored|, docs/model.md §3 [J].
inline double ledger_residual_J(const EnergyLedger& a, const EnergyLedger& b) {
  const double w = b.wall_work_J - a.wall_work_J;
  const double dmech = b.mechanical_J() - a.mechanical_J();
  const double diss = b.dissipated_J - a.dissipated_J;
  const double dstored = b.stored_J - a.stored_J;
  return std::fabs(w - dmech - diss - dstored);
}
/// The residual relative to the larger of the wall work and the dissipated + stored energy.
inline double ledger_residual_rel(const EnergyLedger& a, const EnergyLedger& b) {
  const double scale = std::fmax(std::fabs(b.wall_work_J - a.wall_work_J),
                                 std::fabs(b.dissipated_J - a.dissipated_J + b.stored_J - a.stored_J));
  return scale > 0 ? ledger_residual_J(a, b) / scale : 0.0;
}

/// Adds the balls' kinetic, rotational and potential energy (-m g.x) to the ledger: the one
/// sum both engines' ledgers use (docs/model.md §3). Equal balls of mass m and inertia I.
inline void add_ball_energies(EnergyLedger& l, std::span<const Vec3> x, std::span<const Vec3> v,
                              std::span<const Vec3> w, double m, double inertia, const Vec3& g) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    l.kinetic_J += 0.5 * m * v[i].squaredNorm();
    l.rotational_J += 0.5 * inertia * w[i].squaredNorm();
    l.potential_J -= m * g.dot(x[i]);
  }
}

struct EngineCounters {
  std::uint64_t steps = 0;   ///< time steps (soft) 
  std::uint64_t events = 0;  ///< processed events (event-driven)
  double wall_time_s = 0;    ///< wall time spent inside advance_to
  std::vector<std::pair<std::string, double>> extra;  ///< engine-specific counters
};

/// Read-only view of the balls (lab frame, SI).
struct BallsView {
  std::span<const Vec3> position, velocity, spin;
  std::span<const double> radius, mass;
};

class Engine {
 public:
  virtual ~Engine() = default;
  virtual const char* name() const = 0;
  /// Current simulated time [s].
  virtual double time() const = 0;
  /// Advance to the first step/event time >= t_end, handing closed impacts to `sink`.
  virtual void advance_to(double t_end, ImpactSink& sink) = 0;
  /// End of run: hand impacts still open to `sink`, flagged kImpactOpenAtEnd.
  virtual void flush_open_impacts(ImpactSink& sink) = 0;
  virtual BallsView balls() const = 0;
  virtual EnergyLedger ledger() const = 0;
  virtual EngineCounters counters() const = 0;
  /// The numerical settings actually used (name, value), for summaries.
  virtual std::vector<std::pair<std::string, double>> numerical_settings() const = 0;
  /// Short contact threshold [s] for the duration split of docs/model.md §3 (2 t_c of a ball-ball impact).
  virtual double short_contact_s() const = 0;
  /// What most likely went wrong when a guard stops this engine's run (the ledger does not
  /// close), naming the setting to change.
  virtual const char* failure_hint() const = 0;
  /// Checkpoint: the whole dynamic state, bit for bit, between two advance_to calls
  /// (no impact is pending then). load_state restores it into an engine freshly built from the
  /// same scene, which then continues exactly as the saved one would have.
  virtual void save_state(StateWriter& out) const = 0;
  virtual void load_state(StateReader& in) = 0;
  /// Threads for advance_to (default 1). An engine that runs on one thread refuses more with
  /// std::invalid_argument; one that uses them gives the same results, bit for bit, for every count.
  virtual void set_threads(unsigned threads) {
    if (threads != 1)
      throw std::invalid_argument(std::string("the ") + name() + " engine runs on one thread (threads = " +
                                  std::to_string(threads) + "; only the soft-sphere engine uses more)");
  }
};

}  // namespace millsim
