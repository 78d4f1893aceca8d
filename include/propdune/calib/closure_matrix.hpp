#pragma once
// A calibration matrix of periodic bedload cells (calib/bedload.hpp) and its fit into a ROM
// closure set (calib/closure_fit.hpp); `propdune calibrate closures MATRIX.toml`. docs/design.md
// section 6.
//
// MATRIX.toml:
//   [matrix]  base = "base.toml"        a case file with a [bedload] table (relative to the matrix)
//             name, description          text
//             hold_out_every = 5         every k-th run is held out of the fit (0: none) ...
//             hold_out_offset = 0        ... starting at this index (calib::HoldOut)
//   [[axis]]  key = "contacts.pp_static_friction", values = [0.3, 0.6, 0.8]
//             the runs are the cartesian product of the axes (the first axis the outermost loop)
//   [[run]]   "bedload.flow_rate" = "2e-3 m2/s", ...  explicit override sets, after the product
//   [repose]  sweep = "sweep.json"       (optional) a repose-sweep's output, or a list of them (cells
//                                        of several depths: the law's wall term is then fitted too);
//                                        the repose law is refitted from them, else the base set's is kept
//             angle = "surface-fit"      (optional) or "eq5": which angle of each run (ReposeAngle)
//   [report]  cases = ["case1.toml", ...]  (optional) ROM cases whose equilibrium heights the fitted
//                                        set reports with the fit's errors (calib/closure_report.hpp)
//   [fit]     free = ["saltation.K", ...] (optional) the coefficients fitted; all three by default
//             relative_floor = 0.05      (optional) the weights' relative floor
//             static_base_diameters = 1.5 (optional) exclude cells whose transport layer reaches
//                                        the glued floor (closure_fit.hpp; 0 = off, the default)
//             fixed = { "creep.K" = 0 }  (optional) coefficients held at a value (a term the data
//                                        rule out), not the base set's
// Each override sets a key the case file declares (core/params.hpp) in the base case's parsed TOML,
// which the case reader then reads as it reads a file: a value out of range is its InputError.
//
// Output folder (io::OutputDir, locked):
//   runs/<id>.json   each finished run, saved at once (its overrides, its resolved inputs, the
//                    cell's result): a resumed matrix does not redo it
//   runs/<id>/       the run's own files and checkpoint (an interrupted run resumes from it)
//   matrix.csv       one row per run
//   matrix.json      every run, the fit, the files written; the set's commit marker (last)
//   dem.toml         the fitted closure set (or --write-set FILE)
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "propdune/calib/bedload.hpp"
#include "propdune/calib/closure_fit.hpp"
#include "propdune/calib/closure_report.hpp"
#include "propdune/calib/eq27_check.hpp"
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/least_squares.hpp"
#include "propdune/core/case.hpp"
#include "propdune/io/files.hpp"

namespace propdune::calib {

/// One override of a run: a case-file key ("table.key") and its value as TOML text (0.3,
/// "2e-3 m2/s", true).
struct MatrixOverride {
  std::string key;
  std::string value; // TOML
};

/// A case file read as a DEM case with `overrides` set (each key's table made if absent), as a
/// matrix reads its runs: the bounded forms of a case without a second copy of its file
/// (`propdune validate`). InputError naming the file and the overrides on any problem.
Case read_case_with_overrides(const std::filesystem::path& base_file, const std::vector<MatrixOverride>& overrides);

struct MatrixRun {
  std::size_t index = 0;
  std::string id;                       // "<index>-<tag of the overrides>": a file name
  std::vector<MatrixOverride> overrides; // the axes' values, or the explicit run's
  Case c;                               // the base case with the overrides, read for the DEM
};

struct ClosureMatrix {
  std::filesystem::path file, base_file;
  std::string name, description;
  HoldOut hold_out{};
  std::vector<MatrixRun> runs; // the product, then the explicit runs
  std::vector<std::filesystem::path> repose_sweeps; // empty: the base set's repose law is kept
  ReposeAngle repose_angle = ReposeAngle::surface_fit;
  std::vector<std::filesystem::path> report_files; // [report] cases: ROM cases reported at the fitted set
  std::vector<Case> report_cases;
  std::vector<std::string> free; // empty: default_free_coefficients()
  std::vector<std::pair<std::string, double>> fixed; // [fit] fixed: held at these values, not fitted
  double relative_floor = 0.05;
  double static_base_diameters = 0; // [fit] static_base_diameters: the cells' validity rule (0: off)
  Case base;
};

/// Read and check a matrix and every run's case (all errors before any run). InputError naming the
/// matrix file, the table (axis / run number), the key, the value and what is allowed; a key that
/// is not one of the case file's names the known keys of its table.
ClosureMatrix read_closure_matrix(const std::filesystem::path& file);

/// The run id of index `index` with `overrides`: the index (3 digits) and the overrides' short tag,
/// only [A-Za-z0-9._=+-] (at most 80 characters). A matrix names a product run by the axes that
/// vary (an axis of one value is every run's), an explicit run by all its overrides.
std::string matrix_run_id(std::size_t index, const std::vector<MatrixOverride>& overrides);

/// The cell's runner; calib::run_bedload for the DEM cell (the CLI's), a fake in the tests.
using BedloadRunner = std::function<BedloadResult(const Case&, const ExperimentOptions&)>;

struct ClosureMatrixStep {
  std::size_t index = 0, count = 0;
  std::string id;
  bool done_before = false;
  std::optional<double> eta_seconds; // the matrix's, from the runs made so far
};

struct ClosureMatrixOptions {
  BedloadRunner runner{}; // required
  /// Continue a matrix in its folder: finished runs read from runs/<id>.json, an interrupted one
  /// resumed from its checkpoint. Without it a folder that holds runs is refused.
  bool resume = false;
  std::function<std::function<void(double t, double t_end, const std::string& what)>()> run_progress{};
  std::function<void(const ClosureMatrixStep&)> step{};
};

struct MatrixRunResult {
  MatrixRun run;
  BedloadResult result;
  bool done_before = false;
  std::string git_commit; // of the build that ran it (a saved run of an older build: "unknown")
};
/// "" when every run was made by `commit` (this build); else what the fitted set's provenance says of
/// the others, e.g. "17 of its 55 runs were made by other builds (resumed): <commit> (17)".
std::string runs_of_other_builds(const std::vector<MatrixRunResult>& runs, std::string_view commit);

/// Run every run of `m` in `out` (held by the caller): matrix.json removed first, runs/ made, each
/// result saved at once. FileError for a folder holding runs without `resume`; InputError for a
/// saved run that is not this matrix's (another id, other overrides or other inputs).
std::vector<MatrixRunResult> run_closure_matrix(io::OutputDir& out, const ClosureMatrix& m,
                                                const ClosureMatrixOptions& opt);

/// A finished run as saved in runs/<id>.json, and read back (checked against `run`).
nlohmann::json saved_matrix_run_json(const MatrixRunResult& r);
MatrixRunResult read_saved_matrix_run(const std::filesystem::path& file, const MatrixRun& run);

/// Everything: the runs, the fit, the files.
struct ClosureCalibration {
  std::vector<MatrixRunResult> runs;
  ClosureFit fit;
  std::vector<CaseHeight> report; // the [report] cases at the fitted set
  Eq27Check eq27;                 // the seed's Eq. 27 against the cells (eq27.* in the folder)
  std::string eq27_plot_message;  // "" or why there is no eq27.svg
  closures::ClosureSet written; // the set as loaded back from its file
  std::filesystem::path set_file;
  double wall_seconds = 0;
  std::string runs_note; // runs_of_other_builds: "" when this build made every run
};

/// Run the matrix, fit, write matrix.csv, the set (to `set_file`; empty: out/dem.toml) and
/// matrix.json last.
ClosureCalibration calibrate_closures(io::OutputDir& out, const ClosureMatrix& m, const ClosureMatrixOptions& opt,
                                      const std::filesystem::path& set_file = {});

/// matrix.csv and matrix.json of a calibration.
std::string closure_matrix_csv(const ClosureMatrix& m, const ClosureCalibration& cal);
nlohmann::json closure_matrix_json(const ClosureMatrix& m, const ClosureCalibration& cal);

} // namespace propdune::calib
