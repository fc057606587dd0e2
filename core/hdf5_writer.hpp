#pragma once
// HDF5 output of one run, DESIGN §7. The impact table is chunked, compressed and extended as
// the run goes, and the file is flushed after each chunk, so a run that dies leaves a valid
// file with every impact up to the last flush.
#include "core/impact.hpp"
#include "core/summary.hpp"
#include "core/vial_motion.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace millsim {

struct RunAttributes {
  std::string version, engine, scene_toml, start_time_utc;
  std::uint64_t seed = 0;
};

/// Named columns written as one group of 1-D datasets (e.g. /series, /spectra/energy).
struct Columns {
  std::vector<std::pair<std::string, std::vector<double>>> columns;
};

/// A table of named columns: numbers, strings, and rows of numbers (a 2-D dataset per name,
/// one row per table row, rows padded with NaN to the longest).
struct H5Table {
  std::vector<std::pair<std::string, std::vector<double>>> numbers;
  std::vector<std::pair<std::string, std::vector<std::string>>> text;
  std::vector<std::pair<std::string, std::vector<std::vector<double>>>> rows;
};

/// Write `table` into group `group` of a new file, with string attributes on the root.
/// Throws std::runtime_error with the path if the file cannot be written.
void write_table_file(const std::string& path, const std::string& group, const H5Table& table,
                      const std::vector<std::pair<std::string, std::string>>& attributes);

/// The vial's surface as a triangle mesh in its body frame (z along the axis): `segments`
/// points round each cap's rim, then the two cap centres; 2 x segments side triangles and
/// 2 x segments cap triangles (indices into the points). Shared by the frames and the XDMF file.
struct VialMesh {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
};
VialMesh vial_mesh(double radius_m, double length_m, int segments = 32);

/// HDF5 1.10 closes every file still open when the process exits; a file whose close failed
/// (a full disk) makes that teardown crash. Every millsim file is closed by its owner, so the
/// command line turns the teardown off at start (H5dont_atexit).
void disable_hdf5_exit_teardown();

/// The current time as ISO 8601 UTC ("2026-12-14T18:55:45Z"), for RunAttributes.
std::string utc_timestamp();

/// A checkpoint (issue 6): what a run needs to continue exactly where it was, kept in its own
/// HDF5 file next to the run's (`checkpoint_path_for`). The run file grows by appends while the
/// run goes; a checkpoint is replaced whole, atomically, so it lives apart from it.
struct RunCheckpoint {
  std::string version, engine, scene_toml;
  /// How the scene was built (`millsim run`: the scene file's text, its name and the --set
  /// overrides), so a resume rebuilds it bit for bit; scene_toml's mm and degrees do not
  /// round-trip exactly. Empty when the caller rebuilds the scene itself (a study cell).
  std::string scene_source_name, scene_source_toml;
  std::vector<std::string> scene_overrides;
  double time_s = 0;                ///< simulated time of the state [s]
  std::uint64_t impacts_in_file = 0, frames_in_file = 0;
  double frames_every_s = 0;        ///< the run's frame interval (a resumed run keeps it) [s]
  double checkpoint_every_s = 0;    ///< the run's checkpoint interval [s]
  std::vector<std::uint8_t> state;  ///< engine and run-driver state (StateWriter bytes)
};
/// "out/run.h5" -> "out/run.checkpoint.h5".
std::string checkpoint_path_for(const std::string& run_file);
/// Writes `c` (and the balls' state as readable columns, /balls) to path + ".tmp", syncs it to
/// disk and renames it over `path`: a kill at any instant leaves the previous checkpoint whole.
void write_checkpoint_file(const std::string& path, const RunCheckpoint& c, const Columns& balls);
/// Reads a checkpoint; throws with the path and the reason for a missing, foreign or damaged file.
RunCheckpoint read_checkpoint_file(const std::string& path);

/// Where a resumed run continues its file (issue 6): the run's identity, checked against the
/// file's attributes, and how many impacts and frames the checkpoint had written.
struct ResumePoint {
  std::string version, engine, scene_toml;
  std::uint64_t impacts = 0, frames = 0;
};

/// The HDF5 file of one run. While the run goes (between begin_streaming and end_streaming)
/// the file is in HDF5's single-writer/multiple-reader mode (SWMR), whose ordered metadata
/// writes keep it readable at any instant: after a SIGKILL it opens (h5py: swmr=True, or after
/// `h5clear -s`) with every impact up to the last flush. The summary and other groups are
/// written after end_streaming, outside SWMR mode, which cannot create objects.
class H5RunWriter final : public ImpactSink {
 public:
  /// Creates (truncates) the file and writes the root attributes. Throws std::runtime_error
  /// with the path and the reason if the file cannot be created.
  H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts = 4096);
  /// Reopens the file of an interrupted run: checks that it belongs to the same version,
  /// engine and scene, cuts /impacts and /frames back to the checkpoint's counts (what came
  /// after is written again, identically) and removes the groups a stopped run wrote at its end.
  H5RunWriter(const std::string& path, const ResumePoint& at, std::size_t chunk_impacts = 4096);
  ~H5RunWriter() override;
  H5RunWriter(const H5RunWriter&) = delete;
  H5RunWriter& operator=(const H5RunWriter&) = delete;

  void consume(std::span<const Impact> impacts) override;
  /// Enter SWMR mode: from here on only appends (impacts, frames) until end_streaming.
  void begin_streaming();
  /// Flush, leave SWMR mode (close and reopen the file) so groups can be written again.
  void end_streaming();
  void flush();  ///< write buffered impacts and flush the file to disk
  /// Scalars of `s` as datasets of `group` ("summary"; "failure" for a guard's report).
  void write_summary(const Summary& s, const std::string& group = "summary");
  void write_columns(const std::string& group, const Columns& c);
  /// Appends one frame to /frames (chunked, extended per frame): time, every ball's position,
  /// velocity and spin (lab frame), the vial's centre and rotation Q (body -> lab), and the
  /// vial's surface mesh (`vial_mesh`, body frame) placed in the lab at this pose, for XDMF.
  void write_frame(double t, std::span<const Vec3> x, std::span<const Vec3> v, std::span<const Vec3> w,
                   double ball_diameter_m, const VialState& vial, double vial_radius_m, double vial_length_m);
  std::size_t frames_written() const { return frame_times_.size(); }
  const std::vector<double>& frame_times() const { return frame_times_; }
  std::size_t frame_balls() const { return frame_balls_; }
  std::size_t vial_mesh_points() const { return mesh_body_.size(); }
  std::size_t vial_mesh_triangles() const { return mesh_triangles_; }
  void close();
  std::uint64_t impacts_written() const { return written_; }
  /// Impacts received but not yet written (less than a chunk).
  const std::vector<Impact>& buffered() const { return buffer_; }
  const std::string& path() const { return path_; }
  /// A write or flush failed (a full disk): the file keeps what was flushed before, stays in
  /// SWMR mode (readable with swmr=True) and takes no more writes.
  bool failed() const { return failed_; }

 private:
  void append(const Impact* data, std::size_t n);
  void open_existing(const std::string& what);
  void open_frames();
  void close_handles();  ///< close the datasets, type and file without flushing
  /// A write or flush failed: cut /impacts back to `rows`, mark the writer failed, throw.
  [[noreturn]] void fail_back_to(std::uint64_t rows, const char* what);
  std::string path_;
  std::int64_t file_ = -1, impacts_ = -1, type_ = -1;
  std::size_t chunk_;
  std::vector<Impact> buffer_;
  std::uint64_t written_ = 0;
  // /frames datasets, created at the first frame.
  std::size_t frame_balls_ = 0;
  std::vector<double> frame_times_;
  std::vector<std::int64_t> frame_sets_;
  std::vector<Vec3> mesh_body_, mesh_placed_;
  std::size_t mesh_triangles_ = 0;
  bool streaming_ = false, failed_ = false;
  std::vector<double> frame_buf_;
};

}  // namespace millsim
