#pragma once
// A run summary: an ordered list of named values. The JSON output, the readable report and
// the HDF5 /summary group are all written from this one list.
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace millsim {

using SummaryValue = std::variant<double, long long, std::string>;

struct Summary {
  std::vector<std::pair<std::string, SummaryValue>> items;
  void set(const std::string& key, SummaryValue v) { items.emplace_back(key, std::move(v)); }
  const SummaryValue* find(const std::string& key) const {
    for (const auto& [k, v] : items)
      if (k == key) return &v;
    return nullptr;
  }
  double number(const std::string& key) const;  ///< NaN if absent or a string
};

}  // namespace millsim
