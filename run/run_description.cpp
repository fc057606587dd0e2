#include "run/run_description.hpp"

namespace millsim {

void RunDescription::finish(const RunContext& ctx, RunOutcome& out) {
  RunSummary& s = out.summary;
  const Scene& sc = ctx.scene;
  const double mb = sc.balls.total_mass_kg(), mp = sc.powder_mass_kg;
  s.engine = ctx.engine.name();
  s.n_balls = sc.balls.count;
  s.ball_diameter_mm = 2e3 * sc.balls.radius_m;
  s.total_ball_mass_g = 1e3 * mb;
  s.powder_mass_g = 1e3 * mp;
  s.charge_ratio = mp > 0 ? mb / mp : NAN;
  s.restitution = sc.material.restitution;
  s.friction = sc.material.friction;
  s.seed = static_cast<long long>(sc.run.seed);
  s.simulated_s = ctx.engine.time();
  if (ctx.interrupted) s.interrupted_at_s = ctx.engine.time();
  s.short_contact_max_s = ctx.engine.short_contact_s();
  const EnergyLedger &a = out.ledger_start, &b = out.ledger_end;
  s.ledger_wall_work_J = b.wall_work_J - a.wall_work_J;
  s.ledger_delta_kinetic_J = b.kinetic_J - a.kinetic_J;
  s.ledger_delta_rotational_J = b.rotational_J - a.rotational_J;
  s.ledger_delta_potential_J = b.potential_J - a.potential_J;
  s.ledger_dissipated_J = b.dissipated_J - a.dissipated_J;
  s.ledger_stored_J = b.stored_J - a.stored_J;
  s.ledger_residual_J = ledger_residual_J(a, b);
  s.ledger_residual_rel = ledger_residual_rel(a, b);
  const EngineCounters c = ctx.engine.counters();
  s.wall_time_s = ctx.wall_s;
  s.steps = static_cast<long long>(c.steps);
  s.events = static_cast<long long>(c.events);
  s.engine_values = c.extra;
  for (const auto& kv : ctx.engine.numerical_settings()) s.engine_values.push_back(kv);
}

}  // namespace millsim
