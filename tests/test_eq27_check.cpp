// The Eq. 27 check (calib/eq27_check.hpp) recovers the exponents of synthetic cells: Eq. 27's own
// u*^4 F(mu) with noise, and a u*^3 law without friction dependence.
#include "propdune/calib/eq27_check.hpp"
#include "propdune/calib/closure_fit.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/proppant_size.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>

#include "rom_fixtures.hpp"

using namespace propdune;

namespace {

struct Synthetic {
  std::vector<Case> cases;
  std::vector<calib::BedloadResult> runs;
  std::vector<std::string> ids;
};

/// Cells at u* 0.05..0.15 m/s (times u_scale) and three (mu_s, mu_r) pairs, q = law(u*, case) x
/// (1 + 3 % noise), of the seed's grain or, with `grain`, another one (diameter m, density kg/m^3).
template <class Law>
Synthetic synthetic(const closures::ClosureSet& set, Law law, unsigned seed, double u_scale = 1.0,
                    std::pair<double, double> grain = {0.0, 0.0}) {
  Synthetic s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.03);
  Case base = test::load_case("validation/table8-case1.toml");
  if (grain.first > 0) {
    base.proppant.sizes = monodisperse(grain.first);
    base.proppant.density = grain.second;
  }
  for (auto [mu_s, mu_r] : {std::pair{0.3, 0.005}, std::pair{0.6, 0.05}, std::pair{0.8, 0.1}})
    for (double u : {0.05 * u_scale, 0.07 * u_scale, 0.09 * u_scale, 0.11 * u_scale, 0.13 * u_scale, 0.15 * u_scale}) {
      Case c = base;
      c.contacts.pp_static_friction = mu_s;
      c.contacts.pp_rolling_friction = mu_r;
      calib::BedloadResult r;
      r.u_star = u;
      r.grain_diameter = c.proppant.diameter();
      r.density_ratio = c.proppant.density / c.fluid.density;
      r.flux = law(u, c, set) * (1 + noise(rng));
      r.flux_stderr = 0.03 * r.flux;
      r.flux_star = 1.0; // transporting, over an open gap
      r.gap = 5 * r.grain_diameter;
      s.ids.push_back(std::to_string(s.ids.size()));
      s.cases.push_back(c);
      s.runs.push_back(r);
    }
  return s;
}

} // namespace

TEST_CASE("Eq. 27 check: Eq. 27's own flux gives n = 4 and m = 1 within their errors", "[eq27]") {
  const auto set = closures::load_closure_set("default");
  const auto s = synthetic(set, [](double u, const Case& c, const closures::ClosureSet& cs) {
    return closures::creep_flux(u, cs.creep_params(c));
  }, 7);
  const auto e = calib::check_eq27(s.cases, s.runs, s.ids, set);
  INFO("n = " << e.exponent << " +- " << e.exponent_stderr << ", m = " << e.friction_power << " +- "
              << e.friction_power_stderr);
  CHECK(e.fitted == 18);
  CHECK(e.friction_varied);
  CHECK(std::abs(e.exponent - 4) < 3 * e.exponent_stderr);
  CHECK(std::abs(e.friction_power - 1) < 3 * e.friction_power_stderr);
  CHECK(e.exponent_stderr < 0.1);
  CHECK(e.median_ratio == Approx(1).epsilon(0.05));
}

TEST_CASE("Eq. 27 check: a u*^3 law with no friction dependence is told apart", "[eq27]") {
  const auto set = closures::load_closure_set("default");
  const auto s = synthetic(set, [](double u, const Case&, const closures::ClosureSet&) { return 0.5 * u * u * u; }, 11);
  const auto e = calib::check_eq27(s.cases, s.runs, s.ids, set);
  CHECK(std::abs(e.exponent - 3) < 3 * e.exponent_stderr);
  CHECK(std::abs(e.exponent - 4) > 10 * e.exponent_stderr);
  CHECK(std::abs(e.friction_power) < 3 * e.friction_power_stderr);
}

TEST_CASE("Eq. 27 check: runs of two grains enter one fit through the law's grain factor", "[eq27]") {
  // The sand's cells sit at lower u* (its threshold is lower): were the law's d^-1/2 and 1/rho_w^2
  // not divided out, the grain's factor ((2223/1650)^2 sqrt 2 = 2.57x) would load on the u*
  // exponent. The set's K_c is 3, not 1, so the fitted prefactor must come out as ln 3.
  auto set = closures::load_closure_set("default");
  calib::set_coefficient(set, calib::kFitCreepK, 3.0);
  const auto law = [](double u, const Case& c, const closures::ClosureSet& cs) {
    return closures::creep_flux(u, cs.creep_params(c));
  };
  auto s = synthetic(set, law, 5);
  const auto sand = synthetic(set, law, 9, 0.5, {0.7e-3, 2650.0});
  s.cases.insert(s.cases.end(), sand.cases.begin(), sand.cases.end());
  s.runs.insert(s.runs.end(), sand.runs.begin(), sand.runs.end());
  for (const auto& id : sand.ids) s.ids.push_back("sand-" + id);
  const auto e = calib::check_eq27(s.cases, s.runs, s.ids, set);
  INFO("n = " << e.exponent << " +- " << e.exponent_stderr << ", ln A = " << e.log_prefactor);
  CHECK(e.fitted == 36);
  CHECK(std::abs(e.exponent - 4) < 3 * e.exponent_stderr);
  CHECK(std::abs(e.friction_power - 1) < 3 * e.friction_power_stderr);
  REQUIRE(set.creep_params(s.cases[0]).K_c == 3.0);
  CHECK(std::abs(e.log_prefactor - std::log(3.0)) < 0.05); // A = K_c
  CHECK(e.rms_log_residual < 0.05); // one law through both grains: the noise alone
}

TEST_CASE("Eq. 27 check: a run whose grain factor is not defined is named, not fitted as NaN", "[eq27]") {
  const auto set = closures::load_closure_set("default");
  const auto law = [](double u, const Case&, const closures::ClosureSet&) { return 0.5 * u * u * u; };
  auto s = synthetic(set, law, 3);
  s.cases[4].proppant.density = 900; // lighter than the fluid: no submerged weight for Eq. 27's layer
  CHECK_THROWS_WITH(calib::check_eq27(s.cases, s.runs, s.ids, set),
                    Catch::Contains("run 4") && Catch::Contains("grain and fluid factor"));
}
