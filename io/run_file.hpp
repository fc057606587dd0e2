#pragma once
// The HDF5 file of one run, docs/model.md §7: the impact table (chunked, compressed, extended as the
// run goes and flushed after each chunk, so a run that dies leaves a valid file with every
// impact up to the last flush), the frames, and at the end the summary, series and spectra.
#include "core/impact.hpp"
#include "core/vial_motion.hpp"
#include "io/run_identity.hpp"
#include "io/value_list.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace millsim {

struct RunAttributes {
  RunIdentity identity;
  std::string start_time_utc;
  std::uint64_t seed = 0;
  std::string commit = "";    ///< git commit of the source that built the writer ("+dirty": with changes)
  std::string compiler = "";  ///< compiler and build type
  /// false: the impacts are tallied but not stored, /impacts stays empty (a study cell without
  /// --keep-impacts: its summary, spectra and series are the cell's record). Root attribute
  /// "impacts_kept" (1/0); a file without it kept them.
  bool impacts_kept = true;
};

/// Named columns written as one group of 1-D datasets (e.g. /series, /spectra/energy).
struct Columns {
  std::vector<std::pair<std::string, std::vector<double>>> columns;
};

/// Where a resumed run continues its file: how many impacts and frames its checkpoint had
/// written (what came after is written again, identically), and how many frames the whole run
/// stores (H5RunWriter::plan_frames).
struct ResumePoint {
  std::uint64_t impacts = 0, frames = 0, frame_capacity = 0;
};

/// The /impacts fields as a Markdown table (field, storage, unit, meaning), generated from
/// core/impact_fields.inl: the README's table is this text.
std::string impact_fields_markdown();

/// A run file's root attributes (the run it belongs to, when and how it was made), read without
/// changing the file (in SWMR read mode, so the file of a killed run opens too) and without its
/// groups, so a run killed while writing its /summary still resumes. Throws for a file that is
/// not a run file.
RunAttributes read_run_file_attributes(const std::string& path);

/// What a run file holds, for `millsim info`: its root attributes, its tables' sizes, and its
/// /summary and /failure groups (empty when absent: a run that did not finish has none).
struct RunFileInfo {
  RunAttributes attrs;
  std::uint64_t impacts = 0, frames = 0;
  ValueList summary, failure;
};
/// Reads it without changing the file (a killed run's file too). Throws for a file that is not
/// a run file.
RunFileInfo read_run_file_info(const std::string& path);

/// HDF5 1.10 closes every file still open when the process exits; a file whose close failed
/// (a full disk) makes that teardown crash. Every millsim file is closed by its owner, so the
/// command line turns the teardown off at start (H5dont_atexit).
void disable_hdf5_exit_teardown();

/// The current time as ISO 8601 UTC ("2026-12-14T18:55:45Z"), for RunAttributes.
std::string utc_timestamp();

/// While the run goes (between begin_streaming and end_streaming) the file is in HDF5's
/// single-writer/multiple-reader mode (SWMR), whose ordered metadata writes keep it readable
/// at any instant: after a SIGKILL it opens (h5py: swmr=True, or after `h5clear -s`) with
/// every impact up to the last flush. The summary and other groups are written after
/// end_streaming, outside SWMR mode, which cannot create objects.
class H5RunWriter final : public ImpactSink {
 public:
  /// Creates (truncates) the file and writes the root attributes. Throws std::runtime_error
  /// with the path and the reason if the file cannot be created.
  /// `deflate_level` 1-9 compresses /impacts (shuffle + deflate, about 37 % smaller); 0 (the
  /// default) stores it as it is: zlib at level 1-4 took more than half of an event run's time.
  H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts = 4096, int deflate_level = 0);
  /// Continues the file of an interrupted run at its checkpoint's counts: the file is written
  /// anew, with the first `at.impacts` impacts and `at.frames` frames of the old one (what came
  /// after is written again, identically), and renamed over it. A file whose writer was killed
  /// may index chunks past its recorded end, readable in SWMR mode only, so it is read that way
  /// and never written in place. Refuses a file with fewer rows than the checkpoint wrote.
  static std::unique_ptr<H5RunWriter> resume(const std::string& path, const ResumePoint& at, std::size_t chunk_impacts = 4096,
                                             int deflate_level = 0);
  ~H5RunWriter() override;
  H5RunWriter(const H5RunWriter&) = delete;
  H5RunWriter& operator=(const H5RunWriter&) = delete;


  void consume(std::span<const Impact> impacts) override;
  /// Enter SWMR mode: from here on only appends (impacts, frames) until end_streaming.
  void begin_streaming();
  /// Flush, leave SWMR mode (close and reopen the file) so groups can be written again.
  void end_streaming();
  void flush();  ///< write buffered impacts and flush the file to disk
  /// Scalars of `values` as datasets of `group` ("summary"; "failure" for a guard's report).
  void write_values(const ValueList& values, const std::string& group);
  void write_columns(const std::string& group, const Columns& c);
  /// How many frames the run will write: /frames is allocated for all of them at the first
  /// frame (so that writing a frame never changes the file's metadata, and a kill at any
  /// instant leaves the frames before it readable), and cut to the frames written at
  /// end_streaming. Must come before the first write_frame; a file with frames keeps its plan.
  void plan_frames(std::uint64_t capacity);
  /// Writes the next frame into /frames (std::logic_error past the plan): time, every ball's
  /// position, velocity and spin (lab frame), the vial's centre and rotation Q (body -> lab),
  /// and the vial's surface mesh (`vial_mesh`, body frame) placed in the lab at this pose, for
  /// XDMF. While the run streams, rows not yet written read as NaN.
  void write_frame(double t, std::span<const Vec3> x, std::span<const Vec3> v, std::span<const Vec3> w,
                   double ball_diameter_m, const VialState& vial, double vial_radius_m, double vial_length_m);
  std::size_t frames_written() const { return frame_times_.size(); }
  const std::vector<double>& frame_times() const { return frame_times_; }
  std::size_t frame_balls() const { return frame_balls_; }
  std::size_t vial_mesh_points() const { return mesh_body_.size(); }
  std::size_t vial_mesh_triangles() const { return mesh_triangles_; }
  void close();
  std::uint64_t impacts_written() const { return written_; }
  bool impacts_kept() const { return impacts_kept_; }
  /// Impacts received but not yet written (less than a chunk).
  const std::vector<Impact>& buffered() const { return buffer_; }
  const std::string& path() const { return path_; }
  /// A write or flush failed (a full disk): the file keeps what was flushed before, stays in
  /// SWMR mode (readable with swmr=True) and takes no more writes.
  bool failed() const { return failed_; }

 private:
  H5RunWriter(const std::string& path, std::size_t chunk_impacts);
  void append(const Impact* data, std::size_t n);
  /// Opens the file again; its first `frames` frames are the ones written.
  void open_existing(const std::string& what, std::uint64_t frames);
  void open_frames(std::uint64_t frames);
  void read_frame_times(std::uint64_t rows);
  /// Writes the first `frames` frames of the run file `old` (an open HDF5 id) into this one.
  void copy_frames(std::int64_t old, std::uint64_t frames);
  void create_frames(double ball_diameter_m, double vial_radius_m, double vial_length_m);
  void close_handles();  ///< close the datasets, type and file without flushing
  /// A write or flush failed: cut /impacts back to `rows`, mark the writer failed, throw.
  [[noreturn]] void fail_back_to(std::uint64_t rows, const char* what);
  std::string path_;
  struct Handles;  // the HDF5 ids, owned by RAII handles (io/h5_handle.hpp), kept out of this header
  std::unique_ptr<Handles> h_;
  std::size_t chunk_;
  std::vector<Impact> buffer_;
  std::uint64_t written_ = 0;
  bool impacts_kept_ = true;  ///< RunAttributes::impacts_kept
  // /frames datasets, created at the first frame.
  std::size_t frame_balls_ = 0;
  std::uint64_t frame_capacity_ = 0;
  std::vector<double> frame_times_;
  std::vector<Vec3> mesh_body_, mesh_placed_;
  std::size_t mesh_triangles_ = 0;
  bool streaming_ = false, failed_ = false;
  std::vector<double> frame_buf_;
};

}  // namespace millsim
