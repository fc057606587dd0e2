#pragma once
// The HDF5 helpers io/'s files share: checked calls, attributes, 1-D datasets, groups and
// datasets preallocated by rows. Every id they create is owned by a handle (h5_handle.hpp).
#include "io/h5_handle.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace millsim::io {

/// Throws std::runtime_error "<path>: HDF5 error while <what>" for a negative status or id.
void check(herr_t status, const std::string& what, const std::string& path);
hid_t checked(hid_t id, const std::string& what, const std::string& path);

void string_attribute(hid_t obj, const char* name, const std::string& value, const std::string& path);
/// A 1-D attribute of fixed-length strings (e.g. /impacts' per-field `units`).
void strings_attribute(hid_t obj, const char* name, const std::vector<std::string>& values, const std::string& path);

/// The unit of a quantity named by millsim's convention, the unit as the name's suffix
/// (`E_d_W` W, `simulated_s` s, `velocity_m_s` m/s, `collision_rate_per_s` 1/s,
/// `mb_over_E_d_kg_per_W` kg/W); "1" for counts, ratios, fractions and shares
/// (`impacts_fraction_above_1e-5_J` is a fraction). Every dataset and summary value carries it
/// as its `units` attribute.
std::string unit_of_name(const std::string& name);
/// Writes `units` = unit_of_name(name) on `obj`.
void units_attribute(hid_t obj, const std::string& name, const std::string& path);
/// "" when the attribute is absent; reads fixed-length and variable-length (h5py) strings.
std::string read_string_attribute(hid_t obj, const char* name);

/// The HDF5 type of a number attribute: std::uint64_t as UINT64, double as DOUBLE.
template <class T>
hid_t number_type() {
  static_assert(std::is_same_v<T, std::uint64_t> || std::is_same_v<T, double>);
  return std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_UINT64;
}
template <class T>
void number_attribute(hid_t obj, const char* name, T value, const std::string& path) {
  const hid_t type = number_type<T>();
  H5Space sp(H5Screate(H5S_SCALAR));
  H5Attr a(checked(H5Acreate2(obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT), std::string("writing attribute ") + name, path));
  check(H5Awrite(a, type, &value), std::string("writing attribute ") + name, path);
}
/// Throws "<path>: <missing>" when the attribute is absent or unreadable.
template <class T>
T read_number_attribute(hid_t obj, const char* name, const std::string& path, const std::string& missing) {
  T v{};
  if (H5Aexists(obj, name) <= 0) throw std::runtime_error(path + ": " + missing + " (attribute " + name + " missing)");
  H5Attr a(H5Aopen(obj, name, H5P_DEFAULT));
  if (!a.valid() || H5Aread(a, number_type<T>(), &v) < 0)
    throw std::runtime_error(path + ": " + missing + " (attribute " + name + " unreadable)");
  return v;
}

/// File access for run files: the latest format, which SWMR needs (and which stores
/// attributes of any size). `clear_flags` opens a file whose superblock still marks it open for
/// writing after a kill: for writing it clears the mark (as `h5clear -s` would), read-only it
/// passes over it and leaves the file as it is.
H5Plist run_file_access(bool clear_flags);

/// Rows of a dataset (its first dimension).
hsize_t rows_of(hid_t dataset);

void write_1d(hid_t loc, const std::string& name, const std::vector<double>& v, const std::string& path);
/// Creates `group` with its intermediate groups ("spectra/energy").
H5Group create_group(hid_t file, const std::string& group, const std::string& path);
/// A dataset of `rows` rows of `tail`-shaped doubles, all allocated at creation (NaN until
/// written), one uncompressed row per chunk: writing a row never touches the file's metadata,
/// so a kill at any instant leaves the rows written before it readable (frames).
H5Dataset preallocated(hid_t group, const char* name, hsize_t rows, std::vector<hsize_t> tail, const std::string& path);
/// Writes `data` as row `row` of a preallocated dataset (std::logic_error past its rows).
void write_row(hid_t dataset, hsize_t row, const double* data, const std::string& path);
/// Cuts a preallocated dataset to its first `rows` rows (outside SWMR mode: metadata changes).
void keep_rows(hid_t dataset, hsize_t rows, const std::string& path);

}  // namespace millsim::io
