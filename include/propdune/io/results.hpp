#pragma once
// Result files of the ROM: JSON summaries, CSV profiles and the dune plot. Files are written to
// a temporary name and renamed into place, so a failed run never leaves a half-written result.
#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::io {

nlohmann::json resolved_json(const Case& c);
nlohmann::json closure_set_json(const closures::ClosureSet& s);
nlohmann::json model_constants_json(const rom::SlotModel& m);
nlohmann::json equilibrium_json(const rom::EquilibriumEstimate& e);
nlohmann::json metrics_json(const rom::DuneMetrics& m);
nlohmann::json simulation_json(const Case& c, const closures::ClosureSet& s, const rom::SlotModel& m,
                               const rom::EquilibriumEstimate& e, const rom::SimulationResult& r);

/// Write text to `file` atomically (temporary file in the same folder, then rename).
void write_file_atomic(const std::filesystem::path& file, const std::string& text);

struct WrittenFiles {
  std::filesystem::path profiles_csv, summary_json, plot; // plot empty if no plotter
  std::string plot_message;                               // why there is no plot
};
/// profiles.csv (t, x, h, c per cell and output time), summary.json, dune.svg (gnuplot).
/// Runs gnuplot on `script` (a file in `dir`, run from there); "" on success, else why not.
std::string render_gnuplot(const std::filesystem::path& dir, const std::string& script);

WrittenFiles write_simulation(const std::filesystem::path& dir, const Case& c, const closures::ClosureSet& s,
                              const rom::SlotModel& m, const rom::EquilibriumEstimate& e,
                              const rom::SimulationResult& r);

} // namespace propdune::io
