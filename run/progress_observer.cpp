#include "run/progress_observer.hpp"

namespace millsim {

void ProgressObserver::on_sample(const RunContext& ctx, const EnergyLedger&) {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ > std::chrono::milliseconds(500) && now - start_ > std::chrono::seconds(2)) {
    last_ = now;
    report(ctx, false);
  }
}

void ProgressObserver::report(const RunContext& ctx, bool final) noexcept {
  if (final && !reported_) return;
  reported_ = true;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  try {
    cb_(Progress{ctx.engine.time(), ctx.scene.run.duration_s, final ? ctx.wall_s : wall, final});
  } catch (...) {  // a progress line that cannot be printed stops nothing
  }
}

}  // namespace millsim
