// ROM commands of the propdune CLI: check, equilibrium, simulate, reference, closures.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <iostream>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/results.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/results.hpp"
#include "propdune/rom/shear_ratio.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::cli {
namespace {

std::string fmt_bank(const rom::Criterion& c, double H) {
  return c.bank_height ? fmt::format("{:.4g} m ({:.1f} % of H)", *c.bank_height, 100 * *c.bank_height / H)
                       : "no bank: " + c.note;
}

int cmd_check(const std::string& file) {
  const Case c = io::read_case(file);
  const auto set = closures::load_closure_set(c.numerics.closure_set);
  // Build the model and the estimate of every stage: what the closures reject (a grain outside
  // the drag law's range, say) is found here, not at run time.
  const rom::SlotModel model(c, set);
  for (int k = 0; k < static_cast<int>(c.schedule.size()); ++k) (void)rom::estimate_equilibrium(model, c, k);
  // Names and given texts come from the file: printed through printable() (no raw control bytes).
  fmt::print("{}: valid case '{}'; closure set '{}' ({})\n\n", printable(file), printable(c.name),
             printable(set.name), printable(set.path));
  std::size_t w = 0;
  for (const auto& p : c.resolved) w = std::max(w, p.key.size());
  fmt::print("{:<{}}  {:>14}  {:<7}  {:<8}  {}\n", "key", w, "value (SI)", "unit", "source", "as given");
  for (const auto& p : c.resolved)
    fmt::print("{:<{}}  {:>14}  {:<7}  {:<8}  {}\n", printable(p.key), w, printable(p.value), printable(p.unit),
               source_name(p.source), printable(p.as_given));
  return 0;
}

int cmd_equilibrium(const std::string& file, bool as_json, std::optional<int> stage) {
  const Case c = io::read_case(file);
  const auto set = closures::load_closure_set(c.numerics.closure_set);
  const rom::SlotModel model(c, set);
  const auto e = rom::estimate_equilibrium(model, c, stage ? std::optional<int>(*stage - 1) : std::nullopt);
  const auto ratio = rom::paper_shear_ratio(set);
  const auto warnings = rom::range_warnings(set, c, e);
  if (as_json) {
    nlohmann::json j = {{"case", c.name},
                        {"equilibrium", rom::equilibrium_json(e)},
                        {"warnings", warnings},
                        {"model_constants", rom::model_constants_json(model)},
                        {"closure_set", rom::closure_set_json(set)},
                        {"seed_shear_velocity_ratio_case3_case1",
                         {{"computed", ratio.computed}, {"paper", ratio.paper}, {"explanation", ratio.explanation}}},
                        {"resolved_inputs", io::resolved_json(c)}};
    fmt::print("{}\n", j.dump(2));
    return 0;
  }
  const double H = c.slot.height;
  const Stage& s = c.schedule[e.stage];
  fmt::print("propdune {} equilibrium: case '{}', closure set '{}'\n", PROPDUNE_VERSION, printable(c.name),
             printable(set.name));
  for (const auto& w : warnings) fmt::print("warning: {}\n", printable(w));
  fmt::print("stage {} '{}': rate {:.4g} m^3/s, concentration {:.4g} (volume fraction), proppant {} "
             "(d = {:.4g} mm)\n\n",
             e.stage + 1, printable(s.name), s.rate, s.concentration, printable(c.proppant.description),
             c.proppant.diameter() * 1e3);
  switch (e.regime) {
  case rom::EquilibriumRegime::bank: fmt::print("A bank forms and stops growing at equilibrium.\n"); break;
  case rom::EquilibriumRegime::no_bank:
    if (s.rate <= 0 || s.concentration <= 0)
      fmt::print("No bank from this stage: it pumps no {}.\n", s.rate <= 0 ? "slurry" : "proppant");
    else
      fmt::print("No bank: the flow carries all the proppant over a bed thinner than the mobile layer "
                 "({:.3g} m).\n", model.availability_height());
    break;
  case rom::EquilibriumRegime::screen_out:
    fmt::print("SCREEN-OUT: no bank below the slot top carries the proppant; the slot plugs.\n");
    break;
  }
  fmt::print("  equilibrium height          {:.4g} m  ({:.1f} % of H = {:.4g} m)\n", e.height,
             100 * e.height_fraction, H);
  fmt::print("  velocity over the bank      {:.4g} m/s\n", e.velocity);
  fmt::print("  shear velocity u*           {:.4g} m/s  (Shields {:.3g}, critical {:.3g})\n", e.shear_velocity,
             e.shields, e.critical_shields);
  fmt::print("  bedload / suspended flux    {:.4g} / {:.4g} m^3/s of grains (injected {:.4g}); saltation "
             "{:.0f} % of bedload\n",
             e.bedload_flux, e.suspended_flux, e.injected_flux, 100 * e.saltation_share);
  fmt::print("  settling velocity w_s       {:.4g} m/s (Re_t {:.3g}, wall factor {:.3f}); settling length "
             "{:.4g} m\n",
             model.settling_velocity(), model.terminal_reynolds(), model.wall_factor(), e.settling_length);
  fmt::print("  time to equilibrium (est.)  {:.4g} s\n\n", e.time_to_equilibrium);
  fmt::print("Classic criteria (velocity over the bank -> bank height it implies):\n");
  for (const auto& cr : e.criteria)
    fmt::print("  {:<64} {:>12} -> {}\n      [{}]\n", cr.name,
               cr.velocity > 0 ? fmt::format("{:.4g} m/s", cr.velocity) : std::string("n/a"), fmt_bank(cr, H),
               cr.reference);
  fmt::print("\nSeed Eq. 27, shear-velocity ratio case 3 / case 1 at equal flux: {:.4f} (paper prints {:.4f})\n  {}\n",
             ratio.computed, ratio.paper, ratio.explanation);
  return 0;
}

int cmd_simulate(const std::string& file, const std::string& out_dir, bool quiet) {
  const Case c = io::read_case(file);
  const auto set = closures::load_closure_set(c.numerics.closure_set);
  const rom::SlotModel model(c, set);
  const auto est = rom::estimate_equilibrium(model, c);
  io::OutputDir out(out_dir); // writable and locked before any work
  rom::SimulateOptions opt;
  if (!quiet)
    opt.progress = [start = std::chrono::steady_clock::now()](double t, double t_end, long steps) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double eta = t > 0 ? wall * (t_end - t) / t : 0.0;
      fmt::print(stderr, "simulate: t = {:.4g} / {:.4g} s ({:.0f} %), {} steps, {:.1f} s elapsed, ETA {:.1f} s\n", t,
                 t_end, 100 * t / t_end, steps, wall, eta);
    };
  const auto r = rom::simulate(model, c, opt);
  const auto files = rom::write_simulation(out, c, set, model, est, r);
  const auto& m = r.snapshots.back().metrics;
  fmt::print("propdune {} simulate: case '{}', closure set '{}', {} cells\n", PROPDUNE_VERSION, printable(c.name),
             printable(set.name), model.cells());
  for (const auto& w : rom::range_warnings(set, c, est)) fmt::print("warning: {}\n", printable(w));
  for (const auto& w : rom::run_warnings(model, r)) fmt::print("warning: {}\n", printable(w));
  fmt::print("status {} at t = {:.4g} s ({:.3g} s wall, {} CVODE steps)\n", r.status, r.end_time, r.wall_seconds,
             r.stats.steps);
  for (const auto& ev : r.events)
    fmt::print("  event t = {:<10.4g} {:<12} {}\n", ev.t, ev.kind, printable(ev.detail));
  fmt::print("final bank: crest {:.4g} m ({:.1f} % of H), build angle {}, drawdown angle {}, unfilled area near "
             "the inlet {:.3g} m^2, dune length {:.4g} m, placed {:.4g} kg\n",
             m.crest_height, 100 * m.crest_fraction,
             m.build_angle_deg ? fmt::format("{:.1f} deg", *m.build_angle_deg) : "n/a",
             m.drawdown_angle_deg ? fmt::format("{:.1f} deg", *m.drawdown_angle_deg) : "n/a", m.unfilled_area,
             m.dune_length, m.placed_mass);
  fmt::print("instant estimate: h_eq {:.4g} m; mass balance: injected {:.4g} kg = bed {:.4g} + suspended {:.4g} + "
             "out {:.4g} (relative error {:.2e})\n",
             est.height, r.balance.injected, r.balance.bed, r.balance.suspended, r.balance.flowed_out,
             r.balance.relative_error);
  fmt::print("wrote {}, {}{}\n", printable(files.profiles_csv.string()), printable(files.summary_json.string()),
             files.plot.empty() ? "" : ", " + printable(files.plot.string()));
  if (!files.plot_message.empty()) fmt::print(stderr, "note: {}\n", files.plot_message);
  return 0;
}


int cmd_closures() {
  const auto names = closures::available_closure_sets();
  if (names.empty()) { // a folder without sets (a PROPDUNE_CLOSURES that names none): say so, not nothing
    const char* env = std::getenv("PROPDUNE_CLOSURES");
    throw InputError(fmt::format("closures: no closure sets (*.toml) in {}{}", printable(closures::closures_dir().string()),
                                 env && *env ? " (the folder PROPDUNE_CLOSURES names)" : ""));
  }
  for (const auto& n : names) {
    const auto s = closures::load_closure_set(n);
    fmt::print("{:<10} {}\n", printable(s.name), printable(s.description));
  }
  return 0;
}

struct RomOptions {
  std::string case_file, out_dir = "propdune-out";
  bool as_json = false, quiet = false;
  int stage = 0;
};

} // namespace

void register_rom_commands(CLI::App& app, Action& action) {
  static RomOptions o; // lives as long as the app's parse

  auto* check = app.add_subcommand("check", "Validate a case file and print every resolved parameter in SI, "
                                            "with its unit and source (file, default, derived).");
  check->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  check->callback([&action] { action = [] { return cmd_check(o.case_file); }; });

  auto* eq = app.add_subcommand("equilibrium", "Instant equilibrium bank height, velocity and shear velocity "
                                               "over the bank, time to equilibrium, and the classic criteria.");
  eq->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  eq->add_flag("--json", o.as_json, "Print JSON instead of text");
  eq->add_option("--stage", o.stage, "Schedule stage (1-based; default: the first stage with proppant)")
      ->check(CLI::Range(1, 100000));
  eq->callback([&action] {
    action = [] {
      return cmd_equilibrium(o.case_file, o.as_json, o.stage > 0 ? std::optional<int>(o.stage) : std::nullopt);
    };
  });

  auto* sim = app.add_subcommand("simulate", "Transient 1-D dune evolution through the pump schedule (CVODE). "
                                             "Writes profiles.csv, summary.json and dune.svg.");
  sim->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  sim->add_option("--out", o.out_dir, "Output folder")->capture_default_str();
  sim->add_flag("--quiet", o.quiet, "No progress on stderr");
  sim->callback([&action] { action = [] { return cmd_simulate(o.case_file, o.out_dir, o.quiet); }; });

  app.add_subcommand("reference", "Print the case-file reference (Markdown) generated from the parameter "
                                  "declarations.")
      ->callback([&action] {
        action = [] {
          fmt::print("{}", closures::case_file_reference_markdown());
          return 0;
        };
      });
  app.add_subcommand("closures", "List the bundled closure sets.")->callback([&action] { action = cmd_closures; });
}

} // namespace propdune::cli
