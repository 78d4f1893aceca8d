// The seed's Table 5 sweep (calib/repose_sweep.hpp): its table equals the seed's CSV, the
// difference keeps the seed's sign, the best pair is the closest angle, a damaged saved run is
// refused by name, and a killed sweep resumes without redoing a finished run.
#include "propdune/calib/repose_sweep.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "test_helpers.hpp"

using namespace propdune;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / fmt::format("propdune-test-sweep-{}-{}", ::getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

calib::ReposeSweepRun finished_run(double mu_s, double mu_r, double angle) {
  calib::ReposeSweepRun r;
  r.mu_s = mu_s;
  r.mu_r = mu_r;
  r.angle_eq5_deg = angle;
  r.angle_fit_deg = angle - 1.5;
  r.at_rest = true;
  r.grains = 244;
  r.wall_seconds = 2.5;
  return r;
}

/// The collapse test of tests/test_calib_experiments.cpp, small enough for a unit test.
Case small_collapse() {
  return io::read_case_string(R"(
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[contacts]
medium = "air"
pp_static_friction = 0.6
pp_rolling_friction = 0.05
[repose]
column_height = "5 mm"
column_width = "5 mm"
cell_depth = "3 mm"
cell_length = "20 mm"
settle_time = "0.06 s"
max_time = "0.2 s"
[dem]
young_modulus = "5e6 Pa"
vtk = false
)",
                              "small-collapse.toml", io::CaseUse::dem);
}
} // namespace

TEST_CASE("repose sweep: the Table 5 in calib is the seed's CSV, its differences of the seed's sign",
          "[calib][repose_sweep][paper]") {
  const auto rows = propdune::testing::seed_table_rows("table5_repose_sweep.csv");
  for (const auto& r : rows) REQUIRE(r.size() == 5);
  const auto table = calib::seed_table5();
  REQUIRE(rows.size() == table.size());
  REQUIRE(table.size() == 12);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    INFO("Table 5 case " << rows[k][0]);
    CHECK(rows[k][0] == static_cast<double>(k + 1));
    CHECK(table[k].mu_s == rows[k][1]);
    CHECK(table[k].mu_r == rows[k][2]);
    CHECK(table[k].angle_deg == rows[k][3]);
    // The seed's column "difference", (measured - simulated) / measured in percent, to its last
    // digit, when measured is 24.228 deg: the seed computed it with the lab angle it prints as 24.22.
    CHECK(calib::repose_difference_pct(table[k].angle_deg, 24.228) == Approx(rows[k][4]).margin(1e-6));
    CHECK(calib::repose_difference_pct(table[k].angle_deg) == Approx(rows[k][4]).margin(0.05));
  }
  // The seed's calibration: 0.6 / 0.05, the only pair above the measured angle.
  const auto best = calib::seed_table5_best();
  CHECK(best.mu_s == 0.6);
  CHECK(best.mu_r == 0.05);
  CHECK(best.angle_deg == 24.39);
  CHECK(calib::repose_difference_pct(best.angle_deg) < 0);
}

TEST_CASE("repose sweep: the difference is positive for a flatter pile, negative for a steeper one",
          "[calib][repose_sweep]") {
  CHECK(calib::repose_difference_pct(20.0) > 0);
  CHECK(calib::repose_difference_pct(30.0) < 0);
  CHECK(calib::repose_difference_pct(calib::seed_measured_repose_angle_deg) == 0.0);
  CHECK(calib::repose_difference_pct(15.0, 30.0) == Approx(50.0));
}

TEST_CASE("repose sweep: the best pair is the angle closest to the measured one, either side",
          "[calib][repose_sweep]") {
  using calib::best_repose_run;
  const std::vector<calib::ReposeSweepRun> runs{finished_run(0.6, 0.005, 17.0), finished_run(0.6, 0.05, 25.0),
                                                finished_run(0.3, 0.05, 23.6), finished_run(0.4, 0.05, 23.0)};
  // |25.0 - 24.22| = 0.78 > |23.6 - 24.22| = 0.62: the closest, not the first above nor the largest.
  CHECK(best_repose_run(runs) == 2);
  CHECK(best_repose_run(runs, 26.0) == 1);
  CHECK(best_repose_run(runs, 10.0) == 0);
  // Equally close: the first one.
  CHECK(best_repose_run({finished_run(0.6, 0.05, 23.0), finished_run(0.5, 0.05, 25.0)}, 24.0) == 0);
  // A pile still moving is passed over while another came to rest, and chosen only when none did.
  auto moving = finished_run(0.3, 0.05, 24.2);
  moving.at_rest = false;
  CHECK(best_repose_run({finished_run(0.6, 0.05, 23.0), moving, finished_run(0.5, 0.05, 26.0)}) == 0);
  CHECK(best_repose_run({moving}) == 0);
  const auto msg = testing::error_message<InputError>([] { best_repose_run({}); });
  CHECK_THAT(msg, Catch::Contains("no runs"));
}

TEST_CASE("repose sweep: the pairs are Table 5's, or the grid with mu_r outer", "[calib][repose_sweep]") {
  const Case base = small_collapse();
  const auto all = calib::repose_sweep_pairs(base, {}, {});
  REQUIRE(all.size() == 12);
  for (std::size_t k = 0; k < all.size(); ++k) {
    CHECK(all[k].mu_s == calib::seed_table5()[k].mu_s);
    REQUIRE(all[k].seed_angle_deg);
    CHECK(*all[k].seed_angle_deg == calib::seed_table5()[k].angle_deg);
  }
  const auto grid = calib::repose_sweep_pairs(base, {0.6, 0.45}, {0.05, 0.005});
  REQUIRE(grid.size() == 4);
  CHECK((grid[0].mu_s == 0.6 && grid[0].mu_r == 0.05 && grid[1].mu_s == 0.45 && grid[1].mu_r == 0.05));
  CHECK((grid[2].mu_s == 0.6 && grid[2].mu_r == 0.005));
  REQUIRE(grid[0].seed_angle_deg);
  CHECK(*grid[0].seed_angle_deg == 24.39);
  CHECK(!grid[1].seed_angle_deg); // 0.45 is not a Table 5 value
  REQUIRE(grid[2].seed_angle_deg);
  CHECK(*grid[2].seed_angle_deg == 17.05);
  // An empty grid stands for the case's own value.
  const auto only_s = calib::repose_sweep_pairs(base, {0.3}, {});
  REQUIRE(only_s.size() == 1);
  CHECK(only_s[0].mu_r == base.contacts.pp_rolling_friction);
  REQUIRE(only_s[0].seed_angle_deg);
  CHECK(*only_s[0].seed_angle_deg == 23.11);
  CHECK(calib::repose_run_tag(0.6, 0.05) == "mu_s_0.6_mu_r_0.05");
}

TEST_CASE("repose sweep: a saved run reads back as written, and a damaged one is refused by name",
          "[calib][repose_sweep]") {
  const auto dir = scratch("saved");
  const auto file = dir / "mu_s_0.6_mu_r_0.05.json";
  const auto run = finished_run(0.6, 0.05, 21.94);
  calib::write_saved_run(file, run);
  const auto back = calib::read_saved_run(file, 0.6, 0.05);
  CHECK(back.done_before);
  CHECK(back.mu_s == run.mu_s);
  CHECK(back.mu_r == run.mu_r);
  CHECK(back.angle_eq5_deg == run.angle_eq5_deg);
  CHECK(back.angle_fit_deg == run.angle_fit_deg);
  CHECK(back.at_rest == run.at_rest);
  CHECK(back.grains == run.grains);
  CHECK(back.wall_seconds == run.wall_seconds);

  const std::string good = calib::saved_run_json(run).dump();
  auto without = [&](const std::string& key) {
    auto j = calib::saved_run_json(run);
    j.erase(key);
    return j.dump();
  };
  auto with = [&](const std::string& key, const nlohmann::json& v) {
    auto j = calib::saved_run_json(run);
    j[key] = v;
    return j.dump();
  };
  struct Damage {
    std::string text, why;
  };
  const std::vector<Damage> damages{
      {good.substr(0, good.size() / 2), "parse"},
      {"", "parse"},
      {without("angle_eq5_deg"), "angle_eq5_deg"},
      {with("angle_fit_deg", "steep"), "'angle_fit_deg' is not a finite number"},
      {with("mu_s", nullptr), "'mu_s' is not a finite number"},
      {with("at_rest", 1), "'at_rest' is not true or false"},
      {with("grains", -3), "'grains' is not a count"},
      {with("mu_r", 0.005), "not the pair of its name"},
      {with("engine", 2), "'engine' is not a name"},
      {with("ranks", 0), "'ranks' is not a count of ranks"},
      {with("ranks", 2.5), "'ranks' is not a count of ranks"},
  };
  for (const auto& d : damages) {
    INFO("saved run: " << d.text);
    write_text(file, d.text);
    const auto msg = testing::error_message<InputError>([&] { calib::read_saved_run(file, 0.6, 0.05); });
    CHECK_THAT(msg, Catch::Contains(file.string()));
    CHECK_THAT(msg, Catch::Contains(d.why));
    CHECK_THAT(msg, Catch::Contains("delete it"));
  }
  fs::remove_all(dir);
}

TEST_CASE("repose sweep: a finished run is saved at once and a resumed sweep does not redo it",
          "[calib][repose_sweep][repose]") {
  const auto dir = scratch("resume");
  const Case base = small_collapse();
  const std::vector<calib::ReposePair> pairs{{0.6, 0.05, 24.39}, {0.45, 0.05, std::nullopt}};
  struct Killed {};
  std::vector<calib::ReposeSweepStep> steps;
  {
    // Killed as the second pair starts: the first run is on disk already.
    io::OutputDir out(dir);
    calib::ReposeSweepOptions opt;
    opt.step = [&](const calib::ReposeSweepStep& s) {
      steps.push_back(s);
      if (s.index == 1) throw Killed{};
    };
    CHECK_THROWS_AS(calib::run_repose_sweep(out, base, pairs, opt), Killed);
  }
  REQUIRE(steps.size() == 2);
  CHECK(!steps[0].done_before);
  CHECK(!steps[0].eta_seconds); // nothing run yet to estimate from
  CHECK(steps[1].eta_seconds);
  CHECK(!fs::exists(dir / "sweep.json")); // the set is unfinished
  const auto first_file = dir / "runs" / "mu_s_0.6_mu_r_0.05.json";
  REQUIRE(fs::exists(first_file));
  const auto first = calib::read_saved_run(first_file, 0.6, 0.05);
  CHECK(first.grains.value_or(0) > 200);
  CHECK(first.angle_eq5_deg > 0);

  // The second pair finished elsewhere (so this test runs the DEM once): the resumed sweep only
  // reads both, runs nothing and writes the set.
  calib::write_saved_run(dir / "runs" / "mu_s_0.45_mu_r_0.05.json", finished_run(0.45, 0.05, 23.9));
  fs::remove_all(dir / "runs" / "mu_s_0.45_mu_r_0.05"); // a run would make its folder again
  steps.clear();
  io::OutputDir out(dir);
  calib::ReposeSweepOptions opt;
  opt.step = [&](const calib::ReposeSweepStep& s) { steps.push_back(s); };
  opt.run_progress = [] {
    FAIL_CHECK("a finished run was run again");
    return calib::ReposeSweepOptions::RunProgress{};
  };
  const auto res = calib::run_repose_sweep(out, base, pairs, opt);
  REQUIRE(steps.size() == 2);
  CHECK((steps[0].done_before && steps[1].done_before));
  CHECK(steps[0].angle_eq5_deg == first.angle_eq5_deg);
  CHECK(!fs::exists(dir / "runs" / "mu_s_0.45_mu_r_0.05"));
  REQUIRE(res.runs.size() == 2);
  CHECK(res.runs[0].angle_eq5_deg == first.angle_eq5_deg);
  CHECK(res.runs[0].seed_angle_deg == 24.39);
  CHECK(!res.runs[1].seed_angle_deg);
  CHECK(res.best == calib::best_repose_run(res.runs));
  calib::write_repose_sweep(out, res);
  REQUIRE(fs::exists(dir / "sweep.json"));
  const auto j = nlohmann::json::parse(std::ifstream(dir / "sweep.json"));
  CHECK(j.at("runs").size() == 2);
  CHECK(j.at("runs").at(1).at("paper_angle_deg").is_null());
  CHECK(j.at("best") == j.at("runs").at(res.best));
  CHECK(j.at("measured_angle_deg") == 24.22);
  std::ifstream csv(dir / "sweep.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  CHECK(header == "case,mu_s,mu_r,angle_eq5_deg,angle_fit_deg,difference_pct,seed_angle_deg,at_rest,engine");
  CHECK_THAT(row, Catch::StartsWith("1,0.6,0.05,"));
  CHECK_THAT(row, Catch::EndsWith(first.at_rest ? ",24.39,true,propdune" : ",24.39,false,propdune"));
  fs::remove_all(dir);
}

TEST_CASE("repose sweep: another engine runs the pairs, each saved with its name and ranks, and a sweep never reuses "
          "another engine's run",
          "[calib][repose_sweep]") {
  const auto dir = scratch("engine");
  const Case base = small_collapse();
  const std::vector<calib::ReposePair> pairs{{0.6, 0.05, 24.39}, {0.3, 0.005, 15.64}};
  std::vector<std::pair<double, double>> ran; // the pp frictions each run was given
  std::vector<fs::path> folders;
  calib::ReposeSweepOptions opt;
  opt.engine = calib::ReposeSweepEngine{
      "stand-in", 3, [&](const Case& c, const fs::path& folder, const calib::ReposeSweepEngine::RunProgress&) {
        ran.emplace_back(c.contacts.pp_static_friction, c.contacts.pp_rolling_friction);
        folders.push_back(folder);
        calib::ReposeSweepRun r;
        r.angle_eq5_deg = 10 + 20 * c.contacts.pp_rolling_friction; // a stand-in that tells the pairs apart
        r.angle_fit_deg = r.angle_eq5_deg + 0.5;
        r.at_rest = true;
        r.grains = 7;
        r.wall_seconds = 0.25;
        r.ranks = 3;
        return r;
      }};
  {
    io::OutputDir out(dir);
    const auto res = calib::run_repose_sweep(out, base, pairs, opt);
    REQUIRE(ran.size() == 2);
    CHECK(ran[0] == std::pair(0.6, 0.05));
    CHECK(ran[1] == std::pair(0.3, 0.005));
    CHECK(folders[0] == dir / "runs" / "mu_s_0.6_mu_r_0.05");
    CHECK(fs::is_directory(folders[1]));
    REQUIRE(res.runs.size() == 2);
    CHECK(res.runs[0].engine == "stand-in");
    CHECK(res.runs[0].angle_eq5_deg == 11);
    CHECK(res.runs[1].seed_angle_deg == 15.64);
  }
  const auto saved = calib::read_saved_run(dir / "runs" / "mu_s_0.3_mu_r_0.005.json", 0.3, 0.005, "stand-in");
  CHECK(saved.engine == "stand-in");
  CHECK(saved.ranks == 3);
  CHECK(saved.angle_eq5_deg == 10.1);
  CHECK(saved.grains == 7u);

  // Resumed with the same engine: nothing rerun. With propdune's: refused, naming both engines.
  ran.clear();
  {
    io::OutputDir out(dir);
    const auto res = calib::run_repose_sweep(out, base, pairs, opt);
    CHECK(ran.empty());
    CHECK(res.runs[1].done_before);
  }
  io::OutputDir out(dir);
  const auto msg = testing::error_message<InputError>([&] { calib::run_repose_sweep(out, base, pairs); });
  CHECK_THAT(msg, Catch::Contains("mu_s_0.6_mu_r_0.05.json"));
  CHECK_THAT(msg, Catch::Contains("'stand-in', this sweep runs 'propdune'"));
  // The same engine on other ranks: refused (the count alone moves a pile's angle).
  auto other_ranks = opt;
  other_ranks.engine->ranks = 2;
  const auto ranks_msg = testing::error_message<InputError>([&] { calib::run_repose_sweep(out, base, pairs, other_ranks); });
  CHECK_THAT(ranks_msg, Catch::Contains("run on 3 ranks, this sweep runs 2"));
  CHECK(ran.empty());

  // Every saved run is checked before any pair runs: a damaged run of the second pair stops the
  // sweep before the first pair's run.
  fs::remove(dir / "runs" / "mu_s_0.6_mu_r_0.05.json");
  write_text(dir / "runs" / "mu_s_0.3_mu_r_0.005.json", "{");
  const auto damaged = testing::error_message<InputError>([&] { calib::run_repose_sweep(out, base, pairs, opt); });
  CHECK_THAT(damaged, Catch::Contains("mu_s_0.3_mu_r_0.005.json"));
  CHECK(ran.empty());
  fs::remove_all(dir);
}
