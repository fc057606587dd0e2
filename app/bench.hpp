#pragma once
#include <string>

namespace millsim {

struct BenchArgs {
  std::string scene = "configs/spex8000.toml";
  double simulate_s = 0.02;
  double warmup_s = 0.05;
  int repeats = 5;
  bool paper_cells = false;
  double paper_duration_s = 0.5;
};

/// Prints ns per ball-step, wall seconds per simulated second and steps per contact for the
/// SPEX scene at 2.36 mm / 50 g and 4.76 mm / 25 g; optionally E_d and the ledger residual of
/// the 12 paper cells. A benchmark prints figures; it asserts nothing.
int run_bench(const BenchArgs& args);

}  // namespace millsim
