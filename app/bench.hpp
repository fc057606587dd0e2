#pragma once
#include <optional>
#include <string>
#include <vector>

namespace millsim {

struct BenchArgs {
  std::string scene = "configs/spex8000.toml";
  std::string engines = "both";  ///< soft | event | both
  double simulate_s = 0.02;
  /// Simulated warm-up before timing [s]; unset: each cell's scene's run.warmup_s (the SPEX
  /// scene 0.1 s, the planetary mill 0.2 s, the mixer 0.4 s), so that the windows time the
  /// state the scene measures in, not a bed still forming.
  std::optional<double> warmup_s;
  int repeats = 5;
  bool paper_cells = false;
  double paper_duration_s = 0.5;
  bool scaling = false;          ///< also measure the cost against N = 10, 100, 1000, 5000
  /// Soft-sphere thread counts, each measured on the same cells in alternating windows (the
  /// engines evolve bit for bit alike), with the speed-up against the first.
  std::vector<unsigned> threads{1};
};

/// Prints, for the SPEX scene at 2.36 mm / 50 g and 4.76 mm / 25 g: soft-sphere ns per
/// ball-step, event-driven events per second, impacts per second and TC share, and wall seconds
/// per simulated second; optionally E_d, its error and the ledger residual of the 12 paper cells
/// under each engine and their ratio; optionally (scaling) the cost and peak memory against the
/// number of balls at a constant fill of the vial, with the fitted growth exponent. A benchmark
/// prints figures; it asserts nothing.
int run_bench(const BenchArgs& args);

}  // namespace millsim
