// The seed's Table 5 sweep (Energies 2020, 13, 2099, Table 5): collapse tests over pp friction
// pairs, each finished run saved at once, the table and the best pair against the lab's angle.
#include "propdune/calib/repose_sweep.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <system_error>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/io/results.hpp"

namespace propdune::calib {

using nlohmann::json;

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double table5_match = 1e-12; // a grid pair is Table 5's within this
constexpr double saved_pair_match = 1e-9; // a saved run is its name's pair within this
constexpr std::size_t saved_run_max_bytes = std::size_t{1} << 20;

// Seed Table 5: (mu_s, mu_r, angle of repose in deg), the seed's order.
constexpr std::array<Table5Row, 12> table5{{{0.6, 0.005, 17.05},
                                            {0.5, 0.005, 16.69},
                                            {0.4, 0.005, 15.99},
                                            {0.3, 0.005, 15.64},
                                            {0.6, 0.01, 18.43},
                                            {0.5, 0.01, 18.09},
                                            {0.4, 0.01, 17.74},
                                            {0.3, 0.01, 17.05},
                                            {0.6, 0.05, 24.39},
                                            {0.5, 0.05, 23.75},
                                            {0.4, 0.05, 23.43},
                                            {0.3, 0.05, 23.11}}};

/// The base case with the pair's pp frictions, its resolved inputs saying so.
Case case_for_pair(const Case& base, const ReposePair& pr) {
  Case c = base;
  c.contacts.pp_static_friction = pr.mu_s;
  c.contacts.pp_rolling_friction = pr.mu_r;
  for (auto& p : c.resolved) {
    if (p.key == "contacts.pp_static_friction") p = {p.key, fmt::format("{:.6g}", pr.mu_s), "", Source::derived, "sweep"};
    if (p.key == "contacts.pp_rolling_friction") p = {p.key, fmt::format("{:.6g}", pr.mu_r), "", Source::derived, "sweep"};
  }
  return c;
}

/// A pair in propdune's DEM, in its folder: a killed sweep resumes the interrupted run from its checkpoint.
ReposeSweepRun run_own_engine(const Case& c, const std::filesystem::path& dir,
                              const ReposeSweepOptions::RunProgress& progress) {
  ExperimentOptions e;
  e.out_dir = dir;
  e.resume = true;
  e.progress = progress;
  const auto r = run_repose(c, e);
  ReposeSweepRun run;
  run.angle_eq5_deg = r.angle_eq5 * kDeg;
  run.angle_fit_deg = r.angle_fit * kDeg;
  run.at_rest = r.at_rest;
  run.grains = r.grains;
  run.wall_seconds = r.wall_seconds;
  return run;
}

json run_row(const ReposeSweepRun& r) {
  json row = saved_run_json(r);
  row["paper_angle_deg"] = r.seed_angle_deg ? json(*r.seed_angle_deg) : json(nullptr);
  return row;
}
} // namespace

std::span<const Table5Row> seed_table5() { return table5; }

Table5Row seed_table5_best() {
  const Table5Row* best = &table5.front();
  for (const auto& t : table5)
    if (std::abs(t.angle_deg - seed_measured_repose_angle_deg) < std::abs(best->angle_deg - seed_measured_repose_angle_deg))
      best = &t;
  return *best;
}

std::optional<double> seed_table5_angle(double mu_s, double mu_r) {
  std::optional<double> angle;
  for (const auto& t : table5)
    if (std::abs(t.mu_s - mu_s) < table5_match && std::abs(t.mu_r - mu_r) < table5_match) angle = t.angle_deg;
  return angle;
}

std::vector<ReposePair> repose_sweep_pairs(const Case& base, const std::vector<double>& mu_s,
                                           const std::vector<double>& mu_r) {
  std::vector<ReposePair> pairs;
  if (mu_s.empty() && mu_r.empty()) {
    for (const auto& t : table5) pairs.push_back({t.mu_s, t.mu_r, t.angle_deg});
    return pairs;
  }
  const auto ms = mu_s.empty() ? std::vector<double>{base.contacts.pp_static_friction} : mu_s;
  const auto mr = mu_r.empty() ? std::vector<double>{base.contacts.pp_rolling_friction} : mu_r;
  for (double r : mr)
    for (double s : ms) pairs.push_back({s, r, seed_table5_angle(s, r)});
  return pairs;
}

double repose_difference_pct(double angle_deg, double measured_deg) {
  return 100 * (measured_deg - angle_deg) / measured_deg;
}

std::size_t best_repose_run(const std::vector<ReposeSweepRun>& runs, double measured_deg) {
  if (runs.empty()) throw InputError("repose sweep: no runs to choose the best pair from");
  // A pile still moving has no angle of repose: it is the best only when no run came to rest.
  const bool any_at_rest = std::any_of(runs.begin(), runs.end(), [](const ReposeSweepRun& r) { return r.at_rest; });
  std::optional<std::size_t> best;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (any_at_rest && !runs[k].at_rest) continue;
    if (!best || std::abs(runs[k].angle_eq5_deg - measured_deg) < std::abs(runs[*best].angle_eq5_deg - measured_deg))
      best = k;
  }
  return *best;
}

std::string repose_run_tag(double mu_s, double mu_r) { return fmt::format("mu_s_{:.4g}_mu_r_{:.4g}", mu_s, mu_r); }

json saved_run_json(const ReposeSweepRun& r) {
  json row = {{"mu_s", r.mu_s},
              {"mu_r", r.mu_r},
              {"angle_eq5_deg", r.angle_eq5_deg},
              {"angle_fit_deg", r.angle_fit_deg},
              {"at_rest", r.at_rest}};
  if (r.grains) row["grains"] = *r.grains;
  if (r.wall_seconds) row["wall_seconds"] = *r.wall_seconds;
  row["engine"] = r.engine;
  if (r.ranks) row["ranks"] = *r.ranks;
  return row;
}

void write_saved_run(const std::filesystem::path& file, const ReposeSweepRun& run) {
  io::write_file_atomic(file, saved_run_json(run).dump(2) + "\n");
}

ReposeSweepRun read_saved_run(const std::filesystem::path& file, double mu_s, double mu_r, std::string_view engine,
                              std::optional<int> ranks) {
  const std::string name = printable(file.string());
  auto bad = [&](const std::string& why) {
    return InputError(fmt::format("{}: a saved run of this sweep is unreadable ({}): delete it to rerun that pair, or "
                                  "rerun the sweep in a fresh --out folder",
                                  name, why));
  };
  ReposeSweepRun r;
  r.done_before = true;
  try {
    const json row = json::parse(io::read_regular_file(file, saved_run_max_bytes, "saved sweep run"));
    auto number = [&](const char* key) {
      if (!row.at(key).is_number() || !std::isfinite(row.at(key).get<double>()))
        throw bad(fmt::format("'{}' is not a finite number", key));
      return row.at(key).get<double>();
    };
    r.mu_s = number("mu_s");
    r.mu_r = number("mu_r");
    r.angle_eq5_deg = number("angle_eq5_deg");
    r.angle_fit_deg = number("angle_fit_deg");
    if (!row.at("at_rest").is_boolean()) throw bad("'at_rest' is not true or false");
    r.at_rest = row.at("at_rest").get<bool>();
    if (row.contains("grains")) {
      if (!row.at("grains").is_number_unsigned()) throw bad("'grains' is not a count");
      r.grains = row.at("grains").get<std::size_t>();
    }
    if (row.contains("wall_seconds")) r.wall_seconds = number("wall_seconds");
    if (row.contains("engine")) {
      if (!row.at("engine").is_string()) throw bad("'engine' is not a name");
      r.engine = row.at("engine").get<std::string>();
    }
    if (row.contains("ranks")) {
      if (!row.at("ranks").is_number_unsigned() || row.at("ranks").get<std::uint64_t>() < 1 ||
          row.at("ranks").get<std::uint64_t>() > 1u << 20)
        throw bad("'ranks' is not a count of ranks");
      r.ranks = row.at("ranks").get<int>();
    }
  } catch (const json::exception& e) {
    throw bad(e.what());
  }
  if (std::abs(r.mu_s - mu_s) > saved_pair_match || std::abs(r.mu_r - mu_r) > saved_pair_match)
    throw bad(fmt::format("it holds mu_s = {}, mu_r = {}, not the pair of its name", r.mu_s, r.mu_r));
  if (r.engine != engine)
    throw InputError(fmt::format("{}: this pair was run by the engine '{}', this sweep runs '{}': a sweep does not mix "
                                 "two engines' angles; rerun in a fresh --out folder (or with --engine {})",
                                 name, printable(r.engine), engine, printable(r.engine)));
  if (ranks && r.ranks != ranks)
    throw InputError(fmt::format("{}: this pair was run on {} ranks, this sweep runs {}: the rank count alone moves a "
                                 "pile's angle, so a sweep does not mix two; rerun with --ranks {} or in a fresh --out "
                                 "folder",
                                 name, r.ranks ? fmt::format("{}", *r.ranks) : "unrecorded", *ranks,
                                 r.ranks ? fmt::format("{}", *r.ranks) : "N"));
  return r;
}

ReposeSweepResult run_repose_sweep(io::OutputDir& out, const Case& base, const std::vector<ReposePair>& pairs,
                                   const ReposeSweepOptions& options) {
  if (pairs.empty()) throw InputError("repose sweep: no (mu_s, mu_r) pairs to run");
  const std::string_view engine = options.engine ? std::string_view(options.engine->name) : own_engine;
  const std::optional<int> ranks = options.engine ? options.engine->ranks : std::nullopt;
  const auto start = std::chrono::steady_clock::now();
  out.begin_set("sweep.json");
  const auto runs_dir = out.path() / "runs";
  io::make_subfolder(runs_dir);
  ReposeSweepResult res;
  res.case_name = base.name;
  res.resolved_inputs = io::resolved_json(base);
  // Every saved run checked first: a sweep that cannot finish (a damaged run, another engine's)
  // is refused before hours of runs, not after them.
  for (const auto& pr : pairs) {
    const auto saved = runs_dir / (repose_run_tag(pr.mu_s, pr.mu_r) + ".json");
    std::error_code ec;
    if (std::filesystem::exists(saved, ec)) read_saved_run(saved, pr.mu_s, pr.mu_r, engine, ranks);
  }
  double wall_done = 0; // s, of the runs made now
  int ran = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& pr = pairs[k];
    const std::string tag = repose_run_tag(pr.mu_s, pr.mu_r);
    const auto saved = runs_dir / (tag + ".json");
    ReposeSweepStep step;
    step.index = k;
    step.count = pairs.size();
    step.tag = tag;
    ReposeSweepRun run;
    std::error_code ec;
    if (std::filesystem::exists(saved, ec)) { // finished before: not redone
      run = read_saved_run(saved, pr.mu_s, pr.mu_r, engine, ranks);
      step.done_before = true;
      step.angle_eq5_deg = run.angle_eq5_deg;
      if (options.step) options.step(step);
    } else {
      if (ec) throw FileError(fmt::format("{}: cannot look for the saved run: {}", printable(saved.string()), ec.message()));
      const auto run_dir = runs_dir / tag;
      io::make_subfolder(run_dir); // never through a link planted in its place
      const auto progress = options.run_progress ? options.run_progress() : ReposeSweepOptions::RunProgress{};
      if (ran) step.eta_seconds = wall_done / ran * static_cast<double>(pairs.size() - k);
      if (options.step) options.step(step);
      run = options.engine ? options.engine->run(case_for_pair(base, pr), run_dir, progress)
                           : run_own_engine(case_for_pair(base, pr), run_dir, progress);
      run.mu_s = pr.mu_s;
      run.mu_r = pr.mu_r;
      run.engine = std::string(engine);
      ++ran;
      wall_done += run.wall_seconds.value_or(0);
      write_saved_run(saved, run); // saved at once: a killed sweep keeps it
    }
    run.seed_angle_deg = pr.seed_angle_deg;
    res.runs.push_back(run);
  }
  res.best = best_repose_run(res.runs, res.measured_angle_deg);
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

std::string repose_sweep_csv(const ReposeSweepResult& res) {
  std::string csv = "case,mu_s,mu_r,angle_eq5_deg,angle_fit_deg,difference_pct,seed_angle_deg,at_rest,engine\n";
  for (std::size_t k = 0; k < res.runs.size(); ++k) {
    const auto& r = res.runs[k];
    csv += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{},{},{}\n", k + 1, r.mu_s, r.mu_r, r.angle_eq5_deg,
                       r.angle_fit_deg, repose_difference_pct(r.angle_eq5_deg, res.measured_angle_deg),
                       r.seed_angle_deg ? fmt::format("{}", *r.seed_angle_deg) : "", r.at_rest, r.engine);
  }
  return csv;
}

json repose_sweep_json(const ReposeSweepResult& res) {
  json runs = json::array();
  for (const auto& r : res.runs) runs.push_back(run_row(r));
  return json{{"case", res.case_name},
              {"measured_angle_deg", res.measured_angle_deg},
              {"runs", runs},
              {"best", res.runs.empty() ? json(nullptr) : run_row(res.runs.at(res.best))},
              {"resolved_inputs", res.resolved_inputs},
              {"wall_seconds", res.wall_seconds}};
}

void write_repose_sweep(io::OutputDir& out, const ReposeSweepResult& res) {
  io::write_file_atomic(out.path() / "sweep.csv", repose_sweep_csv(res));
  out.commit(repose_sweep_json(res).dump(2) + "\n");
}

} // namespace propdune::calib
