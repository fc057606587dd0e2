#include "run/run_summary.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace millsim {

namespace {
void put(ValueList& v, const char* key, const std::string& x) { v.set(key, x); }
void put(ValueList& v, const char* key, long long x) { v.set(key, x); }
void put(ValueList& v, const char* key, double x) { v.set(key, x); }
void put(ValueList& v, const char* key, const std::optional<double>& x) {
  if (x) v.set(key, *x);
}

bool take(const Value* v, std::string& x) {
  if (auto p = v ? std::get_if<std::string>(v) : nullptr) return x = *p, true;
  return false;
}
bool take(const Value* v, long long& x) {
  if (auto p = v ? std::get_if<long long>(v) : nullptr) return x = *p, true;
  return false;
}
bool take(const Value* v, double& x) {
  if (auto p = v ? std::get_if<double>(v) : nullptr) return x = *p, true;
  return false;
}
bool take(const Value* v, std::optional<double>& x) {
  if (!v) return x.reset(), true;
  double d;
  return take(v, d) ? (x = d, true) : false;
}
}  // namespace

const std::vector<SummaryFieldInfo> kSummaryFields = {
#define MILLSIM_SUMMARY_FIELD(kind, member, key, unit) {key, unit},
#include "run/run_summary_fields.inl"
#undef MILLSIM_SUMMARY_FIELD
};

bool is_summary_field(const std::string& key) {
  for (const SummaryFieldInfo& f : kSummaryFields)
    if (key == f.key) return true;
  return false;
}

double RunSummary::engine_value(const std::string& key) const {
  for (const auto& [k, v] : engine_values)
    if (k == key) return v;
  throw std::out_of_range("run summary: engine " + engine + " reports no '" + key + "'");
}

double RunSummary::number(const std::string& key) const {
  const ValueList v = to_values();
  if (const Value* x = v.find(key)) {
    if (auto d = std::get_if<double>(x)) return *d;
    if (auto n = std::get_if<long long>(x)) return static_cast<double>(*n);
    throw std::out_of_range("run summary: '" + key + "' is text, not a number");
  }
  if (key == "interrupted_at_s") return NAN;  // an optional field, unset: the run was not interrupted
  throw std::out_of_range("run summary: no field '" + key + "'");
}

ValueList RunSummary::to_values() const {
  ValueList v;
#define MILLSIM_SUMMARY_FIELD(kind, member, key, unit) put(v, key, member);
#include "run/run_summary_fields.inl"
#undef MILLSIM_SUMMARY_FIELD
  for (const auto& [k, x] : engine_values) v.set(k, x);
  return v;
}

std::optional<RunSummary> RunSummary::from_values(const ValueList& values) {
  RunSummary s;
#define MILLSIM_SUMMARY_FIELD(kind, member, key, unit) \
  if (!take(values.find(key), s.member)) return std::nullopt;
#include "run/run_summary_fields.inl"
#undef MILLSIM_SUMMARY_FIELD
  for (const auto& [k, v] : values.items) {
    if (is_summary_field(k)) continue;
    if (auto d = std::get_if<double>(&v)) s.engine_values.emplace_back(k, *d);
    else if (auto n = std::get_if<long long>(&v)) s.engine_values.emplace_back(k, static_cast<double>(*n));
  }
  return s;
}

namespace {
/// The names the milling literature gives some of the summary's quantities (stress model:
/// stress frequency and stress energy), printed beside them.
const char* users_name(const std::string& key) {
  if (key == "collision_rate_per_s") return "stress frequency";
  if (key == "mean_impact_energy_J") return "mean stress energy";
  if (key == "specific_power_balls_W_per_kg" || key == "specific_power_powder_W_per_g") return "specific power";
  if (key == "energy_dose_per_hour_J_per_g" || key == "energy_dose_J_per_g") return "energy dose";
  return nullptr;
}
}  // namespace

std::string readable_summary(const RunSummary& s) {
  std::ostringstream o;
  for (const auto& [k, v] : s.to_values().items) {
    o << "  " << std::left << std::setw(34) << k << " ";
    if (auto d = std::get_if<double>(&v)) o << std::setprecision(6) << *d;
    else if (auto n = std::get_if<long long>(&v)) o << *n;
    else o << std::get<std::string>(v);
    if (const char* name = users_name(k)) o << "  (" << name << ")";
    o << "\n";
  }
  return o.str();
}

}  // namespace millsim
