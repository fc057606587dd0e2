#include "core/hdf5_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <ctime>
#include <stdexcept>

namespace millsim {

double Summary::number(const std::string& key) const {
  const SummaryValue* v = find(key);
  if (!v) return NAN;
  if (auto d = std::get_if<double>(v)) return *d;
  if (auto i = std::get_if<long long>(v)) return static_cast<double>(*i);
  return NAN;
}

namespace {

void check(herr_t status, const std::string& what, const std::string& path) {
  if (status < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
}
hid_t checked(hid_t id, const std::string& what, const std::string& path) {
  if (id < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
  return id;
}

void string_attribute(hid_t obj, const char* name, const std::string& value, const std::string& path) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.empty() ? 1 : value.size());
  H5Tset_cset(t, H5T_CSET_UTF8);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), std::string("writing attribute ") + name, path);
  check(H5Awrite(a, t, value.empty() ? "" : value.data()), std::string("writing attribute ") + name, path);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

void u64_attribute(hid_t obj, const char* name, std::uint64_t value, const std::string& path) {
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = checked(H5Acreate2(obj, name, H5T_NATIVE_UINT64, sp, H5P_DEFAULT, H5P_DEFAULT), "writing attribute", path);
  check(H5Awrite(a, H5T_NATIVE_UINT64, &value), "writing attribute", path);
  H5Aclose(a);
  H5Sclose(sp);
}

hid_t impact_type() {
  hid_t kind = H5Tenum_create(H5T_NATIVE_INT8);
  std::int8_t v = 0;
  H5Tenum_insert(kind, "ball_ball", &v);
  v = 1;
  H5Tenum_insert(kind, "ball_side", &v);
  v = 2;
  H5Tenum_insert(kind, "ball_cap", &v);
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(Impact));
  H5Tinsert(t, "t", offsetof(Impact, t), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "kind", offsetof(Impact, kind), kind);
  H5Tinsert(t, "i", offsetof(Impact, i), H5T_NATIVE_INT32);
  H5Tinsert(t, "j", offsetof(Impact, j), H5T_NATIVE_INT32);
  H5Tinsert(t, "dissipated_J", offsetof(Impact, dissipated_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "dissipated_normal_J", offsetof(Impact, dissipated_normal_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "dissipated_tangential_J", offsetof(Impact, dissipated_tangential_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "impact_angle_deg", offsetof(Impact, impact_angle_deg), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "v_n", offsetof(Impact, v_n), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "v_t", offsetof(Impact, v_t), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "duration_s", offsetof(Impact, duration_s), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "max_overlap_m", offsetof(Impact, max_overlap_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "wall_work_J", offsetof(Impact, wall_work_J), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "flags", offsetof(Impact, flags), H5T_NATIVE_UINT32);
  H5Tinsert(t, "contact_x_m", offsetof(Impact, contact_x_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "contact_y_m", offsetof(Impact, contact_y_m), H5T_NATIVE_DOUBLE);
  H5Tinsert(t, "contact_z_m", offsetof(Impact, contact_z_m), H5T_NATIVE_DOUBLE);
  H5Tclose(kind);
  return t;
}

void write_1d(hid_t loc, const std::string& name, const std::vector<double>& v, const std::string& path) {
  hsize_t n = v.size();
  hid_t sp = H5Screate_simple(1, &n, nullptr);
  hid_t d = checked(H5Dcreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    "creating dataset " + name, path);
  if (n) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "writing " + name, path);
  H5Dclose(d);
  H5Sclose(sp);
}

hid_t group_path(hid_t file, const std::string& group, const std::string& path) {
  // Create intermediate groups ("spectra/energy").
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t g = checked(H5Gcreate2(file, group.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "creating group " + group, path);
  H5Pclose(lcpl);
  return g;
}

/// A chunked dataset of `tail` doubles per row, extendible along rows (frames).
hid_t extendible(hid_t g, const char* name, std::vector<hsize_t> tail, const std::string& path) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{16};
  for (hsize_t d : tail) dims.push_back(d), maxdims.push_back(d), chunk.push_back(d);
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  H5Pset_deflate(dcpl, 4);
  hid_t d = checked(H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                    std::string("creating /frames/") + name, path);
  H5Pclose(dcpl);
  H5Sclose(sp);
  return d;
}

void append_row(hid_t d, hsize_t row, const double* data, const std::string& path) {
  hid_t fs = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(fs);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  H5Sclose(fs);
  dims[0] = row + 1;
  check(H5Dset_extent(d, dims.data()), "extending /frames", path);
  fs = H5Dget_space(d);
  std::vector<hsize_t> offset(rank, 0), count = dims;
  offset[0] = row;
  count[0] = 1;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, offset.data(), nullptr, count.data(), nullptr);
  hid_t ms = H5Screate_simple(rank, count.data(), nullptr);
  check(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, data), "writing /frames (is the disk full?)", path);
  H5Sclose(ms);
  H5Sclose(fs);
}

}  // namespace

VialMesh vial_mesh(double radius_m, double length_m, int segments) {
  VialMesh m;
  const double h = 0.5 * length_m;
  for (double z : {-h, h})
    for (int k = 0; k < segments; ++k) {
      const double phi = 2 * M_PI * k / segments;
      m.points.emplace_back(radius_m * std::cos(phi), radius_m * std::sin(phi), z);
    }
  m.points.emplace_back(0, 0, -h);
  m.points.emplace_back(0, 0, h);
  const int lo_c = 2 * segments, hi_c = 2 * segments + 1;
  for (int k = 0; k < segments; ++k) {
    const int a = k, b = (k + 1) % segments, c = segments + k, d = segments + (k + 1) % segments;
    m.triangles.push_back({a, b, d});
    m.triangles.push_back({a, d, c});
    m.triangles.push_back({lo_c, b, a});
    m.triangles.push_back({hi_c, c, d});
  }
  return m;
}

std::string utc_timestamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void write_table_file(const std::string& path, const std::string& group, const H5Table& table,
                      const std::vector<std::pair<std::string, std::string>>& attributes) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path + ": cannot create the file");
  for (const auto& [k, v] : attributes) string_attribute(f, k.c_str(), v, path);
  hid_t g = group_path(f, group, path);
  for (const auto& [name, col] : table.numbers) write_1d(g, name, col, path);
  for (const auto& [name, col] : table.text) {
    std::size_t width = 1;
    for (const auto& sv : col) width = std::max(width, sv.size());
    std::vector<char> buf(col.size() * width, '\0');
    for (std::size_t k = 0; k < col.size(); ++k) std::copy(col[k].begin(), col[k].end(), buf.begin() + static_cast<long>(k * width));
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, width);
    H5Tset_strpad(t, H5T_STR_NULLPAD);
    hsize_t n = col.size();
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = checked(H5Dcreate2(g, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating " + name, path);
    if (n) check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
    H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(t);
  }
  for (const auto& [name, rows] : table.rows) {
    std::size_t width = 0;
    for (const auto& r : rows) width = std::max(width, r.size());
    std::vector<double> buf(rows.size() * width, NAN);
    for (std::size_t k = 0; k < rows.size(); ++k) std::copy(rows[k].begin(), rows[k].end(), buf.begin() + static_cast<long>(k * width));
    hsize_t dims[2] = {rows.size(), width};
    hid_t sp = H5Screate_simple(2, dims, nullptr);
    hid_t d = checked(H5Dcreate2(g, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "creating " + name, path);
    if (!buf.empty()) check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "writing " + name, path);
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Gclose(g);
  H5Fclose(f);
}

H5RunWriter::H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts)
    : path_(path), chunk_(chunk_impacts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions, not printed
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0)
    throw std::runtime_error(path + ": cannot create the output file (does the folder exist and is it writable?)");
  string_attribute(file_, "millsim_version", attrs.version, path_);
  string_attribute(file_, "engine", attrs.engine, path_);
  string_attribute(file_, "scene_toml", attrs.scene_toml, path_);
  string_attribute(file_, "start_time_utc", attrs.start_time_utc, path_);
  u64_attribute(file_, "seed", attrs.seed, path_);

  type_ = impact_type();
  hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = chunk_;
  hid_t sp = H5Screate_simple(1, &dims, &maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  H5Pset_shuffle(dcpl);
  H5Pset_deflate(dcpl, 4);
  impacts_ = checked(H5Dcreate2(file_, "impacts", type_, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT), "creating /impacts", path_);
  H5Pclose(dcpl);
  H5Sclose(sp);
  string_attribute(impacts_, "kind_codes", "0 ball_ball, 1 ball_side, 2 ball_cap", path_);
  string_attribute(impacts_, "j_meaning", "partner ball id (ball_ball) or wall id: 0 side, 1 cap -a, 2 cap +a", path_);
  string_attribute(impacts_, "flag_bits", "1 open at end of run, 2 reload of an unseparated contact, 4 TC-elastic", path_);
  buffer_.reserve(chunk_);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

H5RunWriter::~H5RunWriter() {
  try {
    close();
  } catch (...) {
  }
}

void H5RunWriter::consume(std::span<const Impact> impacts) {
  for (const Impact& im : impacts) {
    buffer_.push_back(im);
    if (buffer_.size() >= chunk_) flush();
  }
}

void H5RunWriter::append(const Impact* data, std::size_t n) {
  if (n == 0) return;
  hsize_t newsize = written_ + n, offset = written_, count = n;
  check(H5Dset_extent(impacts_, &newsize), "extending /impacts", path_);
  hid_t fs = H5Dget_space(impacts_);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, &offset, nullptr, &count, nullptr);
  hid_t ms = H5Screate_simple(1, &count, nullptr);
  check(H5Dwrite(impacts_, type_, ms, fs, H5P_DEFAULT, data), "writing /impacts (is the disk full?)", path_);
  H5Sclose(ms);
  H5Sclose(fs);
  written_ += n;
}

void H5RunWriter::flush() {
  if (file_ < 0) return;
  append(buffer_.data(), buffer_.size());
  buffer_.clear();
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing (is the disk full?)", path_);
}

void H5RunWriter::write_summary(const Summary& s, const std::string& group) {
  hid_t g = group_path(file_, group, path_);
  for (const auto& [key, value] : s.items) {
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t d;
    if (auto x = std::get_if<double>(&value)) {
      d = H5Dcreate2(g, key.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x), "writing summary " + key, path_);
    } else if (auto n = std::get_if<long long>(&value)) {
      d = H5Dcreate2(g, key.c_str(), H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, n), "writing summary " + key, path_);
    } else {
      const std::string& str = std::get<std::string>(value);
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, str.empty() ? 1 : str.size());
      H5Tset_cset(t, H5T_CSET_UTF8);
      d = H5Dcreate2(g, key.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, str.empty() ? "" : str.data()), "writing summary " + key, path_);
      H5Tclose(t);
    }
    checked(d, "writing summary " + key, path_);
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Gclose(g);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::write_columns(const std::string& group, const Columns& c) {
  hid_t g = group_path(file_, group, path_);
  for (const auto& [name, v] : c.columns) write_1d(g, name, v, path_);
  H5Gclose(g);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::write_frame(double t, std::span<const Vec3> x, std::span<const Vec3> v, std::span<const Vec3> w,
                              double ball_diameter_m, const VialState& vial, double vial_radius_m,
                              double vial_length_m) {
  enum { kTime, kPos, kVel, kSpin, kCentre, kRot, kMesh };
  const std::size_t frame = frame_times_.size();
  if (frame == 0) {
    frame_balls_ = x.size();
    const hsize_t n = frame_balls_;
    const VialMesh mesh = vial_mesh(vial_radius_m, vial_length_m);
    mesh_body_ = mesh.points;
    mesh_placed_.resize(mesh_body_.size());
    mesh_triangles_ = mesh.triangles.size();
    hid_t g = group_path(file_, "frames", path_);
    string_attribute(g, "frames", "ball state and vial pose at fixed simulated-time intervals (lab frame, SI); "
                                  "vial_rotation is Q (body -> lab, row-major), body z is the vial axis", path_);
    frame_sets_ = {extendible(g, "time_s", {}, path_),        extendible(g, "position_m", {n, 3}, path_),
                   extendible(g, "velocity_m_s", {n, 3}, path_), extendible(g, "spin_rad_s", {n, 3}, path_),
                   extendible(g, "vial_centre_m", {3}, path_),  extendible(g, "vial_rotation", {3, 3}, path_),
                   extendible(g, "vial_mesh_points_m", {mesh_body_.size(), 3}, path_)};
    write_1d(g, "ball_diameter_m", std::vector<double>(frame_balls_, ball_diameter_m), path_);
    write_1d(g, "vial_mesh_body_points_m", [&] {
      std::vector<double> p;
      for (const Vec3& q : mesh_body_) p.insert(p.end(), {q.x(), q.y(), q.z()});
      return p;
    }(), path_);
    {  // triangle connectivity (int, tri x 3)
      std::vector<std::int32_t> tri;
      for (const auto& t3 : mesh.triangles) tri.insert(tri.end(), t3.begin(), t3.end());
      hsize_t dims[2] = {mesh.triangles.size(), 3};
      hid_t sp = H5Screate_simple(2, dims, nullptr);
      hid_t d = checked(H5Dcreate2(g, "vial_mesh_triangles", H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                        "creating /frames/vial_mesh_triangles", path_);
      check(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, tri.data()), "writing triangles", path_);
      H5Dclose(d);
      H5Sclose(sp);
    }
    H5Gclose(g);
  }
  if (x.size() != frame_balls_) throw std::logic_error("write_frame: the number of balls changed");
  auto rows = [&](std::span<const Vec3> a) {
    frame_buf_.clear();
    for (const Vec3& q : a) frame_buf_.insert(frame_buf_.end(), {q.x(), q.y(), q.z()});
    return frame_buf_.data();
  };
  append_row(frame_sets_[kTime], frame, &t, path_);
  append_row(frame_sets_[kPos], frame, rows(x), path_);
  append_row(frame_sets_[kVel], frame, rows(v), path_);
  append_row(frame_sets_[kSpin], frame, rows(w), path_);
  append_row(frame_sets_[kCentre], frame, vial.centre.data(), path_);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> q = vial.rotation;
  append_row(frame_sets_[kRot], frame, q.data(), path_);
  for (std::size_t k = 0; k < mesh_placed_.size(); ++k) mesh_placed_[k] = vial.centre + vial.rotation * mesh_body_[k];
  append_row(frame_sets_[kMesh], frame, rows(mesh_placed_), path_);
  frame_times_.push_back(t);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flushing (is the disk full?)", path_);
}

void H5RunWriter::close() {
  if (file_ < 0) return;
  flush();
  for (std::int64_t d : frame_sets_) H5Dclose(d);
  frame_sets_.clear();
  H5Dclose(impacts_);
  H5Tclose(type_);
  H5Fclose(file_);
  file_ = impacts_ = type_ = -1;
}

}  // namespace millsim
