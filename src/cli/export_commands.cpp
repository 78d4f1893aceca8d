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

liggghts::Experiment experiment_of(const std::string& name) {
  if (name == "bounce") return liggghts::Experiment::bounce;
  if (name == "tilt") return liggghts::Experiment::tilt;
  if (name == "roll") return liggghts::Experiment::roll;
  return liggghts::Experiment::repose;
}
const char* experiment_words(const std::string& name) {
  if (name == "bounce") return "bounce test";
  if (name == "tilt") return "tilt test";
  if (name == "roll") return "rolling test";
  return "collapse test";
}

/// import_summary.json in the run folder (the import's commit marker).
int write_import_summary(const std::string& dir, const nlohmann::json& j) {
  io::OutputDir out(dir);
  out.begin_set("import_summary.json");
  out.commit(j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  fmt::print("wrote {}/import_summary.json\n", printable(dir));
  return 0;
}

int cmd_export(const PeerCli& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  io::OutputDir out(o.dir); // locked while the deck is written
  const auto d = liggghts::export_deck(c, experiment_of(o.experiment), out.path());
  fmt::print("propdune {} export liggghts: {} of case '{}', {} grains, {} steps\n", PROPDUNE_VERSION,
             experiment_words(o.experiment), printable(c.name), d.grains, d.steps);
  for (const auto& n : d.notes) fmt::print("  note: {}\n", printable(n));
  fmt::print("wrote {}/{{{}}}; run it with: {} (from that folder)\n", printable(out.path().string()),
             fmt::join(d.files, ", "),
             o.experiment == "repose" ? "mpirun -np N liggghts -in in.liggghts" : "liggghts -in in.liggghts (one rank)");
  return 0;
}

int cmd_import_bounce(const PeerCli& o, const Case& c) {
  const auto r = liggghts::import_bounce(c, o.dir);
  fmt::print("propdune {} import liggghts: bounce test of case '{}' from {} ({} dumped states)\n", PROPDUNE_VERSION,
             printable(c.name), printable(o.dir), r.frames);
  fmt::print("  virtual lab: S1 = {:.6g} m, S2 = {:.6g} m; Eq. 2: V0 = {:.4g} m/s\n", r.S1, r.S2, r.V0);
  fmt::print("  e measured (Eqs 2-4) = {:.4f}   given (pw) = {:.4f}   (from the grain's velocity: {:.4f})\n",
             r.e_measured, r.e_given, r.e_direct);
  const nlohmann::json j = {{"engine", "LIGGGHTS"},
                            {"case", c.name},
                            {"experiment", "bounce"},
                            {"result",
                             {{"e_given", r.e_given},
                              {"e_measured_eqs_2_4", r.e_measured},
                              {"e_direct", r.e_direct},
                              {"S1_m", r.S1},
                              {"S2_m", r.S2},
                              {"V0_m_s", r.V0},
                              {"frames", r.frames}}}};
  return write_import_summary(o.dir, j);
}

int cmd_import_tilt(const PeerCli& o, const Case& c) {
  const auto im = liggghts::import_tilt(c, o.dir);
  const auto& r = im.result;
  fmt::print("propdune {} import liggghts: tilt test of case '{}' from {} ({} looks at the block, to step {} of {})\n",
             PROPDUNE_VERSION, printable(c.name), printable(o.dir), im.rows, im.last_step, im.deck_steps);
  if (!im.complete && !r.slid)
    fmt::print("  warning: the track stops at step {} of the deck's {}: LIGGGHTS stopped before the end (killed, or "
               "still running?)\n",
               im.last_step, im.deck_steps);
  if (r.slid)
    fmt::print("  sliding onset at {:.3f} deg (slid {:.3g} d at {:.3f} deg)\n  mu_s measured tan(alpha) = {:.4f}   "
               "given (pw) = {:.4f}   difference {:+.2f} %\n",
               r.onset_angle * to_deg, c.tilt.slide_distance, r.threshold_angle * to_deg, r.mu_s_measured, r.mu_s_given,
               100 * (r.mu_s_measured / r.mu_s_given - 1));
  else
    fmt::print("  the block did not slide up to {:.2f} deg: mu_s > {:.4g}\n", c.tilt.end_angle * to_deg,
               std::tan(c.tilt.end_angle));
  const nlohmann::json j = {{"engine", "LIGGGHTS"},
                            {"case", c.name},
                            {"experiment", "tilt"},
                            {"result",
                             {{"mu_s_given", r.mu_s_given},
                              {"mu_s_measured", r.slid ? nlohmann::json(r.mu_s_measured) : nlohmann::json(nullptr)},
                              {"slid", r.slid},
                              {"onset_angle_deg", r.slid ? nlohmann::json(r.onset_angle * to_deg) : nlohmann::json(nullptr)},
                              {"threshold_angle_deg",
                               r.slid ? nlohmann::json(r.threshold_angle * to_deg) : nlohmann::json(nullptr)},
                              {"rows", im.rows},
                              {"last_step", im.last_step},
                              {"deck_steps", im.deck_steps},
                              {"complete", im.complete}}}};
  return write_import_summary(o.dir, j);
}

int cmd_import_roll(const PeerCli& o, const Case& c) {
  const auto im = liggghts::import_roll(c, o.dir);
  const auto& r = im.result;
  fmt::print("propdune {} import liggghts: rolling test of case '{}' from {} ({} sensor records, {} averaged, to step "
             "{} of {})\n",
             PROPDUNE_VERSION, printable(c.name), printable(o.dir), im.rows, im.rows_averaged, im.last_step,
             im.deck_steps);
  if (!im.complete)
    fmt::print("  warning: the record stops at step {} of the deck's {}: LIGGGHTS stopped before the end (killed, or "
               "still running?)\n",
               im.last_step, im.deck_steps);
  fmt::print("  sensor force {:.4g} N under a normal load {:.4g} N on 3 grains\n  mu_r measured (torque balance, "
             "F_s/F_n) = {:.4g}   given (pw) = {:.4g}   difference {:+.2f} %\n  seed Eq. 1 as printed (F_s / 2F_n) = "
             "{:.4g}\n",
             r.sensor_force, im.normal_load, r.mu_r_torque_balance, r.mu_r_given,
             r.mu_r_given > 0 ? 100 * (r.mu_r_torque_balance / r.mu_r_given - 1) : 0.0, r.mu_r_eq1);
  const nlohmann::json j = {{"engine", "LIGGGHTS"},
                            {"case", c.name},
                            {"experiment", "roll"},
                            {"result",
                             {{"mu_r_given", r.mu_r_given},
                              {"mu_r_torque_balance", r.mu_r_torque_balance},
                              {"mu_r_seed_eq1", r.mu_r_eq1},
                              {"sensor_force_N", r.sensor_force},
                              {"normal_load_N", im.normal_load},
                              {"rows", im.rows},
                              {"rows_averaged", im.rows_averaged},
                              {"last_step", im.last_step},
                              {"deck_steps", im.deck_steps},
                              {"complete", im.complete}}}};
  return write_import_summary(o.dir, j);
}

int cmd_import(const PeerCli& o) {
  const Case c = io::read_case(o.case_file, io::CaseUse::dem);
  if (o.experiment == "bounce") return cmd_import_bounce(o, c);
  if (o.experiment == "tilt") return cmd_import_tilt(o, c);
  if (o.experiment == "roll") return cmd_import_roll(o, c);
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
  return write_import_summary(o.dir, j);
}

} // namespace

void register_export_commands(CLI::App& app, Action& action) {
  static PeerCli o;
  auto* ex = app.add_subcommand("export", "Write a DEM experiment as an input deck for another engine.");
  ex->require_subcommand(1);
  auto* el = ex->add_subcommand("liggghts", "A DEM experiment of a case as a LIGGGHTS deck: the collapse test (repose: "
                                            "in.liggghts, grains.data, the same grains; mpirun -np N liggghts), the "
                                            "bounce test (bounce: one grain on the inclined plate, plate.stl), the "
                                            "tilt test (tilt: the glued block under turning gravity) or the rolling "
                                            "test (roll: three grains between meshed plates).");
  el->add_option("case", o.case_file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  el->add_option("--out", o.dir, "Output folder")->required();
  el->add_option("--experiment", o.experiment, "The experiment: repose (default), bounce, tilt or roll")
      ->check(CLI::IsMember({"repose", "bounce", "tilt", "roll"}));
  el->callback([&action] { action = [] { return cmd_export(o); }; });

  auto* im = app.add_subcommand("import", "Read another engine's run back into propdune's measures.");
  im->require_subcommand(1);
  auto* il = im->add_subcommand("liggghts", "Measure a LIGGGHTS run of an exported deck as propdune measures its own: "
                                            "the collapse test's pile (its last dump; Eq. 5 and the surface fit) or "
                                            "the bounce test's restitution (seed Eqs 2-4), the tilt test's mu_s = tan "
                                            "alpha or the rolling test's mu_r; writes import_summary.json");
  il->add_option("dir", o.dir, "The LIGGGHTS run folder (dump.<step>.liggghts, or trajectory.liggghts for bounce)")
      ->required()
      ->check(CLI::ExistingDirectory);
  il->add_option("--case", o.case_file, "The case file the deck was exported from")->required()->check(CLI::ExistingFile);
  il->add_option("--experiment", o.experiment,
                 "The exported experiment: repose (default; the last dump.<step>.liggghts), bounce "
                 "(trajectory.liggghts, seed Eqs 2-4), tilt (track.liggghts, the sliding onset) or roll "
                 "(sensor.liggghts, the torque balance)")
      ->check(CLI::IsMember({"repose", "bounce", "tilt", "roll"}));
  il->callback([&action] { action = [] { return cmd_import(o); }; });
}

} // namespace propdune::cli
