// The run layer's observers: a new tally is one observer, registered with the driver; it sees
// every impact and takes part in checkpoints like the built-in ones.
#include "core/scene_loader.hpp"
#include "engines/make_engine.hpp"
#include "run/driver.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>

TEST_SUITE_BEGIN("unit/run/observers");

using namespace millsim;

namespace {
/// A made-up tally: the mean normal impact speed over the measuring window [m/s]. The whole of
/// it is this class and its registration in RunOptions::extra_observers.
class MeanImpactSpeed final : public Observer {
 public:
  explicit MeanImpactSpeed(double warmup_s) : warmup_s_(warmup_s) {}
  void on_impacts(std::span<const Impact> impacts) override {
    for (const Impact& im : impacts)
      if (im.t >= warmup_s_) sum_ += im.v_n_m_s, ++count_;
  }
  void save(StateWriter& out) const override { out.put(sum_), out.put(count_); }
  void load(StateReader& in) override { in.get(sum_), in.get(count_); }
  void finish(const RunContext&, RunOutcome& out) override {
    out.summary.engine_values.emplace_back("mean_impact_speed_m_s", count_ ? sum_ / static_cast<double>(count_) : NAN);
  }

 private:
  double warmup_s_, sum_ = 0;
  std::uint64_t count_ = 0;
};

/// Every impact the driver hands out, for comparison.
class Everything final : public Observer {
 public:
  void on_impacts(std::span<const Impact> impacts) override { log.insert(log.end(), impacts.begin(), impacts.end()); }
  std::vector<Impact> log;
};
}  // namespace

TEST_CASE("a made-up tally is one observer: the mean impact speed of the binary head-on impact is the approach speed, 2 m/s") {
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml")).scene;
    auto engine = make_engine(kind, s);
    MeanImpactSpeed speed(s.run.warmup_s);
    RunOptions opts;
    opts.extra_observers = {&speed};
    const RunOutcome out = run_engine(*engine, s, opts, nullptr);
    CHECK(out.summary.impacts == 1);
    CHECK(out.summary.engine_value("mean_impact_speed_m_s") == doctest::Approx(2.0).epsilon(1e-3));
  }
}

TEST_CASE("an added observer sees the same impacts as the tallies, and a resumed run restores its state") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {"run.duration_s=0.06", "run.warmup_s=0.02"}).scene;
  const std::string ckpt = (std::filesystem::temp_directory_path() / "millsim_observer.checkpoint.h5").string();
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    Everything all;
    MeanImpactSpeed full_speed(s.run.warmup_s);
    RunOptions opts;
    opts.extra_observers = {&all, &full_speed};
    opts.checkpoint_every_s = 0.03;
    opts.checkpoint_path = ckpt;
    auto engine = make_engine(kind, s);
    const RunOutcome full = run_engine(*engine, s, opts, nullptr);
    std::uint64_t in_window = 0;
    for (const Impact& im : all.log) in_window += im.t >= s.run.warmup_s && is_real_impact(im, real_impact_speed_m_s(s));  // the summary counts real impacts
    CHECK(static_cast<long long>(in_window) == full.summary.impacts);
    // Resume from the checkpoint at 0.03 s, with a fresh observer: its state comes back.
    const RunCheckpoint c = read_checkpoint_file(ckpt);
    MeanImpactSpeed resumed_speed(s.run.warmup_s);
    RunOptions again;
    again.extra_observers = {&all, &resumed_speed};
    again.resume = &c;
    auto fresh = make_engine(kind, s);
    const RunOutcome resumed = run_engine(*fresh, s, again, nullptr);
    const double a = full.summary.engine_value("mean_impact_speed_m_s"), b = resumed.summary.engine_value("mean_impact_speed_m_s");
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    CHECK(resumed.summary.impacts == full.summary.impacts);
  }
  std::filesystem::remove(ckpt);
}

TEST_CASE("a summary read back from its values is the same summary, a missing field is refused, not NaN") {
  const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml")).scene;
  auto engine = make_engine(EngineKind::event, s);
  const RunOutcome out = run_engine(*engine, s, RunOptions{}, nullptr);
  ValueList values = out.summary.to_values();
  const std::optional<RunSummary> back = RunSummary::from_values(values);
  REQUIRE(back);
  CHECK(to_json(back->to_values()) == to_json(values));
  CHECK_THROWS_AS(out.summary.engine_value("no_such_counter"), std::out_of_range);
  CHECK_THROWS_AS(out.summary.number("no_such_field"), std::out_of_range);
  values.items.erase(values.items.begin() + 3);  // total_ball_mass_g
  CHECK_FALSE(RunSummary::from_values(values));
}

TEST_SUITE_END();

TEST_CASE("the summary in the users' words: specific power per kg of balls and per g of powder, the dose over a milling time") {
  Scene s = load_scene_file(test::source_path("configs/planetary_pm100.toml"), {"run.duration_s=0.06", "run.warmup_s=0.02"}).scene;
  auto engine = make_engine(EngineKind::event, s);
  const RunOutcome without = run_engine(*engine, s, RunOptions{}, nullptr);
  const RunSummary& a = without.summary;
  REQUIRE(a.E_d_W > 0);
  const double m_b_kg = s.balls.total_mass_kg(), m_p_g = 1e3 * s.powder_mass_kg;
  CHECK(a.specific_power_balls_W_per_kg == doctest::Approx(a.E_d_W / m_b_kg).epsilon(1e-14));
  CHECK(a.specific_power_powder_W_per_g == doctest::Approx(a.E_d_W / m_p_g).epsilon(1e-14));
  CHECK(a.energy_dose_per_hour_J_per_g == doctest::Approx(3600 * a.E_d_W / m_p_g).epsilon(1e-14));
  CHECK_FALSE(a.energy_dose_J_per_g.has_value());  // no milling time given: the dose per hour only
  s = load_scene_file(test::source_path("configs/planetary_pm100.toml"),
                      {"run.duration_s=0.06", "run.warmup_s=0.02", "powder.milling_time_min=90"})
          .scene;
  auto again = make_engine(EngineKind::event, s);
  const RunSummary b = run_engine(*again, s, RunOptions{}, nullptr).summary;
  CHECK(b.E_d_W == a.E_d_W);  // the milling time changes no physics
  REQUIRE(b.energy_dose_J_per_g.has_value());
  CHECK(*b.energy_dose_J_per_g == doctest::Approx(1.5 * b.energy_dose_per_hour_J_per_g).epsilon(1e-14));
  CHECK(*b.milling_time_s == 5400.0);
  // Without powder there is no dose: NaN, not a number made up.
  s = load_scene_file(test::source_path("configs/planetary_pm100.toml"), {"run.duration_s=0.06", "run.warmup_s=0.02", "powder.mass_g=0"}).scene;
  auto dry = make_engine(EngineKind::event, s);
  const RunSummary c = run_engine(*dry, s, RunOptions{}, nullptr).summary;
  CHECK(std::isnan(c.specific_power_powder_W_per_g));
  CHECK(std::isnan(c.energy_dose_per_hour_J_per_g));
  CHECK(c.specific_power_balls_W_per_kg > 0);
}
