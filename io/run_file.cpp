#include "io/run_file.hpp"

#include "io/h5_util.hpp"
#include "io/vial_mesh.hpp"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace millsim {

using namespace io;

struct H5RunWriter::Handles {
  H5File file;
  H5Dataset impacts;
  H5Type type;
  std::vector<H5Dataset> frame_sets;  ///< kFrameSets, in that order
  /// /impacts's chunk length when it has no filters, else 0: a whole chunk at a chunk boundary
  /// is then written as it is (H5Dwrite_chunk; the memory layout is the file's, impact_type()),
  /// without HDF5's fill of a new chunk and copy into its cache (2.5 % of an event run).
  hsize_t direct_chunk = 0;
};

namespace {
/// The run file's creation properties: the root group's object header is made with room for
/// every link the run will add (/impacts and /frames while streaming; /summary, /series,
/// /spectra and /failure after it), and the root attributes (the scene text among them) go to
/// dense storage outside it. Without this, the links written after streaming overflowed the
/// header into continuation chunks at the file's end, and a SIGKILL in that instant left a root
/// group pointing past the file's end: a file that no longer opened, not even its impacts, and
/// a run that could not be resumed (the frames kill test met it once in 16 runs on 2026-12-18).
/// A table's chunk length if it is stored without filters (its whole chunks can be written
/// directly, Handles::direct_chunk), else 0. Read from the dataset, so a new file and one written
/// before (with its own chunk length or compression) are treated alike.
hsize_t direct_chunk_of(hid_t dataset) {
  H5Plist dcpl(H5Dget_create_plist(dataset));
  hsize_t chunk = 0;
  return H5Pget_nfilters(dcpl) == 0 && H5Pget_chunk(dcpl, 1, &chunk) == 1 ? chunk : 0;
}

H5Plist run_file_creation() {
  H5Plist fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_est_link_info(fcpl, 8, 16);
  H5Pset_attr_phase_change(fcpl, 0, 0);
  return fcpl;
}

constexpr const char* kFrameSets[] = {"time_s",        "position_m",    "velocity_m_s",      "spin_rad_s",
                                      "vial_centre_m", "vial_rotation", "vial_mesh_points_m"};
enum { kTime, kPos, kVel, kSpin, kCentre, kRot, kMesh };

/// The compound type of /impacts, generated from core/impact_fields.inl.
H5Type impact_type() {
  H5Type kind(H5Tenum_create(H5T_NATIVE_INT8));
  const char* kinds[] = {"ball_ball", "ball_side", "ball_cap"};
  for (std::int8_t v = 0; v < 3; ++v) H5Tenum_insert(kind, kinds[v], &v);
  auto storage = [&](const char* s) -> hid_t {
    const std::string k = s;
    if (k == "real") return H5T_NATIVE_DOUBLE;
    if (k == "int32") return H5T_NATIVE_INT32;
    if (k == "uint32") return H5T_NATIVE_UINT32;
    return kind;
  };
  H5Type t(H5Tcreate(H5T_COMPOUND, sizeof(Impact)));
#define MILLSIM_IMPACT_FIELD(type, name, storage_kind, unit, meaning) \
  H5Tinsert(t, #name, offsetof(Impact, name), storage(#storage_kind));
#include "core/impact_fields.inl"
#undef MILLSIM_IMPACT_FIELD
  return t;
}

}  // namespace

std::string impact_fields_markdown() {
  std::string md = "| field | storage | unit | meaning |\n|---|---|---|---|\n";
  for (const ImpactFieldInfo& f : kImpactFields)
    md += std::string("| `") + f.name + "` | " + f.storage + " | " + (*f.unit ? f.unit : "–") + " | " + f.meaning + " |\n";
  return md;
}

void disable_hdf5_exit_teardown() { H5dont_atexit(); }

std::string utc_timestamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

H5RunWriter::H5RunWriter(const std::string& path, std::size_t chunk_impacts)
    : path_(path), h_(std::make_unique<Handles>()), chunk_(chunk_impacts) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions, not printed
  buffer_.reserve(chunk_);
}

H5RunWriter::H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts, int deflate_level)
    : H5RunWriter(path, chunk_impacts) {
  if (deflate_level < 0 || deflate_level > 9)
    throw std::invalid_argument("the impact table's deflate level must be 0 (none) to 9, not " + std::to_string(deflate_level));
  h_->file.reset(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, run_file_creation(), run_file_access(false)));
  if (!h_->file.valid())
    throw std::runtime_error(path + ": cannot create the output file (does the folder exist and is it writable?)");
  const hid_t f = h_->file;
  string_attribute(f, "millsim_version", attrs.identity.version, path_);
  string_attribute(f, "engine", attrs.identity.engine, path_);
  string_attribute(f, "scene_toml", attrs.identity.scene_toml, path_);
  string_attribute(f, "start_time_utc", attrs.start_time_utc, path_);
  string_attribute(f, "millsim_commit", attrs.commit, path_);
  string_attribute(f, "compiler", attrs.compiler, path_);
  number_attribute<std::uint64_t>(f, "seed", attrs.seed, path_);
  number_attribute<std::uint64_t>(f, "impacts_kept", attrs.impacts_kept ? 1 : 0, path_);
  impacts_kept_ = attrs.impacts_kept;

  h_->type = impact_type();
  hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = chunk_;
  H5Space sp(H5Screate_simple(1, &dims, &maxdims));
  H5Plist dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl, 1, &chunk);
  if (deflate_level > 0) {
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, static_cast<unsigned>(deflate_level));
  }
  h_->impacts.reset(checked(H5Dcreate2(f, "impacts", h_->type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT), "creating /impacts", path_));
  h_->direct_chunk = direct_chunk_of(h_->impacts);
  string_attribute(h_->impacts, "kind_codes", "0 ball_ball, 1 ball_side, 2 ball_cap", path_);
  std::vector<std::string> units;  // one per field, in the compound's order ("1": a count, id or code)
  for (const ImpactFieldInfo& fi : kImpactFields) units.emplace_back(*fi.unit ? fi.unit : "1");
  strings_attribute(h_->impacts, "units", units, path_);
  string_attribute(h_->impacts, "j_meaning", "partner ball id (ball_ball) or wall id: 0 side, 1 cap -a, 2 cap +a", path_);
  string_attribute(h_->impacts, "flag_bits", "1 open at end of run, 2 reload of an unseparated contact, 4 TC-elastic", path_);
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flushing", path_);
}

namespace {
/// A run file opened for reading what was flushed: in SWMR read mode when its writer was killed
/// while streaming (the file's index may reach past its recorded end); a writer killed after
/// streaming, while writing the summary, left a consistent file still marked open for writing,
/// which is opened read-only past its mark (the mark stays: the file is not changed).
H5File open_for_reading(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // A SWMR reader retries metadata whose checksum fails, waiting for a writer to finish it
  // (100 times with growing sleeps); this writer is dead, so one attempt, then the other way.
  H5Plist fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_metadata_read_attempts(fapl, 1);
  H5File f(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl));
  if (!f.valid()) f.reset(H5Fopen(path.c_str(), H5F_ACC_RDONLY, run_file_access(true)));
  if (!f.valid()) throw std::runtime_error(path + ": cannot open the run file (missing, or not HDF5)");
  if (H5Lexists(f, "impacts", H5P_DEFAULT) <= 0) throw std::runtime_error(path + ": has no /impacts table (not a millsim run file)");
  return f;
}

/// The first `rows` rows of a dataset of doubles, flattened.
std::vector<double> leading_rows(hid_t file, const char* name, hsize_t rows, const std::string& path) {
  H5Dataset d(checked(H5Dopen2(file, name, H5P_DEFAULT), std::string("opening /") + name, path));
  H5Space fs(H5Dget_space(d));
  const int rank = H5Sget_simple_extent_ndims(fs);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank)), start(dims.size(), 0);
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  if (dims[0] < rows) throw std::runtime_error(path + ": cannot resume into this file: /" + std::string(name) +
                                               " holds fewer rows than the checkpoint had written");
  dims[0] = rows;
  hsize_t n = 1;
  for (hsize_t x : dims) n *= x;
  std::vector<double> v(n);
  if (n == 0) return v;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, dims.data(), nullptr);
  H5Space ms(H5Screate_simple(rank, dims.data(), nullptr));
  check(H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, v.data()), std::string("reading /") + name, path);
  return v;
}

std::vector<Vec3> as_points(const std::vector<double>& v, std::size_t from, std::size_t count) {
  std::vector<Vec3> p(count);
  for (std::size_t k = 0; k < count; ++k) p[k] = Vec3(v[from + 3 * k], v[from + 3 * k + 1], v[from + 3 * k + 2]);
  return p;
}

/// The root attributes of the open run file `f`.
RunAttributes read_run_attributes(hid_t f, const std::string& path) {
  return {{read_string_attribute(f, "millsim_version"), read_string_attribute(f, "engine"), read_string_attribute(f, "scene_toml")},
          read_string_attribute(f, "start_time_utc"),
          read_number_attribute<std::uint64_t>(f, "seed", path, "not a millsim run file"),
          read_string_attribute(f, "millsim_commit"),
          read_string_attribute(f, "compiler"),
          H5Aexists(f, "impacts_kept") <= 0 || read_number_attribute<std::uint64_t>(f, "impacts_kept", path, "not a millsim run file") != 0};
}
}  // namespace

RunAttributes read_run_file_attributes(const std::string& path) { return read_run_attributes(open_for_reading(path), path); }

namespace {
/// Every scalar of `group` (numbers and text), in name order; empty when the group is absent.
ValueList read_values(hid_t file, const char* group, const std::string& path) {
  ValueList v;
  if (H5Lexists(file, group, H5P_DEFAULT) <= 0) return v;
  H5Group g(checked(H5Gopen2(file, group, H5P_DEFAULT), std::string("opening /") + group, path));
  std::vector<std::string> names;
  H5Literate(
      g, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &names);
  for (const std::string& name : names) {
    H5Dataset d(checked(H5Dopen2(g, name.c_str(), H5P_DEFAULT), "opening /" + std::string(group) + "/" + name, path));
    H5Type t(H5Dget_type(d));
    const std::string what = "reading /" + std::string(group) + "/" + name;
    if (H5Tget_class(t) == H5T_STRING) {
      std::string text(H5Tget_size(t), '\0');
      H5Type mem(H5Tcopy(t));
      check(H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), what, path);
      text.resize(std::strlen(text.c_str()));
      v.set(name, text);
    } else if (H5Tget_class(t) == H5T_INTEGER) {
      long long n = 0;
      check(H5Dread(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, &n), what, path);
      v.set(name, n);
    } else {
      double x = 0;
      check(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &x), what, path);
      v.set(name, x);
    }
  }
  return v;
}
}  // namespace

RunFileInfo read_run_file_info(const std::string& path) {
  const H5File f = open_for_reading(path);
  RunFileInfo info;
  info.attrs = read_run_attributes(f, path);
  H5Dataset imp(checked(H5Dopen2(f, "impacts", H5P_DEFAULT), "opening /impacts", path));
  info.impacts = rows_of(imp);
  if (H5Lexists(f, "frames", H5P_DEFAULT) > 0) {
    H5Dataset t(checked(H5Dopen2(f, "frames/time_s", H5P_DEFAULT), "opening /frames/time_s", path));
    std::vector<double> times(rows_of(t));
    if (!times.empty()) check(H5Dread(t, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times.data()), "reading /frames/time_s", path);
    for (double x : times) info.frames += !std::isnan(x);  // a run still going (or killed) has rows not yet written
  }
  info.summary = read_values(f, "summary", path);
  info.failure = read_values(f, "failure", path);
  return info;
}

void H5RunWriter::copy_frames(hid_t old, std::uint64_t frames) {
  const std::vector<double> t = leading_rows(old, "frames/time_s", frames, path_), x = leading_rows(old, "frames/position_m", frames, path_),
                            v = leading_rows(old, "frames/velocity_m_s", frames, path_),
                            w = leading_rows(old, "frames/spin_rad_s", frames, path_),
                            c = leading_rows(old, "frames/vial_centre_m", frames, path_),
                            q = leading_rows(old, "frames/vial_rotation", frames, path_);
  H5Dataset dd(checked(H5Dopen2(old, "frames/ball_diameter_m", H5P_DEFAULT), "opening /frames/ball_diameter_m", path_));
  const std::vector<double> diameters = leading_rows(old, "frames/ball_diameter_m", rows_of(dd), path_);
  const std::vector<double> body = leading_rows(old, "frames/vial_mesh_body_points_m", 3, path_);  // stored flat: x, y, z, ...
  const double radius = body.at(0), length = -2 * body.at(2);  // vial_mesh's first point is (R, 0, -L/2), exactly
  const std::size_t n = diameters.size();
  for (std::uint64_t k = 0; k < frames; ++k) {
    VialState vial;
    vial.centre = Vec3(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
    vial.rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&q[9 * k]);
    write_frame(t[k], as_points(x, 3 * n * k, n), as_points(v, 3 * n * k, n), as_points(w, 3 * n * k, n), n ? diameters[0] : 0.0,
                vial, radius, length);
  }
}

std::unique_ptr<H5RunWriter> H5RunWriter::resume(const std::string& path, const ResumePoint& at, std::size_t chunk_impacts,
                                                  int deflate_level) {
  const std::string tmp = path + ".resume.tmp";
  try {
    const H5File old = open_for_reading(path);
    const RunAttributes attrs = read_run_attributes(old, path);
    H5Dataset imp(checked(H5Dopen2(old, "impacts", H5P_DEFAULT), "opening /impacts", path));
    if (rows_of(imp) < at.impacts)
      throw std::runtime_error(path + ": cannot resume into this file: it holds " + std::to_string(rows_of(imp)) +
                               " impacts, fewer than the " + std::to_string(at.impacts) + " the checkpoint had written");
    if (H5Lexists(old, "frames", H5P_DEFAULT) <= 0 && at.frames > 0)
      throw std::runtime_error(path + ": cannot resume into this file: its /frames group is missing");
    H5RunWriter fresh(tmp, attrs, chunk_impacts, deflate_level);
    fresh.plan_frames(at.frame_capacity);
    std::vector<Impact> block(std::min<std::uint64_t>(at.impacts, std::uint64_t{1} << 16));
    const H5Type type = impact_type();
    for (hsize_t from = 0; from < at.impacts; from += block.size()) {
      hsize_t count = std::min<hsize_t>(block.size(), at.impacts - from);
      H5Space fs(H5Dget_space(imp));
      H5Sselect_hyperslab(fs, H5S_SELECT_SET, &from, nullptr, &count, nullptr);
      H5Space ms(H5Screate_simple(1, &count, nullptr));
      check(H5Dread(imp, type, ms, fs, H5P_DEFAULT, block.data()), "reading /impacts", path);
      fresh.consume(std::span<const Impact>(block.data(), count));  // whole chunks: the checkpoint counts whole chunks
    }
    fresh.flush();
    if (at.frames > 0) fresh.copy_frames(old, at.frames);
    fresh.close();
  } catch (...) {
    std::remove(tmp.c_str());  // the old file is as it was
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot move the resumed file into place");
  std::unique_ptr<H5RunWriter> w(new H5RunWriter(path, chunk_impacts));
  w->frame_capacity_ = at.frame_capacity;
  w->open_existing("the resumed run file", at.frames);
  w->written_ = at.impacts;
  return w;
}

void H5RunWriter::open_existing(const std::string& what, std::uint64_t frames) {
  h_->file.reset(H5Fopen(path_.c_str(), H5F_ACC_RDWR, run_file_access(true)));
  if (!h_->file.valid()) throw std::runtime_error(path_ + ": cannot open " + what + " (missing, not HDF5, or not writable)");
  h_->impacts.reset(H5Dopen2(h_->file, "impacts", H5P_DEFAULT));
  if (!h_->impacts.valid()) {
    h_->file.close();
    throw std::runtime_error(path_ + ": " + what + " has no /impacts table (not a millsim run file)");
  }
  h_->type = impact_type();
  h_->direct_chunk = direct_chunk_of(h_->impacts);
  impacts_kept_ = read_run_attributes(h_->file, path_).impacts_kept;
  open_frames(frames);
}

void H5RunWriter::read_frame_times(std::uint64_t rows) {
  frame_times_.assign(rows, 0.0);
  if (rows == 0) return;
  H5Space fs(H5Dget_space(h_->frame_sets[kTime]));
  const hsize_t start = 0, count = rows;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
  H5Space ms(H5Screate_simple(1, &count, nullptr));
  check(H5Dread(h_->frame_sets[kTime], H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, frame_times_.data()), "reading /frames/time_s", path_);
}

void H5RunWriter::open_frames(std::uint64_t frames) {
  if (H5Lexists(h_->file, "frames", H5P_DEFAULT) <= 0) return;
  for (const char* n : kFrameSets)
    h_->frame_sets.emplace_back(checked(H5Dopen2(h_->file, (std::string("frames/") + n).c_str(), H5P_DEFAULT),
                                        std::string("opening /frames/") + n, path_));
  read_frame_times(frames);
  {
    H5Space fs(H5Dget_space(h_->frame_sets[kPos]));
    hsize_t dims[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(fs, dims, nullptr);
    frame_balls_ = dims[1];
  }
  H5Dataset pts(checked(H5Dopen2(h_->file, "frames/vial_mesh_body_points_m", H5P_DEFAULT), "opening the vial mesh", path_));
  std::vector<double> p(rows_of(pts));
  if (!p.empty()) check(H5Dread(pts, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), "reading the vial mesh", path_);
  mesh_body_.clear();
  for (std::size_t k = 0; k + 2 < p.size(); k += 3) mesh_body_.emplace_back(p[k], p[k + 1], p[k + 2]);
  mesh_placed_.resize(mesh_body_.size());
  H5Dataset tri(checked(H5Dopen2(h_->file, "frames/vial_mesh_triangles", H5P_DEFAULT), "opening the vial mesh", path_));
  mesh_triangles_ = rows_of(tri);
}

void H5RunWriter::begin_streaming() {
  if (streaming_ || !h_->file.valid()) return;
  flush();
  check(H5Fstart_swmr_write(h_->file), "entering SWMR mode", path_);
  streaming_ = true;
}

void H5RunWriter::end_streaming() {
  if (!streaming_ || !h_->file.valid()) return;
  flush();
  const std::uint64_t frames = frame_times_.size();
  close_handles();
  streaming_ = false;
  open_existing("the run file", frames);  // reads the frame times back from the flushed file
  // A run that stopped early (a wall budget, Ctrl-C, a failure) wrote fewer frames than planned.
  for (const H5Dataset& d : h_->frame_sets) keep_rows(d, frames, path_);
}

H5RunWriter::~H5RunWriter() {
  try {
    close();
  } catch (...) {
  }
}

void H5RunWriter::consume(std::span<const Impact> impacts) {
  if (!impacts_kept_) return;  // tallied by the run, not stored (RunAttributes::impacts_kept)
  for (const Impact& im : impacts) {
    buffer_.push_back(im);
    if (buffer_.size() >= chunk_) flush();
  }
}

void H5RunWriter::append(const Impact* data, std::size_t n) {
  if (n == 0) return;
  hsize_t newsize = written_ + n, offset = written_, count = n;
  check(H5Dset_extent(h_->impacts, &newsize), "extending /impacts", path_);
  herr_t st;
  if (h_->direct_chunk != 0 && count == h_->direct_chunk && offset % count == 0) {
    st = H5Dwrite_chunk(h_->impacts, H5P_DEFAULT, 0, &offset, n * sizeof(Impact), data);
  } else {
    H5Space fs(H5Dget_space(h_->impacts));
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, &offset, nullptr, &count, nullptr);
    H5Space ms(H5Screate_simple(1, &count, nullptr));
    st = H5Dwrite(h_->impacts, h_->type, ms, fs, H5P_DEFAULT, data);
  }
  if (st < 0) fail_back_to(written_, "writing /impacts");
  written_ += n;
}

void H5RunWriter::flush() {
  if (!h_->file.valid()) return;
  if (failed_) throw std::runtime_error(path_ + ": an earlier write failed; nothing more is written to it");
  const std::uint64_t before = written_;
  append(buffer_.data(), buffer_.size());
  buffer_.clear();
  if (H5Fflush(h_->file, H5F_SCOPE_GLOBAL) < 0) fail_back_to(before, "flushing");  // this flush's rows may not be on disk
}

void H5RunWriter::fail_back_to(std::uint64_t rows, const char* what) {
  // Take the table's extent back to the rows known to be on disk, so the file never shows fill
  // values as impacts (on a full disk the metadata may shrink still), and take no more writes.
  hsize_t back = written_ = rows;
  H5Dset_extent(h_->impacts, &back);
  H5Fflush(h_->file, H5F_SCOPE_GLOBAL);
  failed_ = true;
  throw std::runtime_error(path_ + ": HDF5 error while " + what + " (is the disk full?)");
}

void H5RunWriter::write_values(const ValueList& values, const std::string& group) {
  end_streaming();  // SWMR mode cannot create groups
  H5Group g = create_group(h_->file, group, path_);
  for (const auto& [key, value] : values.items) {
    H5Space sp(H5Screate(H5S_SCALAR));
    const std::string what = "writing summary " + key;
    if (auto x = std::get_if<double>(&value)) {
      H5Dataset d(checked(H5Dcreate2(g, key.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), what, path_));
      check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x), what, path_);
      units_attribute(d, key, path_);
    } else if (auto n = std::get_if<long long>(&value)) {
      H5Dataset d(checked(H5Dcreate2(g, key.c_str(), H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), what, path_));
      check(H5Dwrite(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, n), what, path_);
      units_attribute(d, key, path_);
    } else {
      const std::string& str = std::get<std::string>(value);
      H5Type t(H5Tcopy(H5T_C_S1));
      H5Tset_size(t, str.empty() ? 1 : str.size());
      H5Tset_cset(t, H5T_CSET_UTF8);
      H5Dataset d(checked(H5Dcreate2(g, key.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), what, path_));
      check(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, str.empty() ? "" : str.data()), what, path_);
    }
  }
  g.close();
  check(H5Fflush(h_->file, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::write_columns(const std::string& group, const Columns& c) {
  end_streaming();
  H5Group g = create_group(h_->file, group, path_);
  for (const auto& [name, v] : c.columns) write_1d(g, name, v, path_);
  g.close();
  check(H5Fflush(h_->file, H5F_SCOPE_GLOBAL), "flushing", path_);
}

void H5RunWriter::create_frames(double ball_diameter_m, double vial_radius_m, double vial_length_m) {
  const hsize_t n = frame_balls_;
  const VialMesh mesh = vial_mesh(vial_radius_m, vial_length_m);
  mesh_body_ = mesh.points;
  mesh_placed_.resize(mesh_body_.size());
  mesh_triangles_ = mesh.triangles.size();
  H5Group g = create_group(h_->file, "frames", path_);
  string_attribute(g, "frames", "ball state and vial pose at fixed simulated-time intervals (lab frame, SI); "
                                "vial_rotation is Q (body -> lab, row-major), body z is the vial axis", path_);
  const std::vector<hsize_t> tails[] = {{}, {n, 3}, {n, 3}, {n, 3}, {3}, {3, 3}, {mesh_body_.size(), 3}};
  for (int k = kTime; k <= kMesh; ++k) h_->frame_sets.push_back(preallocated(g, kFrameSets[k], frame_capacity_, tails[k], path_));
  write_1d(g, "ball_diameter_m", std::vector<double>(frame_balls_, ball_diameter_m), path_);
  std::vector<double> p;
  for (const Vec3& q : mesh_body_) p.insert(p.end(), {q.x(), q.y(), q.z()});
  write_1d(g, "vial_mesh_body_points_m", p, path_);
  std::vector<std::int32_t> tri;  // triangle connectivity (int, tri x 3)
  for (const auto& t3 : mesh.triangles) tri.insert(tri.end(), t3.begin(), t3.end());
  hsize_t dims[2] = {mesh.triangles.size(), 3};
  H5Space sp(H5Screate_simple(2, dims, nullptr));
  H5Dataset d(checked(H5Dcreate2(g, "vial_mesh_triangles", H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "creating /frames/vial_mesh_triangles", path_));
  check(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, tri.data()), "writing triangles", path_);
  units_attribute(d, "vial_mesh_triangles", path_);
}

void H5RunWriter::plan_frames(std::uint64_t capacity) {
  if (!h_->frame_sets.empty() && capacity != frame_capacity_)
    throw std::logic_error("plan_frames: the file's /frames is allocated for " + std::to_string(frame_capacity_) + " frames, not " +
                           std::to_string(capacity));
  frame_capacity_ = capacity;
}

void H5RunWriter::write_frame(double t, std::span<const Vec3> x, std::span<const Vec3> v, std::span<const Vec3> w,
                              double ball_diameter_m, const VialState& vial, double vial_radius_m,
                              double vial_length_m) {
  const std::size_t frame = frame_times_.size();
  if (frame >= frame_capacity_)
    throw std::logic_error("write_frame: frame " + std::to_string(frame + 1) + " of a run planned for " +
                           std::to_string(frame_capacity_) + " (plan_frames)");
  if (h_->frame_sets.empty()) {
    if (streaming_) throw std::logic_error("write_frame: the first frame must come before begin_streaming");
    frame_balls_ = x.size();
    create_frames(ball_diameter_m, vial_radius_m, vial_length_m);
  }
  if (x.size() != frame_balls_) throw std::logic_error("write_frame: the number of balls changed");
  auto rows = [&](std::span<const Vec3> a) {
    frame_buf_.clear();
    for (const Vec3& q : a) frame_buf_.insert(frame_buf_.end(), {q.x(), q.y(), q.z()});
    return frame_buf_.data();
  };
  const auto& sets = h_->frame_sets;
  write_row(sets[kTime], frame, &t, path_);
  write_row(sets[kPos], frame, rows(x), path_);
  write_row(sets[kVel], frame, rows(v), path_);
  write_row(sets[kSpin], frame, rows(w), path_);
  write_row(sets[kCentre], frame, vial.centre.data(), path_);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> q = vial.rotation;
  write_row(sets[kRot], frame, q.data(), path_);
  for (std::size_t k = 0; k < mesh_placed_.size(); ++k) mesh_placed_[k] = vial.centre + vial.rotation * mesh_body_[k];
  write_row(sets[kMesh], frame, rows(mesh_placed_), path_);
  frame_times_.push_back(t);
  check(H5Fflush(h_->file, H5F_SCOPE_GLOBAL), "flushing (is the disk full?)", path_);
}

void H5RunWriter::close() {
  if (!h_->file.valid()) return;
  if (!failed_) flush();
  close_handles();
}

void H5RunWriter::close_handles() {
  h_->frame_sets.clear();
  h_->impacts.close();
  h_->type.close();
  h_->file.close();
}

}  // namespace millsim
