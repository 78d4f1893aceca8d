#pragma once
// gnuplot as an SVG renderer, run safely: no shell, labels as data, atomic output.
//
// gnuplot runs as `gnuplot -c SCRIPT OUT ARG2 ...` through fork/exec (never std::system or a
// shell), from the output folder. Every text a case file can set (case name, closure-set name)
// reaches gnuplot only as an argument string ARGn, which gnuplot treats as a value: it is never
// spliced into the script, so backquotes, quotes and macros in a name are inert. The script must
// `set output ARG1`: a fresh temporary created exclusively here, renamed into place only when
// gnuplot succeeds, so the plot is never 0 bytes or half-written. gnuplot is killed if propdune
// dies (PR_SET_PDEATHSIG).
#include <filesystem>
#include <string>
#include <vector>

namespace propdune::io {

/// Render `script` (a file in `dir`) into `dir/output`; `labels` become ARG2, ARG3, ...
/// Returns "" on success, else why there is no plot (the data files stand either way).
std::string render_gnuplot(const std::filesystem::path& dir, const std::string& script, const std::string& output,
                           const std::vector<std::string>& labels);

/// At most `max_curves` indices of `n` profiles, evenly spread, the first and the last kept:
/// a plot stays readable and its cost bounded however many profiles a run writes.
std::vector<std::size_t> plotted_profiles(std::size_t n, std::size_t max_curves = 12);

} // namespace propdune::io
