#include "core/hdf5_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <type_traits>

#include <fcntl.h>
#include <unistd.h>

namespace millsim {

double Summary::number(const std::string& key) const {
  const SummaryValue* v = find(key);
  if (!v) return NAN;
  if (auto d = std::get_if<double>(v)) return *d;
  if (auto i = std::get_if<long long>(v)) return static_cast<double>(*i);
  return NAN;
}

namespace {

void check(herr_t status, const std::string& what, const std::string& path) {
  if (status < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
}
hid_t checked(hid_t id, const std::string& what, const std::string& path) {
  if (id < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
  return id;
}

void string_attribute(hid_t obj, const char* name, const std::string& value, const std::string& path) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.empty() ? 1 : value.size());
  H5Tset_cset(t, H5T_CSET_UTF8);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), std::string("writing attribute ") + name, path);
  check(H5Awrite(a, t, value.empty() ? "" : value.data()), std::string("writing attribute ") + name, path);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

/// The HDF5 type of a number attribute: std::uint64_t as UINT64, double as DOUBLE.
template <class T>
hid_t number_type() {
  static_assert(std::is_same_v<T, std::uint64_t> || std::is_same_v<T, double>);
  return std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_UINT64;
}

/// A scalar number attribute (number_type).
template <class T>
void number_attribute(hid_t obj, const char* name, T value, const std::string& path) {
  const hid_t type = number_type<T>();
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = checked(H5Acreate2(obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT), "writing attribute", path);
  check(H5Awrite(a, type, &value), "writing attribute", path);
  H5Aclose(a);
  H5Sclose(sp);
}

std::string read_string_attribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return {};
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  std::string v;
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {  // as h5py writes them
    char* p = nullptr;
    hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));  // HDF5 converts no string between ASCII and UTF-8
    if (H5Aread(a, mt, &p) >= 0 && p) {
      v = p;
      H5free_memory(p);
    }
    H5Tclose(mt);
  } else if (H5Tget_class(t) == H5T_STRING) {
    v.resize(H5Tget_size(t));
    hid_t mt = H5Tcopy(t);
    if (H5Aread(a, mt, v.data()) < 0) v.clear();
    H5Tclose(mt);
    while (!v.empty() && v.back() == '\0') v.pop_back();
  }
  H5Tclose(t);
  H5Aclose(a);
  return v;
}

/// File access for run files: the latest format, which SWMR needs. `clear_flags` lets a run
/// reopen its own file after a kill (the superblock still marks it open for writing, as
/// `h5clear -s` would clear it).
hid_t run_file_access(bool clear_flags) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  if (clear_flags) {
    hbool_t clear = 1;
    H5Pset(fapl, "clear_status_flags", &clear);
  }
  return fapl;
}

/// Rows of a dataset extendible along its first dimension.
hsize_t rows_of(hid_t d) {
  hid_t fs = H5Dget_space(d);
  hsize_t dims[4] = {0, 0, 0, 0};
  H5Sget_simple_extent_dims(fs, dims, nullptr);
  H5Sclose(fs);
  return dims[0];
}

void set_rows(hid_t d, hsize_t rows, const std::string& what, const std::string& path) {
  hid_t fs = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(fs);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  H5Sclose(fs);
  dims[0] = rows;
  check(H5Dset_extent(d, dims.data()), "cutting " + what + " back to the checkpoint", path);
}

hid_t impact_type() {
  hid_t kind = H5Tenum_create(H5T_NATIVE_INT8);
  std::int8_t v = 0;
  H5Tenum_insert(kind, "ball_ball", &v);
  v = 1;
  H5Tenum_insert(kind, "ball_side", &v);
  v = 2;
  H5Tenum_insert(kind, "ball_cap", &v);
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(Impact));
  H5Tinsert(t, "t", offsetof(Impact, t), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "kind", offsetof(Impact, kind), kind);
  H5Tinsert(t, "i", offsetof(Impact, i), H5T_NATIVE_INT32);
  H5Tinsert(t, "j", offsetof(Impact, j), H5T_NATIVE_INT32);
  H5Tinsert(t, "dissipated_J", offsetof(Impact, dissipated_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "dissipated_normal_J", offsetof(Impact, dissipated_normal_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "dissipated_tangential_J", offsetof(Impact, dissipated_tangential_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "impact_angle_deg", offsetof(Impact, impact_angle_deg), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "v_n", offsetof(Impact, v_n), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "v_t", offsetof(Impact, v_t), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "duration_s", offsetof(Impact, duration_s), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "max_overlap_m", offsetof(Impact, max_overlap_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "wall_work_J", offsetof(Impact, wall_work_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "flags", offsetof(Impact, flags), H5T_NATIVE_UINT32);
  H5Tinsert(t, "contact_x_m", offsetof(Impact, contact_x_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "contact_y_m", offsetof(Impact, contact_y_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "contact_z_m", offsetof(Impact, contact_z_m), H5T_NATIVE_DOUBLE);
  H5Tclose(kind);
  return t;
}

void write_1d(hid_t loc, const std::string& name, const std::vector<double>& v, const std::string& path) {
  hsize_t n = v.size();
  hid_t sp = H5Screate_simple(1, &n, nullptr);
  hid_t d = checked(H5Dcreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    "creating dataset " + name, path);
  if (n) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "writing " + name, path);
  H5Dclose(d);
  H5Sclose(sp);
}

hid_t group_path(hid_t file, const std::string& group, const std::string& path) {
  // Create intermediate groups ("spectra/energy").
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t g = checked(H5Gcreate2(file, group.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "creating group " + group, path);
  H5Pclose(lcpl);
  return g;
}

/// A chunked dataset of `tail` doubles per row, extendible along rows (frames).
hid_t extendible(hid_t g, const char* name, std::vector<hsize_t> tail, const std::string& path) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{16};
  for (hsize_t d : tail) dims.push_back(d), maxdims.push_back(d), chunk.push_back(d);
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  H5Pset_deflate(dcpl, 4);
  hid_t d = checked(H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                    std::string("creating /frames/") + name, path);
  H5Pclose(dcpl);
  H5Sclose(sp);
  return d;
}

void append_row(hid_t d, hsize_t row, const double* data, const std::string& path) {
  hid_t fs = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(fs);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  H5Sclose(fs);
  dims[0] = row + 1;
  check(H5Dset_extent(d, dims.data()), "extending /frames", path);
  fs = H5Dget_space(d);
  std::vector<hsize_t> offset(rank, 0), count = dims;
  offset[0] = row;
  count[0] = 1;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, offset.data(), nullptr, count.data(), nullptr);
  hid_t ms = H5Screate_simple(rank, count.data(), nullptr);
  check(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, data), "writing /frames (is the disk full?)", path);
  H5Sclose(ms);
  H5Sclose(fs);
}

}  // namespace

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

void disable_hdf5_exit_teardown() { H5dont_atexit(); }

std::string utc_timestamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void write_table_file(const std::string& path, const std::string& group, const H5Table& table,
                      const std::vector<std::pair<std::string, std::string>>& attributes) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path + ": cannot create the file");
  for (const auto& [k, v] : attributes) string_attribute(f, k.c_str(), v, path);
  hid_t g = group_path(f, group, path);
  for (const auto& [name, col] : table.numbers) write_1d(g, name, col, path);
  for (const auto& [name, col] : table.text) {
    std::size_t width = 1;
    for (const auto& sv : col) width = std::max(width, sv.size());
    std::vector<char> buf(col.size() * width, '\0');
    for (std::size_t k = 0; k < col.size(); ++k) std::copy(col[k].begin(), col[k].end(), buf.begin() + static_cast<long>(k * width));
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, width);
    H5Tset_strpad(t, H5T_STR_NULLPAD);
    hsize_t n = col.size();
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = checked(H5Dcreate2(g, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating " + name, path);
    if (n) check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
    H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(t);
  }
  for (const auto& [name, rows] : table.rows) {
    std::size_t width = 0;
    for (const auto& r : rows) width = std::max(width, r.size());
    std::vector<double> buf(rows.size() * width, NAN);
    for (std::size_t k = 0; k < rows.size(); ++k) std::copy(rows[k].begin(), rows[k].end(), buf.begin() + static_cast<long>(k * width));
    hsize_t dims[2] = {rows.size(), width};
    hid_t sp = H5Screate_simple(2, dims, nullptr);
    hid_t d = checked(H5Dcreate2(g, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "creating " + name, path);
    if (!buf.empty()) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Gclose(g);
  H5Fclose(f);
}

H5RunWriter::H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts)
    : path_(path), chunk_(chunk_impacts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions, not printed
  hid_t fapl = run_file_access(false);
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (file_ < 0)
    throw std::runtime_error(path + ": cannot create the output file (does the folder exist and is it writable?)");
  string_attribute(file_, "millsim_version", attrs.version, path_);
  string_attribute(file_, "engine", attrs.engine, path_);
  string_attribute(file_, "scene_toml", attrs.scene_toml, path_);
  string_attribute(file_, "start_time_utc", attrs.start_time_utc, path_);
  number_attribute<std::uint64_t>(file_, "seed", attrs.seed, path_);

  type_ = impact_type();
  hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = chunk_;
  hid_t sp = H5Screate_simple(1, &dims, &maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  H5Pset_shuffle(dcpl);
  H5Pset_deflate(dcpl, 4);
  impacts_ = checked(H5Dcreate2(file_, "impacts", type_, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT), "creating /impacts", path_);
  H5Pclose(dcpl);
  H5Sclose(sp);
  string_attribute(impacts_, "kind_codes", "0 ball_ball, 1 ball_side, 2 ball_cap", path_);
  string_attribute(impacts_, "j_meaning", "partner ball id (ball_ball) or wall id: 0 side, 1 cap -a, 2 cap +a", path_);
  string_attribute(impacts_, "flag_bits", "1 open at end of run, 2 reload of an unseparated contact, 4 TC-elastic", path_);
  buffer_.reserve(chunk_);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

namespace {
// 2: the event engine saves its TC pair memory (issue 17); a format-1 checkpoint is refused by name.
constexpr const char* kCheckpointFormat = "millsim checkpoint 2";
constexpr char kOverrideSeparator = '\x1f';  // ASCII unit separator: not in any --set value

template <class T>
T read_number_attribute(hid_t obj, const char* name, const std::string& path) {
  const hid_t type = number_type<T>();
  T v{};
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0 || H5Aread(a, type, &v) < 0) {
    if (a >= 0) H5Aclose(a);
    throw std::runtime_error(path + ": not a millsim checkpoint (attribute " + name + " missing)");
  }
  H5Aclose(a);
  return v;
}
/// Make a file's content durable before it is renamed into place.
void sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ::close(fd);
  if (!ok) throw std::runtime_error(path + ": cannot sync the checkpoint to disk");
}
}  // namespace

std::string checkpoint_path_for(const std::string& run_file) {
  const std::string ext = ".h5";
  const bool h5 = run_file.size() > ext.size() && run_file.compare(run_file.size() - ext.size(), ext.size(), ext) == 0;
  return (h5 ? run_file.substr(0, run_file.size() - ext.size()) : run_file) + ".checkpoint.h5";
}

void write_checkpoint_file(const std::string& path, const RunCheckpoint& c, const Columns& balls) {
  const std::string tmp = path + ".tmp";
  hid_t fapl = run_file_access(false);  // the latest format stores attributes of any size (scene text)
  hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (f < 0) throw std::runtime_error(tmp + ": cannot create the checkpoint (is the folder writable?)");
  try {
    string_attribute(f, "format", kCheckpointFormat, tmp);
    string_attribute(f, "millsim_version", c.version, tmp);
    string_attribute(f, "engine", c.engine, tmp);
    string_attribute(f, "scene_toml", c.scene_toml, tmp);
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
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = checked(H5Dcreate2(f, "state", H5T_NATIVE_UINT8, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating /state", tmp);
    if (n) check(H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.state.data()), "writing /state (is the disk full?)", tmp);
    H5Dclose(d);
    H5Sclose(sp);
    hid_t g = group_path(f, "balls", tmp);
    for (const auto& [name, v] : balls.columns) write_1d(g, name, v, tmp);
    H5Gclose(g);
  } catch (...) {
    H5Fclose(f);
    std::remove(tmp.c_str());
    throw;
  }
  if (H5Fclose(f) < 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(tmp + ": cannot write the checkpoint (is the disk full?)");
  }
  sync_file(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot move the checkpoint into place");
}

RunCheckpoint read_checkpoint_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path + ": cannot open the checkpoint (missing, or not an HDF5 file)");
  RunCheckpoint c;
  try {
    if (read_string_attribute(f, "format") != kCheckpointFormat)
      throw std::runtime_error(path + ": not a millsim checkpoint of this format (format '" +
                               read_string_attribute(f, "format") + "', this build reads '" + kCheckpointFormat + "')");
    c.version = read_string_attribute(f, "millsim_version");
    c.engine = read_string_attribute(f, "engine");
    c.scene_toml = read_string_attribute(f, "scene_toml");
    c.scene_source_name = read_string_attribute(f, "scene_source_name");
    c.scene_source_toml = read_string_attribute(f, "scene_source_toml");
    const std::string joined = read_string_attribute(f, "scene_overrides");
    for (std::size_t a = 0, b; (b = joined.find(kOverrideSeparator, a)) != std::string::npos; a = b + 1)
      c.scene_overrides.push_back(joined.substr(a, b - a));
    c.time_s = read_number_attribute<double>(f, "time_s", path);
    c.impacts_in_file = read_number_attribute<std::uint64_t>(f, "impacts_in_file", path);
    c.frames_in_file = read_number_attribute<std::uint64_t>(f, "frames_in_file", path);
    c.frames_every_s = read_number_attribute<double>(f, "frames_every_s", path);
    c.checkpoint_every_s = read_number_attribute<double>(f, "checkpoint_every_s", path);
    hid_t d = H5Dopen2(f, "state", H5P_DEFAULT);
    if (d < 0) throw std::runtime_error(path + ": the checkpoint has no /state");
    c.state.resize(rows_of(d));
    const herr_t st = c.state.empty() ? 0 : H5Dread(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.state.data());
    H5Dclose(d);
    if (st < 0) throw std::runtime_error(path + ": cannot read the checkpoint's /state (damaged file)");
  } catch (...) {
    H5Fclose(f);
    throw;
  }
  H5Fclose(f);
  return c;
}

H5RunWriter::H5RunWriter(const std::string& path, const ResumePoint& at, std::size_t chunk_impacts)
    : path_(path), chunk_(chunk_impacts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  open_existing("the run file to resume");
  auto refuse = [&](const std::string& why) {
    close();
    throw std::runtime_error(path_ + ": cannot resume into this file: " + why);
  };
  const std::string version = read_string_attribute(file_, "millsim_version");
  if (version != at.version) refuse("it was written by millsim " + version + ", the checkpoint by " + at.version);
  if (read_string_attribute(file_, "engine") != at.engine)
    refuse("it holds a run of engine " + read_string_attribute(file_, "engine") + ", the checkpoint one of " + at.engine);
  if (read_string_attribute(file_, "scene_toml") != at.scene_toml) refuse("its scene differs from the checkpoint's");
  if (rows_of(impacts_) < at.impacts)
    refuse("it holds " + std::to_string(rows_of(impacts_)) + " impacts, fewer than the " + std::to_string(at.impacts) +
           " the checkpoint had written");
  set_rows(impacts_, at.impacts, "/impacts", path_);
  written_ = at.impacts;
  if (!frame_sets_.empty()) {
    if (frame_times_.size() < at.frames) refuse("it holds fewer frames than the checkpoint had written");
    frame_times_.resize(at.frames);
    for (std::int64_t d : frame_sets_) set_rows(d, at.frames, "/frames", path_);
  } else if (at.frames > 0) {
    refuse("its /frames group is missing");
  }
  for (const char* g : {"summary", "series", "spectra", "failure"})
    if (H5Lexists(file_, g, H5P_DEFAULT) > 0) check(H5Ldelete(file_, g, H5P_DEFAULT), std::string("removing /") + g, path_);
  buffer_.reserve(chunk_);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::open_existing(const std::string& what) {
  hid_t fapl = run_file_access(true);
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  if (file_ < 0) throw std::runtime_error(path_ + ": cannot open " + what + " (missing, not HDF5, or not writable)");
  impacts_ = H5Dopen2(file_, "impacts", H5P_DEFAULT);
  if (impacts_ < 0) {
    H5Fclose(file_);
    file_ = -1;
    throw std::runtime_error(path_ + ": " + what + " has no /impacts table (not a millsim run file)");
  }
  type_ = impact_type();
  open_frames();
}

void H5RunWriter::open_frames() {
  if (H5Lexists(file_, "frames", H5P_DEFAULT) <= 0) return;
  const char* names[] = {"time_s", "position_m", "velocity_m_s", "spin_rad_s", "vial_centre_m", "vial_rotation",
                         "vial_mesh_points_m"};
  for (const char* n : names)
    frame_sets_.push_back(checked(H5Dopen2(file_, (std::string("frames/") + n).c_str(), H5P_DEFAULT),
                                  std::string("opening /frames/") + n, path_));
  frame_times_.assign(rows_of(frame_sets_[0]), 0.0);
  if (!frame_times_.empty())
    check(H5Dread(frame_sets_[0], H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, frame_times_.data()),
          "reading /frames/time_s", path_);
  hid_t fs = H5Dget_space(frame_sets_[1]);
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(fs, dims, nullptr);
  H5Sclose(fs);
  frame_balls_ = dims[1];
  hid_t pts = checked(H5Dopen2(file_, "frames/vial_mesh_body_points_m", H5P_DEFAULT), "opening the vial mesh", path_);
  std::vector<double> p(rows_of(pts));
  if (!p.empty()) check(H5Dread(pts, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), "reading the vial mesh", path_);
  H5Dclose(pts);
  mesh_body_.clear();
  for (std::size_t k = 0; k + 2 < p.size(); k += 3) mesh_body_.emplace_back(p[k], p[k + 1], p[k + 2]);
  mesh_placed_.resize(mesh_body_.size());
  hid_t tri = checked(H5Dopen2(file_, "frames/vial_mesh_triangles", H5P_DEFAULT), "opening the vial mesh", path_);
  mesh_triangles_ = rows_of(tri);
  H5Dclose(tri);
}

void H5RunWriter::begin_streaming() {
  if (streaming_ || file_ < 0) return;
  flush();
  check(H5Fstart_swmr_write(file_), "entering SWMR mode", path_);
  streaming_ = true;
}

void H5RunWriter::end_streaming() {
  if (!streaming_ || file_ < 0) return;
  flush();
  close_handles();
  streaming_ = false;
  open_existing("the run file");  // reads the frame times back from the flushed file
}

H5RunWriter::~H5RunWriter() {
  try {
    close();
  } catch (...) {
  }
}

void H5RunWriter::consume(std::span<const Impact> impacts) {
  for (const Impact& im : impacts) {
    buffer_.push_back(im);
    if (buffer_.size() >= chunk_) flush();
  }
}

void H5RunWriter::append(const Impact* data, std::size_t n) {
  if (n == 0) return;
  hsize_t newsize = written_ + n, offset = written_, count = n;
  check(H5Dset_extent(impacts_, &newsize), "extending /impacts", path_);
  hid_t fs = H5Dget_space(impacts_);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, &offset, nullptr, &count, nullptr);
  hid_t ms = H5Screate_simple(1, &count, nullptr);
  const herr_t st = H5Dwrite(impacts_, type_, ms, fs, H5P_DEFAULT, data);
  H5Sclose(ms);
  H5Sclose(fs);
  if (st < 0) fail_back_to(written_, "writing /impacts");
  written_ += n;
}

void H5RunWriter::flush() {
  if (file_ < 0) return;
  if (failed_) throw std::runtime_error(path_ + ": an earlier write failed; nothing more is written to it");
  const std::uint64_t before = written_;
  append(buffer_.data(), buffer_.size());
  buffer_.clear();
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) fail_back_to(before, "flushing");  // this flush's rows may not be on disk
}

void H5RunWriter::fail_back_to(std::uint64_t rows, const char* what) {
  // Take the table's extent back to the rows known to be on disk, so the file never shows fill
  // values as impacts (on a full disk the metadata may shrink still), and take no more writes.
  hsize_t back = written_ = rows;
  H5Dset_extent(impacts_, &back);
  H5Fflush(file_, H5F_SCOPE_GLOBAL);
  failed_ = true;
  throw std::runtime_error(path_ + ": HDF5 error while " + what + " (is the disk full?)");
}

void H5RunWriter::write_summary(const Summary& s, const std::string& group) {
  end_streaming();  // SWMR mode cannot create groups
  hid_t g = group_path(file_, group, path_);
  for (const auto& [key, value] : s.items) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t d;
    if (auto x = std::get_if<double>(&value)) {
      d = H5Dcreate2(g, key.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x), "writing summary " + key, path_);
    } else if (auto n = std::get_if<long long>(&value)) {
      d = H5Dcreate2(g, key.c_str(), H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, n), "writing summary " + key, path_);
    } else {
      const std::string& str = std::get<std::string>(value);
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, str.empty() ? 1 : str.size());
      H5Tset_cset(t, H5T_CSET_UTF8);
      d = H5Dcreate2(g, key.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, str.empty() ? "" : str.data()), "writing summary " + key, path_);
      H5Tclose(t);
    }
    checked(d, "writing summary " + key, path_);
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Gclose(g);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::write_columns(const std::string& group, const Columns& c) {
  end_streaming();
  hid_t g = group_path(file_, group, path_);
  for (const auto& [name, v] : c.columns) write_1d(g, name, v, path_);
  H5Gclose(g);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::write_frame(double t, std::span<const Vec3> x, std::span<const Vec3> v, std::span<const Vec3> w,
                              double ball_diameter_m, const VialState& vial, double vial_radius_m,
                              double vial_length_m) {
  enum { kTime, kPos, kVel, kSpin, kCentre, kRot, kMesh };
  const std::size_t frame = frame_times_.size();
  if (frame_sets_.empty()) {
    if (streaming_) throw std::logic_error("write_frame: the first frame must come before begin_streaming");
    frame_balls_ = x.size();
    const hsize_t n = frame_balls_;
    const VialMesh mesh = vial_mesh(vial_radius_m, vial_length_m);
    mesh_body_ = mesh.points;
    mesh_placed_.resize(mesh_body_.size());
    mesh_triangles_ = mesh.triangles.size();
    hid_t g = group_path(file_, "frames", path_);
    string_attribute(g, "frames", "ball state and vial pose at fixed simulated-time intervals (lab frame, SI); "
                                  "vial_rotation is Q (body -> lab, row-major), body z is the vial axis", path_);
    frame_sets_ = {extendible(g, "time_s", {}, path_),        extendible(g, "position_m", {n, 3}, path_),
                   extendible(g, "velocity_m_s", {n, 3}, path_), extendible(g, "spin_rad_s", {n, 3}, path_),
                   extendible(g, "vial_centre_m", {3}, path_),  extendible(g, "vial_rotation", {3, 3}, path_),
                   extendible(g, "vial_mesh_points_m", {mesh_body_.size(), 3}, path_)};
    write_1d(g, "ball_diameter_m", std::vector<double>(frame_balls_, ball_diameter_m), path_);
    write_1d(g, "vial_mesh_body_points_m", [&] {
      std::vector<double> p;
      for (const Vec3& q : mesh_body_) p.insert(p.end(), {q.x(), q.y(), q.z()});
      return p;
    }(), path_);
    {  // triangle connectivity (int, tri x 3)
      std::vector<std::int32_t> tri;
      for (const auto& t3 : mesh.triangles) tri.insert(tri.end(), t3.begin(), t3.end());
      hsize_t dims[2] = {mesh.triangles.size(), 3};
      hid_t sp = H5Screate_simple(2, dims, nullptr);
      hid_t d = checked(H5Dcreate2(g, "vial_mesh_triangles", H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                        "creating /frames/vial_mesh_triangles", path_);
      check(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, tri.data()), "writing triangles", path_);
      H5Dclose(d);
      H5Sclose(sp);
    }
    H5Gclose(g);
  }
  if (x.size() != frame_balls_) throw std::logic_error("write_frame: the number of balls changed");
  auto rows = [&](std::span<const Vec3> a) {
    frame_buf_.clear();
    for (const Vec3& q : a) frame_buf_.insert(frame_buf_.end(), {q.x(), q.y(), q.z()});
    return frame_buf_.data();
  };
  append_row(frame_sets_[kTime], frame, &t, path_);
  append_row(frame_sets_[kPos], frame, rows(x), path_);
  append_row(frame_sets_[kVel], frame, rows(v), path_);
  append_row(frame_sets_[kSpin], frame, rows(w), path_);
  append_row(frame_sets_[kCentre], frame, vial.centre.data(), path_);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> q = vial.rotation;
  append_row(frame_sets_[kRot], frame, q.data(), path_);
  for (std::size_t k = 0; k < mesh_placed_.size(); ++k) mesh_placed_[k] = vial.centre + vial.rotation * mesh_body_[k];
  append_row(frame_sets_[kMesh], frame, rows(mesh_placed_), path_);
  frame_times_.push_back(t);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing (is the disk full?)", path_);
}

void H5RunWriter::close() {
  if (file_ < 0) return;
  if (!failed_) flush();
  close_handles();
}

void H5RunWriter::close_handles() {
  for (std::int64_t d : frame_sets_) H5Dclose(d);
  frame_sets_.clear();
  H5Dclose(impacts_);
  H5Tclose(type_);
  H5Fclose(file_);
  file_ = impacts_ = type_ = -1;
}

}  // namespace millsim
