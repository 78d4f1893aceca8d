// Bad case files (tests/data/bad/*.toml): each is a complete-looking case with exactly one
// defect. Its first lines say what the error message must contain:
//   # expect: fragment | fragment | ...       read_case throws InputError naming every fragment
//   # expect-cli: fragment | ...              read_case accepts the file; the defect shows when the
//                                             CLI loads the closure set (closures::load_closure_set)
// The same headers are checked against the CLI's stderr by tests/cli/bad_cases.sh.
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"

#include <catch2/catch.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include <iterator>

namespace fs = std::filesystem;
using propdune::InputError;

namespace {

struct BadCase {
  fs::path path;
  bool cli_only = false;              // "# expect-cli:"
  std::vector<std::string> fragments; // from the header, split at " | "
};

std::string trim(std::string s) {
  const auto not_space = [](unsigned char ch) { return ch != ' ' && ch != '\t' && ch != '\r'; };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

std::vector<std::string> split_fragments(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t bar = text.find(" | ", begin);
    std::string f = trim(text.substr(begin, bar == std::string::npos ? std::string::npos : bar - begin));
    if (!f.empty()) out.push_back(std::move(f));
    if (bar == std::string::npos) break;
    begin = bar + 3;
  }
  return out;
}

/// Reads the "# expect:" / "# expect-cli:" header of one file (among its leading comment lines).
BadCase read_header(const fs::path& path) {
  BadCase bc{path, false, {}};
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) != 0) break; // header = the leading comment lines
    for (const std::string tag : {"# expect-cli:", "# expect:"}) {
      if (line.rfind(tag, 0) == 0) {
        bc.cli_only = tag == "# expect-cli:";
        bc.fragments = split_fragments(line.substr(tag.size()));
        return bc;
      }
    }
  }
  return bc;
}

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> out;
  const fs::path dir = fs::path(PROPDUNE_TEST_DATA) / "bad";
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") out.push_back(read_header(e.path()));
  std::sort(out.begin(), out.end(), [](const BadCase& a, const BadCase& b) { return a.path < b.path; });
  return out;
}

template <class F> std::string input_error_message(F&& f) {
  return propdune::testing::error_message<InputError>(std::forward<F>(f));
}

} // namespace

TEST_CASE("bad case files: every file has a header", "[bad_cases][io]") {
  const auto cases = bad_cases();
  CHECK(cases.size() >= 24);
  for (const auto& bc : cases) {
    INFO(bc.path.filename().string());
    CHECK_FALSE(bc.fragments.empty()); // a "# expect:" or "# expect-cli:" line with fragments
  }
}

TEST_CASE("bad case files: read_case throws InputError naming key, value and range", "[bad_cases][io]") {
  for (const auto& bc : bad_cases()) {
    const std::string name = bc.path.filename().string();
    DYNAMIC_SECTION(name) {
      if (bc.cli_only) {
        // The case itself is valid; its closure set is not: the same InputError the CLI prints.
        propdune::Case c;
        REQUIRE_NOTHROW(c = propdune::io::read_case(bc.path));
        const std::string msg =
            input_error_message([&] { (void)propdune::closures::load_closure_set(c.numerics.closure_set); });
        INFO("message: " << msg);
        for (const auto& f : bc.fragments) CHECK_THAT(msg, Catch::Contains(f));
      } else {
        const std::string msg = input_error_message([&] { (void)propdune::io::read_case(bc.path); });
        INFO("message: " << msg);
        REQUIRE_FALSE(msg.empty());
        CHECK_THAT(msg, Catch::Contains(bc.path.string())); // names the file
        for (const auto& f : bc.fragments) CHECK_THAT(msg, Catch::Contains(f));
      }
    }
  }
}

// ---- item 11: case files are regular files of at most 1 MiB -------------------------------------

namespace {
fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("propdune-test-" + std::to_string(::getpid()) + "-" + name);
}
std::string valid_case_text() {
  return R"([slot]
length = "0.5 m"
height = "0.05 m"
aperture = "6 mm"
well = "vertical"

[proppant]
density = "3223 kg/m3"
diameter = "1.4 mm"

[[schedule]]
duration = "2 s"
inlet_velocity = "0.3 m/s"
concentration = "20 % sand ratio"
)";
}
} // namespace

TEST_CASE("bad case files: a device, a FIFO, a folder or a huge file is refused", "[bad_cases][io]") {
  CHECK_THAT(input_error_message([] { (void)propdune::io::read_case("/dev/zero"); }),
             Catch::Contains("/dev/zero") && Catch::Contains("not a regular file"));
  CHECK_THAT(input_error_message([] { (void)propdune::io::read_case(PROPDUNE_TEST_DATA); }),
             Catch::Contains("case file"));
  const fs::path fifo = temp_path("fifo.toml");
  fs::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THAT(input_error_message([&] { (void)propdune::io::read_case(fifo); }),
             Catch::Contains("not a regular file")); // returns at once: no writer is waited for
  fs::remove(fifo);
  const fs::path big = temp_path("big.toml");
  {
    std::ofstream out(big);
    out << valid_case_text();
    out << "# " << std::string(std::size_t{1} << 20, 'x') << "\n";
  }
  CHECK_THAT(input_error_message([&] { (void)propdune::io::read_case(big); }),
             Catch::Contains("bytes") && Catch::Contains("allowed up to 1048576"));
  fs::remove(big);
}

TEST_CASE("bad case files: numerics.closures paths resolve from the case file's folder", "[bad_cases][io]") {
  const fs::path dir = temp_path("closures-dir");
  fs::create_directories(dir / "sets");
  fs::copy_file(propdune::closures::closures_dir() / "default.toml", dir / "sets" / "mine.toml",
                fs::copy_options::overwrite_existing);
  std::ofstream(dir / "case.toml") << valid_case_text() << "\n[numerics]\nclosures = \"sets/mine.toml\"\n";
  const auto c = propdune::io::read_case(dir / "case.toml");
  CHECK(fs::path(c.numerics.closure_set) == dir / "sets" / "mine.toml");
  CHECK(propdune::closures::load_closure_set(c.numerics.closure_set).name == "default");
  // A closure set is read like a case file: regular files only.
  CHECK_THAT(input_error_message([] { (void)propdune::closures::load_closure_set("/dev/null/x.toml"); }),
             Catch::Contains("x.toml"));
  CHECK_THAT(input_error_message([] { (void)propdune::closures::load_closure_set("../etc/passwd"); }),
             Catch::Contains("not a closure-set name"));
  fs::remove_all(dir);
}

TEST_CASE("bad case files: derived values are echoed as derived and are never 0 sentinels", "[bad_cases][io]") {
  const auto c = propdune::io::read_case_string(valid_case_text() + "\n[cfd]\n", "derived.toml");
  const auto source_of = [&](std::string_view key) {
    for (const auto& p : c.resolved)
      if (p.key == key) return std::string(propdune::source_name(p.source));
    return std::string("absent");
  };
  CHECK(c.cfd.end_time == Approx(2.0));
  CHECK(c.cfd.profile_bin == Approx(2 * c.proppant.sizes.mass_mean()));
  CHECK(c.cfd.dem_time_step > 0);
  for (const char* k : {"cfd.end_time", "cfd.profile_bin", "cfd.dem_time_step", "dem.wall_young_modulus",
                        "dem.output_interval", "dem.checkpoint_interval", "schedule[1].rate", "proppant.bulk_density",
                        "contacts.pw_restitution", "numerics.output_interval", "case.name"}) {
    INFO(k);
    CHECK(source_of(k) == "derived");
  }
}

TEST_CASE("bad case files: a DEM experiment's defaults fit a large grain (dem bounce with 10 mm)", "[bad_cases][io]") {
  const std::string text = "[proppant]\ndensity = \"2650 kg/m3\"\ndiameter = \"10 mm\"\n";
  propdune::Case c;
  REQUIRE_NOTHROW(c = propdune::io::read_case_string(text, "big-grain.toml", propdune::io::CaseUse::dem));
  CHECK(c.repose.cell_depth >= 2 * 0.01);
  CHECK(c.repose.column_width >= 3 * 0.01);
  CHECK(c.repose.cell_length >= 2 * c.repose.column_width);
  // Given values are still checked against the grain.
  CHECK_THAT(input_error_message([&] {
               (void)propdune::io::read_case_string(text + "[repose]\ncell_depth = \"4 mm\"\n", "big-grain.toml",
                                                    propdune::io::CaseUse::dem);
             }),
             Catch::Contains("repose.cell_depth"));
}

TEST_CASE("bad case files: bounds are exact to a relative 1e-9 of each bound", "[bad_cases][io]") {
  // "10 um" parses to 1.0000000000000001e-05 m: still the minimum diameter.
  std::string text = valid_case_text();
  text.replace(text.find("1.4 mm"), 6, "10 um");
  text.replace(text.find("0.05 m"), 6, "0.01 m");
  text.replace(text.find("6 mm"), 4, "1 mm");
  CHECK_NOTHROW(propdune::io::read_case_string(text, "ten-um.toml"));
  for (const char* bad : {"duration = \"0 s\"", "duration = \"-0.009 s\"", "duration = \"0.999e-6 s\""}) {
    std::string t = valid_case_text();
    t.replace(t.find("duration = \"2 s\""), 16, bad);
    INFO(bad);
    CHECK_THAT(input_error_message([&] { (void)propdune::io::read_case_string(t, "dur.toml"); }),
               Catch::Contains("schedule[1].duration"));
  }
}

// ---- fuzz regressions: every input the case fuzzer crashed on is an InputError or a case -------------

TEST_CASE("bad case files: fuzz regressions read without a crash", "[bad_cases][io][fuzz]") {
  const fs::path dir = fs::path(PROPDUNE_TEST_DATA) / ".." / ".." / "fuzz" / "regressions" / "fuzz_case";
  if (!fs::is_directory(dir)) return;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (auto use : {propdune::io::CaseUse::rom, propdune::io::CaseUse::dem}) {
      INFO(e.path().filename().string());
      try {
        const auto c = propdune::io::read_case_string(bytes, "fuzz.toml", use);
        try {
          (void)propdune::closures::load_closure_set(c.numerics.closure_set);
        } catch (const InputError&) {
        }
      } catch (const InputError&) {
      }
    }
  }
}

TEST_CASE("bad case files: the profile guard counts the profile of every stage end", "[bad_cases][io]") {
  // 1001 stages of 1 s with one interval profile: the stage ends alone write 1001 profiles of
  // 20000 cells, 2.0e7 values with t = 0 and the end: over the cap, refused before the run.
  std::string text = "[slot]\nlength = \"1 m\"\nheight = \"0.05 m\"\naperture = \"6 mm\"\nwell = \"vertical\"\n"
                     "[proppant]\ndensity = \"2650 kg/m3\"\ndiameter = \"0.5 mm\"\n"
                     "[numerics]\ncells = 20000\noutput_interval = \"1001 s\"\n";
  for (int i = 0; i < 1001; ++i) text += "[[schedule]]\nduration = \"1 s\"\nrate = \"1e-4 m3/s\"\nconcentration = 0.05\n";
  const auto msg =
      propdune::testing::error_message<InputError>([&] { (void)propdune::io::read_case_string(text, "stages.toml"); });
  CHECK_THAT(msg, Catch::Contains("numerics.output_interval") && Catch::Contains("stage end") &&
                      Catch::Contains("2e7"));
  // With 500 stages the same file passes: the guard is not a stage limit.
  std::string ok = text.substr(0, text.find("[[schedule]]"));
  ok.replace(ok.find("1001 s"), 6, "500 s");
  for (int i = 0; i < 500; ++i) ok += "[[schedule]]\nduration = \"1 s\"\nrate = \"1e-4 m3/s\"\nconcentration = 0.05\n";
  CHECK_NOTHROW(propdune::io::read_case_string(ok, "stages.toml"));
}
