// Units, quantity parsing and proppant concentration (include/propdune/core/units.hpp).
// Reference of every spelling, factor and concentration formula: docs/units.md.
//
// How a quantity string is read:
//  1. Unicode is replaced by ASCII: "³"->"3", "²"->"2", "·"/"⋅"->".", "µ"/"μ"->"u", "°"->"deg",
//     "−" (minus sign) and "–" (en dash) ->"-", no-break space -> space; whitespace runs become
//     one space and the ends are trimmed.
//  2. The number is scanned with a strict grammar, [+-] digits [. digits] [e [+-] digits]; no
//     "nan", "inf", hex or decimal comma. A '.', ',' or digit right after it ("1.2.3") is an
//     error, not a unit. Overflow/underflow of the number or of number * factor is an error, so
//     nothing returned is NaN or infinite.
//  3. The rest is the unit. Empty = SI. For matching, "^" is dropped ("m^3" = "m3") and the
//     product separators " ", "*", "." are one ("Pa s" = "Pa*s" = "Pa.s" = "Pa·s").
//  4. Exact (case-sensitive) match against the dimension's table first. Otherwise, only when the
//     unit's letters are all lower case or all upper case ("bpm", "BPM", "mpa.s"), a
//     case-insensitive match, accepted only if it gives a single factor. A mixed-case spelling
//     must match exactly, because SI prefixes differ only by case: "MPa.s" is not "mPa.s",
//     "mPa" is not a pressure, "Mm" is not "mm".
#include "propdune/core/units.hpp"

#include "propdune/core/error.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <optional>
#include <span>
#include <system_error>

namespace propdune {
namespace {

using units::Dim;

// ---- small string helpers --------------------------------------------------------------------

std::string key_prefix(std::string_view key) {
  return key.empty() ? std::string{} : fmt::format("{}: ", key);
}

bool is_digit(char ch) { return ch >= '0' && ch <= '9'; }
bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r'; }
char to_lower(char ch) { return (ch >= 'A' && ch <= 'Z') ? static_cast<char>(ch - 'A' + 'a') : ch; }

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = to_lower(ch);
  return out;
}

std::string join(std::span<const std::string> items, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += sep;
    out += items[i];
  }
  return out;
}

/// Step 1 of the file header: unicode to ASCII, whitespace collapsed and trimmed.
std::string normalise(std::string_view text) {
  struct Replacement {
    std::string_view from; // UTF-8
    std::string_view to;
  };
  static constexpr Replacement replacements[] = {
      {"\xC2\xB3", "3"},     // ³ superscript three
      {"\xC2\xB2", "2"},     // ² superscript two
      {"\xC2\xB7", "."},     // · middle dot
      {"\xE2\x8B\x85", "."}, // ⋅ dot operator
      {"\xC2\xB5", "u"},     // µ micro sign
      {"\xCE\xBC", "u"},     // μ Greek small mu
      {"\xC2\xB0", "deg"},   // ° degree sign
      {"\xE2\x88\x92", "-"}, // − minus sign
      {"\xE2\x80\x93", "-"}, // – en dash
      {"\xC2\xA0", " "},     // no-break space
  };
  std::string ascii;
  ascii.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    bool replaced = false;
    for (const auto& r : replacements) {
      if (text.substr(i, r.from.size()) == r.from) {
        ascii += r.to;
        i += r.from.size();
        replaced = true;
        break;
      }
    }
    if (!replaced) ascii += text[i++];
  }
  std::string out;
  out.reserve(ascii.size());
  for (char ch : ascii) {
    if (is_space(ch)) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += ch;
    }
  }
  if (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

constexpr std::string_view number_help =
    "expected '<number> [unit]', e.g. '6 mm' (a bare number is SI)";

/// Step 2: split an already normalised string into number and unit. `hint` is appended to
/// error messages (e.g. the accepted units).
units::NumberAndUnit split_normalised(const std::string& s, std::string_view original,
                                      std::string_view key, std::string_view hint) {
  if (s.empty()) {
    throw InputError(fmt::format("{}empty value; {}{}", key_prefix(key), number_help, hint));
  }
  auto malformed = [&] {
    return InputError(fmt::format("{}'{}' is not a number with an optional unit; {}{}",
                                  key_prefix(key), original, number_help, hint));
  };
  std::size_t i = 0;
  if (s[i] == '+' || s[i] == '-') ++i;
  const std::size_t mantissa_begin = i;
  std::size_t digits = 0;
  auto skip_digits = [&] {
    for (; i < s.size() && is_digit(s[i]); ++i) ++digits;
  };
  skip_digits();
  if (i < s.size() && s[i] == '.') {
    ++i;
    skip_digits();
  }
  if (digits == 0) throw malformed(); // "abc", "nan", "inf", ".", "-"
  // Exponent only if 'e' is followed by digits (so "2 em" would be read as unit "em").
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    std::size_t j = i + 1;
    if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
    if (j < s.size() && is_digit(s[j])) {
      while (j < s.size() && is_digit(s[j])) ++j;
      i = j;
    }
  }
  if (i < s.size() && (is_digit(s[i]) || s[i] == '.' || s[i] == ',')) throw malformed(); // "1.2.3"

  // std::from_chars rejects a leading '+': parse from the mantissa when the sign is '+'.
  const char* first = s.data() + (s[0] == '+' ? mantissa_begin : 0);
  const char* last = s.data() + i;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) {
    throw InputError(fmt::format("{}number in '{}' is out of the range of a double{}",
                                 key_prefix(key), original, hint));
  }
  if (ec != std::errc{} || ptr != last || !std::isfinite(value)) throw malformed();

  std::string unit = s.substr(i);
  if (!unit.empty() && unit.front() == ' ') unit.erase(0, 1); // normalise() left at most one
  return {value, unit};
}

// ---- unit tables -----------------------------------------------------------------------------

struct UnitDef {
  std::string_view spelling; // ASCII; listed by accepted_units()
  double factor;             // SI value of one unit
};

// Each table lists SI first. Factors are exact (SI definitions, or the exact constants of
// units.hpp: inch, foot, US gallon, barrel, pound, psi).
constexpr UnitDef dimensionless_units[] = {{"1", 1.0}, {"%", 0.01}};
constexpr UnitDef length_units[] = {{"m", 1.0},   {"cm", 1e-2},        {"mm", 1e-3},
                                    {"um", 1e-6}, {"in", units::inch}, {"ft", units::foot}};
constexpr UnitDef time_units[] = {
    {"s", 1.0}, {"ms", 1e-3}, {"min", 60.0}, {"h", 3600.0}, {"hr", 3600.0}};
constexpr UnitDef velocity_units[] = {{"m/s", 1.0},
                                      {"cm/s", 1e-2},
                                      {"mm/s", 1e-3},
                                      {"ft/s", units::foot},
                                      {"ft/min", units::foot / 60.0}};
constexpr UnitDef flow_rate_units[] = {{"m3/s", 1.0},
                                       {"m3/min", 1.0 / 60.0},
                                       {"m3/h", 1.0 / 3600.0},
                                       {"m3/hr", 1.0 / 3600.0},
                                       {"L/s", 1e-3},
                                       {"L/min", 1e-3 / 60.0},
                                       {"bbl/min", units::barrel / 60.0},
                                       {"bpm", units::barrel / 60.0}, // barrels per minute
                                       {"gal/min", units::us_gallon / 60.0},
                                       {"gpm", units::us_gallon / 60.0}};
constexpr UnitDef viscosity_units[] = {{"Pa.s", 1.0},   {"Pa s", 1.0},   {"Pa*s", 1.0},
                                       {"mPa.s", 1e-3}, {"mPa s", 1e-3}, {"cP", 1e-3},
                                       {"cp", 1e-3},    {"P", 0.1}}; // P: poise = 0.1 Pa s
constexpr UnitDef density_units[] = {
    {"kg/m3", 1.0},
    {"g/cm3", 1000.0},
    {"g/cc", 1000.0},
    {"lb/gal", units::ppg},
    {"ppg", units::ppg}, // pounds per (US) gallon
    {"lb/ft3", units::pound / (units::foot * units::foot * units::foot)}};
constexpr UnitDef pressure_units[] = {{"Pa", 1.0},  {"kPa", 1e3},        {"MPa", 1e6},
                                      {"GPa", 1e9}, {"psi", units::psi}, {"bar", 1e5}};
constexpr UnitDef angle_units[] = {{"rad", 1.0}, {"deg", units::degree}};
constexpr UnitDef mass_units[] = {{"kg", 1.0}, {"g", 1e-3}, {"lb", units::pound}};
constexpr UnitDef acceleration_units[] = {{"m/s2", 1.0}, {"ft/s2", units::foot}, {"g0", units::g_standard}};
constexpr UnitDef flow_rate_per_width_units[] = {{"m2/s", 1.0}, {"cm2/s", 1e-4}, {"mm2/s", 1e-6}, {"L/s/m", 1e-3}};
constexpr UnitDef pressure_gradient_units[] = {{"Pa/m", 1.0}, {"kPa/m", 1e3}, {"MPa/m", 1e6}, {"psi/ft", units::psi / units::foot}};

// Forces (parse_force): not a Dim, so neither the case-insensitive step nor the "is a unit of"
// hints apply; gram-force and pound-force with standard gravity.
constexpr UnitDef force_units[] = {{"N", 1.0},   {"mN", 1e-3}, {"uN", 1e-6},
                                   {"kN", 1e3},  {"gf", units::g_standard * 1e-3},
                                   {"lbf", units::pound * units::g_standard}};

constexpr Dim all_dims[] = {Dim::dimensionless, Dim::length,    Dim::time,    Dim::velocity,
                            Dim::flow_rate,     Dim::viscosity, Dim::density, Dim::pressure,
                            Dim::angle,         Dim::mass,      Dim::acceleration,
                            Dim::flow_rate_per_width, Dim::pressure_gradient};

std::span<const UnitDef> table(Dim dim) {
  switch (dim) {
  case Dim::dimensionless: return dimensionless_units;
  case Dim::length: return length_units;
  case Dim::time: return time_units;
  case Dim::velocity: return velocity_units;
  case Dim::flow_rate: return flow_rate_units;
  case Dim::viscosity: return viscosity_units;
  case Dim::density: return density_units;
  case Dim::pressure: return pressure_units;
  case Dim::angle: return angle_units;
  case Dim::mass: return mass_units;
  case Dim::acceleration: return acceleration_units;
  case Dim::flow_rate_per_width: return flow_rate_per_width_units;
  case Dim::pressure_gradient: return pressure_gradient_units;
  }
  throw InputError("internal: unknown unit dimension");
}

/// "a length", "an angle": for messages.
std::string_view dim_phrase(Dim dim) {
  switch (dim) {
  case Dim::dimensionless: return "a dimensionless quantity";
  case Dim::length: return "a length";
  case Dim::time: return "a time";
  case Dim::velocity: return "a velocity";
  case Dim::flow_rate: return "a flow rate";
  case Dim::viscosity: return "a viscosity";
  case Dim::density: return "a density";
  case Dim::pressure: return "a pressure";
  case Dim::angle: return "an angle";
  case Dim::mass: return "a mass";
  case Dim::acceleration: return "an acceleration";
  case Dim::flow_rate_per_width: return "a flow rate per unit width";
  case Dim::pressure_gradient: return "a pressure gradient";
  }
  return "a quantity";
}

/// Step 3: the matching form of a unit: "^" dropped, runs of ' ', '*', '.' become one '.'.
std::string canonical(std::string_view unit) {
  std::string out;
  for (char ch : unit) {
    if (ch == '^') continue;
    if (ch == ' ' || ch == '*' || ch == '.') {
      if (!out.empty() && out.back() != '.') out += '.';
      continue;
    }
    out += ch;
  }
  while (!out.empty() && out.back() == '.') out.pop_back();
  return out;
}

/// Letters all lower case or all upper case (digits and symbols do not count).
bool single_case(std::string_view s) {
  bool lower = false, upper = false;
  for (char ch : s) {
    lower = lower || (ch >= 'a' && ch <= 'z');
    upper = upper || (ch >= 'A' && ch <= 'Z');
  }
  return !(lower && upper);
}

/// Step 4: factor of `unit` (already ASCII) in `dim`, or nullopt. `suggestion` receives the
/// table spelling when only a case-insensitive match exists but the case rule refused it.
std::optional<double> find_factor(std::string_view unit, Dim dim, std::string* suggestion) {
  const std::string key = canonical(unit);
  if (key.empty()) return 1.0; // a bare number is SI
  const auto defs = table(dim);
  for (const auto& d : defs) {
    if (canonical(d.spelling) == key) return d.factor;
  }
  const std::string lower_key = lowercase(key);
  std::optional<double> found;
  bool unique = true;
  for (const auto& d : defs) {
    if (lowercase(canonical(d.spelling)) != lower_key) continue;
    if (found && *found != d.factor) unique = false;
    if (!found && suggestion) *suggestion = std::string(d.spelling);
    found = d.factor;
  }
  if (found && unique && single_case(key)) return found;
  return std::nullopt;
}

double factor_or_throw(std::string_view unit_ascii, Dim dim, std::string_view key) {
  std::string suggestion;
  if (auto f = find_factor(unit_ascii, dim, &suggestion)) return *f;
  std::string hint;
  if (!suggestion.empty()) {
    hint = fmt::format(" (mixed-case units must match exactly; did you mean '{}'?)", suggestion);
  } else {
    for (Dim other : all_dims) {
      if (other != dim && find_factor(unit_ascii, other, nullptr)) {
        hint = fmt::format(" ('{}' is a unit of {})", unit_ascii, units::dim_name(other));
        break;
      }
    }
  }
  const auto accepted = units::accepted_units(dim);
  throw InputError(fmt::format("{}unknown unit '{}' for {}; accepted: {}{}", key_prefix(key),
                               unit_ascii, dim_phrase(dim), join(accepted, ", "), hint));
}

} // namespace

// ---- public: units -----------------------------------------------------------------------------

namespace units {

std::string_view si_unit(Dim dim) {
  switch (dim) {
  case Dim::dimensionless: return "1";
  case Dim::length: return "m";
  case Dim::time: return "s";
  case Dim::velocity: return "m/s";
  case Dim::flow_rate: return "m^3/s";
  case Dim::viscosity: return "Pa s";
  case Dim::density: return "kg/m^3";
  case Dim::pressure: return "Pa";
  case Dim::angle: return "rad";
  case Dim::mass: return "kg";
  case Dim::acceleration: return "m/s^2";
  case Dim::flow_rate_per_width: return "m^2/s";
  case Dim::pressure_gradient: return "Pa/m";
  }
  return "?";
}

std::string_view dim_name(Dim dim) {
  switch (dim) {
  case Dim::dimensionless: return "dimensionless";
  case Dim::length: return "length";
  case Dim::time: return "time";
  case Dim::velocity: return "velocity";
  case Dim::flow_rate: return "flow rate";
  case Dim::viscosity: return "viscosity";
  case Dim::density: return "density";
  case Dim::pressure: return "pressure";
  case Dim::angle: return "angle";
  case Dim::mass: return "mass";
  case Dim::acceleration: return "acceleration";
  case Dim::flow_rate_per_width: return "flow rate per unit width";
  case Dim::pressure_gradient: return "pressure gradient";
  }
  return "?";
}

std::vector<std::string> accepted_units(Dim dim) {
  std::vector<std::string> out;
  for (const auto& d : table(dim)) out.emplace_back(d.spelling);
  return out;
}

double to_si_factor(std::string_view unit, Dim dim) {
  return factor_or_throw(normalise(unit), dim, {});
}

NumberAndUnit split_number_unit(std::string_view text, std::string_view key) {
  return split_normalised(normalise(text), text, key, {});
}

std::vector<std::string> accepted_force_units() {
  std::vector<std::string> out;
  for (const auto& d : force_units) out.emplace_back(d.spelling);
  return out;
}

double parse_force(std::string_view text, std::string_view key) {
  const auto nu = split_number_unit(text, key);
  if (nu.unit.empty()) return nu.number;
  for (const auto& u : force_units) {
    if (nu.unit == u.spelling) return nu.number * u.factor;
  }
  throw InputError(fmt::format("{}unknown unit '{}' for a force; accepted: {}", key_prefix(key), nu.unit,
                               join(accepted_force_units(), ", ")));
}

double parse_quantity(std::string_view text, Dim dim, std::string_view key) {
  const std::string hint =
      fmt::format("; units for {}: {}", dim_phrase(dim), join(accepted_units(dim), ", "));
  const auto [number, unit] = split_normalised(normalise(text), text, key, hint);
  const double si = number * factor_or_throw(unit, dim, key);
  if (!std::isfinite(si)) {
    throw InputError(
        fmt::format("{}'{}' overflows a double in SI ({})", key_prefix(key), text, si_unit(dim)));
  }
  return si;
}

} // namespace units

// ---- public: concentration ---------------------------------------------------------------------

namespace concentration {
namespace {

void check_rho_s(double rho_s, std::string_view key) {
  if (!(std::isfinite(rho_s) && rho_s > 0.0)) {
    throw InputError(fmt::format("{}particle density rho_s = {} kg/m^3 must be positive",
                                 key_prefix(key), rho_s));
  }
}

void check_bulk_ratio(double bulk_ratio, std::string_view key) {
  // rho_bulk / rho_s is the packing fraction of a loose bed: about 0.55-0.62 for sand.
  if (!(std::isfinite(bulk_ratio) && bulk_ratio > 0.0 && bulk_ratio <= 1.0)) {
    throw InputError(
        fmt::format("{}bulk ratio rho_bulk/rho_s = {} must be in (0, 1] (about 0.55-0.62 for sand)",
                    key_prefix(key), bulk_ratio));
  }
}

void check_non_negative(double value, std::string_view what, std::string_view key) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw InputError(fmt::format("{}{} = {} must be >= 0", key_prefix(key), what, value));
  }
}

void check_volume_fraction(double c, std::string_view key) {
  if (!(std::isfinite(c) && c >= 0.0 && c < 1.0)) {
    throw InputError(
        fmt::format("{}solid volume fraction c = {} must be in [0, 1)", key_prefix(key), c));
  }
}

/// c = X / (1 + X), X = grain volume per clean-fluid volume (header formulas).
double fraction_from_grain_ratio(double x, std::string_view what, std::string_view key) {
  const double c = x / (1.0 + x);
  if (!(c < 1.0)) { // only for absurd X ~ 1e16: c rounds to 1
    throw InputError(
        fmt::format("{}{} gives a solid volume fraction of 1 or more", key_prefix(key), what));
  }
  return c;
}

double from_ppa_k(double ppa, double rho_s, std::string_view key) {
  check_non_negative(ppa, "ppa (lb per US gal of clean fluid)", key);
  check_rho_s(rho_s, key);
  return fraction_from_grain_ratio(ppa * units::ppg / rho_s, fmt::format("{} ppa", ppa), key);
}

double from_mass_k(double kg_per_m3, double rho_s, std::string_view key) {
  check_non_negative(kg_per_m3, "proppant mass per clean-fluid volume (kg/m^3)", key);
  check_rho_s(rho_s, key);
  return fraction_from_grain_ratio(kg_per_m3 / rho_s, fmt::format("{} kg/m^3", kg_per_m3), key);
}

double from_sand_ratio_k(double sand_ratio, double bulk_ratio, std::string_view key) {
  check_non_negative(sand_ratio, "sand ratio", key);
  check_bulk_ratio(bulk_ratio, key);
  return fraction_from_grain_ratio(sand_ratio * bulk_ratio,
                                   fmt::format("sand ratio {}", sand_ratio), key);
}

constexpr std::string_view accepted_forms =
    "accepted: '<c>' or '<c> vf' or '<c*100> %' (solid volume fraction), '<n> ppa' or "
    "'<n> lb/gal' (lb added per US gal of fluid), '<n> kg/m3' (mass added per fluid volume), "
    "'<SR> sand ratio' or '<SR> SR' or '<SR*100> % sand ratio' or '<SR*100> %SR' (sand ratio)";

} // namespace

double from_ppa(double ppa, double rho_s) { return from_ppa_k(ppa, rho_s, {}); }

double to_ppa(double c, double rho_s) {
  check_volume_fraction(c, {});
  check_rho_s(rho_s, {});
  return c / (1.0 - c) * rho_s / units::ppg; // X = c/(1-c), m = X rho_s
}

double from_mass_per_fluid_volume(double kg_per_m3, double rho_s) {
  return from_mass_k(kg_per_m3, rho_s, {});
}

double from_sand_ratio(double sand_ratio, double bulk_ratio) {
  return from_sand_ratio_k(sand_ratio, bulk_ratio, {});
}

double to_sand_ratio(double c, double bulk_ratio) {
  check_volume_fraction(c, {});
  check_bulk_ratio(bulk_ratio, {});
  return c / (1.0 - c) / bulk_ratio; // X = c/(1-c), SR = X / bulk_ratio
}

Parsed parse(std::string_view text, double rho_s, double bulk_ratio, std::string_view key) {
  const std::string hint = fmt::format("; {}", accepted_forms);
  const auto [number, unit] = split_normalised(normalise(text), text, key, hint);
  if (number < 0.0) {
    throw InputError(fmt::format("{}concentration '{}' must not be negative (allowed: >= 0)",
                                 key_prefix(key), text));
  }
  // Concentration words are matched case-insensitively, without spaces and "^":
  // "% sand ratio" -> "%sandratio", "kg/m^3" -> "kg/m3", "PPA" -> "ppa".
  std::string form;
  for (char ch : unit) {
    if (ch != ' ' && ch != '^') form += to_lower(ch);
  }
  const bool percent = !form.empty() && form.front() == '%';
  const std::string word = percent ? form.substr(1) : form;
  const double value = percent ? number / 100.0 : number;

  if (word.empty() || word == "vf") {
    if (!(value < 1.0)) {
      throw InputError(fmt::format(
          "{}solid volume fraction {} from '{}' must be below 1 (0 <= c < 1, i.e. below 100 %)",
          key_prefix(key), value, text));
    }
    return {value, "volume fraction"};
  }
  if (!percent && (word == "ppa" || word == "lb/gal")) {
    return {from_ppa_k(value, rho_s, key), "ppa"};
  }
  if (!percent && word == "kg/m3") {
    return {from_mass_k(value, rho_s, key), "mass per fluid volume"};
  }
  if (word == "sandratio" || word == "sr") {
    return {from_sand_ratio_k(value, bulk_ratio, key), "sand ratio"};
  }
  throw InputError(fmt::format("{}unknown concentration unit '{}' in '{}'; {}", key_prefix(key),
                               unit, text, accepted_forms));
}

} // namespace concentration
} // namespace propdune
