#pragma once
// The JSON pieces every result file shares: the resolved inputs of a case and the dune metrics of
// a bed profile. The result sets themselves are the levels' own (rom/results.hpp for the ROM,
// the DEM experiments and the slot run write theirs); every file is written atomically
// (io/files.hpp).
#include <nlohmann/json_fwd.hpp>

#include "propdune/core/case.hpp"
#include "propdune/core/dune_metrics.hpp"

namespace propdune::io {

nlohmann::json resolved_json(const Case& c);
nlohmann::json metrics_json(const DuneMetrics& m);
/// The inverse of metrics_json (its keys; null angles empty). Throws nlohmann::json's exceptions
/// for a missing key or a value of the wrong type.
DuneMetrics metrics_from_json(const nlohmann::json& j);

} // namespace propdune::io
