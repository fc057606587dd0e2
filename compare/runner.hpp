#pragma once
// Runs the cells of a study in parallel (threads, one engine per cell), keeps each cell's
// HDF5 file, and writes a small TOML record of its summary and spectra once it has finished
// (written aside, then renamed). A restarted study reuses every cell whose record carries the
// same key; shards of one study, run on different machines, merge through these records.
#include "compare/study.hpp"
#include "run/run_summary.hpp"

#include <optional>
#include <cmath>
#include <string>
#include <vector>

namespace millsim::compare {

struct CellResult {
  RunSummary summary;
  std::vector<double> energy_edges_J, energy_fraction, angle_edges_deg, angle_dissipation_fraction;
  bool reused = false;
  bool impacts_kept = false;  ///< the cell's run file holds its impact table
  std::string h5_path;
  double resumed_from_s = NAN;  ///< the checkpoint time this run of the cell resumed from [s]; NaN: from t = 0
};

struct RunnerOptions {
  std::string out_dir = "out/study";
  int jobs = 0;                 ///< 0: the number of cores
  int shard_k = 1, shard_n = 1; ///< run the cells with index % n == k - 1
  bool progress = true;
  /// Each cell checkpoints this often (simulated s) next to its HDF5 file; a cell whose record
  /// is missing but whose checkpoint fits resumes from it, bit for bit. 0 = no checkpoints.
  double checkpoint_every_s = 0.1;
  /// Store each cell's impact table in its run file. Off, a cell's file keeps its summary,
  /// series and spectra (what the report reads) and /impacts stays empty: the full study's
  /// impact tables take tens of GB. A record of a cell run without them is not reused when
  /// they are asked for, nor is its checkpoint.
  bool keep_impacts = false;
};

/// Where a cell's record and HDF5 file live under `dir`.
std::string cell_record_path(const std::string& dir, const Cell& c);
std::string cell_h5_path(const std::string& dir, const Cell& c);

/// The finished cell's record in `dir`, if one with the cell's key is there.
std::optional<CellResult> load_cell_result(const std::string& dir, const Cell& c);

/// Run or reuse every cell of this shard. Results are indexed like `cells`; cells outside the
/// shard are nullopt. Throws std::runtime_error naming every cell that failed.
/// A cell's expected wall time [s] on one core, rough: the order in which run_cells takes them.
double estimated_cost_s(const Cell& c);

std::vector<std::optional<CellResult>> run_cells(const std::vector<Cell>& cells, const RunnerOptions& opts);

}  // namespace millsim::compare
