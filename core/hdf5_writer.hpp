#pragma once
// HDF5 output of one run, DESIGN §7. The impact table is chunked, compressed and extended as
// the run goes, and the file is flushed after each chunk, so a run that dies leaves a valid
// file with every impact up to the last flush.
#include "core/impact.hpp"
#include "core/summary.hpp"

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
};

}  // namespace millsim
