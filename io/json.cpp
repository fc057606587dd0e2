#include "io/json.hpp"

#include "core/number_text.hpp"

#include <cmath>
#include <cstdio>

namespace millsim {

std::string json_escape(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += static_cast<char>(c);
        }
    }
  }
  return o + "\"";
}

JsonObject& JsonObject::add(const std::string& key, double v) {
  if (!std::isfinite(v)) {
    items_.emplace_back(key, "null");
    return *this;
  }
  items_.emplace_back(key, shortest_text(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, long long v) {
  items_.emplace_back(key, std::to_string(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, bool v) {
  items_.emplace_back(key, v ? "true" : "false");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::string& v) {
  items_.emplace_back(key, json_escape(v));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const JsonObject& v) {
  items_.emplace_back(key, v.str());
  return *this;
}
std::string JsonObject::str() const {
  std::string o = "{";
  for (std::size_t k = 0; k < items_.size(); ++k) {
    if (k) o += ", ";
    o += json_escape(items_[k].first) + ": " + items_[k].second;
  }
  return o + "}";
}

}  // namespace millsim

#include "io/value_list.hpp"

namespace millsim {

std::string to_json(const ValueList& values) {
  JsonObject j;
  for (const auto& [k, v] : values.items) {
    if (auto d = std::get_if<double>(&v)) j.add(k, *d);
    else if (auto n = std::get_if<long long>(&v)) j.add(k, *n);
    else j.add(k, std::get<std::string>(v));
  }
  return j.str();
}

}  // namespace millsim
