// The impact record's fields are declared once (core/impact_fields.inl): the struct, the HDF5
// compound type and the manual's table (docs/usage.md) must all follow that list.
#include "core/impact.hpp"
#include "io/run_file.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>

#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>

TEST_SUITE_BEGIN("unit/io/impact_fields");

using namespace millsim;

TEST_CASE("the manual's table of /impacts is the one generated from core/impact_fields.inl") {
  std::ifstream in(test::source_path("docs/usage.md"));
  std::stringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  const std::string begin = "<!-- impact fields: generated -->\n", end = "<!-- end of impact fields -->";
  const auto a = readme.find(begin), b = readme.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  const std::string table = readme.substr(a + begin.size(), b - a - begin.size());
  const std::string generated = impact_fields_markdown();
  if (table != generated) MESSAGE("paste this between the markers in docs/usage.md:\n" << generated);
  CHECK(table == generated);
}

TEST_CASE("the /impacts compound type has every field of the list, at the struct's offsets") {
  const std::string path = (std::filesystem::temp_directory_path() / "millsim_fields.h5").string();
  { H5RunWriter w(path, RunAttributes{{"test", "soft", ""}, "", 1}); }
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, "impacts", H5P_DEFAULT);
  hid_t t = H5Dget_type(d);
  CHECK(H5Tget_size(t) == sizeof(Impact));
  REQUIRE(H5Tget_nmembers(t) == static_cast<int>(std::size(kImpactFields)));
  const std::size_t offsets[] = {
#define MILLSIM_IMPACT_FIELD(type, name, storage, unit, meaning) offsetof(Impact, name),
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
  };
  for (unsigned k = 0; k < std::size(kImpactFields); ++k) {
    char* name = H5Tget_member_name(t, k);
    CHECK(std::string(name) == kImpactFields[k].name);
    CHECK(H5Tget_member_offset(t, k) == offsets[k]);
    H5free_memory(name);
  }
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  std::filesystem::remove(path);
}

TEST_CASE("two logs differing in any one field are told apart by the generated comparison") {
  Impact a;
  a.t = 1.5;
  a.kind = ImpactKind::ball_cap;
  const std::vector<Impact> one{a};
  CHECK(test::identical(one, one));
  std::vector<Impact> other = one;
  other[0].contact_z_m = 1e-300;  // the last double of the list
  CHECK_FALSE(test::identical(one, other));
  other = one;
  other[0].kind = ImpactKind::ball_side;  // the enum, last of all
  CHECK_FALSE(test::identical(one, other));
  CHECK(test::log_digest(one) != test::log_digest(other));
}

TEST_SUITE_END();
