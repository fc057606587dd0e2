#pragma once
// Guards: observers that stop a run by throwing at a sample point, with the reason.
#include "run/observer.hpp"

#include <chrono>

namespace millsim {

/// The energy ledger must close: a residual beyond half the energy turned over is a blow-up,
/// not integration error (the soft engine's is ~1e-3 at n = 40, the event engine's ~1e-15).
class LedgerGuard final : public Observer {
 public:
  static constexpr double kLimit = 0.5;
  void on_sample(const RunContext& ctx, const EnergyLedger& now) override;
};

/// The wall-time budget of one call (RunOptions::max_wall_s).
class WallBudgetGuard final : public Observer {
 public:
  explicit WallBudgetGuard(double max_wall_s) : max_wall_s_(max_wall_s), start_(std::chrono::steady_clock::now()) {}
  void on_sample(const RunContext& ctx, const EnergyLedger&) override;

 private:
  double max_wall_s_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace millsim
