#pragma once
// Reading a TOML case file into a validated Case (all SI), with every value's source recorded.
#include <filesystem>
#include <string_view>

#include "propdune/core/case.hpp"

namespace propdune::io {

/// What a case is read for: the ROM needs [slot] and [[schedule]]; the DEM experiments need
/// [proppant] and read [dem] and the experiment tables (a slot and schedule are then optional).
enum class CaseUse { rom, dem };

/// Parse and validate a case file. Throws InputError naming the file, the key, the value and
/// the allowed range (and the line, where toml++ reports one) on any problem.
Case read_case(const std::filesystem::path& file, CaseUse use = CaseUse::rom);
/// Same from a TOML string (tests); `origin` names it in messages.
Case read_case_string(std::string_view toml_text, std::string_view origin = "<string>", CaseUse use = CaseUse::rom);

} // namespace propdune::io
