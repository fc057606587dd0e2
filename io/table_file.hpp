#pragma once
// A table of named columns in an HDF5 file of its own (the study's study.h5).
#include <string>
#include <utility>
#include <vector>

namespace millsim {

/// Numbers, strings, and rows of numbers (a 2-D dataset per name, one row per table row,
/// rows padded with NaN to the longest).
struct H5Table {
  std::vector<std::pair<std::string, std::vector<double>>> numbers;
  std::vector<std::pair<std::string, std::vector<std::string>>> text;
  std::vector<std::pair<std::string, std::vector<std::vector<double>>>> rows;
};

/// Write `table` into group `group` of a new file, with string attributes on the root.
/// Throws std::runtime_error with the path if the file cannot be written.
void write_table_file(const std::string& path, const std::string& group, const H5Table& table,
                      const std::vector<std::pair<std::string, std::string>>& attributes);

}  // namespace millsim
