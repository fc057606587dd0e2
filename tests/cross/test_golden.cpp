// Golden impact logs: a short run of each engine on two shipped scenes, hashed field by field.
// Any change of results, intended or not, changes the hash and fails here loudly (as Box2D's
// determinism test does). A change that is meant to move results updates the constants in the
// same commit and says why.
//
// 2026-12-17, soft engine: the balls are renumbered in space at every neighbour-list rebuild
// (docs/performance.md), which reorders the contact-force sums; the logs diverge from the
// first bed contacts on, as any reordering of round-off does in a granular flow. E_d moved
// within its error (the numbers are in docs/performance.md).
//
// 2026-12-17, event engine: per-ball event lists (a stale event or a cell crossing no longer
// re-predicts against every neighbour, so a contact's time is the one computed when its ball's
// arc began, not a re-computation later that differs in the last bits) and the wall-free proof
// before the root finder (its searches start at other times, so a wall contact's polished root
// differs within the solver's tolerance). The same number of impacts in both scenes; E_d
// within its error (docs/performance.md). Then the impact's contact point in the body frame by
// rotating the one vector (VialMotion::to_body) instead of building Q: only contact_x/y/z_m
// moved, by at most 2e-17 m, in 400 413 impacts of the 924-ball scene.
//
// 2026-12-17 (late night), both engines: the vial's translation takes one sincos per harmonic
// (sin(w t + phase) from sin(w t), cos(w t) and the phase's cosine and sine), which moves the
// wall's position by round-off; the soft engine's Walton stiffness takes its cube root from
// soft::cube_root (within 1 ulp, where glibc's cbrt is off by up to 3.3 ulp) and x =
// (S - S*).ds_t / (mu N |ds_t| - S*.ds_t) with one division. The event logs keep their impact
// counts; E_d of both engines moved within its error.
//
// 2026-12-18, both engines: the vial's motion takes its sines and cosines from sin_cos
// (core/sin_cos.hpp, within 1 ulp like glibc's, about a third fewer instructions and a shorter
// dependency chain), and sums the translation one harmonic at a time (sin_part sin(w t) +
// cos_part cos(w t)). The wall moves by round-off; the soft logs diverge from there, the event
// logs keep their impact counts. E_d within its error.
// 2026-12-18, event engine: the moving-wall finder polishes a contact by Newton's
// steps on its bracket as soon as the gap surely closes, instead of stepping up to the wall
// and calling Brent; the contact times move within the finder's tolerance (a thousandth of
// it), and the literal scene's dense log diverges from there (2148 -> 2177 impacts in 0.05 s).
// E_d within its error.
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cinttypes>
#include <cstdio>

TEST_SUITE_BEGIN("unit/cross/golden");

using namespace millsim;

namespace {
std::string digest_of(EngineKind kind, const std::string& config, double duration_s, std::size_t& count) {
  const Scene s = load_scene_file(test::source_path(config), {"run.duration_s=" + test::fmt(duration_s), "run.warmup_s=0"}).scene;
  auto eng = make_engine(kind, s);
  test::Collect sink;
  eng->advance_to(s.run.duration_s, sink);
  eng->flush_open_impacts(sink);
  count = sink.impacts.size();
  char b[20];
  std::snprintf(b, sizeof b, "%016" PRIx64, test::log_digest(sink.impacts));
  return b;
}
}  // namespace

TEST_CASE("golden impact logs: each engine's log on two shipped scenes is bit for bit the recorded one") {
  struct Case {
    EngineKind kind;
    const char* config;
    double duration_s;
    std::size_t impacts;
    const char* digest;
  };
  const Case cases[] = {
      {EngineKind::soft, "configs/spex8000.toml", 0.05, 1644, "e9e9c4e5d6c37b5e"},
      {EngineKind::event, "configs/spex8000.toml", 0.05, 1334, "5fac2e7fe6579847"},
      {EngineKind::soft, "configs/spex8000_literal.toml", 0.05, 3325, "78ff78231ae666d1"},
      {EngineKind::event, "configs/spex8000_literal.toml", 0.05, 1852, "0e36d510c0dbb4f3"},
  };
  for (const Case& c : cases) {
    CAPTURE(engine_name(c.kind));
    CAPTURE(c.config);
    std::size_t n = 0;
    const std::string d = digest_of(c.kind, c.config, c.duration_s, n);
    MESSAGE((std::string(engine_name(c.kind)) + " " + c.config + ": " + std::to_string(n) + " impacts, digest " + d));
    CHECK(n == c.impacts);
    CHECK(d == c.digest);
  }
}

TEST_SUITE_END();
