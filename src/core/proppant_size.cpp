// Proppant size distributions (include/propdune/core/proppant_size.hpp).
//
// REF: seed paper (Energies 2020, 13(8), 2099), Sec. 3.1, Tables 2-3 and Eq. 6: 20/40 ceramic
// proppant sieved into four groups; the grains' actual diameter measured under a microscope is
// d_a = 0.9525 d_s + 0.1253 with both diameters in mm (the paper says "m": a typo, since in m
// the intercept would be 12.5 cm). The fit comes from 0.425-0.85 mm grains; far outside that
// range it is an extrapolation.
// REF: ASTM E11 (US standard sieve openings) for the mesh table; API RP 19C / ISO 13503-2 name a
// proppant by the sieves it passes and is retained on.
#include "propdune/core/proppant_size.hpp"

#include "propdune/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace propdune {
namespace {

constexpr double eq6_slope = 0.9525;        // -
constexpr double eq6_intercept_mm = 0.1253; // mm
constexpr double fraction_sum_tolerance = 1e-3;

/// Throws InputError unless `s` is a valid distribution; returns the sum of its fractions.
double checked_total(const SizeDistribution& s) {
  if (s.diameter.empty()) throw InputError("size distribution: no classes");
  if (s.diameter.size() != s.mass_fraction.size()) {
    throw InputError(fmt::format("size distribution: {} diameters but {} mass fractions",
                                 s.diameter.size(), s.mass_fraction.size()));
  }
  double total = 0.0;
  for (std::size_t i = 0; i < s.diameter.size(); ++i) {
    const double d = s.diameter[i];
    const double w = s.mass_fraction[i];
    if (!(std::isfinite(d) && d > 0.0)) {
      throw InputError(
          fmt::format("size distribution: class {} diameter {} m must be > 0", i + 1, d));
    }
    if (!(w >= 0.0 && w <= 1.0)) {
      throw InputError(
          fmt::format("size distribution: class {} mass fraction {} outside [0, 1]", i + 1, w));
    }
    total += w;
  }
  if (!(std::abs(total - 1.0) <= fraction_sum_tolerance)) {
    throw InputError(
        fmt::format("size distribution: mass fractions sum to {}, not 1 (tolerance {})", total,
                    fraction_sum_tolerance));
  }
  return total;
}

std::string micrometres(double metres) { return fmt::format("{:g} um", metres * 1e6); }

struct MeshDef {
  std::string_view name;
  double lower_mm; // opening of the retaining sieve (the larger mesh number)
  double upper_mm; // opening of the passing sieve (the smaller mesh number)
};

// US standard sieve openings (ASTM E11): 12 mesh 1.70 mm, 16: 1.18, 20: 0.850, 30: 0.600,
// 40: 0.425, 50: 0.300, 70: 0.212, 140: 0.106. "100 mesh" proppant is sold as 70/140.
constexpr MeshDef mesh_table[] = {
    {"12/20", 0.850, 1.70},  {"16/30", 0.600, 1.18},  {"20/40", 0.425, 0.850},
    {"30/50", 0.300, 0.600}, {"40/70", 0.212, 0.425}, {"70/140", 0.106, 0.212},
    {"100", 0.106, 0.212},
};

/// "20/40", "20-40", "20–40", " 20 / 40 mesh", "100 Mesh" -> "20/40" / "100".
std::string mesh_key(std::string_view name) {
  std::string s;
  for (std::size_t i = 0; i < name.size();) {
    if (name.substr(i, 3) == "\xE2\x80\x93" || name.substr(i, 3) == "\xE2\x80\x94") { // – —
      s += '-';
      i += 3;
      continue;
    }
    const char ch = name[i++];
    s += (ch >= 'A' && ch <= 'Z') ? static_cast<char>(ch - 'A' + 'a') : ch;
  }
  std::erase_if(s, [](char ch) { return ch == ' ' || ch == '\t'; });
  if (s.ends_with("mesh")) s.erase(s.size() - 4);
  while (!s.empty() && s.back() == '-') s.pop_back(); // "20/40-mesh"
  std::replace(s.begin(), s.end(), '-', '/');
  return s;
}

} // namespace

double eq6_actual_diameter(double sieve_diameter_m) {
  if (!(std::isfinite(sieve_diameter_m) && sieve_diameter_m > 0.0)) {
    throw InputError(fmt::format("Eq. 6: sieve diameter {} m must be positive", sieve_diameter_m));
  }
  const double d_s_mm = sieve_diameter_m * 1e3; // Eq. 6 is fitted in mm
  return (eq6_slope * d_s_mm + eq6_intercept_mm) * 1e-3;
}

double SizeDistribution::sauter_mean() const {
  const double total = checked_total(*this);
  double sum_w_over_d = 0.0;
  for (std::size_t i = 0; i < diameter.size(); ++i) sum_w_over_d += mass_fraction[i] / diameter[i];
  return total / sum_w_over_d; // fractions normalised by their sum (within 1e-3 of 1)
}

double SizeDistribution::mass_mean() const {
  const double total = checked_total(*this);
  double sum_w_d = 0.0;
  for (std::size_t i = 0; i < diameter.size(); ++i) sum_w_d += mass_fraction[i] * diameter[i];
  return sum_w_d / total;
}

double SizeDistribution::largest_diameter() const {
  const auto& highs = upper.empty() ? diameter : upper;
  return highs.empty() ? 0.0 : *std::max_element(highs.begin(), highs.end());
}

// Convention for d50: classes with mass are sorted by diameter; each class is a point
// (d_i, F_i) of the cumulative mass-finer curve at its own mid-mass, F_i = sum_{j<i} w_j + w_i/2
// (w normalised to sum 1). d50 interpolates linearly in d between the two points around
// F = 0.5. One class gives its diameter; two equal classes give their arithmetic mean. With
// two or more classes holding mass, F_1 < 0.5 < F_n, so no extrapolation is needed.
double SizeDistribution::mass_median() const {
  const double total = checked_total(*this);
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < diameter.size(); ++i) {
    if (mass_fraction[i] > 0.0) order.push_back(i);
  }
  std::sort(order.begin(), order.end(),
            [this](std::size_t a, std::size_t b) { return diameter[a] < diameter[b]; });
  double below = 0.0;  // mass fraction of the classes before the current one
  double prev_F = 0.0; // F of the previous point
  double prev_d = 0.0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double w = mass_fraction[order[k]] / total;
    const double d = diameter[order[k]];
    const double F = below + 0.5 * w;
    if (F >= 0.5) {
      if (k == 0) return d; // only when this class holds all the mass
      return prev_d + (0.5 - prev_F) / (F - prev_F) * (d - prev_d);
    }
    below += w;
    prev_F = F;
    prev_d = d;
  }
  return prev_d; // not reached: the last point has F >= 0.5 whenever F_1 < 0.5
}

SizeDistribution monodisperse(double d) {
  if (!(std::isfinite(d) && d > 0.0)) {
    throw InputError(fmt::format("proppant diameter {} m must be positive", d));
  }
  return {{d}, {1.0}, {d}, {d}};
}

namespace {
constexpr double kMinSieveOpening = 1e-6; // m: 1 um
constexpr double kMaxSieveOpening = 0.1;  // m: 100 mm
} // namespace

SizeDistribution from_sieve_groups(const std::vector<SieveGroup>& groups, SieveCorrection corr) {
  if (groups.empty()) throw InputError("sieve groups: none given");
  double total = 0.0;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const auto& g = groups[i];
    if (!(std::isfinite(g.lower) && std::isfinite(g.upper) && g.lower >= 0.0 &&
          g.lower < g.upper)) {
      throw InputError(fmt::format(
          "sieve group {} ({} to {}): the lower opening must be >= 0 and below the upper one",
          i + 1, micrometres(g.lower), micrometres(g.upper)));
    }
    // Openings of a sieve stack, with room: beyond them d^3 (the number fractions) under- or
    // overflows, and no proppant is that size.
    if (!(g.upper >= kMinSieveOpening && g.upper <= kMaxSieveOpening)) {
      throw InputError(fmt::format("sieve group {} ({} to {}): the upper opening must lie in {} .. {}", i + 1,
                                   micrometres(g.lower), micrometres(g.upper), micrometres(kMinSieveOpening),
                                   micrometres(kMaxSieveOpening)));
    }
    if (!(g.mass_fraction >= 0.0 && g.mass_fraction <= 1.0)) {
      throw InputError(fmt::format("sieve group {} ({} to {}): mass fraction {} outside [0, 1]{}",
                                   i + 1, micrometres(g.lower), micrometres(g.upper),
                                   g.mass_fraction,
                                   g.mass_fraction > 1.0 ? " (give fractions, not %)" : ""));
    }
    total += g.mass_fraction;
  }
  if (!(std::abs(total - 1.0) <= fraction_sum_tolerance)) {
    throw InputError(fmt::format("sieve groups: mass fractions sum to {}, not 1 (tolerance {})",
                                 total, fraction_sum_tolerance));
  }
  // The range bounds go through Eq. 6 without its positivity check: a pan group has a lower
  // opening of 0, which Eq. 6 maps to its intercept (an extrapolation of the fit).
  const auto corrected_bound = [corr](double opening) {
    return corr == SieveCorrection::paper_eq6
               ? (eq6_slope * (opening * 1e3) + eq6_intercept_mm) * 1e-3
               : opening;
  };
  SizeDistribution out;
  for (const auto& g : groups) {
    const double sieve_d = 0.5 * (g.lower + g.upper); // arithmetic mid of the two openings
    out.diameter.push_back(corr == SieveCorrection::paper_eq6 ? eq6_actual_diameter(sieve_d)
                                                              : sieve_d);
    out.mass_fraction.push_back(g.mass_fraction / total); // exact sum 1
    out.lower.push_back(corrected_bound(g.lower));
    out.upper.push_back(corrected_bound(g.upper));
  }
  return out;
}

double MeshRange::median() const { return std::sqrt(lower * upper); }

MeshRange mesh_range(std::string_view name) {
  const std::string key = mesh_key(name);
  for (const auto& m : mesh_table) {
    if (m.name == key) return {m.lower_mm * 1e-3, m.upper_mm * 1e-3};
  }
  std::string known;
  for (const auto& n : known_meshes()) known += (known.empty() ? "" : ", ") + n;
  throw InputError(fmt::format("unknown proppant mesh '{}'; known: {} (also written '20-40' or "
                               "'20/40 mesh')",
                               name, known));
}

std::vector<std::string> known_meshes() {
  std::vector<std::string> out;
  for (const auto& m : mesh_table) out.emplace_back(m.name);
  return out;
}

} // namespace propdune
