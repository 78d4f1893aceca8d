// Case-file reader: TOML (toml++) -> Case. Driven by the declarations of core/params.cpp through
// the one table reader (param_reader.hpp): unknown tables and keys are errors, every quantity is
// unit-parsed and bounds-checked, derived values are checked and echoed, every key sets its
// declared field, and each table's rules are checked once it is read. What is left here is the
// choice of tables a use reads, and the keys with their own syntax (mesh, sieve groups,
// concentration).
#include "propdune/io/case_file.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "propdune/io/param_reader.hpp"
#include "propdune/core/error.hpp"
#include "propdune/core/units.hpp"
#include "propdune/io/files.hpp"

// Declarations name only the fields they need; the others take their defaults.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace propdune::io {
namespace {

using detail::fmt_si;
using detail::where;
using Reader = detail::ParamReader<Case>;

/// Case files (and closure sets) are small: anything larger is refused before it is parsed.
constexpr std::size_t kMaxCaseBytes = std::size_t{1} << 20;
/// A cluster has a handful of perforations, a lab slot a few ports; 100 bounds the jets the ROM sums.
constexpr std::size_t kMaxPerforations = 100;
/// The perforations' shares must sum to 1 to this (three decimals given for three holes pass).
constexpr double kShareSumTolerance = 1e-3;

struct Parse {
  const toml::table& root;
  Case& c;
  std::string origin;
  bool has(std::string_view table) const { return root.get(table) != nullptr; }
  std::function<bool(std::string_view)> has_table() const {
    return [this](std::string_view t) { return has(t); };
  }
};

/// A quantity of a sieve group, in SI.
double sieve_quantity(const Reader& r, const toml::table& g, std::string_view k, units::Dim dim, std::size_t i) {
  const toml::node* v = g.get(k);
  const std::string key = fmt::format("proppant.sieve[{}].{}", i + 1, k);
  if (!v) throw InputError(fmt::format("{}: {}: missing required key", r.origin(), key));
  if (auto d = v->value<double>(); d && !v->is_boolean() && !v->is_string()) return *d;
  if (v->is_string()) {
    const std::string s = r.string_of(key, *v);
    try {
      return units::parse_quantity(s, dim, key);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}{}", r.origin(), e.what(), where(*v)));
    }
  }
  throw InputError(fmt::format("{}: {}{}: expected a number or a quantity string", r.origin(), key, where(*v)));
}

/// The size keys of [proppant]: mesh and [[proppant.sieve]] groups set the size distribution; the
/// declared `diameter` derives from it (and is range-checked) once they are read.
void proppant_size(const ParamSpec& p, Reader& r) {
  Case& c = r.target();
  Proppant& pp = c.proppant;
  if (p.key == "mesh" && r.has("mesh")) {
    const toml::node& n = *r.node("mesh");
    if (!n.is_string()) r.fail("mesh", "expected a string such as \"40/70\"");
    const std::string s = r.string_of("mesh", n);
    MeshRange m;
    try {
      m = mesh_range(s);
    } catch (const InputError& e) {
      r.fail("mesh", e.what());
    }
    pp.sizes = monodisperse(m.median());
    pp.description = fmt::format("{} mesh", s);
    r.record("mesh", s, "", Source::file, s);
    r.set_value("mesh", ParamValue{0.0, s,
                                   fmt::format("geometric mean of {} and {} mm sieve openings", m.lower * 1e3,
                                               m.upper * 1e3),
                                   Source::file});
  } else if (p.key == "sieve" && r.has("sieve")) {
    const toml::array* arr = r.node("sieve")->as_array();
    if (!arr || arr->empty() || !arr->is_array_of_tables())
      r.fail("sieve", "expected [[proppant.sieve]] tables with lower, upper, mass_fraction");
    std::vector<SieveGroup> groups;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table& g = *arr->get(i)->as_table();
      for (auto&& [k, v] : g)
        if (k.str() != "lower" && k.str() != "upper" && k.str() != "mass_fraction")
          throw InputError(fmt::format("{}: unknown key 'proppant.sieve[{}].{}'{}; keys: lower, upper, mass_fraction",
                                       r.origin(), i + 1, printable(k.str()), where(v)));
      groups.push_back({sieve_quantity(r, g, "lower", units::Dim::length, i),
                        sieve_quantity(r, g, "upper", units::Dim::length, i),
                        sieve_quantity(r, g, "mass_fraction", units::Dim::dimensionless, i)});
    }
    const ParamValue* corr = r.value("sieve_correction");
    try {
      pp.sizes = from_sieve_groups(groups, corr && corr->text == "none" ? SieveCorrection::none
                                                                         : SieveCorrection::paper_eq6);
    } catch (const InputError& e) {
      r.fail("sieve", e.what());
    }
    pp.description = fmt::format("{} sieve groups", groups.size());
    r.set_value("sieve", ParamValue{0.0, {}, "Sauter mean of the sieve groups", Source::file});
  }
}

/// A stage's concentration (its meaning depends on the proppant: density, bulk density).
void stage_concentration(const ParamSpec& p, Reader& r) {
  Case& c = r.target();
  Stage& s = c.schedule[r.index()];
  const toml::node* cn = r.node(p.key);
  if (!cn) {
    s.concentration = *p.default_si;
    r.record(p.key, "0", "", Source::default_value, "default (clean fluid)");
    return;
  }
  std::string text;
  if (auto d = cn->value<double>(); d && !cn->is_boolean() && !cn->is_string()) text = fmt::format("{}", *d);
  else if (cn->is_string()) text = r.string_of(p.key, *cn);
  else r.fail(p.key, fmt::format("expected a number or a string, got {}", detail::text_of(*cn)));
  concentration::Parsed pc;
  try {
    pc = concentration::parse(text, c.proppant.density, c.proppant.bulk_density / c.proppant.density, r.full(p.key));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}{}", r.origin(), e.what(), where(*cn)));
  }
  s.concentration = pc.volume_fraction;
  const std::string how = fmt::format("{} ({})", text, pc.definition);
  r.set_value(p.key, ParamValue{pc.volume_fraction, text, how, Source::file});
  // The range (below the packing fraction) is the table's rule; echo only a value that passes it.
  if (s.concentration >= 0.0 && s.concentration < std::min(p.max, c.proppant.packing_fraction))
    r.record(p.key, fmt_si(s.concentration), "", Source::file, how);
}

void read_table(const Parse& ps, std::string_view name, const Reader::Hook& hook = {}) {
  Reader r(table_spec(name), detail::sub_table(ps.root, name, ps.origin), std::string(name), ps.c, 0, ps.origin,
           &ps.c.resolved, ps.has_table());
  r.read_all(hook);
}

void read_schedule(const Parse& ps) {
  const toml::node* n = ps.root.get("schedule");
  const toml::array* arr = n ? n->as_array() : nullptr;
  if (!arr || arr->empty() || !arr->is_array_of_tables())
    throw InputError(fmt::format("{}: schedule: missing required [[schedule]] stages (each with duration, "
                                 "rate or inlet_velocity, concentration)", ps.origin));
  for (std::size_t i = 0; i < arr->size(); ++i) {
    ps.c.schedule.push_back(Stage{});
    Reader r(table_spec("schedule"), arr->get(i)->as_table(), fmt::format("schedule[{}]", i + 1), ps.c, i, ps.origin,
             &ps.c.resolved, ps.has_table());
    r.read_all(stage_concentration);
  }
}

/// [[perforation]] tables of a horizontal well (or, without them, the one perforation of
/// slot.perforation_size and slot.perforation_height); their shares given for all or none, summing
/// to 1.
void read_perforations(const Parse& ps) {
  Slot& sl = ps.c.slot;
  const toml::node* n = ps.root.get("perforation");
  if (!n) {
    if (sl.well == WellType::horizontal) sl.perforations = {Perforation{sl.perforation_height, sl.perforation_size, 1.0}};
    return;
  }
  const toml::array* arr = n->as_array();
  if (!arr || arr->empty() || !arr->is_array_of_tables())
    throw InputError(fmt::format("{}: perforation: expected [[perforation]] tables (each with height, and size and "
                                 "share if not the defaults)", ps.origin));
  if (arr->size() > kMaxPerforations)
    throw InputError(fmt::format("{}: perforation: {} [[perforation]] tables; allowed up to {}", ps.origin, arr->size(),
                                 kMaxPerforations));
  sl.perforations.assign(arr->size(), Perforation{});
  std::size_t shares_given = 0;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::table* t = arr->get(i)->as_table();
    shares_given += t->get("share") != nullptr;
    Reader r(table_spec("perforation"), t, fmt::format("perforation[{}]", i + 1), ps.c, i, ps.origin, &ps.c.resolved,
             ps.has_table());
    r.read_all();
  }
  if (shares_given != 0 && shares_given != arr->size())
    throw InputError(fmt::format("{}: perforation[1].share: a share is given for {} of the {} perforations: give it for "
                                 "every perforation or for none (equal shares)",
                                 ps.origin, shares_given, arr->size()));
  for (std::size_t i = 0; i < sl.perforations.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const Perforation &a = sl.perforations[j], &b = sl.perforations[i];
      if (std::fabs(a.height - b.height) < 0.5 * (a.size + b.size))
        throw InputError(fmt::format("{}: perforation[{}].height: perforations {} and {} overlap (centres {} and {} m, "
                                     "sizes {} and {} m): give one hole of the summed area, or move them apart",
                                     ps.origin, i + 1, j + 1, i + 1, fmt_si(a.height), fmt_si(b.height),
                                     fmt_si(a.size), fmt_si(b.size)));
    }
  double sum = 0;
  for (const Perforation& p : sl.perforations) sum += p.share;
  if (std::fabs(sum - 1.0) > kShareSumTolerance)
    throw InputError(fmt::format("{}: perforation[1].share: the shares sum to {}; they must sum to 1 (within {:g})",
                                 ps.origin, fmt_si(sum), kShareSumTolerance));
  for (Perforation& p : sl.perforations) p.share /= sum; // exactly 1: every model passes the whole rate
}

Case parse_root(const toml::table& root, std::string origin, CaseUse use) {
  Case c{}; // value-initialised: tables a use does not read stay zero
  c.source_file = origin;
  const Parse ps{root, c, std::move(origin)};
  detail::check_unknown_tables(root, case_file_spec(), ps.origin);
  const bool dem_use = use == CaseUse::dem;
  // An experiment case (DEM use, no schedule) reads no pump schedule and no CFD-DEM settings.
  const bool schedule = !dem_use || ps.has("schedule");
  const bool cfd = schedule && (dem_use || ps.has("cfd"));
  for (const TableSpec& t : case_file_spec()) {
    const std::string_view name = t.name;
    if (name == "slot") {
      if (!ps.has("slot")) {
        if (!dem_use)
          throw InputError(
              fmt::format("{}: slot: missing required table [slot] (length, height, aperture, well)", ps.origin));
        continue;
      }
      read_table(ps, name);
    } else if (name == "perforation") {
      if (ps.has("slot")) read_perforations(ps);
      else if (ps.has("perforation"))
        throw InputError(fmt::format("{}: perforation: [[perforation]] tables need a [slot] with well = \"horizontal\"",
                                     ps.origin));
    } else if (name == "proppant") {
      if (!ps.has("proppant"))
        throw InputError(fmt::format("{}: proppant: missing required table [proppant] (density and a size)", ps.origin));
      read_table(ps, name, proppant_size);
    } else if (name == "schedule") {
      if (schedule) read_schedule(ps);
    } else if (name == "cfd") {
      if (cfd) read_table(ps, name);
    } else if (name == "dem") {
      // The grains' engine settings: for a DEM use, a CFD-DEM table (its DEM step derives from them), or
      // whenever the file has them (validated and echoed).
      if (dem_use || cfd || ps.has(name)) read_table(ps, name);
    } else if (name == "tilt" || name == "roll" || name == "bounce" || name == "repose") {
      // The experiments' tables: all for a DEM use (their defaults fit the grain), else only those given.
      if (dem_use || ps.has(name)) read_table(ps, name);
    } else {
      read_table(ps, name);
    }
  }
  return c;
}

} // namespace

Case read_case_string(std::string_view toml_text, std::string_view origin, CaseUse use) {
  const std::string where_from = printable(origin);
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}, column {}: {}", where_from, e.source().begin.line,
                                 e.source().begin.column, printable(e.description())));
  }
  return parse_root(root, where_from, use);
}

Case read_case(const std::filesystem::path& file, CaseUse use) {
  const std::string text = read_regular_file(file, kMaxCaseBytes, "case file");
  Case c = read_case_string(text, file.string(), use);
  // A closure set given as a path is found from the case file's folder, not the working directory.
  std::filesystem::path set(c.numerics.closure_set);
  if (set.extension() == ".toml" && set.is_relative() && !file.parent_path().empty()) {
    c.numerics.closure_set = (file.parent_path() / set).string();
    for (auto& p : c.resolved)
      if (p.key == "numerics.closures") p.value = c.numerics.closure_set;
  }
  return c;
}

} // namespace propdune::io
