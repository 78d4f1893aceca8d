#pragma once
// An exported deck run by LIGGGHTS as a child process (docs/design.md 7.5): `liggghts -in
// in.liggghts` on one rank, `mpirun -np N liggghts -in in.liggghts` on N. No shell: the program is
// looked up on PATH and given its words as an argument vector, so no input text is ever parsed as
// a command. The run's own files stay in its folder beside the deck: the dumps, log.liggghts,
// log.cite and liggghts.out (LIGGGHTS' screen output and errors).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "propdune/core/case.hpp"
#include "propdune/liggghts/liggghts.hpp"

namespace propdune::liggghts {

struct RunOptions {
  int ranks = 1; // MPI ranks: 1 runs liggghts alone, more run it under mpirun
  /// Progress from the dumps written so far, about every 2 s: (the last dumped step, the deck's
  /// steps). May be empty.
  std::function<void(long step, long deck_steps)> progress{};
  long deck_steps = 0; // the deck's steps, passed to progress
};

/// The argument vector of a run on `ranks` (1 to 4096): {liggghts, "-in", "in.liggghts"}, under
/// {"mpirun", "-np", N, ...} for more than one. Open MPI refuses to start as root unless told
/// (--allow-run-as-root, added only when this process is root: CI and containers run so).
/// InputError naming --ranks outside 1 to 4096.
std::vector<std::string> run_command(int ranks, const std::string& liggghts = "liggghts");

/// run_command(ranks) with its programs found in PATH's absolute folders (liggghts, and mpirun on
/// more than one rank): the first word the program to start, and mpirun given liggghts' absolute
/// path, so no program is looked up from the run folder. FileError naming a missing program and
/// its Debian package. Lets a sweep refuse before it starts.
std::vector<std::string> require_programs(int ranks);

/// Run in.liggghts in `dir` and wait for it to end. First removes what LIGGGHTS writes there
/// (dump.<step>.liggghts, the tilt, bounce and roll records, log.liggghts, log.cite,
/// liggghts.out), so a killed run's stale dump is never measured and no link planted under those
/// names is written through. The child starts in `dir`, stdin /dev/null, stdout and stderr into
/// liggghts.out (opened without following a link), and gets SIGTERM if this process dies first
/// (no orphan run writes into a folder a resumed
/// sweep reuses). An exception out of the wait (a progress callback's) stops and reaps the child
/// first. FileError when a program is not on PATH (naming it and its Debian package) or cannot
/// start; SolverError when it exits non-zero or dies of a signal (naming liggghts.out and quoting
/// its last lines). Returns the wall time, s.
double run_deck(const std::filesystem::path& dir, const RunOptions& options);

/// The collapse test of `c` in LIGGGHTS on `ranks`: export_deck(repose) into `dir`, run_deck,
/// import_repose. `progress` (may be empty) gets the simulated time of the newest dump, the deck's
/// end time (s) and "liggghts".
struct ReposeRun {
  ImportedRepose pile;
  double wall_seconds = 0; // s, LIGGGHTS' run
};
using TimeProgress = std::function<void(double t, double t_end, const std::string& what)>;
ReposeRun run_repose(const Case& c, const std::filesystem::path& dir, int ranks, const TimeProgress& progress = {});

} // namespace propdune::liggghts
