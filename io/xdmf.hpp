#pragma once
// XDMF 3 description of a run's /frames, so ParaView opens them directly (File > Open the
// .xmf, "XDMF Reader"): per frame a collection of the balls (points with velocity, spin
// and diameter attributes) and the vial's triangle mesh at its pose. The .xmf only points into
// the HDF5 file (hyperslabs of /frames/...); no data is copied.
#include <cstddef>
#include <string>
#include <vector>

namespace millsim {

/// Writes `xmf_path` for the frames of `h5_file_name` (a name relative to the .xmf's folder).
/// Throws std::runtime_error with the path if it cannot be written.
void write_xdmf(const std::string& xmf_path, const std::string& h5_file_name, const std::vector<double>& frame_times,
                std::size_t balls, std::size_t mesh_points, std::size_t mesh_triangles);

}  // namespace millsim
