#pragma once
// Result files of the ROM: JSON summaries, CSV profiles and the dune plot. Every file is written
// atomically (io/files.hpp) and summary.json, written last, marks the set complete.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"
#include "propdune/io/files.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::rom {

nlohmann::json closure_set_json(const closures::ClosureSet& s);
/// The case against the [range] of a set fitted from DEM runs (closures::range_warnings), the
/// in-slot gap and theta taken at the equilibrium height of `e`: one line per input outside it
/// (none for a set without [range]). Printed by `equilibrium` and `simulate`, and in their JSON.
std::vector<std::string> range_warnings(const closures::ClosureSet& s, const Case& c, const EquilibriumEstimate& e);
/// What the run's own answer says about its limits: a bank face that stands more than 5 deg above the
/// avalanche onset's top, atan(tan phi_r + 2 w), at the end (the avalanche relaxation does not keep up
/// with what settles on a face that tall; docs/design.md 2.3.5 and 2.3.9). Printed by `simulate` and
/// in its JSON "warnings".
std::vector<std::string> run_warnings(const SlotModel& m, const SimulationResult& r);
nlohmann::json model_constants_json(const SlotModel& m);
nlohmann::json equilibrium_json(const EquilibriumEstimate& e);
/// summary.json of a run (with its "warnings": range_warnings, then run_warnings).
nlohmann::json simulation_json(const Case& c, const closures::ClosureSet& s, const SlotModel& m,
                               const EquilibriumEstimate& e, const SimulationResult& r);

struct WrittenFiles {
  std::filesystem::path profiles_csv, summary_json, plot; // plot empty if no plotter
  std::string plot_message;                               // why there is no plot
};
/// profiles.csv (t, x, h, c per cell and output time), dune_profiles.dat, dune.gp, dune.svg
/// (gnuplot, at most 12 curves), then summary.json last: the commit marker of the set.
WrittenFiles write_simulation(io::OutputDir& dir, const Case& c, const closures::ClosureSet& s,
                              const SlotModel& m, const EquilibriumEstimate& e, const SimulationResult& r);

} // namespace propdune::rom
