// Case-file reader: TOML (toml++) -> Case. The walk is driven by the declarations of
// core/params.cpp: unknown tables and keys are errors, every quantity is unit-parsed and
// bounds-checked, and every value is recorded in Case::resolved with its source.
#include "propdune/io/case_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "propdune/core/error.hpp"
#include "propdune/core/units.hpp"

namespace propdune::io {
namespace {

std::string fmt_si(double v) { return fmt::format("{:.6g}", v); }

// Levenshtein distance, for "did you mean" on unknown keys.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0u : 1u)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string where(const toml::node& n) {
  const auto& s = n.source();
  if (s.begin.line == 0) return "";
  return fmt::format(" (line {})", s.begin.line);
}

/// Reads one table against its declaration, recording resolved values.
class TableReader {
public:
  TableReader(const TableSpec& spec, const toml::table* table, std::string prefix, Case& c,
              std::string_view origin)
      : spec_(spec), table_(table), prefix_(std::move(prefix)), case_(c), origin_(origin) {
    check_unknown_keys();
  }

  const toml::node* node(std::string_view key) const {
    (void)param_spec(spec_.name, key); // programming error if undeclared
    return table_ ? table_->get(key) : nullptr;
  }
  bool has(std::string_view key) const { return node(key) != nullptr; }

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    const toml::node* n = node(key);
    throw InputError(fmt::format("{}: {}{}: {}", origin_, full(key), n ? where(*n) : "",
                                 what));
  }

  /// A quantity in SI; default from the declaration, or `derived` when given.
  double quantity(std::string_view key, std::optional<double> derived = {},
                  std::string_view derived_how = {}) {
    const ParamSpec& p = param_spec(spec_.name, key);
    const toml::node* n = node(key);
    double v;
    std::string given;
    Source src;
    if (n) {
      given = text_of(*n);
      if (auto d = n->value<double>(); d && !n->is_boolean()) {
        v = *d;
      } else if (auto s = n->value<std::string>()) {
        try {
          v = units::parse_quantity(*s, p.dim, full(key));
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: {}{}", origin_, e.what(), where(*n)));
        }
      } else {
        fail(key, fmt::format("expected a number or a string \"<number> <unit>\" ({}, allowed {} .. {} {}), got {}",
                              units::dim_name(p.dim), fmt_si(p.min), fmt_si(p.max), units::si_unit(p.dim), given));
      }
      src = Source::file;
    } else if (derived) {
      v = *derived;
      given = std::string(derived_how.empty() ? p.default_text : derived_how);
      src = Source::derived;
    } else if (p.default_si) {
      v = *p.default_si;
      given = "default";
      src = Source::default_value;
    } else {
      fail(key, fmt::format("missing required key ({}, {} .. {} {}): {}", units::dim_name(p.dim),
                            fmt_si(p.min), fmt_si(p.max), units::si_unit(p.dim), p.doc));
    }
    // Bounds with a relative slack of 1e-9: "10 um" is 1e-5 m only to rounding.
    const double slack = 1e-9 * std::max(std::abs(p.min), std::abs(p.max));
    if (src == Source::derived) v = std::clamp(v, p.min, p.max); // a derived default stays in range
    if (!std::isfinite(v) || v < p.min - slack || v > p.max + slack)
      fail(key, fmt::format("value {} = {} {} is out of range: allowed {} .. {} {}", given, fmt_si(v),
                            units::si_unit(p.dim), fmt_si(p.min), fmt_si(p.max), units::si_unit(p.dim)));
    record(key, fmt_si(v), std::string(units::si_unit(p.dim)), src, given);
    return v;
  }

  long integer(std::string_view key) {
    const ParamSpec& p = param_spec(spec_.name, key);
    const toml::node* n = node(key);
    double v = p.default_si.value_or(0);
    Source src = Source::default_value;
    std::string given = "default";
    if (n) {
      auto i = n->value_exact<int64_t>();
      if (!i)
        fail(key, fmt::format("expected an integer in {} .. {}, got {}{}", fmt_si(p.min), fmt_si(p.max), text_of(*n),
                              n->is_floating_point() ? " (a floating-point number: write it without a decimal point)" : ""));
      v = static_cast<double>(*i);
      src = Source::file;
      given = text_of(*n);
    }
    if (v < p.min || v > p.max)
      fail(key, fmt::format("value {} is out of range: allowed {} .. {}", given, fmt_si(p.min), fmt_si(p.max)));
    record(key, fmt::format("{}", static_cast<long>(v)), "", src, given);
    return static_cast<long>(v);
  }

  bool boolean(std::string_view key) {
    const ParamSpec& p = param_spec(spec_.name, key);
    const toml::node* n = node(key);
    bool v = p.default_si.value_or(0) != 0;
    Source src = Source::default_value;
    if (n) {
      auto b = n->value_exact<bool>();
      if (!b) fail(key, fmt::format("expected true or false, got {}", text_of(*n)));
      v = *b;
      src = Source::file;
    }
    record(key, v ? "true" : "false", "", src, n ? text_of(*n) : "default");
    return v;
  }

  std::string choice(std::string_view key, std::optional<std::string_view> derived = {}) {
    const ParamSpec& p = param_spec(spec_.name, key);
    const toml::node* n = node(key);
    std::string v = std::string(derived.value_or(p.choices.front()));
    Source src = derived ? Source::derived : Source::default_value;
    if (n) {
      auto s = n->value_exact<std::string>();
      auto allowed = [&] {
        std::string a;
        for (auto c : p.choices) a += fmt::format("{}'{}'", a.empty() ? "" : ", ", c);
        return a;
      };
      if (!s) fail(key, fmt::format("expected one of {}, got {}", allowed(), text_of(*n)));
      if (std::find(p.choices.begin(), p.choices.end(), *s) == p.choices.end())
        fail(key, fmt::format("'{}' is not allowed: expected one of {}", *s, allowed()));
      v = *s;
      src = Source::file;
    }
    record(key, v, "", src, n ? text_of(*n) : (derived ? "derived" : "default"));
    return v;
  }

  std::string text(std::string_view key, std::string fallback) {
    const toml::node* n = node(key);
    if (n) {
      auto s = n->value_exact<std::string>();
      if (!s) fail(key, fmt::format("expected a string, got {}", text_of(*n)));
      record(key, *s, "", Source::file, *s);
      return *s;
    }
    record(key, fallback, "", Source::default_value, "default");
    return fallback;
  }

  std::string full(std::string_view key) const { return fmt::format("{}.{}", prefix_, key); }

  /// The value as the user typed it (strings without TOML quoting, numbers shortest form).
  static std::string text_of(const toml::node& n) {
    if (auto s = n.value_exact<std::string>()) return *s;
    if (auto i = n.value_exact<int64_t>()) return fmt::format("{}", *i);
    if (auto d = n.value_exact<double>()) return fmt::format("{}", *d);
    if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    return os.str();
  }

  void record(std::string_view key, std::string value, std::string unit, Source src, std::string given) {
    case_.resolved.push_back({full(key), std::move(value), std::move(unit), src, std::move(given)});
  }

private:
  void check_unknown_keys() const {
    if (!table_) return;
    for (auto&& [k, v] : *table_) {
      const auto& params = spec_.params;
      auto it = std::find_if(params.begin(), params.end(), [&](const ParamSpec& p) { return p.key == k.str(); });
      if (it != params.end()) continue;
      std::string known, best;
      std::size_t best_d = 99;
      for (const auto& p : params) {
        known += fmt::format("{}{}", known.empty() ? "" : ", ", p.key);
        auto d = edit_distance(k.str(), p.key);
        if (d < best_d) best_d = d, best = p.key;
      }
      throw InputError(fmt::format("{}: unknown key '{}.{}'{}{}; keys of [{}]: {}", origin_, prefix_, k.str(),
                                   where(v), best_d <= 3 ? fmt::format(" (did you mean '{}'?)", best) : "",
                                   spec_.name, known));
    }
  }

  const TableSpec& spec_;
  const toml::table* table_;
  std::string prefix_;
  Case& case_;
  std::string_view origin_;
};

const toml::table* sub_table(const toml::table& root, std::string_view name, std::string_view origin) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  if (!n->is_table())
    throw InputError(fmt::format("{}: [{}]{} must be a table", origin, name, where(*n)));
  return n->as_table();
}

void read_proppant(const toml::table& root, Case& c, std::string_view origin) {
  TableReader r(table_spec("proppant"), sub_table(root, "proppant", origin), "proppant", c, origin);
  Proppant& p = c.proppant;
  p.density = r.quantity("density");
  if (p.density <= c.fluid.density)
    r.fail("density", fmt::format("grain density {} kg/m^3 must exceed the fluid density {} kg/m^3",
                                  fmt_si(p.density), fmt_si(c.fluid.density)));
  const int given = int(r.has("diameter")) + int(r.has("mesh")) + int(r.has("sieve"));
  if (given != 1) {
    std::string which;
    for (const char* k : {"diameter", "mesh", "sieve"})
      if (r.has(k)) which += fmt::format("{}'proppant.{}'", which.empty() ? "" : " and ", k);
    throw InputError(fmt::format("{}: proppant size: give exactly one of 'proppant.diameter', 'proppant.mesh' or "
                                 "[[proppant.sieve]] groups; {}",
                                 origin, given ? "got " + which : "none given"));
  }
  if (r.has("diameter")) {
    const double d = r.quantity("diameter");
    p.sizes = monodisperse(d);
    p.description = fmt::format("{:.4g} mm", d * 1e3);
  } else if (r.has("mesh")) {
    auto s = r.node("mesh")->value_exact<std::string>();
    if (!s) r.fail("mesh", "expected a string such as \"40/70\"");
    MeshRange m;
    try {
      m = mesh_range(*s);
    } catch (const InputError& e) {
      r.fail("mesh", e.what());
    }
    p.sizes = monodisperse(m.median());
    p.description = fmt::format("{} mesh", *s);
    r.record("mesh", *s, "", Source::file, *s);
    r.record("diameter", fmt_si(m.median()), "m", Source::derived,
             fmt::format("geometric mean of {} and {} mm sieve openings", m.lower * 1e3, m.upper * 1e3));
  } else {
    const toml::node* n = r.node("sieve");
    const toml::array* arr = n->as_array();
    if (!arr || arr->empty() || !arr->is_array_of_tables())
      r.fail("sieve", "expected [[proppant.sieve]] tables with lower, upper, mass_fraction");
    std::vector<SieveGroup> groups;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table& g = *arr->get(i)->as_table();
      auto get = [&](std::string_view k, units::Dim dim) {
        const toml::node* v = g.get(k);
        const std::string key = fmt::format("proppant.sieve[{}].{}", i + 1, k);
        if (!v) throw InputError(fmt::format("{}: {}: missing required key", origin, key));
        if (auto d = v->value<double>(); d && !v->is_boolean()) return *d;
        if (auto s = v->value<std::string>()) {
          try {
            return units::parse_quantity(*s, dim, key);
          } catch (const InputError& e) {
            throw InputError(fmt::format("{}: {}{}", origin, e.what(), where(*v)));
          }
        }
        throw InputError(fmt::format("{}: {}{}: expected a number or a quantity string", origin, key, where(*v)));
      };
      for (auto&& [k, v] : g)
        if (k.str() != "lower" && k.str() != "upper" && k.str() != "mass_fraction")
          throw InputError(fmt::format("{}: unknown key 'proppant.sieve[{}].{}'; keys: lower, upper, mass_fraction",
                                       origin, i + 1, k.str()));
      groups.push_back({get("lower", units::Dim::length), get("upper", units::Dim::length),
                        get("mass_fraction", units::Dim::dimensionless)});
    }
    const auto corr = r.choice("sieve_correction") == "paper-eq6" ? SieveCorrection::paper_eq6
                                                                  : SieveCorrection::none;
    try {
      p.sizes = from_sieve_groups(groups, corr);
    } catch (const InputError& e) {
      r.fail("sieve", e.what());
    }
    p.description = fmt::format("{} sieve groups", groups.size());
    r.record("diameter", fmt_si(p.diameter()), "m", Source::derived, "Sauter mean of the sieve groups");
  }
  p.packing_fraction = r.quantity("packing_fraction");
  p.bulk_density = r.quantity("bulk_density", p.packing_fraction * p.density);
  if (p.bulk_density >= p.density)
    r.fail("bulk_density", fmt::format("bulk density {} kg/m^3 must be below the grain density {} kg/m^3",
                                       fmt_si(p.bulk_density), fmt_si(p.density)));
}

void read_schedule(const toml::table& root, Case& c, std::string_view origin) {
  const toml::node* n = root.get("schedule");
  const toml::array* arr = n ? n->as_array() : nullptr;
  if (!arr || arr->empty() || !arr->is_array_of_tables())
    throw InputError(fmt::format("{}: schedule: missing required [[schedule]] stages (each with duration, "
                                 "rate or inlet_velocity, concentration)", origin));
  const double inlet_area = c.slot.inlet_area();
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const std::string prefix = fmt::format("schedule[{}]", i + 1);
    TableReader r(table_spec("schedule"), arr->get(i)->as_table(), prefix, c, origin);
    Stage s;
    s.name = r.text("name", fmt::format("stage-{}", i + 1));
    s.duration = r.quantity("duration");
    if (r.has("rate") == r.has("inlet_velocity"))
      r.fail("rate", "give exactly one of 'rate' (flow rate) or 'inlet_velocity'");
    if (r.has("rate")) {
      s.rate = r.quantity("rate");
    } else {
      const double v = r.quantity("inlet_velocity");
      s.rate = v * inlet_area;
      r.record("rate", fmt_si(s.rate), "m^3/s", Source::derived, "inlet_velocity x inlet area");
    }
    // Velocities the slot and the perforation can physically pass.
    const double U0 = s.rate / (c.slot.aperture * c.slot.height);
    if (U0 > 20.0)
      r.fail(r.has("rate") ? "rate" : "inlet_velocity",
             fmt::format("rate {} m^3/s means {} m/s over the empty slot ({} m x {} m): allowed up to 20 m/s",
                         fmt_si(s.rate), fmt_si(U0), fmt_si(c.slot.height), fmt_si(c.slot.aperture)));
    if (c.slot.well == WellType::horizontal && s.rate / inlet_area > 150.0)
      r.fail(r.has("rate") ? "rate" : "inlet_velocity",
             fmt::format("rate {} m^3/s through the perforation ({} m^2) is a {} m/s jet: allowed up to 150 m/s; "
                         "a cluster passes such a rate through several holes: give their total area A as "
                         "slot.perforation_size = A / aperture (the inlet is perforation_size x aperture)",
                         fmt_si(s.rate), fmt_si(inlet_area), fmt_si(s.rate / inlet_area)));
    // Concentration depends on the proppant (density, bulk density): parsed here.
    const ParamSpec& cs = param_spec("schedule", "concentration");
    const toml::node* cn = r.node("concentration");
    if (!cn) {
      s.concentration = *cs.default_si;
      r.record("concentration", "0", "", Source::default_value, "default (clean fluid)");
    } else {
      std::string text;
      if (auto d = cn->value<double>(); d && !cn->is_boolean()) text = fmt::format("{}", *d);
      else if (auto str = cn->value<std::string>()) text = *str;
      else r.fail("concentration", fmt::format("expected a number or a string, got {}", TableReader::text_of(*cn)));
      concentration::Parsed pc;
      try {
        pc = concentration::parse(text, c.proppant.density, c.proppant.bulk_density / c.proppant.density,
                                  r.full("concentration"));
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}{}", origin, e.what(), where(*cn)));
      }
      s.concentration = pc.volume_fraction;
      const double cmax = std::min(cs.max, c.proppant.packing_fraction);
      if (!(s.concentration >= 0.0 && s.concentration < cmax))
        r.fail("concentration", fmt::format("{} = volume fraction {} is out of range: allowed 0 .. {} "
                                            "(below the packing fraction {})",
                                            text, fmt_si(s.concentration), fmt_si(cmax),
                                            fmt_si(c.proppant.packing_fraction)));
      r.record("concentration", fmt_si(s.concentration), "", Source::file,
               fmt::format("{} ({})", text, pc.definition));
    }
    c.schedule.push_back(s);
  }
}

constexpr const char* kDemTables[] = {"dem", "tilt", "roll", "bounce", "repose"};

void read_dem_tables(const toml::table& root, Case& c, std::string_view origin) {
  {
    TableReader r(table_spec("dem"), sub_table(root, "dem", origin), "dem", c, origin);
    DemSettings& d = c.dem;
    d.young_modulus = r.quantity("young_modulus");
    d.poisson_ratio = r.quantity("poisson_ratio");
    d.wall_young_modulus = r.quantity("wall_young_modulus", d.young_modulus);
    d.wall_poisson_ratio = r.quantity("wall_poisson_ratio");
    d.time_step_fraction = r.quantity("time_step_fraction");
    d.rolling_model = r.choice("rolling_model");
    d.rolling_damping = r.quantity("rolling_damping");
    d.skin = r.quantity("skin");
    d.threads = static_cast<int>(r.integer("threads"));
    d.seed = r.integer("seed");
    d.vtk = r.boolean("vtk");
    d.output_interval = r.has("output_interval") ? r.quantity("output_interval") : 0.0;
    d.checkpoint_interval = r.has("checkpoint_interval") ? r.quantity("checkpoint_interval") : 0.0;
  }
  {
    TableReader r(table_spec("tilt"), sub_table(root, "tilt", origin), "tilt", c, origin);
    TiltTest& t = c.tilt;
    t.plate_mass = r.quantity("plate_mass");
    t.start_angle = r.quantity("start_angle");
    t.end_angle = r.quantity("end_angle");
    if (t.end_angle <= t.start_angle)
      r.fail("end_angle", fmt::format("{} rad must exceed start_angle {} rad", fmt_si(t.end_angle), fmt_si(t.start_angle)));
    t.ramp_time = r.quantity("ramp_time");
    t.slide_distance = r.quantity("slide_distance");
  }
  {
    TableReader r(table_spec("roll"), sub_table(root, "roll", origin), "roll", c, origin);
    c.roll.plate_mass = r.quantity("plate_mass");
    c.roll.plate_speed = r.quantity("plate_speed");
    c.roll.duration = r.quantity("duration");
  }
  {
    TableReader r(table_spec("bounce"), sub_table(root, "bounce", origin), "bounce", c, origin);
    BounceTest& b = c.bounce;
    b.drop_height = r.quantity("drop_height");
    b.plate_angle = r.quantity("plate_angle");
    b.depth1 = r.quantity("depth1");
    b.depth2 = r.quantity("depth2");
    if (b.depth2 <= b.depth1)
      r.fail("depth2", fmt::format("{} m must exceed depth1 = {} m (two distinct landing planes)", fmt_si(b.depth2),
                                   fmt_si(b.depth1)));
  }
  {
    TableReader r(table_spec("repose"), sub_table(root, "repose", origin), "repose", c, origin);
    ReposeTest& p = c.repose;
    p.column_height = r.quantity("column_height");
    p.column_width = r.quantity("column_width");
    p.cell_depth = r.quantity("cell_depth");
    p.cell_length = r.quantity("cell_length");
    p.settle_time = r.quantity("settle_time");
    p.max_time = r.quantity("max_time");
    p.rest_speed = r.quantity("rest_speed");
    p.solid_fraction = r.quantity("solid_fraction");
    double dmax = 0;
    for (double x : c.proppant.sizes.upper.empty() ? c.proppant.sizes.diameter : c.proppant.sizes.upper)
      dmax = std::max(dmax, x);
    if (p.cell_depth < 2 * dmax)
      r.fail("cell_depth", fmt::format("{} m must hold at least two of the largest grains ({} m)", fmt_si(p.cell_depth),
                                       fmt_si(2 * dmax)));
    if (p.column_width < 3 * dmax)
      r.fail("column_width", fmt::format("{} m must be at least three of the largest grains ({} m)",
                                         fmt_si(p.column_width), fmt_si(3 * dmax)));
    if (p.cell_length < 2 * p.column_width)
      r.fail("cell_length", fmt::format("{} m leaves no run-out room: allowed from 2 x column_width = {} m",
                                        fmt_si(p.cell_length), fmt_si(2 * p.column_width)));
  }
}

Case parse_root(const toml::table& root, std::string_view origin, std::string default_name, CaseUse use) {
  Case c{}; // value-initialised: tables a use does not read stay zero
  c.source_file = std::string(origin);
  // Unknown top-level tables.
  for (auto&& [k, v] : root) {
    const auto& spec = case_file_spec();
    if (std::none_of(spec.begin(), spec.end(), [&](const TableSpec& t) { return t.name == k.str(); })) {
      std::string known;
      for (const auto& t : spec) known += fmt::format("{}{}", known.empty() ? "" : ", ", t.name);
      throw InputError(fmt::format("{}: unknown table or key '{}'{}; tables: {}", origin, k.str(), where(v), known));
    }
  }
  {
    TableReader r(table_spec("case"), sub_table(root, "case", origin), "case", c, origin);
    c.name = r.text("name", default_name);
    c.description = r.text("description", "");
  }
  if (!root.get("slot") && use == CaseUse::rom)
    throw InputError(fmt::format("{}: slot: missing required table [slot] (length, height, aperture, well)", origin));
  const bool has_slot = root.get("slot") != nullptr;
  if (has_slot) {
    TableReader r(table_spec("slot"), sub_table(root, "slot", origin), "slot", c, origin);
    Slot& s = c.slot;
    s.length = r.quantity("length");
    s.height = r.quantity("height");
    s.aperture = r.quantity("aperture");
    s.wall_roughness = r.quantity("wall_roughness");
    if (s.wall_roughness >= 0.5 * s.aperture)
      r.fail("wall_roughness", fmt::format("roughness {} m must be below half the aperture ({} m)",
                                           fmt_si(s.wall_roughness), fmt_si(0.5 * s.aperture)));
    s.well = r.choice("well") == "vertical" ? WellType::vertical : WellType::horizontal;
    s.perforation_size = r.quantity("perforation_size");
    s.perforation_height = r.quantity("perforation_height", 0.5 * s.height);
    if (s.well == WellType::horizontal) {
      if (s.perforation_size > s.height)
        r.fail("perforation_size", fmt::format("perforation {} m is larger than the slot height {} m",
                                               fmt_si(s.perforation_size), fmt_si(s.height)));
      const double half = 0.5 * s.perforation_size;
      if (s.perforation_height < half || s.perforation_height > s.height - half)
        r.fail("perforation_height", fmt::format("perforation centre {} m must lie in {} .. {} m (inside the slot)",
                                                 fmt_si(s.perforation_height), fmt_si(half), fmt_si(s.height - half)));
    }
  }
  {
    TableReader r(table_spec("fluid"), sub_table(root, "fluid", origin), "fluid", c, origin);
    c.fluid.density = r.quantity("density");
    c.fluid.viscosity = r.quantity("viscosity");
  }
  if (!root.get("proppant"))
    throw InputError(fmt::format("{}: proppant: missing required table [proppant] (density and a size)", origin));
  read_proppant(root, c, origin);
  if (has_slot) {
    const double d = c.proppant.sizes.diameter.empty() ? 0 : *std::max_element(c.proppant.sizes.diameter.begin(),
                                                                                 c.proppant.sizes.diameter.end());
    if (c.slot.aperture <= d)
      throw InputError(fmt::format("{}: slot.aperture: {} m must exceed the largest grain diameter {} m",
                                   origin, fmt_si(c.slot.aperture), fmt_si(d)));
    if (c.slot.height <= 10 * d)
      throw InputError(fmt::format("{}: slot.height: {} m must exceed 10 grain diameters ({} m)", origin,
                                   fmt_si(c.slot.height), fmt_si(10 * d)));
  }
  {
    TableReader r(table_spec("contacts"), sub_table(root, "contacts", origin), "contacts", c, origin);
    Contacts& k = c.contacts;
    k.wall_material = r.choice("wall_material");
    k.medium = r.choice("medium");
    const bool air = k.medium == "air";
    // Defaults: seed Table 6 (plexiglass in slickwater), or seed Table 1 for the named wall, with
    // e_slickwater = 0.4 e_air (seed 2.1.3) and e_pp = 0.53 in air / 0.21 in slickwater (seed 2.2).
    struct Wall1 { double e_air, mu_s, mu_r; };
    const Wall1 w = k.wall_material == "shale"      ? Wall1{0.36, 0.84, 0.24}
                    : k.wall_material == "plexiglass" ? Wall1{0.6, 0.1944, 6.5e-4}
                                                      : Wall1{0.6, 0.1944, 0.005};
    const std::string how = fmt::format("seed {} ({}, {})", k.wall_material == "table6" ? "Table 6" : "Table 1",
                                        k.wall_material == "table6" ? "plexiglass" : k.wall_material, k.medium);
    k.pp_restitution = r.quantity("pp_restitution", air ? 0.53 : 0.21, fmt::format("seed 2.2 ({})", k.medium));
    k.pp_static_friction = r.quantity("pp_static_friction");
    k.pp_rolling_friction = r.quantity("pp_rolling_friction");
    k.pw_restitution = r.quantity("pw_restitution", air ? w.e_air : 0.4 * w.e_air, how);
    k.pw_static_friction = r.quantity("pw_static_friction", w.mu_s, how);
    k.pw_rolling_friction = r.quantity("pw_rolling_friction", w.mu_r, how);
  }
  // DEM tables: read for a DEM use, and validated (echoed) whenever a file has them.
  const bool dem_tables = std::any_of(std::begin(kDemTables), std::end(kDemTables),
                                      [&](const char* t) { return root.get(t) != nullptr; });
  if (use == CaseUse::dem || dem_tables) read_dem_tables(root, c, origin);
  if (use == CaseUse::dem && !root.get("schedule")) { // an experiment case: no pump schedule
    TableReader r(table_spec("numerics"), sub_table(root, "numerics", origin), "numerics", c, origin);
    c.numerics = Numerics{};
    c.numerics.gravity = r.quantity("gravity");
    return c;
  }
  read_schedule(root, c, origin);
  if (use == CaseUse::dem || root.get("cfd")) {
    TableReader r(table_spec("cfd"), sub_table(root, "cfd", origin), "cfd", c, origin);
    CfdSettings& f = c.cfd;
    f.cell_size = r.quantity("cell_size");
    f.time_step = r.quantity("time_step");
    f.dem_time_step = r.has("dem_time_step") ? r.quantity("dem_time_step") : 0.0;
    f.turbulence = r.choice("turbulence");
    f.drag = r.choice("drag");
    f.smoothing_passes = static_cast<int>(r.integer("smoothing_passes"));
    f.max_solid_fraction = r.quantity("max_solid_fraction");
    f.wall_jrc = r.quantity("wall_jrc");
    f.wall_rolloff_length = r.quantity("wall_rolloff_length");
    f.profile_bin = r.has("profile_bin") ? r.quantity("profile_bin") : 0.0;
    f.end_time = r.has("end_time") ? r.quantity("end_time") : 0.0;
    f.max_particles = r.integer("max_particles");
    if (f.dem_time_step > f.time_step)
      r.fail("dem_time_step", fmt::format("{} s exceeds cfd.time_step = {} s: allowed up to the CFD step",
                                          fmt_si(f.dem_time_step), fmt_si(f.time_step)));
    if (f.cell_size > std::min(c.slot.length, c.slot.height) / 3)
      r.fail("cell_size", fmt::format("{} m leaves fewer than 3 cells over the slot height {} m: allowed up to {} m",
                                      fmt_si(f.cell_size), fmt_si(c.slot.height),
                                      fmt_si(std::min(c.slot.length, c.slot.height) / 3)));
  }
  {
    TableReader r(table_spec("numerics"), sub_table(root, "numerics", origin), "numerics", c, origin);
    Numerics& n = c.numerics;
    n.cells = static_cast<int>(r.integer("cells"));
    n.rel_tol = r.quantity("rel_tol");
    n.output_interval = r.quantity("output_interval", c.total_duration() / 10.0);
    if (n.output_interval < c.total_duration() * 1e-5 * (1 - 1e-9))
      r.fail("output_interval", fmt::format("{} s gives more than 1e5 profiles over the {} s schedule: allowed "
                                            "{} .. {} s",
                                            fmt_si(n.output_interval), fmt_si(c.total_duration()),
                                            fmt_si(c.total_duration() * 1e-5), fmt_si(1e7)));
    const double profiles = c.total_duration() / n.output_interval;
    if (profiles * n.cells > 2e7)
      r.fail("output_interval", fmt::format("{} s gives {:.3g} profiles of {} cells ({:.3g} values) over the {} s "
                                            "schedule: allowed up to 2e7 values, i.e. output_interval >= {} s",
                                            fmt_si(n.output_interval), profiles, n.cells, profiles * n.cells,
                                            fmt_si(c.total_duration()), fmt_si(c.total_duration() * n.cells / 2e7)));
    n.closure_set = r.text("closures", "default");
    n.gravity = r.quantity("gravity");
    n.stop_at_equilibrium = r.boolean("stop_at_equilibrium");
    n.equilibrium_tolerance = r.quantity("equilibrium_tolerance");
    n.max_steps = r.integer("max_steps");
  }
  return c;
}

} // namespace

Case read_case_string(std::string_view toml_text, std::string_view origin, CaseUse use) {
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}, column {}: {}", origin, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  std::string name = std::filesystem::path(origin).stem().string();
  return parse_root(root, origin, name.empty() ? "case" : name, use);
}

Case read_case(const std::filesystem::path& file, CaseUse use) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the case file", file.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return read_case_string(ss.str(), file.string(), use);
}

} // namespace propdune::io
