#include "compare/plots.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

extern char** environ;

namespace millsim::compare {

std::string share_dir(const std::string& what) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the running executable (/proc/self/exe)");
  // Installed: <prefix>/bin/millsim and <prefix>/share/millsim/<what>; in the build tree, the
  // build's share/millsim/<what> links to the source's folder.
  const std::string sub = "share/millsim/" + what;
  for (const auto& dir : {exe.parent_path() / sub, exe.parent_path().parent_path() / sub})
    if (std::filesystem::is_directory(dir)) return dir.string();
  throw std::runtime_error("no " + sub + " next to " + exe.string() + " or one folder up");
}

std::string scripts_dir() {
  if (const char* env = std::getenv("MILLSIM_SCRIPTS")) return env;
  try {
    return share_dir("scripts");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + ": set MILLSIM_SCRIPTS");
  }
}

int run_python_script(const std::string& script, const std::vector<std::string>& args) {
  const char* py_env = std::getenv("MILLSIM_PYTHON");
  const std::string py = py_env ? py_env : "/usr/bin/python3";
  const std::string path = scripts_dir() + "/" + script;
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + " is missing");
  std::vector<std::string> all{py, path};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (const int rc = posix_spawnp(&pid, py.c_str(), nullptr, nullptr, argv.data(), environ); rc != 0)
    throw std::runtime_error("cannot start " + py + " (" + std::strerror(rc) +
                             "): install python3-matplotlib and python3-h5py, or set MILLSIM_PYTHON");
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

bool draw_figures(const std::string& script, const std::string& dir) {
  try {
    if (run_python_script(script, {dir}) == 0) return true;
    std::cerr << "warning: scripts/" << script << " failed on " << dir << "; the report and tables are written\n";
  } catch (const std::exception& e) {
    std::cerr << "warning: the figures are not drawn: " << e.what() << "\n";
  }
  return false;
}

}  // namespace millsim::compare
