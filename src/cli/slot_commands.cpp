// CFD-DEM slot commands: `dem slot` (the seed's slot experiment as a coupled run, cfd/slot_run.hpp)
// and `compare` (the same case through the ROM and through CFD-DEM, compare/comparison.hpp): the
// options, the output folder and what is printed; the runs and the files are the library's.
#include <charconv>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "propdune/cfd/slot_run.hpp"
#include "propdune/compare/comparison.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/files.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::cli {
namespace {

struct SlotOptions {
  std::string case_file, out_dir;
  bool resume = false, quiet = false;
  std::vector<std::string> also_closures; // compare only
  int seeds = 1;                          // compare only: CFD-DEM runs of the ensemble
};

std::string angle(const std::optional<double>& a) { return a ? fmt::format("{:.1f} deg", *a) : "n/a"; }

void print_slot_result(const cfd::SlotRunResult& r) {
  const auto& q = r.samples.back();
  const auto& m = q.metrics;
  fmt::print("t = {:.4g} s: crest {:.4g} m ({:.1f} % of H), build angle {}, drawdown angle {}, unfilled area near the "
             "inlet {:.3g} m^2, dune length {:.4g} m, placed {:.4g} kg (profile)\n",
             q.t, m.crest_height, 100 * m.crest_fraction, angle(m.build_angle_deg), angle(m.drawdown_angle_deg),
             m.unfilled_area, m.dune_length, m.placed_mass);
  fmt::print("grains: inserted {} ({:.4g} kg) = in slot {} ({:.4g} kg) + flowed out {} ({:.4g} kg) + leaked {}\n",
             q.inserted, q.inserted_mass, q.grains_in_slot, q.slot_mass, q.flowed_out, q.out_mass, q.leaked);
  const auto& t = r.timing;
  fmt::print("time: {:.1f} s wall (DEM {:.1f} s, CFD {:.1f} s, coupling {:.1f} s, other {:.1f} s); {} DEM steps of "
             "{:.3g} s ({:.0f} % of T_R), {} CFD steps of {:.3g} s on {} x {} cells; {:.3g} particle-steps/s in the "
             "DEM\n",
             r.wall_seconds, t.dem, t.cfd, t.coupling, t.other, r.dem_steps, r.dem_dt, 100 * r.dem_dt / r.rayleigh_time,
             r.cfd_steps, r.cfd_dt, r.nx, r.nz, t.dem > 0 ? r.particle_steps / t.dem : 0.0);
}

int cmd_slot(const SlotOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  cfd::SlotRunOptions opt;
  opt.out_dir = o.out_dir.empty() ? std::filesystem::path("propdune-out") / "slot" : std::filesystem::path(o.out_dir);
  opt.resume = o.resume;
  opt.progress = progress_printer(o.quiet, 5.0);
  // The folder, locked for the run and checked writable before any work (FileError naming it);
  // run_slot removes slot_summary.json first and writes it last (the set's commit marker).
  const io::OutputDir out_dir(opt.out_dir, "--out");
  fmt::print("propdune {} dem slot: case '{}', {} well, proppant {}, E = {:.3g} Pa, turbulence {}, drag {}\n",
             PROPDUNE_VERSION, printable(c.name), c.slot.well == WellType::vertical ? "vertical" : "horizontal",
             printable(c.proppant.description), c.dem.young_modulus, c.cfd.turbulence, c.cfd.drag);
  fmt::print("output: {}\n", printable(opt.out_dir.string()));
  const auto r = cfd::run_slot(c, opt);
  for (const auto& w : r.warnings) fmt::print(stderr, "warning: {}\n", printable(w));
  print_slot_result(r);
  fmt::print("wrote {}/bed_profiles.csv, slot_series.csv, grain_flux.csv, slot_summary.json{}\n", printable(opt.out_dir.string()),
             c.dem.vtk ? ", slot_grains.pvd, slot_fluid.pvd" : "");
  return 0;
}

/// The rows of one common time as a table (the CLI prints the last sample's); with an ensemble
/// the CFD-DEM column is the mean, followed by the runs' standard deviation and their number.
void print_metrics(const compare::CommonTime& ct, bool ensemble) {
  auto s = [](const std::optional<double>& z) { return z ? fmt::format("{:.6g}", *z) : std::string(); };
  for (const auto& m : ct.metrics) {
    fmt::print("{:>7.4g} {:<22} {:>12} {:>12} {:>12} {:>9}", ct.t, m.name, s(m.rom), s(m.cfd_dem), s(m.abs_diff),
               m.rel_diff ? fmt::format("{:+.1f} %", 100 * *m.rel_diff) : "");
    if (ensemble) fmt::print(" {:>11} {:>4}", s(m.cfd_dem_sd), m.cfd_dem_runs);
    fmt::print("\n");
  }
}

int cmd_compare(const SlotOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  compare::ComparisonOptions opt;
  opt.also_closures = compare::load_other_sets(c, o.also_closures); // before any folder is touched
  const std::vector<long> seeds = compare::ensemble_seeds(c, o.seeds); // likewise
  io::OutputDir out_dir(o.out_dir.empty() ? std::filesystem::path("propdune-out") / "compare"
                                          : std::filesystem::path(o.out_dir));
  // rom/ and cfd-dem/ (and cfd-dem-seed-<s>/ of an ensemble), each locked; compare.json removed
  compare::ComparisonFolders folders(out_dir, std::vector<long>(seeds.begin() + 1, seeds.end()));
  fmt::print("propdune {} compare: case '{}' through the ROM and through CFD-DEM\n", PROPDUNE_VERSION, printable(c.name));
  if (seeds.size() > 1)
    fmt::print("CFD-DEM: an ensemble of {} runs, [dem] seed {} .. {}; its metrics below are their means\n", seeds.size(),
               seeds.front(), seeds.back());
  opt.resume = o.resume;
  opt.progress = progress_printer(o.quiet, 5.0);
  opt.rom_done = [](const rom::SimulationResult& rr) {
    fmt::print("ROM: {:.3g} s wall ({} CVODE steps)\n", rr.wall_seconds, rr.stats.steps);
  };
  const auto r = compare::run_comparison(c, folders, opt);
  for (const auto& w : r.cfd_dem.warnings) fmt::print(stderr, "warning: {}\n", printable(w));
  if (!r.members.empty()) fmt::print("seed {}: ", r.seeds.front());
  if (r.cfd_dem_reused)
    fmt::print("{}the finished run in cfd-dem/ (read back, not rerun)\n", r.members.empty() ? "CFD-DEM: " : "");
  else
    print_slot_result(r.cfd_dem);
  for (std::size_t k = 0; k < r.members.size(); ++k) {
    for (const auto& w : r.members[k].warnings) fmt::print(stderr, "warning: seed {}: {}\n", r.seeds[k + 1], printable(w));
    if (r.member_reused[k]) {
      fmt::print("seed {}: the finished run in cfd-dem-seed-{}/ (read back, not rerun)\n", r.seeds[k + 1], r.seeds[k + 1]);
      continue;
    }
    fmt::print("seed {}: ", r.seeds[k + 1]);
    print_slot_result(r.members[k]);
  }
  // The metrics side by side at the run's last sample (all of them in compare.csv and compare.json).
  const bool ensemble = !r.members.empty();
  fmt::print("\n{:>7} {:<22} {:>12} {:>12} {:>12} {:>9}{}\n", "t (s)", "metric", "ROM", "CFD-DEM", "ROM - DEM", "rel",
             ensemble ? fmt::format(" {:>11} {:>4}", "CFD-DEM sd", "runs") : "");
  auto last_sample = [&](const std::vector<compare::CommonTime>& common) {
    return !common.empty() && common.back().cfd_dem_sample + 1 == r.cfd_dem.samples.size();
  };
  if (last_sample(r.common)) print_metrics(r.common.back(), ensemble);
  for (const auto& b : r.beside) {
    for (const auto& w : b.warnings) fmt::print(stderr, "warning: closure set '{}': {}\n", printable(b.label), printable(w));
    if (!last_sample(b.common)) continue;
    fmt::print("ROM with closure set '{}' ({:.3g} s wall, {} CVODE steps):\n", printable(b.label), b.rom.wall_seconds,
               b.rom.stats.steps);
    print_metrics(b.common.back(), ensemble);
  }
  const std::string plot_msg = compare::write_comparison(out_dir, c, r);
  fmt::print("\ntime: ROM {:.3g} s, CFD-DEM {:.4g} s{}: CFD-DEM / ROM = {:.3g}{}\n", r.rom.wall_seconds,
             r.cfd_dem.wall_seconds, r.cfd_dem_reused ? " (as it ran, read back)" : "", r.time_ratio(),
             ensemble ? " (one run of the ensemble)" : "");
  fmt::print("wrote {}/compare.csv, compare.json, {}{}rom/, cfd-dem/{}\n", printable(out_dir.path().string()),
             plot_msg.empty() ? "compare.svg, " : "", r.beside.empty() ? "" : "compare_closures.csv, ",
             ensemble ? ", cfd-dem-seed-*/" : "");
  if (!plot_msg.empty()) fmt::print(stderr, "note: {}\n", plot_msg);
  return 0;
}

} // namespace

void register_slot_commands(CLI::App& app, Action& action) {
  static SlotOptions o;
  CLI::App* dem = app.get_subcommand("dem");
  auto* slot = dem->add_subcommand("slot", "The seed's slot experiment as a coupled CFD-DEM run: bed profiles h(x, t) "
                                           "from the grains (CSV), dune metrics, grains and fluid as VTK, a JSON "
                                           "summary; checkpoints, --resume.");
  auto* cmp = app.add_subcommand("compare", "The same case through the ROM and through CFD-DEM: metrics side by side "
                                            "(absolute and relative differences), one plot overlaying the profiles.");
  for (auto* sub : {slot, cmp}) {
    sub->add_option("case", o.case_file, "Case file (TOML) with [slot], [[schedule]], [dem], [cfd]")
        ->required()
        ->check(CLI::ExistingFile);
    sub->add_option("--out", o.out_dir, "Output folder (default propdune-out/slot or propdune-out/compare)");
    sub->add_flag("--resume", o.resume, "Continue the CFD-DEM run from the folder's checkpoint if a killed run left one");
    sub->add_flag("--quiet", o.quiet, "No progress on stderr");
  }
  cmp->add_option("--also-closures", o.also_closures,
                  "Another closure set (a bundled name, or a .toml path from the working directory) for the ROM "
                  "to run with against the same CFD-DEM run, its rows in compare_closures.csv; one per flag, "
                  "repeatable")
      ->allow_extra_args(false);
  cmp->add_option("--seeds", o.seeds,
                  fmt::format("CFD-DEM runs of an ensemble, [dem] seed s, s + 1, ...: its metrics are their means, "
                              "with their standard deviation (1 .. {}; default 1)",
                              compare::max_seeds))
      ->check(CLI::Validator(
          [](const std::string& text) -> std::string { // a word or a count out of range: named with the range
            int n = 0;
            const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
            if (ec == std::errc() && end == text.data() + text.size() && n >= 1 && n <= compare::max_seeds) return {};
            return fmt::format("{} is not a whole number within 1 .. {} (the CFD-DEM runs of the ensemble)",
                               printable(text), compare::max_seeds); // CLI11 puts "--seeds: " before it
          },
          "", "seeds"));
  slot->callback([&action] { action = [] { return cmd_slot(o); }; });
  cmp->callback([&action] { action = [] { return cmd_compare(o); }; });
}

} // namespace propdune::cli
