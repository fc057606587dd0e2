#include "io/checkpoint_file.hpp"

#include "io/h5_util.hpp"

#include <cstdio>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

namespace millsim {

using namespace io;

namespace {
// 3: the run driver saves its clocks and then each observer's state; a format-2 checkpoint
// (observers' state in another order) is refused by name.
// 4: the state archive starts with its format and a byte-order mark (core/state_archive.hpp).
constexpr const char* kCheckpointFormat = "millsim checkpoint 4";
constexpr char kOverrideSeparator = '\x1f';  // ASCII unit separator: not in any --set value
constexpr const char* kNotACheckpoint = "not a millsim checkpoint";

/// Make a file's content durable before it is renamed into place.
void sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ::close(fd);
  if (!ok) throw std::runtime_error(path + ": cannot sync the checkpoint to disk");
}

void write_contents(hid_t f, const RunCheckpoint& c, const Columns& balls, const std::string& tmp) {
  string_attribute(f, "format", kCheckpointFormat, tmp);
  string_attribute(f, "millsim_version", c.identity.version, tmp);
  string_attribute(f, "engine", c.identity.engine, tmp);
  string_attribute(f, "scene_toml", c.identity.scene_toml, tmp);
  string_attribute(f, "scene_source_name", c.scene_source_name, tmp);
  string_attribute(f, "scene_source_toml", c.scene_source_toml, tmp);
  std::string joined;
  for (const auto& o : c.scene_overrides) joined += o + kOverrideSeparator;
  string_attribute(f, "scene_overrides", joined, tmp);
  number_attribute<double>(f, "time_s", c.time_s, tmp);
  number_attribute<std::uint64_t>(f, "impacts_in_file", c.impacts_in_file, tmp);
  number_attribute<std::uint64_t>(f, "frames_in_file", c.frames_in_file, tmp);
  number_attribute<double>(f, "frames_every_s", c.frames_every_s, tmp);
  number_attribute<double>(f, "checkpoint_every_s", c.checkpoint_every_s, tmp);
  hsize_t n = c.state.size();
  H5Space sp(H5Screate_simple(1, &n, nullptr));
  H5Dataset d(checked(H5Dcreate2(f, "state", H5T_NATIVE_UINT8, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating /state", tmp));
  if (n) check(H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.state.data()), "writing /state (is the disk full?)", tmp);
  H5Group g = create_group(f, "balls", tmp);
  for (const auto& [name, v] : balls.columns) write_1d(g, name, v, tmp);
}
}  // namespace

std::string checkpoint_path_for(const std::string& run_file) {
  const std::string ext = ".h5";
  const bool h5 = run_file.size() > ext.size() && run_file.compare(run_file.size() - ext.size(), ext.size(), ext) == 0;
  return (h5 ? run_file.substr(0, run_file.size() - ext.size()) : run_file) + ".checkpoint.h5";
}

void write_checkpoint_file(const std::string& path, const RunCheckpoint& c, const Columns& balls) {
  const std::string tmp = path + ".tmp";
  // The latest format stores attributes of any size (the scene text).
  H5File f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, run_file_access(false)));
  if (!f.valid()) throw std::runtime_error(tmp + ": cannot create the checkpoint (is the folder writable?)");
  try {
    write_contents(f, c, balls, tmp);
  } catch (...) {
    f.close();
    std::remove(tmp.c_str());
    throw;
  }
  if (f.close() < 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(tmp + ": cannot write the checkpoint (is the disk full?)");
  }
  sync_file(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot move the checkpoint into place");
}

RunCheckpoint read_checkpoint_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  H5File f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw std::runtime_error(path + ": cannot open the checkpoint (missing, or not an HDF5 file)");
  RunCheckpoint c;
  if (read_string_attribute(f, "format") != kCheckpointFormat)
    throw std::runtime_error(path + ": not a millsim checkpoint of this format (format '" + read_string_attribute(f, "format") +
                             "', this build reads '" + kCheckpointFormat + "')");
  c.identity = {read_string_attribute(f, "millsim_version"), read_string_attribute(f, "engine"),
                read_string_attribute(f, "scene_toml")};
  c.scene_source_name = read_string_attribute(f, "scene_source_name");
  c.scene_source_toml = read_string_attribute(f, "scene_source_toml");
  const std::string joined = read_string_attribute(f, "scene_overrides");
  for (std::size_t a = 0, b; (b = joined.find(kOverrideSeparator, a)) != std::string::npos; a = b + 1)
    c.scene_overrides.push_back(joined.substr(a, b - a));
  c.time_s = read_number_attribute<double>(f, "time_s", path, kNotACheckpoint);
  c.impacts_in_file = read_number_attribute<std::uint64_t>(f, "impacts_in_file", path, kNotACheckpoint);
  c.frames_in_file = read_number_attribute<std::uint64_t>(f, "frames_in_file", path, kNotACheckpoint);
  c.frames_every_s = read_number_attribute<double>(f, "frames_every_s", path, kNotACheckpoint);
  c.checkpoint_every_s = read_number_attribute<double>(f, "checkpoint_every_s", path, kNotACheckpoint);
  H5Dataset d(H5Dopen2(f, "state", H5P_DEFAULT));
  if (!d.valid()) throw std::runtime_error(path + ": the checkpoint has no /state");
  c.state.resize(rows_of(d));
  if (!c.state.empty() && H5Dread(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.state.data()) < 0)
    throw std::runtime_error(path + ": cannot read the checkpoint's /state (damaged file)");
  return c;
}

}  // namespace millsim
