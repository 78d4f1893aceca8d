// The files of a comparison (include/propdune/compare/comparison.hpp): the metric rows as CSV and
// JSON, and one gnuplot overlay of the two models' bank profiles (ROM lines, CFD-DEM points).
#include <cstddef>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/compare/comparison.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/plot.hpp"
#include "propdune/io/results.hpp"

namespace propdune::compare {
namespace {

using nlohmann::json;

std::string csv_value(const std::optional<double>& z) { return z ? fmt::format("{:.6g}", *z) : std::string(); }
json json_value(const std::optional<double>& z) { return z ? json(*z) : json(nullptr); }

/// The columns of a metric row (csv_row).
constexpr const char* kRowColumns = "t_s,metric,rom,cfd_dem,abs_diff,rel_diff,cfd_dem_sd,cfd_dem_runs\n";

/// One metric row's values (kRowColumns; 6 significant digits).
std::string csv_row(const CommonTime& ct, const MetricPair& m) {
  return fmt::format("{:.6g},{},{},{},{},{},{},{}\n", ct.t, m.name, csv_value(m.rom), csv_value(m.cfd_dem),
                     csv_value(m.abs_diff), csv_value(m.rel_diff), csv_value(m.cfd_dem_sd), m.cfd_dem_runs);
}

/// A text field of a CSV row, quoted (RFC 4180): a label may hold a comma or a quote.
std::string csv_text(const std::string& v) {
  std::string q = "\"";
  for (const char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

/// compare.csv: one row per common time and metric.
std::string metrics_csv(const ComparisonResult& r) {
  std::string csv = kRowColumns;
  for (const auto& ct : r.common)
    for (const auto& m : ct.metrics) csv += csv_row(ct, m);
  return csv;
}

/// compare_closures.csv: the rows of compare.csv for the case's own set and for each other set
/// the ROM ran with, a first column naming the set (the case's by its name, the others as given).
std::string closures_csv(const ComparisonResult& r) {
  std::string csv = std::string("closure_set,") + kRowColumns;
  auto rows = [&](const std::string& label, const std::vector<CommonTime>& common) {
    for (const auto& ct : common)
      for (const auto& m : ct.metrics) csv += csv_text(label) + "," + csv_row(ct, m);
  };
  rows(r.closure_set, r.common);
  for (const auto& b : r.beside) rows(b.label, b.common);
  return csv;
}

/// A "metrics" array of compare.json: the rows of compare.csv at full precision, null where empty.
json metrics_json(const std::vector<CommonTime>& common) {
  json rows = json::array();
  for (const auto& ct : common)
    for (const auto& m : ct.metrics)
      rows.push_back({{"t_s", ct.t}, {"metric", m.name}, {"rom", json_value(m.rom)},
                      {"cfd_dem", json_value(m.cfd_dem)}, {"abs_diff", json_value(m.abs_diff)},
                      {"rel_diff", json_value(m.rel_diff)}, {"cfd_dem_sd", json_value(m.cfd_dem_sd)},
                      {"cfd_dem_runs", m.cfd_dem_runs}});
  return rows;
}

/// The "beside" array of compare.json: per other closure set, its ROM run's wall time and rows.
json beside_json(const ComparisonResult& r) {
  json sets = json::array();
  for (const auto& b : r.beside)
    sets.push_back({{"label", b.label},
                    {"closure_set", b.closure_set},
                    {"path", b.path},
                    {"warnings", b.warnings},
                    {"rom_wall_seconds", b.rom.wall_seconds},
                    {"rom_steps", b.rom.stats.steps},
                    {"metrics", metrics_json(b.common)}});
  return sets;
}

/// Wall time of all the CFD-DEM runs, the first and the ensemble's further ones.
double ensemble_wall_seconds(const ComparisonResult& r) {
  double t = r.cfd_dem.wall_seconds;
  for (const auto& m : r.members) t += m.wall_seconds;
  return t;
}

/// The plotted times: at most five common times, evenly spaced, ending with the last.
std::vector<const CommonTime*> plotted_times(const ComparisonResult& r) {
  const std::size_t every = (r.common.size() + 4) / 5;
  std::vector<const CommonTime*> shown;
  for (std::size_t k = 0; k < r.common.size(); ++k)
    if ((r.common.size() - 1 - k) % every == 0) shown.push_back(&r.common[k]);
  return shown;
}

/// compare_profiles.dat: per plotted time two gnuplot data blocks, the ROM's cells then the
/// CFD-DEM's bins (block 2k and 2k+1 of the script).
std::string profiles_dat(const ComparisonResult& r, const std::vector<const CommonTime*>& shown) {
  std::string dat;
  for (const CommonTime* ct : shown) {
    const auto& h_rom = r.rom.snapshots[ct->rom_snapshot].h;
    const auto& h_dem = r.cfd_dem.profiles[ct->cfd_dem_sample];
    dat += fmt::format("# t = {:.6g} s: x_m h_rom_m (ROM cells)\n", ct->t);
    for (std::size_t i = 0; i < r.rom.x.size(); ++i) dat += fmt::format("{:.6g} {:.6g}\n", r.rom.x[i], h_rom[i]);
    dat += "\n\n";
    dat += fmt::format("# t = {:.6g} s: x_m h_cfd_dem_m (bins)\n", ct->t);
    for (std::size_t i = 0; i < r.cfd_dem.x.size(); ++i)
      dat += fmt::format("{:.6g} {:.6g}\n", r.cfd_dem.x[i], h_dem[i]);
    dat += "\n\n";
  }
  return dat;
}

/// compare.gp: ROM lines and CFD-DEM points over the slot, one colour per plotted time. The case
/// name reaches gnuplot as ARG2 only (io/plot.hpp).
std::string gnuplot_script(const Case& c, const std::vector<const CommonTime*>& shown) {
  std::string gp = fmt::format(
      "# gnuplot script written by propdune compare: ROM (lines) and CFD-DEM (points) bank profiles\n"
      "# Run as: gnuplot -c compare.gp OUTPUT.svg CASE_NAME\n"
      "set terminal svg size 1000,460 dynamic font 'sans,11'\nset output ARG1\n"
      "set title sprintf('%s: ROM (lines) vs CFD-DEM (points)', ARG2) noenhanced\n"
      "set xlabel 'x from the inlet (m)'\nset ylabel 'bank height h (m)'\n"
      "set xrange [0:{}]\nset yrange [0:{}]\nset key inside top right font ',9' maxrows 5\nset grid\narray T[{}] = [",
      c.slot.length, c.slot.height, shown.size());
  for (std::size_t q = 0; q < shown.size(); ++q) gp += fmt::format("{}{:.4g}", q ? "," : "", shown[q]->t);
  gp += fmt::format("]\nplot for [k=0:{0}] 'compare_profiles.dat' index 2*k using 1:2 with lines lw 1.5 lc k+1 "
                    "title sprintf('ROM t = %g s', T[k+1]), \\\n"
                    "     for [k=0:{0}] 'compare_profiles.dat' index 2*k+1 using 1:2 with points pt 7 ps 0.4 lc k+1 "
                    "title sprintf('CFD-DEM t = %g s', T[k+1])\n",
                    shown.size() - 1);
  return gp;
}

} // namespace

std::string write_comparison(io::OutputDir& out, const Case& c, const ComparisonResult& r) {
  if (r.common.empty()) throw SolverError("compare: the ROM and the CFD-DEM run have no output time in common");
  const auto shown = plotted_times(r);
  io::write_file_atomic(out / "compare.csv", metrics_csv(r));
  io::write_file_atomic(out / "compare_profiles.dat", profiles_dat(r, shown));
  io::write_file_atomic(out / "compare.gp", gnuplot_script(c, shown));
  const std::string plot_msg = io::render_gnuplot(out.path(), "compare.gp", "compare.svg", {c.name});
  if (r.beside.empty())
    io::remove_file(out / "compare_closures.csv"); // a former run's: not of this set
  else
    io::write_file_atomic(out / "compare_closures.csv", closures_csv(r));
  out.commit(json{{"propdune_version", PROPDUNE_VERSION},
                  {"case", c.name},
                  {"closure_set", r.closure_set},
                  {"rom_wall_seconds", r.rom.wall_seconds},
                  {"cfd_dem_wall_seconds", r.cfd_dem.wall_seconds},
                  {"cfd_dem_seeds", r.seeds},
                  {"cfd_dem_ensemble_wall_seconds", ensemble_wall_seconds(r)},
                  // With --resume a run read back keeps the wall time it stored when it ran (another
                  // session's, perhaps on other threads): these say which times those are.
                  {"cfd_dem_read_back", r.cfd_dem_reused},
                  {"cfd_dem_members_read_back", r.member_reused},
                  {"time_ratio_cfd_dem_over_rom", r.time_ratio()},
                  {"metrics", metrics_json(r.common)},
                  {"beside", beside_json(r)},
                  {"resolved_inputs", io::resolved_json(c)}}
                 .dump(2) +
             "\n");
  return plot_msg;
}

} // namespace propdune::compare
