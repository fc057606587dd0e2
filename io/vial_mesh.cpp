#include "io/vial_mesh.hpp"

#include <cmath>

namespace millsim {

VialMesh vial_mesh(double radius_m, double length_m, int segments) {
  VialMesh m;
  const double h = 0.5 * length_m;
  for (double z : {-h, h})
    for (int k = 0; k < segments; ++k) {
      const double phi = 2 * M_PI * k / segments;
      m.points.emplace_back(radius_m * std::cos(phi), radius_m * std::sin(phi), z);
    }
  m.points.emplace_back(0, 0, -h);
  m.points.emplace_back(0, 0, h);
  const int lo_c = 2 * segments, hi_c = 2 * segments + 1;
  for (int k = 0; k < segments; ++k) {
    const int a = k, b = (k + 1) % segments, c = segments + k, d = segments + (k + 1) % segments;
    m.triangles.push_back({a, b, d});
    m.triangles.push_back({a, d, c});
    m.triangles.push_back({lo_c, b, a});
    m.triangles.push_back({hi_c, c, d});
  }
  return m;
}

}  // namespace millsim
