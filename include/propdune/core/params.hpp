#pragma once
// Parameter declarations, after Lethe's parameter handler: one declaration per parameter (key,
// kind, default or derivation, SI unit, bounds, doc, and the field it sets), and per table the
// cross-key rules with their messages. The same declaration drives parsing of the case file (and
// of closure sets), validation with clear messages, the echo of resolved inputs in every result
// and the generated reference (docs/case-file.md).
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/core/units.hpp"

namespace propdune {

struct Case;

/// How a parameter is given in the file.
enum class ParamKind {
  quantity,      // number (SI) or "<number> <unit>" of a dimension, bounded
  integer,       // whole number, bounded
  boolean,       // true/false
  choice,        // one of a list of strings
  text,          // free string (names, descriptions); no control characters
  concentration, // proppant concentration, see concentration::parse (read by dedicated code)
  special,       // documented here, parsed by dedicated code (mesh, sieve groups)
};

/// Where a resolved value came from.
enum class Source { file, default_value, derived };
std::string_view source_name(Source s);

/// A value as the reader resolved it.
struct ParamValue {
  double si = 0;          // quantity, integer, boolean (0/1), concentration
  std::string text{};     // text and choice values
  std::string how{};      // derived: how (echoed as "as given"); file: the text as given
  Source source = Source::default_value;
  bool present = true;    // false: not given, derived later by the consumer (echoed with `how`)
};

/// What a derivation or a rule sees while a table is read.
template <class Target> struct ParamScope {
  const Target& target;                                          // filled so far (declaration order)
  std::size_t index;                                             // position in an array of tables
  std::function<bool(std::string_view)> given;                   // the file gives this key of the table
  std::function<const ParamValue*(std::string_view)> value;      // resolved so far in this table
  std::function<bool(std::string_view)> has_table;               // the file has this table
};

/// The declaration of one key.
template <class Target> struct BasicParamSpec {
  std::string_view key;     // within its table, e.g. "length" in [slot]
  ParamKind kind;
  units::Dim dim = units::Dim::dimensionless; // quantity only
  std::optional<double> default_si;         // nullopt: required, or derived (see derive)
  double min = 0.0;                           // SI, inclusive (quantity, integer, concentration)
  double max = 0.0;                           // SI, inclusive
  std::string_view doc;
  std::vector<std::string_view> choices;    // choice only; first is the default
  std::string_view default_text;            // how a derived value is made (in words)
  /// The field the value sets (empty: read for derivations and rules, or by dedicated code).
  std::function<void(Target&, std::size_t index, const ParamValue&)> bind;
  /// The value when the file does not give the key. nullopt: the key stays absent (not echoed).
  /// A derived value is checked against [min, max] like a given one.
  std::function<std::optional<ParamValue>(const ParamScope<Target>&)> derive;
};

/// A cross-key constraint, checked once its table is read (or, `before`, on which keys the file
/// gives, before any is read). check returns the message when the rule is broken.
struct RuleBroken {
  std::string key;     // overrides the rule's key when not empty
  std::string message;
};
template <class Target> struct BasicRule {
  using Broken = RuleBroken;
  std::string_view name;  // the constraint in words, for the reference
  std::string_view key;   // the key the error names: within the table, "table.key", or "" (none)
  bool before = false;
  std::function<std::optional<Broken>(const ParamScope<Target>&)> check;
};

/// A table of the file and its declared keys and rules.
template <class Target> struct BasicTableSpec {
  std::string_view name;   // "slot", "schedule" (array of tables), ...
  bool array_of_tables;    // [[schedule]]
  bool required;
  std::string_view doc;
  std::vector<BasicParamSpec<Target>> params;
  std::vector<BasicRule<Target>> rules;
};

using ParamSpec = BasicParamSpec<Case>;
using TableSpec = BasicTableSpec<Case>;
using Rule = BasicRule<Case>;

/// All tables of a case file, in the order of the reference and of reading.
const std::vector<TableSpec>& case_file_spec();
/// Lookup; throws std::logic_error if the table/key is not declared (a programming error).
const TableSpec& table_spec(std::string_view table);
const ParamSpec& param_spec(std::string_view table, std::string_view key);

/// One resolved parameter, as echoed by `propdune check` and in every result file.
struct ResolvedParam {
  std::string key;        // full key: "slot.length", "schedule[2].rate"
  std::string value;      // SI value formatted, or the text of a choice
  std::string unit;       // SI unit ("" for dimensionless / text)
  Source source;
  std::string as_given;   // the file's text, or how it was derived
};

/// The case file's part of the reference in Markdown (its title, conventions and tables); the
/// whole reference, with the closure-set files, is closures::case_file_reference_markdown().
std::string case_tables_reference_markdown();

namespace params_detail {
std::string kind_text(ParamKind kind, units::Dim dim, const std::vector<std::string_view>& choices);
std::string default_text(ParamKind kind, const std::optional<double>& default_si,
                         const std::vector<std::string_view>& choices, std::string_view derived, bool derives);
std::string range_text(ParamKind kind, double min, double max);
} // namespace params_detail

/// Markdown of a list of tables (one section each, with its keys and its rules).
template <class Target> std::string tables_markdown(const std::vector<BasicTableSpec<Target>>& spec,
                                                    std::string_view heading = "##") {
  std::string md;
  for (const auto& t : spec) {
    md += std::string("\n") + std::string(heading) + " " + (t.array_of_tables ? "[[" : "[") + std::string(t.name) +
          (t.array_of_tables ? "]]" : "]") + "\n\n" + std::string(t.doc) + (t.required ? " (required)" : "") +
          "\n\n";
    md += "| key | kind | default | range (SI) | description |\n|---|---|---|---|---|\n";
    for (const auto& p : t.params)
      md += "| `" + std::string(p.key) + "` | " + params_detail::kind_text(p.kind, p.dim, p.choices) + " | " +
            params_detail::default_text(p.kind, p.default_si, p.choices, p.default_text, bool(p.derive)) + " | " +
            params_detail::range_text(p.kind, p.min, p.max) + " | " + std::string(p.doc) + " |\n";
    if (!t.rules.empty()) {
      md += "\nChecks:\n\n";
      for (const auto& r : t.rules) md += "- " + std::string(r.name) + "\n";
    }
  }
  return md;
}

} // namespace propdune
