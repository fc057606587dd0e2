#include "io/h5_util.hpp"

#include <algorithm>
#include <limits>
#include <utility>
#include <stdexcept>
#include <string>

namespace millsim::io {

void check(herr_t status, const std::string& what, const std::string& path) {
  if (status < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
}
hid_t checked(hid_t id, const std::string& what, const std::string& path) {
  if (id < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
  return id;
}

void string_attribute(hid_t obj, const char* name, const std::string& value, const std::string& path) {
  H5Type t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, value.empty() ? 1 : value.size());
  H5Tset_cset(t, H5T_CSET_UTF8);
  H5Space sp(H5Screate(H5S_SCALAR));
  H5Attr a(checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), std::string("writing attribute ") + name, path));
  check(H5Awrite(a, t, value.empty() ? "" : value.data()), std::string("writing attribute ") + name, path);
}

std::string read_string_attribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return {};
  H5Attr a(H5Aopen(obj, name, H5P_DEFAULT));
  H5Type t(H5Aget_type(a));
  std::string v;
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) > 0) {  // as h5py writes them
    char* p = nullptr;
    H5Type mt(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));  // HDF5 converts no string between ASCII and UTF-8
    if (H5Aread(a, mt, &p) >= 0 && p) {
      v = p;
      H5free_memory(p);
    }
  } else if (H5Tget_class(t) == H5T_STRING) {
    v.resize(H5Tget_size(t));
    H5Type mt(H5Tcopy(t));
    if (H5Aread(a, mt, v.data()) < 0) v.clear();
    while (!v.empty() && v.back() == '\0') v.pop_back();
  }
  return v;
}

H5Plist run_file_access(bool clear_flags) {
  H5Plist fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  if (clear_flags) {
    hbool_t clear = 1;
    H5Pset(fapl, "clear_status_flags", &clear);
  }
  return fapl;
}

hsize_t rows_of(hid_t d) {
  H5Space fs(H5Dget_space(d));
  hsize_t dims[4] = {0, 0, 0, 0};
  if (H5Sget_simple_extent_ndims(fs) > 4) return 0;
  H5Sget_simple_extent_dims(fs, dims, nullptr);
  return dims[0];
}

void write_1d(hid_t loc, const std::string& name, const std::vector<double>& v, const std::string& path) {
  hsize_t n = v.size();
  H5Space sp(H5Screate_simple(1, &n, nullptr));
  H5Dataset d(checked(H5Dcreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "creating dataset " + name, path));
  if (n) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "writing " + name, path);
  units_attribute(d, name, path);
}

void strings_attribute(hid_t obj, const char* name, const std::vector<std::string>& values, const std::string& path) {
  std::size_t width = 1;
  for (const std::string& v : values) width = std::max(width, v.size());
  std::string packed(width * values.size(), '\0');
  for (std::size_t k = 0; k < values.size(); ++k) packed.replace(k * width, values[k].size(), values[k]);
  H5Type t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, width);
  H5Tset_strpad(t, H5T_STR_NULLPAD);
  H5Tset_cset(t, H5T_CSET_UTF8);
  const hsize_t n = values.size();
  H5Space sp(H5Screate_simple(1, &n, nullptr));
  H5Attr a(checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), std::string("writing attribute ") + name, path));
  check(H5Awrite(a, t, packed.data()), std::string("writing attribute ") + name, path);
}

std::string unit_of_name(const std::string& name) {
  if (name.find("fraction") != std::string::npos || name.find("share") != std::string::npos) return "1";
  auto ends = [&](const char* suffix) {
    const std::string s = suffix;
    return name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  // Longest suffixes first: "_m_s" before "_s", "_kg_per_W" before "_W".
  static const std::pair<const char*, const char*> kSuffixes[] = {
      {"_kg_per_W", "kg/W"}, {"_W_per_kg", "W/kg"}, {"_W_per_g", "W/g"}, {"_J_per_g", "J/g"}, {"_rad_s", "rad/s"}, {"_per_s", "1/s"}, {"_m_s", "m/s"}, {"_deg", "deg"},
      {"_mm", "mm"},         {"_Hz", "Hz"},         {"_kg", "kg"},       {"_W", "W"},       {"_J", "J"},     {"_s", "s"},
      {"_m", "m"},           {"_g", "g"}};
  for (const auto& [suffix, unit] : kSuffixes)
    if (ends(suffix)) return unit;
  return "1";
}

void units_attribute(hid_t obj, const std::string& name, const std::string& path) {
  const auto slash = name.rfind('/');
  string_attribute(obj, "units", unit_of_name(slash == std::string::npos ? name : name.substr(slash + 1)), path);
}

H5Group create_group(hid_t file, const std::string& group, const std::string& path) {
  H5Plist lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl, 1);
  return H5Group(checked(H5Gcreate2(file, group.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "creating group " + group, path));
}

H5Dataset preallocated(hid_t g, const char* name, hsize_t rows, std::vector<hsize_t> tail, const std::string& path) {
  // Every chunk (one row, uncompressed) is allocated when the dataset is created, so its chunk
  // index (a fixed array: the dimensions are not unlimited) is written once, then, and never
  // again: writing a row writes raw data only. Extending a dataset per row rewrote its index
  // at every frame, and a SIGKILL during that write could leave an index block whose checksum
  // fails, which took every frame of the file with it. Rows not yet written read as NaN.
  std::vector<hsize_t> dims{rows}, chunk{1};
  for (hsize_t d : tail) dims.push_back(d), chunk.push_back(d);
  H5Space sp(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  H5Plist dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &nan);
  H5Pset_fill_time(dcpl, H5D_FILL_TIME_ALLOC);
  H5Dataset d(checked(H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                      std::string("creating /frames/") + name, path));
  units_attribute(d, name, path);
  return d;
}

void write_row(hid_t d, hsize_t row, const double* data, const std::string& path) {
  std::vector<hsize_t> dims;
  H5Space fs(H5Dget_space(d));
  dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(fs)));
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  if (row >= dims[0]) throw std::logic_error("write_row: row " + std::to_string(row) + " past the " + std::to_string(dims[0]) + " allocated");
  std::vector<hsize_t> offset(dims.size(), 0), count = dims;
  offset[0] = row;
  count[0] = 1;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, offset.data(), nullptr, count.data(), nullptr);
  H5Space ms(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  check(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, data), "writing /frames (is the disk full?)", path);
}

void keep_rows(hid_t d, hsize_t rows, const std::string& path) {
  std::vector<hsize_t> dims;
  {
    H5Space fs(H5Dget_space(d));
    dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(fs)));
    H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  }
  if (dims[0] == rows) return;
  dims[0] = rows;
  check(H5Dset_extent(d, dims.data()), "cutting /frames to the frames written", path);
}

}  // namespace millsim::io
