// The comparison of the ROM and the CFD-DEM run (compare/comparison.hpp) on made-up results, no
// run: which output times pair, the differences by hand, the files' rows, and the refusal of two
// runs that share no time.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/compare/comparison.hpp"
#include "propdune/core/error.hpp"

namespace fs = std::filesystem;
using namespace propdune;

namespace {

DuneMetrics metrics(double crest, std::optional<double> build, double placed) {
  DuneMetrics m{};
  m.crest_height = crest;
  m.build_angle_deg = build;
  m.drawdown_angle_deg = 30.0;
  m.unfilled_area = 0.0;
  m.dune_length = 0.1;
  m.placed_mass = placed;
  return m;
}

/// ROM snapshots at 0, 0.05 and 0.1 s (two cells); CFD-DEM samples at 0, 0.0502, 0.1 and 0.2 s.
compare::ComparisonResult made_up() {
  compare::ComparisonResult r;
  r.closure_set = "default";
  r.rom.x = {0.05, 0.15};
  for (double t : {0.0, 0.05, 0.1})
    r.rom.snapshots.push_back({t, 0, {t, t / 2}, {0.0, 0.0}, metrics(0.01 + t, std::nullopt, 2 * t)});
  r.rom.wall_seconds = 0.5;
  r.cfd_dem.x = {0.1};
  for (double t : {0.0, 0.0502, 0.1, 0.2}) {
    cfd::SlotSample s;
    s.t = t;
    s.metrics = metrics(0.02, 20.0, t);
    r.cfd_dem.samples.push_back(s);
    r.cfd_dem.profile_times.push_back(t);
    r.cfd_dem.profiles.push_back({t});
  }
  r.cfd_dem.wall_seconds = 10.0;
  return r;
}

/// Writes r's files with compare::write_comparison into a fresh scratch folder named for `tag`
/// (the made-up case: 0.25 m x 0.05 m); returns the folder.
fs::path write_made_up(const std::string& tag, const compare::ComparisonResult& r) {
  const fs::path dir = fs::temp_directory_path() / ("propdune-test-compare-" + tag + std::to_string(::getpid()));
  fs::remove_all(dir);
  Case c{};
  c.name = "made-up";
  c.slot.length = 0.25;
  c.slot.height = 0.05;
  io::OutputDir out(dir);
  out.begin_set(compare::commit_marker);
  (void)compare::write_comparison(out, c, r); // "" or why there is no compare.svg
  return dir;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

} // namespace

TEST_CASE("compare: a CFD-DEM time pairs with the ROM snapshot within half a millisecond", "[compare]") {
  const auto r = made_up();
  CHECK(compare::rom_snapshot_at(r.rom, 0.05) == 1u);
  CHECK(compare::rom_snapshot_at(r.rom, 0.0504) == 1u);
  CHECK_FALSE(compare::rom_snapshot_at(r.rom, 0.0506));
  CHECK_FALSE(compare::rom_snapshot_at(r.rom, 0.2));
  // t = 0 is no comparison (no bed yet), 0.2 s has no ROM snapshot: two common times.
  const auto common = compare::common_times(r.rom, r.cfd_dem);
  REQUIRE(common.size() == 2);
  CHECK(common[0].t == 0.0502);
  CHECK(common[0].rom_snapshot == 1);
  CHECK(common[0].cfd_dem_sample == 1);
  CHECK(common[1].t == 0.1);
  CHECK(common[1].rom_snapshot == 2);
  CHECK(common[1].cfd_dem_sample == 2);
}

TEST_CASE("compare: the six metrics and their differences by hand", "[compare]") {
  const auto common = compare::common_times(made_up().rom, made_up().cfd_dem);
  REQUIRE(common.size() == 2);
  const auto& m = common[1].metrics; // t = 0.1 s: ROM crest 0.11 m, placed 0.2 kg; CFD-DEM 0.02 m, 0.1 kg
  REQUIRE(m.size() == 6);
  CHECK(m[0].name == "crest_height_m");
  CHECK(*m[0].abs_diff == Approx(0.09));
  CHECK(*m[0].rel_diff == Approx(0.09 / 0.02));
  // The ROM has no build face: no difference.
  CHECK(m[1].name == "build_angle_deg");
  CHECK_FALSE(m[1].rom);
  CHECK(*m[1].cfd_dem == 20.0);
  CHECK_FALSE(m[1].abs_diff);
  CHECK_FALSE(m[1].rel_diff);
  // Both 30 deg: zero difference; both unfilled areas 0: a difference but no relative one.
  CHECK(m[2].name == "drawdown_angle_deg");
  CHECK(*m[2].abs_diff == 0.0);
  CHECK(*m[2].rel_diff == 0.0);
  CHECK(m[3].name == "unfilled_area_m2");
  CHECK(*m[3].abs_diff == 0.0);
  CHECK_FALSE(m[3].rel_diff);
  CHECK(m[4].name == "dune_length_m");
  CHECK(m[5].name == "placed_mass_kg");
  CHECK(*m[5].abs_diff == Approx(0.1));
  CHECK(*m[5].rel_diff == Approx(1.0));
}

TEST_CASE("compare: the files hold one row per common time and metric", "[compare]") {
  auto r = made_up();
  r.common = compare::common_times(r.rom, r.cfd_dem);
  CHECK(r.time_ratio() == Approx(20.0));
  const fs::path dir = write_made_up("", r);
  const std::string csv = read(dir / "compare.csv");
  CHECK(csv.rfind("t_s,metric,rom,cfd_dem,abs_diff,rel_diff,cfd_dem_sd,cfd_dem_runs\n"
                  "0.0502,crest_height_m,0.06,0.02,0.04,2,,1\n"
                  "0.0502,build_angle_deg,,20,,,,1\n",
                  0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 1 + 2 * 6);
  const auto j = nlohmann::json::parse(read(dir / "compare.json"));
  CHECK(j.at("case") == "made-up");
  CHECK(j.at("closure_set") == "default");
  REQUIRE(j.at("metrics").size() == 12);
  CHECK(j.at("metrics")[1].at("rom").is_null());
  CHECK(j.at("metrics")[1].at("abs_diff").is_null());
  // Both plotted times: the ROM's two cells and the CFD-DEM's one bin each.
  const std::string dat = read(dir / "compare_profiles.dat");
  CHECK(dat.find("# t = 0.0502 s: x_m h_rom_m (ROM cells)\n0.05 0.05\n0.15 0.025\n\n\n") != std::string::npos);
  CHECK(dat.find("# t = 0.1 s: x_m h_cfd_dem_m (bins)\n0.1 0.1\n") != std::string::npos);
  CHECK(read(dir / "compare.gp").find("array T[2] = [0.0502,0.1]") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("compare: an ensemble's CFD-DEM side is the mean of the runs that define a metric", "[compare]") {
  auto r = made_up(); // crest 0.02 m, build 20 deg, drawdown 30 deg at every sample
  auto member = [&](double crest, std::optional<double> build, bool late_start) {
    cfd::SlotRunResult m = r.cfd_dem;
    for (auto& s : m.samples) {
      s.metrics.crest_height = crest;
      s.metrics.build_angle_deg = build;
    }
    if (late_start) m.samples.erase(m.samples.begin() + 1); // no sample at 0.0502 s
    return m;
  };
  r.members = {member(0.03, 26.0, false), member(0.04, std::nullopt, false), member(0.10, 50.0, true)};
  r.seeds = {1, 2, 3, 4};
  r.common = compare::common_times(r.rom, r.cfd_dem, r.members);
  REQUIRE(r.common.size() == 2);
  const auto& m = r.common[1].metrics; // t = 0.1 s: ROM crest 0.11 m
  // crest: 0.02, 0.03, 0.04, 0.10: mean 0.0475, sd by hand
  const double mean = 0.0475;
  const double sd = std::sqrt((std::pow(0.02 - mean, 2) + std::pow(0.03 - mean, 2) + std::pow(0.04 - mean, 2) +
                               std::pow(0.10 - mean, 2)) / 3);
  CHECK(m[0].cfd_dem_runs == 4);
  CHECK(*m[0].cfd_dem == Approx(mean));
  CHECK(*m[0].cfd_dem_sd == Approx(sd));
  CHECK(*m[0].abs_diff == Approx(0.11 - mean)); // the ROM against the mean
  CHECK(*m[0].rel_diff == Approx((0.11 - mean) / mean));
  // build: three runs define it (20, 26, 50); the ROM does not: no difference
  CHECK(m[1].cfd_dem_runs == 3);
  CHECK(*m[1].cfd_dem == Approx(32.0));
  CHECK(*m[1].cfd_dem_sd == Approx(std::sqrt((144.0 + 36.0 + 324.0) / 2)));
  CHECK_FALSE(m[1].abs_diff);
  // all four agree on the drawdown: sd 0
  CHECK(*m[2].cfd_dem_sd == 0.0);
  // at 0.0502 s the late member has no sample: three runs, and only two define the build angle
  const auto& early = r.common[0].metrics;
  CHECK(early[0].cfd_dem_runs == 3);
  CHECK(*early[0].cfd_dem == Approx(0.03));
  CHECK(early[1].cfd_dem_runs == 2);
  CHECK(*early[1].cfd_dem == Approx(23.0));
  // one run: no standard deviation
  const auto single = compare::common_times(r.rom, r.cfd_dem);
  CHECK(single[1].metrics[0].cfd_dem_runs == 1);
  CHECK_FALSE(single[1].metrics[0].cfd_dem_sd);
  // the files carry the mean, the sd and the count, and the seeds
  const fs::path dir = write_made_up("ensemble-", r);
  const std::string csv = read(dir / "compare.csv");
  CHECK(csv.find(fmt::format("\n0.1,crest_height_m,0.11,0.0475,0.0625,{:.6g},{:.6g},4\n", (0.11 - mean) / mean, sd)) !=
        std::string::npos);
  const auto j = nlohmann::json::parse(read(dir / "compare.json"));
  CHECK(j.at("cfd_dem_seeds") == nlohmann::json({1, 2, 3, 4}));
  CHECK(j.at("metrics")[6].at("cfd_dem_runs") == 4);
  CHECK(j.at("metrics")[6].at("cfd_dem_sd").get<double>() == Approx(sd));
  CHECK(j.at("cfd_dem_ensemble_wall_seconds").get<double>() == Approx(40.0));
  CHECK(j.at("cfd_dem_read_back") == false); // run here, not read back by --resume
  CHECK(j.at("cfd_dem_members_read_back").size() == r.member_reused.size());
  fs::remove_all(dir);
}

TEST_CASE("compare: the ensemble's seeds follow the case's, and a bad --seeds names the option", "[compare][errors]") {
  Case c{};
  c.dem.seed = 7;
  CHECK(compare::ensemble_seeds(c, 1) == std::vector<long>{7});
  CHECK(compare::ensemble_seeds(c, 3) == std::vector<long>{7, 8, 9});
  auto message = [&](int n) {
    try {
      (void)compare::ensemble_seeds(c, n);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message(0).find("--seeds = 0") != std::string::npos);
  CHECK(message(0).find("1 .. 50") != std::string::npos);
  CHECK(message(51).find("--seeds = 51") != std::string::npos);
  c.dem.seed = 1999999999;
  CHECK(compare::ensemble_seeds(c, 2).back() == DemSettings::max_seed); // the key's largest value, still allowed
  c.dem.seed = DemSettings::max_seed;
  CHECK(message(2).find("2000000001") != std::string::npos); // the last seed, past the key's 2e9
  CHECK(message(2).find("--seeds = 2") != std::string::npos);
}

TEST_CASE("compare: two runs with no output time in common write nothing", "[compare][errors]") {
  auto r = made_up();
  r.rom.snapshots.resize(1); // only t = 0
  r.common = compare::common_times(r.rom, r.cfd_dem);
  CHECK(r.common.empty());
  const fs::path dir = fs::temp_directory_path() / ("propdune-test-compare-none-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    io::OutputDir out(dir);
    CHECK_THROWS_AS(compare::write_comparison(out, Case{}, r), SolverError);
  }
  CHECK_FALSE(fs::exists(dir / "compare.csv"));
  CHECK_FALSE(fs::exists(dir / "compare.json"));
  fs::remove_all(dir);
}
