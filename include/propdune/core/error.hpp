#pragma once
// Errors of propdune. Every user-facing error names what was wrong (key, value, allowed range)
// so the CLI can print it and exit non-zero without writing a partial result.
#include <stdexcept>
#include <string>
#include <string_view>

namespace propdune {

/// Bad input: a case-file key, a unit, a value out of range, a malformed file.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A numerical failure at run time (CVODE, a root finder), with the context that caused it.
class SolverError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A file-system failure (cannot create, write, rename, lock): names the path and the cause.
class FileError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// `text` with every control character (C0, DEL) and invalid byte written as \xNN, so that a
/// name or a message from a hostile file cannot drive the terminal (ESC sequences, NUL, CR).
std::string printable(std::string_view text);

} // namespace propdune
