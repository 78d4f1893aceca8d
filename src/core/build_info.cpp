// The build's git commit (core/build_info.hpp).
#include "propdune/core/build_info.hpp"

#include "propdune_git_commit.hpp" // generated at build time (cmake/GitCommit.cmake): PROPDUNE_GIT_COMMIT

namespace propdune {

std::string_view build_commit() { return PROPDUNE_GIT_COMMIT; }

} // namespace propdune
