#pragma once
// Units and quantity parsing. SI inside: every quantity leaves this module in SI.
//
// A quantity in a case file is either a bare number (taken as SI) or a string "<number> <unit>",
// e.g. "20 bpm", "3 m3/min", "6 mm", "0.25 in", "1 cP", "8.6 lb/gal", "2.65 g/cm3", "500 psi".
// Unit spellings accepted for each dimension are listed by accepted_units(); unicode "³", "·"
// and "µ" are accepted beside their ASCII forms ("m3", ".", "u").
// Forces are not a Dim (no case-file key is a force): parse_force() reads the lab readings of
// `propdune reduce roll` (N, mN, uN, kN, gf, lbf, spelled exactly).
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace propdune::units {

enum class Dim {
  dimensionless, // SI "1"
  length,        // m
  time,          // s
  velocity,      // m/s
  flow_rate,     // m^3/s
  viscosity,     // Pa s (dynamic)
  density,       // kg/m^3
  pressure,      // Pa
  angle,         // rad
  mass,          // kg
  acceleration,  // m/s^2
  flow_rate_per_width, // m^2/s (a flow rate per unit aperture)
  pressure_gradient,   // Pa/m
};

/// SI unit symbol of a dimension ("m", "m^3/s", "Pa s", ...).
std::string_view si_unit(Dim dim);
/// Human name of a dimension ("length", "flow rate", ...).
std::string_view dim_name(Dim dim);
/// All unit spellings accepted for a dimension, SI first.
std::vector<std::string> accepted_units(Dim dim);

/// Factor that converts one `unit` of dimension `dim` to SI; throws InputError listing the
/// accepted units when `unit` is unknown for `dim`.
double to_si_factor(std::string_view unit, Dim dim);

/// Parse "<number> [unit]" into SI. No unit: the number is SI. Throws InputError on a malformed
/// number or unknown unit; `key` is put in the message ("slot.length: unknown unit 'furlong' ...").
double parse_quantity(std::string_view text, Dim dim, std::string_view key = {});

/// Split "<number> <unit>" into its parts (unit may be empty). Throws InputError if no number.
struct NumberAndUnit {
  double number;
  std::string unit; // normalised: trimmed, unicode replaced by ASCII, internal spaces kept
};
NumberAndUnit split_number_unit(std::string_view text, std::string_view key = {});

/// A force in N: a bare number is N, else "<number> <unit>" with a unit of accepted_force_units()
/// spelled exactly as listed ("MN" is not "mN"; only the unicode of split_number_unit is
/// replaced, "µN" = "uN"). Throws InputError naming `key` ("--Fn: unknown unit 'psi' for a
/// force; accepted: N, mN, uN, kN, gf, lbf") or a malformed number.
double parse_force(std::string_view text, std::string_view key = {});
/// The force units parse_force accepts, N first.
std::vector<std::string> accepted_force_units();

// Exact conversion constants (SI), documented in docs/units.md.
inline constexpr double inch = 0.0254;                 // m
inline constexpr double foot = 0.3048;                 // m
inline constexpr double us_gallon = 3.785411784e-3;    // m^3
inline constexpr double barrel = 42.0 * us_gallon;     // m^3 (oil barrel, 0.158987294928 m^3)
inline constexpr double pound = 0.45359237;            // kg
inline constexpr double psi = 6894.757293168361;       // Pa (lbf/in^2)
inline constexpr double ppg = pound / us_gallon;       // kg/m^3 per lb/gal = 119.826427...
inline constexpr double g_standard = 9.80665;          // m/s^2
inline constexpr double degree = std::numbers::pi / 180.0; // rad

} // namespace propdune::units

namespace propdune::concentration {

// Proppant concentration in the injected slurry. Internally: solid volume fraction c (m^3 of
// proppant grains per m^3 of slurry). Field definitions, each converted explicitly:
//
//  - ppa ("pounds of proppant added" per US gallon of clean fluid): m = ppa * 119.826 kg per m^3
//    of fluid; the grains' volume per fluid volume X = m / rho_s; c = X / (1 + X).
//  - mass added per fluid volume (kg/m^3 of clean fluid): same with m given in kg/m^3.
//  - sand ratio SR (bulk volume of proppant over clean-fluid volume, the Chinese field "砂比"):
//    the grains' volume per fluid volume X = SR * (rho_bulk / rho_s); c = X / (1 + X).
//  - solid volume fraction: c itself (bare number or "%" of slurry volume).

/// Solid volume fraction from ppa (lb/gal added), rho_s particle density in kg/m^3.
double from_ppa(double ppa, double rho_s);
/// ppa from solid volume fraction.
double to_ppa(double c, double rho_s);
/// Solid volume fraction from proppant mass added per clean-fluid volume (kg/m^3).
double from_mass_per_fluid_volume(double kg_per_m3, double rho_s);
/// Solid volume fraction from sand ratio (fraction, not %), bulk_ratio = rho_bulk / rho_s.
double from_sand_ratio(double sand_ratio, double bulk_ratio);
/// Sand ratio (fraction) from solid volume fraction.
double to_sand_ratio(double c, double bulk_ratio);

/// Parse a concentration string into a solid volume fraction:
///   "0.1" or "10 %" or "0.1 vf"          solid volume fraction
///   "2 ppa" or "2 lb/gal"                pounds added per gallon of fluid
///   "240 kg/m3"                          mass added per clean-fluid volume
///   "20 % sand ratio", "0.2 sand ratio", "20 %SR", "0.2 SR"   sand ratio
/// Throws InputError naming `key` and the accepted forms on anything else.
struct Parsed {
  double volume_fraction;
  std::string definition; // "volume fraction", "ppa", "mass per fluid volume", "sand ratio"
};
Parsed parse(std::string_view text, double rho_s, double bulk_ratio, std::string_view key = {});

} // namespace propdune::concentration
