#pragma once
// The seed's Table 5 sweep (Energies 2020, 13, 2099, section 2.2, Table 5): the collapse test
// (calib::run_repose) for a set of pp (mu_s, mu_r) pairs, each angle of repose beside the lab's
// 24.22 deg; the pair closest to it is the calibration's choice (the seed's: 0.6 / 0.05).
// Files, in the sweep's output folder:
//   runs/<tag>.json  each finished run, saved at once: a killed sweep resumes without redoing it
//   runs/<tag>/      the run's own outputs and checkpoint (an interrupted run resumes from it); run
//                    by another engine (ReposeSweepOptions::engine), its deck, dumps and log
//   sweep.csv        the table, one row per pair, like the seed's Table 5, with the engine
//   sweep.json       every run, the best pair and the resolved inputs; the set's commit marker
//                    (removed when a sweep starts, written last)
// Angles in degrees here (the seed's tables are); the experiments' own results are in radians.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "propdune/calib/experiments.hpp"
#include "propdune/core/case.hpp"
#include "propdune/io/files.hpp"

namespace propdune::calib {

/// One row of the seed's Table 5: a pp friction pair and its DEM angle of repose (deg).
struct Table5Row {
  double mu_s = 0, mu_r = 0, angle_deg = 0;
};
/// The seed's Table 5, its 12 rows in the seed's order (also validation/seed/table5_repose_sweep.csv;
/// a unit test keeps the two equal).
std::span<const Table5Row> seed_table5();
/// The lab's angle of repose of the seed's proppant (seed section 2.2, Fig. 5), deg.
inline constexpr double seed_measured_repose_angle_deg = 24.22;
/// The seed's own calibration: the Table 5 row closest to the measured angle (0.6, 0.05, 24.39).
Table5Row seed_table5_best();

/// A pair to run, with the seed's Table 5 angle when the pair is one of Table 5's.
struct ReposePair {
  double mu_s = 0, mu_r = 0;
  std::optional<double> seed_angle_deg;
};
/// The seed's angle for (mu_s, mu_r) when Table 5 holds that pair (to 1e-12), else none.
std::optional<double> seed_table5_angle(double mu_s, double mu_r);
/// The pairs of a sweep: Table 5's 12 when both grids are empty; otherwise the grid mu_s x mu_r
/// (mu_r the outer loop), an empty grid standing for the case's own pp value.
std::vector<ReposePair> repose_sweep_pairs(const Case& base, const std::vector<double>& mu_s,
                                           const std::vector<double>& mu_r);

/// The name of propdune's own DEM engine in saved runs.
inline constexpr std::string_view own_engine = "propdune";

/// One finished run of the sweep.
struct ReposeSweepRun {
  double mu_s = 0, mu_r = 0;
  double angle_eq5_deg = 0, angle_fit_deg = 0;
  bool at_rest = false;
  std::optional<std::size_t> grains;  // absent only in a saved run written without it
  std::optional<double> wall_seconds; // s; likewise
  std::optional<double> seed_angle_deg;
  std::string engine = std::string(own_engine); // the engine that ran it (a saved run without one: propdune's)
  std::optional<int> ranks;                     // its MPI ranks, when another engine ran it
  bool done_before = false; // read from runs/<tag>.json, not run now
};

/// The seed's percent difference, (measured - simulated) / measured * 100: positive when the
/// simulated pile is flatter than the lab's.
double repose_difference_pct(double angle_deg, double measured_deg = seed_measured_repose_angle_deg);
/// Index of the run whose Eq. 5 angle is closest to `measured_deg` (the first of equals), among
/// the runs at rest where there is one. InputError when `runs` is empty.
std::size_t best_repose_run(const std::vector<ReposeSweepRun>& runs,
                            double measured_deg = seed_measured_repose_angle_deg);

/// The name of a pair's files in runs/: "mu_s_<mu_s>_mu_r_<mu_r>" (4 significant digits).
std::string repose_run_tag(double mu_s, double mu_r);
/// A finished run as saved in runs/<tag>.json (its mu_s, mu_r, angles, at_rest, grains, wall time,
/// engine and ranks).
nlohmann::json saved_run_json(const ReposeSweepRun& run);
/// Save a finished run to `file` atomically.
void write_saved_run(const std::filesystem::path& file, const ReposeSweepRun& run);
/// A run saved before, checked: mu_s, mu_r, angle_eq5_deg, angle_fit_deg finite numbers,
/// at_rest a boolean, grains and wall_seconds (when present) a count and a finite number, and the
/// pair that of its name (to 1e-9), run by `engine` (a run without an engine key: propdune's) and,
/// when `ranks` is given, on that many ranks: a sweep never mixes two engines' angles, nor two rank
/// counts' (the count alone moves a pile's angle). InputError naming the file, the fault and what
/// to do otherwise.
ReposeSweepRun read_saved_run(const std::filesystem::path& file, double mu_s, double mu_r,
                              std::string_view engine = own_engine, std::optional<int> ranks = {});

/// Progress of a sweep, once per pair before its run (or its reuse).
struct ReposeSweepStep {
  std::size_t index = 0, count = 0; // index from 0
  std::string tag;
  bool done_before = false;
  double angle_eq5_deg = 0;          // the saved angle, when done_before
  std::optional<double> eta_seconds; // the sweep's, from the runs made so far (none before the first)
};

/// Another engine for a sweep's runs (LIGGGHTS: the cli composes liggghts::run_repose; calib does
/// not depend on the liggghts module). `run` takes the pair's case (its pp frictions set), the
/// pair's folder runs/<tag>/ (made, never a link) and a progress reporter (may be empty), and
/// returns the run's angles, at_rest, grains, wall_seconds, engine and ranks.
struct ReposeSweepEngine {
  using RunProgress = std::function<void(double t, double t_end, const std::string& what)>;
  std::string name;         // saved with each run; not own_engine
  std::optional<int> ranks; // its ranks, saved with each run; a saved run on other ranks is refused
  std::function<ReposeSweepRun(const Case&, const std::filesystem::path&, const RunProgress&)> run;
};

struct ReposeSweepOptions {
  using RunProgress = ReposeSweepEngine::RunProgress;
  /// A fresh progress reporter for each run (may be empty: no run progress).
  std::function<RunProgress()> run_progress{};
  std::function<void(const ReposeSweepStep&)> step{}; // may be empty
  /// The engine of the runs: none, propdune's own (calib::run_repose, an interrupted run resumed
  /// from its checkpoint).
  std::optional<ReposeSweepEngine> engine{};
};

struct ReposeSweepResult {
  std::string case_name;
  nlohmann::json resolved_inputs; // of the base case (io::resolved_json)
  std::vector<ReposeSweepRun> runs; // in the order of the pairs
  std::size_t best = 0;             // index into runs (best_repose_run)
  double measured_angle_deg = seed_measured_repose_angle_deg;
  double wall_seconds = 0; // s, the whole sweep
};

/// Run the sweep in `out` (held by the caller): sweep.json removed first, runs/ made, every saved
/// run read and checked (read_saved_run) before any pair runs, then each pair run on a copy of
/// `base` with its pp frictions (its resolved inputs marked "sweep"), or read from runs/<tag>.json
/// when finished before. InputError when `pairs` is empty.
ReposeSweepResult run_repose_sweep(io::OutputDir& out, const Case& base, const std::vector<ReposePair>& pairs,
                                   const ReposeSweepOptions& options = {});

/// sweep.csv of a result (case number, pair, angles, difference, seed angle, at rest).
std::string repose_sweep_csv(const ReposeSweepResult& result);
/// sweep.json of a result.
nlohmann::json repose_sweep_json(const ReposeSweepResult& result);
/// Write sweep.csv, then commit sweep.json (the set's marker) in `out`.
void write_repose_sweep(io::OutputDir& out, const ReposeSweepResult& result);

} // namespace propdune::calib
