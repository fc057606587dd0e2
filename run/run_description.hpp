#pragma once
// The summary's fields that describe the run rather than its impacts: the scene, the simulated
// time, the energy ledger over the run, and the engine's counters and numerical settings.
#include "run/observer.hpp"

namespace millsim {

class RunDescription final : public Observer {
 public:
  void finish(const RunContext& ctx, RunOutcome& out) override;
};

}  // namespace millsim
