// The ROM and the CFD-DEM run of one case, paired at their common output times
// (include/propdune/compare/comparison.hpp). The files are written by comparison_files.cpp.
#include "propdune/compare/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/build_info.hpp"
#include "propdune/core/error.hpp"
#include "propdune/core/params.hpp"
#include "propdune/io/results.hpp"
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
  MetricPair p{std::move(name), rom, cfd_dem, {}, {}, 0, {}};
  if (rom && cfd_dem) {
    p.abs_diff = *rom - *cfd_dem;
    if (std::abs(*cfd_dem) > 0) p.rel_diff = *p.abs_diff / std::abs(*cfd_dem);
  }
  return p;
}

/// The six metrics of a dune, in the order of CommonTime::metrics (names with their units).
std::vector<std::pair<const char*, std::optional<double>>> named_metrics(const DuneMetrics& m) {
  return {{"crest_height_m", m.crest_height},         {"build_angle_deg", m.build_angle_deg},
          {"drawdown_angle_deg", m.drawdown_angle_deg}, {"unfilled_area_m2", m.unfilled_area},
          {"dune_length_m", m.dune_length},           {"placed_mass_kg", m.placed_mass}};
}

/// The six metric pairs of one common time: the ROM's against the mean of the CFD-DEM runs'
/// (one run, or an ensemble's) that define it, with their count and standard deviation.
std::vector<MetricPair> metric_pairs(const DuneMetrics& rom, const std::vector<const DuneMetrics*>& runs) {
  const auto rom_metrics = named_metrics(rom);
  std::vector<std::vector<std::pair<const char*, std::optional<double>>>> run_metrics;
  for (const DuneMetrics* m : runs) run_metrics.push_back(named_metrics(*m));
  std::vector<MetricPair> pairs;
  for (std::size_t k = 0; k < rom_metrics.size(); ++k) {
    std::vector<double> v;
    for (const auto& rm : run_metrics)
      if (rm[k].second) v.push_back(*rm[k].second);
    std::optional<double> mean, sd;
    if (!v.empty()) {
      double sum = 0;
      for (double x : v) sum += x;
      mean = sum / static_cast<double>(v.size());
    }
    if (v.size() > 1) {
      double ss = 0;
      for (double x : v) ss += (x - *mean) * (x - *mean);
      sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
    }
    MetricPair p = metric_pair(rom_metrics[k].first, rom_metrics[k].second, mean);
    p.cfd_dem_runs = v.size();
    p.cfd_dem_sd = sd;
    pairs.push_back(std::move(p));
  }
  return pairs;
}

/// The sample of an ensemble member at the first run's sample q, time t: its own sample q when that
/// is at t (the members share the schedule), else the one at t; none if it has no sample there.
const cfd::SlotSample* sample_at(const cfd::SlotRunResult& r, std::size_t q, double t) {
  auto at_t = [t](const cfd::SlotSample& s) { return std::abs(s.t - t) <= 1e-9 * (1 + std::abs(t)); };
  if (q < r.samples.size() && at_t(r.samples[q])) return &r.samples[q];
  for (const auto& s : r.samples)
    if (at_t(s)) return &s;
  return nullptr;
}

/// Case c with [dem] seed = seed, its resolved-inputs echo saying so (the run's summary names it).
Case ensemble_member(const Case& c, long seed) {
  Case m = c;
  m.dem.seed = seed;
  const std::string how = fmt::format("compare --seeds: the ensemble's member after the case's seed {}", c.dem.seed);
  auto it = std::find_if(m.resolved.begin(), m.resolved.end(), [](const ResolvedParam& p) { return p.key == "dem.seed"; });
  if (it == m.resolved.end()) it = m.resolved.insert(m.resolved.end(), ResolvedParam{"dem.seed", "", "", Source::derived, ""});
  it->value = std::to_string(seed);
  it->source = Source::derived;
  it->as_given = how;
  return m;
}

/// The largest slot_summary.json a finished member may have (a long run's samples: a few MB).
constexpr std::size_t kMaxSummaryBytes = 256u << 20;
/// The most profile bins a summary's bin width may imply (a 1 m slot at 1 um bins).
constexpr double kMaxProfileBins = 1e6;
/// A finished run of `member` in `dir` (its slot_summary.json, the run's commit marker, written for
/// the same resolved inputs), read back as far as the comparison needs it: the samples' times and
/// dune metrics, the run's wall time and warnings, and with `profiles` its bank profiles (the
/// comparison's plot takes the first run's). None when there is none, or it is unreadable, of
/// other inputs, made by another build (its git commit: the physics may have changed since) or not
/// as a run writes it (sample times not increasing, a wall time that is not a time, bank profiles
/// on other bins): the run is then made again.
std::optional<cfd::SlotRunResult> finished_run(const std::filesystem::path& dir, const Case& member,
                                               bool profiles) {
  const auto file = dir / "slot_summary.json";
  try { // a missing file, a link or any other refusal of the read throws: the run is made again
    const auto j =
        nlohmann::json::parse(io::read_regular_file(file, kMaxSummaryBytes, "slot summary", io::Links::refuse));
    if (j.at("resolved_inputs") != io::resolved_json(member)) return std::nullopt;
    if (j.at("git_commit").get<std::string>() != build_commit()) return std::nullopt;
    cfd::SlotRunResult r;
    for (const auto& q : j.at("samples")) {
      cfd::SlotSample s;
      s.t = q.at("t_s").get<double>();
      if (!(std::isfinite(s.t) && s.t >= 0 && (r.samples.empty() || s.t > r.samples.back().t))) return std::nullopt;
      s.metrics = io::metrics_from_json(q);
      r.samples.push_back(s);
    }
    if (r.samples.empty()) return std::nullopt;
    r.wall_seconds = j.at("performance").at("wall_seconds").get<double>();
    if (!(std::isfinite(r.wall_seconds) && r.wall_seconds >= 0)) return std::nullopt;
    r.warnings = j.at("numerics").at("warnings").get<std::vector<std::string>>();
    if (profiles) {
      // The bins the run wrote its profiles on: its bin width (in the summary) over the case's slot.
      const double bin = j.at("numerics").at("profile_bin_m").get<double>(), L = member.slot.length;
      if (!(std::isfinite(bin) && bin > 0 && L / bin <= kMaxProfileBins)) return std::nullopt;
      if (!cfd::read_bed_profiles(dir / "bed_profiles.csv", cfd::profile_bin_centres(L, bin), member.slot.height, r))
        return std::nullopt;
    }
    return r;
  } catch (const std::exception&) { // unreadable, malformed or of another layout: run it again
    return std::nullopt;
  }
}

} // namespace

std::vector<long> ensemble_seeds(const Case& c, int seeds) {
  if (seeds < 1 || seeds > max_seeds)
    throw InputError(fmt::format("--seeds = {}: the number of CFD-DEM runs must be within 1 .. {}", seeds, max_seeds));
  if (c.dem.seed + seeds - 1 > DemSettings::max_seed)
    throw InputError(fmt::format("--seeds = {}: the ensemble's last seed {} passes the largest [dem] seed, {} "
                                 "(the case's seed is {})",
                                 seeds, c.dem.seed + seeds - 1, DemSettings::max_seed, c.dem.seed));
  std::vector<long> v;
  for (int k = 0; k < seeds; ++k) v.push_back(c.dem.seed + k);
  return v;
}

ComparisonFolders::ComparisonFolders(io::OutputDir& out, const std::vector<long>& seeds)
    : rom(make_subfolders(out)), cfd_dem(out / "cfd-dem"), member_seeds(seeds) { // each subfolder locked too
  // A former ensemble's members beyond this one's are not of this set: removed (remove_all takes
  // a link away, it does not follow it).
  std::vector<std::string> names;
  for (long s : member_seeds) names.push_back(fmt::format("cfd-dem-seed-{}", s));
  std::vector<std::filesystem::path> stale;
  for (const auto& e : std::filesystem::directory_iterator(out.path())) {
    const std::string n = e.path().filename().string();
    const bool member_name = n.rfind("cfd-dem-seed-", 0) == 0 && n.size() > 13 &&
                             std::all_of(n.begin() + 13, n.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
    if (member_name && std::find(names.begin(), names.end(), n) == names.end()) stale.push_back(e.path());
  }
  for (const auto& p : stale) std::filesystem::remove_all(p);
  for (const auto& n : names) {
    io::make_subfolder(out / n);
    members.push_back(std::make_unique<io::OutputDir>(out / n));
  }
  out.begin_set(commit_marker);
}

double ComparisonResult::time_ratio() const { return cfd_dem.wall_seconds / std::max(rom.wall_seconds, 1e-9); }

std::optional<std::size_t> rom_snapshot_at(const rom::SimulationResult& r, double t) {
  for (std::size_t k = 0; k < r.snapshots.size(); ++k)
    if (std::abs(r.snapshots[k].t - t) < 5e-4) return k;
  return std::nullopt;
}

std::vector<CommonTime> common_times(const rom::SimulationResult& rom, const cfd::SlotRunResult& cfd_dem,
                                     const std::vector<cfd::SlotRunResult>& members) {
  std::vector<CommonTime> common;
  for (std::size_t q = 0; q < cfd_dem.samples.size(); ++q) {
    const auto& ds = cfd_dem.samples[q];
    const auto k = rom_snapshot_at(rom, ds.t);
    if (!k || ds.t <= 0) continue;
    std::vector<const DuneMetrics*> runs{&ds.metrics};
    for (const auto& m : members)
      if (const cfd::SlotSample* s = sample_at(m, q, ds.t)) runs.push_back(&s->metrics);
    common.push_back({ds.t, *k, q, metric_pairs(rom.snapshots[*k].metrics, runs)});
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
  // The CFD-DEM run, then the ensemble's further runs (file header), each with its own seed.
  res.seeds = {c.dem.seed};
  res.seeds.insert(res.seeds.end(), folders.member_seeds.begin(), folders.member_seeds.end());
  cfd::SlotRunOptions so;
  so.out_dir = folders.cfd_dem.path();
  so.resume = opt.resume;
  so.progress = opt.progress;
  // A run that finished before the comparison was killed is read, not rerun (a finished run keeps
  // no checkpoint, so run_slot would start it over).
  auto first = opt.resume ? finished_run(so.out_dir, c, true) : std::nullopt;
  res.cfd_dem_reused = first.has_value();
  res.cfd_dem = first ? std::move(*first) : cfd::run_slot(c, so);
  for (std::size_t k = 1; k < res.seeds.size(); ++k) {
    const Case member = ensemble_member(c, res.seeds[k]);
    so.out_dir = folders.members[k - 1]->path();
    if (opt.resume)
      if (auto done = finished_run(so.out_dir, member, false)) {
        res.members.push_back(std::move(*done));
        res.member_reused.push_back(true);
        continue;
      }
    if (opt.progress)
      so.progress = [&opt, s = res.seeds[k]](double t, double t_stop, const std::string& what) {
        opt.progress(t, t_stop, fmt::format("seed {}: {}", s, what));
      };
    res.members.push_back(cfd::run_slot(member, so));
    res.member_reused.push_back(false);
  }
  res.common = common_times(res.rom, res.cfd_dem, res.members);
  for (auto& b : res.beside) b.common = common_times(b.rom, res.cfd_dem, res.members);
  return res;
}

} // namespace propdune::compare
