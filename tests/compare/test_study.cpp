// A tiny study end to end through both engines: every output written, finished cells reused on
// a re-run, and shards merged into the same table as one run.
#include "compare/report.hpp"
#include "compare/runner.hpp"
#include "compare/study.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

TEST_SUITE_BEGIN("unit/compare/study");

using namespace millsim;
using namespace millsim::compare;
namespace fs = std::filesystem;

namespace {
std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}
fs::path tiny_study(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "tiny.toml";
  std::ofstream(p) << "[study]\nname = \"tiny\"\nengines = [\"soft\", \"event\"]\ndiameters_mm = [4.76, 9.52]\n"
                      "charge_ratios = [2.5, 5.0]\npowder_masses_g = [5.0]\nduration_s = 0.03\nwarmup_s = 0.01\n"
                   << "[[study.reading]]\nname = \"horizontal\"\nscene = \"" << test::source_path("configs/spex8000.toml")
                   << "\"\n";
  return p;
}
RunnerOptions quiet(const fs::path& out) {
  RunnerOptions o;
  o.out_dir = out.string();
  o.jobs = 2;
  o.progress = false;
  return o;
}
std::vector<CellResult> all(std::vector<std::optional<CellResult>> v) {
  std::vector<CellResult> out;
  for (auto& r : v) out.push_back(std::move(*r));
  return out;
}
}  // namespace

TEST_CASE("a tiny study runs end to end through both engines, writes every output, and reuses finished cells") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_study";
  fs::remove_all(base);
  const Study st = load_study(tiny_study(base).string(), false);
  const auto cells = expand_cells(st);
  REQUIRE(cells.size() == 8);  // 2 sizes x 2 loads x 2 engines
  CHECK(cells[0].ball_mass_g == doctest::Approx(12.5));
  const fs::path out = base / "out";
  auto first = all(run_cells(cells, quiet(out)));
  for (const auto& r : first) {
    CHECK_FALSE(r.reused);
    CHECK(fs::exists(r.h5_path));
    CHECK(r.summary.E_d_W > 0);
  }
  const std::string report = write_report(st, cells, first, out.string());
  for (const char* f : {"cells.csv", "report.md", "study.h5"}) CHECK(fs::exists(out / f));
  CHECK(report.find("E_d ∝ m_b") != std::string::npos);
  CHECK(report.find("How far do the engines agree?") != std::string::npos);
  CHECK(report.find("9.1") != std::string::npos);
  // The users' words: the largest specific power of the soft cells is the largest E_d / m_b.
  double most = 0;
  for (std::size_t k = 0; k < cells.size(); ++k)
    if (cells[k].engine == EngineKind::soft)
      most = std::max(most, first[k].summary.E_d_W / (1e-3 * first[k].summary.total_ball_mass_g));
  const auto users = report.find("## In the users' words");
  REQUIRE(users != std::string::npos);
  char text[32];
  std::snprintf(text, sizeof text, "%.4g |", most);
  CHECK(report.find("| horizontal | soft | ", users) != std::string::npos);
  CHECK(report.find(text, users) != std::string::npos);
  // re-running reuses every finished cell, with the same numbers
  auto second = all(run_cells(cells, quiet(out)));
  for (std::size_t k = 0; k < cells.size(); ++k) {
    CHECK(second[k].reused);
    CHECK(second[k].summary.E_d_W == first[k].summary.E_d_W);
  }
  // a changed setting changes the key: the cell runs again
  Study st2 = st;
  st2.readings[0].duration_s = 0.031;  // each reading holds its window once the study is loaded
  CHECK(expand_cells(st2)[0].key != cells[0].key);
}

TEST_CASE("shards merged give the same cells.csv as one run") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_shards";
  fs::remove_all(base);
  const Study st = load_study(tiny_study(base).string(), false, {"event"});
  const auto cells = expand_cells(st);
  REQUIRE(cells.size() == 4);
  const auto single = all(run_cells(cells, quiet(base / "single")));
  write_report(st, cells, single, (base / "single").string());
  for (int k = 1; k <= 2; ++k) {
    RunnerOptions o = quiet(base / ("shard" + std::to_string(k)));
    o.shard_k = k, o.shard_n = 2;
    const auto part = run_cells(cells, o);
    for (const auto& c : cells) CHECK(part[c.index].has_value() == (static_cast<int>(c.index % 2) == k - 1));
  }
  std::vector<CellResult> merged;
  for (const auto& c : cells) {
    auto r = load_cell_result((base / "shard1").string(), c);
    if (!r) r = load_cell_result((base / "shard2").string(), c);
    REQUIRE(r.has_value());
    merged.push_back(std::move(*r));
  }
  write_report(st, cells, merged, (base / "merged").string());
  CHECK(read(base / "merged" / "cells.csv") == read(base / "single" / "cells.csv"));
}

TEST_CASE("study validation: a grid too large, an unknown reading, a missing mass list, seeds that are not whole") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_study_bad";
  fs::create_directories(base);
  auto err = [&](const std::string& body) {
    const fs::path p = base / "s.toml";
    std::ofstream(p) << body;
    try {
      load_study(p.string(), true);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string reading = "[[study.reading]]\nscene = \"x.toml\"\n";
  CHECK(err("[study]\ndiameters_mm = [1, 2]\ntotal_masses_g = [1, 2]\nmax_cells = 3\n" + reading).find("more than study.max_cells") !=
        std::string::npos);
  CHECK(err("[study]\ndiameters_mm = [1]\n" + reading).find("exactly one of charge_ratios") != std::string::npos);
  CHECK(err("[study]\ndiameters_mm = [1]\ntotal_masses_g = [1]\n" + reading + "[study.quick]\nreadings = [\"nope\"]\n")
            .find("unknown reading") != std::string::npos);
  CHECK(err("[study]\ndiameters_mm = [1]\ntotal_masses_g = [1]\nengines = [\"hard\"]\n" + reading).find("unknown engine") !=
        std::string::npos);
  CHECK(err("[study]\ndiameters_mm = [1]\ntotal_masses_g = [1]\nfigures = \"plot.py\"\n" + reading).find("plot_knob.py") !=
        std::string::npos);
  // Seeds are whole numbers >= 0, in the study and in its quick tables alike.
  CHECK(err("[study]\ndiameters_mm = [1]\ntotal_masses_g = [1]\nseeds = [1.5]\n" + reading).find("study.seeds") !=
        std::string::npos);
  CHECK(err("[study]\ndiameters_mm = [1]\ntotal_masses_g = [1]\n" + reading + "[study.quick]\nseeds = [-1]\n")
            .find("study.quick.seeds") != std::string::npos);
}

TEST_CASE("a reading's own engines, window and restitution model; quick readings replace the study's; bad ones named") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_study_readings";
  fs::create_directories(base);
  const std::string scene = test::source_path("configs/spex8000.toml");
  const std::string head = "[study]\ndiameters_mm = [4.76]\ncharge_ratios = [2.5, 5]\npowder_masses_g = [2]\nduration_s = 0.3\n"
                           "warmup_s = 0.1\n";
  auto study = [&](const std::string& body) {
    const fs::path p = base / "s.toml";
    std::ofstream(p) << head << body;
    return p.string();
  };
  const std::string two = "[[study.reading]]\nname = \"a\"\nscene = \"" + scene +
                          "\"\n[[study.reading]]\nname = \"b\"\nscene = \"" + scene +
                          "\"\nengines = [\"event\"]\nduration_s = 0.5\nwarmup_s = 0.2\nrestitution_model = \"coverage\"\n"
                          "findings = false\n";
  const Study st = load_study(study(two), false);
  REQUIRE(st.readings.size() == 2);
  CHECK(st.readings[0].engines.size() == 2);  // the study's
  CHECK(st.readings[0].duration_s == 0.3);
  CHECK(st.readings[1].engines == std::vector<EngineKind>{EngineKind::event});
  CHECK(st.readings[1].duration_s == 0.5);
  CHECK_FALSE(st.readings[1].findings);
  const auto cells = expand_cells(st);
  REQUIRE(cells.size() == 2 * 2 + 2);  // reading a: 2 loads x 2 engines; b: 2 loads x event
  CHECK(cells[4].scene.run.duration_s == 0.5);
  CHECK(cells[4].scene.run.warmup_s == 0.2);
  // Coverage: C_R / d mapped onto [0.5, 0.8], so the two loads take the two ends.
  CHECK(cells[4].restitution == doctest::Approx(0.5));
  CHECK(cells[5].restitution == doctest::Approx(0.8));
  CHECK(cells[0].restitution == 0.7);
  // [[study.quick.reading]] replaces the readings with --quick only.
  const std::string quick = "[[study.reading]]\nname = \"a\"\nscene = \"" + scene +
                            "\"\n[[study.quick.reading]]\nname = \"q\"\nscene = \"" + scene + "\"\nengines = [\"soft\"]\n";
  CHECK(load_study(study(quick), true).readings.at(0).name == "q");
  CHECK(load_study(study(quick), false).readings.at(0).name == "a");
  auto err = [&](const std::string& body) {
    try {
      load_study(study(body), true);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string r = "[[study.reading]]\nscene = \"" + scene + "\"\n";
  CHECK(err(r + "duration_s = 0.5\n").find("a reading's window needs duration_s and warmup_s") != std::string::npos);
  CHECK(err(r + "duration_s = 0.1\nwarmup_s = 0.2\n").find("must be longer than warmup_s") != std::string::npos);
  CHECK(err(r + "restitution_model = \"powder\"\n").find("must be \"fixed\" or \"coverage\"") != std::string::npos);
  CHECK(err(r + "engines = [\"hard\"]\n").find("unknown engine") != std::string::npos);
  CHECK(err(r + "findings = 1\n").find("must be true or false") != std::string::npos);
  fs::remove_all(base);
}

TEST_CASE("a study with one size and two loads reports every verdict it cannot test as not testable, with the reason") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_untestable";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path p = base / "small.toml";
  std::ofstream(p) << "[study]\nname = \"small\"\nengines = [\"soft\", \"event\"]\ndiameters_mm = [4.76]\n"
                      "charge_ratios = [2.5, 5.0]\npowder_masses_g = [5.0]\nduration_s = 0.03\nwarmup_s = 0.01\n"
                   << "[[study.reading]]\nname = \"horizontal\"\nscene = \"" << test::source_path("configs/spex8000.toml") << "\"\n";
  const Study st = load_study(p.string(), false);
  const auto cells = expand_cells(st);
  REQUIRE(cells.size() == 4);
  // The report needs no run: results made up so that both engines agree, E_d ∝ m_b exactly.
  std::vector<CellResult> results(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    RunSummary& s = results[k].summary;
    s.n_balls = static_cast<long long>(cells[k].ball_mass_g / 0.44);
    s.total_ball_mass_g = 0.44 * static_cast<double>(s.n_balls), s.measured_s = 1.0;
    s.E_d_W = 0.4 * cells[k].ball_mass_g, s.E_d_stderr_W = 0.01 * s.E_d_W;
    s.collision_rate_per_s = 1000.0 * static_cast<double>(s.n_balls), s.collision_rate_stderr_per_s = 0.02 * s.collision_rate_per_s;
    s.mean_impact_energy_J = 1e-3, s.mean_impact_energy_stderr_J = 1e-5;
    s.head_on_dissipation_share = 0.3, s.head_on_dissipation_share_stderr = 0.01;
    s.E_d_head_on_W = 0.3 * s.E_d_W, s.E_d_glancing_W = 0.7 * s.E_d_W;
    s.impacts = 1000, s.impacts_head_on = 200, s.impacts_grazing_80_90 = 700;
  }
  const std::string report = write_report(st, cells, results, (base / "out").string());
  CHECK(report.find("not testable (2 load(s) with a positive E_d; a slope's interval needs 3)") != std::string::npos);
  CHECK(report.find("nearly independent of ball size: **not testable** (pooled slope 1.000 not testable; per size not testable; size spread not testable)") != std::string::npos);
  CHECK(report.find("number of balls at each size (real impacts; the band 1 ± 0.1): **not testable** (fewer than 3 ball counts at every size)") != std::string::npos);
  CHECK(report.find("most real impacts at 80–90° (at each size the load nearest the paper's C_R 5, m_p 2 g (10 g of balls)): **not testable** (growth with size not testable; ~10 % at the largest not testable; 80–90° majority at every size holds)") != std::string::npos);  // 9.3
  CHECK(report.find("**cannot tell**") == std::string::npos);
  CHECK(report.find("**not testable** (the study has no 2.36 mm or 9.52 mm balls)") != std::string::npos);  // 9.4
  CHECK(report.find("FAIL") == std::string::npos);
  CHECK(report.find("**fails**") == std::string::npos);
  CHECK(report.find("2 of 2 cells agree on all four") != std::string::npos);
  fs::remove_all(base);
}

TEST_CASE("a finding fails when one size fails though the pooled slope holds, and the summary row says so with the reason") {
  const fs::path base = fs::temp_directory_path() / "millsim_test_summary_agrees";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path p = base / "two.toml";
  std::ofstream(p) << "[study]\nname = \"two\"\nengines = [\"event\"]\ndiameters_mm = [4.76, 9.52]\n"
                      "total_masses_g = [10.0, 20.0, 40.0]\nduration_s = 0.03\nwarmup_s = 0.01\n"
                   << "[[study.reading]]\nname = \"horizontal\"\nscene = \"" << test::source_path("configs/spex8000.toml") << "\"\n";
  const Study st = load_study(p.string(), false);
  const auto cells = expand_cells(st);
  REQUIRE(cells.size() == 6);
  // Made up: E_d = 0.4 m_b exactly at 4.76 mm; at 9.52 mm E_d grows as m_b^1.3, through the
  // same E_d at the middle load, so that the pooled slope stays near 1.
  std::vector<CellResult> results(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    RunSummary& s = results[k].summary;
    const double mb = cells[k].ball_mass_g;
    s.total_ball_mass_g = mb, s.n_balls = static_cast<long long>(mb), s.measured_s = 1.0;
    s.E_d_W = cells[k].diameter_mm < 5 ? 0.4 * mb : 0.4 * 20 * std::pow(mb / 20, 1.3);
    s.E_d_stderr_W = 0.002 * s.E_d_W;
    s.collision_rate_per_s = 100.0 * mb, s.collision_rate_stderr_per_s = 0.01 * s.collision_rate_per_s;
    s.head_on_dissipation_share = 0.3, s.head_on_dissipation_share_stderr = 0.01;
    s.impacts = 1000, s.impacts_head_on = 200, s.impacts_grazing_80_90 = 700;
  }
  const std::string report = write_report(st, cells, results, (base / "out").string());
  const auto pts = average_over_seeds(cells, results);
  const Findings F = findings_of(st, pts, "horizontal", EngineKind::event);
  CHECK(F.v91.outcome == Outcome::fails);
  CHECK(F.v91.reason.find("per size holds, fails") != std::string::npos);
  CHECK(F.v92.outcome == Outcome::holds);  // f = 100 N exactly at both sizes
  // The summary row carries the same words and reasons as the finding it summarises.
  CHECK(report.find("| **fails**: " + F.v91.reason + " |") != std::string::npos);
  CHECK(report.find("| horizontal | event | 9.52 mm |") != std::string::npos);
  const auto lines = verdict_lines(st, pts);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0].find("9.1 E_d ∝ m_b fails (" + F.v91.reason + ")") != std::string::npos);
  fs::remove_all(base);
}

TEST_SUITE_END();
