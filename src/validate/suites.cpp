// The suites of `propdune validate` (see suites.hpp): each runs its cases through the library
// and returns the quantities its reference files name, in SI. The builders are in suites_rom.cpp,
// suites_dem.cpp and suites_cfd_dem.cpp (suite_builders.hpp); this file is their registry.
#include "propdune/validate/suites.hpp"

#include "propdune/io/files.hpp"
#include "suite_builders.hpp"

namespace propdune::validate {
namespace fs = std::filesystem;
using namespace detail;

const std::vector<Suite>& suites() {
  static const std::vector<Suite> all = {table8_rom(),    chun2020_rom(), calibration_dem(),
                                         table5_repose(), slot_cfd_dem(), rom_vs_cfd_dem(),
                                         analytic_limits(), bedload_share()};
  return all;
}

const Suite* find_suite(std::string_view name) {
  for (const auto& s : suites())
    if (s.name == name) return &s;
  return nullptr;
}

const QuantityDecl* find_quantity(const Suite& suite, std::string_view quantity) {
  for (const auto& q : suite.quantities)
    if (q.name == quantity) return &q;
  return nullptr;
}

fs::path validation_dir() { return io::bundled_data_dir("validation", "PROPDUNE_VALIDATION"); }

} // namespace propdune::validate
