// HDF5 output (docs/model.md §7): the impact table streams in chunks and reads back field by field;
// a file whose writer never closed (a killed run) still holds every flushed impact.
#include "io/checkpoint_file.hpp"
#include "io/run_file.hpp"
#include "io/vial_mesh.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

TEST_SUITE_BEGIN("unit/io/run_file");

using namespace millsim;

namespace {

struct Row {
  double t, dissipated_J, impact_angle_deg;
  std::int32_t i, j;
  std::int8_t kind;
};

std::vector<Row> read_impacts(const std::string& path) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  hid_t d = H5Dopen2(f, "impacts", H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(sp, &n, nullptr);
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(Row));
  H5Tinsert(t, "t", offsetof(Row, t), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "dissipated_J", offsetof(Row, dissipated_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "impact_angle_deg", offsetof(Row, impact_angle_deg), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "i", offsetof(Row, i), H5T_NATIVE_INT32);
  H5Tinsert(t, "j", offsetof(Row, j), H5T_NATIVE_INT32);
  H5Tinsert(t, "kind", offsetof(Row, kind), H5T_NATIVE_INT8);
  std::vector<Row> rows(n);
  if (n) REQUIRE(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()) >= 0);
  H5Tclose(t);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return rows;
}

double read_scalar(const std::string& path, const char* name) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  double x = NAN;
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &x);
  H5Dclose(d);
  H5Fclose(f);
  return x;
}

std::vector<Impact> sample(int n) {
  std::vector<Impact> v(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    v[k].t = 1e-3 * k;
    v[k].dissipated_J = 1e-6 * (k + 1);
    v[k].impact_angle_deg = k % 90;
    v[k].i = k;
    v[k].j = k % 3;
    v[k].kind = static_cast<ImpactKind>(k % 3);
  }
  return v;
}

}  // namespace

TEST_CASE("impacts written in chunks read back field by field, with the summary") {
  const std::string path = (std::filesystem::temp_directory_path() / "millsim_test_impacts.h5").string();
  const auto v = sample(1000);
  {
    H5RunWriter w(path, RunAttributes{{"test", "soft", "[run]\n"}, "now", 7}, 64);
    w.consume(std::span(v).subspan(0, 300));
    w.consume(std::span(v).subspan(300));
    ValueList s;
    s.set("E_d_W", 1.25);
    s.set("engine", std::string("soft"));
    w.write_values(s, "summary");
    w.close();
    CHECK(w.impacts_written() == 1000);
  }
  const auto rows = read_impacts(path);
  REQUIRE(rows.size() == 1000);
  for (int k = 0; k < 1000; k += 37) {
    CHECK(rows[k].t == v[k].t);
    CHECK(rows[k].dissipated_J == v[k].dissipated_J);
    CHECK(rows[k].impact_angle_deg == v[k].impact_angle_deg);
    CHECK(rows[k].i == k);
    CHECK(rows[k].kind == k % 3);
  }
  CHECK(read_scalar(path, "summary/E_d_W") == 1.25);
}

TEST_CASE("a compressed impact table holds the same impacts as a plain one, in less space; a bad level is refused") {
  const auto v = sample(5000);
  std::uintmax_t bytes[2] = {0, 0};
  std::vector<Row> rows[2];
  for (int k = 0; k < 2; ++k) {
    const std::string path = (std::filesystem::temp_directory_path() / ("millsim_test_deflate_" + std::to_string(k) + ".h5")).string();
    {
      H5RunWriter w(path, RunAttributes{{"test", "soft", ""}, "now", 1}, 512, k == 0 ? 0 : 6);
      w.consume(v);
      w.close();
    }
    bytes[k] = std::filesystem::file_size(path);
    rows[k] = read_impacts(path);
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, "impacts", H5P_DEFAULT);
    hid_t dcpl = H5Dget_create_plist(d);
    CHECK(H5Pget_nfilters(dcpl) == (k == 0 ? 0 : 2));  // shuffle + deflate
    H5Pclose(dcpl);
    H5Dclose(d);
    H5Fclose(f);
  }
  REQUIRE(rows[0].size() == v.size());
  REQUIRE(rows[1].size() == v.size());
  // Field by field: the struct's padding bytes are whatever HDF5's conversion left there.
  std::size_t differ = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Row &a = rows[0][k], &b = rows[1][k];
    differ += !(a.t == b.t && a.dissipated_J == b.dissipated_J && a.impact_angle_deg == b.impact_angle_deg && a.i == b.i &&
                a.j == b.j && a.kind == b.kind && a.t == v[k].t && a.i == v[k].i);
  }
  CHECK(differ == 0);
  CHECK(bytes[1] < bytes[0]);
  const std::string bad = (std::filesystem::temp_directory_path() / "millsim_test_deflate_bad.h5").string();
  CHECK_THROWS_WITH_AS(H5RunWriter(bad, RunAttributes{{"test", "soft", ""}, "now", 1}, 512, 10),
                       "the impact table's deflate level must be 0 (none) to 9, not 10", std::invalid_argument);
}

TEST_CASE("a writer that never closes (a killed run) leaves every flushed impact readable") {
  const std::string path = (std::filesystem::temp_directory_path() / "millsim_test_unclosed.h5").string();
  const auto v = sample(200);
  // Leak the writer on purpose: its destructor (close) never runs, as after SIGKILL.
  auto* w = new H5RunWriter(path, RunAttributes{{"test", "soft", ""}, "now", 1}, 64);
  w->consume(v);  // 3 full chunks flushed, 8 impacts still buffered
  const auto rows = read_impacts(path);
  CHECK(rows.size() == 192);
  CHECK(rows.back().i == 191);
  w->close();
  delete w;
}

TEST_CASE("the links written after streaming fit the root group's header, so a kill then leaves the file readable") {
  // A SIGKILL while the summary was written once left a root group whose header continued in a
  // chunk past the file's end: the file opened no more, not even /impacts, and the run could
  // not be resumed. The root header is made with room for every link the run adds, so those
  // links change it in place and it never grows a chunk (HDF5's count of its chunks: one).
  const std::string path = (std::filesystem::temp_directory_path() / "millsim_test_root_header.h5").string();
  const auto v = sample(300);
  {
    H5RunWriter w(path, RunAttributes{{"test", "event", std::string(2000, '#') + "\n"}, "now", 3}, 64);
    w.begin_streaming();
    w.consume(v);
    ValueList s;
    s.set("E_d_W", 2.5);
    w.write_values(s, "summary");
    w.write_columns("series", Columns{{{"t_s", {0.0, 1.0}}}});
    w.write_columns("spectra/energy", Columns{{{"count", {1.0, 2.0, 3.0}}}});
    w.write_values(s, "failure");
    w.write_columns("failure/balls", Columns{{{"x_m", {0.1}}}});
    w.close();
  }
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  H5O_info_t info;
  REQUIRE(H5Oget_info_by_name2(f, "/", &info, H5O_INFO_HDR | H5O_INFO_NUM_ATTRS, H5P_DEFAULT) >= 0);
  CHECK(info.hdr.nchunks == 1);
  CHECK(info.num_attrs >= 3);  // the root attributes are there (in dense storage)
  H5Fclose(f);
  CHECK(read_scalar(path, "summary/E_d_W") == 2.5);
  CHECK(read_impacts(path).size() == 300);
}

TEST_CASE("a run killed after streaming, while its summary is written, resumes from the file as it was left") {
  // Between end_streaming and the file's close the file is out of SWMR mode and marked open for
  // writing: a kill there leaves a file HDF5 opens neither for SWMR reading nor plainly
  // (docs/usage.md, crash safety). The writer dies in a child process, as under SIGKILL.
  const std::string path = (std::filesystem::temp_directory_path() / "millsim_test_killed_after_streaming.h5").string();
  const auto v = sample(200);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    auto* w = new H5RunWriter(path, RunAttributes{{"test", "soft", ""}, "now", 1}, 64);
    w->begin_streaming();
    w->consume(v);  // 3 full chunks flushed, 8 impacts still buffered
    w->end_streaming();  // flushes the 8: 200 rows
    kill(getpid(), SIGKILL);
    _exit(1);  // not reached
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE((WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL));
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the two refusals below print no HDF5 error stack
  hid_t plain = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t swmr = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
  CHECK(plain < 0);  // the state the case is about
  CHECK(swmr < 0);
  if (plain >= 0) H5Fclose(plain);
  if (swmr >= 0) H5Fclose(swmr);
  // Read as it was left, and not changed by the reading (the mark stays for h5clear to clear).
  const auto bytes = [&path] {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string before = bytes();
  const RunFileInfo info = read_run_file_info(path);
  CHECK(info.attrs.identity.engine == "soft");
  CHECK(info.impacts == 200);
  CHECK(info.summary.items.empty());
  CHECK(bytes() == before);
  // Resumed from a checkpoint that had 192 impacts in the file: the file holds those, then the rest.
  auto w = H5RunWriter::resume(path, ResumePoint{192, 0, 0}, 64);
  w->consume(std::span<const Impact>(v.data() + 192, 8));
  w->close();
  const auto rows = read_impacts(path);
  REQUIRE(rows.size() == 200);
  CHECK(rows[191].i == 191);
  CHECK(rows.back().i == 199);
}

TEST_CASE("an unwritable output path fails with the path and a reason") {
  bool threw = false;
  try {
    H5RunWriter w("/nonexistent-dir/x/run.h5", RunAttributes{});
  } catch (const std::runtime_error& e) {
    threw = true;
    CHECK(std::string(e.what()).find("/nonexistent-dir/x/run.h5: cannot create the output file") != std::string::npos);
  }
  CHECK(threw);
}

TEST_SUITE_END();
