// A calibration matrix of bedload cells: the matrix file, its runs (each saved at once, a killed
// matrix resumes), the fit and the files (calib/closure_matrix.hpp).
#include "propdune/calib/closure_matrix.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <regex>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "propdune/calib/bedload_json.hpp"
#include "propdune/core/build_info.hpp"
#include "propdune/core/error.hpp"
#include "propdune/core/params.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/markup.hpp"
#include "propdune/io/param_reader.hpp"
#include "propdune/io/results.hpp"

namespace propdune::calib {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxMatrixBytes = std::size_t{1} << 20;   // a matrix file is small
constexpr std::size_t kMaxCaseBytes = std::size_t{1} << 20;     // as io::read_case
constexpr std::size_t kMaxSavedRunBytes = std::size_t{64} << 20; // profiles of a fine cell
constexpr std::size_t kMaxRuns = 10000;                          // a product beyond this is a typo
constexpr std::size_t kMaxIdLength = 80;

using io::detail::text_of;
using io::detail::where;

struct Reader {
  std::string origin; // the matrix file, for messages

  [[noreturn]] void fail(const std::string& what) const { throw InputError(fmt::format("{}: {}", origin, what)); }

  std::string text(const toml::table& t, std::string_view table, std::string_view key, bool required,
                   std::string fallback = {}) const {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) fail(fmt::format("{}.{}: missing required key (a string)", table, key));
      return fallback;
    }
    auto s = n->value_exact<std::string>();
    if (!s) fail(fmt::format("{}.{}{}: expected a string, got {}", table, key, where(*n), text_of(*n)));
    if (!io::detail::clean_text(*s))
      fail(fmt::format("{}.{}{}: '{}' holds a control character or invalid UTF-8", table, key, where(*n),
                       printable(*s)));
    return *s;
  }

  std::size_t count(const toml::table& t, std::string_view table, std::string_view key, std::size_t fallback,
                    std::size_t lo, std::size_t hi) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    auto i = n->value_exact<int64_t>();
    if (!i || *i < static_cast<int64_t>(lo) || *i > static_cast<int64_t>(hi))
      fail(fmt::format("{}.{}{}: {} is not allowed: an integer in {} .. {}", table, key, where(*n), text_of(*n), lo, hi));
    return static_cast<std::size_t>(*i);
  }

  void keys(const toml::table& t, std::string_view table, std::initializer_list<std::string_view> known) const {
    for (auto&& [k, v] : t)
      if (std::find(known.begin(), known.end(), k.str()) == known.end()) {
        std::string list;
        for (auto kk : known) list += fmt::format("{}{}", list.empty() ? "" : ", ", kk);
        fail(fmt::format("unknown key '{}.{}'{}; keys of [{}]: {}", table, printable(k.str()), where(v), table, list));
      }
  }
};

/// A value as TOML text (0.3, "2e-3 m2/s", true): how it is stored, compared and re-applied.
std::string toml_text(const toml::node& n) {
  toml::table t;
  n.visit([&](auto&& v) { t.insert_or_assign("v", v); });
  std::ostringstream os;
  os << toml::toml_formatter{t, toml::format_flags::none};
  std::string s = os.str();
  const std::string prefix = "v = ";
  if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

/// The value of a stored override, parsed back.
toml::table parse_value(const MatrixOverride& o) {
  try {
    return toml::parse("v = " + o.value, std::string_view("override"));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: the value {} is not a TOML value ({})", printable(o.key), printable(o.value),
                                 printable(e.description())));
  }
}

/// The value shown in tags and tables: strings without quotes.
std::string display(const MatrixOverride& o) {
  const toml::table t = parse_value(o);
  return text_of(*t.get("v"));
}

/// Check that `key` is a key of the case file a matrix may set; `where_from` names the axis or run.
void check_key(const Reader& rd, const std::string& key, const std::string& where_from) {
  const auto dot = key.find('.');
  const auto& spec = case_file_spec();
  std::string tables;
  for (const auto& t : spec)
    if (!t.array_of_tables) tables += fmt::format("{}{}", tables.empty() ? "" : ", ", t.name);
  if (dot == std::string::npos || dot == 0 || dot + 1 == key.size() || key.find('.', dot + 1) != std::string::npos)
    rd.fail(fmt::format("{}: key '{}' is not a case-file key 'table.key' (tables: {})", where_from, printable(key),
                        tables));
  const std::string table = key.substr(0, dot), name = key.substr(dot + 1);
  const auto t = std::find_if(spec.begin(), spec.end(), [&](const TableSpec& s) { return s.name == table; });
  if (t == spec.end() || t->array_of_tables)
    rd.fail(fmt::format("{}: key '{}' is not a key of the case file: {} (tables a matrix may set: {})", where_from,
                        printable(key),
                        t == spec.end() ? fmt::format("no table [{}]", printable(table))
                                        : fmt::format("[[{}]] is an array of tables", table),
                        tables));
  if (std::none_of(t->params.begin(), t->params.end(), [&](const ParamSpec& p) { return p.key == name; })) {
    std::string known, best;
    std::size_t best_d = 99;
    for (const auto& p : t->params) {
      known += fmt::format("{}{}", known.empty() ? "" : ", ", p.key);
      const auto d = io::detail::edit_distance(name, p.key);
      if (d < best_d) best_d = d, best = p.key;
    }
    rd.fail(fmt::format("{}: key '{}' is not a key of the case file{}; keys of [{}]: {}", where_from, printable(key),
                        best_d <= 3 ? fmt::format(" (did you mean '{}.{}'?)", table, best) : "", table, known));
  }
  // One base closure set for the whole fit: the set's coefficients are what the matrix fits.
  if (key == "numerics.closures")
    rd.fail(fmt::format("{}: '{}' cannot vary within a matrix: the fit starts from the base case's one closure set",
                        where_from, key));
}

/// An override's value: a number, a string (a quantity with its unit, a choice) or a boolean.
MatrixOverride override_of(const Reader& rd, const std::string& key, const toml::node& v, const std::string& where_from) {
  if (!(v.is_number() || v.is_string() || v.is_boolean()))
    rd.fail(fmt::format("{}: {}{}: expected a number, a string or a boolean, got {}", where_from, printable(key),
                        where(v), text_of(v)));
  if (auto s = v.value_exact<std::string>(); s && !io::detail::clean_text(*s))
    rd.fail(fmt::format("{}: {}{}: '{}' holds a control character or invalid UTF-8", where_from, printable(key),
                        where(v), printable(*s)));
  if (auto d = v.value_exact<double>(); d && !std::isfinite(*d))
    rd.fail(fmt::format("{}: {}{}: {} is not a finite number", where_from, printable(key), where(v), text_of(v)));
  return {key, toml_text(v)};
}

/// Flatten an explicit run: quoted dotted keys ("bedload.flow_rate" = ...) and nested tables
/// (bedload.flow_rate = ..., TOML's dotted keys) alike.
void flatten(const Reader& rd, const toml::table& t, const std::string& prefix, const std::string& where_from,
             std::vector<MatrixOverride>& out) {
  for (auto&& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = v.as_table()) {
      flatten(rd, *sub, key, where_from, out);
      continue;
    }
    check_key(rd, key, where_from);
    out.push_back(override_of(rd, key, v, where_from));
  }
}

toml::table& table_of(toml::table& root, const std::string& name, const std::string& origin) {
  if (toml::node* n = root.get(name)) {
    if (toml::table* t = n->as_table()) return *t;
    throw InputError(fmt::format("{}: [{}] must be a table", origin, name));
  }
  root.insert_or_assign(name, toml::table{});
  return *root.get(name)->as_table();
}

/// The base case's tree with `overrides` set, read as a DEM case.
Case case_with(const toml::table& base_root, const std::vector<MatrixOverride>& overrides, const std::string& origin,
               const std::filesystem::path& base_file) {
  toml::table root = base_root;
  for (const auto& o : overrides) {
    const auto dot = o.key.find('.');
    const toml::table v = parse_value(o);
    toml::table& t = table_of(root, o.key.substr(0, dot), origin);
    v.get("v")->visit([&](auto&& val) { t.insert_or_assign(o.key.substr(dot + 1), val); });
  }
  std::ostringstream os;
  os << toml::toml_formatter{root};
  Case c;
  try {
    c = io::read_case_string(os.str(), origin, io::CaseUse::dem);
  } catch (const InputError& e) {
    // The reader's line numbers are those of the serialised tree, in no file the user has: dropped.
    static const std::regex line(R"( \(line [0-9]+(, column [0-9]+)?\))");
    throw InputError(std::regex_replace(std::string(e.what()), line, ""));
  }
  c.source_file = base_file.string();
  // As io::read_case: a closure set given as a path is found from the base case's folder.
  std::filesystem::path set(c.numerics.closure_set);
  if (set.extension() == ".toml" && set.is_relative() && !base_file.parent_path().empty()) {
    c.numerics.closure_set = (base_file.parent_path() / set).string();
    for (auto& p : c.resolved)
      if (p.key == "numerics.closures") p.value = c.numerics.closure_set;
  }
  return c;
}

std::string describe(const std::vector<MatrixOverride>& ov) {
  std::string s;
  for (const auto& o : ov) s += fmt::format("{}{} = {}", s.empty() ? "" : ", ", o.key, display(o));
  return s.empty() ? "no overrides" : s;
}

json overrides_json(const std::vector<MatrixOverride>& ov) {
  json a = json::array();
  for (const auto& o : ov) a.push_back({{"key", o.key}, {"value", o.value}});
  return a;
}

} // namespace

std::string matrix_run_id(std::size_t index, const std::vector<MatrixOverride>& overrides) {
  std::string tag;
  for (const auto& o : overrides) {
    const auto dot = o.key.find('.');
    tag += fmt::format("{}{}={}", tag.empty() ? "" : "+", dot == std::string::npos ? o.key : o.key.substr(dot + 1),
                       display(o));
  }
  for (char& ch : tag) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '=' || ch == '+' || ch == '-';
    if (!ok) ch = '_';
  }
  std::string id = fmt::format("{:03d}", index);
  if (!tag.empty()) id += "-" + tag;
  if (id.size() > kMaxIdLength) id.resize(kMaxIdLength);
  return id;
}

ClosureMatrix read_closure_matrix(const std::filesystem::path& file) {
  const Reader rd{printable(file.string())};
  const std::string text = io::read_regular_file(file, kMaxMatrixBytes, "closure matrix");
  toml::table root;
  try {
    root = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    rd.fail(fmt::format("malformed TOML at line {}: {}", e.source().begin.line, printable(e.description())));
  }
  for (auto&& [k, v] : root)
    if (k.str() != "matrix" && k.str() != "axis" && k.str() != "run" && k.str() != "repose" && k.str() != "fit" &&
        k.str() != "report")
      rd.fail(fmt::format("unknown table or key '{}'{}; tables: matrix, axis, run, repose, fit, report", printable(k.str()),
                          where(v)));
  ClosureMatrix m;
  m.file = file;
  const toml::table* mt = root["matrix"].as_table();
  if (!mt) rd.fail("missing required table [matrix] (base, name, description, hold_out_every, hold_out_offset)");
  rd.keys(*mt, "matrix", {"base", "name", "description", "hold_out_every", "hold_out_offset"});
  const std::filesystem::path folder = file.parent_path();
  const std::filesystem::path base_rel = rd.text(*mt, "matrix", "base", true);
  m.base_file = base_rel.is_relative() ? folder / base_rel : base_rel;
  m.name = rd.text(*mt, "matrix", "name", false, file.stem().string());
  m.description = rd.text(*mt, "matrix", "description", false);
  m.hold_out.every = rd.count(*mt, "matrix", "hold_out_every", HoldOut{}.every, 0, kMaxRuns);
  m.hold_out.offset =
      rd.count(*mt, "matrix", "hold_out_offset", 0, 0, m.hold_out.every > 0 ? m.hold_out.every - 1 : 0);

  if (const toml::node* rn = root.get("repose")) {
    const toml::table* t = rn->as_table();
    if (!t) rd.fail("[repose] must be a table (sweep = \"sweep.json\")");
    rd.keys(*t, "repose", {"sweep", "angle"});
    std::vector<std::filesystem::path> files;
    if (const toml::array* a = t->get("sweep") ? t->get("sweep")->as_array() : nullptr) {
      if (a->empty()) rd.fail("[repose] sweep = []: name one sweep.json or more");
      for (const auto& e : *a) {
        auto v = e.value_exact<std::string>();
        if (!v) rd.fail("[repose] sweep: expected an array of paths (strings)");
        files.emplace_back(*v);
      }
    } else {
      files.emplace_back(rd.text(*t, "repose", "sweep", true));
    }
    for (const auto& s : files) m.repose_sweeps.push_back(s.is_relative() ? folder / s : s);
    const std::string angle = rd.text(*t, "repose", "angle", false, "surface-fit");
    if (angle == "eq5") m.repose_angle = ReposeAngle::eq5;
    else if (angle != "surface-fit")
      rd.fail(fmt::format("[repose] angle = '{}': allowed \"surface-fit\" (the slope of the pile's free surface, the "
                          "default) or \"eq5\" (the seed's atan(H/L))",
                          printable(angle)));
  }
  if (const toml::node* rn = root.get("report")) {
    // ROM cases whose equilibrium heights the fitted set reports, with the fit's errors.
    const toml::table* t = rn->as_table();
    if (!t) rd.fail("[report] must be a table (cases = [\"case1.toml\", ...])");
    rd.keys(*t, "report", {"cases"});
    const toml::array* a = t->get("cases") ? t->get("cases")->as_array() : nullptr;
    if (!a || a->empty()) rd.fail("report.cases: expected a non-empty array of case files (paths relative to the matrix)");
    for (const auto& e : *a) {
      auto s = e.value_exact<std::string>();
      if (!s) rd.fail(fmt::format("report.cases{}: expected strings, got {}", where(e), text_of(e)));
      const std::filesystem::path p = std::filesystem::path(*s).is_relative() ? folder / *s : std::filesystem::path(*s);
      m.report_files.push_back(p);
      m.report_cases.push_back(io::read_case(p));
    }
  }
  if (const toml::node* fn = root.get("fit")) {
    const toml::table* t = fn->as_table();
    if (!t) rd.fail("[fit] must be a table (free, relative_floor)");
    rd.keys(*t, "fit", {"free", "relative_floor", "fixed", "static_base_diameters"});
    if (const toml::node* f = t->get("fixed")) {
      // Coefficients held at a stated value instead of the base set's (a term the data rule out).
      const toml::table* ft = f->as_table();
      if (!ft) rd.fail(fmt::format("fit.fixed{}: expected a table {{ \"creep.K\" = 0 }}", where(*f)));
      for (auto&& [k, v] : *ft) {
        const auto all = default_free_coefficients();
        const std::string key(k.str());
        if (std::find(all.begin(), all.end(), key) == all.end())
          rd.fail(fmt::format("fit.fixed{}: '{}' is not a coefficient the fit may set; allowed: {}, {}, {}", where(v),
                              printable(key), kFitSaltationK, kFitCreepK, kFitReferenceAngle));
        auto d = v.value<double>();
        if (!d || v.is_boolean() || v.is_string() || !std::isfinite(*d) || *d < 0)
          rd.fail(fmt::format("fit.fixed.{}{}: {} is out of range: allowed a finite number >= 0", key, where(v),
                              text_of(v)));
        m.fixed.emplace_back(key, *d);
      }
    }
    if (const toml::node* f = t->get("free")) {
      const toml::array* a = f->as_array();
      if (!a || a->empty()) rd.fail(fmt::format("fit.free{}: expected a non-empty array of coefficient names", where(*f)));
      for (const auto& e : *a) {
        auto s = e.value_exact<std::string>();
        if (!s) rd.fail(fmt::format("fit.free{}: expected strings, got {}", where(e), text_of(e)));
        const auto all = default_free_coefficients();
        if (std::find(all.begin(), all.end(), *s) == all.end())
          rd.fail(fmt::format("fit.free{}: '{}' is not a coefficient the fit may free; allowed: {}, {}, {}", where(e),
                              printable(*s), kFitSaltationK, kFitCreepK, kFitReferenceAngle));
        if (std::find(m.free.begin(), m.free.end(), *s) != m.free.end())
          rd.fail(fmt::format("fit.free{}: '{}' is named twice", where(e), *s));
        m.free.push_back(*s);
      }
    }
    if (const toml::node* f = t->get("relative_floor")) {
      auto d = f->value<double>();
      if (!d || f->is_boolean() || f->is_string() || !(*d >= 0 && *d < 1))
        rd.fail(fmt::format("fit.relative_floor{}: {} is out of range: allowed a number in [0, 1)", where(*f),
                            text_of(*f)));
      m.relative_floor = *d;
    }
    if (const toml::node* f = t->get("static_base_diameters")) {
      auto d = f->value<double>();
      if (!d || f->is_boolean() || f->is_string() || !(*d >= 0 && *d <= kMaxStaticBaseDiameters))
        rd.fail(fmt::format("fit.static_base_diameters{}: {} is out of range: allowed a number in [0, {:g}] (grain "
                            "diameters; 0 keeps every cell)",
                            where(*f), text_of(*f), kMaxStaticBaseDiameters));
      m.static_base_diameters = *d;
    }
  }

  {
    // A coefficient is fitted or fixed, not both: checked here, before any run.
    const auto free = m.free.empty() ? default_free_coefficients() : m.free;
    for (const auto& [name, value] : m.fixed)
      if (std::find(free.begin(), free.end(), name) != free.end())
        rd.fail(fmt::format("fit.fixed: '{}' is also free (fit.free{}): a coefficient is fitted or fixed, not both",
                            printable(name), m.free.empty() ? " is not given, so all are free" : ""));
  }

  // The runs: the cartesian product of the axes (first axis outermost), then the explicit runs.
  std::vector<std::string> axis_keys;
  std::vector<std::vector<MatrixOverride>> axis_values;
  if (const toml::node* an = root.get("axis")) {
    const toml::array* arr = an->as_array();
    if (!arr || !arr->is_array_of_tables()) rd.fail("axis: expected [[axis]] tables, each with key and values");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table& t = *arr->get(i)->as_table();
      const std::string where_from = fmt::format("axis {}", i + 1);
      rd.keys(t, fmt::format("axis[{}]", i + 1), {"key", "values"});
      const std::string key = rd.text(t, fmt::format("axis[{}]", i + 1), "key", true);
      check_key(rd, key, where_from);
      if (std::find(axis_keys.begin(), axis_keys.end(), key) != axis_keys.end())
        rd.fail(fmt::format("{}: key '{}' is already an axis", where_from, key));
      const toml::node* vn = t.get("values");
      const toml::array* va = vn ? vn->as_array() : nullptr;
      if (!va || va->empty()) rd.fail(fmt::format("{}: values: expected a non-empty array", where_from));
      std::vector<MatrixOverride> vals;
      for (const auto& v : *va) vals.push_back(override_of(rd, key, v, where_from));
      axis_keys.push_back(key);
      axis_values.push_back(std::move(vals));
    }
  }
  std::vector<std::vector<MatrixOverride>> sets, tags; // every run's overrides, and those its id names
  if (!axis_values.empty()) {
    std::size_t total = 1;
    for (const auto& v : axis_values) {
      total *= v.size();
      if (total > kMaxRuns) rd.fail(fmt::format("the axes' product has more than {} runs", kMaxRuns));
    }
    for (std::size_t k = 0; k < total; ++k) {
      std::vector<MatrixOverride> ov(axis_values.size());
      std::size_t rest = k;
      for (std::size_t a = axis_values.size(); a-- > 0;) { // the last axis varies fastest
        ov[a] = axis_values[a][rest % axis_values[a].size()];
        rest /= axis_values[a].size();
      }
      // An axis of one value is common to every product run: the id names the ones that vary.
      std::vector<MatrixOverride> tag;
      for (std::size_t a = 0; a < ov.size(); ++a)
        if (axis_values[a].size() > 1) tag.push_back(ov[a]);
      sets.push_back(std::move(ov));
      tags.push_back(std::move(tag));
    }
  }
  if (const toml::node* rn = root.get("run")) {
    const toml::array* arr = rn->as_array();
    if (!arr || !arr->is_array_of_tables()) rd.fail("run: expected [[run]] tables of overrides");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      std::vector<MatrixOverride> ov;
      flatten(rd, *arr->get(i)->as_table(), "", fmt::format("run {}", i + 1), ov);
      if (ov.empty()) rd.fail(fmt::format("run {}: no overrides (the base case is a run only once, as an axis value)", i + 1));
      tags.push_back(ov);
      sets.push_back(std::move(ov));
    }
  }
  if (sets.empty()) rd.fail("no runs: give [[axis]] tables and/or [[run]] tables");
  if (sets.size() > kMaxRuns) rd.fail(fmt::format("{} runs: at most {}", sets.size(), kMaxRuns));

  // The base case, and each run's: every error before any run.
  const std::string base_text = io::read_regular_file(m.base_file, kMaxCaseBytes, "case file");
  toml::table base_root;
  try {
    base_root = toml::parse(base_text, m.base_file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}: {}", printable(m.base_file.string()),
                                 e.source().begin.line, printable(e.description())));
  }
  if (!base_root["bedload"].as_table())
    rd.fail(fmt::format("matrix.base: {} has no [bedload] table: the matrix runs the periodic bedload cell",
                        printable(m.base_file.string())));
  m.base = io::read_case(m.base_file, io::CaseUse::dem);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    MatrixRun r;
    r.index = k;
    r.overrides = sets[k];
    r.id = matrix_run_id(k, tags[k]);
    const std::string origin = fmt::format("{}: run {} ({} with {})", rd.origin, r.id,
                                           printable(m.base_file.filename().string()), describe(r.overrides));
    r.c = case_with(base_root, r.overrides, origin, m.base_file);
    m.runs.push_back(std::move(r));
  }
  const std::size_t held = static_cast<std::size_t>(std::count_if(
      m.runs.begin(), m.runs.end(), [&](const MatrixRun& r) { return m.hold_out.held_out(r.index); }));
  const std::size_t p = m.free.empty() ? default_free_coefficients().size() : m.free.size();
  if (m.runs.size() - held <= p)
    rd.fail(fmt::format("{} runs, {} held out (hold_out_every = {}): the {} coefficients fitted need more than {} runs "
                        "kept",
                        m.runs.size(), held, m.hold_out.every, p, p));
  return m;
}

json saved_matrix_run_json(const MatrixRunResult& r) {
  return {{"id", r.run.id},
          {"index", r.run.index},
          {"git_commit", r.git_commit},
          {"overrides", overrides_json(r.run.overrides)},
          {"resolved_inputs", io::resolved_json(r.run.c)},
          {"bedload", bedload_result_to_json(r.result)}};
}

MatrixRunResult read_saved_matrix_run(const std::filesystem::path& file, const MatrixRun& run) {
  const std::string name = printable(file.string());
  auto bad = [&](const std::string& why) {
    return InputError(fmt::format("{}: a saved run of this matrix does not fit it ({}): delete it to rerun that run, "
                                  "or run the matrix in a fresh --out folder",
                                  name, why));
  };
  MatrixRunResult r;
  r.run = run;
  r.done_before = true;
  json j;
  try {
    j = json::parse(io::read_regular_file(file, kMaxSavedRunBytes, "saved matrix run"));
  } catch (const json::exception& e) {
    throw bad(e.what());
  }
  if (!j.is_object() || !j.contains("id") || !j.contains("overrides") || !j.contains("resolved_inputs") ||
      !j.contains("bedload"))
    throw bad("it lacks id, overrides, resolved_inputs or bedload");
  if (j.at("id") != run.id) throw bad(fmt::format("it is run {}, not {}", printable(j.at("id").dump()), run.id));
  if (j.at("overrides") != overrides_json(run.overrides)) throw bad("its overrides are not the matrix's");
  const json now = io::resolved_json(run.c);
  if (j.at("resolved_inputs") != now) {
    std::string which = "the base case changed";
    const json& was = j.at("resolved_inputs");
    if (was.is_array())
      for (std::size_t i = 0; i < now.size(); ++i)
        if (i >= was.size() || was[i] != now[i]) {
          which = fmt::format("{} was {}, is now {}", printable(now[i].value("key", "?")),
                              i < was.size() ? printable(was[i].value("value", "?")) : "absent",
                              printable(now[i].value("value", "?")));
          break;
        }
    throw bad("its inputs differ: " + which);
  }
  try {
    r.result = bedload_result_from_json(j.at("bedload"));
  } catch (const InputError& e) {
    throw bad(e.what());
  }
  // Runs saved before the build was recorded (2026-12-25) have none: "unknown".
  r.git_commit = j.contains("git_commit") && j.at("git_commit").is_string() ? j.at("git_commit").get<std::string>()
                                                                           : std::string("unknown");
  return r;
}

std::string runs_of_other_builds(const std::vector<MatrixRunResult>& runs, std::string_view commit) {
  std::map<std::string, std::size_t> others; // commit -> runs, in a fixed order
  std::size_t n = 0;
  for (const auto& r : runs)
    if (r.git_commit != commit) {
      ++others[r.git_commit];
      ++n;
    }
  if (n == 0) return {};
  std::string list;
  for (const auto& [c, k] : others) list += fmt::format("{}{} ({})", list.empty() ? "" : ", ", c, k);
  return fmt::format("{} of its {} runs were made by other builds (resumed): {}", n, runs.size(), list);
}

std::vector<MatrixRunResult> run_closure_matrix(io::OutputDir& out, const ClosureMatrix& m,
                                                const ClosureMatrixOptions& opt) {
  if (!opt.runner) throw InputError("closure matrix: no runner for the bedload cell (calib::run_bedload)");
  if (m.runs.empty()) throw InputError("closure matrix: no runs");
  const auto runs_dir = out.path() / "runs";
  std::error_code ec;
  if (!opt.resume && std::filesystem::is_directory(runs_dir, ec) && !std::filesystem::is_empty(runs_dir, ec))
    throw FileError(fmt::format("{}: holds the runs of an earlier matrix: pass --resume to continue it, or choose a "
                                "fresh --out folder",
                                printable(runs_dir.string())));
  out.begin_set("matrix.json");
  io::make_subfolder(runs_dir);
  std::vector<MatrixRunResult> res;
  double wall_done = 0;
  std::size_t ran = 0;
  for (const auto& run : m.runs) {
    const auto saved = runs_dir / (run.id + ".json");
    ClosureMatrixStep step;
    step.index = run.index;
    step.count = m.runs.size();
    step.id = run.id;
    if (opt.resume) {
      ec.clear();
      const bool finished = std::filesystem::exists(saved, ec);
      if (ec)
        throw FileError(fmt::format("{}: cannot look for the saved run: {}", printable(saved.string()), ec.message()));
      if (finished) { // finished before: not redone
        res.push_back(read_saved_matrix_run(saved, run));
        step.done_before = true;
        if (opt.step) opt.step(step);
        continue;
      }
    }
    ExperimentOptions e;
    e.out_dir = runs_dir / run.id;
    io::make_subfolder(e.out_dir); // never through a link planted in its place
    e.resume = opt.resume;         // an interrupted run resumes from its checkpoint
    if (opt.run_progress) e.progress = opt.run_progress();
    if (ran) step.eta_seconds = wall_done / static_cast<double>(ran) * static_cast<double>(m.runs.size() - run.index);
    if (opt.step) opt.step(step);
    const auto start = std::chrono::steady_clock::now();
    MatrixRunResult r;
    r.run = run;
    r.git_commit = build_commit();
    r.result = opt.runner(run.c, e);
    wall_done += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++ran;
    io::write_file_atomic(saved, saved_matrix_run_json(r).dump(1) + "\n"); // saved at once: a killed matrix keeps it
    res.push_back(std::move(r));
  }
  return res;
}

ClosureCalibration calibrate_closures(io::OutputDir& out, const ClosureMatrix& m, const ClosureMatrixOptions& opt,
                                      const std::filesystem::path& set_file) {
  const auto start = std::chrono::steady_clock::now();
  ClosureCalibration cal;
  cal.set_file = set_file.empty() ? out.path() / "dem.toml" : set_file;
  // What can fail after the runs is checked before them: the set's file name and folder, the base
  // set, the repose sweep.
  if (cal.set_file.extension() != ".toml")
    throw InputError(fmt::format("--write-set: '{}' must end in .toml (a closure set is loaded by such a path)",
                                 printable(cal.set_file.string())));
  std::error_code ec;
  const auto set_folder = cal.set_file.parent_path().empty() ? std::filesystem::path(".") : cal.set_file.parent_path();
  if (!std::filesystem::is_directory(set_folder, ec))
    throw FileError(fmt::format("--write-set: the folder {} of {} does not exist", printable(set_folder.string()),
                                printable(cal.set_file.string())));
  const closures::ClosureSet given_set = closures::load_closure_set(m.base.numerics.closure_set);
  const closures::ClosureSet& base_set = given_set;
  std::optional<ReposeLawFit> repose;
  if (!m.repose_sweeps.empty()) repose = fit_repose_law(read_repose_sweeps(m.repose_sweeps, m.repose_angle));
  cal.runs = run_closure_matrix(out, m, opt);
  std::vector<CellObservation> cells;
  for (const auto& r : cal.runs) cells.push_back({r.run.id, r.run.c, r.result});
  ClosureFitOptions fo;
  fo.free = m.free;
  fo.relative_floor = m.relative_floor;
  fo.static_base_diameters = m.static_base_diameters;
  fo.fixed = m.fixed;
  fo.hold_out = m.hold_out;
  fo.repose = repose;
  cal.fit = fit_closures(base_set, cells, fo);
  const std::string description =
      fmt::format("Closures fitted to the periodic bedload cell (DEM) runs of the matrix '{}'{}{}", m.name,
                  m.description.empty() ? "" : ": ", m.description);
  closures::SetProvenance prov = fit_provenance(m.file);
  prov.runs_note = cal.runs_note = runs_of_other_builds(cal.runs, prov.git_commit);
  const std::string text = fitted_set_toml(cal.fit, io::read_regular_file(base_set.path, kMaxCaseBytes, "closure set"),
                                           prov, "dem", description);
  cal.written = write_fitted_set(cal.set_file, text);
  // Beside the fitted set: the given (literature) set as it stands, and Eq. 27 as it stands in it.
  cal.report = report_equilibrium(cal.fit, given_set, m.report_cases);
  {
    std::vector<Case> cs;
    std::vector<BedloadResult> rs;
    std::vector<std::string> ids;
    // The runs the validity rule excluded measure the cell, not a transport law: not here either.
    for (std::size_t i = 0; i < cal.runs.size(); ++i) {
      if (cal.fit.rows[i].excluded) continue; // the fit's rows are the runs, in order
      cs.push_back(cal.runs[i].run.c);
      rs.push_back(cal.runs[i].result);
      ids.push_back(cal.runs[i].run.id);
    }
    cal.eq27 = check_eq27(cs, rs, ids, given_set);
    cal.eq27_plot_message = write_eq27_check(out.path(), cal.eq27, given_set.name);
  }
  cal.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  io::write_file_atomic(out.path() / "matrix.csv", closure_matrix_csv(m, cal));
  out.commit(closure_matrix_json(m, cal).dump(2) + "\n");
  return cal;
}

std::string closure_matrix_csv(const ClosureMatrix& m, const ClosureCalibration& cal) {
  // The override keys of all runs, in the order they first appear.
  std::vector<std::string> keys;
  for (const auto& r : m.runs)
    for (const auto& o : r.overrides)
      if (std::find(keys.begin(), keys.end(), o.key) == keys.end()) keys.push_back(o.key);
  std::string csv = "id,held_out,excluded,static_base_diameters";
  for (const auto& k : keys) {
    csv += ',';
    csv += io::csv_field(k);
  }
  csv += ",packed_gap_m,gap_diameters,flow_rate_m2_per_s,theta_cell,u_star_m_per_s,q_s_m2_per_s,q_s_stderr_m2_per_s,q_star,"
         "sigma_m2_per_s,rom_theta,rom_theta_c,rom_u_star_m_per_s,q_pred_m2_per_s,residual_m2_per_s,no_transport,"
         "cell_pressure_gradient_pa_per_m,rom_pressure_gradient_pa_per_m,cell_bed_shear_pa,rom_bed_shear_pa\n";
  for (std::size_t i = 0; i < cal.runs.size() && i < cal.fit.rows.size(); ++i) {
    const auto& run = cal.runs[i];
    const auto& row = cal.fit.rows[i];
    csv += io::csv_field(row.id);
    csv += row.held_out ? ",1" : ",0";
    csv += fmt::format(",{},{:.4g}", row.excluded ? 1 : 0, row.static_base);
    for (const auto& k : keys) {
      std::string v;
      for (const auto& o : run.run.overrides)
        if (o.key == k) v = display(o);
      csv += ',';
      csv += io::csv_field(v);
    }
    csv += fmt::format(",{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
                       "{},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                       run.result.packed_gap, row.gap_diameters, row.flow_rate, row.shields_cell, row.u_star_cell, row.flux,
                       row.flux_stderr, row.flux_star, row.sigma, row.rom_shields, row.rom_critical_shields,
                       row.rom_u_star, row.predicted, row.residual, row.no_transport ? 1 : 0, row.cell_pressure_gradient,
                       row.rom_pressure_gradient, row.cell_bed_shear, row.rom_bed_shear);
  }
  return csv;
}

namespace {
json report_json(const ClosureMatrix& m, const ClosureCalibration& cal) {
  json out = json::array();
  for (std::size_t i = 0; i < cal.report.size(); ++i) {
    const auto& h = cal.report[i];
    out.push_back({{"case", h.name},
                   {"file", i < m.report_files.size() ? m.report_files[i].string() : std::string()},
                   {"equilibrium_height_m", h.fitted.value},
                   {"equilibrium_height_stderr_m", h.fitted.standard_error},
                   {"difference_from_first_m", h.difference.value},
                   {"difference_from_first_stderr_m", h.difference.standard_error},
                   {"base_set_height_m", h.base},
                   {"base_set_difference_m", h.base_difference},
                   {"slot_height_m", h.slot_height}});
  }
  return out;
}
} // namespace

json closure_matrix_json(const ClosureMatrix& m, const ClosureCalibration& cal) {
  json runs = json::array();
  for (std::size_t i = 0; i < cal.runs.size(); ++i) {
    const auto& r = cal.runs[i];
    json b = bedload_result_to_json(r.result);
    b.erase("profiles"); // in runs/<id>.json
    runs.push_back({{"id", r.run.id},
                    {"index", r.run.index},
                    {"overrides", overrides_json(r.run.overrides)},
                    {"held_out", i < cal.fit.rows.size() && cal.fit.rows[i].held_out},
                    {"excluded", i < cal.fit.rows.size() && cal.fit.rows[i].excluded},
                    {"done_before", r.done_before},
                    {"git_commit", r.git_commit},
                    {"saved", "runs/" + r.run.id + ".json"},
                    {"bedload", b}});
  }
  return {{"matrix", m.file.string()},
          {"name", m.name},
          {"description", m.description},
          {"base", m.base_file.string()},
          {"hold_out", {{"every", m.hold_out.every}, {"offset", m.hold_out.offset}}},
          {"repose_sweeps", [&] {
             json a = json::array();
             for (const auto& f : m.repose_sweeps) a.push_back(f.string());
             return a;
           }()},
          {"repose_angle", m.repose_sweeps.empty() ? json(nullptr) : json(std::string(repose_angle_name(m.repose_angle)))},
          {"runs", runs},
          {"fit", closure_fit_json(cal.fit)},
          {"report", report_json(m, cal)},
          {"eq27", {{"exponent_n", cal.eq27.exponent}, {"exponent_n_stderr", cal.eq27.exponent_stderr},
                    {"friction_power_m", cal.eq27.friction_power}, {"friction_power_m_stderr", cal.eq27.friction_power_stderr},
                    {"fitted_runs", cal.eq27.fitted}, {"median_ratio_cell_over_eq27", cal.eq27.median_ratio},
                    {"files", {"eq27.csv", "eq27.json", "eq27.svg"}}}},
          {"closure_set", {{"file", cal.set_file.string()}, {"name", cal.written.name}}},
          {"resolved_inputs", io::resolved_json(m.base)},
          {"wall_seconds", cal.wall_seconds}};
}

Case read_case_with_overrides(const std::filesystem::path& base_file, const std::vector<MatrixOverride>& overrides) {
  const std::string text = io::read_regular_file(base_file, kMaxCaseBytes, "case file");
  toml::table root;
  try {
    root = toml::parse(text, base_file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}: {}", printable(base_file.string()),
                                 e.source().begin.line, printable(e.description())));
  }
  return case_with(root, overrides, fmt::format("{} ({})", base_file.string(), describe(overrides)), base_file);
}

} // namespace propdune::calib
