// Seeded placement: non-overlapping, inside the cavity, deterministic for a seed.
#include "core/cavity.hpp"
#include "core/placement.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

TEST_SUITE_BEGIN("unit/core/placement");

using namespace millsim;

namespace {
void check_valid(const Scene& s, const BallSetup& b) {
  const VialState v0 = VialMotion(s).at(0);
  const double r = s.balls.radius_m;
  REQUIRE(b.position.size() == static_cast<std::size_t>(s.balls.count));
  for (std::size_t i = 0; i < b.position.size(); ++i) {
    CHECK(max_wall_overlap(cavity_coords(v0.centre, v0.axis, b.position[i]), r, s.vial.radius_m, 0.5 * s.vial.length_m) <= 0);
    for (std::size_t j = 0; j < i; ++j) CHECK((b.position[i] - b.position[j]).norm() >= 2 * r);
    // co-moving with the vial
    CHECK((b.velocity[i] - v0.wall_velocity(b.position[i])).norm() < 1e-12);
  }
}
}  // namespace

TEST_CASE("placement is valid for the paper's cells and for a dense pack") {
  for (const char* set : {"balls.diameter_mm=2.36", "balls.diameter_mm=9.52", "balls.total_mass_g=200"}) {
    CAPTURE(set);
    Scene s = load_scene_file(test::source_path("configs/spex8000.toml"), {set, "balls.total_mass_g=50"}).scene;
    if (std::string(set) == "balls.total_mass_g=200")
      s = load_scene_file(test::source_path("configs/spex8000.toml"), {set}).scene;
    check_valid(s, place_balls(s, VialMotion(s)));
  }
}

TEST_CASE("placement is deterministic for a seed and changes with it") {
  Scene s = load_scene_file(test::source_path("configs/spex8000.toml")).scene;
  const BallSetup a = place_balls(s, VialMotion(s)), b = place_balls(s, VialMotion(s));
  for (std::size_t i = 0; i < a.position.size(); ++i) CHECK(a.position[i] == b.position[i]);
  s.run.seed = 2;
  const BallSetup c = place_balls(s, VialMotion(s));
  double moved = 0;
  for (std::size_t i = 0; i < a.position.size(); ++i) moved += (a.position[i] - c.position[i]).norm();
  CHECK(moved > 0);
}

TEST_SUITE_END();
