// Tests of the closure laws (src/closures/laws.cpp). Each check asserts a property that breaks if
// the law is miscoded: a published value, a hand-computed value, a limit, a monotonicity or
// continuity property. Tolerances are stated with each check.
#include <catch2/catch.hpp>

#include "propdune/closures/laws.hpp"
#include "propdune/core/error.hpp"

#include "test_helpers.hpp"

#include <array>
#include <cmath>
#include <initializer_list>
#include <numbers>

using namespace propdune::closures;

namespace {

double rel_err(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

constexpr std::array<DragCurve, 3> kCurves{DragCurve::schiller_naumann, DragCurve::brown_lawler,
                                           DragCurve::clift_grace_weber};

// Water and the seed's 1.4 mm ceramic proppant.
constexpr double kRhoF = 1000.0;
constexpr double kMu = 1e-3;
constexpr double kNu = kMu / kRhoF;
constexpr double kG = 9.81;
constexpr double kRhoS = 3223.0;
constexpr double kD = 1.4e-3;

} // namespace

// ---- softplus -----------------------------------------------------------------------------

TEST_CASE("softplus: limits, overflow safety and positivity", "[closures][softplus]") {
  // softplus(0, w) = w ln 2 exactly (to rounding).
  for (double w : {1e-3, 0.01, 1.0, 7.5}) {
    CHECK(rel_err(softplus(0.0, w), w * std::log(2.0)) < 1e-14);
  }
  // -> max(x, 0) as w -> 0: |softplus - max(x,0)| <= w ln 2 for every x.
  for (double x : {-1.0, -1e-3, 0.0, 1e-3, 0.5, 2.0}) {
    const double w = 1e-9;
    CHECK(std::fabs(softplus(x, w) - std::max(x, 0.0)) <= w * std::log(2.0) * (1.0 + 1e-12));
  }
  CHECK(softplus(0.3, 0.0) == 0.3);  // w = 0 is the ramp itself
  CHECK(softplus(-0.3, 0.0) == 0.0);
  // No overflow at x/w = 1e4 (exp(1e4) would be inf): returns x.
  const double w = 0.01;
  CHECK(std::isfinite(softplus(1e4 * w, w)));
  CHECK(softplus(1e4 * w, w) == 1e4 * w);
  // Strictly positive and finite far on the negative side.
  CHECK(softplus(-1e4 * w, w) > 0.0);
  CHECK(std::isfinite(softplus(-1e4 * w, w)));
  CHECK(softplus(-1e6, 1.0) > 0.0);
  // x / w itself would overflow here; the law must not divide first.
  CHECK(softplus(1e308, 1e-300) == 1e308);
  CHECK(softplus(-1e308, 1e-300) >= 0.0);
  CHECK(std::isfinite(softplus(-1e308, 1e-300)));
  // Monotone increasing and continuous across the branch switches at x/w = -30 and 30.
  double prev = softplus(-40.0 * w, w);
  for (double t = -40.0; t <= 40.0; t += 0.01) {
    const double v = softplus(t * w, w);
    CHECK(v >= prev);
    prev = v;
  }
  CHECK(std::fabs(softplus(30.0 * w, w) - softplus(30.0 * w * (1 + 1e-12), w)) < 1e-12);
  CHECK(rel_err(softplus(-30.0 * w, w), softplus(-30.0 * w * (1 + 1e-12), w)) < 1e-10);
}

// ---- drag -----------------------------------------------------------------------------------

TEST_CASE("drag: Brown-Lawler and Schiller-Naumann follow the Clift standard curve",
          "[closures][drag]") {
  // Tolerance 5%: the spread of the two correlations about the standard curve at Re_p 1e2..5e2.
  for (double Re : {100.0, 200.0, 300.0, 500.0}) {
    const double cd_std = drag_coefficient(Re, DragCurve::clift_grace_weber);
    INFO("Re = " << Re << ", Clift C_D = " << cd_std);
    CHECK(rel_err(drag_coefficient(Re, DragCurve::brown_lawler), cd_std) < 0.05);
    CHECK(rel_err(drag_coefficient(Re, DragCurve::schiller_naumann), cd_std) < 0.05);
  }
}

TEST_CASE("drag: Stokes limit C_D Re / 24 -> 1", "[closures][drag]") {
  for (auto curve : kCurves) {
    // The first correction is 0.15 Re^0.687 (S-N), 0.150 Re^0.681 (B-L), 3 Re/16 (Clift):
    // below 1e-6 at Re = 1e-8, below 2e-3 at Re = 1e-3, and shrinking as Re -> 0.
    const auto dev = [curve](double Re) {
      return std::fabs(drag_coefficient(Re, curve) * Re / 24.0 - 1.0);
    };
    CHECK(dev(1e-8) < 1e-6);
    CHECK(dev(1e-3) < 2e-3);
    CHECK(dev(1e-8) < dev(1e-6));
    CHECK(dev(1e-6) < dev(1e-4));
    // Re <= 0 is clamped: huge but finite, no exception.
    CHECK(std::isfinite(drag_coefficient(0.0, curve)));
    CHECK(drag_coefficient(0.0, curve) > 0.0);
  }
}

TEST_CASE("drag: Clift-Grace-Weber pieces join and spot values", "[closures][drag]") {
  // A miscopied coefficient shows up as a step at a range boundary. Table 5.2 pieces join to
  // < 1% (largest +0.7% at Re = 20); the Oseen range (A) joins (B) to 1e-4.
  const auto cd = [](double Re) { return drag_coefficient(Re, DragCurve::clift_grace_weber); };
  CHECK(rel_err(cd(0.01 * (1 + 1e-9)), cd(0.01)) < 1e-4);
  for (double Rb : {20.0, 260.0, 1.5e3, 1.2e4, 4.4e4, 3.38e5}) {
    INFO("boundary Re = " << Rb);
    CHECK(rel_err(cd(Rb * (1 + 1e-9)), cd(Rb)) < 0.01);
  }
  // Hand values from Table 5.2: Re = 100, range (C): 24/100 (1 + 0.1935 * 100^0.6305);
  // Re = 1000, range (D): 10^(1.6435 - 1.1242*3 + 0.1558*9) = 10^(-0.3269).
  CHECK(rel_err(cd(100.0), 0.24 * (1.0 + 0.1935 * std::pow(100.0, 0.6305))) < 1e-12);
  CHECK(rel_err(cd(1000.0), std::pow(10.0, -0.3269)) < 1e-12);
  // Newton regime plateau: C_D within 0.38..0.52 for 2e3 <= Re <= 1e5 (standard curve).
  for (double Re : {2e3, 1e4, 5e4, 1e5}) {
    CHECK(cd(Re) > 0.38);
    CHECK(cd(Re) < 0.52);
  }
}

// ---- terminal velocity -------------------------------------------------------------------

TEST_CASE("terminal velocity: force balance and regime for 1.4 mm proppant in water",
          "[closures][settling]") {
  const double R = kRhoS / kRhoF - 1.0;
  const double Ar = R * kG * kD * kD * kD / (kNu * kNu);
  for (auto curve : kCurves) {
    const double v = terminal_velocity(kD, kRhoS, kRhoF, kMu, kG, curve);
    const double Re = v * kD / kNu;
    INFO("curve " << static_cast<int>(curve) << ": v = " << v << " m/s, Re_t = " << Re);
    // The returned v satisfies C_D(Re) Re^2 = (4/3) Ar to 1e-6 relative.
    CHECK(rel_err(drag_coefficient(Re, curve) * Re * Re, 4.0 / 3.0 * Ar) < 1e-6);
    // A few hundred: Stokes is not the regime (docs/design.md sec. 2.3.1).
    CHECK(Re > 100.0);
    CHECK(Re < 500.0);
  }
  // Brown-Lawler vs the standard curve: within 3% in velocity.
  const double v_bl = terminal_velocity(kD, kRhoS, kRhoF, kMu, kG, DragCurve::brown_lawler);
  const double v_cgw =
      terminal_velocity(kD, kRhoS, kRhoF, kMu, kG, DragCurve::clift_grace_weber);
  CHECK(rel_err(v_bl, v_cgw) < 0.03);
  // Stokes would be off by several times (literature sheet): here by more than 5x.
  const double v_stokes = R * kG * kD * kD / (18.0 * kNu);
  CHECK(v_stokes / v_cgw > 5.0);
}

TEST_CASE("terminal velocity: a grain outside the drag curve's range is refused by its case keys",
          "[closures][settling]") {
  // 10 um, 1 kg/m3 heavier than a 10 Pa s fluid: Ar ~ 1e-13, a settling Re far below 1e-9.
  const std::string msg = propdune::testing::error_message<propdune::InputError>(
      [] { (void)terminal_velocity(10e-6, 1001.0, 1000.0, 10.0, kG, DragCurve::brown_lawler); });
  CHECK_THAT(msg, Catch::Contains("proppant.diameter") && Catch::Contains("proppant.density") &&
                      Catch::Contains("fluid.viscosity") && Catch::Contains("settling Reynolds number") &&
                      Catch::Contains("1e-09 .. 200000"));
}

TEST_CASE("terminal velocity: Stokes limit for a 10 um grain", "[closures][settling]") {
  const double d = 10e-6;
  const double R = kRhoS / kRhoF - 1.0;
  const double v_stokes = R * kG * d * d / (18.0 * kNu); // 1.21e-4 m/s, Re_t = 1.2e-3
  for (auto curve : kCurves) {
    CHECK(rel_err(terminal_velocity(d, kRhoS, kRhoF, kMu, kG, curve), v_stokes) < 0.01);
  }
}

TEST_CASE("terminal velocity: monotone in diameter, rejects bad input", "[closures][settling]") {
  double prev = 0.0;
  for (double d : {2e-5, 1e-4, 3e-4, 1e-3, 2e-3, 5e-3}) {
    const double v = terminal_velocity(d, kRhoS, kRhoF, kMu, kG, DragCurve::brown_lawler);
    CHECK(v > prev);
    prev = v;
  }
  using propdune::InputError;
  CHECK_THROWS_AS(terminal_velocity(0.0, kRhoS, kRhoF, kMu, kG, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(-1e-3, kRhoS, kRhoF, kMu, kG, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(kD, kRhoF, kRhoF, kMu, kG, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(kD, 900.0, kRhoF, kMu, kG, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(kD, kRhoS, kRhoF, 0.0, kG, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(kD, kRhoS, kRhoF, kMu, 0.0, DragCurve::brown_lawler),
                  InputError);
  CHECK_THROWS_AS(terminal_velocity(kD, kRhoS, 0.0, kMu, kG, DragCurve::brown_lawler),
                  InputError);
  // A 5 cm boulder in water settles beyond the bracket's Re = 2e5 limit: refused, not guessed.
  CHECK_THROWS_AS(terminal_velocity(0.2, kRhoS, kRhoF, kMu, kG, DragCurve::brown_lawler),
                  InputError);
}

// ---- hindered settling ------------------------------------------------------------------

TEST_CASE("Richardson-Zaki exponent (Rowe 1987): limits and monotonicity",
          "[closures][settling]") {
  const double n_lo = richardson_zaki_exponent(1e-3);
  const double n_hi = richardson_zaki_exponent(1e5);
  CHECK(n_lo >= 4.65);
  CHECK(n_lo <= 4.8);
  CHECK(n_hi >= 2.3);
  CHECK(n_hi <= 2.45);
  CHECK(rel_err(richardson_zaki_exponent(0.0), 4.7) < 1e-15);
  CHECK(rel_err(richardson_zaki_exponent(1e12), 0.41 / 0.175) < 1e-6);
  double prev = richardson_zaki_exponent(1e-4);
  for (double lg = -4.0; lg <= 6.0; lg += 0.05) {
    const double n = richardson_zaki_exponent(std::pow(10.0, lg));
    CHECK(n < prev + 1e-15);
    prev = n;
  }
  CHECK(richardson_zaki_exponent(1e4) < richardson_zaki_exponent(1.0));
}

TEST_CASE("hindered settling factor (1 - c)^n by hand", "[closures][settling]") {
  CHECK(rel_err(hindered_settling_factor(0.2, 4.65), 0.35429778687) < 1e-9);
  CHECK(rel_err(hindered_settling_factor(0.3, 2.4), 0.42484968055) < 1e-9);
  CHECK(rel_err(hindered_settling_factor(0.05, 3.5), 0.83566578014) < 1e-9);
  CHECK(hindered_settling_factor(0.0, 4.65) == 1.0);
  CHECK(hindered_settling_factor(-0.1, 4.65) == 1.0); // clamped at c = 0
  CHECK(hindered_settling_factor(1.0, 4.65) == 0.0);  // packed: no settling
  CHECK(hindered_settling_factor(1.5, 4.65) == 0.0);
}

// ---- wall factor ---------------------------------------------------------------------------

TEST_CASE("wall factor between parallel walls", "[closures][settling]") {
  // No walls in sight: -> 1.
  CHECK(std::fabs(wall_factor(1e-7, 0.0) - 1.0) < 1e-6);
  CHECK(wall_factor(0.0, 300.0) == 1.0);
  // Faxen at lambda = 0.1, Re -> 0: 1 - 0.1004 + 0.000418 + 0.000021 - 0.00000169 = 0.90003731.
  CHECK(std::fabs(wall_factor(0.1, 1e-9) - 0.90003731) < 1e-6);
  // Decreasing in d/W at low and high Re, and 0 once the grain spans the slot.
  for (double Re : {0.0, 1.0, 350.0, 1e4}) {
    double prev = wall_factor(0.0, Re);
    for (double l = 0.01; l < 1.0; l += 0.01) {
      const double f = wall_factor(l, Re);
      INFO("Re = " << Re << ", d/W = " << l);
      CHECK(f < prev);
      CHECK(f > 0.0);
      prev = f;
    }
    CHECK(wall_factor(1.0, Re) == 0.0);
  }
  // Continuous across the switch from the Faxen series to its tail at d/W = 0.6.
  CHECK(rel_err(wall_factor(0.6 + 1e-9, 0.0), wall_factor(0.6, 0.0)) < 1e-7);
  // Closer to 1 at high Re than in Stokes flow, for the same d/W.
  for (double l : {0.1, 0.2, 0.4}) {
    CHECK(wall_factor(l, 500.0) > wall_factor(l, 1.0));
    CHECK(wall_factor(l, 1.0) > wall_factor(l, 1e-6));
    CHECK(wall_factor(l, 1e6) < 1.0); // weakened, not removed
  }
}

// ---- friction ------------------------------------------------------------------------------

TEST_CASE("slot friction (Churchill 1977, laminar 96/Re)", "[closures][friction]") {
  // Laminar: f Re = 96 at Re = 100 within 1%.
  CHECK(rel_err(darcy_friction_slot(100.0, 0.0) * 100.0, 96.0) < 0.01);
  CHECK(rel_err(darcy_laminar_slot(100.0) * 100.0, 96.0) < 1e-15);
  // Smooth turbulent vs Blasius at Re = 2e4 within 4%.
  CHECK(rel_err(darcy_friction_slot(2e4, 0.0), darcy_blasius(2e4)) < 0.04);
  // Rough (eps = 1e-3) vs Haaland at Re = 1e5 within 3%.
  CHECK(rel_err(darcy_friction_slot(1e5, 1e-3), darcy_haaland(1e5, 1e-3)) < 0.03);
  // Continuity: no jump > 2% between Re and 1.01 Re over 500 .. 1e5 (transition included).
  for (double eps : {0.0, 1e-3}) {
    for (double Re = 500.0; Re <= 1e5; Re *= 1.01) {
      INFO("eps = " << eps << ", Re = " << Re);
      CHECK(rel_err(darcy_friction_slot(1.01 * Re, eps), darcy_friction_slot(Re, eps)) < 0.02);
    }
  }
  // Re -> 0: finite, positive and equal to 96/Re (no inf/NaN for Re >= 1e-12; clamped below).
  for (double Re : {1e-12, 1e-6, 1e-2}) {
    const double f = darcy_friction_slot(Re, 1e-3);
    CHECK(std::isfinite(f));
    CHECK(rel_err(f, 96.0 / Re) < 1e-9);
  }
  CHECK(std::isfinite(darcy_friction_slot(0.0, 0.0)));
  CHECK(darcy_friction_slot(0.0, 0.0) > 0.0);
  CHECK(std::isfinite(darcy_friction_slot(1e-300, 0.0)));
  // Roughness raises friction in the turbulent range.
  CHECK(darcy_friction_slot(1e5, 1e-2) > darcy_friction_slot(1e5, 1e-3));
  CHECK(darcy_friction_slot(1e5, 1e-3) > darcy_friction_slot(1e5, 0.0));
}

TEST_CASE("Blasius and Haaland by hand", "[closures][friction]") {
  // Blasius at Re = 1e4: 0.316 / 10 = 0.0316.
  CHECK(rel_err(darcy_blasius(1e4), 0.0316) < 1e-12);
  // Haaland smooth at Re = 1e5: 1/sqrt(f) = -1.8 log10(6.9e-5) = 7.4965...
  const double s = -1.8 * std::log10(6.9e-5);
  CHECK(rel_err(darcy_haaland(1e5, 0.0), 1.0 / (s * s)) < 1e-12);
  // Haaland vs Blasius in the smooth range, Re = 2e4: within 4% (both fit smooth-pipe data).
  CHECK(rel_err(darcy_haaland(2e4, 0.0), darcy_blasius(2e4)) < 0.04);
}

// ---- thresholds -------------------------------------------------------------------------

TEST_CASE("Soulsby-Whitehouse critical Shields number", "[closures][threshold]") {
  // D* = 10 by hand: 0.30/13 + 0.055 (1 - e^-0.2) = 0.023076923 + 0.009969815 = 0.0330467317.
  CHECK(rel_err(critical_shields_soulsby(10.0), 0.03304673166) < 1e-9);
  // Large D*: -> 0.055 (within 0.1% at D* = 1e4).
  CHECK(rel_err(critical_shields_soulsby(1e4), 0.055) < 1e-3);
  // Fine grains: -> 0.30 at D* -> 0.
  CHECK(rel_err(critical_shields_soulsby(0.0), 0.30) < 1e-15);
  // D* of the 1.4 mm proppant in water: 1.4e-3 (2.223 * 9.81 / 1e-12)^(1/3) = 39.1139.
  CHECK(rel_err(dimensionless_diameter(kD, kRhoS / kRhoF - 1.0, kG, kNu), 39.1138764) < 1e-8);
}

TEST_CASE("slope factor of the threshold", "[closures][threshold]") {
  const double tan_phi = std::tan(30.0 * std::numbers::pi / 180.0);
  CHECK(slope_factor(0.0, tan_phi) == 1.0);
  CHECK(std::fabs(slope_factor(-tan_phi, tan_phi)) < 1e-15); // vanishes at the friction angle
  CHECK(slope_factor(-2.0 * tan_phi, tan_phi) == 0.0);       // clamped at 0 beyond
  CHECK(slope_factor(0.1, tan_phi) > 1.0);                   // upslope raises it
  CHECK(slope_factor(-0.1, tan_phi) < 1.0);                  // downslope lowers it
  // Equals sin(phi + beta)/sin(phi), beta = atan(slope), to rounding.
  const double phi = std::atan(tan_phi);
  for (double s : {-0.5, -0.2, 0.05, 0.3, 1.0}) {
    const double beta = std::atan(s);
    CHECK(std::fabs(slope_factor(s, tan_phi) - std::sin(phi + beta) / std::sin(phi)) < 1e-14);
  }
  // Past beta + phi = 90 deg (beta = 60 deg here) it decreases again, as the formula says.
  CHECK(slope_factor(std::tan(70.0 * std::numbers::pi / 180.0), tan_phi) <
        slope_factor(std::tan(60.0 * std::numbers::pi / 180.0), tan_phi));
}

// ---- bedload ------------------------------------------------------------------------------

TEST_CASE("saltation flux (Meyer-Peter-Mueller form with a softplus threshold)",
          "[closures][bedload]") {
  const double R = 2.223;
  const double scale = std::sqrt(R * kG * kD * kD * kD);
  const double w = 1e-3;
  // Well above threshold: K sqrt(R g d^3) (theta - theta_c)^1.5 (softplus == ramp there).
  CHECK(rel_err(saltation_flux(0.2, 0.05, R, kG, kD, 8.0, w), 8.0 * scale * std::pow(0.15, 1.5)) <
        1e-12);
  // Well below: essentially 0, but positive (smooth).
  const double q_below = saltation_flux(0.01, 0.05, R, kG, kD, 8.0, w);
  CHECK(q_below > 0.0);
  CHECK(q_below < 1e-20 * scale);
  // At threshold: K scale (w ln 2)^1.5.
  CHECK(rel_err(saltation_flux(0.05, 0.05, R, kG, kD, 8.0, w),
                8.0 * scale * std::pow(w * std::log(2.0), 1.5)) < 1e-12);
}

TEST_CASE("creep flux of Eq. 27", "[closures][bedload]") {
  // The seed's case 1.
  CreepParams p1{1.0, 1000.0, 3223.0, 0.6, 0.6, 0.05, 1.5, 1.4e-3, 9.81};
  const double hand = p1.rho_f * p1.rho_f /
                      (2.0 * p1.rho_w * p1.rho_w * p1.eps * p1.g * p1.mu_m * p1.mu_m) *
                      std::sqrt((p1.mu_m - p1.mu_d) / (p1.c * p1.d * p1.g));
  CHECK(rel_err(creep_coefficient(p1), hand) < 1e-14);
  CHECK(rel_err(creep_coefficient(p1), 0.117371817) < 1e-8); // s^3/m^2, evaluated by hand
  CHECK(rel_err(creep_flux(0.05, p1), hand * std::pow(0.05, 4)) < 1e-14);
  // K_c scales it linearly.
  CreepParams p1k = p1;
  p1k.K_c = 0.25;
  CHECK(rel_err(creep_coefficient(p1k), 0.25 * hand) < 1e-14);
  // The submerged weighing density raises it by (rho_s / (rho_s - rho_f))^2.
  CreepParams p1s = p1;
  p1s.rho_w = 3223.0 - 1000.0;
  CHECK(rel_err(creep_coefficient(p1s) / creep_coefficient(p1), std::pow(3223.0 / 2223.0, 2)) <
        1e-13);

  // Case 3 (mu_m = 0.8, mu_d = 0.1): equal injected flux => u*3/u*1 = (C1/C3)^(1/4).
  CreepParams p3 = p1;
  p3.mu_m = 0.8;
  p3.mu_d = 0.1;
  const double ratio = std::pow(creep_coefficient(p1) / creep_coefficient(p3), 0.25);
  const double closed =
      std::pow(std::pow(0.8 / 0.6, 2) * std::sqrt((0.6 - 0.05) / (0.8 - 0.1)), 0.25);
  CHECK(rel_err(ratio, closed) < 1e-13);
  CHECK(std::fabs(ratio - 1.1204) < 1e-4); // the law as printed; the paper quotes 1.1236
  CHECK(std::fabs(ratio - 1.1236) > 1e-3); // ... which it does not reproduce (docs/design.md sec. 2.3.4)

  // No yielding layer when mu_m <= mu_d.
  CreepParams p0 = p1;
  p0.mu_d = 0.6;
  CHECK(creep_coefficient(p0) == 0.0);
  p0.mu_d = 0.7;
  CHECK(creep_flux(0.1, p0) == 0.0);
}

// ---- resuspension ---------------------------------------------------------------------------

TEST_CASE("Garcia-Parker entrainment", "[closures][resuspension]") {
  constexpr double A = 1.3e-7;
  // Small Z: A Z^5 (the saturation term is (A/0.3) Z^5 = 4.3e-7 at Z = 1).
  CHECK(rel_err(garcia_parker_entrainment(1.0), A) < 1e-6);
  CHECK(rel_err(garcia_parker_entrainment(0.5), A * std::pow(0.5, 5)) < 1e-7);
  // Large Z: -> 0.3.
  CHECK(rel_err(garcia_parker_entrainment(1e3), 0.3) < 1e-8);
  CHECK(garcia_parker_entrainment(1e60) == 0.3); // no inf/inf
  CHECK(garcia_parker_entrainment(0.0) == 0.0);
  CHECK(garcia_parker_entrainment(-1.0) == 0.0);
  // Half-saturation where (A/0.3) Z^5 = 1.
  const double Zh = std::pow(0.3 / A, 0.2);
  CHECK(rel_err(garcia_parker_entrainment(Zh), 0.15) < 1e-12);
  double prev = 0.0;
  for (double Z = 0.1; Z < 1e3; Z *= 1.1) {
    const double E = garcia_parker_entrainment(Z);
    CHECK(E > prev);
    prev = E;
  }
}

TEST_CASE("Rouse profile ratio c_b / c_mean: analytic limits", "[closures]") {
  using propdune::closures::rouse_integral;
  using propdune::closures::rouse_profile_factor;
  const double b = 0.05;
  // P = 0: uniform profile over [b, 1].
  CHECK(rouse_integral(0.0, b) == Approx(1.0 - b).epsilon(1e-6));
  CHECK(rouse_profile_factor(0.0) == Approx(1.0 / (1.0 - b)).epsilon(1e-6));
  // P = 1: I = b/(1-b) (ln(1/b) - (1 - b)).
  const double I1 = b / (1.0 - b) * (std::log(1.0 / b) - (1.0 - b));
  CHECK(rouse_integral(1.0, b) == Approx(I1).epsilon(1e-6));
  CHECK(rouse_profile_factor(1.0) == Approx(1.0 / I1).epsilon(1e-4));
  // A NaN Rouse number answers NaN (the RHS then fails recoverably), not a table lookup.
  CHECK(std::isnan(rouse_profile_factor(std::nan(""))));
  // P = 2: I = k^2 [1/b - 1 + 2 ln b + (1 - b)] ... checked against the closed form of
  // integral ((1-z)/z)^2 dz = -1/z - 2 ln z + z.
  const double k = b / (1.0 - b);
  const double I2 = k * k * ((-1.0 - 0.0 + 1.0) - (-1.0 / b - 2.0 * std::log(b) + b));
  CHECK(rouse_integral(2.0, b) == Approx(I2).epsilon(1e-5));
  // Interpolated table between nodes, monotone increasing in P.
  double last = 0;
  for (double P = 0; P <= 15; P += 0.137) {
    const double r = rouse_profile_factor(P);
    CHECK(r > last);
    last = r;
  }
  CHECK(rouse_profile_factor(2.3) == Approx(1.0 / rouse_integral(2.3, b)).epsilon(2e-3));
}

TEST_CASE("drag curves against tabulated standard-curve values", "[closures]") {
  // Standard drag curve for spheres, tabulated (Lapple & Shepherd 1940; Clift, Grace & Weber
  // 1978, Table 5.2): C_D(100) = 1.09, C_D(1000) = 0.47.
  using propdune::closures::DragCurve;
  using propdune::closures::drag_coefficient;
  CHECK(drag_coefficient(100.0, DragCurve::brown_lawler) == Approx(1.09).epsilon(0.03));
  CHECK(drag_coefficient(1000.0, DragCurve::brown_lawler) == Approx(0.47).epsilon(0.03));
  CHECK(drag_coefficient(100.0, DragCurve::schiller_naumann) == Approx(1.09).epsilon(0.03));
  // (Schiller-Naumann's own constant branch, 0.44 from Re = 1000, is 6 % low there.)
}

TEST_CASE("saltation: no flow moves no grains", "[closures]") {
  using propdune::closures::saltation_flux;
  CHECK(saltation_flux(0.0, 0.03, 2.2, 9.81, 1.4e-3, 8.0, 0.005) == 0.0);
  CHECK(saltation_flux(0.5, 0.03, 2.2, 9.81, 1.4e-3, 8.0, 0.005) > 0.0);
}

TEST_CASE("face holding velocity: Ergun's seepage drag equals the friction-held weight", "[closures][inlet]") {
  // The seed's grains (Table 7) in water, a bank at 0.6, tan(24.4 deg).
  const double d = 1.4e-3, phi = 0.6, rho_s = 3223, rho_f = 1000, mu = 1e-3, g = 9.81, tan_phi = 0.453;
  const double U = propdune::closures::face_holding_velocity(d, phi, rho_s, rho_f, mu, g, tan_phi);
  const double p3 = std::pow(1 - phi, 3);
  const double ergun = 150 * mu * phi * phi * U / (p3 * d * d) + 1.75 * rho_f * phi * U * U / (p3 * d);
  CHECK(ergun == Approx(tan_phi * phi * (rho_s - rho_f) * g).epsilon(1e-12));
  CHECK(U == Approx(0.01067).epsilon(1e-3)); // about 1 cm/s: a frac inlet passes 0.1-1 m/s
  // Viscous limit (a syrup): the linear Ergun term alone, U = P / b.
  const double mu_v = 10.0;
  const double U_v = propdune::closures::face_holding_velocity(d, phi, rho_s, rho_f, mu_v, g, tan_phi);
  CHECK(U_v == Approx(tan_phi * phi * (rho_s - rho_f) * g * p3 * d * d / (150 * mu_v * phi * phi)).epsilon(1e-4));
  // A steeper-standing bank (more friction) holds a faster seepage.
  CHECK(propdune::closures::face_holding_velocity(d, phi, rho_s, rho_f, mu, g, 2 * tan_phi) > U);
  CHECK(std::isnan(propdune::closures::face_holding_velocity(d, phi, 900, rho_f, mu, g, tan_phi))); // grains that float
  CHECK(std::isnan(propdune::closures::face_holding_velocity(d, 1.0, rho_s, rho_f, mu, g, tan_phi)));
}
