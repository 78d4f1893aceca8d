// DEM commands of the propdune CLI: the seed's calibration tests as DEM experiments
// (dem tilt|roll|bounce|repose) and the Table 5 sweep (calibrate repose-sweep; its data, files and
// best pair are calib/repose_sweep.hpp's). `dem slot` is registered by slot_commands.cpp.
#include <numbers>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "commands.hpp"
#include "propdune/calib/bedload.hpp"
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/repose_sweep.hpp"
#include "propdune/core/error.hpp"
#include "propdune/dem/case_setup.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/files.hpp"
#include "propdune/liggghts/runner.hpp"

namespace propdune::cli {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct DemOptions {
  std::string case_file, out_dir;
  bool resume = false, quiet = false;
  std::vector<double> mu_s, mu_r;
  std::string engine = "propdune"; // calibrate repose-sweep: propdune or liggghts
  int ranks = 1;                   // LIGGGHTS' MPI ranks
};

calib::ExperimentOptions experiment_options(const DemOptions& o, const std::string& what) {
  calib::ExperimentOptions e;
  e.out_dir = o.out_dir.empty() ? std::filesystem::path("propdune-out") / what : std::filesystem::path(o.out_dir);
  e.resume = o.resume;
  e.progress = progress_printer(o.quiet, 2.0);
  return e;
}

/// The --out folder of an experiment, locked for the run and checked writable before any work
/// (FileError naming the folder: another run on it, not writable, a file in the way).
std::unique_ptr<io::OutputDir> lock_output(const calib::ExperimentOptions& e) {
  return std::make_unique<io::OutputDir>(e.out_dir, "--out");
}

void print_header(const Case& c, const std::string& what, const calib::ExperimentOptions& e) {
  const auto setup = dem::engine_setup(c, 0.5 * c.proppant.sizes.diameter.front());
  fmt::print("propdune {} dem {}: case '{}', proppant {}, E = {:.3g} Pa, rolling {}\n", PROPDUNE_VERSION, what,
             printable(c.name), printable(c.proppant.description), c.dem.young_modulus, c.dem.rolling_model);
  for (const auto& w : setup.derived.warnings) fmt::print(stderr, "warning: {}\n", printable(w));
  fmt::print("output: {}\n", printable(e.out_dir.string()));
}

int cmd_tilt(const DemOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto e = experiment_options(o, "tilt");
  const auto out = lock_output(e);
  print_header(c, "tilt", e);
  const auto r = calib::run_tilt(c, e);
  if (!r.slid) {
    fmt::print("the block did not slide up to {:.2f} deg: mu_s > {:.4g}\n", c.tilt.end_angle * kDeg,
               std::tan(c.tilt.end_angle));
    return 0;
  }
  fmt::print("sliding onset at {:.3f} deg (slid {:.3g} d at {:.3f} deg)\n", r.onset_angle * kDeg,
             c.tilt.slide_distance, r.threshold_angle * kDeg);
  fmt::print("mu_s measured tan(alpha) = {:.4f}   given (pw) = {:.4f}   difference {:+.2f} %  (atan(given) = {:.3f} "
             "deg)\n",
             r.mu_s_measured, r.mu_s_given, 100 * (r.mu_s_measured / r.mu_s_given - 1), std::atan(r.mu_s_given) * kDeg);
  return 0;
}

int cmd_roll(const DemOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto e = experiment_options(o, "roll");
  const auto out = lock_output(e);
  print_header(c, "roll", e);
  const auto r = calib::run_roll(c, e);
  fmt::print("sensor force {:.4g} N under a plate weight {:.4g} N on 3 grains\n", r.sensor_force, r.plate_weight);
  fmt::print("mu_r measured (torque balance, F_s/F_n) = {:.4g}   given (pw) = {:.4g}   difference {:+.2f} %\n",
             r.mu_r_torque_balance, r.mu_r_given,
             r.mu_r_given > 0 ? 100 * (r.mu_r_torque_balance / r.mu_r_given - 1) : 0.0);
  fmt::print("seed Eq. 1 as printed (F_s / 2F_n)       = {:.4g}   (half the torque balance)\n", r.mu_r_eq1);
  return 0;
}

int cmd_bounce(const DemOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto e = experiment_options(o, "bounce");
  const auto out = lock_output(e);
  print_header(c, "bounce", e);
  const auto r = calib::run_bounce(c, e);
  fmt::print("virtual lab: H = {:.4g} m, H1 = {:.4g} m, H2 = {:.4g} m -> S1 = {:.5g} m, S2 = {:.5g} m\n", r.H, r.H1,
             r.H2, r.S1, r.S2);
  fmt::print("Eqs 2-3: V0 = {:.4g} m/s, Vx = {:.4g} m/s, Vy = {:.4g} m/s (down)\n", r.V0, r.Vx, r.Vy);
  fmt::print("e measured (Eq. 4) = {:.4f}   given (pw) = {:.4f}   difference {:+.2f} %   (from the grain's velocity: "
             "{:.4f})\n",
             r.e_measured, r.e_given, 100 * (r.e_measured / r.e_given - 1), r.e_direct);
  return 0;
}

int cmd_repose(const DemOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto e = experiment_options(o, "repose");
  const auto out = lock_output(e);
  print_header(c, "repose", e);
  const auto r = calib::run_repose(c, e);
  fmt::print("{} grains, mu_s = {:.3g}, mu_r = {:.3g}: {} {:.3g} s after the gate ({} steps, {:.1f} s wall)\n",
             r.grains, r.mu_s, r.mu_r, r.at_rest ? "at rest" : "NOT at rest (max_time reached)", r.time, r.steps,
             r.wall_seconds);
  fmt::print("angle of repose: Eq. 5 atan(H/L) = {:.2f} deg (H = {:.4g} m, L = {:.4g} m); surface line fit = {:.2f} "
             "deg; seed measured {:.2f} deg\n",
             r.angle_eq5 * kDeg, r.H, r.L, r.angle_fit * kDeg, calib::seed_measured_repose_angle_deg);
  return 0;
}

int cmd_bedload(const DemOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto e = experiment_options(o, "bedload");
  const auto out = lock_output(e);
  print_header(c, "bedload", e);
  const auto r = calib::run_bedload(c, e);
  fmt::print("{} mobile grains on {} glued ones, cell {:.4g} x {:.4g} x {:.4g} m (L x W x H); {} steps, {:.1f} s wall\n",
             r.mobile_grains, r.floor_grains, r.length, r.aperture, r.height, r.steps, r.wall_seconds);
  fmt::print("flow rate {:.4g} m^2/s per unit aperture, -dp/dx {:.4g} Pa/m; bed surface {:.4g} m, open gap {:.4g} m "
             "({:.2f} d)\n",
             r.flow_rate, r.pressure_gradient, r.bed_surface, r.gap, r.gap / r.grain_diameter);
  fmt::print("bed shear {:.4g} Pa (drag on all grains {:.4g} Pa), u* = {:.4g} m/s, Shields theta = {:.4g}\n", r.bed_shear,
             r.total_drag_shear, r.u_star, r.shields);
  fmt::print("grain flux q_s = {:.4g} +- {:.2g} m^2/s (q* = {:.4g}; halves {:.4g} / {:.4g}); transport layer {:.4g} m "
             "({:.2f} d)\n",
             r.flux, r.flux_stderr, r.flux_star, r.flux_first_half, r.flux_second_half, r.transport_layer,
             r.transport_layer / r.grain_diameter);
  if (!r.cessation.empty()) {
    for (const auto& k : r.cessation)
      fmt::print("  cessation: drive {:.4g}  theta {:.4g}  q* {:.4g}\n", k.drive, k.shields, k.flux_star);
    if (r.cessation_reached)
      fmt::print("cessation threshold theta_c = {:.4g} +- {:.2g}\n", r.theta_c, r.theta_c_uncertainty);
    else
      fmt::print("transport did not stop within bedload.cessation_max_steps steps: no theta_c\n");
  }
  return 0;
}

/// A CLI check: every value a finite number in [lo, hi] (CLI::Range lets NaN through).
CLI::Validator finite_range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(text, &used);
          if (used != text.size()) return fmt::format("'{}' is not a number", printable(text));
        } catch (const std::exception&) {
          return fmt::format("'{}' is not a number", printable(text));
        }
        if (!(std::isfinite(v) && v >= lo && v <= hi))
          return fmt::format("{} is outside the allowed range [{}, {}] (a finite number)", printable(text), lo, hi);
        return {};
      },
      fmt::format("FINITE in [{} - {}]", lo, hi));
}

/// A sweep's runs handed to LIGGGHTS (liggghts::run_repose: the exported deck, run on `ranks`, its
/// last dump measured as propdune measures its own pile).
calib::ReposeSweepEngine liggghts_engine(int ranks) {
  liggghts::require_programs(ranks); // --ranks and the programs checked before any work
  return {"liggghts", ranks,
          [ranks](const Case& c, const std::filesystem::path& dir,
                  const calib::ReposeSweepEngine::RunProgress& progress) {
            const auto r = liggghts::run_repose(c, dir, ranks, progress);
            if (!r.pile.complete)
              throw SolverError(fmt::format("{}: LIGGGHTS ended at step {} of the deck's {} with exit status 0: the "
                                            "pile is not measured",
                                            printable(dir.string()), r.pile.step, r.pile.deck_steps));
            if (r.pile.lost > 0)
              fmt::print(stderr, "warning: {}: {} grains of the build left LIGGGHTS' domain\n", printable(dir.string()),
                         r.pile.lost);
            calib::ReposeSweepRun run;
            run.angle_eq5_deg = r.pile.angle_eq5 * kDeg;
            run.angle_fit_deg = r.pile.angle_fit * kDeg;
            run.at_rest = r.pile.at_rest;
            run.grains = r.pile.grains;
            run.wall_seconds = r.wall_seconds;
            run.ranks = ranks;
            return run;
          }};
}

int cmd_repose_sweep(const DemOptions& o) {
  if (o.engine != "liggghts" && o.ranks != 1)
    throw InputError(fmt::format("--ranks = {}: ranks are LIGGGHTS' (--engine liggghts); propdune's own engine runs "
                                 "on OMP_NUM_THREADS threads",
                                 o.ranks));
  const Case base = io::read_case(o.case_file, io::CaseUse::dem);
  const auto pairs = calib::repose_sweep_pairs(base, o.mu_s, o.mu_r);
  calib::ReposeSweepOptions opt;
  if (o.engine == "liggghts") opt.engine = liggghts_engine(o.ranks);
  // The sweep's folder, locked for the run and checked writable before any work.
  io::OutputDir out_dir(o.out_dir.empty() ? std::filesystem::path("propdune-out/repose-sweep")
                                          : std::filesystem::path(o.out_dir),
                        "--out");
  const std::filesystem::path& out = out_dir.path();
  fmt::print("propdune {} calibrate repose-sweep: case '{}', {} pairs, engine {}{}, output {}\n", PROPDUNE_VERSION,
             printable(base.name), pairs.size(), o.engine,
             o.engine == "liggghts" ? fmt::format(" ({} rank{})", o.ranks, o.ranks > 1 ? "s" : "") : "",
             printable(out.string()));
  opt.run_progress = [quiet = o.quiet] { return progress_printer(quiet, 2.0); };
  if (!o.quiet)
    opt.step = [](const calib::ReposeSweepStep& s) {
      if (s.done_before)
        fmt::print(stderr, "[{}/{}] {}: done before, {:.2f} deg\n", s.index + 1, s.count, s.tag, s.angle_eq5_deg);
      else
        fmt::print(stderr, "[{}/{}] {}: running{}\n", s.index + 1, s.count, s.tag,
                   s.eta_seconds ? fmt::format(" (sweep ETA {:.0f} s)", *s.eta_seconds) : "");
    };
  const auto res = calib::run_repose_sweep(out_dir, base, pairs, opt);
  // Table like the seed's Table 5.
  fmt::print("\n{:>4} {:>6} {:>7} {:>11} {:>11} {:>10} {:>10} {:>8}\n", "#", "mu_s", "mu_r", "Eq.5 (deg)",
             "fit (deg)", "diff (%)", "seed (deg)", "at rest");
  for (std::size_t k = 0; k < res.runs.size(); ++k) {
    const auto& r = res.runs[k];
    fmt::print("{:>4} {:>6.3g} {:>7.3g} {:>11.2f} {:>11.2f} {:>10.2f} {:>10} {:>8}\n", k + 1, r.mu_s, r.mu_r,
               r.angle_eq5_deg, r.angle_fit_deg, calib::repose_difference_pct(r.angle_eq5_deg, res.measured_angle_deg),
               r.seed_angle_deg ? fmt::format("{:.2f}", *r.seed_angle_deg) : "-", r.at_rest ? "yes" : "no");
  }
  const auto& b = res.runs[res.best];
  const auto seed = calib::seed_table5_best();
  fmt::print("\nbest pair: mu_s = {:.3g}, mu_r = {:.3g} -> {:.2f} deg against the measured {:.2f} deg (seed: {} / "
             "{} -> {} deg)\n",
             b.mu_s, b.mu_r, b.angle_eq5_deg, res.measured_angle_deg, seed.mu_s, seed.mu_r, seed.angle_deg);
  calib::write_repose_sweep(out_dir, res);
  fmt::print("wrote {}, {}\n", printable((out / "sweep.csv").string()), printable((out / "sweep.json").string()));
  return 0;
}

} // namespace

void register_dem_commands(CLI::App& app, Action& action) {
  static DemOptions o;
  auto* dem = app.add_subcommand("dem", "DEM experiments: the seed's calibration tests run in the DEM engine "
                                        "(tilt, roll, bounce, repose), each printing the coefficient it measures "
                                        "beside the one it was given and writing CSV, VTK (ParaView) and JSON; and "
                                        "the seed's slot experiment as a coupled CFD-DEM run (slot).");
  dem->require_subcommand(1);
  auto add = [&](const char* name, const char* help, int (*fn)(const DemOptions&)) {
    auto* sub = dem->add_subcommand(name, help);
    sub->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
    sub->add_option("--out", o.out_dir, "Output folder (default propdune-out/<experiment>)");
    sub->add_flag("--resume", o.resume, "Continue from the folder's checkpoint if a killed run left one");
    sub->add_flag("--quiet", o.quiet, "No progress on stderr");
    sub->callback([&action, fn] { action = [fn] { return fn(o); }; });
  };
  add("tilt", "Tilt test (seed Fig. 1): four glued grains on a slowly tilted plane -> mu_s = tan(alpha).", cmd_tilt);
  add("roll", "Rolling test (seed Figs 2-3): three grains between plates -> mu_r (torque balance and Eq. 1).", cmd_roll);
  add("bounce", "Bounce test (seed Fig. 4): drop on a 45 deg plate, landing points -> e by Eqs 2-4.", cmd_bounce);
  add("repose", "Collapse test (seed Fig. 5): column behind a gate -> angle of repose by Eq. 5 and a line fit.",
      cmd_repose);
  add("bedload", "Periodic bedload cell: a bed between the faces sheared by the flow -> grain flux q_s, Shields "
                 "number, profiles, and with bedload.cessation the cessation threshold theta_c.",
      cmd_bedload);

  auto* cal = app.add_subcommand("calibrate", "Calibration sweeps over DEM experiments.");
  cal->require_subcommand(1);
  auto* sweep = cal->add_subcommand("repose-sweep", "The seed's Table 5: angle of repose for (mu_s, mu_r) pairs "
                                                    "(the 12 of Table 5 by default, or the grid --mu-s x --mu-r); "
                                                    "each finished run is saved at once and a killed sweep resumes.");
  sweep->add_option("case", o.case_file, "Case file (TOML) of the collapse test")->required()->check(CLI::ExistingFile);
  sweep->add_option("--out", o.out_dir, "Output folder (default propdune-out/repose-sweep)");
  sweep->add_option("--mu-s", o.mu_s, "Grid of pp static friction values, each in [0, 2]")->check(finite_range(0.0, 2.0));
  sweep->add_option("--mu-r", o.mu_r, "Grid of pp rolling friction values, each in [0, 1]")->check(finite_range(0.0, 1.0));
  sweep->add_option("--engine", o.engine,
                    "The DEM engine of the runs: propdune (default; an interrupted run resumes from its "
                    "checkpoint) or liggghts (each pair exported with `export liggghts` into runs/<tag>/, run there "
                    "by LIGGGHTS from PATH, its last dump measured as `import liggghts` does; an interrupted run "
                    "restarts from its beginning)")
      ->check(CLI::IsMember({"propdune", "liggghts"}));
  sweep->add_option("--ranks", o.ranks, "LIGGGHTS' MPI ranks (mpirun -np N; with --engine liggghts), 1 to 4096")
      ->check(CLI::Range(1, 4096));
  sweep->add_flag("--quiet", o.quiet, "No progress on stderr");
  sweep->callback([&action] { action = [] { return cmd_repose_sweep(o); }; });
}

} // namespace propdune::cli
