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
