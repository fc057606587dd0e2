// The event engine's walls as a part (event_driven/jar_walls): the next wall event is the
// predictors' (the closed form for a still jar, the moving search over the horizon), a search
// on an unchanged arc is not made again, and a contact's geometry puts a ball back on the wall.
#include "core/scene_loader.hpp"
#include "event_driven/jar_walls.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>

TEST_SUITE_BEGIN("unit/event_driven/jar_walls");

using namespace millsim;
using namespace millsim::event;

TEST_CASE("jar walls, still: the next contact is the closed form's, found once per arc") {
  const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\ncount = 1\n");
  const double r = s.balls.radius_m;
  JarWalls walls(s, 1, r, s.gravity_m_s2);
  REQUIRE_FALSE(walls.moving());
  CHECK(walls.horizon_s() == 0.0);
  const VialState v = walls.motion().at(0.0);
  const BallArc arc{v.centre + Vec3(0.002, 0.001, 0.0), Vec3(0.3, -0.2, 0.1), 0.0};
  const CavityLimits lim{s.vial.radius_m - r, 0.5 * s.vial.length_m - r};
  const WallHit expect = predict_wall_still(v.centre, v.axis, lim, arc, s.gravity_m_s2, 0.0);
  REQUIRE(expect.t < kNever);
  const WallNext first = walls.next(0, 7, 0.0, arc, kNever);
  CHECK(first.t == expect.t);
  CHECK(first.wall == expect.wall);
  // An earlier event of the ball's own (a pair) hides it; the same arc later still has it.
  CHECK(walls.next(0, 7, 0.0, arc, 0.5 * expect.t).t == kNever);
  CHECK(walls.next(0, 7, 0.1 * expect.t, arc, kNever).t == expect.t);
  CHECK(walls.counts.root_searches == 0);  // no search for a still jar
  // The touch: the centre 1 um through the side wall is put back on it, and counted.
  const double tol = s.event.root_tolerance * r;
  REQUIRE(tol < 1e-6);
  const Vec3 radial = (v.axis.unitOrthogonal()).normalized();
  Vec3 x = v.centre + (lim.side + 1e-6) * radial;
  const WallTouch t = walls.touch(x, 0, 0.0);
  CHECK(walls.counts.corrections == 1);
  CHECK(((x - v.centre).norm()) == doctest::Approx(lim.side).epsilon(1e-12));
  CHECK(t.n.dot(radial) == doctest::Approx(-1.0).epsilon(1e-12));  // from the wall towards the centre
  CHECK((t.point - (x + r * radial)).norm() < 1e-15);
  CHECK(t.wall_velocity.norm() == 0.0);
}

TEST_CASE("jar walls: a free flight's overlap at its end measures the load against the wall (the wall hold)") {
  // A ball on the side wall of a still jar, sliding round it at v with no gravity: after tau
  // along the tangent its centre is through the wall by sqrt(side^2 + (v tau)^2) - side, to
  // leading order a_n tau^2 / 2 with the centripetal a_n = v^2 / side (the hold then leaves at
  // a_n tau / 2). Gravity along the outward normal adds g tau^2 / 2; apart from the wall, < 0.
  const Scene s = test::scene_from("[balls]\ndiameter_mm = 4.76\ncount = 1\n[gravity]\nvector_m_s2 = [0.0, 0.0, 0.0]\n");
  const double r = s.balls.radius_m;
  JarWalls walls(s, 1, r, s.gravity_m_s2);
  const VialState v = walls.motion().at(0.0);
  const double side = s.vial.radius_m - r, speed = 2.0, tau = 1e-5;
  const Vec3 radial = v.axis.unitOrthogonal().normalized(), along = v.axis.cross(radial);
  const Vec3 x = v.centre + side * radial;
  CHECK(std::fabs(walls.overlap(x, 0, 0.0)) < 1e-15);  // on the wall
  const Vec3 x_end = x + speed * tau * along;
  const double a_n = speed * speed / side;
  CHECK(walls.overlap(x_end, 0, tau) == doctest::Approx(0.5 * a_n * tau * tau).epsilon(1e-6));
  const double g = 300.0;  // a load along the wall's outward normal, as gravity or the jar's acceleration gives
  CHECK(walls.overlap(x_end + 0.5 * g * tau * tau * radial, 0, tau) == doctest::Approx(0.5 * (a_n + g) * tau * tau).epsilon(1e-6));
  CHECK(walls.overlap(v.centre, 0, 0.0) == doctest::Approx(-side).epsilon(1e-12));  // at the axis: a side away
}

TEST_CASE("jar walls, moving: a contact within the horizon is the search's, else a re-check at the horizon; one search per arc") {
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {}).scene;
  const double r = s.balls.radius_m;
  JarWalls walls(s, 2, r, s.gravity_m_s2);
  REQUIRE(walls.moving());
  const double h = walls.horizon_s();
  CHECK(h == doctest::Approx(0.125 / s.frequency_hz).epsilon(1e-12));  // the translation's period is the fastest
  const CavityLimits lim{s.vial.radius_m - r, 0.5 * s.vial.length_m - r};
  const VialMotion::AxisFrame f = walls.motion().axis_frame(0.01);
  // Ball 0 fast towards a cap: a contact inside the horizon. Ball 1 slow at the centre: none.
  const BallArc towards{f.centre, 8.0 * f.axis, 0.01}, resting{f.centre, Vec3::Zero(), 0.01};
  const WallHit expect = predict_wall_moving(walls.motion(), lim, towards, s.gravity_m_s2, 0.01, 0.01 + h,
                                             s.event.root_tolerance * r);
  REQUIRE(expect.t < 0.01 + h);
  const WallNext hit = walls.next(0, 1, 0.01, towards, kNever);
  CHECK(hit.t == doctest::Approx(expect.t).epsilon(1e-12));
  CHECK(hit.wall == expect.wall);
  const WallNext quiet = walls.next(1, 1, 0.01, resting, kNever);
  CHECK(quiet.wall == -1);  // a re-check, no contact
  CHECK(quiet.t > 0.01);
  CHECK(quiet.t <= 0.01 + h);
  const auto searches = walls.counts.root_searches + walls.counts.proofs;
  CHECK(walls.next(0, 1, 0.011, towards, kNever).t == hit.t);  // the same arc: the cached contact
  CHECK(walls.counts.root_searches + walls.counts.proofs == searches);
  walls.next(0, 2, 0.011, BallArc{towards.position(0.011, s.gravity_m_s2), -towards.v0, 0.011}, kNever);  // a new arc
  CHECK(walls.counts.root_searches + walls.counts.proofs > searches);
  // The wall's velocity at a contact point is the jar's rigid motion there.
  Vec3 x = hit.t < kNever ? towards.position(hit.t, s.gravity_m_s2) : f.centre;
  const WallTouch t = walls.touch(x, hit.wall, hit.t);
  Vec3 c, u, w;
  walls.motion().velocities(hit.t, c, u, w);
  CHECK((t.wall_velocity - (u + w.cross(t.point - c))).norm() < 1e-12);
}
