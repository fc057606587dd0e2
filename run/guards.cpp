#include "run/guards.hpp"

#include <sstream>
#include <stdexcept>

namespace millsim {

void LedgerGuard::on_sample(const RunContext& ctx, const EnergyLedger& b) {
  const EnergyLedger& a = ctx.ledger_start;
  const double scale = std::fmax(std::fmax(std::fabs(b.wall_work_J - a.wall_work_J),
                                           std::fabs(b.dissipated_J - a.dissipated_J + b.stored_J - a.stored_J)),
                                 std::fmax(a.kinetic_J + a.rotational_J, b.kinetic_J + b.rotational_J));
  const double res = ledger_residual_J(a, b);
  if (res <= kLimit * scale) return;  // also catches NaN
  const Engine& engine = ctx.engine;
  const BallsView v = engine.balls();
  std::size_t fastest = 0;
  for (std::size_t i = 1; i < v.velocity.size(); ++i)
    if (!(v.velocity[i].squaredNorm() <= v.velocity[fastest].squaredNorm())) fastest = i;
  std::ostringstream o;
  o << engine.name() << " engine: the energy ledger does not close at t = " << engine.time() << " s (residual " << res
    << " J against " << scale << " J turned over); the fastest ball is " << fastest << " at "
    << (v.velocity.empty() ? 0.0 : v.velocity[fastest].norm()) << " m/s; the likely cause is " << engine.failure_hint();
  throw std::runtime_error(o.str());
}

void WallBudgetGuard::on_sample(const RunContext& ctx, const EnergyLedger&) {
  if (!(max_wall_s_ > 0) ||
      std::chrono::steady_clock::now() - start_ <= std::chrono::duration<double>(max_wall_s_))
    return;
  std::ostringstream o;
  o << ctx.engine.name() << " engine: the wall-time budget of " << max_wall_s_ << " s ran out at t = " << ctx.engine.time()
    << " s of " << ctx.scene.run.duration_s << " s";
  throw std::runtime_error(o.str());
}

}  // namespace millsim
