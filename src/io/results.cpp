// Result files (see results.hpp).
#include "propdune/io/results.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/core/error.hpp"

namespace propdune::io {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {
json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
std::string_view regime_name(rom::EquilibriumRegime r) {
  switch (r) {
  case rom::EquilibriumRegime::bank: return "bank";
  case rom::EquilibriumRegime::no_bank: return "no bank: the flow carries all the proppant over the empty slot";
  case rom::EquilibriumRegime::screen_out: return "screen-out: no bank below the slot top carries the proppant";
  }
  return "?";
}
} // namespace

json resolved_json(const Case& c) {
  json j = json::array();
  for (const auto& p : c.resolved)
    j.push_back({{"key", p.key}, {"value", p.value}, {"unit", p.unit}, {"source", source_name(p.source)},
                 {"given", p.as_given}});
  return j;
}

json closure_set_json(const closures::ClosureSet& s) {
  return {{"name", s.name}, {"file", s.path}, {"description", s.description}, {"provenance", s.provenance}};
}

json model_constants_json(const rom::SlotModel& m) {
  return {{"terminal_velocity_m_per_s", m.terminal_velocity()},
          {"terminal_reynolds", m.terminal_reynolds()},
          {"wall_factor", m.wall_factor()},
          {"settling_velocity_m_per_s", m.settling_velocity()},
          {"richardson_zaki_exponent", m.hindered_exponent()},
          {"critical_shields_flat", m.critical_shields_flat()},
          {"repose_angle_deg", m.repose_angle() * 180.0 / 3.14159265358979323846},
          {"creep_coefficient_s3_per_m2", m.creep_coefficient()},
          {"cells", m.cells()},
          {"dx_m", m.dx()}};
}

json equilibrium_json(const rom::EquilibriumEstimate& e) {
  json crit = json::array();
  for (const auto& c : e.criteria)
    crit.push_back({{"name", c.name}, {"reference", c.reference}, {"velocity_m_per_s", c.velocity},
                    {"bank_height_m", opt(c.bank_height)}, {"note", c.note}});
  return {{"regime", regime_name(e.regime)},
          {"stage", e.stage + 1},
          {"height_m", e.height},
          {"height_fraction_of_H", e.height_fraction},
          {"velocity_m_per_s", e.velocity},
          {"shear_velocity_m_per_s", e.shear_velocity},
          {"shields", e.shields},
          {"critical_shields", e.critical_shields},
          {"bedload_flux_m3_per_s", e.bedload_flux},
          {"saltation_share_of_bedload", e.saltation_share},
          {"suspended_flux_m3_per_s", e.suspended_flux},
          {"injected_flux_m3_per_s", e.injected_flux},
          {"settling_length_m", e.settling_length},
          {"time_to_equilibrium_s", e.time_to_equilibrium},
          {"classic_criteria", crit}};
}

json metrics_json(const rom::DuneMetrics& m) {
  return {{"crest_height_m", m.crest_height},
          {"crest_fraction_of_H", m.crest_fraction},
          {"crest_x_up_m", m.crest_x_up},
          {"crest_x_down_m", m.crest_x_down},
          {"build_angle_deg", opt(m.build_angle_deg)},
          {"drawdown_angle_deg", opt(m.drawdown_angle_deg)},
          {"unfilled_area_m2", m.unfilled_area},
          {"unfilled_fraction", m.unfilled_fraction},
          {"dune_length_m", m.dune_length},
          {"placed_volume_m3", m.placed_volume},
          {"placed_mass_kg", m.placed_mass}};
}

json simulation_json(const Case& c, const closures::ClosureSet& s, const rom::SlotModel& m,
                     const rom::EquilibriumEstimate& e, const rom::SimulationResult& r) {
  json snaps = json::array();
  for (const auto& sn : r.snapshots)
    snaps.push_back({{"t_s", sn.t}, {"stage", sn.stage + 1}, {"metrics", metrics_json(sn.metrics)}});
  json events = json::array();
  for (const auto& ev : r.events) events.push_back({{"t_s", ev.t}, {"kind", ev.kind}, {"detail", ev.detail}});
  const auto& st = r.stats;
  return {{"propdune_version", PROPDUNE_VERSION},
          {"case", c.name},
          {"case_file", c.source_file},
          {"status", r.status},
          {"end_time_s", r.end_time},
          {"equilibrium_time_s", opt(r.equilibrium_time)},
          {"final_metrics", metrics_json(r.snapshots.back().metrics)},
          {"output_times", snaps},
          {"events", events},
          {"mass_balance_kg",
           {{"injected", r.balance.injected},
            {"bed", r.balance.bed},
            {"suspended", r.balance.suspended},
            {"flowed_out", r.balance.flowed_out},
            {"relative_error", r.balance.relative_error}}},
          {"cvode",
           {{"steps", st.steps},
            {"rhs_evals", st.rhs_evals},
            {"rhs_evals_for_jacobian", st.rhs_evals_jacobian},
            {"jacobian_evals", st.jacobian_evals},
            {"linear_setups", st.linear_setups},
            {"error_test_failures", st.error_test_failures},
            {"nonlinear_iterations", st.nonlinear_iterations},
            {"nonlinear_convergence_failures", st.nonlinear_failures},
            {"root_function_evals", st.root_evals},
            {"reinitialisations", st.reinits},
            {"last_step_s", st.last_step}}},
          {"wall_seconds", r.wall_seconds},
          {"equilibrium_estimate", equilibrium_json(e)},
          {"model_constants", model_constants_json(m)},
          {"closure_set", closure_set_json(s)},
          {"resolved_inputs", resolved_json(c)}};
}

void write_file_atomic(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + fmt::format(".tmp{}", std::random_device{}());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(fmt::format("cannot write {}", tmp.string()));
    out << text;
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp);
      throw InputError(fmt::format("writing {} failed", tmp.string()));
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp);
    throw InputError(fmt::format("cannot move {} into place: {}", file.string(), ec.message()));
  }
}

WrittenFiles write_simulation(const fs::path& dir, const Case& c, const closures::ClosureSet& s,
                              const rom::SlotModel& m, const rom::EquilibriumEstimate& e,
                              const rom::SimulationResult& r) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("--out {}: cannot create the folder: {}", dir.string(), ec.message()));
  WrittenFiles w;

  // Profiles: one row per cell and output time.
  std::string csv = "# propdune " PROPDUNE_VERSION " bank and suspension profiles; case " + c.name + "\n";
  csv += "t_s,x_m,h_m,c_volume_fraction\n";
  for (const auto& sn : r.snapshots)
    for (std::size_t i = 0; i < r.x.size(); ++i)
      csv += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g}\n", sn.t, r.x[i], sn.h[i], sn.c[i]);
  w.profiles_csv = dir / "profiles.csv";
  write_file_atomic(w.profiles_csv, csv);

  w.summary_json = dir / "summary.json";
  write_file_atomic(w.summary_json, simulation_json(c, s, m, e, r).dump(2) + "\n");

  // Plot (like seed Fig. 13): gnuplot data blocks + script, rendered to SVG when gnuplot exists.
  std::string dat;
  for (const auto& sn : r.snapshots) {
    dat += fmt::format("# t = {:.6g} s\n", sn.t);
    for (std::size_t i = 0; i < r.x.size(); ++i) dat += fmt::format("{:.6g} {:.6g}\n", r.x[i], sn.h[i]);
    dat += "\n\n";
  }
  write_file_atomic(dir / "dune_profiles.dat", dat);
  std::string gp = fmt::format(
      "# gnuplot script written by propdune: bank profiles h(x) at the output times\n"
      "set terminal svg size 900,420 dynamic font 'sans,11'\n"
      "set output 'dune.svg'\n"
      "set title \"{} - bank profiles (propdune ROM, closures '{}')\" noenhanced\n"
      "set xlabel 'x from the inlet (m)'\nset ylabel 'bank height h (m)'\n"
      "set xrange [0:{}]\nset yrange [0:{}]\nset key outside right title 't (s)'\nset grid\n"
      "array T[{}] = [",
      c.name, s.name, c.slot.length, c.slot.height, r.snapshots.size());
  for (std::size_t k = 0; k < r.snapshots.size(); ++k)
    gp += fmt::format("{}{:.4g}", k ? "," : "", r.snapshots[k].t);
  gp += fmt::format("]\nplot for [k=0:{}] 'dune_profiles.dat' index k using 1:2 with lines lw 1.5 "
                    "title sprintf('%g', T[k+1])\n",
                    r.snapshots.size() - 1);
  write_file_atomic(dir / "dune.gp", gp);
  w.plot_message = render_gnuplot(dir, "dune.gp");
  if (w.plot_message.empty()) w.plot = dir / "dune.svg";
  return w;
}

std::string render_gnuplot(const std::filesystem::path& dir, const std::string& script) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0)
    return fmt::format("gnuplot not found: the plot was not made (install gnuplot-nox; then run 'gnuplot {}' in the "
                       "output folder). The data files are written.",
                       script);
  // Shell-quote the folder ('...' with each ' written as '\'').
  std::string quoted = "'";
  for (char ch : dir.string()) quoted += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  quoted += "'";
  const std::string cmd = fmt::format("cd {} && gnuplot {} > /dev/null 2>&1", quoted, script);
  if (std::system(cmd.c_str()) != 0)
    return fmt::format("gnuplot failed on {}: the plot was not made; the data files are written.", script);
  return {};
}

} // namespace propdune::io
