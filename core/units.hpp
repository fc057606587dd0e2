#pragma once
// The scene files' units into SI, one function each: the loader converts with these, and the
// resolved scene's writer (scene_to_toml) writes for each value the text these convert back to
// the same double (unit_text), so a run file's scene runs again bit for bit.
#include <numbers>

namespace millsim::units {

inline double mm(double v) { return v * 1e-3; }                         ///< mm -> m (and mm/s -> m/s)
inline double radius_of_diameter_mm(double d) { return 0.5e-3 * d; }    ///< a diameter in mm -> the radius [m]
inline double deg(double v) { return v * (std::numbers::pi / 180.0); }  ///< degrees -> rad
inline double rpm(double v) { return v * 2 * std::numbers::pi / 60.0; }  ///< rpm -> rad/s
inline double gpa(double v) { return v * 1e9; }                         ///< GPa -> Pa
inline double gram(double v) { return v * 1e-3; }                       ///< g -> kg
inline double minute(double v) { return 60.0 * v; }                     ///< min -> s

}  // namespace millsim::units
