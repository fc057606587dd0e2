// Golden impact logs: a short run of each engine on two shipped scenes, hashed field by field.
// Any change of results, intended or not, changes the hash and fails here loudly (as Box2D's
// determinism test does). A change that is meant to move results updates the constants in the
// same commit, and its message says why and by how much E_d moved. A reordering of round-off
// (a sum taken in another order, a sine from another routine) is such a change: in a granular
// flow the logs diverge from the first bed contacts on, while E_d moves within its error.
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
      {EngineKind::soft, "configs/spex8000.toml", 0.05, 1644, "49ae69f8ae26e292"},
      {EngineKind::event, "configs/spex8000.toml", 0.05, 1322, "2c1d16d5bd76ea5c"},
      {EngineKind::soft, "configs/spex8000_literal.toml", 0.05, 3325, "86caba7c66757592"},
      {EngineKind::event, "configs/spex8000_literal.toml", 0.05, 2147, "5212d3c5a0475ecf"},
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
