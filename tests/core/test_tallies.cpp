// Tallies on synthetic impacts with known sums.
#include "core/tallies.hpp"

#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numeric>
#include <vector>

TEST_SUITE_BEGIN("unit/core/tallies");

using namespace millsim;

TEST_CASE("tallies split head-on/glancing at 30 deg, count by start time, and normalise spectra") {
  Tallies t(1.0, 3.0, 1e-5, 0.5);  // 4 periods of 0.5 s: 4 error blocks
  std::vector<Impact> im(5);
  im[0] = {.t = 0.5, .dissipated_J = 100, .impact_angle_deg = 10};  // warm-up: not counted
  im[1] = {.t = 1.1, .dissipated_J = 2e-3, .impact_angle_deg = 29.9, .duration_s = 1e-5};
  im[2] = {.t = 1.6, .dissipated_J = 6e-3, .impact_angle_deg = 30.0, .duration_s = 2e-3};
  im[3] = {.t = 2.9, .dissipated_J = 4e-6, .impact_angle_deg = 85, .duration_s = 1e-6};
  im[4] = {.t = 3.0, .dissipated_J = 1.0, .impact_angle_deg = 1};  // at the end: not counted
  im[2].kind = ImpactKind::ball_side;
  im[3].kind = ImpactKind::ball_cap;
  t.consume(im);
  CHECK(t.total.count == 3);
  CHECK(t.before_window == 1);
  CHECK(t.rate_W(t.total) == test::rel((2e-3 + 6e-3 + 4e-6) / 2.0, 1e-12));
  CHECK(t.head_on.count == 1);
  CHECK(t.rate_W(t.head_on) == test::rel(1e-3, 1e-12));
  CHECK(t.glancing.count == 2);
  CHECK(t.ball_ball.count == 1);
  CHECK(t.ball_wall.count == 2);
  CHECK(t.ball_side.energy_J == 6e-3);
  CHECK(t.long_contacts.count == 1);
  CHECK(t.frequency_per_s(t.total) == doctest::Approx(1.5));
  const auto ef = t.energy_fraction();
  CHECK(std::accumulate(ef.begin(), ef.end(), 0.0) == doctest::Approx(1.0));
  const auto af = t.angle_energy_fraction();
  CHECK(std::accumulate(af.begin(), af.end(), 0.0) == doctest::Approx(1.0));
  CHECK(af[5] == doctest::Approx(2e-3 / (8e-3 + 4e-6)));  // 29.9 deg in [25, 30)
  CHECK(af[6] == doctest::Approx(6e-3 / (8e-3 + 4e-6)));  // 30 deg in [30, 35)
  CHECK(t.fraction_at_or_above(1e-5) == doctest::Approx(2.0 / 3.0));  // 2e-3 and 6e-3 J, not 4e-6 J
  CHECK(t.fraction_at_or_above(1e-2) == 0.0);
  CHECK(t.impacts_at_angles(80, 90) == 1);  // 85 deg
  CHECK(t.impacts_at_angles(0, 30) == 1);   // 29.9 deg; 30 deg is in the next bin
  CHECK(t.impacts_at_angles(30, 80) == 1);  // 30 deg
  // energy bins: 2e-3 J falls in the decade bin of [1.78e-3, 3.16e-3)
  const auto edges = t.energy_edges_J();
  for (std::size_t k = 0; k + 1 < edges.size(); ++k)
    if (edges[k] <= 2e-3 && 2e-3 < edges[k + 1]) CHECK(ef[k] == doctest::Approx(1.0 / 3.0));
}

TEST_CASE("block-average error is zero for a steady rate and positive for an unsteady one") {
  Tallies steady(0.0, 4.0, 1.0, 1.0), bursty(0.0, 4.0, 1.0, 1.0);
  std::vector<Impact> a, b;
  for (int k = 0; k < 4; ++k) a.push_back({.t = k + 0.5, .dissipated_J = 1.0});
  b.push_back({.t = 0.5, .dissipated_J = 4.0});
  steady.consume(a);
  bursty.consume(b);
  CHECK(steady.rate_stderr_W() == doctest::Approx(0.0));
  CHECK(bursty.rate_stderr_W() == doctest::Approx(1.0));  // block rates 4,0,0,0: sd 2, / sqrt 4
}

TEST_CASE("error blocks are whole motion periods, so a rate that swings with the phase is not taken for noise") {
  const double period = 1 / 17.6;
  const BlockPlan a = block_plan(0.2, period);  // 3.52 periods: three blocks of one period
  CHECK(a.count == 3);
  CHECK(a.length_s == doctest::Approx(period));
  const BlockPlan b = block_plan(0.8, period);  // 14.08 periods: seven blocks of two periods
  CHECK(b.count == 7);
  CHECK(b.length_s == doctest::Approx(2 * period));
  const BlockPlan still = block_plan(0.8, 0.0);  // no motion: ten equal blocks
  CHECK(still.count == 10);
  CHECK(still.length_s == doctest::Approx(0.08));
  // Impacts whose energy follows the phase exactly, 100 per period over 14 periods: steady in
  // the mean, so whole-period blocks give no error; tenth-of-window blocks see the swing.
  std::vector<Impact> ims;
  for (int k = 0; k < 1400; ++k) {
    Impact im;
    im.t = (k + 0.5) * period / 100;
    im.dissipated_J = 1e-4 * (1.5 + std::sin(2 * M_PI * im.t / period));
    ims.push_back(im);
  }
  Tallies whole(0.0, 14 * period, 1e-5, period), tenth(0.0, 14 * period, 1e-5);
  whole.consume(ims);
  tenth.consume(ims);
  CHECK(whole.rate_W(whole.total) == doctest::Approx(tenth.rate_W(tenth.total)));
  CHECK(whole.rate_stderr_W() < 1e-6 * whole.rate_W(whole.total));
  CHECK(tenth.rate_stderr_W() > 0.01 * tenth.rate_W(tenth.total));
  // A run stopped after 7 of its 14 periods keeps whole-period blocks over the shorter window,
  // and its rate is the full run's.
  Tallies cut(0.0, 14 * period, 1e-5, period);
  cut.consume(std::span<const Impact>(ims.data(), 700));
  cut.end_window_at(7 * period);
  CHECK(cut.window_s() == doctest::Approx(7 * period));
  CHECK(cut.blocks().count == 7);
  CHECK(cut.blocks().length_s == doctest::Approx(period));
  CHECK(cut.rate_W(cut.total) == doctest::Approx(whole.rate_W(whole.total)));
  CHECK(cut.rate_stderr_W() < 1e-6 * cut.rate_W(cut.total));
}

TEST_CASE("contacts slower than the real-impact speed count in E_d but not as impacts, flags or not, and the spectra sum to 1 over real impacts") {
  Tallies t(0.0, 2.0, 1e-5, 0.5, SpectrumSettings{}, 0.01);  // real from 10 mm/s
  std::vector<Impact> im(7);
  im[0] = {.t = 0.1, .dissipated_J = 1e-3, .impact_angle_deg = 10, .v_n_m_s = 0.5};
  im[1] = {.t = 0.6, .dissipated_J = 0.0, .impact_angle_deg = 45, .v_n_m_s = 0.01};  // real (at the speed), dissipates nothing
  im[2] = {.t = 0.7, .dissipated_J = 2e-4, .impact_angle_deg = 60, .v_n_m_s = 0.2};
  im[3] = {.t = 1.1, .dissipated_J = 5e-4, .impact_angle_deg = 5, .v_n_m_s = 0.002, .flags = kImpactTcElastic};  // chatter, friction acted
  im[4] = {.t = 1.2, .dissipated_J = 1e-6, .impact_angle_deg = 0, .v_n_m_s = 0.001, .flags = kImpactReload};
  im[5] = {.t = 1.3, .dissipated_J = 3e-5, .impact_angle_deg = 80, .v_n_m_s = 0.0099, .flags = kImpactOpenAtEnd};  // slow, unflagged
  im[6] = {.t = 1.4, .dissipated_J = 0.0, .impact_angle_deg = 40, .v_n_m_s = 0.3, .flags = kImpactReload};  // flagged but fast: real
  t.consume(im);
  CHECK(t.total.count == 4);  // real impacts only
  CHECK(t.real.count == 4);
  CHECK(t.real.energy_J == test::rel(1.2e-3, 1e-12));
  CHECK(t.total.energy_J == test::rel(1.2e-3 + 5e-4 + 1e-6 + 3e-5, 1e-12));  // E_d: all of it
  CHECK(t.below_real_speed.count == 3);
  CHECK(t.below_real_speed.energy_J == test::rel(5e-4 + 1e-6 + 3e-5, 1e-12));
  CHECK(t.flagged_tc_elastic.count == 1);  // the flags are counted at any speed
  CHECK(t.flagged_tc_elastic.energy_J == 5e-4);
  CHECK(t.flagged_reload.count == 2);
  CHECK(t.flagged_reload.energy_J == test::rel(1e-6, 1e-12));
  CHECK(t.head_on.count == 1);  // the real head-on one; the slow head-on energy is in E_d_head_on all the same
  CHECK(t.head_on.energy_J == test::rel(1e-3 + 5e-4 + 1e-6, 1e-12));
  CHECK(t.frequency_per_s(t.total) == doctest::Approx(2.0));
  const auto ef = t.energy_fraction();
  const auto edges = t.energy_edges_J();
  REQUIRE(edges.size() == ef.size() + 1);
  CHECK(edges[0] == 0.0);
  CHECK(ef[0] == doctest::Approx(2.0 / 4.0));  // the 0 J impacts: a first bin of its own, [0, 1e-12)
  CHECK(std::accumulate(ef.begin(), ef.end(), 0.0) == doctest::Approx(1.0));
  const auto af = t.angle_energy_fraction(), ac = t.angle_count_fraction();
  CHECK(std::accumulate(af.begin(), af.end(), 0.0) == doctest::Approx(1.0));
  CHECK(std::accumulate(ac.begin(), ac.end(), 0.0) == doctest::Approx(1.0));
  CHECK(af[2] == doctest::Approx(1e-3 / 1.2e-3));  // 10 deg, real
  CHECK(af[1] == 0.0);                             // 5 deg: too slow, not in the spectrum
  CHECK(t.fraction_at_or_above(1e-5) == doctest::Approx(2.0 / 4.0));
}

TEST_CASE("block errors of the collision frequency, the mean energy per impact and the head-on share") {
  // Four one-second periods; blocks 1 and 3 get two impacts, 2 and 4 one: the frequency swings 2, 1, 2, 1.
  Tallies t(0.0, 4.0, 1e-5, 1.0);
  std::vector<Impact> im;
  for (int b = 0; b < 4; ++b) {
    im.push_back({.t = b + 0.2, .dissipated_J = 1.0, .impact_angle_deg = 10});
    if (b % 2 == 0) im.push_back({.t = b + 0.6, .dissipated_J = 3.0, .impact_angle_deg = 60});
  }
  t.consume(im);
  CHECK(t.frequency_per_s(t.total) == doctest::Approx(1.5));
  CHECK(t.frequency_stderr_per_s() == doctest::Approx(std::sqrt(1.0 / 3.0) / 2.0));  // sd of 2,1,2,1 / sqrt 4
  // Mean energy per block: 2, 1, 2, 1 J; head-on share per block: 1/4, 1, 1/4, 1.
  CHECK(t.mean_energy_stderr_J() == doctest::Approx(std::sqrt(1.0 / 3.0) / 2.0));
  CHECK(t.head_on_share_stderr() == doctest::Approx(0.75 * std::sqrt(1.0 / 3.0) / 2.0));
}

TEST_SUITE_END();
