#pragma once
// The figures are drawn by Python scripts in scripts/ (matplotlib, Debian's python3-matplotlib
// and python3-h5py in /usr/bin/python3; MILLSIM_PYTHON overrides the interpreter).
#include <string>

namespace millsim::compare {

/// Runs scripts/`script` on folder `dir`. A missing script or a failing interpreter is a
/// warning on stderr (the tables are written already), never an error; returns success.
bool draw_figures(const std::string& script, const std::string& dir);

}  // namespace millsim::compare
