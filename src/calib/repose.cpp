// Collapse test (seed Energies 2020, 13, 2099, section 2.2, Fig. 5): a column of grains behind a
// gate collapses when the gate is removed; the pile's free surface gives the angle of repose by
// seed Eq. 5 (atan(H / L)) and by a line fit (surface_profile, pile_angles).
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/repose_sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>

#include "propdune/core/error.hpp"
#include "propdune/core/gsl_error_guard.hpp"
#include "propdune/dem/insertion.hpp"
#include "recorder.hpp"

namespace propdune::calib {

using dem::EngineSetup;
using dem::Vec3;
using dem::engine_setup;
using nlohmann::json;
using namespace detail;

namespace {
// The loose column (packed_column) stands about 2.2 times its settled height: its box is 3 times.
constexpr double loose_height_factor = 3.0;
constexpr double margin = 0.002, top_margin = 0.005; // m: the DEM domain around the cell
// Threads pay only on a large pile: below this many grains their synchronisation costs more
// than the contacts (measured on 2 cores), so "all cores" means one thread here.
constexpr std::size_t threads_from_grains = 2000;
constexpr double crest_fraction = 0.95; // the slope starts where the top falls below 95 % of H
constexpr double fit_from = 0.15, fit_to = 0.85; // the line fit's band, fractions of H
} // namespace

std::vector<double> surface_profile(std::span<const Vec3> x, std::span<const double> radius, double length,
                                    double bin) {
  const auto nb = static_cast<std::size_t>(std::ceil(length / bin));
  std::vector<double> h(nb, 0.0);
  for (std::size_t i = 0; i < x.size() && i < radius.size(); ++i) {
    const double xi = x[i].x();
    if (xi < 0 || xi >= length) continue;
    auto& top = h[std::min(nb - 1, static_cast<std::size_t>(xi / bin))];
    top = std::max(top, x[i].z() + radius[i]);
  }
  return h;
}

std::vector<double> surface_profile(const dem::System& s, double length, double bin) {
  return surface_profile(s.particles().x, s.particles().radius, length, bin);
}

PileAngles pile_angles(const std::vector<double>& h, double bin, double d) {
  PileAngles a;
  if (h.empty()) return a;
  a.H = h.size() > 1 ? std::max(h[0], h[1]) : h[0];
  // The slope runs from the crest (where the top falls below 95 % of H; the column's unslumped
  // top stays behind it when it is wide) to the toe (the first bin below one grain diameter).
  std::size_t crest = 0, toe = h.size();
  while (crest < h.size() && h[crest] >= crest_fraction * a.H) ++crest;
  for (std::size_t k = crest; k < h.size(); ++k)
    if (h[k] < d) {
      toe = k;
      break;
    }
  a.runout = static_cast<double>(toe) * bin;
  a.L = static_cast<double>(toe - std::min(crest, toe)) * bin;
  a.angle_eq5 = a.L > 0 ? std::atan(a.H / a.L) : 0.0;
  // Line fit of the slope between 15 % and 85 % of H (GSL ordinary least squares).
  std::vector<double> xs, zs;
  for (std::size_t k = crest; k < toe; ++k)
    if (h[k] >= fit_from * a.H && h[k] <= fit_to * a.H) {
      xs.push_back((static_cast<double>(k) + 0.5) * bin);
      zs.push_back(h[k]);
    }
  if (xs.size() >= 3) {
    double c0, c1, cov00, cov01, cov11, sumsq;
    const GslErrorHandlerOff gsl_errors_as_status;
    if (gsl_fit_linear(xs.data(), 1, zs.data(), 1, xs.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq) ==
            GSL_SUCCESS &&
        std::isfinite(c1))
      a.angle_fit = std::atan(-c1);
  }
  return a;
}

namespace {

/// The q-quantile of the grains' speeds.
double speed_percentile(const dem::System& s, double q) {
  std::vector<double> v;
  v.reserve(s.particles().size());
  for (const auto& u : s.particles().v) v.push_back(u.norm());
  return speed_quantile(std::move(v), q);
}
} // namespace

double speed_quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

ReposeBuild build_repose(const Case& c) {
  const ReposeTest& t = c.repose;
  ReposeBuild b{engine_setup(c, smallest_radius(c)), {}, {}};
  const double loose_height = loose_height_factor * t.column_height;
  b.engine.settings.domain_lo = Vec3(-margin, -margin, -margin);
  b.engine.settings.domain_hi = Vec3(t.cell_length + margin, t.cell_depth + margin, loose_height + top_margin);
  b.walls = {dem::plane_wall("floor", Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0)),
             dem::plane_wall("back wall", Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)),
             dem::plane_wall("end wall", Vec3(t.cell_length, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0)),
             dem::plane_wall("front face", Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0)),
             dem::plane_wall("rear face", Vec3(0, t.cell_depth, 0), Vec3(0, -1, 0), Vec3(1, 0, 0))};
  dem::Wall gate = dem::plane_wall("gate", Vec3(t.column_width, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0));
  gate.remove_time = t.settle_time; // the gate is lifted after the column has settled
  b.walls.push_back(gate);
  // The column: a loose packing to the mass of a settled column of column_height.
  dem::SizeSampler sampler(c.proppant.sizes, static_cast<std::uint64_t>(c.dem.seed));
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.dem.seed) + 1);
  const dem::Box box{Vec3(0, 0, 0), Vec3(t.column_width, t.cell_depth, loose_height)};
  const double mass = dem::column_mass_for_height(box, t.column_height, t.solid_fraction, c.proppant.density);
  dem::Column col = dem::packed_column(box, sampler, rng, c.proppant.density, mass);
  if (!col.report.target_met())
    throw InputError(fmt::format("repose: the column does not fit its loose packing box ({}); raise "
                                 "repose.column_width or lower repose.column_height", col.report.message));
  b.grains = std::move(col.spheres);
  return b;
}

ReposeResult run_repose(const Case& c, const ExperimentOptions& opt) {
  const auto wall_start = std::chrono::steady_clock::now();
  const ReposeTest& t = c.repose;
  ReposeBuild b = build_repose(c);
  EngineSetup& e = b.engine;
  dem::System s = e.make_system();
  for (const auto& w : b.walls) s.add_wall(w);
  for (const auto& sp : b.grains) s.add_particle(sp.x, Vec3::Zero(), 0.5 * sp.diameter, 0);
  const auto& col_spheres = b.grains;
  // Threads pay only on a large pile (threads_from_grains).
  if (c.dem.threads == 0 && col_spheres.size() < threads_from_grains) s.mutable_settings().threads = e.derived.threads = 1;
  const double d_mean = c.proppant.sizes.mass_mean();
  Recorder rec(opt, c, "repose", {"t_s", "max_speed_m_s", "p99_speed_m_s", "mean_kinetic_J", "pile_height_m",
                               "slope_length_m", "runout_m", "angle_eq5_deg", "angle_fit_deg"});
  const double total = t.settle_time + t.max_time;
  const double dt_out = interval_or(c.dem.output_interval, total / default_outputs_per_run);
  const double dt_ck = interval_or(c.dem.checkpoint_interval, total / default_checkpoints_per_run);
  const double bin = d_mean;
  bool at_rest = false;
  OutputClock clock;
  PileAngles last;
  if (auto st = rec.resume(s, clock, dt_out, dt_ck)) {
    last.H = state_number(*st, "H");
    last.L = state_number(*st, "L");
    last.runout = state_number(*st, "runout");
    last.angle_eq5 = state_number(*st, "angle_eq5");
    last.angle_fit = state_number(*st, "angle_fit");
    at_rest = st->pod<std::uint8_t>() != 0;
    state_end(*st);
  }
  drive(
      s, rec, clock, total, dt_out, dt_ck, "repose",
      [&](double time) {
        // At rest: 99 % of the grains translate slower than rest_speed (a few rattlers at the
        // surface do not keep a settled pile "moving"; spin is not counted: twist is undamped).
        const dem::RestState rs = s.rest_state();
        const double p99 = speed_percentile(s, rest_quantile);
        last = pile_angles(surface_profile(s, t.cell_length, bin), bin, d_mean);
        rec.row({time, rs.max_speed, p99, rs.mean_kinetic, last.H, last.L, last.runout, last.angle_eq5 * 180 / std::numbers::pi,
                 last.angle_fit * 180 / std::numbers::pi});
        rec.frame(s, c.dem.vtk);
        at_rest = time > t.settle_time + rest_after_gate && p99 < t.rest_speed;
      },
      [&] { return at_rest; },
      [&] {
        return state_of(last.H, last.L, last.runout, last.angle_eq5, last.angle_fit,
                        static_cast<std::uint8_t>(at_rest ? 1 : 0));
      });
  ReposeResult res;
  res.mu_s = c.contacts.pp_static_friction;
  res.mu_r = c.contacts.pp_rolling_friction;
  res.H = last.H;
  res.L = last.L;
  res.angle_eq5 = last.angle_eq5;
  res.angle_fit = last.angle_fit;
  res.at_rest = at_rest;
  res.time = s.time() - t.settle_time;
  res.grains = s.particles().size();
  res.steps = s.statistics().steps;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  json j = base_summary(c, e, "repose");
  j["result"] = {{"mu_s", res.mu_s},
                 {"mu_r", res.mu_r},
                 {"angle_eq5_deg", res.angle_eq5 * 180 / std::numbers::pi},
                 {"angle_fit_deg", res.angle_fit * 180 / std::numbers::pi},
                 {"pile_height_m", res.H},
                 {"slope_length_m", res.L},
                 {"runout_m", last.runout},
                 {"at_rest", res.at_rest},
                 {"time_after_gate_s", res.time},
                 {"grains", res.grains},
                 {"steps", res.steps},
                 {"wall_seconds", res.wall_seconds},
                 {"seed_measured_angle_deg", seed_measured_repose_angle_deg}};
  rec.summary(j);
  return res;
}

} // namespace propdune::calib
