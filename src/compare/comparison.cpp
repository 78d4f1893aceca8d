// The ROM and the CFD-DEM run of one case, paired at their common output times
// (include/propdune/compare/comparison.hpp). The files are written by comparison_files.cpp.
#include "propdune/compare/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/error.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/model.hpp"
#include "propdune/rom/results.hpp"

namespace propdune::compare {
namespace {

/// The rom/ and cfd-dem/ subfolders made (in that order) before either is locked; returns rom/.
std::filesystem::path make_subfolders(const io::OutputDir& out) {
  io::make_subfolder(out / "rom"); // a link planted in place of a subfolder is removed, not followed
  io::make_subfolder(out / "cfd-dem");
  return out / "rom";
}

/// One metric of both models and their differences (file header of comparison.hpp).
MetricPair metric_pair(std::string name, std::optional<double> rom, std::optional<double> cfd_dem) {
  MetricPair p{std::move(name), rom, cfd_dem, {}, {}};
  if (rom && cfd_dem) {
    p.abs_diff = *rom - *cfd_dem;
    if (std::abs(*cfd_dem) > 0) p.rel_diff = *p.abs_diff / std::abs(*cfd_dem);
  }
  return p;
}

/// The six metrics of one common time, in the order of CommonTime::metrics.
std::vector<MetricPair> metric_pairs(const DuneMetrics& a, const DuneMetrics& b) {
  return {metric_pair("crest_height_m", a.crest_height, b.crest_height),
          metric_pair("build_angle_deg", a.build_angle_deg, b.build_angle_deg),
          metric_pair("drawdown_angle_deg", a.drawdown_angle_deg, b.drawdown_angle_deg),
          metric_pair("unfilled_area_m2", a.unfilled_area, b.unfilled_area),
          metric_pair("dune_length_m", a.dune_length, b.dune_length),
          metric_pair("placed_mass_kg", a.placed_mass, b.placed_mass)};
}

} // namespace

ComparisonFolders::ComparisonFolders(io::OutputDir& out)
    : rom(make_subfolders(out)), cfd_dem(out / "cfd-dem") { // each subfolder locked too
  out.begin_set(commit_marker);
}

double ComparisonResult::time_ratio() const { return cfd_dem.wall_seconds / std::max(rom.wall_seconds, 1e-9); }

std::optional<std::size_t> rom_snapshot_at(const rom::SimulationResult& r, double t) {
  for (std::size_t k = 0; k < r.snapshots.size(); ++k)
    if (std::abs(r.snapshots[k].t - t) < 5e-4) return k;
  return std::nullopt;
}

std::vector<CommonTime> common_times(const rom::SimulationResult& rom, const cfd::SlotRunResult& cfd_dem) {
  std::vector<CommonTime> common;
  for (std::size_t q = 0; q < cfd_dem.samples.size(); ++q) {
    const auto& ds = cfd_dem.samples[q];
    const auto k = rom_snapshot_at(rom, ds.t);
    if (!k || ds.t <= 0) continue;
    common.push_back({ds.t, *k, q, metric_pairs(rom.snapshots[*k].metrics, ds.metrics)});
  }
  return common;
}

std::vector<OtherSet> load_other_sets(const Case& c, const std::vector<std::string>& args) {
  auto refuse = [](const std::string& arg, const std::string& why) {
    return InputError(fmt::format("--also-closures '{}': {}", printable(arg), why));
  };
  // A set is the file it is read from (a bundled name and its file's path are the same set).
  auto file_of = [](const std::string& path) {
    std::error_code ec;
    const auto f = std::filesystem::weakly_canonical(path, ec);
    return ec ? path : f.string();
  };
  std::vector<std::string> files{file_of(closures::load_closure_set(c.numerics.closure_set).path)};
  std::vector<OtherSet> sets;
  for (const auto& arg : args) {
    if (arg.empty()) throw refuse(arg, "an empty name (a bundled set's name, or a path ending in .toml)");
    OtherSet o{arg, {}};
    try {
      o.set = closures::load_closure_set(arg);
    } catch (const InputError& e) {
      throw refuse(arg, e.what());
    }
    const std::string file = file_of(o.set.path);
    if (std::find(files.begin(), files.end(), file) != files.end())
      throw refuse(arg, fmt::format("{} is the case's own set or one given before", printable(o.set.path)));
    files.push_back(file);
    sets.push_back(std::move(o));
  }
  return sets;
}

ComparisonResult run_comparison(const Case& c, ComparisonFolders& folders, const ComparisonOptions& opt) {
  ComparisonResult res;
  // The ROM, with output at the CFD-DEM profile times.
  const auto set = closures::load_closure_set(c.numerics.closure_set);
  res.closure_set = set.name;
  const rom::SlotModel model(c, set);
  const auto est = rom::estimate_equilibrium(model, c);
  const double t_end = c.cfd.end_time > 0 ? c.cfd.end_time : c.total_duration();
  rom::SimulateOptions ro;
  for (double t = c.numerics.output_interval; t < t_end - 1e-9; t += c.numerics.output_interval)
    ro.extra_output_times.push_back(t);
  ro.extra_output_times.push_back(t_end);
  res.rom = rom::simulate(model, c, ro);
  rom::write_simulation(folders.rom, c, set, model, est, res.rom);
  if (opt.rom_done) opt.rom_done(res.rom);
  // The ROM with the other sets, at the same output times (no files of their own).
  for (const auto& other : opt.also_closures) {
    const rom::SlotModel other_model(c, other.set);
    RomBeside b{other.label, other.set.name, other.set.path, rom::simulate(other_model, c, ro), {}, {}};
    b.warnings = rom::range_warnings(other.set, c, rom::estimate_equilibrium(other_model, c));
    res.beside.push_back(std::move(b));
  }
  // The CFD-DEM run.
  cfd::SlotRunOptions so;
  so.out_dir = folders.cfd_dem.path();
  so.resume = opt.resume;
  so.progress = opt.progress;
  res.cfd_dem = cfd::run_slot(c, so);
  res.common = common_times(res.rom, res.cfd_dem);
  for (auto& b : res.beside) b.common = common_times(b.rom, res.cfd_dem);
  return res;
}

} // namespace propdune::compare
