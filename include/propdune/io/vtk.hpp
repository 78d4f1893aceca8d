#pragma once
// VTK XML output for ParaView: DEM particles (.vtu), walls (.vtp), the fluid grid (.vti) and a
// time series of them (.pvd).
//
// Format. REF: VTK documentation, "XML File Formats"
// (https://docs.vtk.org/en/latest/vtk_file_formats/vtkxml_file_format.html) and the Kitware wiki
// page "VTK XML Formats" (appended-data layout, header_type; version 1.0 is read by VTK >= 6):
// - <VTKFile version="1.0" header_type="UInt64" byte_order="..."> with the machine's byte order
//   (little endian on every machine propdune targets; big endian is written as such).
// - Every array (points, connectivity, offsets, types, fields) is format="appended": one
//   <AppendedData encoding="raw"> section after the XML, opened by '_', holding per array a
//   UInt64 byte count followed by the raw bytes. A DataArray's offset="" is the position of its
//   byte count counted from the byte after '_'. Raw (not base64) keeps the values bit-exact and
//   the file a third smaller; ParaView and VTK >= 6 read it.
// - Coordinates and fields are Float64; connectivity and offsets Int64; cell types UInt8.
//
// Conventions:
// - A VtkField holds `components` values per point (or cell), interleaved:
//   values[i * components + c] is component c of point i. ParaView shows a 3-component field as
//   a vector ("velocity", "angular_velocity").
// - Nothing is written unless every input checks out: a field whose length does not match the
//   points (cells), a field with components < 1, an empty or duplicated field name, or an index
//   out of range is a programming error (std::invalid_argument naming the field); a NaN or
//   infinity in a field or a coordinate is bad data (propdune::InputError naming the file, the
//   field and the entry), never written, because ParaView would draw it silently as garbage.
// - Every file is written atomically (io::write_file_atomic: a temporary file in the same folder,
//   then a rename), so a crash never leaves a truncated file behind for ParaView to choke on.
//   I/O failures throw propdune::FileError naming the path and the cause. The whole file is
//   built in memory first (about 8 bytes per value: 80 MB for a million particles with ten
//   values each).
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace propdune::io {

/// One named data array: `components` values per point or per cell, interleaved.
struct VtkField {
  std::string name;
  int components = 1;
  std::vector<double> values; // size == n_points * components (or n_cells * components)
};

/// Particles as an UnstructuredGrid of VTK_VERTEX cells (one per point), with point data.
/// ParaView: Glyph filter, "Sphere", scale by "radius" (factor 2 for a diameter-sized sphere).
void write_vtu_points(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& positions,
                      const std::vector<VtkField>& point_fields);

/// A quadrilateral: four indices into the vertex list, in order around the quad.
using VtkQuad = std::array<std::size_t, 4>;

/// Walls as PolyData of quadrilateral polygons (VTK_QUAD), with cell data: planes drawn as finite
/// rectangles (one quad), height-field walls as strips of quads.
void write_vtp_quads(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<VtkQuad>& quads, const std::vector<VtkField>& cell_fields);

/// A structured grid of dims[0] x dims[1] x dims[2] cells as ImageData (.vti) with cell data.
/// `origin` is the corner of cell (0,0,0) (point 0 of the grid), `spacing` the cell size per axis
/// (> 0). Cell (i,j,k) has index i + dims[0] * (j + dims[1] * k): x fastest, then y, then z.
/// A 2-D grid of nx x nz cells (the CFD grid in the x–z plane of the slot) is dims {nx, 1, nz}.
void write_vti_cells(const std::filesystem::path& path, const Eigen::Vector3d& origin,
                     const Eigen::Vector3d& spacing, const std::array<int, 3>& dims,
                     const std::vector<VtkField>& cell_fields);

/// A ParaView time series (.pvd, VTK "Collection"): datasets listed by time.
///
/// `file` in add() is a path as this process would open it (absolute, or relative to the
/// current directory); the .pvd stores it relative to its own folder, which is how ParaView
/// resolves it, so the output folder can be moved as a whole. Entries are kept in time order,
/// whatever the order of the add() calls. write() may be called after every add() so the series
/// can be opened while a run goes on; each write replaces the file atomically.
class PvdCollection {
public:
  explicit PvdCollection(std::filesystem::path path);

  /// Add a dataset at `time` (s). A non-finite time: InputError; a time already listed:
  /// std::invalid_argument (ParaView would show only one of the two).
  void add(double time, const std::filesystem::path& file);
  /// Write the .pvd (atomically).
  void write() const;

  const std::filesystem::path& path() const { return path_; }
  std::size_t size() const { return entries_.size(); }

private:
  struct Entry {
    double time;
    std::string file; // relative to path_.parent_path(), '/' separators
  };
  std::filesystem::path path_;
  std::vector<Entry> entries_; // sorted by time
};

} // namespace propdune::io
