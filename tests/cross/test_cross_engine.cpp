// The two engines side by side on the same impacts.
#include "core/engine.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

using namespace millsim;

namespace {
using test::fmt;
struct Result {
  std::vector<Impact> impacts;
  Vec3 v, w;
};
Result run(EngineKind kind, const Scene& s) {
  auto eng = make_engine(kind, s);
  test::Collect sink;
  eng->advance_to(s.run.duration_s, sink);
  eng->flush_open_impacts(sink);
  return {sink.impacts, eng->balls().velocity[0], eng->balls().spin[0]};
}
}  // namespace

TEST_CASE("the same binary head-on impact dissipates the same energy in both engines (within 1 %)") {
  for (double e : {0.3, 0.6, 0.9}) {
    CAPTURE(e);
    const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml"), {"material.restitution=" + fmt(e)}).scene;
    const Result soft = run(EngineKind::soft, s), event = run(EngineKind::event, s);
    REQUIRE(soft.impacts.size() == 1);
    REQUIRE(event.impacts.size() == 1);
    CHECK(soft.impacts[0].dissipated_J == doctest::Approx(event.impacts[0].dissipated_J).epsilon(0.01));
  }
}

TEST_CASE("the default tangential restitution matches the soft engine's sticking impacts on a wall") {
  // A ball hits the +a cap at 2 to 30 deg from the normal with mu = 0.4: it sticks (no sliding).
  // Measured: the soft engine's beta falls from 0.59 (2 deg) to 0.49 (30 deg); the default 0.54
  // is their middle.
  // The soft engine's contact-point tangential velocity after the impact, -beta g_t, measures
  // its effective beta; the event engine's default beta0 is chosen to match it.
  for (double ang : {2.0, 5.0, 10.0, 20.0, 30.0}) {
  const double vn = 1.0, vt = std::tan(ang * M_PI / 180) * vn;
  const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 25.0]\nvelocity_m_s = [" +
                                   fmt(vt) + ", 0, " + fmt(vn) +
                                   "]\n[material]\nfriction = 0.4\nrestitution = 0.7\n[gravity]\nvector_m_s2 = [0, 0, 0]\n"
                                   "[run]\nduration_s = 0.004\nwarmup_s = 0\n");
  const Result soft = run(EngineKind::soft, s), event = run(EngineKind::event, s);
  const double r = s.balls.radius_m;
  const Vec3 n(0, 0, -1);  // from the +a cap towards the ball
  auto beta = [&](const Result& res) {
    const Vec3 g = res.v - r * res.w.cross(n);
    return -g.x() / vt;
  };
  MESSAGE(ang << " deg: effective tangential restitution: soft " << beta(soft) << ", event " << beta(event));
  CHECK(beta(event) == doctest::Approx(s.event.tangential_restitution).epsilon(1e-12));
  CHECK(std::fabs(beta(soft) - beta(event)) < 0.06);
  }
}
