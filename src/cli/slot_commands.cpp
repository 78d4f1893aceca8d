// CFD-DEM slot commands: `dem slot` (the seed's slot experiment as a coupled run) and `compare`
// (the same case through the ROM and through CFD-DEM, metrics side by side, one overlay plot).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "propdune/cfd/slot_run.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/plot.hpp"
#include "propdune/io/results.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/model.hpp"
#include "propdune/rom/results.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::cli {
namespace {

using nlohmann::json;

struct SlotOptions {
  std::string case_file, out_dir;
  bool resume = false, quiet = false;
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
  fmt::print("wrote {}/bed_profiles.csv, slot_series.csv, slot_summary.json{}\n", printable(opt.out_dir.string()),
             c.dem.vtk ? ", slot_grains.pvd, slot_fluid.pvd" : "");
  return 0;
}

/// The ROM snapshot at time t (within half a millisecond), or null.
const rom::Snapshot* rom_at(const rom::SimulationResult& r, double t) {
  for (const auto& s : r.snapshots)
    if (std::abs(s.t - t) < 5e-4) return &s;
  return nullptr;
}

int cmd_compare(const SlotOptions& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  io::OutputDir out_dir(o.out_dir.empty() ? std::filesystem::path("propdune-out") / "compare"
                                          : std::filesystem::path(o.out_dir));
  const std::filesystem::path& out = out_dir.path();
  io::make_subfolder(out / "rom"); // a link planted in place of a subfolder is removed, not followed
  io::make_subfolder(out / "cfd-dem");
  io::OutputDir rom_dir(out / "rom"), dem_dir(out / "cfd-dem"); // each subfolder locked too
  out_dir.begin_set("compare.json");
  fmt::print("propdune {} compare: case '{}' through the ROM and through CFD-DEM\n", PROPDUNE_VERSION, printable(c.name));
  // ROM, with output at the CFD-DEM profile times
  const auto set = closures::load_closure_set(c.numerics.closure_set);
  const rom::SlotModel model(c, set);
  const auto est = rom::estimate_equilibrium(model, c);
  const double t_end = c.cfd.end_time > 0 ? c.cfd.end_time : c.total_duration();
  rom::SimulateOptions ro;
  for (double t = c.numerics.output_interval; t < t_end - 1e-9; t += c.numerics.output_interval)
    ro.extra_output_times.push_back(t);
  ro.extra_output_times.push_back(t_end);
  const auto rr = rom::simulate(model, c, ro);
  rom::write_simulation(rom_dir, c, set, model, est, rr);
  fmt::print("ROM: {:.3g} s wall ({} CVODE steps)\n", rr.wall_seconds, rr.stats.steps);
  // CFD-DEM
  cfd::SlotRunOptions so;
  so.out_dir = dem_dir.path();
  so.resume = o.resume;
  so.progress = progress_printer(o.quiet, 5.0);
  const auto dr = cfd::run_slot(c, so);
  for (const auto& w : dr.warnings) fmt::print(stderr, "warning: {}\n", w);
  print_slot_result(dr);
  // Metrics side by side at every common time
  std::string csv = "t_s,metric,rom,cfd_dem,abs_diff,rel_diff\n";
  json rows = json::array();
  std::vector<double> common;
  std::vector<std::size_t> common_sample; // index into dr.samples
  fmt::print("\n{:>7} {:<22} {:>12} {:>12} {:>12} {:>9}\n", "t (s)", "metric", "ROM", "CFD-DEM", "ROM - DEM",
             "rel");
  for (std::size_t q = 0; q < dr.samples.size(); ++q) {
    const auto& ds = dr.samples[q];
    const rom::Snapshot* rs = rom_at(rr, ds.t);
    if (!rs || ds.t <= 0) continue;
    common.push_back(ds.t);
    common_sample.push_back(q);
    const auto& a = rs->metrics;
    const auto& b = ds.metrics;
    const std::vector<std::pair<std::string, std::pair<std::optional<double>, std::optional<double>>>> m = {
        {"crest_height_m", {a.crest_height, b.crest_height}},
        {"build_angle_deg", {a.build_angle_deg, b.build_angle_deg}},
        {"drawdown_angle_deg", {a.drawdown_angle_deg, b.drawdown_angle_deg}},
        {"unfilled_area_m2", {a.unfilled_area, b.unfilled_area}},
        {"dune_length_m", {a.dune_length, b.dune_length}},
        {"placed_mass_kg", {a.placed_mass, b.placed_mass}},
    };
    for (const auto& [name, v] : m) {
      const auto& [x, y] = v;
      std::optional<double> d, rel;
      if (x && y) {
        d = *x - *y;
        if (std::abs(*y) > 0) rel = *d / std::abs(*y);
      }
      auto s = [](const std::optional<double>& z) { return z ? fmt::format("{:.6g}", *z) : std::string(); };
      csv += fmt::format("{:.6g},{},{},{},{},{}\n", ds.t, name, s(x), s(y), s(d), s(rel));
      rows.push_back({{"t_s", ds.t}, {"metric", name}, {"rom", x ? json(*x) : json(nullptr)},
                      {"cfd_dem", y ? json(*y) : json(nullptr)}, {"abs_diff", d ? json(*d) : json(nullptr)},
                      {"rel_diff", rel ? json(*rel) : json(nullptr)}});
      if (q + 1 == dr.samples.size())
        fmt::print("{:>7.4g} {:<22} {:>12} {:>12} {:>12} {:>9}\n", ds.t, name, s(x), s(y), s(d),
                   rel ? fmt::format("{:+.1f} %", 100 * *rel) : "");
    }
  }
  if (common.empty()) throw SolverError("compare: the ROM and the CFD-DEM run have no output time in common");
  // The plot: at most five common times, evenly spaced, ending with the last.
  const std::size_t every = (common.size() + 4) / 5;
  std::vector<double> shown;
  std::string dat;
  for (std::size_t k = 0; k < common.size(); ++k) {
    if ((common.size() - 1 - k) % every != 0) continue;
    const std::size_t q = common_sample[k];
    const rom::Snapshot* rs = rom_at(rr, common[k]);
    shown.push_back(common[k]);
    dat += fmt::format("# t = {:.6g} s: x_m h_rom_m (ROM cells)\n", common[k]);
    for (std::size_t i = 0; i < rr.x.size(); ++i) dat += fmt::format("{:.6g} {:.6g}\n", rr.x[i], rs->h[i]);
    dat += "\n\n";
    dat += fmt::format("# t = {:.6g} s: x_m h_cfd_dem_m (bins)\n", common[k]);
    for (std::size_t i = 0; i < dr.x.size(); ++i) dat += fmt::format("{:.6g} {:.6g}\n", dr.x[i], dr.profiles[q][i]);
    dat += "\n\n";
  }
  io::write_file_atomic(out / "compare.csv", csv);
  io::write_file_atomic(out / "compare_profiles.dat", dat);
  std::string gp = fmt::format(
      "# gnuplot script written by propdune compare: ROM (lines) and CFD-DEM (points) bank profiles\n"
      "# Run as: gnuplot -c compare.gp OUTPUT.svg CASE_NAME\n"
      "set terminal svg size 1000,460 dynamic font 'sans,11'\nset output ARG1\n"
      "set title sprintf('%s: ROM (lines) vs CFD-DEM (points)', ARG2) noenhanced\n"
      "set xlabel 'x from the inlet (m)'\nset ylabel 'bank height h (m)'\n"
      "set xrange [0:{}]\nset yrange [0:{}]\nset key inside top right font ',9' maxrows 5\nset grid\narray T[{}] = [",
      c.slot.length, c.slot.height, shown.size());
  for (std::size_t q = 0; q < shown.size(); ++q) gp += fmt::format("{}{:.4g}", q ? "," : "", shown[q]);
  gp += fmt::format("]\nplot for [k=0:{0}] 'compare_profiles.dat' index 2*k using 1:2 with lines lw 1.5 lc k+1 "
                    "title sprintf('ROM t = %g s', T[k+1]), \\\n"
                    "     for [k=0:{0}] 'compare_profiles.dat' index 2*k+1 using 1:2 with points pt 7 ps 0.4 lc k+1 "
                    "title sprintf('CFD-DEM t = %g s', T[k+1])\n",
                    shown.size() - 1);
  io::write_file_atomic(out / "compare.gp", gp);
  const std::string plot_msg = io::render_gnuplot(out, "compare.gp", "compare.svg", {c.name});
  const double ratio = dr.wall_seconds / std::max(rr.wall_seconds, 1e-9);
  out_dir.commit(json{{"propdune_version", PROPDUNE_VERSION},
                             {"case", c.name},
                             {"closure_set", set.name},
                             {"rom_wall_seconds", rr.wall_seconds},
                             {"cfd_dem_wall_seconds", dr.wall_seconds},
                             {"time_ratio_cfd_dem_over_rom", ratio},
                             {"metrics", rows},
                             {"resolved_inputs", io::resolved_json(c)}}
                                .dump(2) + "\n");
  fmt::print("\ntime: ROM {:.3g} s, CFD-DEM {:.4g} s: CFD-DEM / ROM = {:.3g}\n", rr.wall_seconds, dr.wall_seconds,
             ratio);
  fmt::print("wrote {}/compare.csv, compare.json, {}rom/, cfd-dem/\n", out.string(),
             plot_msg.empty() ? "compare.svg, " : "");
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
  slot->callback([&action] { action = [] { return cmd_slot(o); }; });
  cmp->callback([&action] { action = [] { return cmd_compare(o); }; });
}

} // namespace propdune::cli
