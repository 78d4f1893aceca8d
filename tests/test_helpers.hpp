#pragma once
// Helpers shared by the Catch2 tests.
#include <exception>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <system_error>
#include <typeinfo>
#include <vector>

#include <unistd.h>

#include <catch2/catch.hpp>

namespace propdune::testing {

/// The message of the exception of type E that `f` throws; fails the test when `f` throws
/// nothing or another type.
template <class E, class F> std::string error_message(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL_CHECK("threw a " << typeid(e).name() << " instead: " << e.what());
    return {};
  }
  FAIL_CHECK("no exception: the defect was not detected");
  return {};
}

/// The numeric rows of one of the seed's tables in validation/seed/ (CSV; '#' comment lines and
/// the header row, which starts with "case", skipped). An empty result when the file is missing.
inline std::vector<std::vector<double>> seed_table_rows(const std::string& file) {
  std::ifstream in(std::string(PROPDUNE_SOURCE_DIR) + "/validation/seed/" + file);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("case", 0) == 0) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    rows.push_back(v);
  }
  return rows;
}

/// A fresh folder under the temporary directory, unique to this process and object (pid and a
/// random draw: parallel test runs of several checkouts never share one), removed at the end.
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& tag = "scratch") {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("propdune-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

/// The seed's slurry as case-file tables: [fluid] slickwater, [proppant] Table 7 (1.4 mm,
/// 3223 kg/m^3, packing 0.6) and [contacts] Table 8 case 1 (its pp mu_s as given).
inline std::string seed_slurry_toml(const std::string& pp_static_friction = "0.6") {
  return R"(
[fluid]
density = "1000 kg/m3"
viscosity = "1 mPa.s"
[proppant]
density = "3223 kg/m3"
diameter = "1.4 mm"
packing_fraction = 0.6
[contacts]
pp_restitution = 0.21
pp_static_friction = )" + pp_static_friction + R"(
pp_rolling_friction = 0.05
pw_restitution = 0.24
pw_static_friction = 0.19
pw_rolling_friction = 0.005
)";
}

} // namespace propdune::testing
