#pragma once
// Validated reading of TOML tables, shared by the scene loader and the study loader: every
// accessor checks type and finiteness, unknown keys are refused with a "did you mean", and
// every message names the key, the file and line (or the --set that gave the value).
#include "core/scene.hpp"
#include "core/scene_loader.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace millsim::config {

inline std::string where(const toml::node& n, const std::string& fallback) {
  const auto& src = n.source();
  std::string file = src.path ? std::string(*src.path) : fallback;
  if (src.begin.line > 0) return file + ":" + std::to_string(src.begin.line);
  return file;
}

inline std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

/// The file being read and the keys set on the command line (--set), so that messages name
/// the place the value came from.
struct LoadContext {
  std::string file;
  std::map<std::string, std::string> overridden;  ///< full key path -> "--set ..."
};

/// Reads one table against its list of allowed keys; every accessor records the key as known.
class TableReader {
 public:
  TableReader(const toml::table* tbl, std::string path, const LoadContext& ctx, std::vector<std::string> allowed)
      : tbl_(tbl), path_(std::move(path)), file_(ctx.file), ctx_(ctx), allowed_(std::move(allowed)) {
    if (tbl_) check_unknown();
  }

  bool has(const std::string& key) const { return tbl_ && tbl_->get(key) != nullptr; }
  const toml::node* node(const std::string& key) const { return tbl_ ? tbl_->get(key) : nullptr; }
  std::string full(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::string at(const std::string& key) const {
    if (auto it = ctx_.overridden.find(full(key)); it != ctx_.overridden.end()) return it->second;
    const toml::node* n = node(key);
    if (n) return where(*n, file_);
    if (tbl_) return where(*tbl_, file_);
    return file_;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& rule) const {
    throw ConfigError(at(key) + ": " + full(key) + " " + rule);
  }

  std::optional<double> number(const std::string& key) const {
    const std::optional<double> x = any_number(key);
    if (x && !std::isfinite(*x)) fail(key, "must be a finite number, got " + fmt(*x));
    return x;
  }
  double number(const std::string& key, double def) const { return number(key).value_or(def); }
  /// A number that may also be +inf (TOML `inf`, for a setting whose infinite value means "none");
  /// NaN and -inf fail.
  double number_or_inf(const std::string& key, double def) const {
    const std::optional<double> x = any_number(key);
    if (x && !(std::isfinite(*x) || *x > 0)) fail(key, "must be a finite number or inf, got " + fmt(*x));
    return x.value_or(def);
  }
  double required_number(const std::string& key) const {
    auto x = number(key);
    if (!x) fail(key, "is missing: it has no default and must be given");
    return *x;
  }
  /// A number that must be > 0, given (required_positive) or with a default.
  double required_positive(const std::string& key) const { return positive_or_fail(key, required_number(key)); }
  double positive(const std::string& key, double def) const { return positive_or_fail(key, number(key, def)); }
  std::optional<std::int64_t> integer(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (n->is_floating_point()) {
      double x = *n->value<double>();
      if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 9e15) return static_cast<std::int64_t>(x);
      fail(key, "must be a whole number, got " + fmt(x));
    }
    if (!n->is_integer()) fail(key, "must be a whole number, got " + type_name(*n));
    return *n->value<std::int64_t>();
  }
  std::optional<bool> boolean(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(key, "must be true or false, got " + type_name(*n));
    return *n->value<bool>();
  }
  std::optional<std::string> string(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(key, "must be a string, got " + type_name(*n));
    return *n->value<std::string>();
  }
  /// A non-empty array of finite numbers.
  std::optional<std::vector<double>> numbers(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of numbers");
    std::vector<double> out;
    for (const auto& e : *a) {
      if (!e.is_number()) fail(key, "must be an array of numbers");
      const double x = *e.value<double>();
      if (!std::isfinite(x)) fail(key, "must hold finite numbers");
      out.push_back(x);
    }
    return out;
  }
  /// A non-empty array of strings.
  std::optional<std::vector<std::string>> strings(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of strings");
    std::vector<std::string> out;
    for (const auto& e : *a) {
      if (!e.is_string()) fail(key, "must be an array of strings");
      out.push_back(*e.value<std::string>());
    }
    return out;
  }
  /// A 3-vector: [x, y, z]; with allow_axis_name also "x", "y", "z", "-x", ...
  std::optional<Vec3> vector3(const std::string& key, bool allow_axis_name) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (allow_axis_name && n->is_string()) {
      const std::string text = *n->value<std::string>();
      std::string_view name = text;
      double sign = 1;
      if (name.size() == 2 && (name[0] == '-' || name[0] == '+')) {
        sign = name[0] == '-' ? -1 : 1;
        name.remove_prefix(1);
      }
      if (name == "x") return Vec3(sign, 0, 0);
      if (name == "y") return Vec3(0, sign, 0);
      if (name == "z") return Vec3(0, 0, sign);
      fail(key, "must be \"x\", \"y\", \"z\" (optionally signed) or [x, y, z], got \"" + text + "\"");
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(key, "must be an array of 3 numbers [x, y, z]");
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
      const toml::node& e = *a->get(static_cast<std::size_t>(k));
      if (!e.is_number()) fail(key, "must be an array of 3 numbers [x, y, z]");
      v[k] = *e.value<double>();
      if (!std::isfinite(v[k])) fail(key, "must hold finite numbers");
    }
    return v;
  }

 private:
  /// The key's value as a double, any value (NaN and infinities included); fails if it is not a number.
  std::optional<double> any_number(const std::string& key) const {
    const toml::node* n = node(key);
    if (!n) return std::nullopt;
    if (!n->is_number()) fail(key, "must be a number, got " + type_name(*n));
    return *n->value<double>();
  }
  double positive_or_fail(const std::string& key, double x) const {
    if (!(x > 0)) fail(key, "must be > 0 (got " + fmt(x) + ")");
    return x;
  }

  static std::string type_name(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a float";
      case toml::node_type::boolean: return "a boolean";
      case toml::node_type::array: return "an array";
      case toml::node_type::table: return "a table";
      default: return "a date/time";
    }
  }
  void check_unknown() const {
    for (const auto& [k, v] : *tbl_) {
      std::string key(k.str());
      if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
      std::string best;
      std::size_t best_d = 4;
      for (const auto& a : allowed_) {
        std::size_t d = edit_distance(key, a);
        if (d < best_d) best_d = d, best = a;
      }
      std::string msg = where(v, file_) + ": unknown key " + (path_.empty() ? key : path_ + "." + key);
      if (!best.empty()) msg += " (did you mean " + (path_.empty() ? best : path_ + "." + best) + "?)";
      std::string list;
      for (const auto& a : allowed_) list += (list.empty() ? "" : ", ") + a;
      msg += "; allowed " + (path_.empty() ? std::string("sections") : "keys in [" + path_ + "]") + ": " + list;
      throw ConfigError(msg);
    }
  }

  const toml::table* tbl_;
  std::string path_, file_;
  const LoadContext& ctx_;
  std::vector<std::string> allowed_;
};

inline const toml::table* subtable(const toml::table& root, const std::string& key, const std::string& file) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw ConfigError(where(*n, file) + ": " + key + " must be a table [" + key + "]");
  return n->as_table();
}


}  // namespace millsim::config
