#pragma once
// The propdune CLI: each command group lives in its own file and registers its subcommands on
// the app. A subcommand's callback stores the action to run; main() runs it inside the one
// error handler (input error: exit 2, solver error: exit 3), so every command reports alike.
#include <functional>

#include <CLI/CLI.hpp>

namespace propdune::cli {

/// What a parsed subcommand does; returns the exit status.
using Action = std::function<int()>;

/// ROM commands: check, equilibrium, simulate, reference, closures (rom_commands.cpp).
void register_rom_commands(CLI::App& app, Action& action);
/// Lab data reduction of the seed's calibration tests: reduce ... (reduce_commands.cpp).
void register_reduce_commands(CLI::App& app, Action& action);
/// DEM experiments and calibration sweeps: dem ..., calibrate ... (dem_commands.cpp).
void register_dem_commands(CLI::App& app, Action& action);
/// CFD-DEM slot runs: dem slot, compare (slot_commands.cpp; after register_dem_commands).
void register_slot_commands(CLI::App& app, Action& action);

} // namespace propdune::cli
