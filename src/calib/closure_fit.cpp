// The ROM's closures fitted to periodic bedload cells in the ROM's own variables
// (calib/closure_fit.hpp; docs/design.md section 6).
#include "propdune/calib/closure_fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "propdune/core/build_info.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"


namespace propdune::calib {

using nlohmann::json;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// The reference angle's transform: phi = lo + span s(t), s the logistic function.
constexpr double kAngleLo = 5.0, kAngleSpan = 80.0; // deg: (5, 85)
// A sweep.json is a small file (12 to a few hundred runs with the resolved inputs).
constexpr std::size_t kMaxSweepBytes = std::size_t{16} << 20;
// Starts where the base set has no such law (K = 0, e.g. the "paper" set): the literature values
// of default.toml (Meyer-Peter & Mueller 1948; seed Eq. 27).
constexpr double kStartSaltationK = 8.0, kStartCreepK = 1.0;

double logistic(double t) { return 1.0 / (1.0 + std::exp(-t)); }

bool known_free(std::string_view n) { return n == kFitSaltationK || n == kFitCreepK || n == kFitReferenceAngle; }

/// The fit's parameter t of a coefficient value, and back.
double to_parameter(std::string_view name, double v) {
  if (name == kFitReferenceAngle) {
    const double s = (v - kAngleLo) / kAngleSpan;
    return std::log(s / (1.0 - s));
  }
  return std::log(v);
}
double from_parameter(std::string_view name, double t) {
  if (name == kFitReferenceAngle) return kAngleLo + kAngleSpan * logistic(t);
  return std::exp(t);
}
/// d(value)/dt, for the delta method.
double derivative(std::string_view name, double t) {
  if (name == kFitReferenceAngle) {
    const double s = logistic(t);
    return kAngleSpan * s * (1.0 - s);
  }
  return std::exp(t);
}

/// The declared bounds of a coefficient in a closure-set file (closure_set_spec()).
std::pair<double, double> declared_bounds(std::string_view name) {
  const auto dot = name.find('.');
  const auto table = name.substr(0, dot), key = name.substr(dot + 1);
  for (const auto& t : closures::closure_set_spec())
    if (t.name == table)
      for (const auto& p : t.params)
        if (p.key == key) return {p.min, p.max};
  return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
}

double sqrt_rgd3(const CellObservation& o) {
  const double d = o.c.proppant.diameter();
  const double R = o.c.proppant.density / o.c.fluid.density - 1.0;
  return std::sqrt(R * o.c.numerics.gravity * d * d * d);
}

closures::InputRange widen(const closures::InputRange& r, double v, bool first) {
  return first ? closures::InputRange{v, v} : closures::InputRange{std::min(r.min, v), std::max(r.max, v)};
}

} // namespace

std::vector<std::string> default_free_coefficients() {
  return {std::string(kFitSaltationK), std::string(kFitCreepK), std::string(kFitReferenceAngle)};
}

void set_coefficient(closures::ClosureSet& set, std::string_view name, double v) {
  if (name == kFitSaltationK) set.saltation_K = v;
  else if (name == kFitCreepK) set.creep_K = v;
  else if (name == kFitReferenceAngle) set.shields_reference_angle = v * kDeg;
  else throw InputError(fmt::format("closure fit: '{}' is not a coefficient the fit may free ({}, {}, {})",
                                    printable(name), kFitSaltationK, kFitCreepK, kFitReferenceAngle));
}

double coefficient(const closures::ClosureSet& set, std::string_view name) {
  if (name == kFitSaltationK) return set.saltation_K;
  if (name == kFitCreepK) return set.creep_K;
  if (name == kFitReferenceAngle) return set.shields_reference_angle / kDeg;
  throw InputError(fmt::format("closure fit: '{}' is not a coefficient the fit may free ({}, {}, {})", printable(name),
                               kFitSaltationK, kFitCreepK, kFitReferenceAngle));
}

Case rom_case_of_cell(const Case& c, const BedloadResult& r) {
  if (!(r.height > 0 && r.aperture > 0 && r.length > 0 && r.packed_height > 0 && r.packed_height < r.height &&
        r.flow_rate >= 0 && std::isfinite(r.flow_rate)))
    throw InputError(fmt::format("closure fit: a bedload result without the cell's geometry (height {} m, aperture "
                                 "{} m, length {} m, packed height {} m, flow rate {} m^2/s): allowed a packed height "
                                 "in (0, height), positive sizes and a flow rate >= 0",
                                 r.height, r.aperture, r.length, r.packed_height, r.flow_rate));
  Case rc = c;
  rc.slot.height = r.height;
  rc.slot.aperture = r.aperture;
  rc.slot.length = r.length;
  rc.slot.well = WellType::vertical; // no jet: the cell is far from any perforation
  rc.schedule.clear();
  rc.numerics.cells = 1; // local() only; the model's grid is not used
  return rc;
}

CellPrediction predict_cell(const Case& c, const BedloadResult& r, const closures::ClosureSet& set) {
  const Case rc = rom_case_of_cell(c, r);
  const rom::SlotModel model(rc, set);
  CellPrediction p;
  p.bank_height = r.packed_height;
  p.flow = r.flow_rate * r.aperture;
  p.local = model.local(p.bank_height, 0.0, p.flow, rc.slot.length);
  p.availability = model.availability(p.bank_height);
  if (!(p.availability > 0))
    throw InputError(fmt::format("closure fit: a packed height of {} m gives the ROM no bed (availability 0)",
                                 r.packed_height));
  p.flux = (p.local.q_salt + p.local.q_creep) / p.availability;
  p.friction = model.channel_friction(p.bank_height, p.flow);
  return p;
}

std::string_view repose_angle_name(ReposeAngle a) { return a == ReposeAngle::eq5 ? "eq5" : "surface-fit"; }

ReposeSweepData read_repose_sweep_runs(const std::filesystem::path& file, ReposeAngle angle) {
  ReposeSweepData d;
  d.file = file.string();
  d.angle = angle;
  const std::string name = printable(file.string());
  json j;
  try {
    j = json::parse(io::read_regular_file(file, kMaxSweepBytes, "repose sweep"));
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a repose sweep's sweep.json ({})", name, e.what()));
  }
  if (!j.is_object() || !j.contains("runs") || !j.at("runs").is_array())
    throw InputError(fmt::format("{}: no 'runs' array: not the sweep.json of propdune calibrate repose-sweep", name));
  // The cell of every run: the faces' friction, the grains' diameter and the cell's depth, from the
  // sweep's resolved inputs (SI values as text).
  auto resolved = [&](const char* key) {
    if (j.contains("resolved_inputs") && j.at("resolved_inputs").is_array())
      for (const json& p : j.at("resolved_inputs"))
        if (p.is_object() && p.contains("key") && p.at("key").is_string() && p.at("key").get<std::string>() == key &&
            p.contains("value") && p.at("value").is_string()) {
          const std::string v = p.at("value").get<std::string>();
          char* end = nullptr;
          const double x = std::strtod(v.c_str(), &end);
          if (end != v.c_str() && *end == '\0' && std::isfinite(x) && x >= 0) return x;
          throw InputError(fmt::format("{}: resolved input '{}' = '{}' is not a finite number >= 0", name, key,
                                       printable(v)));
        }
    throw InputError(fmt::format("{}: no resolved input '{}': not the sweep.json of propdune calibrate repose-sweep",
                                 name, key));
  };
  const double mu_w = resolved("contacts.pw_static_friction"), diameter = resolved("proppant.diameter"),
               depth = resolved("repose.cell_depth");
  if (!(depth > 0 && diameter > 0))
    throw InputError(fmt::format("{}: proppant.diameter {} m and repose.cell_depth {} m: allowed both > 0", name,
                                 diameter, depth));
  const double confinement = mu_w * diameter / depth;
  const json& runs = j.at("runs");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const json& r = runs[i];
    auto number = [&](const char* key) {
      if (!r.is_object() || !r.contains(key) || !r.at(key).is_number() || !std::isfinite(r.at(key).get<double>()))
        throw InputError(fmt::format("{}: runs[{}]: '{}' is missing or not a finite number", name, i, key));
      return r.at(key).get<double>();
    };
    ReposeObservation o{number("mu_s"), number("mu_r"),
                        number(angle == ReposeAngle::eq5 ? "angle_eq5_deg" : "angle_fit_deg"), confinement};
    if (!r.contains("at_rest") || !r.at("at_rest").is_boolean())
      throw InputError(fmt::format("{}: runs[{}]: 'at_rest' is missing or not true or false", name, i));
    if (o.mu_r < 0) throw InputError(fmt::format("{}: runs[{}]: mu_r = {} is negative", name, i, o.mu_r));
    if (o.mu_s < 0) throw InputError(fmt::format("{}: runs[{}]: mu_s = {} is negative", name, i, o.mu_s));
    if (!(o.angle_deg > 0 && o.angle_deg < 90))
      throw InputError(fmt::format("{}: runs[{}]: the angle {} deg is outside (0, 90) deg", name, i, o.angle_deg));
    if (r.at("at_rest").get<bool>()) d.runs.push_back(o);
    else ++d.excluded; // a pile still moving has no angle of repose
  }
  return d;
}

ReposeSweepData read_repose_sweeps(const std::vector<std::filesystem::path>& files, ReposeAngle angle) {
  ReposeSweepData all;
  all.angle = angle;
  for (std::size_t k = 0; k < files.size(); ++k) {
    const auto& f = files[k];
    for (std::size_t m = 0; m < k; ++m)
      if (std::filesystem::absolute(files[m]).lexically_normal() == std::filesystem::absolute(f).lexically_normal())
        throw InputError(fmt::format("[repose] sweep: {} is listed twice (its runs would count twice)",
                                     printable(f.string())));
    ReposeSweepData one = read_repose_sweep_runs(f, angle);
    all.runs.insert(all.runs.end(), one.runs.begin(), one.runs.end());
    all.excluded += one.excluded;
    if (!all.file.empty()) all.file += ", ";
    all.file += one.file;
  }
  return all;
}

ReposeLawFit fit_repose_law(const ReposeSweepData& data) {
  ReposeLawFit out;
  out.confinement_min = out.confinement_max = data.runs.empty() ? 0.0 : data.runs[0].confinement;
  for (const auto& r : data.runs) {
    out.confinement_min = std::min(out.confinement_min, r.confinement);
    out.confinement_max = std::max(out.confinement_max, r.confinement);
  }
  // The wall term needs runs in two cells at least, 10 % apart in mu_w d / W (two sweeps of one cell,
  // their values apart by rounding, would leave c_w undetermined).
  out.wall_fitted = out.confinement_max > out.confinement_min * 1.1;
  if (!data.runs.empty()) {
    out.mu_s_range = {data.runs[0].mu_s, data.runs[0].mu_s};
    out.mu_r_range = {data.runs[0].mu_r, data.runs[0].mu_r};
    for (const auto& r : data.runs) {
      out.mu_s_range = {std::min(out.mu_s_range.min, r.mu_s), std::max(out.mu_s_range.max, r.mu_s)};
      out.mu_r_range = {std::min(out.mu_r_range.min, r.mu_r), std::max(out.mu_r_range.max, r.mu_r)};
    }
  }
  const std::size_t n_coef = out.wall_fitted ? 4 : 3;
  if (data.runs.size() < n_coef + 1)
    throw InputError(fmt::format("{}: {} runs at rest ({} not): the repose law's {} coefficients and their errors "
                                 "need at least {}",
                                 printable(data.file), data.runs.size(), data.excluded, n_coef, n_coef + 1));
  LeastSquaresProblem pr;
  pr.names = {"repose.a0_deg", "repose.a1_deg", "repose.a2_deg"};
  pr.initial = {20.0, 0.0, 0.0}; // linear in the coefficients: any start converges
  for (const auto& r : data.runs) pr.observed.push_back(r.angle_deg);
  pr.model = [&data](const std::vector<double>& p, std::size_t i) {
    return p[0] + p[1] * data.runs[i].mu_s + p[2] * std::sqrt(data.runs[i].mu_r);
  };
  if (out.wall_fitted) {
    // tan phi = tan phi_r + c_w x (closures::ClosureSet::repose_angle): nonlinear in a0..a2, from
    // the unconfined start c_w = 0. repose_angle also clamps phi_r to 5..60 deg and phi to 60 deg;
    // the model does not, which is the same wherever the sweeps' angles lie (5..60 deg).
    pr.names.push_back("repose.wall_coefficient");
    pr.initial.push_back(0.0);
    pr.model = [&data](const std::vector<double>& p, std::size_t i) {
      const auto& r = data.runs[i];
      const double phi_r = (p[0] + p[1] * r.mu_s + p[2] * std::sqrt(r.mu_r)) * kDeg;
      return std::atan(std::tan(phi_r) + p[3] * r.confinement) / kDeg;
    };
  }
  // The sweep's angles have no stated error: the scatter is estimated from the residuals.
  const auto f = fit_least_squares(pr);
  out.a0 = f.value[0], out.a1 = f.value[1], out.a2 = f.value[2];
  out.a0_se = f.standard_error[0], out.a1_se = f.standard_error[1], out.a2_se = f.standard_error[2];
  if (out.wall_fitted) {
    out.wall = f.value[3], out.wall_se = f.standard_error[3];
    if (!(out.wall >= 0))
      throw SolverError(fmt::format("{}: the repose law's wall coefficient came out {:.4g} +- {:.2g}, below 0: the "
                                    "runs do not steepen with confinement, so the wall term does not describe them",
                                    printable(data.file), out.wall, out.wall_se));
  }
  out.rms_deg = f.rms;
  out.runs = data.runs.size();
  out.excluded = data.excluded;
  out.source = data.file;
  out.angle = data.angle;
  return out;
}

ClosureFit fit_closures(const closures::ClosureSet& base, const std::vector<CellObservation>& cells,
                        const ClosureFitOptions& opt) {
  const std::vector<std::string> free = opt.free.empty() ? default_free_coefficients() : opt.free;
  for (std::size_t j = 0; j < free.size(); ++j) {
    if (!known_free(free[j]))
      throw InputError(fmt::format("fit.free: '{}' is not a coefficient the fit may free; allowed: {}, {}, {}",
                                   printable(free[j]), kFitSaltationK, kFitCreepK, kFitReferenceAngle));
    if (std::count(free.begin(), free.end(), free[j]) > 1)
      throw InputError(fmt::format("fit.free: '{}' is named twice", printable(free[j])));
  }
  if (!(opt.relative_floor >= 0 && opt.relative_floor < 1))
    throw InputError(fmt::format("fit.relative_floor: {} is out of range: allowed 0 .. 1 (exclusive)",
                                 opt.relative_floor));
  if (!(opt.no_transport_flux_star > 0 && opt.no_transport_flux_star < 1))
    throw InputError(fmt::format("closure fit: no-transport resolution q*_0 = {}: allowed 0 .. 1 (exclusive)",
                                 opt.no_transport_flux_star));
  if (cells.empty()) throw InputError("closure fit: no runs to fit");
  if (!(opt.static_base_diameters >= 0 && opt.static_base_diameters <= kMaxStaticBaseDiameters))
    throw InputError(fmt::format("fit.static_base_diameters: {} is out of range: allowed 0 .. {}",
                                 opt.static_base_diameters, kMaxStaticBaseDiameters));
  for (const auto& [name, value] : opt.fixed) {
    if (!known_free(name))
      throw InputError(fmt::format("fit.fixed: '{}' is not a coefficient the fit may set; allowed: {}, {}, {}",
                                   printable(name), kFitSaltationK, kFitCreepK, kFitReferenceAngle));
    if (std::find(free.begin(), free.end(), name) != free.end())
      throw InputError(fmt::format("fit.fixed: '{}' is also free (fit.free, or every coefficient when fit.free is "
                                   "not given): a coefficient is fitted or fixed, not both",
                                   printable(name)));
    const auto [lo, hi] = declared_bounds(name);
    if (!(value >= lo && value <= hi))
      throw InputError(fmt::format("fit.fixed.{}: {} is out of range: allowed {} .. {}", name, value, lo, hi));
  }

  ClosureFit out;
  out.base_set = base.name;
  out.relative_floor = opt.relative_floor;
  out.no_transport_flux_star = opt.no_transport_flux_star;
  out.static_base_diameters = opt.static_base_diameters;
  closures::ClosureSet set = base;
  for (const auto& [name, value] : opt.fixed) set_coefficient(set, name, value);
  out.fixed = opt.fixed;
  if (opt.repose) {
    set.repose_a0 = opt.repose->a0;
    set.repose_a1 = opt.repose->a1;
    set.repose_a2 = opt.repose->a2;
    set.repose_wall = opt.repose->wall; // 0 where one confinement cannot fit it
    out.repose = opt.repose;
  }

  // The validity rule (see the header): the static base under each cell's transport layer.
  std::vector<double> static_base(cells.size(), 0.0);
  std::vector<bool> excluded(cells.size(), false), transport(cells.size(), false);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& o = cells[i];
    transport[i] = o.r.flux / sqrt_rgd3(o) >= opt.no_transport_flux_star;
    if (!transport[i]) continue;
    static_base[i] = (o.r.transport_layer_bottom - bedload_floor_top(o.c)) / o.c.proppant.diameter();
    excluded[i] = opt.static_base_diameters > 0 && static_base[i] < opt.static_base_diameters;
  }

  // Observations and their weights.
  LeastSquaresProblem pr;
  std::vector<double> sigma;
  for (const auto& o : cells) {
    const BedloadResult& r = o.r;
    if (!std::isfinite(r.flux) || !(r.flux_stderr >= 0) || !std::isfinite(r.flux_stderr))
      throw InputError(fmt::format("closure fit: run {}: flux {} m^2/s, standard error {} m^2/s: not a measurement",
                                   printable(o.id), r.flux, r.flux_stderr));
    const double floor_abs = opt.no_transport_flux_star * sqrt_rgd3(o);
    const double s = std::max(std::hypot(r.flux_stderr, opt.relative_floor * r.flux), floor_abs);
    pr.observed.push_back(r.flux);
    pr.scale.push_back(std::max(std::abs(r.flux), floor_abs)); // a cell without transport: its q at q*_0
    sigma.push_back(s);
  }
  pr.sigma = sigma;
  for (const auto& n : free) {
    pr.names.push_back(n);
    double start = coefficient(set, n);
    if (n == kFitSaltationK && !(start > 0)) start = kStartSaltationK;
    if (n == kFitCreepK && !(start > 0)) start = kStartCreepK;
    if (n == kFitReferenceAngle) start = std::clamp(start, kAngleLo + 1.0, kAngleLo + kAngleSpan - 1.0);
    pr.initial.push_back(to_parameter(n, start));
  }
  // The model: the ROM's own local transport with the set's free coefficients at p.
  pr.model = [&](const std::vector<double>& p, std::size_t i) {
    closures::ClosureSet s = set;
    for (std::size_t j = 0; j < free.size(); ++j) set_coefficient(s, free[j], from_parameter(free[j], p[j]));
    return predict_cell(cells[i].c, cells[i].r, s).flux;
  };

  const HoldOutFit hf = fit_with_hold_out(pr, opt.hold_out, excluded);
  const LeastSquaresFit& f = hf.fit;
  // The errors' scale (see the header): chi^2 / dof over the fitted cells that carry transport. A
  // cell without any is weighted by the no-transport floor, far above its scatter (its flux is 0 and
  // so is the law's): it adds nothing to chi^2, and counted in the dof it would dilute the ratio
  // (the review of 2026-12-25: `dem`'s 107.6 over all 33 fitted cells, 144.5 over the 25 with
  // transport). Where too few carry transport to estimate it, all fitted cells.
  double chi2_transport = 0;
  std::size_t n_transport = 0;
  for (std::size_t k = 0; k < hf.kept.size(); ++k) {
    const std::size_t i = hf.kept[k];
    if (!transport[i]) continue;
    chi2_transport += std::pow(f.residual[k] / sigma[i], 2);
    ++n_transport;
  }
  const std::size_t n_free = free.size();
  const double birge2 = n_transport > n_free ? std::max(1.0, chi2_transport / static_cast<double>(n_transport - n_free))
                        : f.dof > 0         ? std::max(1.0, f.chi2 / static_cast<double>(f.dof))
                                            : 1.0;
  for (std::size_t j = 0; j < free.size(); ++j) {
    const double v = from_parameter(free[j], f.value[j]);
    const double se = std::abs(derivative(free[j], f.value[j])) * f.standard_error[j] * std::sqrt(birge2);
    const auto [lo, hi] = declared_bounds(free[j]);
    if (!(v >= lo && v <= hi))
      throw SolverError(fmt::format("closure fit: {} = {:.6g} (+- {:.3g}) lies outside what a closure set may hold "
                                    "({} .. {}): the matrix does not support the ROM's law there",
                                    free[j], v, se, lo, hi));
    set_coefficient(set, free[j], v);
    out.coefficients.push_back({free[j], v, se, from_parameter(free[j], pr.initial[j])});
  }
  out.covariance.assign(free.size(), std::vector<double>(free.size(), 0.0));
  for (std::size_t j = 0; j < free.size(); ++j)
    for (std::size_t k = 0; k < free.size(); ++k)
      out.covariance[j][k] =
          birge2 * derivative(free[j], f.value[j]) * derivative(free[k], f.value[k]) * f.covariance[j][k];
  out.set = set;
  out.rms = f.rms;
  out.chi2 = f.chi2;
  out.dof = f.dof;
  out.chi2_per_dof = f.dof > 0 ? f.chi2 / static_cast<double>(f.dof) : 0.0;
  out.iterations = f.iterations;
  out.hold_out_rms = hf.held_rms;
  out.hold_out_max_relative = hf.held_max_relative;
  if (!hf.held.empty()) out.hold_out_worst_id = cells[hf.held_worst].id;
  for (std::size_t i : hf.kept) out.fitted_ids.push_back(cells[i].id);
  for (std::size_t i : hf.held) out.held_ids.push_back(cells[i].id);
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (excluded[i]) out.excluded_ids.push_back(cells[i].id);

  // The base set as it stands, on the same runs and weights.
  {
    double sum2 = 0, chi2 = 0, held2 = 0;
    for (std::size_t i : hf.kept) {
      const double r = cells[i].r.flux - predict_cell(cells[i].c, cells[i].r, base).flux;
      sum2 += r * r;
      chi2 += (r / sigma[i]) * (r / sigma[i]);
    }
    for (std::size_t i : hf.held) {
      const double r = cells[i].r.flux - predict_cell(cells[i].c, cells[i].r, base).flux;
      held2 += r * r;
      if (std::abs(r) / pr.scale[i] >= out.base_error.hold_out_max_relative) {
        out.base_error.hold_out_max_relative = std::abs(r) / pr.scale[i];
        out.base_error.hold_out_worst_id = cells[i].id;
      }
    }
    if (!hf.kept.empty()) out.base_error.rms = std::sqrt(sum2 / static_cast<double>(hf.kept.size()));
    if (!hf.kept.empty()) out.base_error.chi2_per_point = chi2 / static_cast<double>(hf.kept.size());
    if (!hf.held.empty()) out.base_error.hold_out_rms = std::sqrt(held2 / static_cast<double>(hf.held.size()));
  }

  // Every run at the fitted coefficients, and the range the runs used cover.
  closures::SetInputRange& rg = out.range;
  bool first = true;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& o = cells[i];
    const auto p = predict_cell(o.c, o.r, set);
    const double d = o.c.proppant.diameter();
    CellFitRow row;
    row.id = o.id;
    row.excluded = excluded[i];
    row.held_out = !excluded[i] && opt.hold_out.held_out(i);
    row.static_base = static_base[i];
    row.flux = o.r.flux;
    row.flux_stderr = o.r.flux_stderr;
    row.flux_star = o.r.flux / sqrt_rgd3(o);
    row.no_transport = row.flux_star < opt.no_transport_flux_star;
    row.gap_diameters = o.r.packed_gap / d; // the ROM's open gap H - h
    row.flow_rate = o.r.flow_rate;
    row.shields_cell = o.r.shields;
    row.u_star_cell = o.r.u_star;
    row.sigma = sigma[i];
    row.rom_shields = p.local.theta;
    row.rom_critical_shields = p.local.theta_c;
    row.rom_u_star = p.local.u_star;
    row.predicted = p.flux;
    row.residual = o.r.flux - p.flux;
    const double rho_f = o.c.fluid.density;
    row.cell_pressure_gradient = o.r.pressure_gradient;
    row.rom_pressure_gradient = rho_f * p.friction.pressure_gradient_over_rho;
    row.cell_bed_shear = o.r.bed_shear;
    row.rom_bed_shear = rho_f * p.friction.tau_bank_over_rho;
    out.rows.push_back(row);
    if (excluded[i]) continue;
    const Contacts& k = o.c.contacts;
    rg.gap_diameters = widen(rg.gap_diameters, row.gap_diameters, first);
    rg.flow_rate = widen(rg.flow_rate, row.flow_rate, first);
    rg.rom_shields = widen(rg.rom_shields, row.rom_shields, first);
    rg.density_ratio = widen(rg.density_ratio, o.c.proppant.density / o.c.fluid.density, first);
    rg.diameter_aperture = widen(rg.diameter_aperture, d / o.r.aperture, first);
    rg.pp_static_friction = widen(rg.pp_static_friction, k.pp_static_friction, first);
    rg.pp_rolling_friction = widen(rg.pp_rolling_friction, k.pp_rolling_friction, first);
    rg.pp_restitution = widen(rg.pp_restitution, k.pp_restitution, first);
    rg.pw_static_friction = widen(rg.pw_static_friction, k.pw_static_friction, first);
    rg.pw_rolling_friction = widen(rg.pw_rolling_friction, k.pw_rolling_friction, first);
    rg.pw_restitution = widen(rg.pw_restitution, k.pw_restitution, first);
    first = false;
  }
  return out;
}

closures::SetProvenance fit_provenance(const std::filesystem::path& matrix) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return {PROPDUNE_VERSION, std::string(build_commit()), std::filesystem::absolute(matrix).lexically_normal().string(), date,
          {}};
}

namespace {

toml::table& table_of(toml::table& root, std::string_view name) {
  if (toml::table* t = root[name].as_table()) return *t;
  root.insert_or_assign(name, toml::table{});
  return *root[name].as_table();
}

toml::array range_array(const closures::InputRange& r) { return toml::array{r.min, r.max}; }

toml::array id_array(const std::vector<std::string>& ids) {
  toml::array a;
  for (const auto& id : ids) a.push_back(id);
  return a;
}

} // namespace

std::string fitted_set_toml(const ClosureFit& fit, std::string_view base_text, const closures::SetProvenance& prov,
                            std::string_view name, std::string_view description) {
  toml::table root;
  try {
    root = toml::parse(base_text, std::string_view("base closure set"));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("base closure set: malformed TOML at line {}: {}", e.source().begin.line,
                                 printable(e.description())));
  }
  // Fitted values replace the base's; the rest is the base set's as it stands.
  std::string fitted;
  for (const auto& c : fit.coefficients) {
    const auto dot = c.name.find('.');
    table_of(root, c.name.substr(0, dot)).insert_or_assign(c.name.substr(dot + 1), c.value);
    fitted += fmt::format("{}{} = {:.6g} +- {:.2g}", fitted.empty() ? "" : ", ", c.name, c.value, c.standard_error);
  }
  for (const auto& [cname, value] : fit.fixed) {
    const auto dot = cname.find('.');
    table_of(root, cname.substr(0, dot)).insert_or_assign(cname.substr(dot + 1), value);
    fitted += fmt::format("{}{} held at {:.6g}", fitted.empty() ? "" : ", ", cname, value);
  }
  toml::table& repose = table_of(root, "repose");
  std::string repose_words = fmt::format("repose law from the base set '{}'", fit.base_set);
  if (fit.repose) {
    repose.insert_or_assign("a0_deg", fit.repose->a0);
    repose.insert_or_assign("a1_deg", fit.repose->a1);
    repose.insert_or_assign("a2_deg", fit.repose->a2);
    repose.insert_or_assign("wall_coefficient", fit.repose->wall);
    repose_words = fmt::format(
        "repose law fitted to the {} angles of {} collapse runs at rest of {} (rms {:.2g} deg){}",
        repose_angle_name(fit.repose->angle), fit.repose->runs, fit.repose->source, fit.repose->rms_deg,
        fit.repose->wall_fitted
            ? fmt::format(", with its wall term over mu_w d / W = {:.3g} .. {:.3g}", fit.repose->confinement_min,
                          fit.repose->confinement_max)
            : fmt::format(", all at mu_w d / W = {:.3g} (no wall term fitted)", fit.repose->confinement_min));
  }
  toml::table& set = table_of(root, "set");
  set.insert_or_assign("name", std::string(name));
  set.insert_or_assign("description", std::string(description));
  set.insert_or_assign(
      "provenance",
      fmt::format("propdune {} (commit {}) calibrate closures {} on {}: {} fitted by weighted least squares in the "
                  "ROM's variables to {} periodic bedload cell runs ({} held out: rms {:.3g} m^2/s, max relative "
                  "{:.3g}{}); {}; every other coefficient from the base set '{}'{}",
                  prov.version, prov.git_commit, prov.matrix, prov.date, fitted, fit.fitted_ids.size(),
                  fit.held_ids.size(), fit.hold_out_rms, fit.hold_out_max_relative,
                  fit.static_base_diameters > 0
                      ? fmt::format("; {} excluded by the validity rule: transport layer within {:g} d of the floor",
                                    fit.excluded_ids.size(), fit.static_base_diameters)
                      : std::string(),
                  repose_words, fit.base_set, prov.runs_note.empty() ? std::string() : fmt::format("; {}", prov.runs_note)));

  toml::table ft;
  for (const auto& c : fit.coefficients) {
    const std::string key = c.name == kFitSaltationK ? "saltation_K_stderr"
                            : c.name == kFitCreepK   ? "creep_K_stderr"
                                                     : "reference_friction_angle_deg_stderr";
    ft.insert_or_assign(key, c.standard_error);
  }
  if (fit.repose) {
    ft.insert_or_assign("repose_a0_deg_stderr", fit.repose->a0_se);
    ft.insert_or_assign("repose_a1_deg_stderr", fit.repose->a1_se);
    ft.insert_or_assign("repose_a2_deg_stderr", fit.repose->a2_se);
    if (fit.repose->wall_fitted) ft.insert_or_assign("repose_wall_coefficient_stderr", fit.repose->wall_se);
  } else if (fit.set.fit && fit.set.fit->repose_wall_coefficient) { // kept from the base set, with its error
    ft.insert_or_assign("repose_wall_coefficient_stderr", *fit.set.fit->repose_wall_coefficient);
  }
  ft.insert_or_assign("rms_residual_m2_per_s", fit.rms);
  ft.insert_or_assign("chi2_per_dof", fit.chi2_per_dof);
  ft.insert_or_assign("hold_out_rms_m2_per_s", fit.hold_out_rms);
  ft.insert_or_assign("hold_out_max_relative", fit.hold_out_max_relative);
  ft.insert_or_assign("runs_fitted", static_cast<int64_t>(fit.fitted_ids.size()));
  ft.insert_or_assign("runs_held_out", static_cast<int64_t>(fit.held_ids.size()));
  ft.insert_or_assign("run_ids", id_array(fit.fitted_ids));
  ft.insert_or_assign("held_out_ids", id_array(fit.held_ids));
  ft.insert_or_assign("static_base_diameters", fit.static_base_diameters);
  ft.insert_or_assign("excluded_ids", id_array(fit.excluded_ids));
  root.insert_or_assign("fit", std::move(ft));

  const auto& r = fit.range;
  root.insert_or_assign("range", toml::table{{"gap_diameters", range_array(r.gap_diameters)},
                                             {"flow_rate_m2_per_s", range_array(r.flow_rate)},
                                             {"rom_shields", range_array(r.rom_shields)},
                                             {"density_ratio", range_array(r.density_ratio)},
                                             {"diameter_aperture_ratio", range_array(r.diameter_aperture)},
                                             {"pp_static_friction", range_array(r.pp_static_friction)},
                                             {"pp_rolling_friction", range_array(r.pp_rolling_friction)},
                                             {"pp_restitution", range_array(r.pp_restitution)},
                                             {"pw_static_friction", range_array(r.pw_static_friction)},
                                             {"pw_rolling_friction", range_array(r.pw_rolling_friction)},
                                             {"pw_restitution", range_array(r.pw_restitution)}});
  // The repose law's own inputs: the sweeps' contact pairs and cells (a base set's, where the law is
  // kept from it).
  toml::table& range = table_of(root, "range");
  const closures::SetInputRange* kept = fit.repose || !fit.set.range ? nullptr : &*fit.set.range;
  if (fit.repose) {
    range.insert_or_assign("repose_pp_static_friction", range_array(fit.repose->mu_s_range));
    range.insert_or_assign("repose_pp_rolling_friction", range_array(fit.repose->mu_r_range));
    if (fit.repose->wall_fitted)
      range.insert_or_assign("repose_confinement",
                             range_array({fit.repose->confinement_min, fit.repose->confinement_max}));
  } else if (kept) {
    if (kept->repose_pp_static_friction)
      range.insert_or_assign("repose_pp_static_friction", range_array(*kept->repose_pp_static_friction));
    if (kept->repose_pp_rolling_friction)
      range.insert_or_assign("repose_pp_rolling_friction", range_array(*kept->repose_pp_rolling_friction));
    if (kept->repose_confinement) range.insert_or_assign("repose_confinement", range_array(*kept->repose_confinement));
  }
  root.insert_or_assign("provenance", toml::table{{"version", prov.version},
                                                  {"git_commit", prov.git_commit},
                                                  {"matrix", prov.matrix},
                                                  {"date", prov.date}});
  std::ostringstream os;
  os << "# propdune closure set \"" << name << "\": written by `propdune calibrate closures` (see [set].provenance and\n"
     << "# [fit]); the base set's comments are not kept: closures/" << fit.base_set << ".toml explains its keys.\n\n"
     << toml::toml_formatter{root};
  return os.str() + "\n";
}

closures::ClosureSet write_fitted_set(const std::filesystem::path& file, std::string_view text) {
  // Loaded back from a sibling first: a set that does not load never replaces the file there.
  const std::filesystem::path check = file.parent_path() / (".propdune-check-" + file.stem().string() + ".toml");
  io::write_file_atomic(check, text);
  closures::ClosureSet loaded;
  try {
    loaded = closures::load_closure_set(check.string());
  } catch (const InputError& e) {
    io::remove_file(check);
    throw SolverError(fmt::format("the fitted closure set {} does not load back ({}): not written",
                                  printable(file.string()), e.what()));
  }
  io::remove_file(check);
  io::write_file_atomic(file, text);
  loaded.path = file.string();
  return loaded;
}

json closure_fit_json(const ClosureFit& fit) {
  json coeffs = json::array();
  for (const auto& c : fit.coefficients)
    coeffs.push_back({{"name", c.name}, {"value", c.value}, {"standard_error", c.standard_error}, {"start", c.start}});
  json rows = json::array();
  for (const auto& r : fit.rows)
    rows.push_back({{"id", r.id},
                    {"held_out", r.held_out},
                    {"no_transport", r.no_transport},
                    {"excluded", r.excluded},
                    {"static_base_diameters", r.static_base},
                    {"gap_diameters", r.gap_diameters},
                    {"flow_rate_m2_per_s", r.flow_rate},
                    {"shields_cell", r.shields_cell},
                    {"u_star_cell_m_per_s", r.u_star_cell},
                    {"flux_m2_per_s", r.flux},
                    {"flux_stderr_m2_per_s", r.flux_stderr},
                    {"flux_star", r.flux_star},
                    {"sigma_m2_per_s", r.sigma},
                    {"rom_shields", r.rom_shields},
                    {"rom_critical_shields", r.rom_critical_shields},
                    {"rom_u_star_m_per_s", r.rom_u_star},
                    {"predicted_flux_m2_per_s", r.predicted},
                    {"residual_m2_per_s", r.residual},
                    {"cell_pressure_gradient_pa_per_m", r.cell_pressure_gradient},
                    {"rom_pressure_gradient_pa_per_m", r.rom_pressure_gradient},
                    {"cell_bed_shear_pa", r.cell_bed_shear},
                    {"rom_bed_shear_pa", r.rom_bed_shear}});
  json j = {{"base_set", fit.base_set},
            {"model", "q_pred = (q_salt + q_creep) / a(h) from rom::SlotModel::local(h = packed height, slope 0, "
                      "Q = flow_rate W) at the cell's height, aperture, fluid, proppant and contacts"},
            {"weights", {{"relative_floor", fit.relative_floor}, {"no_transport_flux_star", fit.no_transport_flux_star}}},
            {"coefficients", coeffs},
            {"rms_residual_m2_per_s", fit.rms},
            {"chi2", fit.chi2},
            {"dof", fit.dof},
            {"chi2_per_dof", fit.chi2_per_dof},
            {"iterations", fit.iterations},
            {"hold_out_rms_m2_per_s", fit.hold_out_rms},
            {"hold_out_max_relative", fit.hold_out_max_relative},
            {"hold_out_worst_id", fit.hold_out_worst_id},
            {"fitted_ids", fit.fitted_ids},
            {"held_out_ids", fit.held_ids},
            {"validity", {{"static_base_diameters", fit.static_base_diameters}, {"excluded_ids", fit.excluded_ids}}},
            {"base_set_error", {{"rms_residual_m2_per_s", fit.base_error.rms},
                                {"chi2_per_run", fit.base_error.chi2_per_point},
                                {"hold_out_rms_m2_per_s", fit.base_error.hold_out_rms},
                                {"hold_out_max_relative", fit.base_error.hold_out_max_relative},
                                {"hold_out_worst_id", fit.base_error.hold_out_worst_id}}},
            {"runs", rows}};
  if (fit.repose)
    j["repose"] = {{"a0_deg", fit.repose->a0},       {"a1_deg", fit.repose->a1},       {"a2_deg", fit.repose->a2},
                   {"a0_deg_stderr", fit.repose->a0_se}, {"a1_deg_stderr", fit.repose->a1_se},
                   {"a2_deg_stderr", fit.repose->a2_se}, {"rms_deg", fit.repose->rms_deg},
                   {"runs", fit.repose->runs},       {"excluded_not_at_rest", fit.repose->excluded},
                   {"sweep", fit.repose->source},    {"angle", std::string(repose_angle_name(fit.repose->angle))},
                   {"wall_fitted", fit.repose->wall_fitted}, {"wall_coefficient", fit.repose->wall},
                   {"wall_coefficient_stderr", fit.repose->wall_se},
                   {"confinement_min", fit.repose->confinement_min}, {"confinement_max", fit.repose->confinement_max}};
  else
    j["repose"] = nullptr;
  return j;
}

} // namespace propdune::calib
