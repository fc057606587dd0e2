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

/// The current time as ISO 8601 UTC ("2026-12-14T18:55:45Z"), for RunAttributes.
std::string utc_timestamp();

class H5RunWriter final : public ImpactSink {
 public:
  /// Creates (truncates) the file and writes the root attributes. Throws std::runtime_error
  /// with the path and the reason if the file cannot be created.
  H5RunWriter(const std::string& path, const RunAttributes& attrs, std::size_t chunk_impacts = 4096);
  ~H5RunWriter() override;
  H5RunWriter(const H5RunWriter&) = delete;
  H5RunWriter& operator=(const H5RunWriter&) = delete;

  void consume(std::span<const Impact> impacts) override;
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
  const std::string& path() const { return path_; }

 private:
  void append(const Impact* data, std::size_t n);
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
  std::vector<double> frame_buf_;
};

}  // namespace millsim
