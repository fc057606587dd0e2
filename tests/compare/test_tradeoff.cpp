// The speed/accuracy tool: setting parsing, the comparison arithmetic, the choice of the
// cheapest setting, and a tiny end-to-end run that writes its tables.
#include "compare/tradeoff.hpp"
#include "engines/make_engine.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include <filesystem>
#include <fstream>
#include <sstream>

TEST_SUITE_BEGIN("unit/compare/tradeoff");

using namespace millsim;
using namespace millsim::compare;

namespace {
std::string message_of(const std::string& spec) {
  try {
    parse_setting(spec);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
TradeoffRow row(EngineKind e, double n_or_tc, double wall, double Ed, double stderr_W) {
  TradeoffRow r;
  r.setting.engine = e;
  if (e == EngineKind::soft) r.setting.steps_per_contact = n_or_tc;
  else r.setting.tc_scale = n_or_tc;
  r.ok = true;
  r.wall_s = wall;
  r.E_d_W = Ed;
  r.E_d_stderr_W = stderr_W;
  r.E_d_head_on_W = Ed / 4;
  r.collision_rate_per_s = 1000;
  r.mean_impact_energy_J = Ed / 1000;
  return r;
}
}  // namespace

TEST_CASE("tradeoff settings parse from engine:key=value lists and bad ones are named") {
  const NumericalSetting a = parse_setting("soft:n=200");
  CHECK(a.engine == EngineKind::soft);
  CHECK(a.steps_per_contact == 200);
  CHECK(a.stiffness_scale == 1);
  const NumericalSetting b = parse_setting("event:tc=0.1,tol=1e-12");
  CHECK(b.engine == EngineKind::event);
  CHECK(b.tc_scale == doctest::Approx(0.1));
  CHECK(b.root_tolerance == test::rel(1e-12, 1e-12));
  CHECK(parse_setting("soft:n=40,k_scale=0.01").overrides() ==
        std::vector<std::string>{"soft_sphere.steps_per_contact=40", "soft_sphere.stiffness_scale=0.01"});
  CHECK(parse_setting("event:tc=0").overrides().front() == "event_driven.tc_model=false");
  // the rule, and the window it defaults to
  CHECK(parse_setting("event:rule=ball").tc_rule == TcRule::ball);
  CHECK(parse_setting("event:rule=ball").tc_scale == 1);
  CHECK(std::isinf(parse_setting("event:tol=1e-6").tc_scale));  // the pair rule: no window
  CHECK(parse_setting("event:tol=1e-6").overrides().at(2) == "event_driven.tc_scale=inf");
  CHECK(parse_setting("event:rule=ball,tc=3").overrides() ==
        std::vector<std::string>{"event_driven.tc_model=true", "event_driven.tc_rule=ball", "event_driven.tc_scale=3",
                                 "event_driven.root_tolerance=1.0000000000000001e-09"});
  CHECK(message_of("event:rule=soft").find("must be rule=pair or rule=ball") != std::string::npos);
  CHECK(message_of("hard:n=1").find("must be soft or event") != std::string::npos);
  CHECK(message_of("soft:tc=1").find("unknown key \"tc\"") != std::string::npos);
  CHECK(message_of("event:tol=abc").find("\"tol=abc\" must be key=number") != std::string::npos);
  CHECK(message_of("soft:n=nan").find("must be key=number") != std::string::npos);
  // inf only as a window, and said so in the label
  CHECK(std::isinf(parse_setting("event:tc=inf").tc_scale));
  CHECK(parse_setting("event:tc=inf").label() == "event pair no window tol 1e-09");
  CHECK(parse_setting("event:tc=3").label() == "event pair tc x3 tol 1e-09");
  CHECK(message_of("event:tol=inf").find("\"tol=inf\" must be key=number") != std::string::npos);
  CHECK(message_of("event:tc=-inf").find("must be key=number") != std::string::npos);
  // The ladder: 8 steps-per-contact values, 2 stiffness scales, the first TC rule, the pair rule
  // at 5 windows (TC off among them) and with none (the default), 2 tolerances at the default.
  const std::vector<NumericalSetting> ladder = default_ladder();
  CHECK(ladder.size() == 19);
  const NumericalSetting shipped = parse_setting("event:");
  CHECK(std::count(ladder.begin(), ladder.end(), shipped) == 1);  // the engine's defaults are on it
}

TEST_CASE("tradeoff errors are relative to the reference, with the combined uncertainty") {
  const TradeoffRow ref = row(EngineKind::soft, 200, 100, 10.0, 0.1);
  TradeoffRow r = row(EngineKind::soft, 20, 10, 10.5, 0.2);
  compare_with_reference(r, ref);
  CHECK(r.err_E_d == doctest::Approx(0.05));
  CHECK(r.sigma_E_d == doctest::Approx(std::hypot(0.1, 0.2) / 10.0));
  CHECK(r.significant());  // 5 % against 2 x 2.24 %
  TradeoffRow same = ref;
  compare_with_reference(same, ref);
  CHECK(same.err_E_d == 0);
  CHECK(same.sigma_E_d == 0);
}

TEST_CASE("the cheapest setting within a tolerance skips the reference, failures and other engines") {
  const TradeoffRow ref = row(EngineKind::soft, 200, 100, 10.0, 0.05);
  std::vector<TradeoffRow> rows{ref, row(EngineKind::soft, 10, 5, 11.0, 0.05), row(EngineKind::soft, 40, 20, 10.1, 0.05),
                                row(EngineKind::event, 1, 1, 10.15, 0.05), row(EngineKind::event, 0, 0.5, 10.0, 0.05)};
  rows.back().ok = false;  // a failed run is never the answer, however cheap
  for (auto& r : rows) compare_with_reference(r, ref);
  const auto any = cheapest_within(rows, ref.setting, 0.02);
  REQUIRE(any);
  CHECK(any->setting.engine == EngineKind::event);
  const auto soft = cheapest_within(rows, ref.setting, 0.02, EngineKind::soft);
  REQUIRE(soft);
  CHECK(soft->setting.steps_per_contact == 40);
  CHECK_FALSE(cheapest_within(rows, ref.setting, 0.001));
}

TEST_CASE("a tiny tradeoff runs end to end and writes its tables") {
  const std::string dir = (std::filesystem::temp_directory_path() / "millsim_test_tradeoff").string();
  std::filesystem::remove_all(dir);
  TradeoffCommand a;
  a.scene = test::source_path("configs/spex8000.toml");
  a.output = dir;
  a.sets = {"balls.diameter_mm=9.52", "balls.total_mass_g=12.5"};
  a.duration = 0.03;
  a.warmup = 0.01;
  a.reference = "soft:n=40";
  a.settings = {"soft:n=10", "soft:n=40", "event:tc=1"};
  a.quiet = true;
  a.no_plots = true;
  CHECK(run_tradeoff(a) == 0);
  std::ifstream csv(dir + "/tradeoff.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  CHECK(lines == 1 + 3);  // header + three settings (the reference is one of them)
  std::ifstream md(dir + "/tradeoff.md");
  std::stringstream text;
  text << md.rdbuf();
  CHECK(text.str().find("soft n=40 (reference)") != std::string::npos);
  CHECK(text.str().find("For this scene, an E_d within 2 %") != std::string::npos);
}

TEST_SUITE_END();
