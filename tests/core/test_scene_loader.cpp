// Scene loading and validation: every rule has a test that checks its message.
#include "core/number_text.hpp"
#include "core/placement.hpp"
#include "core/scene_loader.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

TEST_SUITE_BEGIN("unit/core/scene_loader");

using namespace millsim;

namespace {

const char* kBase = R"(
[vial]
diameter_mm = 38.0
length_mm = 57.0
[balls]
diameter_mm = 4.76
total_mass_g = 25.0
[material]
restitution = 0.7
)";

/// The ConfigError message for loading kBase with `overrides` (empty if it loads).
std::string error_of(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  try {
    Scene s = load_scene_string(toml, "scene.toml", overrides).scene;
    VialMotion vm(s);
    place_balls(s, vm);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("the shipped SPEX scene loads with the paper's numbers in SI") {
  const LoadedScene l = load_scene_file(test::source_path("configs/spex8000.toml"));
  const Scene& s = l.scene;
  CHECK(l.warnings.empty());
  CHECK(s.balls.count == 56);  // 25 g / 0.4439 g, rounded (docs/model.md §9)
  CHECK(s.balls.ball_mass_kg() == test::rel(0.4439e-3, 1e-3));
  CHECK(s.vial.radius_m == doctest::Approx(0.019));
  CHECK(s.vial.length_m == doctest::Approx(0.057));
  CHECK(s.frequency_hz == 17.6);
  REQUIRE(s.translation.size() == 2);
  CHECK(s.translation[1].phase_rad == doctest::Approx(M_PI / 2));
  CHECK(s.precession.rate_locked);  // no rate_rpm: the paper's one frequency
  CHECK(s.precession.rate_rad_s == 2 * M_PI * 17.6);
  CHECK(s.precession.phase_rad == 0.0);
  CHECK(s.material.youngs_modulus_pa == 200e9);
  CHECK(s.powder_mass_kg == doctest::Approx(5e-3));
}

namespace {

/// Every double of a scene that the loader converts from a file's unit (mm, degrees, rpm, GPa,
/// g, min, mm/s) or normalizes (the axes), and the ball count.
std::vector<double> converted_values(const Scene& s) {
  std::vector<double> v{s.vial.radius_m, s.vial.length_m, s.vial.fillet_m, s.balls.radius_m, static_cast<double>(s.balls.count),
                        s.precession.tilt_rad, s.precession.rate_rad_s, s.precession.phase_rad, s.swing.amplitude_rad,
                        s.swing.phase_rad, s.planetary.sun_radius_m, s.material.youngs_modulus_pa, s.powder_mass_kg,
                        s.milling_time_s, s.real_impact_speed_set_m_s, s.frequency_hz};
  for (const Vec3* a : {&s.precession.cone_axis, &s.swing.axis, &s.swing.pivot_m}) v.insert(v.end(), a->data(), a->data() + 3);
  for (const TranslationTerm& t : s.translation) {
    v.insert(v.end(), t.axis.data(), t.axis.data() + 3);
    v.push_back(t.amplitude_m), v.push_back(t.phase_rad);
  }
  for (const BallInit& b : s.balls.explicit_init) v.insert(v.end(), b.position_m.data(), b.position_m.data() + 3);
  return v;
}

/// Whether the scene's resolved text loads back to the same doubles, bit for bit (and writes
/// the same text again).
bool round_trips(const Scene& a) {
  const std::string text = scene_to_toml(a);
  const Scene b = load_scene_string(text, "resolved.toml").scene;
  const std::vector<double> va = converted_values(a), vb = converted_values(b);
  return scene_to_toml(b) == text && va.size() == vb.size() && std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)) == 0;
}

}  // namespace

TEST_CASE("the resolved scene written as TOML loads back to the same scene, bit for bit") {
  for (const char* file : {"spex8000.toml", "spex8000_literal.toml", "planetary_pm100.toml", "mixer_mm400.toml",
                           "binary_head_on.toml", "drop_on_floor.toml"}) {
    CAPTURE(file);
    CHECK(round_trips(load_scene_file(test::source_path(std::string("configs/") + file)).scene));
  }
  // The values whose naive conversion back to mm or degrees is an ulp off: 2e3 x (0.5e-3 x 2.36)
  // is 2.3600000000000003, which reads back 4e-19 m from the radius.
  const Scene odd = load_scene_file(test::source_path("configs/spex8000.toml"),
                                    {"balls.diameter_mm=2.36", "balls.total_mass_g=12.5", "vial.length_mm=57.3",
                                     "motion.precession.rate_rpm=1500", "motion.precession.tilt_deg=37.3",
                                     "material.youngs_modulus_gpa=193.7", "powder.mass_g=3.3", "powder.milling_time_min=7.7",
                                     "statistics.real_impact_speed_mm_s=44.1", "motion.precession.axis=[1.0, 2.0, 3.0]"})
                        .scene;
  CHECK(round_trips(odd));
  CHECK(has(scene_to_toml(odd), "diameter_mm = 2.36\n"));
  CHECK(has(scene_to_toml(odd), "rate_rpm = 1500.0\n"));
  // Random values with two to six decimals: every one reads back to its bits.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  auto decimals = [&](double lo, double hi, int places) {
    const double scale = std::pow(10.0, places);
    return shortest_text(std::round((lo + (hi - lo) * u(rng)) * scale) / scale);
  };
  for (int k = 0; k < 200; ++k) {
    const std::vector<std::string> sets{"balls.diameter_mm=" + decimals(1, 6, 2 + k % 5), "balls.count=3",
                                        "vial.diameter_mm=" + decimals(30, 60, 2 + k % 5),
                                        "motion.precession.tilt_deg=" + decimals(1, 80, 2 + k % 5),
                                        "motion.precession.rate_rpm=" + decimals(100, 3000, 2 + k % 5),
                                        "motion.precession.phase_deg=" + decimals(0, 360, 2 + k % 5),
                                        "motion.precession.axis=[" + decimals(-1, 1, 3) + ", " + decimals(-1, 1, 3) + ", 1.0]",
                                        "material.youngs_modulus_gpa=" + decimals(50, 400, 2 + k % 5)};
    CAPTURE(sets);
    CHECK(round_trips(load_scene_file(test::source_path("configs/spex8000.toml"), sets).scene));
  }
}

TEST_CASE("--set overrides a key and goes through the same validation") {
  const Scene s = load_scene_string(kBase, "scene.toml", {"balls.diameter_mm=2.36", "soft_sphere.tangential_model=coulomb_spring"}).scene;
  CHECK(s.balls.radius_m == doctest::Approx(1.18e-3));
  CHECK(s.balls.count == 462);
  CHECK(s.soft.tangential_model == TangentialModel::coulomb_spring);
  const std::string e = error_of(kBase, {"material.restitution=1.5"});
  CHECK(has(e, "--set material.restitution=1.5"));
  CHECK(has(e, "must be in (0, 1]"));
  CHECK(has(error_of(kBase, {"balls.diameter_mm"}), "expected section.key=value"));
}

TEST_CASE("unknown keys are refused with a did-you-mean and the line") {
  const std::string e = error_of(std::string(kBase) + "[run]\nduraton_s = 1.0\n");
  CHECK(has(e, "scene.toml:11"));
  CHECK(has(e, "unknown key run.duraton_s"));
  CHECK(has(e, "did you mean run.duration_s?"));
  CHECK(has(error_of(std::string(kBase) + "[solf_sphere]\nsteps_per_contact = 3\n"), "did you mean soft_sphere?"));
}

TEST_CASE("wrong types, missing values and invalid TOML are named") {
  std::string e = error_of(R"([balls]
diameter_mm = "big"
count = 3
)");
  CHECK(has(e, "scene.toml:2"));
  CHECK(has(e, "balls.diameter_mm must be a number, got a string"));
  e = error_of("[balls]\ncount = 3\n");
  CHECK(has(e, "balls.diameter_mm is missing"));
  e = error_of("[balls]\ndiameter_mm = 3\n");
  CHECK(has(e, "needs exactly one of total_mass_g or count"));
  e = error_of("[balls\ndiameter_mm = 3\n");
  CHECK(has(e, "not valid TOML"));
  e = error_of("[balls]\ndiameter_mm = 3\ncount = 2.5\n");
  CHECK(has(e, "balls.count must be a whole number"));
  e = error_of(std::string(kBase) + "[gravity]\nvector_m_s2 = [0, 0]\n");
  CHECK(has(e, "gravity.vector_m_s2 must be an array of 3 numbers"));
  e = error_of(std::string(kBase) + "[run]\nduration_s = nan\n");
  CHECK(has(e, "must be a finite number"));
}

TEST_CASE("restitution outside 0 < e <= 1 and negative friction are refused, never clamped") {
  for (const char* bad : {"0.0", "-0.2", "1.0001"}) {
    const std::string e = error_of(kBase, {std::string("material.restitution=") + bad});
    CHECK(has(e, "material.restitution must be in (0, 1]"));
  }
  CHECK(error_of(kBase, {"material.restitution=1.0"}).empty());
  CHECK(has(error_of(kBase, {"material.friction=-0.1"}), "material.friction must be >= 0"));
}

TEST_CASE("non-positive sizes and masses are refused") {
  CHECK(has(error_of(kBase, {"balls.diameter_mm=0"}), "balls.diameter_mm must be > 0"));
  CHECK(has(error_of(kBase, {"balls.total_mass_g=-1"}), "balls.total_mass_g must be > 0"));
  CHECK(has(error_of(kBase, {"vial.length_mm=0"}), "vial.length_mm must be > 0"));
  CHECK(has(error_of(kBase, {"vial.diameter_mm=-3"}), "vial.diameter_mm must be > 0"));
  CHECK(has(error_of(kBase, {"balls.density_kg_m3=0"}), "balls.density_kg_m3 must be > 0"));
  CHECK(has(error_of(kBase, {"material.youngs_modulus_gpa=0"}), "material.youngs_modulus_gpa must be > 0"));
  CHECK(has(error_of(kBase, {"balls.total_mass_g=0.1"}), "less than half a ball"));
}

TEST_CASE("a ball that does not fit in the vial is refused") {
  const std::string e = error_of(kBase, {"balls.diameter_mm=40"});
  CHECK(has(e, "the ball does not fit in the vial"));
  CHECK(has(e, "--set balls.diameter_mm=40"));
  const std::string f = error_of("[vial]\ndiameter_mm = 10\n[balls]\ndiameter_mm = 12\ncount = 1\n");
  CHECK(has(f, "scene.toml:4: balls.diameter_mm = 12 mm: the ball does not fit in the vial"));
}

TEST_CASE("a load that cannot be placed says how full the vial is") {
  const std::string e = error_of(kBase, {"balls.total_mass_g=300"});
  CHECK(has(e, "cannot be placed without overlap"));
  CHECK(has(e, "% of the vial volume"));
  // 40 % full by volume still places (dense packs are a use case).
  const Scene s = load_scene_string(kBase, "scene.toml", {"balls.total_mass_g=210"}).scene;
  CHECK(fill_fraction(s) > 0.40);
  CHECK(error_of(kBase, {"balls.total_mass_g=210"}).empty());
}

TEST_CASE("a duration not longer than the warm-up is refused") {
  const std::string e = error_of(std::string(kBase) + "[run]\nduration_s = 0.1\nwarmup_s = 0.2\n");
  CHECK(has(e, "run.duration_s = 0.1 s must be longer than run.warmup_s = 0.2 s"));
}

TEST_CASE("soft-sphere settings out of range are refused by the loader (the stability limit is the engine's)") {
  CHECK(has(error_of(kBase, {"soft_sphere.stiffness_scale=0"}), "stiffness_scale must be > 0"));
  CHECK(has(error_of(kBase, {"soft_sphere.steps_per_contact=0"}), "steps_per_contact must be > 0"));
  CHECK(has(error_of(kBase, {"soft_sphere.tangential_model=\"hertz\""}), "must be \"walton\" or \"coulomb_spring\""));
  // A step past the integrator's limit is a scene the loader accepts and the soft engine refuses
  // (tests/soft_sphere/test_soft_engine.cpp): the event engine can still run it.
  CHECK(load_scene_string(kBase, "scene.toml", {"soft_sphere.steps_per_contact=1.5"}).warnings.empty());
}

TEST_CASE("other motion and placement rules") {
  CHECK(has(error_of(std::string(kBase) + "[motion.precession]\ntilt_deg = 120\n"), "tilt_deg must be in [0, 90]"));
  CHECK(has(error_of(std::string(kBase) + "[[motion.translation]]\naxis = \"w\"\namplitude_mm = 1\n"),
            "must be \"x\", \"y\", \"z\""));
  CHECK(has(error_of(std::string(kBase) + "[motion]\nfrequency_hz = 10\n[[motion.translation]]\naxis = \"x\"\namplitude_mm = 1\nharmonic = 0\n"),
            "harmonic must be a whole number from 1 to 1000"));
  CHECK(has(error_of(std::string(kBase) + "[[motion.translation]]\naxis = \"x\"\namplitude_mm = 1\n"),
            "frequency_hz is 0 but"));
  CHECK(has(error_of("[balls]\ndiameter_mm = 4\n[[balls.at]]\nposition_mm = [0, 0, 27.0]\n"), "pokes"));
  CHECK(has(error_of("[balls]\ndiameter_mm = 4\n[[balls.at]]\nposition_mm = [0, 0, 0]\n[[balls.at]]\nposition_mm = [0, 0, 3.9]\n"),
            "overlaps balls.at[0]"));
}

TEST_CASE("the TC rule: pair by default with no window, ball with t_c x 1, bad values named") {
  const Scene pair = load_scene_string(kBase, "scene.toml").scene;
  CHECK(pair.event.tc_rule == TcRule::pair);
  CHECK(std::isinf(pair.event.tc_scale));
  CHECK(load_scene_string(kBase, "scene.toml", {"event_driven.tc_scale=10"}).scene.event.tc_scale == 10);
  CHECK(pair.event.tc_smooth_fraction == doctest::Approx(0.003));
  const Scene ball = load_scene_string(kBase, "scene.toml", {"event_driven.tc_rule=ball"}).scene;
  CHECK(ball.event.tc_rule == TcRule::ball);
  CHECK(ball.event.tc_scale == 1);  // the first rule as it was shipped
  CHECK(load_scene_string(kBase, "scene.toml", {"event_driven.tc_rule=ball", "event_driven.tc_scale=3"}).scene.event.tc_scale == 3);
  CHECK(has(error_of(kBase, {"event_driven.tc_rule=per_ball"}), "tc_rule must be \"pair\" or \"ball\" (got \"per_ball\")"));
  CHECK(has(error_of(kBase, {"event_driven.tc_smooth_fraction=2"}), "tc_smooth_fraction must be in [0, 1]"));
  CHECK(has(error_of(kBase, {"event_driven.tc_scale=nan"}), "tc_scale must be a finite number or inf, got nan"));
  CHECK(has(error_of(kBase, {"event_driven.tc_scale=-1"}), "tc_scale must be >= 0"));
  CHECK(has(error_of(kBase, {"event_driven.tc_rule=ball", "event_driven.tc_scale=inf"}),
            "tc_scale must be finite with tc_rule = \"ball\""));
  // the resolved scene text carries the rule, so a checkpoint or cache of the other rule never matches
  CHECK(scene_to_toml(pair).find("tc_rule = \"pair\"") != std::string::npos);
  CHECK(scene_to_toml(ball).find("tc_rule = \"ball\"") != std::string::npos);
  // and the window, no window written as TOML's inf, read back as it was
  CHECK(scene_to_toml(pair).find("tc_scale = inf") != std::string::npos);
  CHECK(std::isinf(load_scene_string(scene_to_toml(pair), "resolved.toml").scene.event.tc_scale));
}

TEST_CASE("a ball load on the command line replaces the file's, and an empty --set value unsets a key") {
  const LoadedScene by_count = load_scene_string(kBase, "scene.toml", {"balls.count=10"});
  CHECK(by_count.scene.balls.count == 10);  // the file's total_mass_g = 25 is replaced, not "both are given"
  const LoadedScene back = load_scene_string(kBase, "scene.toml", {"balls.count=10", "balls.total_mass_g=12.5"});
  CHECK(back.scene.balls.count == load_scene_string(kBase, "scene.toml", {"balls.total_mass_g=12.5"}).scene.balls.count);
  // Unset: the key's default applies (friction 0.4), and a required key unset is missing.
  const Scene rough = load_scene_string(std::string(kBase) + "friction = 0.1\n", "scene.toml", {"material.friction="}).scene;
  CHECK(rough.material.friction == 0.4);
  CHECK(has(error_of(kBase, {"balls.total_mass_g="}), "[balls] needs exactly one of total_mass_g or count"));
}

TEST_CASE("values far outside every real material warn, naming the key and the likely unit mistake") {
  const LoadedScene pa = load_scene_string(kBase, "scene.toml", {"material.youngs_modulus_gpa=200e9"});
  REQUIRE(pa.warnings.size() == 1);
  CHECK(has(pa.warnings[0], "--set material.youngs_modulus_gpa=200e9: material.youngs_modulus_gpa = 2e+11 GPa is outside every real material"));
  const LoadedScene gcc = load_scene_string(kBase, "scene.toml", {"balls.density_kg_m3=7.86"});
  REQUIRE(gcc.warnings.size() == 1);
  CHECK(has(gcc.warnings[0], "a value in g/cm^3?"));
  CHECK(load_scene_string(kBase, "scene.toml", {"material.youngs_modulus_gpa=1000", "balls.density_kg_m3=19300"}).warnings.empty());
}

TEST_SUITE_END();

TEST_CASE("[motion.planetary]: the makers' terms make the translation and the spin; mixed with other motion keys it is refused") {
  const std::string planetary = std::string(kBase) + "[motion.planetary]\ndisc_rpm = 300\nsun_radius_mm = 70.5\n";
  const Scene s = load_scene_string(planetary, "scene.toml").scene;
  CHECK(s.planetary.on);
  CHECK(s.planetary.speed_ratio == -2.0);  // the makers' 1 : -2 by default
  CHECK(s.frequency_hz == 5.0);
  REQUIRE(s.translation.size() == 2);
  CHECK(s.translation[0].amplitude_m == doctest::Approx(0.0705));
  CHECK(s.precession.spin);
  CHECK(s.precession.tilt_rad == 0.0);
  CHECK_FALSE(s.precession.rate_locked);
  CHECK(s.precession.rate_rad_s == doctest::Approx(-2 * M_PI * 5.0));
  // Written out and read back: the same makers' terms and the same motion, to the bit.
  const std::string text = scene_to_toml(s);
  CHECK(has(text, "[motion.planetary]"));
  CHECK_FALSE(has(text, "[[motion.translation]]"));
  const Scene b = load_scene_string(text, "resolved.toml").scene;
  CHECK(scene_to_toml(b) == text);
  CHECK(b.precession.rate_rad_s == s.precession.rate_rad_s);
  CHECK(b.translation[1].amplitude_m == s.translation[1].amplitude_m);
  CHECK(has(error_of(planetary, {"motion.frequency_hz=10"}), "does not go with [motion.planetary]"));
  CHECK(has(error_of(planetary + "[motion.precession]\ntilt_deg = 10\n"), "does not go with [motion.planetary]"));
  CHECK(has(error_of(planetary, {"motion.planetary.disc_rpm=0"}), "motion.planetary.disc_rpm"));
  CHECK(has(error_of(planetary, {"motion.planetary.sun_radius_mm=-1"}), "must be > 0"));
  CHECK(has(error_of(std::string(kBase) + "[motion.planetary]\ndisc_rpm = 300\n"), "sun_radius_mm"));
  CHECK(has(error_of(planetary, {"motion.planetary.ratio=-2"}), "ratio"));  // an unknown key, named
}

TEST_CASE("[vial] shape: the cylinder by default, rounded rims with their fillet, the capsule; written back only when not the cylinder") {
  const Scene flat = load_scene_string(kBase, "scene.toml").scene;
  CHECK(flat.vial.fillet_m == 0.0);
  CHECK_FALSE(has(scene_to_toml(flat), "shape"));
  const Scene rounded = load_scene_string(kBase, "scene.toml", {"vial.shape=\"rounded\"", "vial.fillet_mm=6"}).scene;
  CHECK(rounded.vial.fillet_m == doctest::Approx(0.006).epsilon(1e-15));
  CHECK_FALSE(rounded.vial.is_capsule());
  const Scene capsule = load_scene_string(kBase, "scene.toml", {"vial.shape=\"capsule\""}).scene;
  CHECK(capsule.vial.fillet_m == capsule.vial.radius_m);
  CHECK(capsule.vial.is_capsule());
  for (const Scene* s : {&rounded, &capsule}) {
    const std::string text = scene_to_toml(*s);
    CHECK(has(text, "shape = "));
    CHECK(scene_to_toml(load_scene_string(text, "resolved.toml").scene) == text);
  }
  CHECK(has(error_of(kBase, {"vial.shape=\"rounded\""}), "fillet_mm"));
  CHECK(has(error_of(kBase, {"vial.shape=\"rounded\"", "vial.fillet_mm=20"}), "at most the radius"));
  CHECK(has(error_of(kBase, {"vial.fillet_mm=3"}), "goes with shape = \"rounded\""));
  CHECK(has(error_of(kBase, {"vial.shape=\"capsule\"", "vial.fillet_mm=3"}), "is the radius in a capsule"));
  CHECK(has(error_of(kBase, {"vial.shape=\"capsule\"", "vial.length_mm=30"}), "at least its diameter"));
  CHECK(has(error_of(kBase, {"vial.shape=\"egg\""}), "must be \"cylinder\", \"rounded\" or \"capsule\""));
}

TEST_CASE("event_driven.wall_hold: one contact duration by default, written back; 0 turns it off; negative refused") {
  const Scene dflt = load_scene_string(kBase, "scene.toml").scene;
  CHECK(dflt.event.wall_hold == 1.0);
  CHECK(has(scene_to_toml(dflt), "wall_hold = 1"));
  const Scene off = load_scene_string(kBase, "scene.toml", {"event_driven.wall_hold=0"}).scene;
  CHECK(off.event.wall_hold == 0.0);
  const std::string off_text = scene_to_toml(off);
  CHECK(has(off_text, "wall_hold = 0"));  // written even when off, so the resolved scene runs the same
  CHECK(load_scene_string(off_text, "resolved.toml").scene.event.wall_hold == 0.0);
  const Scene on = load_scene_string(kBase, "scene.toml", {"event_driven.wall_hold=1.5"}).scene;
  CHECK(on.event.wall_hold == 1.5);
  const std::string text = scene_to_toml(on);
  CHECK(has(text, "wall_hold = 1.5"));
  CHECK(scene_to_toml(load_scene_string(text, "resolved.toml").scene) == text);
  CHECK(has(error_of(kBase, {"event_driven.wall_hold=-1"}), "must be >= 0"));
}

TEST_CASE("[motion.mixer]: the makers' terms make the frequency, the arm's swing and the jar's pose; [motion.swing] composes") {
  const std::string mixer = std::string(kBase) + "[motion.mixer]\nfrequency_hz = 25\narm_length_mm = 100\namplitude_mm = 9\n";
  const Scene s = load_scene_string(mixer, "scene.toml").scene;
  CHECK(s.mixer.on);
  CHECK(s.frequency_hz == 25.0);
  CHECK(s.swing.on());
  CHECK(s.swing.amplitude_rad == doctest::Approx(0.09).epsilon(1e-15));  // 9 mm of arc on a 100 mm arm
  CHECK((s.swing.pivot_m - Vec3(0, -0.1, 0)).norm() < 1e-17);
  CHECK((s.swing.axis - Vec3::UnitZ()).norm() == 0.0);
  CHECK((s.precession.cone_axis - Vec3::UnitX()).norm() == 0.0);  // the jar along the arc's tangent
  CHECK(s.precession.rate_rad_s == 0.0);
  CHECK(s.translation.empty());
  const std::string text = scene_to_toml(s);
  CHECK(has(text, "[motion.mixer]"));
  CHECK_FALSE(has(text, "[motion.swing]"));
  const Scene b = load_scene_string(text, "resolved.toml").scene;
  CHECK(scene_to_toml(b) == text);
  CHECK(b.swing.amplitude_rad == s.swing.amplitude_rad);
  CHECK(has(error_of(mixer, {"motion.frequency_hz=10"}), "does not go with [motion.mixer]"));
  CHECK(has(error_of(mixer, {"motion.mixer.frequency_hz=0"}), "motion.mixer.frequency_hz"));
  CHECK(has(error_of(mixer, {"motion.mixer.amplitude_mm=400"}), "at most 180"));
  CHECK(has(error_of(std::string(kBase) + "[motion.mixer]\nfrequency_hz = 25\namplitude_mm = 9\n"), "arm_length_mm"));
  CHECK(has(error_of(mixer + "[motion.planetary]\ndisc_rpm = 300\nsun_radius_mm = 70.5\n"), "a jar is in one mill"));
  // The general swing, after a translation: written back as it was read.
  const std::string swing = std::string(kBase) +
                            "[motion]\nfrequency_hz = 10\n[[motion.translation]]\naxis = \"x\"\namplitude_mm = 5\n"
                            "[motion.swing]\npivot_mm = [0, 0, 80]\naxis = \"y\"\namplitude_deg = 12\nphase_deg = 30\n";
  const Scene w = load_scene_string(swing, "scene.toml").scene;
  CHECK(w.swing.amplitude_rad == doctest::Approx(12 * M_PI / 180));
  CHECK((w.swing.pivot_m - Vec3(0, 0, 0.08)).norm() < 1e-17);
  const std::string wtext = scene_to_toml(w);
  CHECK(has(wtext, "[motion.swing]"));
  CHECK(scene_to_toml(load_scene_string(wtext, "resolved.toml").scene) == wtext);
  CHECK(has(error_of(swing, {"motion.swing.amplitude_deg=0"}), "must be in (0, 180]"));
  CHECK(has(error_of(std::string(kBase) + "[motion.swing]\npivot_mm = [0, 0, 80]\namplitude_deg = 12\n"), "frequency_hz > 0"));
  // A scene without a swing writes none: its text (a study cell's key) is unchanged.
  CHECK_FALSE(has(scene_to_toml(load_scene_string(kBase, "scene.toml").scene), "swing"));
}

TEST_CASE("[powder] milling_time_min: minutes in, seconds inside, written back only when given; it needs a powder mass") {
  const Scene s = load_scene_string(std::string(kBase) + "[powder]\nmass_g = 5\nmilling_time_min = 90\n", "scene.toml").scene;
  CHECK(s.milling_time_s == 5400.0);
  CHECK(has(scene_to_toml(s), "milling_time_min = 90"));
  CHECK_FALSE(has(scene_to_toml(load_scene_string(kBase, "scene.toml").scene), "milling_time_min"));
  CHECK(has(error_of(std::string(kBase) + "[powder]\nmilling_time_min = 30\n"), "needs powder.mass_g"));
  CHECK(has(error_of(std::string(kBase) + "[powder]\nmass_g = 5\nmilling_time_min = -1\n"), "must be >= 0"));
}
