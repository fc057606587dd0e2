#pragma once
// A minimal JSON object writer for run summaries (flat keys, numbers, strings, booleans,
// one level of nested objects). Non-finite numbers are written as null.
#include <string>
#include <utility>
#include <vector>

namespace millsim {

class JsonObject {
 public:
  JsonObject& add(const std::string& key, double value);
  JsonObject& add(const std::string& key, long long value);
  JsonObject& add(const std::string& key, int value) { return add(key, static_cast<long long>(value)); }
  JsonObject& add(const std::string& key, unsigned long long value) { return add(key, static_cast<long long>(value)); }
  JsonObject& add(const std::string& key, unsigned long value) { return add(key, static_cast<long long>(value)); }
  JsonObject& add(const std::string& key, bool value);
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonObject& add(const std::string& key, const JsonObject& value);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, std::string>> items_;  // key, encoded value
};

std::string json_escape(const std::string& s);

}  // namespace millsim
