#pragma once
// The typed summary of one run. Its fields are declared once (run/run_summary_fields.inl);
// to_values and from_values turn it into and from the ordered list that JSON, the HDF5
// /summary group and a study's cell record are written from, so every reader reads a field
// by name in the code, never by a string that may be missing.
#include "io/value_list.hpp"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace millsim {

namespace summary_kind {
using text = std::string;
using count = long long;
using real = double;
using optional = std::optional<double>;
}  // namespace summary_kind

struct RunSummary {
#define MILLSIM_SUMMARY_FIELD(kind, member, key, unit) summary_kind::kind member{};
#include "run/run_summary_fields.inl"
#undef MILLSIM_SUMMARY_FIELD
  /// The engine's own counters and numerical settings (name, value), after the fields above.
  std::vector<std::pair<std::string, double>> engine_values;

  /// A number of the table or an engine value by key, for column tables (cells.csv, study.h5);
  /// throws std::out_of_range naming a key that is neither. Code reads fields by member.
  double number(const std::string& key) const;
  /// An engine value by name; throws std::out_of_range naming the key if this engine has none.
  double engine_value(const std::string& key) const;
  ValueList to_values() const;
  /// The summary a list holds; nothing if a field of the table is missing or of another type
  /// (an older record: the caller runs the cell again). Names not in the table are engine values.
  static std::optional<RunSummary> from_values(const ValueList& values);
};

/// A field of the table: its key and unit, for documentation and column headers.
struct SummaryFieldInfo {
  const char* key;
  const char* unit;
};
extern const std::vector<SummaryFieldInfo> kSummaryFields;
/// Whether `key` is one of kSummaryFields (else an engine's own value).
bool is_summary_field(const std::string& key);

/// The summary as aligned "key  value" lines for a terminal.
std::string readable_summary(const RunSummary& s);
/// The summary as one JSON object.
inline std::string summary_json(const RunSummary& s) { return to_json(s.to_values()); }

}  // namespace millsim
