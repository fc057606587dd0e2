#include "core/scene_loader.hpp"

#include "core/contact_scales.hpp"
#include "core/number_text.hpp"
#include "core/vial_motion.hpp"

#include "core/toml_reader.hpp"
#include "core/units.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <numbers>
#include <map>
#include <optional>
#include <sstream>

namespace millsim {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

namespace {

using namespace config;

/// v / |v|, or v itself where it is a unit vector to round-off (|v|^2 within 1e-14 of 1): the
/// resolved scene writes the axis used, and reading that back must give its bits, where
/// normalizing a normalized vector again can move it by an ulp.
Vec3 unit_axis(const Vec3& v) { return std::fabs(v.squaredNorm() - 1.0) <= 1e-14 ? v : Vec3(v.normalized()); }

/// Apply one "section.key=value" override to the parsed document.
void apply_override(toml::table& root, const std::string& spec, LoadContext& ctx) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + spec + ": expected section.key=value (e.g. --set balls.diameter_mm=2.36)");
  std::string path = spec.substr(0, eq), value = spec.substr(eq + 1);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& p : parts)
    if (p.empty()) throw ConfigError("--set " + spec + ": empty component in key path '" + path + "'");
  const std::string source = "--set " + spec;
  std::string full;
  for (const auto& p : parts) full += (full.empty() ? "" : ".") + p;
  if (value.empty()) {  // "--set section.key=": unset the key, so its default (or another key) applies
    toml::node* node = root.at_path(full).node();
    toml::table* parent = parts.size() > 1 ? root.at_path(full.substr(0, full.rfind('.'))).as_table() : &root;
    if (node && parent) parent->erase(parts.back());
    ctx.overridden[full] = source;
    return;
  }
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, source);
  } catch (const toml::parse_error&) {
    // Not a TOML value: take it as a bare string (e.g. --set soft_sphere.tangential_model=walton).
    parsed = toml::parse("v = \"\"", source);
    parsed.insert_or_assign("v", value);
  }
  toml::node* cur = &root;
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    if (auto* t = cur->as_table()) {
      toml::node* next = t->get(parts[k]);
      if (!next) {
        t->insert_or_assign(parts[k], toml::table{});
        next = t->get(parts[k]);
      }
      cur = next;
    } else if (auto* a = cur->as_array()) {
      char* end = nullptr;
      long idx = std::strtol(parts[k].c_str(), &end, 10);
      if (*end || idx < 0 || static_cast<std::size_t>(idx) >= a->size())
        throw ConfigError(source + ": '" + parts[k] + "' is not an index of the array " + parts[k - 1] +
                          " (it has " + std::to_string(a->size()) + " entries)");
      cur = a->get(static_cast<std::size_t>(idx));
    } else {
      throw ConfigError(source + ": " + parts[k - 1] + " is a value, not a section");
    }
  }
  auto* t = cur->as_table();
  if (!t) throw ConfigError(source + ": the key path must end in a table's key");
  t->insert_or_assign(parts.back(), *parsed.get("v"));
  // The ball load is one of total_mass_g, count or [[balls.at]]: one given here replaces the
  // file's (--set balls.count=10 on a scene with total_mass_g runs 10 balls).
  if (full == "balls.count" || full == "balls.total_mass_g") {
    for (const char* other : {"count", "total_mass_g", "at"})
      if (parts.back() != other) t->erase(other);
  }
  ctx.overridden[full] = source;
}

TranslationTerm read_translation(const toml::table& t, const std::string& path, const LoadContext& ctx) {
  TableReader r(&t, path, ctx, {"axis", "amplitude_mm", "phase_deg", "harmonic"});
  TranslationTerm term;
  auto axis = r.vector3("axis", true);
  if (!axis) r.fail("axis", "is missing: give the lab direction of this term, e.g. \"x\" or [1, 0, 0]");
  if (axis->norm() == 0) r.fail("axis", "must not be the zero vector");
  term.axis = unit_axis(*axis);
  double amp = r.required_number("amplitude_mm");
  if (amp < 0) r.fail("amplitude_mm", "must be >= 0 (got " + fmt(amp) + "; flip the phase by 180 deg instead)");
  term.amplitude_m = units::mm(amp);
  term.phase_rad = units::deg(r.number("phase_deg", 0.0));
  auto h = r.integer("harmonic").value_or(1);
  if (h < 1 || h > 1000) r.fail("harmonic", "must be a whole number from 1 to 1000 (got " + std::to_string(h) + ")");
  term.harmonic = static_cast<int>(h);
  return term;
}

/// The [vial] section into the scene (keys and units: configs/README.md).
void read_vial(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "vial", file), "vial", ctx, {"diameter_mm", "length_mm", "shape", "fillet_mm"});
  const double d = r.positive("diameter_mm", 38.0), l = r.positive("length_mm", 57.0);
  s.vial.radius_m = units::radius_of_diameter_mm(d);
  s.vial.length_m = units::mm(l);
  // The shape (docs/model.md §1): "cylinder" (flat caps), "rounded" (rims with a fillet of
  // fillet_mm) or "capsule" (hemispherical ends, the fillet the radius; length_mm end to end).
  const std::string shape = r.string("shape").value_or("cylinder");
  if (shape == "cylinder") {
    if (r.has("fillet_mm")) r.fail("fillet_mm", "goes with shape = \"rounded\" (a cylinder's rims are sharp)");
  } else if (shape == "capsule") {
    if (r.has("fillet_mm")) r.fail("fillet_mm", "is the radius in a capsule: leave it out");
    if (l < d) r.fail("length_mm", "is " + fmt(l) + " mm: a capsule's length, end to end, must be at least its diameter (" + fmt(d) + " mm)");
    s.vial.fillet_m = s.vial.radius_m;
  } else if (shape == "rounded") {
    const double f = r.required_number("fillet_mm");
    if (!(f > 0 && f <= 0.5 * d && f <= 0.5 * l))
      r.fail("fillet_mm", "must be in (0, " + fmt(std::min(0.5 * d, 0.5 * l)) + "] mm, at most the radius and half the length (got " + fmt(f) + ")");
    s.vial.fillet_m = units::mm(f);
  } else {
    r.fail("shape", "must be \"cylinder\", \"rounded\" or \"capsule\" (got \"" + shape + "\")");
  }
}

/// [motion.planetary] into the scene: the makers' terms, and the translation (the jar centre's
/// circle about the disc's axis, two harmonic terms at Omega) and precession (the jar's spin
/// about its own axis, tilt 0) they make (docs/model.md §2).
void read_planetary(const toml::table& t, const LoadContext& ctx, Scene& s) {
  TableReader r(&t, "motion.planetary", ctx, {"disc_rpm", "speed_ratio", "sun_radius_mm"});
  PlanetaryMotion& pl = s.planetary;
  pl.on = true;
  pl.disc_rpm = r.required_number("disc_rpm");
  if (!(pl.disc_rpm > 0)) r.fail("disc_rpm", "must be > 0 (got " + fmt(pl.disc_rpm) + "); the disc turns about +z");
  pl.speed_ratio = r.number("speed_ratio", -2.0);
  pl.sun_radius_m = units::mm(r.required_positive("sun_radius_mm"));
  s.frequency_hz = pl.disc_rpm / 60.0;
  // c(t) = R (cos(Omega t), sin(Omega t), 0): x = R sin(Omega t + 90 deg), y = R sin(Omega t).
  s.translation = {TranslationTerm{Vec3::UnitX(), pl.sun_radius_m, 1, 0.5 * std::numbers::pi},
                   TranslationTerm{Vec3::UnitY(), pl.sun_radius_m, 1, 0.0}};
  s.precession = Precession{};
  s.precession.cone_axis = Vec3::UnitZ();
  s.precession.rate_rad_s = (1.0 + pl.speed_ratio) * vibration_rad_s(s.frequency_hz);
  s.precession.spin = true;  // a rigid rotation about the jar's own axis
}

/// [motion.mixer] into the scene: the makers' terms, and the frequency, swing (about the lab's z
/// through (0, -arm, 0), amplitude = the half arc / arm) and precession (the jar's axis along the
/// lab's x, no rate) they make (docs/model.md §2).
void read_mixer(const toml::table& t, const LoadContext& ctx, Scene& s) {
  TableReader r(&t, "motion.mixer", ctx, {"frequency_hz", "arm_length_mm", "amplitude_mm"});
  MixerMotion& mx = s.mixer;
  mx.on = true;
  mx.frequency_hz = r.required_positive("frequency_hz");
  const double arm_mm = r.required_positive("arm_length_mm"), amp_mm = r.required_positive("amplitude_mm");
  if (amp_mm > std::numbers::pi * arm_mm)
    r.fail("amplitude_mm", "is a half arc of " + fmt(amp_mm / arm_mm * 180 / std::numbers::pi) +
                               " degrees about the pivot: it must be at most 180 (amplitude_mm <= pi x arm_length_mm)");
  mx.arm_length_mm = arm_mm;
  mx.amplitude_mm = amp_mm;
  s.frequency_hz = mx.frequency_hz;
  s.swing = Swing{Vec3(0, -mx.arm_length_m(), 0), Vec3::UnitZ(), amp_mm / arm_mm, 0.0};
  s.precession = Precession{};
  s.precession.cone_axis = Vec3::UnitX();  // the jar lies along the arc's tangent at the origin
}

/// [motion.swing] into the scene (after the translation and precession, docs/model.md §2).
void read_swing(const toml::table& t, const LoadContext& ctx, Scene& s) {
  TableReader r(&t, "motion.swing", ctx, {"pivot_mm", "axis", "amplitude_deg", "phase_deg"});
  const auto pivot = r.vector3("pivot_mm", false);
  if (!pivot) r.fail("pivot_mm", "is required: a point on the pivot axis, [x, y, z] in mm");
  s.swing.pivot_m = pivot->unaryExpr([](double v) { return units::mm(v); });
  if (auto axis = r.vector3("axis", true)) {
    if (axis->norm() == 0) r.fail("axis", "must not be the zero vector");
    s.swing.axis = unit_axis(*axis);
  }
  const double amp = r.required_number("amplitude_deg");
  if (!(amp > 0 && amp <= 180)) r.fail("amplitude_deg", "must be in (0, 180] degrees (got " + fmt(amp) + ")");
  s.swing.amplitude_rad = units::deg(amp);
  s.swing.phase_rad = units::deg(r.number("phase_deg", 0.0));
  if (!(s.frequency_hz > 0)) r.fail("amplitude_deg", "needs [motion] frequency_hz > 0: the swing runs at it");
}

/// The [motion] section into the scene (keys and units: configs/README.md).
void read_motion(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  const toml::table* mt = subtable(root, "motion", file);
  TableReader r(mt, "motion", ctx, {"frequency_hz", "translation", "precession", "planetary", "mixer", "swing"});
  if (r.node("planetary") && r.node("mixer")) r.fail("mixer", "does not go with [motion.planetary]: a jar is in one mill");
  if (const toml::table* pl = mt ? subtable(*mt, "planetary", file) : nullptr) {
    for (const char* key : {"frequency_hz", "translation", "precession", "swing"})
      if (r.node(key))
        r.fail(key, "does not go with [motion.planetary], which sets the jar's whole motion (the disc's turn and the jar's spin)");
    read_planetary(*pl, ctx, s);
    return;
  }
  if (const toml::table* mx = mt ? subtable(*mt, "mixer", file) : nullptr) {
    for (const char* key : {"frequency_hz", "translation", "precession", "swing"})
      if (r.node(key))
        r.fail(key, "does not go with [motion.mixer], which sets the jar's whole motion (the arm's swing and the jar's pose)");
    read_mixer(*mx, ctx, s);
    return;
  }
  s.frequency_hz = r.number("frequency_hz", 0.0);
  if (s.frequency_hz < 0) r.fail("frequency_hz", "must be >= 0 (got " + fmt(s.frequency_hz) + ")");
  if (const toml::node* tn = r.node("translation")) {
    const toml::array* arr = tn->as_array();
    if (!arr || !arr->is_array_of_tables())
      r.fail("translation", "must be an array of tables: write each term as [[motion.translation]]");
    for (std::size_t k = 0; k < arr->size(); ++k)
      s.translation.push_back(
          read_translation(*arr->get(k)->as_table(), "motion.translation[" + std::to_string(k) + "]", ctx));
  }
  const toml::table* pt = mt ? subtable(*mt, "precession", file) : nullptr;
  TableReader p(pt, "motion.precession", ctx, {"axis", "tilt_deg", "rate_rpm", "phase_deg", "spin"});
  if (auto axis = p.vector3("axis", true)) {
    if (axis->norm() == 0) p.fail("axis", "must not be the zero vector");
    s.precession.cone_axis = unit_axis(*axis);
  }
  double tilt = p.number("tilt_deg", 0.0);
  if (tilt < 0 || tilt > 90) p.fail("tilt_deg", "must be in [0, 90] degrees (got " + fmt(tilt) + ")");
  s.precession.tilt_rad = units::deg(tilt);
  // No rate_rpm: the rotation runs at the vibration's frequency, as the paper's mill does (one
  // motor drives both); 2 pi f is the translation's own angular frequency to the bit, so the
  // two stay in phase however long the run (docs/model.md §2).
  s.precession.rate_locked = !p.node("rate_rpm");
  s.precession.rate_rad_s = s.precession.rate_locked ? vibration_rad_s(s.frequency_hz) : units::rpm(p.number("rate_rpm", 0.0));
  s.precession.phase_rad = units::deg(p.number("phase_deg", 0.0));
  s.precession.spin = p.boolean("spin").value_or(false);
  if (const toml::table* sw = mt ? subtable(*mt, "swing", file) : nullptr) read_swing(*sw, ctx, s);
  if (s.frequency_hz == 0)
    for (const auto& t : s.translation)
      if (t.amplitude_m > 0)
        r.fail("frequency_hz", "is 0 but [[motion.translation]] has a non-zero amplitude: give the frequency");
}

/// The [balls] section into the scene (keys and units: configs/README.md).
void read_balls(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  const toml::table* bt = subtable(root, "balls", file);
  if (!bt) throw ConfigError(file + ": the [balls] section is missing (it needs diameter_mm and total_mass_g or count)");
  TableReader r(bt, "balls", ctx, {"diameter_mm", "total_mass_g", "count", "density_kg_m3", "at"});
  double d = r.required_number("diameter_mm");
  if (d <= 0) r.fail("diameter_mm", "must be > 0 (got " + fmt(d) + ")");
  s.balls.radius_m = units::radius_of_diameter_mm(d);
  s.balls.density_kg_m3 = r.number("density_kg_m3", 7860.0);
  if (s.balls.density_kg_m3 <= 0) r.fail("density_kg_m3", "must be > 0 (got " + fmt(s.balls.density_kg_m3) + ")");
  if (s.balls.density_kg_m3 < 100 || s.balls.density_kg_m3 > 25000)
    out.warnings.push_back(r.at("density_kg_m3") + ": balls.density_kg_m3 = " + fmt(s.balls.density_kg_m3) +
                           " is outside every real ball material (100 to 25000 kg/m^3; steel is 7860): a value in g/cm^3?");
  // Finite inputs can still give a mass (or moment of inertia) of 0 or inf once combined.
  if (const double m1 = s.balls.ball_mass_kg(), i1 = s.balls.inertia_kg_m2();
      !(m1 > 0 && std::isfinite(m1) && i1 > 0 && std::isfinite(i1)))
    r.fail("density_kg_m3", "= " + fmt(s.balls.density_kg_m3) + " with diameter_mm = " + fmt(d) + " gives a ball mass of " +
                                fmt(m1) + " kg and a moment of inertia of " + fmt(i1) + " kg m^2, not positive finite numbers");
  if (d >= 2e3 * s.vial.radius_m || d >= 1e3 * s.vial.length_m)
    r.fail("diameter_mm", "= " + fmt(d) + " mm: the ball does not fit in the vial (" + fmt(2e3 * s.vial.radius_m) +
                              " mm x " + fmt(1e3 * s.vial.length_m) + " mm); it must be smaller than both");
  const bool has_mass = r.has("total_mass_g"), has_count = r.has("count"), has_at = r.has("at");
  if (has_at) {
    if (has_mass || has_count)
      r.fail("at", "places the balls explicitly: leave out total_mass_g and count (the count is the number of [[balls.at]])");
    const toml::array* arr = r.node("at")->as_array();
    if (!arr || !arr->is_array_of_tables() || arr->empty())
      r.fail("at", "must be a non-empty array of tables: write each ball as [[balls.at]]");
    for (std::size_t k = 0; k < arr->size(); ++k) {
      TableReader b(arr->get(k)->as_table(), "balls.at[" + std::to_string(k) + "]", ctx,
                    {"position_mm", "velocity_m_s", "spin_rad_s"});
      BallInit init;
      auto pos = b.vector3("position_mm", false);
      if (!pos) b.fail("position_mm", "is missing: give the ball centre relative to the vial centre at t = 0, lab axes");
      init.position_m = pos->unaryExpr([](double v) { return units::mm(v); });
      init.velocity_m_s = b.vector3("velocity_m_s", false).value_or(Vec3::Zero());
      init.spin_rad_s = b.vector3("spin_rad_s", false).value_or(Vec3::Zero());
      s.balls.explicit_init.push_back(init);
    }
    s.balls.count = static_cast<int>(s.balls.explicit_init.size());
  } else if (has_mass == has_count) {
    throw ConfigError(r.at(has_mass ? "count" : "diameter_mm") +
                      ": [balls] needs exactly one of total_mass_g or count" + (has_mass ? " (both are given)" : ""));
  } else if (has_count) {
    auto c = *r.integer("count");
    if (c < 1 || c > 10'000'000) r.fail("count", "must be a whole number from 1 to 10000000 (got " + std::to_string(c) + ")");
    s.balls.count = static_cast<int>(c);
  } else {
    double mb = *r.number("total_mass_g");
    if (mb <= 0) r.fail("total_mass_g", "must be > 0 (got " + fmt(mb) + ")");
    const double m1_g = s.balls.ball_mass_kg() * 1e3;
    double n = std::round(mb / m1_g);  // ball count = total mass / ball mass, rounded (docs/model.md §9)
    if (n < 1)
      r.fail("total_mass_g", "= " + fmt(mb) + " g is less than half a ball (one " + fmt(d) + " mm ball weighs " +
                                 fmt(m1_g) + " g)");
    if (n > 1e7) r.fail("total_mass_g", "gives more than 10 million balls");
    s.balls.count = static_cast<int>(n);
  }
}

/// The [material] section into the scene (keys and units: configs/README.md).
void read_material(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "material", file), "material", ctx, {"youngs_modulus_gpa", "friction", "restitution"});
  double E = r.number("youngs_modulus_gpa", 200.0);
  if (E <= 0) r.fail("youngs_modulus_gpa", "must be > 0 (got " + fmt(E) + ")");
  // Plausibility: every real material lies between a soft gel and diamond. Outside, the value
  // is most likely in other units (200e9 is steel in Pa typed into a GPa key).
  if (E < 1e-3 || E > 1e4)
    out.warnings.push_back(r.at("youngs_modulus_gpa") + ": material.youngs_modulus_gpa = " + fmt(E) +
                           " GPa is outside every real material (1e-3 to 1e4 GPa; steel is 200): a value in Pa or MPa?");
  s.material.youngs_modulus_pa = units::gpa(E);
  s.material.friction = r.number("friction", 0.4);
  if (s.material.friction < 0) r.fail("friction", "must be >= 0 (got " + fmt(s.material.friction) + ")");
  s.material.restitution = r.number("restitution", 0.7);
  if (!(s.material.restitution > 0 && s.material.restitution <= 1))
    r.fail("restitution", "must be in (0, 1] (got " + fmt(s.material.restitution) + ")");
}

/// The [powder] section into the scene (keys and units: configs/README.md).
void read_powder(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "powder", file), "powder", ctx, {"mass_g", "milling_time_min"});
  double mp = r.number("mass_g", 0.0);
  if (mp < 0) r.fail("mass_g", "must be >= 0 (got " + fmt(mp) + ")");
  s.powder_mass_kg = units::gram(mp);
  const double minutes = r.number("milling_time_min", 0.0);
  if (minutes < 0) r.fail("milling_time_min", "must be >= 0 (got " + fmt(minutes) + "; 0: not given)");
  if (minutes > 0 && mp == 0) r.fail("milling_time_min", "needs powder.mass_g: the energy dose is per gram of powder");
  s.milling_time_s = units::minute(minutes);
}

/// The [gravity] section into the scene (keys and units: configs/README.md).
void read_gravity(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "gravity", file), "gravity", ctx, {"vector_m_s2"});
  s.gravity_m_s2 = r.vector3("vector_m_s2", false).value_or(Vec3(0, 0, -9.81));
}

/// The [run] section into the scene (keys and units: configs/README.md).
void read_run(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "run", file), "run", ctx, {"duration_s", "warmup_s", "seed"});
  s.run.duration_s = r.number("duration_s", 1.0);
  s.run.warmup_s = r.number("warmup_s", 0.1);
  if (s.run.duration_s <= 0) r.fail("duration_s", "must be > 0 (got " + fmt(s.run.duration_s) + ")");
  if (s.run.warmup_s < 0) r.fail("warmup_s", "must be >= 0 (got " + fmt(s.run.warmup_s) + ")");
  if (s.run.duration_s <= s.run.warmup_s)
    r.fail("duration_s", "= " + fmt(s.run.duration_s) + " s must be longer than run.warmup_s = " + fmt(s.run.warmup_s) +
                             " s (the measuring window is [warmup_s, duration_s])");
  auto seed = r.integer("seed").value_or(1);
  if (seed < 0) r.fail("seed", "must be >= 0 (got " + std::to_string(seed) + ")");
  s.run.seed = static_cast<std::uint64_t>(seed);
}

/// The [soft_sphere] section into the scene (keys and units: configs/README.md).
void read_soft_sphere(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "soft_sphere", file), "soft_sphere", ctx,
                {"steps_per_contact", "stiffness_scale", "tangential_model", "kt0_over_k1", "skin_over_diameter"});
  s.soft.steps_per_contact = r.number("steps_per_contact", 40.0);
  if (!(s.soft.steps_per_contact > 0)) r.fail("steps_per_contact", "must be > 0 (got " + fmt(s.soft.steps_per_contact) + ")");
  s.soft.stiffness_scale = r.number("stiffness_scale", 1.0);
  if (!(s.soft.stiffness_scale > 0)) r.fail("stiffness_scale", "must be > 0 (got " + fmt(s.soft.stiffness_scale) + ")");
  if (auto m = r.string("tangential_model")) {
    if (*m == "walton") s.soft.tangential_model = TangentialModel::walton;
    else if (*m == "coulomb_spring") s.soft.tangential_model = TangentialModel::coulomb_spring;
    else r.fail("tangential_model", "must be \"walton\" or \"coulomb_spring\" (got \"" + *m + "\")");
  }
  s.soft.kt0_over_k1 = r.number("kt0_over_k1", 2.0 / 7.0);
  if (s.soft.kt0_over_k1 <= 0) r.fail("kt0_over_k1", "must be > 0 (got " + fmt(s.soft.kt0_over_k1) + ")");
  s.soft.skin_over_diameter = r.number("skin_over_diameter", 0.1);
  if (!(s.soft.skin_over_diameter > 0 && s.soft.skin_over_diameter <= 1))
    r.fail("skin_over_diameter", "must be in (0, 1] (got " + fmt(s.soft.skin_over_diameter) + ")");
  // The engine's own limits (time-step stability, softness) are checked by the engine:
  // SoftSphereEngine::validate.
}

/// The [statistics] section into the scene (keys and units: configs/README.md).
void read_statistics(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "statistics", file), "statistics", ctx, {"real_impact_speed_mm_s"});
  const double speed_mm_s = r.number("real_impact_speed_mm_s", 0.0);
  s.real_impact_speed_set_m_s = units::mm(speed_mm_s);
  if (!(s.real_impact_speed_set_m_s >= 0) || !std::isfinite(s.real_impact_speed_set_m_s))
    r.fail("real_impact_speed_mm_s", "must be >= 0 (0: derived from the scene; got " + fmt(speed_mm_s) + ")");
}

/// The [event_driven] section into the scene (keys and units: configs/README.md).
void read_event_driven(const toml::table& root, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  TableReader r(subtable(root, "event_driven", file), "event_driven", ctx,
                {"tangential_restitution", "tc_model", "tc_scale", "tc_rule", "tc_smooth_fraction", "root_tolerance", "wall_hold"});
  s.event.tangential_restitution = r.number("tangential_restitution", s.event.tangential_restitution);
  if (s.event.tangential_restitution < -1 || s.event.tangential_restitution > 1)
    r.fail("tangential_restitution", "must be in [-1, 1] (got " + fmt(s.event.tangential_restitution) + ")");
  s.event.tc_model = r.boolean("tc_model").value_or(true);
  if (auto rule = r.string("tc_rule"); rule && !parse_tc_rule(*rule, s.event.tc_rule))
    r.fail("tc_rule", "must be \"pair\" or \"ball\" (got \"" + *rule + "\")");
  s.event.tc_scale = r.number_or_inf("tc_scale", default_tc_scale(s.event.tc_rule));  // the window follows the rule
  if (!(s.event.tc_scale >= 0))
    r.fail("tc_scale", "must be >= 0 (contact durations; inf: no window; got " + fmt(s.event.tc_scale) + ")");
  if (s.event.tc_rule == TcRule::ball && std::isinf(s.event.tc_scale))
    r.fail("tc_scale", "must be finite with tc_rule = \"ball\" (its window makes every collision within it elastic)");
  s.event.wall_hold = r.number("wall_hold", EventDrivenSettings{}.wall_hold);
  if (!(s.event.wall_hold >= 0) || !std::isfinite(s.event.wall_hold))
    r.fail("wall_hold", "must be >= 0 and finite (wall contact durations; 0 is off; got " + fmt(s.event.wall_hold) + ")");
  s.event.tc_smooth_fraction = r.number("tc_smooth_fraction", s.event.tc_smooth_fraction);
  if (!(s.event.tc_smooth_fraction >= 0 && s.event.tc_smooth_fraction <= 1))
    r.fail("tc_smooth_fraction", "must be in [0, 1] (a fraction of the contact duration; got " + fmt(s.event.tc_smooth_fraction) + ")");
  s.event.root_tolerance = r.number("root_tolerance", 1e-9);
  if (!(s.event.root_tolerance >= 1e-14 && s.event.root_tolerance <= 1e-3))
    r.fail("root_tolerance", "must be in [1e-14, 1e-3] (relative to the ball radius; got " +
                                 fmt(s.event.root_tolerance) + ")");
}

/// Ranges the engines are built for. Numbers finite in the file can overflow once converted
/// (GPa -> Pa) or combined (accelerations; the ball mass is checked with [balls]): refuse
/// them here, with the key, rather than let an engine meet inf or 0.
void check_ranges(const toml::table& /*root*/, const LoadContext& ctx, LoadedScene& out) {
  const std::string& file = ctx.file;
  Scene& s = out.scene;
  auto refuse = [&](const std::string& key, const std::string& why) { throw ConfigError(file + ": " + key + " " + why); };
  if (!std::isfinite(s.material.youngs_modulus_pa))
    refuse("material.youngs_modulus_gpa", "is too large: it overflows a double once converted to Pa");
  constexpr double kMaxVial_m = 1e3;  // positions keep ~1e-13 relative resolution to the ball scale well inside this
  if (s.vial.radius_m > kMaxVial_m || s.vial.length_m > kMaxVial_m)
    refuse("vial", "is larger than 1 km (diameter " + fmt(2e3 * s.vial.radius_m) + " mm, length " + fmt(1e3 * s.vial.length_m) +
                       " mm): beyond the sizes the engines are built for");
  // 1e6 g: a hundred times the extremes suite's 1e4 g; beyond it a ball crosses the vial in
  // less than a contact time and neither engine's guards have been validated.
  constexpr double kMaxAcceleration = 1e7;
  if (!(s.gravity_m_s2.norm() <= kMaxAcceleration))
    refuse("gravity.vector_m_s2", "has magnitude " + fmt(s.gravity_m_s2.norm()) + " m/s^2, beyond the 1e7 m/s^2 (1e6 g) the engines support");
  const double a_max = VialMotion(s).max_acceleration();
  if (!(a_max <= kMaxAcceleration))
    refuse("motion", "accelerates the vial by up to " + fmt(a_max) + " m/s^2, beyond the 1e7 m/s^2 (1e6 g) the engines support "
                     "(amplitude x (2 pi f)^2; check motion.frequency_hz and amplitude_mm)");
}

LoadedScene build_scene(const toml::table& root, const LoadContext& ctx) {
  const std::string& file = ctx.file;
  LoadedScene out;
  Scene& s = out.scene;
  s.source_name = file;
  TableReader top(&root, "", ctx,
                  {"vial", "motion", "balls", "material", "powder", "gravity", "run", "soft_sphere", "event_driven", "statistics"});

  read_vial(root, ctx, out);
  read_motion(root, ctx, out);
  read_balls(root, ctx, out);
  read_material(root, ctx, out);
  read_powder(root, ctx, out);
  read_gravity(root, ctx, out);
  read_run(root, ctx, out);
  read_soft_sphere(root, ctx, out);
  read_statistics(root, ctx, out);
  read_event_driven(root, ctx, out);
  check_ranges(root, ctx, out);
  return out;
}

LoadedScene load_from_table(toml::table root, const std::string& file, const std::vector<std::string>& overrides) {
  LoadContext ctx{file, {}};
  for (const auto& o : overrides) apply_override(root, o, ctx);
  return build_scene(root, ctx);
}

}  // namespace

LoadedScene load_scene_string(std::string_view toml_text, const std::string& source_name,
                              const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": not valid TOML: " << e.description();
    throw ConfigError(o.str());
  }
  return load_from_table(std::move(root), source_name, overrides);
}

std::vector<std::string> window_overrides(std::optional<double> duration_s, std::optional<double> warmup_s) {
  // Shortest text that reads back as the same double: the flag's value as the user wrote it.
  std::vector<std::string> o;
  if (duration_s) o.push_back("run.duration_s=" + shortest_text(*duration_s));
  if (warmup_s) o.push_back("run.warmup_s=" + shortest_text(*warmup_s));
  return o;
}

std::string read_scene_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the scene file");
  std::ostringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

LoadedScene load_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  return load_scene_string(read_scene_text(path), path, overrides);
}

}  // namespace millsim
