#pragma once
// The run driver: advances an engine through warm-up and measuring window, feeds the impacts
// to the tallies and the HDF5 file, samples the energy series and builds the summary. Shared by
// `millsim run`, the benchmarks and (later) the comparison tool.
#include "core/engine.hpp"
#include "core/hdf5_writer.hpp"
#include "core/summary.hpp"
#include "core/tallies.hpp"

#include <atomic>
#include <cmath>
#include <memory>
#include <string>

namespace millsim {

struct RunOptions {
  bool progress = false;          ///< progress line on stderr (runs longer than a few seconds)
  double series_interval_s = 0;   ///< energy series sampling interval [s]; 0 = duration / 1000
  double max_wall_s = 0;          ///< wall-time budget [s]; beyond it the run stops with an error; 0 = none
  double frames_every_s = 0;      ///< ball and vial frames into the HDF5 file every this many simulated s; 0 = none
  /// Set (e.g. by a SIGINT/SIGTERM handler) to stop at the next sample point: the run then ends
  /// there with a complete summary over the window simulated so far (`interrupted_at_s`).
  const std::atomic<bool>* stop = nullptr;
  /// Checkpoints (issue 6): the whole state every this many simulated seconds, into
  /// checkpoint_path (written aside and renamed, so a kill leaves the last good one); 0 = none.
  /// With a stop flag and a checkpoint_path, a stopped run also writes one where it stopped.
  double checkpoint_every_s = 0;
  std::string checkpoint_path;
  /// Continue from this checkpoint instead of starting at t = 0. The engine must be freshly
  /// built from the checkpoint's scene and the writer reopened at its ResumePoint.
  const RunCheckpoint* resume = nullptr;
  /// Stored in every checkpoint so `millsim run --resume` can rebuild the scene exactly (see
  /// RunCheckpoint::scene_source_toml); left empty by callers that rebuild it themselves.
  std::string scene_source_name, scene_source_toml;
  std::vector<std::string> scene_overrides;
};

struct RunOutcome {
  Summary summary;
  Columns series;                 ///< time, kinetic, rotational, potential, dissipated, wall work, stored
  std::unique_ptr<Tallies> tallies;
  EnergyLedger ledger_start, ledger_end;
  bool interrupted = false;       ///< stopped early through RunOptions::stop
  std::uint64_t checkpoints = 0;  ///< checkpoints written by this call
  double last_checkpoint_s = NAN; ///< simulated time of the last one [s]
};

/// Ledger residual over [0, t]: |W - dE_mech - dissipated - stored|, DESIGN §3 [J].
double ledger_residual_J(const EnergyLedger& start, const EnergyLedger& end);
/// The residual relative to the larger of the wall work and the dissipated + stored energy.
double ledger_residual_rel(const EnergyLedger& start, const EnergyLedger& end);

/// Run `engine` (freshly built from `scene`) to scene.run.duration_s. If `writer` is given the
/// impacts stream into it, and the summary, spectra and series are written at the end.
RunOutcome run_engine(Engine& engine, const Scene& scene, const RunOptions& opts, H5RunWriter* writer);

/// The summary as aligned "key  value" lines for a terminal.
std::string readable_summary(const Summary& s);
/// The summary as one JSON object.
std::string summary_json(const Summary& s);

}  // namespace millsim
