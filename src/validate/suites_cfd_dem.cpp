// The validate suites of the slot CFD-DEM, alone and against the ROM (suite_builders.hpp).
#include "suite_builders.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "propdune/calib/closure_matrix.hpp"
#include "propdune/cfd/slot_run.hpp"
#include "propdune/compare/comparison.hpp"
#include "propdune/io/case_file.hpp"

namespace propdune::validate::detail {
namespace fs = std::filesystem;
using units::Dim;

// ----------------------------------------------------------------------------------------------
// seed-slot-cfd-dem

constexpr const char* slot_cases[] = {"case1", "case2", "case3", "case1-rough", "case1-polydisperse"};

static std::string ident(std::string s) {
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

Suite slot_cfd_dem() {
  Suite s{"seed-slot-cfd-dem", "The CFD-DEM slot: seed Table 8 cases, rough faces, polydisperse (vertical well)", {},
          {}};
  for (const char* k : slot_cases) {
    const std::string n = ident(k);
    s.quantities.push_back({"mass_residual_" + n, Dim::dimensionless,
                            "|inserted - in slot - flowed out| / inserted, by mass, " + std::string(k)});
    s.quantities.push_back({"leaked_" + n, Dim::dimensionless, "grains lost through a wall, " + std::string(k)});
    s.quantities.push_back({"growth_" + n, Dim::length, "crest at the end less the crest at mid-run, " + std::string(k)});
    s.quantities.push_back({"roof_margin_" + n, Dim::length, "slot height less the crest at the end, " + std::string(k)});
    s.quantities.push_back({"crest_late_" + n, Dim::length,
                            "crest, mean over the last 20 % of the run, " + std::string(k), true});
    s.quantities.push_back({"out_mass_" + n, Dim::mass, "proppant flowed out of the slot, " + std::string(k), true});
  }
  for (const char* k : {"case2", "case3", "case1_rough", "case1_polydisperse"})
    s.quantities.push_back({fmt::format("crest_late_{}_over_case1", k), Dim::dimensionless,
                            fmt::format("late crest of {} over that of case 1", k), true});
  s.quantities.push_back({"out_mass_case1_minus_case3", Dim::mass, "proppant out, case 1 less case 3", true});
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    std::map<std::string, double> late, out_mass;
    Figure fig{"slot-cfd-dem-profiles", "CFD-DEM bed profiles at the end of the run", "x (m)", "h (mm)", {}};
    for (const char* k : slot_cases) {
      const std::string file = fmt::format("cfd-dem/{}.toml", k), n = ident(k);
      const Case c = ctx.full ? io::read_case(ctx.validation_dir / file, io::CaseUse::dem)
                              : calib::read_case_with_overrides(ctx.validation_dir / file, {{"cfd.end_time", "\"0.5 s\""}});
      say(ctx, "CFD-DEM " + file);
      const auto r = cfd::run_slot(c);
      out.case_files.push_back(file);
      const auto& last = r.samples.back();
      const double inserted = last.inserted_mass;
      // Nothing inserted is no evidence of conservation: no value, so the row fails.
      out.values["mass_residual_" + n] = inserted > 0 ? std::abs(inserted - last.slot_mass - last.out_mass) / inserted
                                                      : std::nan("");
      out.values["leaked_" + n] = static_cast<double>(last.leaked);
      out.values["growth_" + n] = last.metrics.crest_height - r.samples[r.samples.size() / 2].metrics.crest_height;
      out.values["roof_margin_" + n] = c.slot.height - last.metrics.crest_height;
      double sum = 0;
      int count = 0;
      for (const auto& q : r.samples)
        if (q.t >= 0.8 * last.t - 1e-9) {
          sum += q.metrics.crest_height;
          ++count;
        }
      late[n] = sum / std::max(count, 1);
      out_mass[n] = last.out_mass;
      if (ctx.full) {
        out.values["crest_late_" + n] = late[n];
        out.values["out_mass_" + n] = last.out_mass;
      }
      if (!r.profiles.empty() && fig.curves.size() < 5)
        fig.curves.push_back({k, r.x, scaled(r.profiles.back(), 1e3), false});
    }
    if (ctx.full) {
      for (const char* k : {"case2", "case3", "case1_rough", "case1_polydisperse"})
        if (late["case1"] > 0) out.values[fmt::format("crest_late_{}_over_case1", k)] = late[k] / late["case1"];
      out.values["out_mass_case1_minus_case3"] = out_mass["case1"] - out_mass["case3"];
      out.notes.push_back("each case over the seed's 2 s");
    } else {
      out.notes.push_back("quick: each case to 0.5 s (the mass balance and the growth; the trends need --full)");
    }
    out.figures.push_back(std::move(fig));
    return out;
  };
  return s;
}

// ----------------------------------------------------------------------------------------------
// rom-vs-cfd-dem

constexpr const char* compared_metrics[] = {"crest_height_m", "build_angle_deg", "drawdown_angle_deg",
                                            "unfilled_area_m2", "dune_length_m", "placed_mass_kg"};

Suite rom_vs_cfd_dem() {
  Suite s{"rom-vs-cfd-dem", "The ROM against propdune's CFD-DEM on the same case file (compare), both wells", {}, {}};
  for (const char* well : {"vertical", "horizontal"})
    for (const char* m : compared_metrics)
      s.quantities.push_back({fmt::format("{}_{}_rom_over_cfd_dem", well, m), Dim::dimensionless,
                              fmt::format("{} of the ROM over that of the CFD-DEM at the run's last common time, {} "
                                          "well",
                                          m, well),
                              true});
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    if (!ctx.full) {
      out.notes.push_back("quick: not run (two coupled runs of 2 s, about 5 minutes: --full)");
      return out;
    }
    for (const char* well : {"vertical", "horizontal"}) {
      const std::string file = fmt::format("cfd-dem/{}.toml", well);
      say(ctx, "compare " + file);
      const Case c = io::read_case(ctx.validation_dir / file, io::CaseUse::dem);
      io::OutputDir dir(ctx.work_dir / well, "validate work folder");
      compare::ComparisonFolders folders(dir);
      const auto r = compare::run_comparison(c, folders);
      (void)compare::write_comparison(dir, c, r);
      out.case_files.push_back(file);
      out.closure_set = r.closure_set;
      if (r.common.empty()) continue;
      for (const auto& m : r.common.back().metrics)
        if (m.rom && m.cfd_dem && *m.cfd_dem != 0)
          out.values[fmt::format("{}_{}_rom_over_cfd_dem", well, m.name)] = *m.rom / *m.cfd_dem;
      const auto& last = r.common.back();
      out.figures.push_back({std::string(well) + "-profiles",
                             fmt::format("ROM and CFD-DEM bank profiles at t = {:g} s, {} well", last.t, well), "x (m)",
                             "h (mm)",
                             {{"CFD-DEM", r.cfd_dem.x, scaled(r.cfd_dem.profiles.at(last.cfd_dem_sample), 1e3), true},
                              {"ROM", r.rom.x, scaled(r.rom.snapshots.at(last.rom_snapshot).h, 1e3), false}}});
      out.notes.push_back(fmt::format("{} well: CFD-DEM {:.0f} s against ROM {:.2f} s of wall time", well,
                                      r.cfd_dem.wall_seconds, r.rom.wall_seconds));
    }
    return out;
  };
  return s;
}

} // namespace propdune::validate::detail
