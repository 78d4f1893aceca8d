// `propdune export liggghts` and `propdune import liggghts`: the DEM experiments in LIGGGHTS and
// its results measured as propdune measures its own (liggghts/liggghts.hpp).
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/files.hpp"
#include "propdune/liggghts/liggghts.hpp"

namespace propdune::cli {
namespace {

struct PeerCli {
  std::string case_file, dir, experiment = "repose";
};

constexpr double to_deg = 180 / std::numbers::pi;

int cmd_export(const PeerCli& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  io::OutputDir out(o.dir); // locked while the deck is written
  const auto d = liggghts::export_deck(c, liggghts::Experiment::repose, out.path());
  fmt::print("propdune {} export liggghts: collapse test of case '{}', {} grains, {} steps\n", PROPDUNE_VERSION,
             printable(c.name), d.grains, d.steps);
  for (const auto& n : d.notes) fmt::print("  note: {}\n", printable(n));
  fmt::print("wrote {}/{{{}}}; run it with: mpirun -np N liggghts -in in.liggghts (from that folder)\n",
             printable(out.path().string()), fmt::join(d.files, ", "));
  return 0;
}

int cmd_import(const PeerCli& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  const auto r = liggghts::import_repose(c, o.dir);
  fmt::print("propdune {} import liggghts: collapse test of case '{}' from {} (step {}, {:.4g} s after the gate, {} "
             "grains)\n",
             PROPDUNE_VERSION, printable(c.name), printable(o.dir), r.step, r.time, r.grains);
  if (!r.complete)
    fmt::print("  warning: the last dump is step {} of the deck's {}: LIGGGHTS stopped before the end (killed, or "
               "still running?); the pile is measured where it stopped\n",
               r.step, r.deck_steps);
  if (r.lost > 0) fmt::print("  note: {} grains of the build are not in the dump (they left the domain)\n", r.lost);
  fmt::print("  angle of repose: Eq. 5 {:.2f} deg, surface fit {:.2f} deg (pile height {:.4g} m, slope length {:.4g} "
             "m)\n  99th-percentile speed {:.3g} m/s: {}\n",
             r.angle_eq5 * to_deg, r.angle_fit * to_deg, r.H, r.L, r.p99_speed,
             r.at_rest ? "at rest" : "NOT at rest by repose.rest_speed");
  const nlohmann::json j = {{"engine", "LIGGGHTS"},
                            {"case", c.name},
                            {"result",
                             {{"angle_eq5_deg", r.angle_eq5 * to_deg},
                              {"angle_fit_deg", r.angle_fit * to_deg},
                              {"pile_height_m", r.H},
                              {"slope_length_m", r.L},
                              {"at_rest", r.at_rest},
                              {"p99_speed_m_s", r.p99_speed},
                              {"time_after_gate_s", r.time},
                              {"step", r.step},
                              {"deck_steps", r.deck_steps},
                              {"complete", r.complete},
                              {"grains", r.grains},
                              {"lost", r.lost}}}};
  io::OutputDir out(o.dir);
  out.begin_set("import_summary.json");
  out.commit(j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  fmt::print("wrote {}/import_summary.json\n", printable(o.dir));
  return 0;
}

} // namespace

void register_export_commands(CLI::App& app, Action& action) {
  static PeerCli o;
  auto* ex = app.add_subcommand("export", "Write a DEM experiment as an input deck for another engine.");
  ex->require_subcommand(1);
  auto* el = ex->add_subcommand("liggghts", "The collapse test (repose) of a case as a LIGGGHTS deck (in.liggghts, "
                                            "grains.data: the same grains), run with mpirun -np N liggghts.");
  el->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  el->add_option("--out", o.dir, "Output folder")->required();
  el->add_option("--experiment", o.experiment, "The experiment (repose)")->check(CLI::IsMember({"repose"}));
  el->callback([&action] { action = [] { return cmd_export(o); }; });

  auto* im = app.add_subcommand("import", "Read another engine's run back into propdune's measures.");
  im->require_subcommand(1);
  auto* il = im->add_subcommand("liggghts", "Measure the pile of a LIGGGHTS collapse run (its last dump) as propdune's "
                                            "collapse test does: Eq. 5 and the surface fit; writes import_summary.json");
  il->add_option("dir", o.dir, "The LIGGGHTS run folder (dump.<step>.liggghts)")->required()->check(CLI::ExistingDirectory);
  il->add_option("--case", o.case_file, "The case file the deck was exported from")->required()->check(CLI::ExistingFile);
  il->callback([&action] { action = [] { return cmd_import(o); }; });
}

} // namespace propdune::cli
