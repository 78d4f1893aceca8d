// reduce commands of the propdune CLI (see commands.hpp).
#include "commands.hpp"

namespace propdune::cli {

void register_reduce_commands(CLI::App& /*app*/, Action& /*action*/) {}

} // namespace propdune::cli
