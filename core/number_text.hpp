#pragma once
// Numbers as text: one way for the resolved scene, the JSON summary and the flags turned into
// --set lines.
#include <charconv>
#include <string>

namespace millsim {

/// The shortest text that reads back as the same double: 0.7, not 0.69999999999999996.
inline std::string shortest_text(double x) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

}  // namespace millsim
