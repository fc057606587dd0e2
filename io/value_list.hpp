#pragma once
// An ordered list of named values (numbers, counts, text): the form in which a summary is
// written, to JSON, to an HDF5 group and to a study's cell record. The typed RunSummary
// (run/run_summary.hpp) turns itself into one through its field table.
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace millsim {

using Value = std::variant<double, long long, std::string>;

struct ValueList {
  std::vector<std::pair<std::string, Value>> items;
  void set(const std::string& key, Value v) { items.emplace_back(key, std::move(v)); }
  const Value* find(const std::string& key) const {
    for (const auto& [k, v] : items)
      if (k == key) return &v;
    return nullptr;
  }
};

/// The values as one JSON object (non-finite numbers as null).
std::string to_json(const ValueList& values);

}  // namespace millsim
