#pragma once
// The suites of `propdune validate`, one builder each (suites.hpp; their registry is suites.cpp),
// grouped by the level they run: suites_rom.cpp (the ROM and the analytic limits),
// suites_dem.cpp (the DEM calibration tests), suites_cfd_dem.cpp (the slot CFD-DEM). Private to
// the module.
#include <string>
#include <vector>

#include "propdune/core/units.hpp"
#include "propdune/validate/suites.hpp"

namespace propdune::validate::detail {

inline constexpr double deg = units::degree;

inline void say(const SuiteContext& ctx, const std::string& line) {
  if (ctx.log) ctx.log(line);
}

inline std::vector<double> scaled(std::vector<double> v, double f) {
  for (auto& x : v) x *= f;
  return v;
}

Suite table8_rom();
Suite chun2020_rom();
Suite analytic_limits();
Suite bedload_share();
Suite calibration_dem();
Suite table5_repose();
Suite slot_cfd_dem();
Suite rom_vs_cfd_dem();

} // namespace propdune::validate::detail
