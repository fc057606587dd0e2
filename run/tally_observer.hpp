#pragma once
// The tallies of the measuring window (core/tallies.hpp) as an observer: E_d and its parts,
// collision frequencies, the spectra, into the summary and the run file.
#include "run/observer.hpp"

namespace millsim {

class TallyObserver final : public Observer {
 public:
  TallyObserver(const Scene& scene, const Engine& engine);
  void on_impacts(std::span<const Impact> impacts) override { tallies_->consume(impacts); }
  void save(StateWriter& out) const override { tallies_->save_state(out); }
  void load(StateReader& in) override { tallies_->load_state(in); }
  void finish(const RunContext& ctx, RunOutcome& out) override;

 private:
  std::unique_ptr<Tallies> tallies_;
};

}  // namespace millsim
