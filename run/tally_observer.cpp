#include "run/tally_observer.hpp"

namespace millsim {

TallyObserver::TallyObserver(const Scene& scene, const Engine& engine) {
  // Error blocks of whole motion periods (the translation's base frequency, or the precession).
  tallies_ = std::make_unique<Tallies>(scene.run.warmup_s, scene.run.duration_s, engine.short_contact_s(),
                                       motion_period_s(scene), SpectrumSettings{}, real_impact_speed_m_s(scene));
}

void TallyObserver::finish(const RunContext& ctx, RunOutcome& out) {
  Tallies& T = *tallies_;
  if (ctx.interrupted) T.end_window_at(ctx.engine.time());
  RunSummary& s = out.summary;
  const double mb = ctx.scene.balls.total_mass_kg(), mp = ctx.scene.powder_mass_kg;
  const double Ed = T.rate_W(T.total);
  s.measured_s = T.window_s();
  s.E_d_W = Ed;
  s.E_d_stderr_W = T.rate_stderr_W();
  s.E_d_head_on_W = T.rate_W(T.head_on);
  s.E_d_glancing_W = T.rate_W(T.glancing);
  s.E_d_ball_ball_W = T.rate_W(T.ball_ball);
  s.E_d_ball_wall_W = T.rate_W(T.ball_wall);
  s.E_d_ball_side_W = T.rate_W(T.ball_side);
  s.E_d_ball_cap_W = T.rate_W(T.ball_cap);
  s.E_d_normal_W = T.normal_J / T.window_s();
  s.E_d_tangential_W = T.tangential_J / T.window_s();
  s.E_d_short_contacts_W = T.rate_W(T.short_contacts);
  s.E_d_long_contacts_W = T.rate_W(T.long_contacts);
  s.impacts = static_cast<long long>(T.total.count);
  s.impacts_head_on = static_cast<long long>(T.head_on.count);
  s.impacts_grazing_80_90 = static_cast<long long>(T.impacts_at_angles(80, 90));  // the paper's "most collisions" (Fig. 3)
  s.impacts_ball_ball = static_cast<long long>(T.ball_ball.count);
  s.impacts_ball_wall = static_cast<long long>(T.ball_wall.count);
  s.impacts_open_at_end = static_cast<long long>(T.open_at_end);
  s.real_impact_speed_m_s = T.real_impact_speed_m_s();
  s.impacts_below_real_speed = static_cast<long long>(T.below_real_speed.count);
  s.E_d_below_real_speed_W = T.rate_W(T.below_real_speed);
  s.impacts_flagged_tc_elastic = static_cast<long long>(T.flagged_tc_elastic.count);
  s.impacts_flagged_reload = static_cast<long long>(T.flagged_reload.count);
  s.E_d_flagged_tc_elastic_W = T.rate_W(T.flagged_tc_elastic);
  s.E_d_flagged_reload_W = T.rate_W(T.flagged_reload);
  s.collision_rate_per_s = T.frequency_per_s(T.total);
  s.collision_rate_stderr_per_s = T.frequency_stderr_per_s();
  s.collision_rate_ball_ball_per_s = T.frequency_per_s(T.ball_ball);
  s.collision_rate_ball_wall_per_s = T.frequency_per_s(T.ball_wall);
  s.head_on_dissipation_share = Ed > 0 ? T.rate_W(T.head_on) / Ed : NAN;
  s.head_on_dissipation_share_stderr = T.head_on_share_stderr();
  s.impacts_fraction_above_1e5_J = T.fraction_at_or_above(1e-5);
  s.impacts_fraction_above_1e2_J = T.fraction_at_or_above(1e-2);
  s.mean_impact_energy_J = T.real.count ? T.real.energy_J / static_cast<double>(T.real.count) : NAN;
  s.mean_impact_energy_stderr_J = T.mean_energy_stderr_J();
  // Milling-dose quantities (docs/model.md §3): C_R m_p / E_d = m_b / E_d, and D_m = E_d t / m_p.
  s.mb_over_E_d_kg_per_W = Ed > 0 ? mb / Ed : NAN;
  s.mb_over_E_d_head_on_kg_per_W = T.head_on.energy_J > 0 ? mb / T.rate_W(T.head_on) : NAN;
  s.mb_over_E_d_glancing_kg_per_W = T.glancing.energy_J > 0 ? mb / T.rate_W(T.glancing) : NAN;
  s.milling_dose_rate_W_per_kg = mp > 0 ? Ed / mp : NAN;
  s.specific_power_balls_W_per_kg = mb > 0 ? Ed / mb : NAN;
  s.specific_power_powder_W_per_g = mp > 0 ? Ed / (1e3 * mp) : NAN;
  s.energy_dose_per_hour_J_per_g = mp > 0 ? 3600.0 * Ed / (1e3 * mp) : NAN;
  if (const double t_mill = ctx.scene.milling_time_s; t_mill > 0 && mp > 0) {
    s.milling_time_s = t_mill;
    s.energy_dose_J_per_g = t_mill * Ed / (1e3 * mp);
  }
  out.groups.emplace_back("spectra/energy", Columns{{{"edges_J", T.energy_edges_J()}, {"fraction_of_impacts", T.energy_fraction()}}});
  out.groups.emplace_back("spectra/angle", Columns{{{"edges_deg", T.angle_edges_deg()},
                                                    {"fraction_of_dissipation", T.angle_energy_fraction()},
                                                    {"fraction_of_impacts", T.angle_count_fraction()}}});
  out.tallies = std::move(tallies_);
}

}  // namespace millsim
