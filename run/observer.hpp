#pragma once
// What watches a run: the run driver (run/driver.hpp) hands every observer the impacts, the
// energy samples and its own ticks, saves and loads their state in checkpoints, and asks each
// to finish the outcome. Tallies, the energy series, frames, guards, progress and the run file
// are observers; a new output is one new observer (the shape of DynamO's output plugins).
#include "core/engine.hpp"
#include "core/scene.hpp"
#include "core/state_archive.hpp"
#include "core/tallies.hpp"
#include "io/run_file.hpp"
#include "run/run_summary.hpp"

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace millsim {

/// What the observers see of the run.
struct RunContext {
  Engine& engine;
  const Scene& scene;
  EnergyLedger ledger_start;   ///< at t = 0 (restored from a checkpoint on resume)
  bool interrupted = false;    ///< stopped early by RunOptions::stop
  double wall_s = 0;           ///< wall time of the whole run so far, resumed parts included [s]
};

/// What a run gives back: its summary and the data written beside it.
struct RunOutcome {
  RunSummary summary;
  Columns series;  ///< time_s, kinetic_J, rotational_J, potential_J, dissipated_J, wall_work_J, stored_J
  /// Further groups of columns for the run file (spectra/energy, spectra/angle).
  std::vector<std::pair<std::string, Columns>> groups;
  std::unique_ptr<Tallies> tallies;
  EnergyLedger ledger_start, ledger_end;
  bool interrupted = false;       ///< stopped early through RunOptions::stop
  std::uint64_t checkpoints = 0;  ///< checkpoints written by this call
  double last_checkpoint_s = NAN; ///< simulated time of the last one [s]
};

class Observer {
 public:
  virtual ~Observer() = default;
  /// Simulated-time interval of on_tick [s]; 0: no ticks.
  virtual double interval_s() const { return 0; }
  /// A fresh run at t = 0 (not called on resume).
  virtual void on_start(const RunContext&) {}
  /// Impacts closed by the engine, in batches.
  virtual void on_impacts(std::span<const Impact>) {}
  /// At each multiple of interval_s.
  virtual void on_tick(const RunContext&) {}
  /// At each energy-series sample, with the ledger there. A guard throws here to stop the run.
  virtual void on_sample(const RunContext&, const EnergyLedger&) {}
  /// Checkpoints: the observer's whole state, bit for bit.
  virtual void save(StateWriter&) const {}
  virtual void load(StateReader&) {}
  /// The run stopped on an error: add to the report what this observer kept (`message`).
  virtual void on_failure(const RunContext&, std::string& /*message*/) noexcept {}
  /// The run ended (completed or interrupted): add to the outcome. Called in registration order.
  virtual void finish(const RunContext&, RunOutcome&) {}
};

using Observers = std::vector<std::unique_ptr<Observer>>;

}  // namespace millsim
