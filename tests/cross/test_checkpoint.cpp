// Checkpoints and exact resume: a restored engine, and a resumed run, continue bit
// for bit as the uninterrupted one; damaged or foreign checkpoints are refused with reasons.
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_file.hpp"
#include "io/vial_mesh.hpp"
#include "run/driver.hpp"
#include "run/session.hpp"
#include "core/scene_loader.hpp"
#include "millsim/version.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>

#include <algorithm>

#include <filesystem>
#include <fstream>

TEST_SUITE_BEGIN("unit/cross/checkpoint");

using namespace millsim;

namespace {

bool same_bits(std::span<const Vec3> a, std::span<const Vec3> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Two balls side by side, no friction, a vial that does not move.
const char* two_balls_still = R"(
[vial]
diameter_mm = 38.0
length_mm = 57.0
[motion]
frequency_hz = 0.0
[balls]
diameter_mm = 4.76
[[balls.at]]
position_mm = [-5.0, 0.0, 0.0]
velocity_m_s = [2.0, 0.3, 0.0]
[[balls.at]]
position_mm = [5.0, 0.0, 0.0]
velocity_m_s = [-1.5, 0.0, 0.4]
[material]
friction = 0.0
restitution = 0.8
)";

std::string temp(const char* name) { return (std::filesystem::temp_directory_path() / name).string(); }

}  // namespace

TEST_CASE("an engine restored from its saved state continues bit for bit (both engines)") {
  struct Case {
    const char* what;
    Scene scene;
    double t_save, t_end;
  };
  const Case cases[] = {
      // 56 balls, friction, the shaking tilted vial: cell grids, open contacts, tangential springs.
      {"SPEX 4.76 mm / 25 g", test::spex_scene(), 0.05, 0.08},
      // 924 balls: the soft cell grid and the event engine's cells with many moves.
      {"2.36 mm / 50 g", test::spex_scene({"balls.diameter_mm=2.36", "balls.total_mass_g=50"}), 0.003, 0.005},
      // Two balls, no friction, a still vial: all-pairs search, no spin.
      {"two balls, still, frictionless",
       test::scene_from(two_balls_still),
       0.2, 0.4},
  };
  for (const Case& c : cases)
    for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
      CAPTURE(c.what);
      CAPTURE(engine_name(kind));
      auto a = make_engine(kind, c.scene);
      test::Collect before, after_a, after_b;
      a->advance_to(c.t_save, before);
      StateWriter w;
      a->save_state(w);
      a->advance_to(c.t_end, after_a);
      a->flush_open_impacts(after_a);

      auto b = make_engine(kind, c.scene);
      StateReader r(w.bytes());
      b->load_state(r);
      CHECK(r.at_end());
      CHECK(b->time() == doctest::Approx(c.t_save).epsilon(1e-3));
      b->advance_to(c.t_end, after_b);
      b->flush_open_impacts(after_b);
      CHECK(after_a.impacts.size() > 0);
      CHECK(test::identical(after_a.impacts, after_b.impacts));
      CHECK(same_bits(a->balls().position, b->balls().position));
      CHECK(same_bits(a->balls().velocity, b->balls().velocity));
      CHECK(same_bits(a->balls().spin, b->balls().spin));
      CHECK(a->counters().events == b->counters().events);
      CHECK(a->counters().steps == b->counters().steps);
      CHECK(a->counters().extra == b->counters().extra);  // the engine's own counts (contact-steps, collisions, ...)
      const EnergyLedger la = a->ledger(), lb = b->ledger();
      CHECK(std::memcmp(&la, &lb, sizeof la) == 0);
    }
}

TEST_CASE("a run resumed from its last checkpoint gives the uninterrupted run's summary, series and impacts") {
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    const Scene s = test::spex_scene({"run.duration_s=0.1", "run.warmup_s=0.02"});
    const std::string h5_full = temp("millsim_ckpt_full.h5"), h5_part = temp("millsim_ckpt_part.h5");
    const std::string ckpt = checkpoint_path_for(h5_part);
    RunOutcome full;
    {
      auto e = make_engine(kind, s);
      H5RunWriter w(h5_full, RunAttributes{{kVersion, e->name(), scene_to_toml(s)}, "", s.run.seed});
      full = run_engine(*e, s, RunOptions{}, &w);
    }
    {  // the same run with checkpoints every 0.03 s: the last one, at 0.09 s, stays behind
      auto e = make_engine(kind, s);
      // 64-impact chunks: the checkpoint finds whole chunks in the file and the rest buffered
      H5RunWriter w(h5_part, RunAttributes{{kVersion, e->name(), scene_to_toml(s)}, "", s.run.seed}, 64);
      RunOptions o;
      o.checkpoint_every_s = 0.03;
      o.checkpoint_path = ckpt;
      const RunOutcome r = run_engine(*e, s, o, &w);
      CHECK(r.checkpoints == 3);
      CHECK(r.last_checkpoint_s == doctest::Approx(0.09).epsilon(1e-3));
    }
    const RunCheckpoint c = read_checkpoint_file(ckpt);
    CHECK(c.identity.engine == engine_name(kind));
    CHECK(c.impacts_in_file > 0);
    CHECK(c.impacts_in_file % 64 == 0);  // only whole chunks are in the file
    auto e = make_engine(kind, s);
    RunOutcome resumed;
    {
      auto w = H5RunWriter::resume(h5_part, c.resume_point(), 64);
      CHECK(w->impacts_written() == c.impacts_in_file);
      RunOptions o;
      o.resume = &c;
      resumed = run_engine(*e, s, o, w.get());
      const Tallies& T = *full.tallies;  // every impact: real and flagged, in and before the window
      CHECK(w->impacts_written() == T.real.count + T.below_real_speed.count + T.before_window);
    }
    const ValueList resumed_values = resumed.summary.to_values();
    for (const auto& [key, value] : full.summary.to_values().items) {
      if (key == "wall_time_s") continue;
      CAPTURE(key);
      const Value* v = resumed_values.find(key);
      REQUIRE(v != nullptr);
      const auto* x = std::get_if<double>(v);
      const auto* y = std::get_if<double>(&value);
      CHECK((x && y ? std::memcmp(x, y, sizeof *x) == 0 : *v == value));  // bits: NaN equals NaN
    }
    REQUIRE(resumed.series.columns.size() == full.series.columns.size());
    for (std::size_t k = 0; k < full.series.columns.size(); ++k) CHECK(resumed.series.columns[k].second == full.series.columns[k].second);
    std::filesystem::remove(h5_full);
    std::filesystem::remove(h5_part);
    std::filesystem::remove(ckpt);
  }
}

TEST_CASE("a checkpoint of another engine, another ball count, or cut short is refused with a reason") {
  const Scene s = test::spex_scene();
  auto soft = make_engine(EngineKind::soft, s);
  test::Collect sink;
  soft->advance_to(0.002, sink);
  StateWriter w;
  soft->save_state(w);

  auto event = make_engine(EngineKind::event, s);
  StateReader r1(w.bytes());
  CHECK(error_of([&] { event->load_state(r1); }).find("expected part 'event_driven/6', found 'soft_sphere'") != std::string::npos);

  auto fewer = make_engine(EngineKind::soft, test::spex_scene({"balls.total_mass_g=1.4"}));
  StateReader r2(w.bytes());
  CHECK(error_of([&] { fewer->load_state(r2); }).find("has 56 entries, the scene needs 3") != std::string::npos);

  const std::vector<std::uint8_t> cut(w.bytes().begin(), w.bytes().begin() + static_cast<long>(w.bytes().size() / 2));
  auto again = make_engine(EngineKind::soft, s);
  StateReader r3(cut);
  CHECK(error_of([&] { again->load_state(r3); }).find("truncated or damaged") != std::string::npos);

  // The header: another byte order (the mark's bytes reversed) and another format are refused.
  std::vector<std::uint8_t> swapped = w.bytes();
  std::reverse(swapped.begin() + 4, swapped.begin() + 8);
  CHECK(error_of([&] { StateReader r(swapped); }).find("another byte order") != std::string::npos);
  std::vector<std::uint8_t> newer = w.bytes();
  const std::uint32_t format = kStateFormat + 1;
  std::memcpy(newer.data(), &format, sizeof format);
  CHECK(error_of([&] { StateReader r(newer); })
            .find("format " + std::to_string(kStateFormat + 1) + ", this build reads format " + std::to_string(kStateFormat)) !=
        std::string::npos);
  CHECK(error_of([] { StateReader r(std::vector<std::uint8_t>{}); }).find("truncated or damaged") != std::string::npos);
}

TEST_CASE("reading a checkpoint that is missing, not HDF5, or a run file names the path and the reason") {
  CHECK(error_of([] { read_checkpoint_file("/nonexistent/x.checkpoint.h5"); }).find("cannot open the checkpoint") !=
        std::string::npos);
  const std::string junk = temp("millsim_junk.checkpoint.h5");
  std::ofstream(junk) << "not hdf5";
  CHECK(error_of([&] { read_checkpoint_file(junk); }).find(junk + ": cannot open the checkpoint") != std::string::npos);
  const std::string run_file = temp("millsim_plain_run.h5");
  { H5RunWriter w(run_file, RunAttributes{{kVersion, "soft", ""}, "", 1}); }
  CHECK(error_of([&] { read_checkpoint_file(run_file); }).find("not a millsim checkpoint of this format") != std::string::npos);
  CHECK(checkpoint_path_for("out/run.h5") == "out/run.checkpoint.h5");
  CHECK(checkpoint_path_for("out/run") == "out/run.checkpoint.h5");
  std::filesystem::remove(junk);
  std::filesystem::remove(run_file);
}

TEST_CASE("resuming into a run file of another scene, engine or version is refused, and the file is left as it was") {
  const Scene s = test::spex_scene({"run.duration_s=0.2"});
  auto e = make_engine(EngineKind::soft, s);
  const RunIdentity run = identity_of(*e, s);
  const std::string path = temp("millsim_other_scene.h5");
  auto file_of = [&](const RunIdentity& id) { H5RunWriter w(path, RunAttributes{id, "", 1}); };
  auto resume_error = [&](const RunIdentity& checkpoint_id, std::uint64_t impacts) {
    RunCheckpoint c;
    c.identity = checkpoint_id;
    c.impacts_in_file = impacts;
    return error_of([&] { Session session(*e, s, path, &c); });
  };
  file_of({run.version, run.engine, "[vial]\n"});
  CHECK(resume_error(run, 0).find("cannot resume into this file: it holds another scene") != std::string::npos);
  file_of({run.version, "event", run.scene_toml});
  CHECK(resume_error(run, 0).find("it holds a run of engine event, not soft") != std::string::npos);
  CHECK(resume_error({"0.0.1", run.engine, run.scene_toml}, 0).find(std::string("was written by millsim 0.0.1, this is millsim ") + kVersion) !=
        std::string::npos);
  file_of(run);
  CHECK(resume_error(run, 10).find("fewer than the 10 the checkpoint had written") != std::string::npos);
  const RunIdentity left = read_run_file_attributes(path).identity;  // the refusals changed nothing
  CHECK(left.scene_toml == run.scene_toml);
  CHECK(left.engine == run.engine);
  std::filesystem::remove(path);
}

TEST_CASE("a run killed while writing its /summary resumes: the resume reads the file's attributes, not its groups") {
  // A SIGKILL in the instant the summary is written can leave /summary holding a link to nothing
  // (the kill-during-frames CLI test met it once in a dozen runs). Made here by hand: the run
  // file's reader for `millsim info` reports the broken group, the resume does not read it.
  const Scene s = test::spex_scene({"run.duration_s=0.2"});
  auto e = make_engine(EngineKind::soft, s);
  const RunIdentity run = identity_of(*e, s);
  const std::string path = temp("millsim_killed_in_summary.h5");
  { H5RunWriter w(path, RunAttributes{run, "", 1}); }
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    const hid_t g = H5Gcreate2(f, "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(g >= 0);
    REQUIRE(H5Lcreate_soft("/nowhere", g, "E_d_W", H5P_DEFAULT, H5P_DEFAULT) >= 0);
    H5Gclose(g);
    H5Fclose(f);
  }
  CHECK(error_of([&] { (void)read_run_file_info(path); }).find("/summary") != std::string::npos);
  RunCheckpoint c;
  c.identity = run;
  CHECK(error_of([&] { Session session(*e, s, path, &c); }).empty());
  std::filesystem::remove(path);
}

TEST_SUITE_END();
