#include "core/placement.hpp"

#include "core/cavity.hpp"
#include "core/scene_loader.hpp"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <cmath>
#include <memory>
#include <sstream>

namespace millsim {

double fill_fraction(const Scene& s) {
  const double vb = 4.0 / 3.0 * M_PI * std::pow(s.balls.radius_m, 3);
  return s.balls.count * vb / cavity_volume(s.vial);
}

namespace {

/// Sites of an HCP lattice of spacing s in the body frame, each with clearance `margin` + r
/// from every wall (for a rounded jar, from its fillets too).
std::vector<Vec3> lattice_sites(double s, double r, double margin, const VialGeometry& vial) {
  std::vector<Vec3> sites;
  const double R = vial.radius_m, L = vial.length_m;
  const double rmax = R - r - margin, zmax = 0.5 * L - r - margin;
  const bool rounded = rounded_for(vial, r + margin);
  if (rmax < 0 || zmax < 0) return sites;
  const double h = s * std::sqrt(2.0 / 3.0), row = s * std::sqrt(3.0) / 2.0;
  const int nz = static_cast<int>(std::floor(2 * zmax / h + 1e-12)) + 1;
  const double z0 = -0.5 * (nz - 1) * h;  // centre the stack along the axis
  const int nxy = static_cast<int>(std::ceil(rmax / row)) + 2;
  for (int k = 0; k < nz; ++k) {
    const double ox = (k % 2) ? 0.5 * s : 0.0, oy = (k % 2) ? s / (2.0 * std::sqrt(3.0)) : 0.0;
    for (int j = -nxy; j <= nxy; ++j)
      for (int i = -nxy; i <= nxy; ++i) {
        const double x = (i + 0.5 * (j & 1)) * s + ox, y = j * row + oy;
        if (x * x + y * y > rmax * rmax) continue;
        const Vec3 site(x, y, z0 + k * h);
        if (rounded && max_wall_overlap(cavity_coords(Vec3::Zero(), Vec3::UnitZ(), site), Vec3::UnitZ(), r + margin, vial) > 0)
          continue;  // in a rounded rim's corner
        sites.push_back(site);
      }
  }
  return sites;
}

struct RngDeleter {
  void operator()(gsl_rng* r) const { gsl_rng_free(r); }
};

}  // namespace

BallSetup place_balls(const Scene& scene, const VialMotion& motion) {
  const VialState v0 = motion.at(0.0);
  const double r = scene.balls.radius_m;
  const int n = scene.balls.count;
  BallSetup out;
  out.position.reserve(n);
  if (!scene.balls.explicit_init.empty()) {
    for (int i = 0; i < n; ++i) {
      const auto& b = scene.balls.explicit_init[i];
      const Vec3 x = v0.centre + b.position_m;
      const double ov = max_wall_overlap(cavity_coords(v0.centre, v0.axis, x), v0.axis, r, scene.vial);
      if (ov > 1e-12 * r) {
        std::ostringstream o;
        o << scene.source_name << ": balls.at[" << i << "] pokes " << ov * 1e3 << " mm out of the cavity";
        throw ConfigError(o.str());
      }
      for (int j = 0; j < i; ++j)
        if ((out.position[j] - x).norm() < 2 * r * (1 - 1e-12)) {
          std::ostringstream o;
          o << scene.source_name << ": balls.at[" << i << "] overlaps balls.at[" << j << "]";
          throw ConfigError(o.str());
        }
      out.position.push_back(x);
      out.velocity.push_back(b.velocity_m_s);
      out.spin.push_back(b.spin_rad_s);
    }
    return out;
  }

  // Widest spacing whose lattice still has n sites.
  const double d = 2 * r;
  std::vector<Vec3> sites;
  double jitter = 0;
  for (double f = 3.0; f > 1.0; f = std::fmax(1.0 + 1e-9, 1.0 + (f - 1.0) * 0.97)) {
    const double sc = d * f, jc = 0.499 * (sc - d);
    auto cand = lattice_sites(sc, r, jc, scene.vial);
    if (static_cast<int>(cand.size()) >= n) {
      sites = std::move(cand);
      jitter = jc;
      break;
    }
    if (f <= 1.0 + 2e-9) {
      std::ostringstream o;
      o.precision(3);
      o << scene.source_name << ": balls: " << n << " balls of " << d * 1e3 << " mm cannot be placed without overlap: they fill "
        << 100 * fill_fraction(scene) << " % of the vial volume, and the close-packed placement lattice holds at most "
        << cand.size() << " (" << 100 * cand.size() * fill_fraction(scene) / n
        << " %); use fewer or smaller balls, or a larger vial";
      throw ConfigError(o.str());
    }
  }
  std::unique_ptr<gsl_rng, RngDeleter> rng(gsl_rng_alloc(gsl_rng_mt19937));
  gsl_rng_set(rng.get(), static_cast<unsigned long>(scene.run.seed));
  std::vector<std::size_t> all(sites.size()), chosen(n);
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  gsl_ran_choose(rng.get(), chosen.data(), n, all.data(), all.size(), sizeof(std::size_t));
  gsl_ran_shuffle(rng.get(), chosen.data(), n, sizeof(std::size_t));  // ids not ordered by height
  for (int i = 0; i < n; ++i) {
    double dx, dy, dz;
    gsl_ran_dir_3d(rng.get(), &dx, &dy, &dz);
    const double rad = jitter * std::cbrt(gsl_rng_uniform(rng.get()));
    const Vec3 body = sites[chosen[i]] + rad * Vec3(dx, dy, dz);
    const Vec3 x = v0.centre + v0.rotation * body;
    out.position.push_back(x);
    out.velocity.push_back(v0.wall_velocity(x));
    out.spin.push_back(v0.omega);
  }
  return out;
}

}  // namespace millsim
