// VTK output: files are read back here (XML head as text, the raw appended block by offset) and
// every value must round-trip bit for bit; bad data (NaN) is refused and leaves no file.
#include <catch2/catch.hpp>

#include "test_helpers.hpp"

#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "propdune/core/error.hpp"
#include "propdune/io/vtk.hpp"

namespace fs = std::filesystem;
using propdune::InputError;
using propdune::io::PvdCollection;
using propdune::io::VtkField;
using propdune::io::VtkQuad;

namespace {

/// A fresh folder under the system temporary folder, removed with its contents at the end.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("propdune-test-vtk-" + std::to_string(::getpid()) + "-" + std::to_string(std::random_device{}()));
    fs::create_directories(path);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::size_t file_count() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(path), fs::directory_iterator{}));
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A VTK XML file split into its XML head (text before <AppendedData>) and the raw block.
struct VtkFile {
  std::string head;
  std::string block; // bytes after '_' up to the closing tag

  explicit VtkFile(const fs::path& p) {
    const std::string all = slurp(p);
    const std::string open = "<AppendedData encoding=\"raw\">";
    const auto a = all.find(open);
    REQUIRE(a != std::string::npos);
    head = all.substr(0, a);
    const auto underscore = all.find('_', a + open.size());
    REQUIRE(underscore != std::string::npos);
    const std::string close = "\n  </AppendedData>\n</VTKFile>\n";
    REQUIRE(all.size() >= underscore + 1 + close.size());
    REQUIRE(all.compare(all.size() - close.size(), close.size(), close) == 0);
    block = all.substr(underscore + 1, all.size() - close.size() - underscore - 1);
  }

  /// The <DataArray .../> tag with Name="name".
  std::string tag(const std::string& name) const {
    const auto n = head.find("Name=\"" + name + "\"");
    REQUIRE(n != std::string::npos);
    const auto b = head.rfind("<DataArray", n), e = head.find("/>", n);
    REQUIRE(b != std::string::npos);
    REQUIRE(e != std::string::npos);
    return head.substr(b, e - b + 2);
  }

  /// The array's bytes: its UInt64 byte count at offset, then that many bytes.
  template <class T> std::vector<T> array(const std::string& name) const {
    const std::string t = tag(name);
    const auto offset = std::stoull(attribute(t, "offset"));
    REQUIRE(offset + sizeof(std::uint64_t) <= block.size());
    std::uint64_t nbytes = 0;
    std::memcpy(&nbytes, block.data() + offset, sizeof nbytes);
    REQUIRE(offset + sizeof nbytes + nbytes <= block.size());
    REQUIRE(nbytes % sizeof(T) == 0);
    std::vector<T> v(nbytes / sizeof(T));
    if (nbytes) std::memcpy(v.data(), block.data() + offset + sizeof nbytes, nbytes);
    return v;
  }

  static std::string attribute(const std::string& text, const std::string& key) {
    const auto k = text.find(" " + key + "=\"");
    REQUIRE(k != std::string::npos);
    const auto b = k + key.size() + 3, e = text.find('"', b);
    return text.substr(b, e - b);
  }
};

/// Equal bit for bit (a plain == would also accept -0.0 for 0.0).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

std::vector<double> flatten(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> v;
  for (const auto& x : p) v.insert(v.end(), {x.x(), x.y(), x.z()});
  return v;
}

using propdune::testing::error_message;

// Values that a decimal round trip would change.
const double third = 1.0 / 3.0, tiny = 2.5e-300, pi = std::numbers::pi;

} // namespace

TEST_CASE("vtu particles: XML head and appended raw data round-trip exactly", "[vtk]") {
  TempDir dir;
  const std::vector<Eigen::Vector3d> pos{{0.1, third, -2.5e-7}, {pi, -0.0, 1e10}, {tiny, 7.0, -third}};
  const std::vector<VtkField> fields{
      {"radius", 1, {7e-4, 7.0000000000000007e-4, 0.5e-3}},
      {"velocity", 3, {0.3, 0.0, -0.1, third, 1.0, 2.0, -5e-9, 4.0, 1e-300}},
      {"angular_velocity", 3, {1, 2, 3, 4, 5, 6, 7, 8, 9.5}},
      {"id", 1, {0, 1, 2}}};
  const fs::path file = dir.path / "particles_0001.vtu";
  propdune::io::write_vtu_points(file, pos, fields);
  CHECK(dir.file_count() == 1); // no temporary left behind

  const VtkFile f(file);
  CHECK(f.head.rfind("<?xml version=\"1.0\"?>\n", 0) == 0);
  CHECK_THAT(f.head, Catch::Contains("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\""));
  CHECK_THAT(f.head, Catch::Contains("header_type=\"UInt64\""));
  CHECK_THAT(f.head, Catch::Contains(std::endian::native == std::endian::little ? "byte_order=\"LittleEndian\""
                                                                                  : "byte_order=\"BigEndian\""));
  CHECK_THAT(f.head, Catch::Contains("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"));

  CHECK(same_bits(f.array<double>("Points"), flatten(pos)));
  CHECK(VtkFile::attribute(f.tag("Points"), "NumberOfComponents") == "3");
  for (const auto& fld : fields) {
    INFO(fld.name);
    CHECK(same_bits(f.array<double>(fld.name), fld.values));
    CHECK(VtkFile::attribute(f.tag(fld.name), "type") == "Float64");
    CHECK(VtkFile::attribute(f.tag(fld.name), "NumberOfComponents") == std::to_string(fld.components));
    CHECK(VtkFile::attribute(f.tag(fld.name), "format") == "appended");
  }
  CHECK(f.array<std::int64_t>("connectivity") == std::vector<std::int64_t>{0, 1, 2});
  CHECK(f.array<std::int64_t>("offsets") == std::vector<std::int64_t>{1, 2, 3});
  CHECK(f.array<std::uint8_t>("types") == std::vector<std::uint8_t>{1, 1, 1}); // VTK_VERTEX
  // The arrays tile the block: the last one ends where the block ends.
  const auto last = std::stoull(VtkFile::attribute(f.tag("types"), "offset"));
  CHECK(last + 8 + 3 == f.block.size());
}

TEST_CASE("vtu particles: an empty set and a field-less set are valid files", "[vtk]") {
  TempDir dir;
  propdune::io::write_vtu_points(dir.path / "empty.vtu", {}, {{"radius", 1, {}}});
  const VtkFile e(dir.path / "empty.vtu");
  CHECK_THAT(e.head, Catch::Contains("NumberOfPoints=\"0\""));
  CHECK(e.array<double>("radius").empty());
  CHECK(e.array<double>("Points").empty());
  propdune::io::write_vtu_points(dir.path / "bare.vtu", {{1, 2, 3}}, {});
  CHECK(VtkFile(dir.path / "bare.vtu").array<double>("Points") == std::vector<double>{1, 2, 3});
}

TEST_CASE("vtp walls: a rectangle and a height-field strip of quads", "[vtk]") {
  TempDir dir;
  // A plane wall drawn as one 0.25 m x 0.05 m rectangle at y = 0, then a strip of two quads at
  // y = 0.006 following h(x) in the y direction.
  const std::vector<Eigen::Vector3d> v{{0, 0, 0},        {0.25, 0, 0},         {0.25, 0, 0.05}, {0, 0, 0.05},
                                       {0, 0.006, 0},    {0.125, 0.0061, 0},   {0.25, 0.006, 0},
                                       {0, 0.006, 0.05}, {0.125, 0.0061, 0.05}, {0.25, 0.006, 0.05}};
  const std::vector<VtkQuad> q{{0, 1, 2, 3}, {4, 5, 8, 7}, {5, 6, 9, 8}};
  const std::vector<VtkField> cells{{"wall_id", 1, {0, 1, 1}}, {"normal", 3, {0, 1, 0, 0, -1, third, 0, -1, -third}}};
  const fs::path file = dir.path / "walls.vtp";
  propdune::io::write_vtp_quads(file, v, q, cells);
  const VtkFile f(file);
  CHECK_THAT(f.head, Catch::Contains("<VTKFile type=\"PolyData\""));
  CHECK_THAT(f.head, Catch::Contains("NumberOfPoints=\"10\""));
  CHECK_THAT(f.head, Catch::Contains("NumberOfPolys=\"3\""));
  CHECK_THAT(f.head, Catch::Contains("<CellData>"));
  CHECK(same_bits(f.array<double>("Points"), flatten(v)));
  CHECK(f.array<std::int64_t>("connectivity") == std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 8, 7, 5, 6, 9, 8});
  CHECK(f.array<std::int64_t>("offsets") == std::vector<std::int64_t>{4, 8, 12});
  for (const auto& c : cells) CHECK(same_bits(f.array<double>(c.name), c.values));
}

TEST_CASE("vti grid: cell data, origin and spacing round-trip exactly", "[vtk]") {
  TempDir dir;
  const std::array<int, 3> dims{4, 1, 3}; // nx x nz cells in the x-z plane
  const Eigen::Vector3d origin{-0.1, third, 1e-3}, spacing{0.25 / 4, 0.006, 0.05 / 3};
  const std::size_t n = 12;
  std::vector<double> vel(3 * n), p(n), eps(n);
  for (std::size_t i = 0; i < n; ++i) {
    vel[3 * i] = 0.3 + static_cast<double>(i) / 7.0;
    vel[3 * i + 1] = 0;
    vel[3 * i + 2] = -static_cast<double>(i) * third;
    p[i] = 101325.0 + std::sqrt(static_cast<double>(i));
    eps[i] = 1.0 - static_cast<double>(i) / 17.0;
  }
  const std::vector<VtkField> fields{{"velocity", 3, vel}, {"pressure", 1, p}, {"fluid_fraction", 1, eps}};
  const fs::path file = dir.path / "fluid.vti";
  propdune::io::write_vti_cells(file, origin, spacing, dims, fields);
  const VtkFile f(file);
  CHECK_THAT(f.head, Catch::Contains("<VTKFile type=\"ImageData\""));
  const auto image = f.head.substr(f.head.find("<ImageData"));
  CHECK(VtkFile::attribute(image, "WholeExtent") == "0 4 0 1 0 3");
  CHECK_THAT(f.head, Catch::Contains("<Piece Extent=\"0 4 0 1 0 3\">"));
  // Origin and spacing are text: they must read back to the same doubles.
  for (const auto& [key, want] : {std::pair{"Origin", origin}, std::pair{"Spacing", spacing}}) {
    std::istringstream s(VtkFile::attribute(image, key));
    std::string a, b, c;
    s >> a >> b >> c;
    CHECK(std::strtod(a.c_str(), nullptr) == want.x());
    CHECK(std::strtod(b.c_str(), nullptr) == want.y());
    CHECK(std::strtod(c.c_str(), nullptr) == want.z());
  }
  for (const auto& fld : fields) CHECK(same_bits(f.array<double>(fld.name), fld.values));
}

TEST_CASE("vtk: a NaN or infinity is refused, named, and nothing is written", "[vtk]") {
  TempDir dir;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<Eigen::Vector3d> pos{{0, 0, 0}, {1, 1, 1}};
  const fs::path file = dir.path / "bad.vtu";

  auto msg = error_message<InputError>([&] {
    propdune::io::write_vtu_points(file, pos, {{"radius", 1, {1e-3, 1e-3}}, {"velocity", 3, {0, 0, 0, 1, nan, 0}}});
  });
  CHECK_THAT(msg, Catch::Contains("'velocity'") && Catch::Contains("point 1, component 1") &&
                      Catch::Contains("nan") && Catch::Contains(file.string()));
  msg = error_message<InputError>([&] { propdune::io::write_vtu_points(file, pos, {{"radius", 1, {inf, 1e-3}}}); });
  CHECK_THAT(msg, Catch::Contains("'radius'") && Catch::Contains("inf"));
  msg = error_message<InputError>([&] { propdune::io::write_vtu_points(file, {{0, nan, 0}}, {}); });
  CHECK_THAT(msg, Catch::Contains("position of point 0"));
  msg = error_message<InputError>([&] {
    propdune::io::write_vtp_quads(dir.path / "w.vtp", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2, 3}},
                                  {{"wall_id", 1, {nan}}});
  });
  CHECK_THAT(msg, Catch::Contains("'wall_id'") && Catch::Contains("cell 0"));
  msg = error_message<InputError>([&] {
    propdune::io::write_vti_cells(dir.path / "g.vti", {0, 0, 0}, {1, 1, 1}, {2, 1, 1}, {{"pressure", 1, {1, nan}}});
  });
  CHECK_THAT(msg, Catch::Contains("'pressure'"));
  CHECK(dir.file_count() == 0);
}

TEST_CASE("vtk: inconsistent inputs are programming errors naming the field", "[vtk]") {
  TempDir dir;
  const fs::path file = dir.path / "x.vtu";
  const std::vector<Eigen::Vector3d> pos{{0, 0, 0}, {1, 1, 1}};
  auto msg = error_message<std::invalid_argument>(
      [&] { propdune::io::write_vtu_points(file, pos, {{"velocity", 3, {0, 0, 0, 1, 1}}}); });
  CHECK_THAT(msg, Catch::Contains("'velocity'") && Catch::Contains("5 values") && Catch::Contains("need 6"));
  msg = error_message<std::invalid_argument>(
      [&] { propdune::io::write_vtu_points(file, pos, {{"radius", 0, {}}}); });
  CHECK_THAT(msg, Catch::Contains("'radius'") && Catch::Contains("components"));
  msg = error_message<std::invalid_argument>(
      [&] { propdune::io::write_vtu_points(file, pos, {{"id", 1, {0, 1}}, {"id", 1, {0, 1}}}); });
  CHECK_THAT(msg, Catch::Contains("'id'") && Catch::Contains("twice"));
  msg = error_message<std::invalid_argument>([&] { propdune::io::write_vtu_points(file, pos, {{"", 1, {0, 1}}}); });
  CHECK_THAT(msg, Catch::Contains("empty name"));
  msg = error_message<std::invalid_argument>([&] {
    propdune::io::write_vtp_quads(dir.path / "w.vtp", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {{0, 1, 2, 3}}, {});
  });
  CHECK_THAT(msg, Catch::Contains("quad 0 uses vertex 3"));
  msg = error_message<std::invalid_argument>([&] {
    propdune::io::write_vtp_quads(dir.path / "w.vtp", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2, 3}},
                                  {{"normal", 3, {0, 0, 1, 0}}});
  });
  CHECK_THAT(msg, Catch::Contains("'normal'") && Catch::Contains("cells"));
  msg = error_message<std::invalid_argument>(
      [&] { propdune::io::write_vti_cells(dir.path / "g.vti", {0, 0, 0}, {1, 1, 1}, {2, 0, 1}, {}); });
  CHECK_THAT(msg, Catch::Contains("dims[1] = 0"));
  msg = error_message<std::invalid_argument>(
      [&] { propdune::io::write_vti_cells(dir.path / "g.vti", {0, 0, 0}, {1, -1, 1}, {2, 1, 1}, {}); });
  CHECK_THAT(msg, Catch::Contains("spacing[1]"));
  msg = error_message<std::invalid_argument>([&] {
    propdune::io::write_vti_cells(dir.path / "g.vti", {0, 0, 0}, {1, 1, 1}, {2, 2, 1}, {{"pressure", 1, {1, 2, 3}}});
  });
  CHECK_THAT(msg, Catch::Contains("'pressure'") && Catch::Contains("need 4"));
  CHECK(dir.file_count() == 0);
}

TEST_CASE("vtk: an unwritable path is a FileError naming it and the cause", "[vtk]") {
  // (io::write_file_atomic: the error names the folder and the file, and why; nothing is left.)
  TempDir dir;
  const fs::path folder = dir.path / "no-such-folder";
  const auto msg =
      error_message<propdune::FileError>([&] { propdune::io::write_vtu_points(folder / "p.vtu", {{0, 0, 0}}, {}); });
  CHECK_THAT(msg, Catch::Contains(folder.string()) && Catch::Contains("p.vtu") &&
                      Catch::Contains("No such file or directory"));
  PvdCollection pvd(folder / "s.pvd");
  pvd.add(0, dir.path / "a.vtu");
  CHECK_THAT(error_message<propdune::FileError>([&] { pvd.write(); }), Catch::Contains("s.pvd"));
  CHECK(dir.file_count() == 0);
}

TEST_CASE("vtk: field names are escaped in the XML", "[vtk]") {
  TempDir dir;
  propdune::io::write_vtu_points(dir.path / "e.vtu", {{0, 0, 0}}, {{"a<b>&\"c\"", 1, {0.5}}});
  const VtkFile f(dir.path / "e.vtu");
  CHECK_THAT(f.head, Catch::Contains("Name=\"a&lt;b&gt;&amp;&quot;c&quot;\""));
  CHECK(f.array<double>("a&lt;b&gt;&amp;&quot;c&quot;") == std::vector<double>{0.5});
}

TEST_CASE("pvd: datasets listed in time order, relative to the pvd's folder", "[vtk]") {
  TempDir dir;
  const fs::path out = dir.path / "run";
  fs::create_directories(out / "walls");
  PvdCollection pvd(out / "particles.pvd");
  pvd.add(2e-3, out / "p_2.vtu");
  pvd.add(0.0, out / "p_0.vtu");
  pvd.add(1e-3, out / "walls" / ".." / "p_1.vtu");
  pvd.add(third, out / "walls" / "w.vtp");
  CHECK(pvd.size() == 4);
  pvd.write();
  const std::string text = slurp(out / "particles.pvd");
  CHECK(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\"", 0) == 0);
  // Parse the DataSet lines back: (time, file) in order.
  std::vector<std::pair<double, std::string>> got;
  for (auto pos = text.find("<DataSet"); pos != std::string::npos; pos = text.find("<DataSet", pos + 1)) {
    const std::string line = text.substr(pos, text.find("/>", pos) - pos);
    got.emplace_back(std::strtod(VtkFile::attribute(line, "timestep").c_str(), nullptr),
                     VtkFile::attribute(line, "file"));
    CHECK(VtkFile::attribute(line, "part") == "0");
  }
  const std::vector<std::pair<double, std::string>> want{
      {0.0, "p_0.vtu"}, {1e-3, "p_1.vtu"}, {2e-3, "p_2.vtu"}, {third, "walls/w.vtp"}};
  CHECK(got == want);
  CHECK(text.find("</Collection>\n</VTKFile>\n") != std::string::npos);

  // Rewriting after another add replaces the file; a repeated or non-finite time is refused.
  pvd.add(0.5, out / "p_5.vtu");
  pvd.write();
  CHECK(slurp(out / "particles.pvd").find("file=\"p_5.vtu\"") != std::string::npos);
  CHECK_THAT(error_message<std::invalid_argument>([&] { pvd.add(1e-3, out / "again.vtu"); }),
             Catch::Contains("already listed"));
  CHECK_THAT(error_message<InputError>([&] { pvd.add(std::nan(""), out / "n.vtu"); }), Catch::Contains("not finite"));
  CHECK(pvd.size() == 5);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file() ? 1 : 0;
  CHECK(files == 1); // only particles.pvd: no temporary left
}
