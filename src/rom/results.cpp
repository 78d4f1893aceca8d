// The ROM's result files (see rom/results.hpp).
#include "propdune/rom/results.hpp"

#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/io/plot.hpp"
#include "propdune/io/results.hpp"

namespace propdune::rom {

using nlohmann::json;

namespace {
json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
std::string_view regime_name(EquilibriumRegime r) {
  switch (r) {
  case EquilibriumRegime::bank: return "bank";
  case EquilibriumRegime::no_bank: return "no bank: the flow carries all the proppant over the empty slot";
  case EquilibriumRegime::screen_out: return "screen-out: no bank below the slot top carries the proppant";
  }
  return "?";
}
} // namespace

json closure_set_json(const closures::ClosureSet& s) {
  json j = {{"name", s.name}, {"file", s.path}, {"description", s.description}, {"provenance", s.provenance}};
  if (s.fit_provenance) // a set fitted from DEM runs: what made it
    j["fitted"] = {{"version", s.fit_provenance->version},
                   {"git_commit", s.fit_provenance->git_commit},
                   {"matrix", s.fit_provenance->matrix},
                   {"date", s.fit_provenance->date}};
  return j;
}

std::vector<std::string> range_warnings(const closures::ClosureSet& s, const Case& c, const EquilibriumEstimate& e) {
  return closures::range_warnings(s, c, {c.slot.height - e.height, e.shields});
}

std::vector<std::string> run_warnings(const SlotModel& m, const SimulationResult& r) {
  std::vector<std::string> w;
  if (r.snapshots.empty()) return w;
  // A fed face stands within the avalanche onset's 2 w above repose (closures::avalanche_ramp; the
  // paper slot's faces at 29-32 deg, the onset's top at 33.2); 5 deg beyond that, K sets the angle.
  constexpr double kExcessDeg = 5.0;
  const double repose = m.repose_angle() * 180.0 / std::numbers::pi;
  const double onset_top =
      std::atan(std::tan(m.repose_angle()) + 2.0 * m.avalanche_onset_width()) * 180.0 / std::numbers::pi;
  const auto& mt = r.snapshots.back().metrics;
  const std::pair<const char*, std::optional<double>> faces[] = {{"build", mt.build_angle_deg},
                                                                   {"drawdown", mt.drawdown_angle_deg}};
  for (const auto& [name, angle] : faces)
    if (angle && *angle > onset_top + kExcessDeg)
      w.push_back(fmt::format(
          "the {} face stands at {:.1f} deg, {:.1f} deg above the repose angle {:.1f} deg: the avalanche relaxation "
          "(closure set avalanche.K) does not carry what settles on a face this tall, so the {} angle and the "
          "unfilled area near the inlet depend on avalanche.K (docs/design.md 2.3.9)",
          name, *angle, *angle - repose, repose, name));
  return w;
}

json model_constants_json(const SlotModel& m) {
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

json equilibrium_json(const EquilibriumEstimate& e) {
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

json simulation_json(const Case& c, const closures::ClosureSet& s, const SlotModel& m,
                     const EquilibriumEstimate& e, const SimulationResult& r) {
  json snaps = json::array();
  for (const auto& sn : r.snapshots)
    snaps.push_back({{"t_s", sn.t}, {"stage", sn.stage + 1}, {"metrics", io::metrics_json(sn.metrics)}});
  json events = json::array();
  for (const auto& ev : r.events) events.push_back({{"t_s", ev.t}, {"kind", ev.kind}, {"detail", ev.detail}});
  const auto& st = r.stats;
  return {{"propdune_version", PROPDUNE_VERSION},
          {"case", c.name},
          {"case_file", c.source_file},
          {"status", r.status},
          {"end_time_s", r.end_time},
          {"equilibrium_time_s", opt(r.equilibrium_time)},
          {"final_metrics", io::metrics_json(r.snapshots.back().metrics)},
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
          {"warnings",
           [&] {
             auto w = range_warnings(s, c, e);
             for (auto& x : run_warnings(m, r)) w.push_back(std::move(x));
             return w;
           }()},
          {"model_constants", model_constants_json(m)},
          {"closure_set", closure_set_json(s)},
          {"resolved_inputs", io::resolved_json(c)}};
}

WrittenFiles write_simulation(io::OutputDir& dir, const Case& c, const closures::ClosureSet& s,
                              const SlotModel& m, const EquilibriumEstimate& e,
                              const SimulationResult& r) {
  dir.begin_set("summary.json"); // until the new summary stands, the folder reads as unfinished
  WrittenFiles w;

  // Profiles: one row per cell and output time.
  std::string csv = "# propdune " PROPDUNE_VERSION " bank and suspension profiles; case " + c.name + "\n";
  csv += "t_s,x_m,h_m,c_volume_fraction\n";
  for (const auto& sn : r.snapshots)
    for (std::size_t i = 0; i < r.x.size(); ++i)
      csv += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g}\n", sn.t, r.x[i], sn.h[i], sn.c[i]);
  w.profiles_csv = dir / "profiles.csv";
  io::write_file_atomic(w.profiles_csv, csv);

  // Plot (like seed Fig. 13): at most 12 profiles, one gnuplot data block each. The case and
  // closure-set names go to gnuplot as arguments (ARG2, ARG3), never into the script.
  const auto shown = io::plotted_profiles(r.snapshots.size());
  std::string dat, times;
  for (std::size_t k : shown) {
    const auto& sn = r.snapshots[k];
    dat += fmt::format("# t = {:.6g} s\n", sn.t);
    for (std::size_t i = 0; i < r.x.size(); ++i) dat += fmt::format("{:.6g} {:.6g}\n", r.x[i], sn.h[i]);
    dat += "\n\n";
    times += fmt::format("{}{:.4g}", times.empty() ? "" : ",", sn.t);
  }
  io::write_file_atomic(dir / "dune_profiles.dat", dat);
  const std::string gp = fmt::format(
      "# gnuplot script written by propdune: bank profiles h(x) at the output times.\n"
      "# Run as: gnuplot -c dune.gp OUTPUT.svg CASE_NAME CLOSURE_SET_NAME\n"
      "set terminal svg size 900,420 dynamic font 'sans,11'\n"
      "set output ARG1\n"
      "set title sprintf(\"%s - bank profiles (propdune ROM, closures '%s')\", ARG2, ARG3) noenhanced\n"
      "set xlabel 'x from the inlet (m)'\nset ylabel 'bank height h (m)'\n"
      "set xrange [0:{}]\nset yrange [0:{}]\nset key outside right title 't (s)'\nset grid\n"
      "array T[{}] = [{}]\n"
      "plot for [k=0:{}] 'dune_profiles.dat' index k using 1:2 with lines lw 1.5 title sprintf('%g', T[k+1])\n",
      c.slot.length, c.slot.height, shown.size(), times, shown.size() - 1);
  io::write_file_atomic(dir / "dune.gp", gp);
  w.plot_message = io::render_gnuplot(dir.path(), "dune.gp", "dune.svg", {c.name, s.name});
  if (w.plot_message.empty()) w.plot = dir / "dune.svg";
  else io::remove_file(dir / "dune.svg"); // no stale plot of an earlier run beside the new data

  w.summary_json = dir / "summary.json";
  dir.commit(simulation_json(c, s, m, e, r).dump(2) + "\n");
  return w;
}

} // namespace propdune::rom
