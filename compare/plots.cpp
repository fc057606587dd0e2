#include "compare/plots.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace millsim::compare {

bool draw_figures(const std::string& script, const std::string& dir) {
  const char* py = std::getenv("MILLSIM_PYTHON");
  const std::string path = std::string(MILLSIM_SOURCE_DIR) + "/scripts/" + script;
  const std::string cmd = std::string(py ? py : "/usr/bin/python3") + " \"" + path + "\" \"" + dir + "\"";
  if (!std::filesystem::exists(path)) {
    std::cerr << "warning: " << path << " is missing; the figures are not drawn\n";
    return false;
  }
  if (std::system(cmd.c_str()) != 0) {
    std::cerr << "warning: the figures could not be drawn (" << cmd << "); the report and tables are written\n";
    return false;
  }
  return true;
}

}  // namespace millsim::compare
