// Closure sets: loading, validation, and the repose law recovered from seed Table 5.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <unistd.h>
#include <fstream>
#include <numbers>
#include <sstream>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "rom_fixtures.hpp"
#include "test_helpers.hpp"

using namespace propdune;

TEST_CASE("the default repose law is the least-squares fit of seed Table 5", "[closures][paper]") {
  std::vector<double> ms, mr, ang;
  for (const auto& v : propdune::testing::seed_table_rows("table5_repose_sweep.csv")) {
    REQUIRE(v.size() >= 4);
    ms.push_back(v[1]), mr.push_back(v[2]), ang.push_back(v[3]);
  }
  REQUIRE(ang.size() == 12);
  const auto fit = closures::fit_repose(ms, mr, ang);
  const auto set = closures::load_closure_set("default");
  CHECK(set.repose_a0 == Approx(fit.a0).margin(1e-3));
  CHECK(set.repose_a1 == Approx(fit.a1).margin(1e-3));
  CHECK(set.repose_a2 == Approx(fit.a2).margin(1e-3));
  CHECK(fit.rms_deg < 0.2);
  // The law reproduces every DEM run within 0.3 deg, and the seed's best pair (0.6, 0.05).
  for (std::size_t i = 0; i < ang.size(); ++i) {
    Contacts k{0.21, ms[i], mr[i], 0.24, 0.19, 0.005};
    CHECK(set.repose_angle(k) * 180 / std::numbers::pi == Approx(ang[i]).margin(0.3));
  }
  Contacts best{0.21, 0.6, 0.05, 0.24, 0.19, 0.005};
  CHECK(set.repose_angle(best) * 180 / std::numbers::pi == Approx(24.22).margin(0.3));
  // A law that puts the case's contacts outside 5 .. 60 deg is refused by name, not clamped unseen
  // (a0_deg = -90 is a legal key value: the law gives -76.6 deg for the seed's best pair).
  auto bent = set;
  bent.repose_a0 = -90;
  CHECK_THROWS_WITH(bent.repose_angle(best), Catch::Contains("repose law") && Catch::Contains("-76.6") &&
                                                 Catch::Contains("pp_static_friction = 0.6") &&
                                                 Catch::Contains("5 .. 60 deg"));
  bent.repose_a0 = 90;
  CHECK_THROWS_AS(bent.repose_angle(best), InputError);
}

TEST_CASE("closure sets: listing, unknown names, bad values", "[closures]") {
  const auto names = closures::available_closure_sets();
  CHECK(std::find(names.begin(), names.end(), "default") != names.end());
  CHECK(std::find(names.begin(), names.end(), "paper") != names.end());
  REQUIRE_THROWS_WITH(closures::load_closure_set("nope"),
                      Catch::Contains("unknown closure set 'nope'") && Catch::Contains("default"));
  const std::string bad =
      (std::filesystem::temp_directory_path() / ("propdune-test-bad-set-" + std::to_string(::getpid()) + ".toml")).string();
  std::string text = test::read_text(closures::closures_dir() / "default.toml");
  const auto pos = text.find("K = 8.0");
  REQUIRE(pos != std::string::npos);
  text.replace(pos, 7, "K = -8.0");
  std::ofstream(bad) << text;
  REQUIRE_THROWS_WITH(closures::load_closure_set(bad),
                      Catch::Contains("saltation.K") && Catch::Contains("-8") && Catch::Contains("0 .. 100"));
  std::filesystem::remove(bad);
}

TEST_CASE("closure sets: keys are declared, documented and read by the case file's reader", "[closures]") {
  // Every declared key is in the reference; unknown keys, control characters and missing keys are refused.
  const std::string md = closures::case_file_reference_markdown();
  for (const auto& t : closures::closure_set_spec())
    for (const auto& p : t.params) {
      INFO(std::string(t.name) + "." + std::string(p.key));
      CHECK_THAT(md, Catch::Contains("`" + std::string(p.key) + "`"));
    }
  CHECK_THAT(md, Catch::Contains("## [creep]"));
  const auto dir = std::filesystem::temp_directory_path() / ("propdune-test-sets-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = test::read_text(closures::closures_dir() / "default.toml");
  const auto load_with = [&](const std::string& text) {
    std::ofstream(dir / "s.toml") << text;
    return closures::load_closure_set((dir / "s.toml").string());
  };
  CHECK(load_with(good).name == "default");
  std::string typo = good;
  typo.replace(typo.find("K = 8.0"), 7, "Kk = 8.0");
  CHECK_THROWS_WITH(load_with(typo), Catch::Contains("saltation.Kk") && Catch::Contains("did you mean 'K'"));
  std::string ctl = good;
  ctl.replace(ctl.find("name = \"default\""), 16, "name = \"de\\u001bfault\"");
  CHECK_THROWS_WITH(load_with(ctl), Catch::Contains("set.name") && Catch::Contains("control character"));
  std::string missing = good;
  missing.erase(missing.find("availability_diameters"), std::string("availability_diameters = 4.0").size());
  CHECK_THROWS_WITH(load_with(missing), Catch::Contains("bed.availability_diameters") &&
                                            Catch::Contains("missing required key"));
  std::filesystem::remove_all(dir);
}
