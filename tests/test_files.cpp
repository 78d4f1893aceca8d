// Safe file handling (io/files.hpp, io/plot.hpp) and printable(): links are replaced, never
// followed; temporaries are unique and never left behind; folders lock; inputs are regular files
// of bounded size; control bytes are escaped.
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"
#include "propdune/io/plot.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;
using namespace propdune;
using propdune::testing::error_message;

namespace {

struct TempDir : propdune::testing::ScratchDir {
  TempDir() : ScratchDir("files") {}
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace

TEST_CASE("write_file_atomic replaces a planted link and leaves its target alone", "[io][files]") {
  TempDir d;
  const fs::path victim = d.path / "victim.txt";
  {
    std::ofstream(victim) << "victim";
  }
  fs::create_directories(d.path / "out");
  fs::create_symlink("../victim.txt", d.path / "out" / "dune.svg");
  io::write_file_atomic(d.path / "out" / "dune.svg", "<svg/>");
  CHECK(slurp(victim) == "victim");
  CHECK_FALSE(fs::is_symlink(d.path / "out" / "dune.svg"));
  CHECK(slurp(d.path / "out" / "dune.svg") == "<svg/>");
  // No temporary is left in the folder.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d.path / "out")) {
    (void)e;
    ++entries;
  }
  CHECK(entries == 1);
}

TEST_CASE("temporary names are unique and exclusive creation refuses an existing name", "[io][files]") {
  TempDir d;
  std::set<fs::path> names;
  for (int i = 0; i < 1000; ++i) names.insert(io::temporary_name(d.path, "checkpoint.bin"));
  CHECK(names.size() == 1000);
  const fs::path t = *names.begin();
  ::close(io::create_exclusive(t));
  CHECK_THAT(error_message<FileError>([&] { ::close(io::create_exclusive(t)); }), Catch::Contains("cannot create"));
  // A link at the temporary's name is not opened either.
  const fs::path l = *std::next(names.begin());
  fs::create_symlink(t, l);
  CHECK_THROWS_AS(::close(io::create_exclusive(l)), FileError);
}

TEST_CASE("a write into a missing folder names the path and the cause", "[io][files]") {
  TempDir d;
  const auto msg = error_message<FileError>([&] { io::write_file_atomic(d.path / "no" / "such" / "f.csv", "x"); });
  CHECK_THAT(msg, Catch::Contains("no/such") && Catch::Contains("No such file or directory"));
}

TEST_CASE("an output folder is locked against a second holder and checked writable", "[io][files]") {
  TempDir d;
  const fs::path out = d.path / "run";
  {
    io::OutputDir a(out);
    CHECK(fs::is_directory(out));
    const auto msg = error_message<FileError>([&] { io::OutputDir b(out); });
    CHECK_THAT(msg, Catch::Contains("another propdune run"));
  }
  // Released with its holder.
  CHECK_NOTHROW(io::OutputDir(out));
  // Under a regular file no folder can be made: refused before any work, naming the path.
  {
    std::ofstream(d.path / "plain") << "x";
  }
  CHECK_THAT(error_message<FileError>([&] { io::OutputDir c(d.path / "plain" / "sub"); }),
             Catch::Contains("plain/sub"));
}

TEST_CASE("a result set: the marker is removed first and written last", "[io][files]") {
  TempDir d;
  io::OutputDir out(d.path / "set");
  io::write_file_atomic(out / "summary.json", "{\"old\": 1}");
  out.begin_set("summary.json");
  CHECK_FALSE(fs::exists(out / "summary.json")); // unfinished from here on
  io::write_file_atomic(out / "profiles.csv", "t_s\n");
  out.commit("{\"new\": 1}");
  CHECK(slurp(out / "summary.json") == "{\"new\": 1}");
}

TEST_CASE("stale temporaries of a killed run are removed by the next holder", "[io][files]") {
  TempDir d;
  const fs::path out = d.path / "killed";
  fs::create_directories(out);
  const fs::path stale = io::temporary_name(out, "profiles.csv");
  ::close(io::create_exclusive(stale));
  { std::ofstream(out / "keep.txt") << "user file"; }
  io::OutputDir o(out);
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(out / "keep.txt"));
}

TEST_CASE("inputs are regular files of bounded size", "[io][files]") {
  TempDir d;
  const fs::path f = d.path / "case.toml";
  { std::ofstream(f) << std::string(100, 'a'); }
  CHECK(io::read_regular_file(f, 100, "case file").size() == 100);
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(f, 99, "case file"); }),
             Catch::Contains("100 bytes") && Catch::Contains("up to 99"));
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file("/dev/zero", 1 << 20, "case file"); }),
             Catch::Contains("not a regular file"));
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(d.path, 1 << 20, "case file"); }),
             Catch::Contains("not a regular file"));
  const fs::path fifo = d.path / "fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(fifo, 1 << 20, "case file"); }),
             Catch::Contains("not a regular file")); // and it returned: no wait for a writer
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(d.path / "absent", 10, "closure set"); }),
             Catch::Contains("cannot open the closure set"));
}

TEST_CASE("a run's own files are read only when they are no link, in the same open", "[io][files]") {
  TempDir d;
  const fs::path target = d.path / "elsewhere.csv", link = d.path / "bed_profiles.csv";
  { std::ofstream(target) << "t_s,x_m,h_m\n"; }
  fs::create_symlink(target, link);
  // A user's input may be a link; a file propdune wrote into its output folder never is.
  CHECK(io::read_regular_file(link, 100, "bed profiles") == "t_s,x_m,h_m\n");
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(link, 100, "bed profiles", io::Links::refuse); }),
             Catch::Contains("bed_profiles.csv") && Catch::Contains("symbolic link"));
  CHECK(io::read_regular_file(target, 100, "bed profiles", io::Links::refuse) == "t_s,x_m,h_m\n");
  fs::remove(target); // a dangling link is a link too, not a missing file
  CHECK_THAT(error_message<InputError>([&] { io::read_regular_file(link, 100, "bed profiles", io::Links::refuse); }),
             Catch::Contains("symbolic link"));
}

TEST_CASE("printable escapes control bytes and keeps valid UTF-8", "[io][printable]") {
  CHECK(printable("plain name 1.4 mm") == "plain name 1.4 mm");
  CHECK(printable("red\x1b[31m") == "red\\x1b[31m");
  CHECK(printable(std::string("a\0b", 3)) == "a\\x00b");
  CHECK(printable("line\nnext\r") == "line\\x0anext\\x0d");
  CHECK(printable("\x7f") == "\\x7f");
  CHECK(printable("\xc2\x9b" "2J") == "\\xc2\\x9b2J"); // C1 CSI in UTF-8
  CHECK(printable("\xff\xfe") == "\\xff\\xfe");       // not UTF-8
  CHECK(printable("\xc3\xbc m\xc2\xb3 \xe6\x97\xa5") == "\xc3\xbc m\xc2\xb3 \xe6\x97\xa5"); // ü m³ 日
  CHECK(printable("\xe0\x80\xaf") == "\\xe0\\x80\\xaf"); // overlong '/'
  CHECK(printable("\xed\xa0\x80") == "\\xed\\xa0\\x80"); // UTF-16 surrogate
  CHECK(printable("\xe6\x97") == "\\xe6\\x97");           // truncated sequence
}

TEST_CASE("plotted profiles: bounded, ordered, first and last kept", "[io][plot]") {
  for (std::size_t n : {0u, 1u, 2u, 11u, 12u, 13u, 100u, 20001u}) {
    const auto k = io::plotted_profiles(n, 12);
    CHECK(k.size() == std::min<std::size_t>(n, 12));
    if (n == 0) continue;
    CHECK(k.front() == 0);
    CHECK(k.back() == n - 1);
    for (std::size_t i = 1; i < k.size(); ++i) CHECK(k[i] > k[i - 1]);
  }
}

TEST_CASE("gnuplot gets the labels as data: a hostile name runs nothing", "[io][plot]") {
  TempDir d;
  io::write_file_atomic(d.path / "t.gp", "set terminal svg\nset output ARG1\nset title ARG2 noenhanced\n"
                                         "plot x title ARG3 noenhanced\n");
  const std::string evil = "x`touch owned` \" ; system(\"touch owned2\") @ARG1 $0";
  const std::string msg = io::render_gnuplot(d.path, "t.gp", "t.svg", {evil, "k`touch owned3`"});
  CHECK_FALSE(fs::exists(d.path / "owned"));
  CHECK_FALSE(fs::exists(d.path / "owned2"));
  CHECK_FALSE(fs::exists(d.path / "owned3"));
  if (msg.find("not found") != std::string::npos) return; // no gnuplot on this machine: nothing more to see
  REQUIRE(msg.empty());
  const std::string svg = slurp(d.path / "t.svg");
  CHECK(svg.find("touch owned2") != std::string::npos); // the name is shown as text
  // A failing script leaves no plot and no temporary.
  io::write_file_atomic(d.path / "bad.gp", "set output ARG1\nthis is not gnuplot\n");
  CHECK_FALSE(io::render_gnuplot(d.path, "bad.gp", "bad.svg", {}).empty());
  CHECK_FALSE(fs::exists(d.path / "bad.svg"));
  // gnuplot exits 0 when its writes fail (a full disk cuts the SVG in the middle of a path): an SVG
  // without its closing tag is no plot. Here the script itself writes the cut file.
  io::write_file_atomic(d.path / "cut.gp", "set print ARG1\nprint \"<svg><path d='M 0 0 L 1\"\n");
  CHECK_THAT(io::render_gnuplot(d.path, "cut.gp", "cut.svg", {}), Catch::Contains("cut short"));
  CHECK_FALSE(fs::exists(d.path / "cut.svg"));
  io::write_file_atomic(d.path / "whole.gp", "set print ARG1\nprint \"<svg><path d='M 0 0 L 1'/></svg>\"\n");
  CHECK(io::render_gnuplot(d.path, "whole.gp", "whole.svg", {}).empty());
  CHECK(fs::exists(d.path / "whole.svg"));
  for (const auto& e : fs::directory_iterator(d.path))
    CHECK(e.path().filename().string().rfind(".propdune-tmp.", 0) != 0);
}

TEST_CASE("a link planted in place of a subfolder is removed, its target untouched", "[io][files]") {
  TempDir d;
  fs::create_directories(d.path / "victim");
  { std::ofstream(d.path / "victim" / "frame_00000.vtu") << "precious"; }
  fs::create_directories(d.path / "out");
  fs::create_directory_symlink("../victim", d.path / "out" / "vtk");
  io::make_subfolder(d.path / "out" / "vtk");
  CHECK_FALSE(fs::is_symlink(d.path / "out" / "vtk"));
  CHECK(fs::is_directory(d.path / "out" / "vtk"));
  io::write_file_atomic(d.path / "out" / "vtk" / "frame_00000.vtu", "<VTKFile/>");
  CHECK(slurp(d.path / "victim" / "frame_00000.vtu") == "precious");
  // An existing real subfolder keeps its files.
  io::make_subfolder(d.path / "out" / "vtk");
  CHECK(slurp(d.path / "out" / "vtk" / "frame_00000.vtu") == "<VTKFile/>");
}

TEST_CASE("a file's head and size are read without reading the rest", "[io][files]") {
  TempDir d;
  const fs::path f = d.path / "big.bin";
  { std::ofstream(f) << "HEADER01"; }
  fs::resize_file(f, std::uint64_t{1} << 32); // 4 GiB, sparse
  const auto h = io::read_regular_file_head(f, 8, "checkpoint");
  CHECK(h.bytes == "HEADER01");
  CHECK(h.size == (std::uint64_t{1} << 32));
  CHECK(io::memory_cap_bytes() > (std::size_t{1} << 20));
}

TEST_CASE("printable escapes bidirectional overrides", "[io][printable]") {
  CHECK(printable("abc\xe2\x80\xae" "def") == "abc\\u{202e}def"); // RIGHT-TO-LEFT OVERRIDE
  CHECK(printable("\xe2\x81\xa6x\xe2\x81\xa9") == "\\u{2066}x\\u{2069}");
  CHECK(printable("\xe2\x80\x94") == "\xe2\x80\x94"); // an em dash stays
}
