#pragma once
// The figures are drawn by Python scripts in scripts/ (matplotlib, Debian's python3-matplotlib
// and python3-h5py in /usr/bin/python3; MILLSIM_PYTHON overrides the interpreter).
#include <string>
#include <vector>

namespace millsim::compare {

/// A folder of millsim's shared files ("scripts", "configs"): share/millsim/<what> beside the
/// executable or one folder up (installed: <prefix>/bin and <prefix>/share; in the build tree,
/// links to the source's folders). Throws std::runtime_error naming where it looked.
std::string share_dir(const std::string& what);
/// The folder of the helper scripts: $MILLSIM_SCRIPTS, else share_dir("scripts").
std::string scripts_dir();
/// Runs `script` of scripts_dir() with `args` (no shell: arguments pass as they are) and waits
/// for it. Returns the script's exit status; throws std::runtime_error if the script or the
/// interpreter cannot be started.
int run_python_script(const std::string& script, const std::vector<std::string>& args);

/// Runs scripts/`script` on folder `dir`. A missing script or a failing interpreter is a
/// warning on stderr (the tables are written already), never an error; returns success.
bool draw_figures(const std::string& script, const std::string& dir);

}  // namespace millsim::compare
