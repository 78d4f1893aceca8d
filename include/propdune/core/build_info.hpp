#pragma once
// What this build is: the git commit it was built from. Results that a later run reads back (a
// finished slot run, a saved matrix run) and a fitted closure set's provenance record it.
#include <string_view>

namespace propdune {

/// The source tree's HEAD at build time, "+dirty" when a tracked file differed from it, "unknown"
/// outside a git tree (cmake/GitCommit.cmake regenerates it at every build; src/core/build_info.cpp
/// alone includes it, so a new commit recompiles one file).
std::string_view build_commit();

} // namespace propdune
