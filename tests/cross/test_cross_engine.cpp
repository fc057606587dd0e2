// The two engines side by side on the same impacts.
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

TEST_SUITE_BEGIN("unit/cross/cross_engine");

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
    CHECK(soft.impacts[0].dissipated_J == test::rel(event.impacts[0].dissipated_J, 0.01));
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
  CHECK(std::fabs(beta(soft) - beta(event)) < 0.06);
  }
}

namespace {
/// A 4.76 mm ball sliding at 1 m/s, without spin, set down 0.1 mm above the floor (-a cap) of a
/// still upright vial wide enough that it never reaches the side in 0.2 s.
Scene sliding_ball(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> o = {"material.friction=0.4", "material.restitution=0.7", "run.duration_s=0.2", "run.warmup_s=0"};
  o.insert(o.end(), extra.begin(), extra.end());
  return test::scene_from("[vial]\ndiameter_mm = 600\nlength_mm = 57\n[motion.precession]\naxis = \"z\"\n"
                          "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -26.02]\n"
                          "velocity_m_s = [1, 0, 0]\n",
                          o);
}
}  // namespace

TEST_CASE("a ball sliding at 1 m/s on a still floor comes to roll at 5/7 of that speed in both engines (within 1 %)") {
  // Coulomb friction mu m g slows the centre and spins the ball up until the contact point stops
  // slipping; angular momentum about the contact point is kept, so v = 5/7 v0 (I = 2/5 m r^2).
  // It takes (2/7) v0 / (mu g) = 0.073 s.
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    const Scene s = sliding_ball();
    const Result r = run(kind, s);
    const double r_m = s.balls.radius_m;
    CHECK(r.v.x() == doctest::Approx(5.0 / 7.0).epsilon(0.01));
    // rolling: the contact point is at rest, v_x = omega_y r, within 0.3 % of v (sliding would
    // leave 0.29 m/s). The event ball's chatter below the real-impact speed is the contact going
    // on, tangentially elastic (beta = +1), so it keeps the slip it had when its bounces fell
    // below that speed: 1.1 mm/s here, its sign turning at each bounce.
    CHECK(std::fabs(r.v.x() - r.w.y() * r_m) < 2e-3);
    CHECK(std::fabs(r.v.z()) < 0.01);
  }
}

TEST_CASE("the first TC rule (per ball, elastic and smooth) never lets a sliding ball roll: the pair rule is what does") {
  // Kept measurable (event_driven.tc_rule = "ball"): its chatter on the floor is frictionless.
  const Scene s = sliding_ball({"event_driven.tc_rule=ball"});
  const Result r = run(EngineKind::event, s);
  MESSAGE("per-ball TC rule: v = " << r.v.x() << " m/s after 0.2 s");
  CHECK(r.v.x() > 0.85);                                   // 5/7 = 0.714 would be rolling
  CHECK(r.v.x() - r.w.y() * s.balls.radius_m > 0.1);       // and the contact point still slips
}

TEST_CASE("a ball spinning at 300 rad/s moving straight onto a cap is recorded head-on (under 1 deg), its slip speed r w apart") {
  // docs/model.md §3: the impact angle is that of the centres' relative velocity; the contact point's
  // slip (here r w = 0.714 m/s, which the old definition turned into 35.5 deg) is v_slip_m_s.
  const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, 25.0]\n"
                                   "velocity_m_s = [0, 0, 1]\nspin_rad_s = [300, 0, 0]\n[material]\nfriction = 0.4\n"
                                   "restitution = 0.7\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 0.004\nwarmup_s = 0\n");
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    const Result r = run(kind, s);
    REQUIRE(!r.impacts.empty());
    const Impact& im = r.impacts[0];
    CHECK(im.kind == ImpactKind::ball_cap);
    CHECK(im.impact_angle_deg < 1.0);
    CHECK(im.v_n_m_s == doctest::Approx(1.0).epsilon(1e-3));
    CHECK(im.v_slip_m_s == doctest::Approx(300 * s.balls.radius_m).epsilon(1e-3));
  }
}

TEST_CASE("a ball dropped on a still floor makes real impacts while it bounces, and none once it rests") {
  // Dropped from 1 mm, e = 0.7: it lands at sqrt(2 g h) = 0.14 m/s, and each bounce keeps 0.7 of
  // the speed. A still vial's real-impact speed is 1 % of a fall along the vial, sqrt(2 g L) =
  // 1.06 m/s, so 10.6 mm/s: the landings at 0.14 x 0.7^k for k = 0 ... 7 (7.2 ... 11.5 mm/s
  // below and above it) are real, 8 of them in both engines. What follows is the contact going
  // on (soft: reloads of a contact that never separates; event: TC-elastic chatter), slower
  // than that and not counted.
  const Scene s = test::scene_from("[vial]\ndiameter_mm = 38\nlength_mm = 57\n[motion.precession]\naxis = \"z\"\n"
                                   "[balls]\ndiameter_mm = 4.76\n[[balls.at]]\nposition_mm = [0, 0, -25.12]\n"
                                   "velocity_m_s = [0, 0, 0]\n[material]\nfriction = 0.4\nrestitution = 0.7\n"
                                   "[run]\nduration_s = 0.5\nwarmup_s = 0\n");
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    CAPTURE(engine_name(kind));
    const Result r = run(kind, s);
    const double v_real = real_impact_speed_m_s(s);
    CHECK(v_real == doctest::Approx(0.01 * std::sqrt(2 * 9.81 * 0.057)));
    std::size_t bouncing = 0, resting = 0, flagged_resting = 0;
    for (const Impact& im : r.impacts) {
      if (im.t < 0.2) bouncing += is_real_impact(im, v_real);
      else resting += is_real_impact(im, v_real), flagged_resting += !is_real_impact(im, v_real);
    }
    MESSAGE(std::string(engine_name(kind)) << ": " << bouncing << " real impacts while bouncing, " << resting << " real and "
                              << flagged_resting << " flagged contacts after 0.2 s");
    CHECK(bouncing == 8);
    CHECK(resting == 0);
    CHECK(flagged_resting > 100);
  }
}

TEST_SUITE_END();
