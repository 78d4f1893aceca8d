// Proppant size: Eq. 6 of the seed, the seed's Tables 2-3 sieve groups, mesh designations.
// Expected values are hand calculations written out beside each check.
#include "propdune/core/error.hpp"
#include "propdune/core/proppant_size.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

using namespace propdune;
using Catch::Contains;

namespace {
constexpr double mm = 1e-3;
constexpr double um = 1e-6;

// Seed Table 2 (sieve openings, um; group 4 is ">710", closed here by the 20-mesh sieve, 850 um)
// with the mass fractions of Table 3.
std::vector<SieveGroup> seed_groups() {
  return {{425 * um, 500 * um, 0.10},
          {500 * um, 600 * um, 0.32},
          {600 * um, 710 * um, 0.38},
          {710 * um, 850 * um, 0.20}};
}
} // namespace

TEST_CASE("Eq. 6 works in mm: d_a = 0.9525 d_s + 0.1253", "[proppant]") {
  CHECK(eq6_actual_diameter(0.4625 * mm) == Approx((0.9525 * 0.4625 + 0.1253) * mm).epsilon(1e-13));
  CHECK(eq6_actual_diameter(0.4625 * mm) == Approx(0.56583125 * mm).epsilon(1e-12));
  CHECK(eq6_actual_diameter(1.0 * mm) == Approx(1.0778 * mm).epsilon(1e-13));
  CHECK_THROWS_AS(eq6_actual_diameter(0.0), InputError);
  CHECK_THROWS_AS(eq6_actual_diameter(-1e-3), InputError);
  CHECK_THROWS_AS(eq6_actual_diameter(std::nan("")), InputError);
}

TEST_CASE("seed Tables 2-3 sieve groups with Eq. 6", "[proppant]") {
  const auto dist = from_sieve_groups(seed_groups(), SieveCorrection::paper_eq6);
  REQUIRE(dist.diameter.size() == 4);
  REQUIRE(dist.mass_fraction.size() == 4);
  const double sum = std::accumulate(dist.mass_fraction.begin(), dist.mass_fraction.end(), 0.0);
  CHECK(sum == Approx(1.0).epsilon(1e-15));

  // Sieve diameters are the mid-openings 462.5, 550, 655, 780 um; Eq. 6 in mm gives:
  const double d[] = {0.9525 * 0.4625 + 0.1253, // 0.56583125 mm
                      0.9525 * 0.550 + 0.1253,  // 0.649175
                      0.9525 * 0.655 + 0.1253,  // 0.7491875
                      0.9525 * 0.780 + 0.1253}; // 0.86825
  const double w[] = {0.10, 0.32, 0.38, 0.20};
  for (int i = 0; i < 4; ++i) {
    CHECK(dist.diameter[i] == Approx(d[i] * mm).epsilon(1e-12));
    CHECK(dist.mass_fraction[i] == Approx(w[i]).epsilon(1e-15));
  }
  // d32 = 1 / sum(w/d) = 1 / (0.176729 + 0.492933 + 0.507216 + 0.230348) = 0.710616 mm
  const double d32 = 1.0 / (w[0] / d[0] + w[1] / d[1] + w[2] / d[2] + w[3] / d[3]);
  CHECK(dist.sauter_mean() == Approx(d32 * mm).epsilon(1e-12));
  // The Sauter mean by its definition, 6 V / S of the grains: one kilogram of this sand (density
  // 2650 kg/m3) holds w_i / (rho pi d_i^3 / 6) grains of class i; their volume over their surface.
  double V = 0, S = 0;
  for (int i = 0; i < 4; ++i) {
    const double di = dist.diameter[i], count = w[i] / (2650 * std::numbers::pi * di * di * di / 6);
    V += count * std::numbers::pi * di * di * di / 6;
    S += count * std::numbers::pi * di * di;
  }
  CHECK(V == Approx(1.0 / 2650).epsilon(1e-14));
  CHECK(dist.sauter_mean() == Approx(6 * V / S).epsilon(1e-12));
  // mass mean = sum(w d) = 0.722660 mm
  CHECK(dist.mass_mean() == Approx(0.722660375 * mm).epsilon(1e-12));
  // d50: mid-mass cumulative points F = 0.05, 0.26, 0.61, 0.90; 0.5 lies between classes 2
  // and 3: d50 = d2 + (0.5 - 0.26)/(0.61 - 0.26) (d3 - d2) = 0.717755 mm.
  CHECK(dist.mass_median() == Approx((d[1] + (0.24 / 0.35) * (d[2] - d[1])) * mm).epsilon(1e-12));
  CHECK(dist.mass_median() == Approx(0.717755 * mm).epsilon(1e-6));
  // The Sauter mean is weighted to the fine end: d32 < mass mean.
  CHECK(dist.sauter_mean() < dist.mass_mean());
}

TEST_CASE("sieve groups without correction use the mid-openings", "[proppant]") {
  const auto dist = from_sieve_groups(seed_groups(), SieveCorrection::none);
  CHECK(dist.diameter[0] == Approx(462.5 * um).epsilon(1e-14));
  CHECK(dist.diameter[1] == Approx(550.0 * um).epsilon(1e-14));
  CHECK(dist.diameter[2] == Approx(655.0 * um).epsilon(1e-14));
  CHECK(dist.diameter[3] == Approx(780.0 * um).epsilon(1e-14));
}

TEST_CASE("sieve group validation", "[proppant][errors]") {
  auto groups = seed_groups();
  groups[3].mass_fraction = 0.19; // sums to 0.99
  CHECK_THROWS_WITH(from_sieve_groups(groups, SieveCorrection::paper_eq6),
                    Contains("sum to 0.99") && Contains("not 1"));
  groups[3].mass_fraction = 20.0; // percent by mistake
  CHECK_THROWS_WITH(from_sieve_groups(groups, SieveCorrection::none),
                    Contains("group 4") && Contains("outside [0, 1]"));
  groups = seed_groups();
  groups[1].mass_fraction = -0.32;
  CHECK_THROWS_AS(from_sieve_groups(groups, SieveCorrection::none), InputError);
  groups = seed_groups();
  std::swap(groups[2].lower, groups[2].upper);
  CHECK_THROWS_WITH(from_sieve_groups(groups, SieveCorrection::none),
                    Contains("group 3") && Contains("710 um") && Contains("below the upper"));
  groups = seed_groups();
  groups[0].upper = groups[0].lower;
  CHECK_THROWS_AS(from_sieve_groups(groups, SieveCorrection::none), InputError);
  CHECK_THROWS_AS(from_sieve_groups({}, SieveCorrection::none), InputError);

  // Within the 1e-3 tolerance the fractions are accepted and renormalised to sum exactly 1.
  groups = seed_groups();
  groups[3].mass_fraction = 0.2005;
  const auto dist = from_sieve_groups(groups, SieveCorrection::none);
  CHECK(dist.mass_fraction[3] == Approx(0.2005 / 1.0005).epsilon(1e-14));
}

TEST_CASE("monodisperse and hand-built distributions", "[proppant]") {
  const auto one = monodisperse(0.6 * mm);
  CHECK(one.sauter_mean() == Approx(0.6 * mm));
  CHECK(one.mass_mean() == Approx(0.6 * mm));
  CHECK(one.mass_median() == Approx(0.6 * mm));
  CHECK_THROWS_AS(monodisperse(0.0), InputError);

  // Two equal-mass classes of 1 and 2 mm: d50 = 1.5 mm, d32 = 1/(0.5/1 + 0.5/2) = 4/3 mm;
  // the input order does not matter.
  SizeDistribution two{{2 * mm, 1 * mm}, {0.5, 0.5}};
  CHECK(two.mass_median() == Approx(1.5 * mm).epsilon(1e-14));
  CHECK(two.sauter_mean() == Approx(4.0 / 3.0 * mm).epsilon(1e-14));
  CHECK(two.mass_mean() == Approx(1.5 * mm).epsilon(1e-14));

  // A class with no mass does not move the median.
  SizeDistribution with_empty{{1 * mm, 5 * mm, 2 * mm}, {0.5, 0.0, 0.5}};
  CHECK(with_empty.mass_median() == Approx(1.5 * mm).epsilon(1e-14));

  SizeDistribution mismatched{{1 * mm, 2 * mm}, {1.0}};
  CHECK_THROWS_AS(mismatched.sauter_mean(), InputError);
  SizeDistribution not_one{{1 * mm, 2 * mm}, {0.5, 0.4}};
  CHECK_THROWS_WITH(not_one.mass_median(), Contains("sum to 0.9"));
  SizeDistribution zero_d{{0.0}, {1.0}};
  CHECK_THROWS_AS(zero_d.mass_mean(), InputError);
  SizeDistribution empty{};
  CHECK_THROWS_AS(empty.sauter_mean(), InputError);
}

TEST_CASE("mesh designations (ASTM E11 openings)", "[proppant][mesh]") {
  const auto m2040 = mesh_range("20/40");
  CHECK(m2040.lower == Approx(0.425 * mm).epsilon(1e-14));
  CHECK(m2040.upper == Approx(0.850 * mm).epsilon(1e-14));
  CHECK(m2040.median() == Approx(std::sqrt(0.85 * 0.425) * mm).epsilon(1e-14)); // 0.601 mm

  for (const char* spelling : {"20-40", "20/40 mesh", "20/40 Mesh", " 20 / 40 ",
                               "20\xE2\x80\x93"
                               "40",
                               "20-40-mesh"}) {
    INFO(spelling);
    const auto m = mesh_range(spelling);
    CHECK(m.lower == m2040.lower);
    CHECK(m.upper == m2040.upper);
  }
  CHECK(mesh_range("12/20").upper == Approx(1.70 * mm).epsilon(1e-14));
  CHECK(mesh_range("12/20").lower == Approx(0.850 * mm).epsilon(1e-14));
  CHECK(mesh_range("16/30").upper == Approx(1.18 * mm).epsilon(1e-14));
  CHECK(mesh_range("16/30").lower == Approx(0.600 * mm).epsilon(1e-14));
  CHECK(mesh_range("30/50").upper == Approx(0.600 * mm).epsilon(1e-14));
  CHECK(mesh_range("30/50").lower == Approx(0.300 * mm).epsilon(1e-14));
  CHECK(mesh_range("40/70").upper == Approx(0.425 * mm).epsilon(1e-14));
  CHECK(mesh_range("40/70").lower == Approx(0.212 * mm).epsilon(1e-14));
  for (const char* hundred : {"100", "100 mesh", "70/140"}) {
    INFO(hundred);
    CHECK(mesh_range(hundred).upper == Approx(0.212 * mm).epsilon(1e-14));
    CHECK(mesh_range(hundred).lower == Approx(0.106 * mm).epsilon(1e-14));
  }
  for (const auto& name : known_meshes()) {
    INFO(name);
    const auto m = mesh_range(name);
    CHECK(m.lower < m.upper);
    CHECK(m.lower < m.median());
    CHECK(m.median() < m.upper);
  }
  CHECK_THROWS_WITH(mesh_range("25/45"), Contains("'25/45'") && Contains("20/40") &&
                                             Contains("40/70") && Contains("100"));
  CHECK_THROWS_AS(mesh_range(""), InputError);
}
