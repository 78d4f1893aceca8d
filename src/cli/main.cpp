// propdune: the command-line tool, a thin layer over the library (every subcommand is a library
// call). The command groups register themselves (commands.hpp); main() parses and runs the one
// chosen. Exit status: 0 success; 2 bad input or usage (a message naming the key, the value and
// the allowed range); 3 solver failure; 4 internal error; 5 file-system failure (names the path
// and the cause). Every message passes through printable(): a hostile name cannot drive the
// terminal.
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "propdune/core/error.hpp"

int main(int argc, char** argv) {
  using namespace propdune;
  CLI::App app{"propdune: where the proppant goes in a slickwater fracture.\n"
               "A reduced-order dune model (ROM) with an instant equilibrium-height estimate, the lab data\n"
               "reduction of the seed's calibration tests, and a DEM engine for the virtual experiments."};
  app.set_version_flag("--version", std::string("propdune ") + PROPDUNE_VERSION);
  app.require_subcommand(1);

  cli::Action action;
  cli::register_rom_commands(app, action);
  cli::register_reduce_commands(app, action);
  cli::register_dem_commands(app, action);
  cli::register_slot_commands(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2 like any other bad input. CLI11's
    // message quotes the command line: printed through printable(), like every other message.
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "propdune: usage error: {}\nRun with --help for more information.\n", printable(e.what()));
    return 2;
  }
  if (!action) return 0;
  try {
    return action();
  } catch (const InputError& e) {
    fmt::print(stderr, "propdune: error: {}\n", printable(e.what()));
    return 2;
  } catch (const SolverError& e) {
    fmt::print(stderr, "propdune: solver error: {}\n", printable(e.what()));
    return 3;
  } catch (const FileError& e) {
    fmt::print(stderr, "propdune: file error: {}\n", printable(e.what()));
    return 5;
  } catch (const std::filesystem::filesystem_error& e) {
    fmt::print(stderr, "propdune: file error: {}\n", printable(e.what()));
    return 5;
  } catch (const std::exception& e) {
    fmt::print(stderr, "propdune: internal error: {}\n", printable(e.what()));
    return 4;
  }
}
