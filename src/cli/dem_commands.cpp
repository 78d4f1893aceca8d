// dem commands of the propdune CLI (see commands.hpp).
#include "commands.hpp"

namespace propdune::cli {

void register_dem_commands(CLI::App& /*app*/, Action& /*action*/) {}

} // namespace propdune::cli
