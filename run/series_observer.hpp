#pragma once
// The energy series (/series): the ledger's terms at every sample point.
#include "run/observer.hpp"

#include <array>

namespace millsim {

class SeriesObserver final : public Observer {
 public:
  void on_start(const RunContext& ctx) override { on_sample(ctx, ctx.engine.ledger()); }
  void on_sample(const RunContext& ctx, const EnergyLedger& l) override;
  void save(StateWriter& out) const override;
  void load(StateReader& in) override;
  void finish(const RunContext& ctx, RunOutcome& out) override;

 private:
  // time, kinetic, rotational, potential, dissipated, wall work, stored
  std::array<std::vector<double>, 7> columns_;
};

}  // namespace millsim
