// Frames: the stored vial pose is VialMotion's at the frame times, every ball of
// every frame lies inside the cavity, and storing frames does not change the impact log.
#include "core/cavity.hpp"
#include "core/engine.hpp"
#include "engines/make_engine.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_file.hpp"
#include "io/vial_mesh.hpp"
#include "run/driver.hpp"
#include "run/frames_observer.hpp"
#include "run/session.hpp"
#include "core/scene_loader.hpp"
#include "core/vial_motion.hpp"
#include "test_util.hpp"

#include <doctest/doctest.h>
#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>

TEST_SUITE_BEGIN("unit/io/frames");

using namespace millsim;

namespace {

std::vector<double> read_doubles(hid_t f, const char* name, std::vector<hsize_t>& dims) {
  hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  REQUIRE(d >= 0);
  hid_t sp = H5Dget_space(d);
  dims.assign(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)), 0);
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  hsize_t n = 1;
  for (hsize_t k : dims) n *= k;
  std::vector<double> v(n);
  if (n) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  return v;
}

/// The raw bytes of /impacts in the file's own (native) layout: equal bytes = equal logs.
std::vector<unsigned char> impact_bytes(const std::string& path) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, "impacts", H5P_DEFAULT);
  hid_t ft = H5Dget_type(d), mt = H5Tget_native_type(ft, H5T_DIR_DEFAULT);
  hid_t sp = H5Dget_space(d);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(sp, &n, nullptr);
  std::vector<unsigned char> buf(n * H5Tget_size(mt));
  if (n) H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  H5Sclose(sp);
  H5Tclose(mt);
  H5Tclose(ft);
  H5Dclose(d);
  H5Fclose(f);
  return buf;
}

std::size_t run_to(const std::string& path, EngineKind kind, const Scene& s, double frames_every,
                   const std::atomic<bool>* stop = nullptr) {
  auto eng = make_engine(kind, s);
  H5RunWriter w(path, RunAttributes{{"test", eng->name(), scene_to_toml(s)}, "", s.run.seed});
  RunOptions o;
  o.frames_every_s = frames_every;
  o.stop = stop;
  run_engine(*eng, s, o, &w);
  w.close();
  return w.frames_written();
}

}  // namespace

TEST_CASE("frames: the vial pose is VialMotion's, every ball is inside, and frames leave the impact log unchanged") {
  const std::string dir = (std::filesystem::temp_directory_path() / "millsim_test_frames").string();
  std::filesystem::create_directories(dir);
  // The spinning-vial variant, so the stored rotation carries the spin as well as the tilt.
  const Scene s = load_scene_file(test::source_path("configs/spex8000.toml"),
                                  {"run.duration_s=0.04", "run.warmup_s=0.01", "motion.precession.spin=true"})
                      .scene;
  const VialMotion motion(s);
  for (EngineKind kind : {EngineKind::soft, EngineKind::event}) {
    const std::string name = engine_name(kind);
    CAPTURE(name);
    const std::string with = dir + "/" + name + "_frames.h5", without = dir + "/" + name + "_plain.h5";
    run_to(with, kind, s, 0.002);
    run_to(without, kind, s, 0.0);
    const auto a = impact_bytes(with), b = impact_bytes(without);
    CHECK(a.size() > 0);
    CHECK((a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size()) == 0));

    hid_t f = H5Fopen(with.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    std::vector<hsize_t> dt, dx, dc, dq;
    const auto t = read_doubles(f, "frames/time_s", dt);
    const auto x = read_doubles(f, "frames/position_m", dx);
    const auto c = read_doubles(f, "frames/vial_centre_m", dc);
    const auto q = read_doubles(f, "frames/vial_rotation", dq);
    H5Fclose(f);
    REQUIRE(dt[0] == 21);  // t = 0, 0.002, ..., 0.04
    REQUIRE(dx == std::vector<hsize_t>{21, static_cast<hsize_t>(s.balls.count), 3});
    const double slack = kind == EngineKind::soft ? 0.2 * s.balls.radius_m : 1e-9;
    int outside = 0;
    double pose_err = 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      CHECK(t[k] == doctest::Approx(0.002 * k).epsilon(1e-4).scale(1e-6));
      const VialState vs = motion.at(t[k]);
      for (int r = 0; r < 3; ++r) {
        pose_err = std::fmax(pose_err, std::fabs(c[3 * k + r] - vs.centre[r]));
        for (int col = 0; col < 3; ++col) pose_err = std::fmax(pose_err, std::fabs(q[9 * k + 3 * r + col] - vs.rotation(r, col)));
      }
      for (int i = 0; i < s.balls.count; ++i) {
        const Vec3 p(x[(k * s.balls.count + i) * 3], x[(k * s.balls.count + i) * 3 + 1], x[(k * s.balls.count + i) * 3 + 2]);
        outside += max_wall_overlap(cavity_coords(vs.centre, vs.axis, p), s.balls.radius_m, s.vial.radius_m,
                                    0.5 * s.vial.length_m) > slack;
      }
    }
    CHECK(pose_err == 0.0);  // the same function at the same time, bit for bit
    CHECK(outside == 0);
  }
}

TEST_CASE("frames_in_run: one at the start and one at each k * every <= duration, compared as the driver does") {
  CHECK(frames_in_run(0.04, 0.002) == 21);
  CHECK(frames_in_run(0.3, 0.1) == 3);    // 3 * 0.1 = 0.30000000000000004 > 0.3: no frame at the end
  CHECK(frames_in_run(0.03, 0.01) == 4);  // 3 * 0.01 == 0.03 exactly
  CHECK(frames_in_run(0.15, 0.05) == 3);  // 3 * 0.05 = 0.15000000000000002 > 0.15
  CHECK(frames_in_run(0.01, 0.5) == 1);
  CHECK(frames_in_run(1.0, 0.0) == 0);
}

TEST_CASE("frames: a run writes exactly the planned frames, and one stopped early keeps only the frames it wrote") {
  const std::string dir = (std::filesystem::temp_directory_path() / "millsim_test_frames").string();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/planned.h5";
  for (const auto& [duration, every] : {std::pair{0.3, 0.1}, std::pair{0.03, 0.01}, std::pair{0.15, 0.05}}) {
    CAPTURE(duration);
    const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml"),
                                    {"run.duration_s=" + std::to_string(duration), "run.warmup_s=0"})
                        .scene;
    REQUIRE(s.run.duration_s == duration);
    CHECK(run_to(path, EngineKind::event, s, every) == frames_in_run(duration, every));
  }
  // Stopped at the first poll: the rows planned but never written are cut from the file.
  const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml"), {"run.duration_s=0.3"}).scene;
  const std::atomic<bool> stop{true};
  const std::size_t written = run_to(path, EngineKind::event, s, 0.001, &stop);
  CHECK(written >= 1);
  CHECK(written < frames_in_run(0.3, 0.001));
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::vector<hsize_t> dt, dx;
  const auto t = read_doubles(f, "frames/time_s", dt);
  const auto x = read_doubles(f, "frames/position_m", dx);
  H5Fclose(f);
  CHECK(dt[0] == written);
  CHECK(dx[0] == written);
  CHECK(std::none_of(x.begin(), x.end(), [](double v) { return std::isnan(v); }));
}

TEST_SUITE_END();

// Units: every dataset of a run file says its unit, and the suffix rule agrees with the tables.
#include "io/h5_util.hpp"
#include "run/run_summary.hpp"

TEST_SUITE_BEGIN("unit/io/units");

TEST_CASE("units: the suffix rule gives each summary field the unit of its table, and reads fractions as 1") {
  for (const SummaryFieldInfo& f : kSummaryFields) {
    CAPTURE(f.key);
    const std::string expected = *f.unit ? f.unit : "1";
    if (std::string(f.key) == "engine") continue;  // text: no unit
    CHECK(io::unit_of_name(f.key) == expected);
  }
  CHECK(io::unit_of_name("velocity_m_s") == "m/s");
  CHECK(io::unit_of_name("spin_rad_s") == "rad/s");
  CHECK(io::unit_of_name("mb_over_E_d_kg_per_W") == "kg/W");
  CHECK(io::unit_of_name("impacts_fraction_above_1e-5_J") == "1");
  CHECK(io::unit_of_name("vial_rotation") == "1");
}

TEST_CASE("units: every dataset of a run file with frames has a units attribute, /impacts one per field") {
  const std::string dir = (std::filesystem::temp_directory_path() / "millsim_test_frames").string();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/units.h5";
  const Scene s = load_scene_file(test::source_path("configs/binary_head_on.toml")).scene;
  {
    auto eng = make_engine(EngineKind::event, s);
    H5RunWriter w(path, RunAttributes{{"test", eng->name(), scene_to_toml(s)}, "", s.run.seed, "abc", "cc"});
    RunOptions o;
    o.frames_every_s = 0.001;
    run_engine(*eng, s, o, &w);  // writes the summary, series and spectra too
    w.close();
  }
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  struct Seen {
    int datasets = 0, without = 0;
    std::string first_without;
  } seen;
  H5Ovisit2(
      f, H5_INDEX_NAME, H5_ITER_NATIVE,
      [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        auto& s = *static_cast<Seen*>(data);
        if (info->type != H5O_TYPE_DATASET) return 0;
        hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
        hid_t t = H5Dget_type(d);
        const bool text = H5Tget_class(t) == H5T_STRING;
        ++s.datasets;
        if (!text && H5Aexists(d, "units") <= 0 && s.without++ == 0) s.first_without = name;
        H5Tclose(t);
        H5Dclose(d);
        return 0;
      },
      &seen, H5O_INFO_BASIC);
  CHECK(seen.datasets > 90);  // impacts, frames, series, spectra and every summary value
  CAPTURE(seen.first_without);
  CHECK(seen.without == 0);
  CHECK(io::read_string_attribute(f, "millsim_commit") == "abc");
  hid_t d = H5Dopen2(f, "impacts", H5P_DEFAULT);
  hid_t a = H5Aopen(d, "units", H5P_DEFAULT);
  hid_t sp = H5Aget_space(a);
  CHECK(H5Sget_simple_extent_npoints(sp) == static_cast<hssize_t>(std::size(kImpactFields)));
  hid_t dt = H5Dget_type(d);
  CHECK(H5Tget_nmembers(dt) == static_cast<int>(std::size(kImpactFields)));
  H5Tclose(dt);
  H5Sclose(sp);
  H5Aclose(a);
  H5Dclose(d);
  H5Fclose(f);
}

TEST_SUITE_END();
