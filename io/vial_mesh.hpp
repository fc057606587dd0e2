#pragma once
// The vial's surface as a triangle mesh in its body frame (z along the axis), for the frames
// and their XDMF description.
#include "core/scene.hpp"

#include <array>
#include <vector>

namespace millsim {

/// `segments` points round each cap's rim, then the two cap centres; 2 x segments side
/// triangles and 2 x segments cap triangles (indices into the points).
struct VialMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
};
VialMesh vial_mesh(double radius_m, double length_m, int segments = 32);

}  // namespace millsim
