#include "run/series_observer.hpp"

namespace millsim {

void SeriesObserver::on_sample(const RunContext& ctx, const EnergyLedger& l) {
  const double row[] = {ctx.engine.time(), l.kinetic_J, l.rotational_J, l.potential_J, l.dissipated_J, l.wall_work_J, l.stored_J};
  for (std::size_t k = 0; k < columns_.size(); ++k) columns_[k].push_back(row[k]);
}

void SeriesObserver::save(StateWriter& out) const {
  for (const auto& c : columns_) out.put(c);
}
void SeriesObserver::load(StateReader& in) {
  for (auto& c : columns_) in.get(c);
}

void SeriesObserver::finish(const RunContext&, RunOutcome& out) {
  const char* names[] = {"time_s", "kinetic_J", "rotational_J", "potential_J", "dissipated_J", "wall_work_J", "stored_J"};
  for (std::size_t k = 0; k < columns_.size(); ++k) out.series.columns.emplace_back(names[k], columns_[k]);
}

}  // namespace millsim
