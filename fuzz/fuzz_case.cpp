// libFuzzer target: the case-file parser. The bytes are read as a case for each use (ROM, DEM),
// and the closure set the case names is loaded when it parses. Only InputError may come out: a
// crash, a sanitizer report, any other exception, a hang or an unbounded allocation is a bug.
// Seeds: fuzz/corpus/fuzz_case/ (the examples, the validation cases and tests/data/bad); crashes
// found are kept in fuzz/regressions/fuzz_case/ and replayed by tests/test_bad_cases.cpp.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (auto use : {propdune::io::CaseUse::rom, propdune::io::CaseUse::dem}) {
    try {
      const propdune::Case c = propdune::io::read_case_string(text, "fuzz.toml", use);
      try {
        (void)propdune::closures::load_closure_set(c.numerics.closure_set);
      } catch (const propdune::InputError&) {
      }
    } catch (const propdune::InputError&) {
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fuzz_case: unexpected exception: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}
