#pragma once
// Progress of a run, handed to a callback (the command line prints it; the core prints nothing).
#include "run/observer.hpp"

#include <chrono>
#include <functional>

namespace millsim {

struct Progress {
  double t_s = 0, t_end_s = 0;  ///< simulated time now and at the end [s]
  double wall_s = 0;            ///< wall time of this call so far [s]
  bool final = false;           ///< the last report of the run (ended, stopped or failed)
};
using ProgressCallback = std::function<void(const Progress&)>;

/// Reports at sample points, at most every 0.5 s of wall time and only after the first 2 s,
/// then once at the end if it reported at all.
class ProgressObserver final : public Observer {
 public:
  explicit ProgressObserver(ProgressCallback cb) : cb_(std::move(cb)), start_(std::chrono::steady_clock::now()) {}
  void on_sample(const RunContext& ctx, const EnergyLedger&) override;
  void on_failure(const RunContext& ctx, std::string&) noexcept override { report(ctx, true); }
  void finish(const RunContext& ctx, RunOutcome&) override { report(ctx, true); }

 private:
  void report(const RunContext& ctx, bool final) noexcept;
  ProgressCallback cb_;
  std::chrono::steady_clock::time_point start_, last_{};
  bool reported_ = false;
};

}  // namespace millsim
