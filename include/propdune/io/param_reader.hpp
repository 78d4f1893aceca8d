#pragma once
// The one reader of declared tables (core/params.hpp), for case files and closure sets: unknown
// keys, units, exact bounds, defaults and derivations, control characters, the binding to the
// target's fields, the echo, and the table's cross-key rules, all from the declaration.
// For the library's readers (io/case_file.cpp, closures/closure_set.cpp), not for users.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "propdune/core/error.hpp"
#include "propdune/core/params.hpp"
#include "propdune/core/units.hpp"

namespace propdune::io::detail {

inline std::string fmt_si(double v) { return fmt::format("{:.6g}", v); }

inline std::string where(const toml::node& n) {
  const auto& s = n.source();
  if (s.begin.line == 0) return "";
  return fmt::format(" (line {})", s.begin.line);
}

/// Levenshtein distance, for "did you mean" on unknown keys.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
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

/// Text values must be printable: no C0 control, no DEL, valid UTF-8 (printable() leaves it as is).
inline bool clean_text(std::string_view s) { return printable(s) == s; }

/// The value as the user typed it (strings without TOML quoting, numbers shortest form), printable.
inline std::string text_of(const toml::node& n) {
  if (auto s = n.value_exact<std::string>()) return printable(*s);
  if (auto i = n.value_exact<int64_t>()) return fmt::format("{}", *i);
  if (auto d = n.value_exact<double>()) return fmt::format("{}", *d);
  if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return printable(os.str());
}

/// True when v lies in [lo, hi], each bound with a relative slack of 1e-9 of itself (so "10 um"
/// equals 1e-5 m although it parses to 1.0000000000000001e-05; a bound of 0 is exact).
inline bool in_bounds(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo - 1e-9 * std::abs(lo) && v <= hi + 1e-9 * std::abs(hi);
}

/// Reads one table against its declaration into `target`, recording resolved values.
template <class Target> class ParamReader {
public:
  using Spec = BasicParamSpec<Target>;
  using TSpec = BasicTableSpec<Target>;
  using Scope = ParamScope<Target>;
  /// Dedicated code for a special or concentration key: called at its place in the table.
  using Hook = std::function<void(const Spec&, ParamReader&)>;

  ParamReader(const TSpec& spec, const toml::table* table, std::string prefix, Target& target, std::size_t index,
              std::string origin, std::vector<ResolvedParam>* resolved, std::function<bool(std::string_view)> has_table)
      : spec_(spec), table_(table), prefix_(std::move(prefix)), target_(target), index_(index),
        origin_(std::move(origin)), resolved_(resolved), has_table_(std::move(has_table)) {
    check_unknown_keys();
  }

  /// Read every declared key in order, then check the rules.
  void read_all(const Hook& hook = {}) {
    check_rules(true);
    for (const Spec& p : spec_.params) {
      if (p.kind == ParamKind::special || p.kind == ParamKind::concentration) {
        if (hook) hook(p, *this);
        continue;
      }
      read(p);
    }
    check_rules(false);
  }

  const toml::node* node(std::string_view key) const { return table_ ? table_->get(key) : nullptr; }
  bool has(std::string_view key) const { return node(key) != nullptr; }
  const ParamValue* value(std::string_view key) const {
    auto it = values_.find(std::string(key));
    return it == values_.end() ? nullptr : &it->second;
  }
  void set_value(std::string_view key, ParamValue v) { values_[std::string(key)] = std::move(v); }
  std::string full(std::string_view key) const {
    if (key.find('.') != std::string_view::npos) return std::string(key);
    return fmt::format("{}.{}", prefix_, key);
  }
  const std::string& origin() const { return origin_; }
  Target& target() { return target_; }
  std::size_t index() const { return index_; }

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    if (key.empty()) throw InputError(fmt::format("{}: {}", origin_, what));
    const toml::node* n = key.find('.') == std::string_view::npos ? node(key) : nullptr;
    throw InputError(fmt::format("{}: {}{}: {}", origin_, full(key), n ? where(*n) : "", what));
  }

  void record(std::string_view key, std::string value, std::string unit, Source src, std::string given) {
    if (resolved_) resolved_->push_back({full(key), std::move(value), std::move(unit), src, std::move(given)});
  }

  /// A string value, refused when it holds control characters or invalid UTF-8.
  std::string string_of(std::string_view key, const toml::node& n) const {
    auto s = n.value_exact<std::string>();
    if (!s) return {};
    if (!clean_text(*s))
      fail(key, fmt::format("'{}' holds a control character or invalid UTF-8: not allowed in a text value",
                            printable(*s)));
    return *s;
  }

  Scope scope() const {
    return Scope{target_, index_, [this](std::string_view k) { return has(k); },
                 [this](std::string_view k) { return value(k); },
                 [this](std::string_view t) { return has_table_ ? has_table_(t) : false; }};
  }

private:
  std::string allowed_choices(const Spec& p) const {
    std::string a;
    for (auto c : p.choices) a += fmt::format("{}'{}'", a.empty() ? "" : ", ", c);
    return a;
  }

  /// The value of one key: from the file, derived, or the default; bounds-checked, bound, echoed.
  void read(const Spec& p) {
    const toml::node* n = node(p.key);
    ParamValue v;
    if (n) {
      v = from_file(p, *n);
    } else if (auto d = p.derive ? p.derive(scope()) : std::optional<ParamValue>{}; d || p.derive) {
      if (!d) return; // absent: neither given nor derivable here
      v = std::move(*d);
      v.source = Source::derived;
      if (v.how.empty()) v.how = std::string(p.default_text);
      if (!v.present) { // derived by the consumer (the run knows how)
        record(p.key, "(by the run)", std::string(unit_of(p)), Source::derived, v.how);
        set_value(p.key, v);
        return;
      }
      if (p.kind == ParamKind::choice) v.si = 0;
    } else if (p.kind == ParamKind::choice) {
      v.text = std::string(p.choices.front());
      v.how = "default";
    } else if (p.kind == ParamKind::text) {
      v.text = std::string(p.default_text);
      v.how = "default";
    } else if (p.default_si) {
      v.si = *p.default_si;
      v.how = "default";
    } else {
      fail(p.key, fmt::format("missing required key ({}{}): {}", kind_words(p),
                              p.kind == ParamKind::quantity || p.kind == ParamKind::integer ? ", " + range_words(p) : "",
                              p.doc));
    }
    check_range(p, v);
    if (p.bind) p.bind(target_, index_, v);
    echo(p, v);
    set_value(p.key, std::move(v));
  }

  ParamValue from_file(const Spec& p, const toml::node& n) const {
    ParamValue v;
    v.source = Source::file;
    v.how = text_of(n);
    switch (p.kind) {
    case ParamKind::quantity:
      if (auto d = n.value<double>(); d && !n.is_boolean() && !n.is_string()) {
        v.si = *d;
      } else if (n.is_string()) {
        const std::string s = string_of(p.key, n);
        try {
          v.si = units::parse_quantity(s, p.dim, full(p.key));
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: {}{}", origin_, e.what(), where(n)));
        }
      } else {
        fail(p.key, fmt::format("expected a number or a string \"<number> <unit>\" ({}, {}), got {}",
                                units::dim_name(p.dim), range_words(p), v.how));
      }
      break;
    case ParamKind::integer: {
      auto i = n.value_exact<int64_t>();
      if (!i)
        fail(p.key, fmt::format("expected an integer in {} .. {}, got {}{}", fmt_si(p.min), fmt_si(p.max), v.how,
                                n.is_floating_point() ? " (a floating-point number: write it without a decimal point)"
                                                      : ""));
      v.si = static_cast<double>(*i);
      break;
    }
    case ParamKind::boolean: {
      auto b = n.value_exact<bool>();
      if (!b) fail(p.key, fmt::format("expected true or false, got {}", v.how));
      v.si = *b ? 1.0 : 0.0;
      break;
    }
    case ParamKind::choice: {
      if (!n.is_string()) fail(p.key, fmt::format("expected one of {}, got {}", allowed_choices(p), v.how));
      v.text = string_of(p.key, n);
      if (std::find(p.choices.begin(), p.choices.end(), v.text) == p.choices.end())
        fail(p.key, fmt::format("'{}' is not allowed: expected one of {}", v.text, allowed_choices(p)));
      break;
    }
    case ParamKind::text:
      if (!n.is_string()) fail(p.key, fmt::format("expected a string, got {}", v.how));
      v.text = string_of(p.key, n);
      break;
    default:
      break;
    }
    return v;
  }

  void check_range(const Spec& p, const ParamValue& v) const {
    if (p.kind != ParamKind::quantity && p.kind != ParamKind::integer) return;
    if (in_bounds(v.si, p.min, p.max)) return;
    const std::string unit(message_unit(p));
    if (v.source == Source::derived)
      fail(p.key, fmt::format("derived value ({}) {}{}{} is out of range: allowed {}", v.how, fmt_si(v.si),
                              unit.empty() ? "" : " ", unit, range_words(p)));
    if (p.kind == ParamKind::integer)
      fail(p.key, fmt::format("value {} is out of range: allowed {} .. {}", v.how, fmt_si(p.min), fmt_si(p.max)));
    fail(p.key, fmt::format("value {} = {}{}{} is out of range: allowed {}", v.how, fmt_si(v.si),
                            unit.empty() ? "" : " ", unit, range_words(p)));
  }

  void echo(const Spec& p, const ParamValue& v) {
    const std::string given = v.source == Source::default_value ? "default" : v.how;
    switch (p.kind) {
    case ParamKind::quantity: record(p.key, fmt_si(v.si), std::string(unit_of(p)), v.source, given); break;
    case ParamKind::integer: record(p.key, fmt::format("{}", static_cast<long long>(v.si)), "", v.source, given); break;
    case ParamKind::boolean: record(p.key, v.si != 0 ? "true" : "false", "", v.source, given); break;
    case ParamKind::choice:
    case ParamKind::text: record(p.key, v.text, "", v.source, given); break;
    default: break;
    }
  }

  static std::string_view unit_of(const Spec& p) {
    return p.kind == ParamKind::quantity ? units::si_unit(p.dim) : std::string_view{};
  }
  static std::string kind_words(const Spec& p) {
    switch (p.kind) {
    case ParamKind::quantity: return std::string(units::dim_name(p.dim));
    case ParamKind::integer: return "integer";
    case ParamKind::boolean: return "true or false";
    case ParamKind::text: return "string";
    default: return "see the reference";
    }
  }
  /// The unit in a message: none for a dimensionless quantity.
  static std::string_view message_unit(const Spec& p) {
    return p.dim == units::Dim::dimensionless ? std::string_view{} : unit_of(p);
  }
  static std::string range_words(const Spec& p) {
    const auto unit = message_unit(p);
    return fmt::format("{} .. {}{}{}", fmt_si(p.min), fmt_si(p.max), unit.empty() ? "" : " ", unit);
  }

  void check_rules(bool before) const {
    for (const auto& r : spec_.rules) {
      if (r.before != before) continue;
      if (auto broken = r.check(scope())) fail(broken->key.empty() ? r.key : broken->key, broken->message);
    }
  }

  void check_unknown_keys() const {
    if (!table_) return;
    for (auto&& kv : *table_) {
      const auto& k = kv.first;
      const auto& v = kv.second;
      const auto& params = spec_.params;
      if (std::any_of(params.begin(), params.end(), [&](const Spec& p) { return p.key == k.str(); })) continue;
      std::string known, best;
      std::size_t best_d = 99;
      for (const auto& p : params) {
        known += fmt::format("{}{}", known.empty() ? "" : ", ", p.key);
        auto d = edit_distance(k.str(), p.key);
        if (d < best_d) best_d = d, best = p.key;
      }
      throw InputError(fmt::format("{}: unknown key '{}.{}'{}{}; keys of [{}]: {}", origin_, prefix_,
                                   printable(k.str()), where(v),
                                   best_d <= 3 ? fmt::format(" (did you mean '{}'?)", best) : "", spec_.name, known));
    }
  }

  const TSpec& spec_;
  const toml::table* table_;
  std::string prefix_;
  Target& target_;
  std::size_t index_;
  std::string origin_;
  std::vector<ResolvedParam>* resolved_;
  std::function<bool(std::string_view)> has_table_;
  std::map<std::string, ParamValue> values_;
};

/// The table `name` of `root`, or null; InputError when it is not a table.
inline const toml::table* sub_table(const toml::table& root, std::string_view name, std::string_view origin) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  if (!n->is_table()) throw InputError(fmt::format("{}: [{}]{} must be a table", origin, name, where(*n)));
  return n->as_table();
}

/// Unknown top-level tables of `root` against `spec`.
template <class Target>
void check_unknown_tables(const toml::table& root, const std::vector<BasicTableSpec<Target>>& spec,
                          std::string_view origin) {
  for (auto&& kv : root) {
    const auto& k = kv.first;
    const auto& v = kv.second;
    if (std::none_of(spec.begin(), spec.end(), [&](const auto& t) { return t.name == k.str(); })) {
      std::string known;
      for (const auto& t : spec) known += fmt::format("{}{}", known.empty() ? "" : ", ", t.name);
      throw InputError(fmt::format("{}: unknown table or key '{}'{}; tables: {}", origin, printable(k.str()), where(v),
                                   known));
    }
  }
}

} // namespace propdune::io::detail
