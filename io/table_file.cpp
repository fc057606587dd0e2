#include "io/table_file.hpp"

#include "io/h5_util.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace millsim {

using namespace io;

void write_table_file(const std::string& path, const std::string& group, const H5Table& table,
                      const std::vector<std::pair<std::string, std::string>>& attributes) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // The 1.8 file format stores an attribute of more than 64 KiB (a long study's report_md) in
  // dense storage; the earliest format refuses it.
  H5Plist fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  H5File f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl));
  if (!f.valid()) throw std::runtime_error(path + ": cannot create the file");
  for (const auto& [k, v] : attributes) string_attribute(f, k.c_str(), v, path);
  H5Group g = create_group(f, group, path);
  for (const auto& [name, col] : table.numbers) write_1d(g, name, col, path);
  for (const auto& [name, col] : table.text) {
    std::size_t width = 1;
    for (const auto& sv : col) width = std::max(width, sv.size());
    std::vector<char> buf(col.size() * width, '\0');
    for (std::size_t k = 0; k < col.size(); ++k) std::copy(col[k].begin(), col[k].end(), buf.begin() + static_cast<long>(k * width));
    H5Type t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t, width);
    H5Tset_strpad(t, H5T_STR_NULLPAD);
    hsize_t n = col.size();
    H5Space sp(H5Screate_simple(1, &n, nullptr));
    H5Dataset d(checked(H5Dcreate2(g, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating " + name, path));
    if (n) check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
  }
  for (const auto& [name, rows] : table.rows) {
    std::size_t width = 0;
    for (const auto& r : rows) width = std::max(width, r.size());
    std::vector<double> buf(rows.size() * width, NAN);
    for (std::size_t k = 0; k < rows.size(); ++k) std::copy(rows[k].begin(), rows[k].end(), buf.begin() + static_cast<long>(k * width));
    hsize_t dims[2] = {rows.size(), width};
    H5Space sp(H5Screate_simple(2, dims, nullptr));
    H5Dataset d(checked(H5Dcreate2(g, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                        "creating " + name, path));
    if (!buf.empty()) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
    units_attribute(d, name, path);
  }
}

}  // namespace millsim
