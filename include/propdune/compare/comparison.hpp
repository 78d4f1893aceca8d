#pragma once
// One case through both levels of the model, side by side (`propdune compare`): the ROM
// (rom/simulate.hpp) with output at the CFD-DEM run's profile times, the coupled CFD-DEM slot run
// (cfd/slot_run.hpp), and the dune metrics of both (core/dune_metrics.hpp, one definition) at
// every output time they share. Neither model knows the other (docs/modules.md); this module is
// the one place that pairs them.
//
// Pairing: a CFD-DEM sample at t > 0 is paired with the ROM snapshot within half a millisecond
// of t (the ROM is asked for output at exactly the CFD-DEM's times, so the match is exact up to
// rounding). Differences: abs_diff = rom - cfd_dem when both are defined, rel_diff = abs_diff /
// |cfd_dem| when cfd_dem != 0 as well; a metric one model leaves undefined (no build face, say)
// has no difference.
//
// Other closure sets (ComparisonOptions::also_closures, loaded by load_other_sets before any
// folder is touched): the ROM runs again with each, against the same CFD-DEM run, paired and
// differenced the same way (RomBeside); their rows go, beside the case's own set's, into
// compare_closures.csv (labelled by the name or path the user gave) and the "beside" array of
// compare.json, with each set's range warnings. The overlay plot and rom/ hold the case's own set
// only.
//
// An ensemble (ComparisonFolders made with N - 1 member seeds, `--seeds N`): the CFD-DEM run is repeated with [dem] seed
// s, s + 1, ..., s + N - 1 (s the case's), the grains' random positions and sizes the only
// difference; one granular run's bank is one outcome of a chaotic flow, and its angles scatter by
// several degrees from seed to seed (docs/results.md section 5.7). Then a metric's cfd_dem is the
// mean over the runs that define it, cfd_dem_sd their sample standard deviation and cfd_dem_runs
// their number, and the differences are the ROM's from that mean. The first run (the case's own
// seed) is in cfd-dem/, the others in cfd-dem-seed-<s>/ (a former ensemble's folders beyond these
// are removed); the overlay plot shows the first run's profiles. Each member's summary names its
// seed (resolved inputs: dem.seed, derived). With --resume a killed run continues from its
// checkpoint, and a run that had finished (its slot_summary.json, for the same resolved inputs) is
// read back, not rerun: its samples' metrics, wall time and warnings, and for the first run its bank
// profiles from bed_profiles.csv (ComparisonResult::cfd_dem_reused, member_reused). Only a run of
// this build (slot_summary.json's git_commit) whose files are as a run writes them is read back;
// any other is made again. A run read back keeps the wall time it stored when it ran (a run that was
// itself resumed from a checkpoint stores its last session's), so time_ratio() then sets that
// against this call's ROM; compare.json says which (cfd_dem_read_back, cfd_dem_members_read_back).
//
// Files (write_comparison), in the --out folder: compare.csv (the metric rows),
// compare_profiles.dat and compare.gp (both models' bank profiles at up to five common times,
// gnuplot script), compare.svg (rendered when gnuplot is there), compare_closures.csv (only with
// other sets; a stale one is removed), and compare.json last, the set's commit marker; the
// runs' own files in rom/, cfd-dem/ and an ensemble's cfd-dem-seed-<s>/.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/cfd/slot_run.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"
#include "propdune/io/files.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::compare {

/// The commit marker of a comparison's folder: removed when the runs start, written last.
inline constexpr std::string_view commit_marker = "compare.json";

/// The subfolders of a comparison's --out folder, rom/ and cfd-dem/: made inside it (a link
/// planted in the place of one is removed, not followed) and each locked like the --out folder
/// (io::OutputDir); then the set of `out` is begun (commit_marker removed).
/// With an ensemble also cfd-dem-seed-<s>/ for each seed of member_seeds, the seeds after the
/// first (ensemble_seeds; file header).
struct ComparisonFolders {
  explicit ComparisonFolders(io::OutputDir& out, const std::vector<long>& member_seeds = {});
  io::OutputDir rom, cfd_dem;
  std::vector<long> member_seeds;                      // the ensemble's seeds after the case's own
  std::vector<std::unique_ptr<io::OutputDir>> members; // their folders, in that order
};

/// The largest ensemble `compare --seeds` runs.
inline constexpr int max_seeds = 50;
/// The [dem] seeds of an ensemble of `seeds` CFD-DEM runs of case c: the case's own, then the
/// next ones. InputError naming --seeds, the value and the range, for a size outside 1 ..
/// max_seeds or one whose last seed passes the [dem] seed key's largest value.
std::vector<long> ensemble_seeds(const Case& c, int seeds);

/// One dune metric of the two models at one time. The name carries the unit ("crest_height_m").
struct MetricPair {
  std::string name;
  std::optional<double> rom, cfd_dem;    // empty: undefined for that model's profile; cfd_dem the
                                         // ensemble's mean (file header)
  std::optional<double> abs_diff, rel_diff; // see the file header
  std::size_t cfd_dem_runs = 0;          // CFD-DEM runs that define the metric (0 or 1 for one run)
  std::optional<double> cfd_dem_sd;      // their sample standard deviation, where two or more do
};

/// An output time both models have: where each holds it, and the six metrics side by side.
struct CommonTime {
  double t = 0;                      // s, the CFD-DEM sample's time
  std::size_t rom_snapshot = 0;      // index into ComparisonResult::rom.snapshots
  std::size_t cfd_dem_sample = 0;    // index into ComparisonResult::cfd_dem.samples (and profiles)
  std::vector<MetricPair> metrics;   // crest height, build and drawdown angles, unfilled area,
                                     // dune length, placed mass, in that order
};

/// Another closure set for the ROM, as the user named it (a bundled name or a .toml path).
struct OtherSet {
  std::string label;           // the name or path given (the rows' label)
  closures::ClosureSet set;
};

/// The sets named by `args` (--also-closures), loaded and checked before any run: InputError
/// naming "--also-closures" and the value for an empty, unknown or malformed one, or for a set
/// given twice or the same as the case's own (by the file it is read from). A relative path is
/// taken from the working directory.
std::vector<OtherSet> load_other_sets(const Case& c, const std::vector<std::string>& args);

/// The ROM with another closure set, paired with the same CFD-DEM run (file header).
struct RomBeside {
  std::string label;                 // OtherSet::label
  std::string closure_set, path;     // the set's name and file
  rom::SimulationResult rom;
  std::vector<CommonTime> common;    // as ComparisonResult::common, against this ROM run
  std::vector<std::string> warnings; // the case against the set's [range] (rom::range_warnings)
};

struct ComparisonResult {
  std::string closure_set;          // the name of the ROM's closure set
  rom::SimulationResult rom;
  cfd::SlotRunResult cfd_dem;
  std::vector<CommonTime> common;   // in time order; empty when the runs share no output time
  std::vector<RomBeside> beside;    // one per ComparisonOptions::also_closures, in that order
  std::vector<cfd::SlotRunResult> members; // the ensemble's further runs (seeds[1], ...), file header
  bool cfd_dem_reused = false;      // cfd_dem read back from its finished folder (--resume)
  std::vector<bool> member_reused;  // per member: read back from its finished folder (--resume)
  std::vector<long> seeds;          // [dem] seed of cfd_dem, then of each member

  /// Wall time of the CFD-DEM run over the ROM's (the ROM's floored at 1 ns).
  double time_ratio() const;
};

struct ComparisonOptions {
  bool resume = false; // continue the CFD-DEM run from cfd-dem/checkpoint.bin when present
  /// Progress of the CFD-DEM run (cfd::SlotRunOptions::progress).
  std::function<void(double t, double t_end, const std::string& what)> progress{};
  /// Called once the ROM has run and its files are written, before the CFD-DEM run starts.
  std::function<void(const rom::SimulationResult&)> rom_done{};
  /// Other closure sets the ROM also runs with (load_other_sets), before the CFD-DEM run.
  std::vector<OtherSet> also_closures{};
};

/// The ROM pair of a CFD-DEM sample time: the first snapshot within half a millisecond of t.
std::optional<std::size_t> rom_snapshot_at(const rom::SimulationResult& r, double t);

/// The common output times of the two runs and their metrics (file header); with `members`, the
/// ensemble's further runs, each metric's CFD-DEM side is the mean over cfd_dem and the members
/// that define it at that time (a member without a sample at that time, to 1e-9 s relative,
/// counts as not defining it).
std::vector<CommonTime> common_times(const rom::SimulationResult& rom, const cfd::SlotRunResult& cfd_dem,
                                     const std::vector<cfd::SlotRunResult>& members = {});

/// Runs the ROM (output at every numerics.output_interval up to the CFD-DEM's end time, files in
/// folders.rom), then the CFD-DEM run (files in folders.cfd_dem) and the ensemble's further runs
/// (folders.members, of seeds folders.member_seeds; file header), and pairs them. Throws what
/// the runs throw (InputError, SolverError, FileError); an empty `common` is not an error here.
ComparisonResult run_comparison(const Case& c, ComparisonFolders& folders, const ComparisonOptions& opt = {});

/// Writes compare.csv, compare_profiles.dat, compare.gp, compare.svg, compare_closures.csv (when
/// other closure sets ran) and, last, compare.json (out.commit) into `out`. Throws SolverError,
/// before writing anything, when the runs have no output time in common. Returns "" when compare.svg was rendered, else why not (the data and
/// the script stand either way).
std::string write_comparison(io::OutputDir& out, const Case& c, const ComparisonResult& r);

} // namespace propdune::compare
