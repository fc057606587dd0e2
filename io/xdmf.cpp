#include "io/xdmf.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace millsim {

namespace {

/// A hyperslab of frame k of a (frames x rows x 3) dataset: start, stride, count, then the
/// dataset itself.
std::string slab(const std::string& h5, const char* set, std::size_t k, std::size_t frames, std::size_t rows) {
  std::ostringstream o;
  o << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << rows << " 3\" Type=\"HyperSlab\">"
    << "<DataItem Dimensions=\"3 3\" Format=\"XML\">" << k << " 0 0 1 1 1 1 " << rows << " 3</DataItem>"
    << "<DataItem Dimensions=\"" << frames << " " << rows << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
    << h5 << ":/frames/" << set << "</DataItem></DataItem>";
  return o.str();
}

}  // namespace

void write_xdmf(const std::string& xmf_path, const std::string& h5, const std::vector<double>& times,
                std::size_t balls, std::size_t mesh_points, std::size_t mesh_triangles) {
  std::ofstream f(xmf_path);
  if (!f) throw std::runtime_error(xmf_path + ": cannot write the XDMF file");
  const std::size_t n = times.size();
  f.precision(17);
  f << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"millsim\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < n; ++k) {
    f << "<Grid Name=\"frame " << k << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n<Time Value=\"" << times[k]
      << "\"/>\n";
    // Balls: one vertex per ball; Glyph by "diameter_m" (scale) in ParaView to see spheres.
    f << "<Grid Name=\"balls\" GridType=\"Uniform\">\n<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << balls
      << "\" NodesPerElement=\"1\"/>\n<Geometry GeometryType=\"XYZ\">" << slab(h5, "position_m", k, n, balls)
      << "</Geometry>\n<Attribute Name=\"velocity_m_s\" AttributeType=\"Vector\" Center=\"Node\">"
      << slab(h5, "velocity_m_s", k, n, balls) << "</Attribute>\n"
      << "<Attribute Name=\"spin_rad_s\" AttributeType=\"Vector\" Center=\"Node\">" << slab(h5, "spin_rad_s", k, n, balls)
      << "</Attribute>\n<Attribute Name=\"diameter_m\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\""
      << balls << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/frames/ball_diameter_m</DataItem></Attribute>\n</Grid>\n";
    // The vial: its triangle mesh at this frame's pose.
    f << "<Grid Name=\"vial\" GridType=\"Uniform\">\n<Topology TopologyType=\"Triangle\" NumberOfElements=\""
      << mesh_triangles << "\"><DataItem Dimensions=\"" << mesh_triangles
      << " 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << h5
      << ":/frames/vial_mesh_triangles</DataItem></Topology>\n<Geometry GeometryType=\"XYZ\">"
      << slab(h5, "vial_mesh_points_m", k, n, mesh_points) << "</Geometry>\n</Grid>\n</Grid>\n";
  }
  f << "</Grid>\n</Domain>\n</Xdmf>\n";
  if (!f) throw std::runtime_error(xmf_path + ": writing the XDMF file failed (is the disk full?)");
}

}  // namespace millsim
