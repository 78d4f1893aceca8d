// `propdune calibrate closures MATRIX.toml`: a matrix of periodic bedload cells fitted into a ROM
// closure set (calib/closure_matrix.hpp, calib/closure_fit.hpp). Registered under the `calibrate`
// group that dem_commands.cpp makes (after register_dem_commands).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "propdune/calib/bedload.hpp"
#include "propdune/calib/closure_matrix.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"

namespace propdune::cli {
namespace {

/// The ROM's channel friction against the cells' at the same packed gap and flow rate (docs/design.md
/// 2.2.1): the ratio's median and range, and how many runs lie within 10 %.
void print_friction_check(const calib::ClosureFit& f) {
  auto summary = [&](const char* what, auto ratio_of) {
    std::vector<double> r;
    for (const auto& row : f.rows)
      if (const double v = ratio_of(row); std::isfinite(v) && v > 0) r.push_back(v);
    if (r.empty()) return;
    std::sort(r.begin(), r.end());
    const auto within = std::count_if(r.begin(), r.end(), [](double v) { return std::fabs(v - 1.0) <= 0.1; });
    const std::size_t m = r.size() / 2;
    const double median = r.size() % 2 ? r[m] : 0.5 * (r[m - 1] + r[m]);
    fmt::print("  {:<52} median {:.3g}, range {:.3g} .. {:.3g}; within 10 %: {} of {}\n", what, median,
               r.front(), r.back(), within, r.size());
  };
  fmt::print("\nchannel friction, ROM / cell at the same packed gap and flow rate:\n");
  summary("pressure gradient", [](const calib::CellFitRow& row) { return row.rom_pressure_gradient / row.cell_pressure_gradient; });
  summary("bed shear (the cell's total at z_b, where > 0)", [](const calib::CellFitRow& row) {
    return row.cell_bed_shear > 0 ? row.rom_bed_shear / row.cell_bed_shear : -1.0;
  });
}

struct CalibrateOptions {
  std::string matrix, out_dir, write_set;
  bool resume = false, quiet = false;
};

int cmd_closures(const CalibrateOptions& o) {
  const auto m = calib::read_closure_matrix(o.matrix); // every run's case checked before any work
  // The matrix's folder, locked for the run and checked writable before any work.
  io::OutputDir out(o.out_dir.empty() ? std::filesystem::path("propdune-out/closures") : std::filesystem::path(o.out_dir),
                    "--out");
  fmt::print("propdune {} calibrate closures: matrix '{}' ({}), base case {}, {} runs (every {} held out from {}), "
             "output {}\n",
             PROPDUNE_VERSION, printable(m.name), printable(m.file.string()), printable(m.base_file.string()),
             m.runs.size(), m.hold_out.every, m.hold_out.offset, printable(out.path().string()));
  calib::ClosureMatrixOptions opt;
  opt.runner = [](const Case& c, const calib::ExperimentOptions& e) { return calib::run_bedload(c, e); };
  opt.resume = o.resume;
  opt.run_progress = [quiet = o.quiet] { return progress_printer(quiet, 5.0); };
  if (!o.quiet)
    opt.step = [](const calib::ClosureMatrixStep& s) {
      if (s.done_before) fmt::print(stderr, "[{}/{}] {}: done before\n", s.index + 1, s.count, printable(s.id));
      else
        fmt::print(stderr, "[{}/{}] {}: running{}\n", s.index + 1, s.count, printable(s.id),
                   s.eta_seconds ? fmt::format(" (matrix ETA {:.0f} s)", *s.eta_seconds) : "");
    };
  const auto cal = calib::calibrate_closures(out, m, opt, o.write_set);
  const auto& f = cal.fit;
  if (!cal.runs_note.empty()) // the set's provenance says so too
    fmt::print(stderr, "warning: {}: the fit mixes builds; delete runs/ and rerun for one\n", printable(cal.runs_note));

  fmt::print("\n{:<4} {:<44} {:>8} {:>10} {:>11} {:>11} {:>11} {:>9} {:>7}\n", "", "run", "gap/d", "flow m2/s",
             "ROM theta", "q_s m2/s", "q_pred", "resid/sd", "base/d");
  for (const auto& r : f.rows)
    fmt::print("{:<4} {:<44} {:>8.3g} {:>10.3g} {:>11.3g} {:>11.3g} {:>11.3g} {:>9.2f} {:>7.2f}\n",
               r.excluded ? "excl" : r.held_out ? "out" : (r.no_transport ? "zero" : ""), printable(r.id),
               r.gap_diameters, r.flow_rate, r.rom_shields, r.flux, r.predicted, r.residual / r.sigma, r.static_base);
  if (f.static_base_diameters > 0)
    fmt::print("excl: {} runs whose transport layer reaches the glued floor (static base under {:g} d; base/d is the 5 %\n"
               "      flux quantile over the floor layer's top): the whole bed slides, outside the ROM's law; not fitted\n",
               f.excluded_ids.size(), f.static_base_diameters);
  fmt::print("\n{:<40} {:>12} {:>12} {:>12}\n", "coefficient", "fitted", "std. error", "base");
  for (const auto& c : f.coefficients)
    fmt::print("{:<40} {:>12.5g} {:>12.3g} {:>12.5g}\n", c.name, c.value, c.standard_error, c.start);
  if (f.repose) {
    fmt::print("{:<40} {:>12.5g} {:>12.3g}\n{:<40} {:>12.5g} {:>12.3g}\n{:<40} {:>12.5g} {:>12.3g}\n",
               "repose.a0_deg", f.repose->a0, f.repose->a0_se, "repose.a1_deg", f.repose->a1, f.repose->a1_se,
               "repose.a2_deg", f.repose->a2, f.repose->a2_se);
    if (f.repose->wall_fitted)
      fmt::print("{:<40} {:>12.5g} {:>12.3g}\n  (repose law from {} runs at rest of {}, mu_w d / W = {:.3g} .. {:.3g}; "
                 "{} angles; rms {:.3g} deg)\n",
                 "repose.wall_coefficient", f.repose->wall, f.repose->wall_se, f.repose->runs,
                 printable(f.repose->source), f.repose->confinement_min, f.repose->confinement_max,
                 calib::repose_angle_name(f.repose->angle), f.repose->rms_deg);
    else
      fmt::print("  (repose law from {} runs at rest of {}, all at mu_w d / W = {:.3g}: no wall term; {} angles; rms "
                 "{:.3g} deg)\n",
                 f.repose->runs, printable(f.repose->source), f.repose->confinement_min,
                 calib::repose_angle_name(f.repose->angle), f.repose->rms_deg);
  } else
    fmt::print("  (repose law kept from the base set '{}')\n", printable(f.base_set));
  fmt::print("\nfitted {} runs: rms residual {:.3g} m^2/s, chi2/dof {:.3g} ({} dof)\n", f.fitted_ids.size(), f.rms,
             f.chi2_per_dof, f.dof);
  if (f.held_ids.empty()) fmt::print("hold-out: none (hold_out_every = 0): no error on unseen runs\n");
  else
    fmt::print("hold-out ({} runs, not fitted): rms error {:.3g} m^2/s, max relative error {:.3g} (run {})\n",
               f.held_ids.size(), f.hold_out_rms, f.hold_out_max_relative, printable(f.hold_out_worst_id));
  fmt::print("the base set '{}' as it stands on the same runs: rms residual {:.3g} m^2/s, chi2 per run {:.3g} (it fits "
             "nothing; the fit's chi2 per run: {:.3g}); hold-out rms {:.3g} m^2/s, max relative {:.3g}{}\n",
             printable(f.base_set), f.base_error.rms, f.base_error.chi2_per_point,
             f.fitted_ids.empty() ? 0.0 : f.chi2 / static_cast<double>(f.fitted_ids.size()), f.base_error.hold_out_rms,
             f.base_error.hold_out_max_relative,
             f.base_error.hold_out_worst_id.empty() ? "" : fmt::format(" (run {})", printable(f.base_error.hold_out_worst_id)));
  print_friction_check(f);
  const auto& e = cal.eq27;
  fmt::print("\nseed Eq. 27 against the cells ({} transporting runs; eq27.csv, eq27.svg): q ~ u*^n with n = {:.3g} +- "
             "{:.2g} (Eq. 27: 4)",
             e.fitted, e.exponent, e.exponent_stderr);
  if (e.friction_varied)
    fmt::print(", ~ F(mu)^m with m = {:.3g} +- {:.2g} (Eq. 27: 1)", e.friction_power, e.friction_power_stderr);
  fmt::print("; median cell / Eq. 27 = {:.3g}\n", e.median_ratio);
  if (!cal.eq27_plot_message.empty()) fmt::print("  (no eq27.svg: {})\n", printable(cal.eq27_plot_message));
  if (!cal.report.empty()) {
    fmt::print("\nROM equilibrium height at the fitted set (+- from the fit's covariance) and at the base set '{}':\n",
               printable(f.base_set));
    fmt::print("{:<28} {:>22} {:>26} {:>12} {:>14}\n", "case", "h_eq (mm)", "minus the first (mm)", "base (mm)",
               "base diff (mm)");
    for (const auto& h : cal.report)
      fmt::print("{:<28} {:>14.2f} +- {:<5.2f} {:>18.3f} +- {:<5.3f} {:>12.2f} {:>14.3f}\n", printable(h.name),
                 1e3 * h.fitted.value, 1e3 * h.fitted.standard_error, 1e3 * h.difference.value,
                 1e3 * h.difference.standard_error, 1e3 * h.base, 1e3 * h.base_difference);
  }
  fmt::print("wrote {}, {}, {}\n", printable((out.path() / "matrix.csv").string()),
             printable(cal.set_file.string()), printable((out.path() / "matrix.json").string()));
  return 0;
}

} // namespace

void register_calibrate_commands(CLI::App& app, Action& action) {
  static CalibrateOptions o;
  CLI::App* cal = app.get_subcommand("calibrate");
  auto* sub = cal->add_subcommand(
      "closures", "Fit the ROM's closures (saltation.K, creep.K, the Shields reference angle; the repose law from "
                  "repose sweeps, with the faces' wall term where they span several cells) to a matrix of periodic bedload cells (MATRIX.toml: base case, axes, runs); each "
                  "finished run is saved at once and --resume continues a killed matrix. Writes matrix.csv, "
                  "matrix.json and the fitted set dem.toml.");
  sub->add_option("matrix", o.matrix, "Matrix file (TOML)")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", o.out_dir, "Output folder (default propdune-out/closures)");
  sub->add_flag("--resume", o.resume, "Continue the matrix in --out: finished runs are read, an interrupted one resumes");
  sub->add_option("--write-set", o.write_set, "Fitted closure set file (default OUT/dem.toml)");
  sub->add_flag("--quiet", o.quiet, "No progress on stderr");
  sub->callback([&action] { action = [] { return cmd_closures(o); }; });
}

} // namespace propdune::cli
