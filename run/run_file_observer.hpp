#pragma once
// The run file as an observer: the impacts stream into it, a failed run leaves its report in
// /failure, and a finished one its summary, series and spectra.
#include "run/observer.hpp"

namespace millsim {

class RunFileObserver final : public Observer {
 public:
  explicit RunFileObserver(H5RunWriter& writer) : writer_(writer) {}
  void on_impacts(std::span<const Impact> impacts) override { writer_.consume(impacts); }
  /// The impacts not yet in a whole chunk stay in the checkpoint, not the file: flushing a
  /// partial chunk at every checkpoint would rewrite it, and SWMR mode never reuses the space.
  void save(StateWriter& out) const override { out.put(writer_.buffered()); }
  void load(StateReader& in) override;
  void on_failure(const RunContext& ctx, std::string& message) noexcept override;
  void finish(const RunContext& ctx, RunOutcome& out) override;

 private:
  H5RunWriter& writer_;
};

}  // namespace millsim
