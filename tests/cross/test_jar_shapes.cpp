// The rounded rim and the capsule in both engines (core/cavity.hpp, docs/model.md §1): a ball
// sent at a point of each curved wall, in a still jar with neither gravity nor friction,
// rebounds along the analytic normal there, v' = v - (1 + e)(v . n) n, n pointing from the
// core cylinder's nearest point to the ball's centre at contact; and the impact is booked to
// the part it struck (the fillet and the hemisphere belong to the cap on their side).
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>

TEST_SUITE_BEGIN("unit/cross/jar_shapes");

using namespace millsim;

namespace {
using test::fmt;

struct Shot {
  std::string vial;  ///< the [vial] section's keys
  double a, b, tube;  ///< core radius, core half-length, fillet - r [m]
  double angle_rad;   ///< where on the curved wall: from the axis, about the core's rim
};

void check_rebound(const Shot& shot) {
  // The centre's place at contact, c* = (a + tube sin(angle), 0, b + tube cos(angle)), and the
  // normal there (towards the centre, from the wall); the ball starts at the jar's centre and
  // flies straight at c* at 1 m/s, obliquely to n (n points at the core's rim, not the centre).
  const Vec3 c_star(shot.a + shot.tube * std::sin(shot.angle_rad), 0, shot.b + shot.tube * std::cos(shot.angle_rad));
  const Vec3 n = -Vec3(std::sin(shot.angle_rad), 0, std::cos(shot.angle_rad));
  const Vec3 v = c_star.normalized();
  const double e = 0.7, t_hit = c_star.norm() / v.norm();
  const Vec3 expected = v - (1 + e) * v.dot(n) * n;
  const Scene s = test::scene_from(shot.vial + "[balls]\ndiameter_mm = " + fmt(2e3 * 0.003) + "\n[[balls.at]]\nposition_mm = [0, 0, 0]\n"
                                   "velocity_m_s = [" + fmt(v.x()) + ", 0, " + fmt(v.z()) + "]\n[material]\nfriction = 0\n"
                                   "restitution = 0.7\n[gravity]\nvector_m_s2 = [0, 0, 0]\n[run]\nduration_s = 1\nwarmup_s = 0\n");
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    const std::string name = engine_name(kind);
    CAPTURE(name);
    auto eng = make_engine(kind, s);
    test::Collect sink;
    eng->advance_to(t_hit + 2e-3, sink);  // 2 ms after the contact: about 1 mm back inside
    REQUIRE(sink.impacts.size() == 1);
    const Impact& im = sink.impacts[0];
    CHECK(im.kind == ImpactKind::ball_cap);
    CHECK(im.j == 2);  // the +a cap's side of the jar
    CHECK(im.t == doctest::Approx(t_hit).epsilon(1e-6));
    // the soft engine's first touch is interpolated inside a step, where the normal has turned a little
    CHECK(im.v_n_m_s == doctest::Approx(-v.dot(n)).epsilon(kind == EngineKind::event ? 1e-12 : 1e-5));
    const Vec3 after = eng->balls().velocity[0];
    MESSAGE(name << ": rebound off by " << (after - expected).norm() << " m/s of " << expected.norm());
    // The soft contact lasts about 20 us, while the ball slides along the curved wall and the
    // normal turns with it: 0.1 % of the speed.
    CHECK((after - expected).norm() < (kind == EngineKind::event ? 1e-12 : 2e-3));
  }
}

}  // namespace

TEST_CASE("a ball sent at a rounded rim rebounds along the fillet's analytic normal, in both engines") {
  // A 38 x 57 mm jar with 8 mm fillets, a 6 mm ball: a = 11 mm, b = 20.5 mm, tube = 5 mm; 45 deg
  // round the fillet.
  check_rebound({"[vial]\ndiameter_mm = 38\nlength_mm = 57\nshape = \"rounded\"\nfillet_mm = 8\n", 0.011, 0.0205, 0.005, M_PI / 4});
}

TEST_CASE("a ball sent at a capsule's hemispherical end rebounds along its radius, in both engines") {
  // A capsule 26 mm wide and 55 mm long, a 6 mm ball: a = 0, b = 14.5 mm, tube = 10 mm; 40 deg
  // from the pole.
  check_rebound({"[vial]\ndiameter_mm = 26\nlength_mm = 55\nshape = \"capsule\"\n", 0.0, 0.0145, 0.010, 40 * M_PI / 180});
}
