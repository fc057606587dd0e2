#pragma once
// Seeded placement of non-overlapping balls in the cavity at t = 0 (deterministic for a seed).
#include "core/scene.hpp"
#include "core/vial_motion.hpp"

#include <vector>

namespace millsim {

struct BallSetup {
  std::vector<Vec3> position;  ///< lab frame [m]
  std::vector<Vec3> velocity;  ///< [m/s]
  std::vector<Vec3> spin;      ///< [rad/s]
};

/// Explicit balls ([[balls.at]]) are checked and used as given. Otherwise the balls go on
/// randomly chosen sites of a close-packed lattice in the vial frame, spaced as widely as the
/// count allows and jittered inside their free space (GSL mt19937 seeded with run.seed); they
/// start moving with the vial (velocity u(x, 0), spin Omega(0)).
/// Throws ConfigError if the load cannot be placed without overlap, saying how full the vial is.
BallSetup place_balls(const Scene& scene, const VialMotion& motion);

/// Fraction of the cavity volume the balls occupy [-].
double fill_fraction(const Scene& scene);

}  // namespace millsim
