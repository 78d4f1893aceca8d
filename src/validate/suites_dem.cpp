// The validate suites of the DEM calibration tests (suite_builders.hpp).
#include "suite_builders.hpp"

#include <cmath>

#include <fmt/format.h>

#include "propdune/calib/closure_matrix.hpp"
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/repose_sweep.hpp"
#include "propdune/io/case_file.hpp"

namespace propdune::validate::detail {
namespace fs = std::filesystem;
using units::Dim;

// ----------------------------------------------------------------------------------------------
// seed-calibration-dem

Suite calibration_dem() {
  Suite s{"seed-calibration-dem", "The seed's virtual lab tests, proppant on plexiglass in air (section 2.1, Table 1)",
          {}, {}};
  s.quantities = {
      {"tilt_mu_s", Dim::dimensionless, "static friction from the tilt test, tan of the sliding onset"},
      {"tilt_onset_angle", Dim::angle, "the tilt at which the glued grains start to slide"},
      {"roll_mu_r_torque_balance", Dim::dimensionless, "rolling friction from the plate test, torque balance"},
      {"roll_mu_r_seed_eq1", Dim::dimensionless, "rolling friction from the plate test, the seed's Eq. 1 as printed"},
      {"bounce_e", Dim::dimensionless, "restitution from the 45 deg bounce test, Eqs 2-4"},
  };
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    const std::string file = "../examples/dem/calibration-plexiglass.toml";
    const Case c = io::read_case(ctx.validation_dir / file, io::CaseUse::dem);
    out.case_files.push_back(file);
    say(ctx, "DEM tilt test");
    const auto t = calib::run_tilt(c);
    out.values["tilt_mu_s"] = t.mu_s_measured;
    out.values["tilt_onset_angle"] = t.onset_angle;
    say(ctx, "DEM roll test");
    const auto r = calib::run_roll(c);
    out.values["roll_mu_r_torque_balance"] = r.mu_r_torque_balance;
    out.values["roll_mu_r_seed_eq1"] = r.mu_r_eq1;
    say(ctx, "DEM bounce test");
    const auto b = calib::run_bounce(c);
    out.values["bounce_e"] = b.e_measured;
    return out;
  };
  return s;
}

// ----------------------------------------------------------------------------------------------
// seed-table5-repose

static std::string pair_tag(double mu_s, double mu_r) { return fmt::format("mu_s_{:g}_mu_r_{:g}", mu_s, mu_r); }

Suite table5_repose() {
  Suite s{"seed-table5-repose", "The collapse test of seed Table 5: angle of repose against the pp frictions", {}, {}};
  s.quantities = {
      {"rise_with_mu_r", Dim::angle, "Eq. 5 angle at (0.6, 0.05) less that at (0.6, 0.005): the rise with mu_r"},
      {"mu_r_effect_over_mu_s_effect", Dim::angle,
       "the rise with mu_r less |angle(0.6, 0.05) - angle(0.3, 0.05)|: positive when mu_r matters more than mu_s"},
  };
  for (const auto& row : calib::seed_table5()) {
    const std::string tag = pair_tag(row.mu_s, row.mu_r);
    s.quantities.push_back({"angle_eq5_" + tag, Dim::angle, "Eq. 5 angle, 20 mm column, pair " + tag, true});
    s.quantities.push_back({"angle_fit_" + tag, Dim::angle, "surface-fit angle, 20 mm column, pair " + tag, true});
  }
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    const std::string file = "dem/repose-table5.toml";
    out.case_files.push_back(file);
    std::vector<calib::ReposePair> pairs;
    Case base;
    if (ctx.full) {
      base = io::read_case(ctx.validation_dir / file, io::CaseUse::dem);
      pairs = calib::repose_sweep_pairs(base, {}, {});
      out.notes.push_back("the 12 pairs of Table 5 in the case's 20 mm column");
    } else {
      // The bounded form is the same case file with its scope changed (calib's matrix overrides).
      base = calib::read_case_with_overrides(ctx.validation_dir / file, {{"repose.column_height", "\"0.01 m\""},
                                                                        {"repose.column_width", "\"0.01 m\""},
                                                                        {"repose.cell_length", "\"0.04 m\""}});
      for (auto [ms, mr] : {std::pair{0.6, 0.005}, {0.6, 0.05}, {0.3, 0.05}})
        pairs.push_back({ms, mr, calib::seed_table5_angle(ms, mr)});
      out.notes.push_back("quick: three pairs in a 10 mm column (the trends only; the angles need --full)");
    }
    io::OutputDir dir(ctx.work_dir / "repose-sweep", "validate work folder");
    calib::ReposeSweepOptions opt;
    opt.step = [&](const calib::ReposeSweepStep& st) {
      say(ctx, fmt::format("collapse test {}/{} {}", st.index + 1, st.count, st.tag));
    };
    const auto r = calib::run_repose_sweep(dir, base, pairs, opt);
    calib::write_repose_sweep(dir, r);
    std::map<std::pair<double, double>, double> eq5;
    Figure fig{"table5-repose", "Angle of repose against rolling friction (collapse test)", "pp rolling friction",
               "angle of repose, Eq. 5 (deg)", {}};
    for (double ms : {0.6, 0.3}) {
      Curve ours{fmt::format("propdune, mu_s {:g}", ms), {}, {}, false}, seed{fmt::format("seed, mu_s {:g}", ms), {}, {}, true};
      for (const auto& run : r.runs)
        if (std::abs(run.mu_s - ms) < 1e-12) {
          ours.x.push_back(run.mu_r);
          ours.y.push_back(run.angle_eq5_deg);
        }
      for (const auto& row : calib::seed_table5())
        if (std::abs(row.mu_s - ms) < 1e-12) {
          seed.x.push_back(row.mu_r);
          seed.y.push_back(row.angle_deg);
        }
      if (!ours.x.empty()) fig.curves.push_back(std::move(ours));
      fig.curves.push_back(std::move(seed));
    }
    for (const auto& run : r.runs) {
      eq5[{run.mu_s, run.mu_r}] = run.angle_eq5_deg * deg;
      if (ctx.full) {
        out.values["angle_eq5_" + pair_tag(run.mu_s, run.mu_r)] = run.angle_eq5_deg * deg;
        out.values["angle_fit_" + pair_tag(run.mu_s, run.mu_r)] = run.angle_fit_deg * deg;
      }
      if (!run.at_rest) out.notes.push_back(fmt::format("pair {} not at rest when stopped", pair_tag(run.mu_s, run.mu_r)));
    }
    const double a = eq5.at({0.6, 0.05}), b = eq5.at({0.6, 0.005}), c = eq5.at({0.3, 0.05});
    out.values["rise_with_mu_r"] = a - b;
    out.values["mu_r_effect_over_mu_s_effect"] = (a - b) - std::abs(a - c);
    out.figures.push_back(std::move(fig));
    return out;
  };
  return s;
}

} // namespace propdune::validate::detail
