// Lab data reduction of the seed's calibration tests (include/propdune/calib/lab_reduction.hpp).
//
// REF: seed paper (Energies 2020, 13(8), 2099), section 2.1 and 2.2 (1)-(2):
//   Eq. 1  mu_r = F_s / (2 F_n)                                   plate test (rolling friction)
//   Eq. 2  V0 = sqrt(2 g H)                                       free fall onto plate (a)
//   Eq. 3  Vx = sqrt(g S1 S2 (S1 - S2) / (2 (H1 S2 - H2 S1)))     two landing marks on plate (b)
//          Vy = H1 Vx / S1 - g S1 / (2 Vx)
//   Eq. 4  e = |V| cos(45 deg + atan(Vy / Vx)) / (V0 sin 45 deg)  plate (a) at 45 deg
//   Eq. 5  alpha = atan(H / L)                                    collapse test (repose angle)
//   Eq. 6  d_a = 0.9525 d_s + 0.1253 (mm)                         in core/proppant_size.cpp
//   tilt test mu_s = tan(alpha); e_slickwater = 0.4 e_air (refs 34-36 of the seed).
//
// Eq. 3 derivation (checked here because the reducer depends on it): t_i = S_i / Vx, so
// H_i / S_i = Vy / Vx + g S_i / (2 Vx^2). Subtracting the two: H1/S1 - H2/S2 = g (S1 - S2) /
// (2 Vx^2), which is Eq. 3's Vx^2; Vy follows from either mark. H/S grows with S on a falling
// path, so a real solution needs (S1 - S2) and (H1 S2 - H2 S1) of the same sign, both non-zero.
// Swapping the two marks leaves Eq. 3 unchanged, so their order does not matter.
//
// General plate angle theta (derivation in the header): e = (Vx sin theta - Vy cos theta) /
// (V0 cos theta); at theta = 45 deg it is Eq. 4.
#include "propdune/calib/lab_reduction.hpp"

#include <charconv>
#include <cmath>
#include <istream>
#include <sstream>
#include <optional>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"

namespace propdune::calib {
namespace {

constexpr double rad_to_deg = 180.0 / std::numbers::pi;

/// Throws InputError "<context>: <name> = <value> <unit> must be a finite number > 0".
void require_positive(double v, std::string_view context, std::string_view name, std::string_view unit) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw InputError(fmt::format("{}: {} = {}{}{} must be a finite number > 0", context, name, v,
                                 unit.empty() ? "" : " ", unit));
  }
}

/// Plate angle theta (rad) in (0, pi/2).
void require_plate_angle(double theta, std::string_view context) {
  if (!(std::isfinite(theta) && theta > 0.0 && theta < std::numbers::pi / 2.0)) {
    throw InputError(fmt::format("{}: plate angle = {:.6g} deg ({:.6g} rad) must be in (0, 90) deg", context,
                                 theta * rad_to_deg, theta));
  }
}

/// Normal restitution in (0, 1].
void require_restitution(double e, std::string_view context, std::string_view name) {
  if (!(std::isfinite(e) && e > 0.0 && e <= 1.0)) {
    throw InputError(fmt::format("{}: {} = {} must be in (0, 1]", context, name, e));
  }
}

constexpr std::string_view bounce = "bounce test";

void check_bounce_inputs(const BounceMeasurement& m) {
  require_positive(m.H, bounce, "drop height H", "m");
  require_positive(m.H1, bounce, "H1", "m");
  require_positive(m.H2, bounce, "H2", "m");
  require_positive(m.S1, bounce, "S1", "m");
  require_positive(m.S2, bounce, "S2", "m");
  require_positive(m.g, bounce, "gravity g", "m/s^2");
  require_plate_angle(m.plate_angle, bounce);
  if (m.H1 == m.H2) {
    throw InputError(fmt::format("{}: H1 = H2 = {} m: the two plate (b) positions must differ (Eq. 3 needs "
                                 "two different depths)",
                                 bounce, m.H1));
  }
}

/// Eq. 3: Vx^2 = g S1 S2 (S1 - S2) / (2 (H1 S2 - H2 S1)) (m^2/s^2), > 0 or InputError.
double eq3_vx_squared(const BounceMeasurement& m) {
  const double denom = m.H1 * m.S2 - m.H2 * m.S1; // m^2
  const auto where = fmt::format("H1 = {} m, S1 = {} m, H2 = {} m, S2 = {} m", m.H1, m.S1, m.H2, m.S2);
  if (denom == 0.0) {
    throw InputError(fmt::format("{}: no real solution of Eq. 3: H1 S2 - H2 S1 = 0 ({}): the two marks lie "
                                 "on one straight line through the collision point, which a falling path "
                                 "cannot do",
                                 bounce, where));
  }
  const double vx2 = m.g * m.S1 * m.S2 * (m.S1 - m.S2) / (2.0 * denom);
  if (!(std::isfinite(vx2) && vx2 > 0.0)) {
    throw InputError(fmt::format("{}: no real solution of Eq. 3: the radicand Vx^2 = g S1 S2 (S1 - S2) / "
                                 "(2 (H1 S2 - H2 S1)) = {:.6g} m^2/s^2 must be > 0 ({}): on a falling path the "
                                 "deeper plate position throws farther and H/S grows with S (check the "
                                 "ordering of the marks)",
                                 bounce, vx2, where));
  }
  return vx2;
}

} // namespace

// ---- 1. Restitution ---------------------------------------------------------------------------

double impact_speed(double H, double g) {
  require_positive(H, "Eq. 2", "drop height H", "m");
  require_positive(g, "Eq. 2", "gravity g", "m/s^2");
  return std::sqrt(2.0 * g * H); // REF: seed Eq. 2
}

double restitution_eq4(double Vx, double Vy, double V0) {
  require_positive(Vx, "Eq. 4", "Vx", "m/s");
  require_positive(V0, "Eq. 4", "V0", "m/s");
  if (!std::isfinite(Vy)) throw InputError(fmt::format("Eq. 4: Vy = {} m/s must be finite", Vy));
  const double deg45 = std::numbers::pi / 4.0;
  // REF: seed Eq. 4, as printed.
  return std::hypot(Vx, Vy) * std::cos(deg45 + std::atan(Vy / Vx)) / (V0 * std::sin(deg45));
}

double restitution_normal(double Vx, double Vy, double V0, double theta) {
  require_positive(V0, "restitution", "V0", "m/s");
  require_plate_angle(theta, "restitution");
  if (!(std::isfinite(Vx) && std::isfinite(Vy))) {
    throw InputError(fmt::format("restitution: Vx = {} m/s, Vy = {} m/s must be finite", Vx, Vy));
  }
  return (Vx * std::sin(theta) - Vy * std::cos(theta)) / (V0 * std::cos(theta));
}

BounceReduction reduce_bounce(const BounceMeasurement& m) {
  check_bounce_inputs(m);
  BounceReduction r;
  r.V0 = impact_speed(m.H, m.g);                            // Eq. 2
  r.Vx = std::sqrt(eq3_vx_squared(m));                      // Eq. 3
  r.Vy = m.H1 * r.Vx / m.S1 - m.g * m.S1 / (2.0 * r.Vx);    // Eq. 3
  r.speed = std::hypot(r.Vx, r.Vy);
  r.rebound_angle = std::atan(r.Vy / r.Vx);
  const double s = std::sin(m.plate_angle), c = std::cos(m.plate_angle);
  r.normal_in = r.V0 * c;
  r.normal_out = r.Vx * s - r.Vy * c;
  r.tangential_in = r.V0 * s;
  r.tangential_out = r.Vx * c + r.Vy * s;
  r.e = r.normal_out / r.normal_in; // Eq. 4 at 45 deg
  r.tangential_ratio = r.tangential_out / r.tangential_in;
  if (!(r.e > 0.0)) {
    throw InputError(fmt::format("{}: coefficient of restitution e = {:.6g} must be in (0, 1]: the rebound's normal "
                                 "velocity {:.6g} m/s points into plate (a) (rebound {:.6g} deg below the "
                                 "horizontal, plate at {:.6g} deg)",
                                 bounce, r.e, r.normal_out, r.rebound_angle * rad_to_deg,
                                 m.plate_angle * rad_to_deg));
  }
  if (r.e > 1.0) {
    throw InputError(fmt::format("{}: coefficient of restitution e = {:.6g} > 1 (allowed (0, 1]): the rebound's "
                                 "normal velocity {:.6g} m/s exceeds the impact's {:.6g} m/s; check H = {} m and the "
                                 "marks",
                                 bounce, r.e, r.normal_out, r.normal_in, m.H));
  }
  return r;
}

ReboundVelocity rebound_velocity(const BounceModel& m) {
  constexpr std::string_view ctx = "bounce model";
  require_positive(m.V0, ctx, "impact speed V0", "m/s");
  require_restitution(m.e, ctx, "restitution e");
  if (!(std::isfinite(m.tangential_ratio) && m.tangential_ratio >= -1.0 && m.tangential_ratio <= 1.0)) {
    throw InputError(fmt::format("{}: tangential velocity ratio = {} must be in [-1, 1]", ctx, m.tangential_ratio));
  }
  require_plate_angle(m.plate_angle, ctx);
  if (!(m.e + m.tangential_ratio > 0.0)) {
    throw InputError(fmt::format("{}: e + tangential velocity ratio = {} must be > 0 for the rebound to move "
                                 "towards plate (b)",
                                 ctx, m.e + m.tangential_ratio));
  }
  const double s = std::sin(m.plate_angle), c = std::cos(m.plate_angle);
  // v_out = e V0 cos(theta) n + beta V0 sin(theta) t, n = (s, c), t = (c, -s) (x, y-up).
  return {m.V0 * s * c * (m.e + m.tangential_ratio), m.V0 * (m.tangential_ratio * s * s - m.e * c * c)};
}

double landing_distance(const ReboundVelocity& v, double depth, double g) {
  require_positive(depth, "landing distance", "depth", "m");
  require_positive(g, "landing distance", "gravity g", "m/s^2");
  if (!(std::isfinite(v.Vx) && std::isfinite(v.Vy))) {
    throw InputError(fmt::format("landing distance: Vx = {} m/s, Vy = {} m/s must be finite", v.Vx, v.Vy));
  }
  // Positive root of g t^2 / 2 + Vy t - depth = 0, in the form without cancellation.
  const double root = std::sqrt(v.Vy * v.Vy + 2.0 * g * depth);
  const double t = v.Vy >= 0.0 ? 2.0 * depth / (v.Vy + root) : (root - v.Vy) / g;
  return v.Vx * t;
}

BounceLandings predict_landings(const BounceModel& m, double H1, double H2) {
  BounceLandings out;
  out.v = rebound_velocity(m);
  out.S1 = landing_distance(out.v, H1, m.g);
  out.S2 = landing_distance(out.v, H2, m.g);
  return out;
}

double slickwater_restitution(double e_air) {
  require_restitution(e_air, "slickwater restitution", "e (air)");
  return slickwater_restitution_factor * e_air; // REF: seed 2.1.3 and its refs 34-36
}

// ---- 2. Static friction -----------------------------------------------------------------------

double static_friction_from_tilt(double alpha) {
  if (!(std::isfinite(alpha) && alpha >= 0.0 && alpha < std::numbers::pi / 2.0)) {
    throw InputError(fmt::format("tilt test: sliding angle alpha = {:.6g} deg ({:.6g} rad) must be in [0, 90) deg",
                                 alpha * rad_to_deg, alpha));
  }
  return std::tan(alpha); // REF: seed 2.1.1
}

// ---- 3. Rolling friction ----------------------------------------------------------------------

ContactForces plate_test_contact_forces(double sensor_force, double plate_weight, int particles) {
  constexpr std::string_view ctx = "plate test";
  require_positive(sensor_force, ctx, "sensor force", "N");
  require_positive(plate_weight, ctx, "upper plate weight", "N");
  if (particles < 1) {
    throw InputError(fmt::format("{}: number of particles = {} must be >= 1 (3 in the seed)", ctx, particles));
  }
  const double n = static_cast<double>(particles);
  return {sensor_force / n, plate_weight / n};
}

namespace {
/// A ratio of two forces that must be a friction coefficient: finite (1e308 N over 1e-308 N is not).
double force_ratio(double F_s, double F_n, double ratio, std::string_view context) {
  if (!std::isfinite(ratio))
    throw InputError(fmt::format("{}: F_s = {} N over F_n = {} N gives {}: no friction coefficient; give forces "
                                 "of the test's scale",
                                 context, F_s, F_n, ratio));
  return ratio;
}
} // namespace

double rolling_friction_eq1(double F_s, double F_n) {
  require_positive(F_s, "Eq. 1", "tangential force per contact F_s", "N");
  require_positive(F_n, "Eq. 1", "normal force per contact F_n", "N");
  return force_ratio(F_s, F_n, F_s / (2.0 * F_n), "Eq. 1"); // REF: seed Eq. 1, as printed
}

double rolling_friction_eq1(const ContactForces& f) { return rolling_friction_eq1(f.F_s, f.F_n); }

double rolling_friction_torque_balance(double F_s, double F_n) {
  require_positive(F_s, "rolling torque balance", "tangential force per contact F_s", "N");
  require_positive(F_n, "rolling torque balance", "normal force per contact F_n", "N");
  return force_ratio(F_s, F_n, F_s / F_n, "rolling torque balance"); // 2 F_s R = 2 mu_r F_n R (header)
}

double rolling_friction_torque_balance(const ContactForces& f) {
  return rolling_friction_torque_balance(f.F_s, f.F_n);
}

// ---- 4. Repose angle --------------------------------------------------------------------------

double repose_angle(double H, double L) {
  require_positive(H, "Eq. 5", "pile height H", "m");
  require_positive(L, "Eq. 5", "run-out length L", "m");
  return std::atan(H / L); // REF: seed Eq. 5
}

// ---- 5. Sieve groups --------------------------------------------------------------------------

std::vector<double> number_fractions(const SizeDistribution& s) {
  if (s.diameter.empty() || s.diameter.size() != s.mass_fraction.size()) {
    throw InputError(fmt::format("number fractions: {} diameters and {} mass fractions (need as many, >= 1)",
                                 s.diameter.size(), s.mass_fraction.size()));
  }
  std::vector<double> n(s.diameter.size());
  double total = 0.0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double d = s.diameter[i];
    const double w = s.mass_fraction[i];
    require_positive(d, "number fractions", fmt::format("class {} diameter", i + 1), "m");
    if (!(std::isfinite(w) && w >= 0.0)) {
      throw InputError(fmt::format("number fractions: class {} mass fraction = {} must be >= 0", i + 1, w));
    }
    n[i] = w / (d * d * d); // grains per unit mass ~ 1 / d^3
    total += n[i];
  }
  if (!(total > 0.0)) throw InputError("number fractions: all mass fractions are zero");
  for (double& x : n) x /= total;
  return n;
}

SieveReduction reduce_sieve(const std::vector<SieveGroup>& groups, SieveCorrection corr) {
  SieveReduction r;
  r.distribution = from_sieve_groups(groups, corr);
  const auto n = number_fractions(r.distribution);
  for (std::size_t i = 0; i < groups.size(); ++i) {
    r.groups.push_back({groups[i], 0.5 * (groups[i].lower + groups[i].upper), r.distribution.diameter[i],
                        r.distribution.mass_fraction[i], n[i]});
  }
  r.d32 = r.distribution.sauter_mean();
  r.d50 = r.distribution.mass_median();
  r.mass_mean = r.distribution.mass_mean();
  return r;
}

namespace {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

double parse_number(std::string_view text, std::string_view where, std::string_view column) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw InputError(fmt::format("{}: column '{}': '{}' is not a finite number", where, column, text));
  }
  return v;
}

struct CsvColumns {
  std::size_t lower, upper, fraction, count;
};

CsvColumns find_columns(const std::vector<std::string_view>& header, std::string_view where) {
  std::optional<std::size_t> lower, upper, fraction;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "lower_um") lower = i;
    if (header[i] == "upper_um") upper = i;
    if (header[i] == "mass_fraction") fraction = i;
  }
  if (!lower || !upper || !fraction) {
    throw InputError(fmt::format("{}: the header needs the columns lower_um, upper_um, mass_fraction (sieve "
                                 "openings in um, mass fraction 0..1)",
                                 where));
  }
  return {*lower, *upper, *fraction, header.size()};
}

} // namespace

std::vector<SieveGroup> parse_sieve_csv(std::istream& in, std::string_view source) {
  std::vector<SieveGroup> groups;
  std::optional<CsvColumns> cols;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string_view s = trim(line);
    if (s.empty() || s.front() == '#') continue;
    const auto where = fmt::format("{}:{}", source, number);
    const auto fields = split_commas(s);
    if (!cols) {
      cols = find_columns(fields, where);
      continue;
    }
    if (fields.size() != cols->count) {
      throw InputError(fmt::format("{}: {} fields, the header has {}", where, fields.size(), cols->count));
    }
    const double um = 1e-6;
    groups.push_back({parse_number(fields[cols->lower], where, "lower_um") * um,
                      parse_number(fields[cols->upper], where, "upper_um") * um,
                      parse_number(fields[cols->fraction], where, "mass_fraction")});
  }
  if (!cols) throw InputError(fmt::format("{}: no header line (lower_um, upper_um, mass_fraction)", source));
  if (groups.empty()) throw InputError(fmt::format("{}: no sieve groups after the header", source));
  return groups;
}

std::vector<SieveGroup> read_sieve_csv(const std::string& path) {
  // A regular file of at most 1 MiB (a sieve table is a few lines): no device, FIFO or folder.
  std::istringstream in(io::read_regular_file(path, std::size_t{1} << 20, "sieve CSV"));
  return parse_sieve_csv(in, path);
}

} // namespace propdune::calib
