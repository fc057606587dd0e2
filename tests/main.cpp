// The suites' main. Debian's doctest CMake script (doctestAddTests.cmake, ADD_LABELS) asks each
// test case for its suite with --test-case=NAME unescaped, and doctest reads the commas of a
// filter as separators, so a name with commas would match nothing and get no label (its run
// command escapes them, so it runs). Here the commas of such a query are escaped, as the run
// command's are. Names must not contain ';', which CMake splits lists at.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <string>
#include <vector>

int main(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  bool listing_suites = false;
  for (const auto& a : args) listing_suites = listing_suites || a == "--list-test-suites";
  if (listing_suites)
    for (auto& a : args) {
      if (a.rfind("--test-case=", 0) != 0) continue;
      std::string escaped;
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (a[k] == ',' && (k == 0 || a[k - 1] != '\\')) escaped += '\\';
        escaped += a[k];
      }
      a = escaped;
    }
  std::vector<char*> ptrs;
  for (auto& a : args) ptrs.push_back(a.data());
  doctest::Context context(static_cast<int>(ptrs.size()), ptrs.data());
  return context.run();
}
