#pragma once
// The JSON of a periodic bedload cell's result (calib/bedload.hpp): every field of BedloadResult,
// its profiles and its cessation steps, SI units in the key names where they have one. Used for
// the cell's own summary (bedload_summary.json) and for each run of a closure matrix
// (calib/closure_matrix.hpp: runs/<id>.json, read back when a matrix resumes).
#include <nlohmann/json.hpp>

#include "propdune/calib/bedload.hpp"

namespace propdune::calib {

/// Every field of `r` (a JSON object; the profiles as arrays, the cessation steps as objects).
nlohmann::json bedload_result_to_json(const BedloadResult& r);

/// The inverse of bedload_result_to_json. Throws InputError naming a missing key, a key whose value
/// is not a finite number (or, for the counts, a non-negative integer; for cessation_reached, a
/// boolean), and profiles whose arrays differ in length.
BedloadResult bedload_result_from_json(const nlohmann::json& j);

} // namespace propdune::calib
