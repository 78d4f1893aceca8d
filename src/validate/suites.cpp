// The suites of `propdune validate` (see suites.hpp): each runs its cases through the library
// and returns the quantities its reference files name, in SI.
#include "propdune/validate/suites.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include <fmt/format.h>

#include "propdune/calib/closure_matrix.hpp"
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/repose_sweep.hpp"
#include "propdune/cfd/slot_run.hpp"
#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/compare/comparison.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/io/files.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/shear_ratio.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::validate {
namespace fs = std::filesystem;
using units::Dim;

namespace {

constexpr double deg = units::degree;

void say(const SuiteContext& ctx, const std::string& line) {
  if (ctx.log) ctx.log(line);
}

std::vector<double> scaled(std::vector<double> v, double f) {
  for (auto& x : v) x *= f;
  return v;
}

// ----------------------------------------------------------------------------------------------
// seed-table8-rom

Suite table8_rom() {
  Suite s{"seed-table8-rom", "The ROM on the seed's Table 8 slot cases 1-3 (vertical well, 2 s)", {}, {}};
  for (int k = 1; k <= 3; ++k) {
    const std::string n = std::to_string(k);
    s.quantities.push_back({"h_eq_case" + n, Dim::length, "instant equilibrium bank height, case " + n});
    s.quantities.push_back({"ustar_eq_case" + n, Dim::velocity, "shear velocity over the bank at h_eq, case " + n});
    s.quantities.push_back({"crest_case" + n, Dim::length, "crest height of the simulated bank at 2 s, case " + n});
    s.quantities.push_back({"build_case" + n, Dim::angle, "build (upstream) angle at 2 s, case " + n});
    s.quantities.push_back({"drawdown_case" + n, Dim::angle, "drawdown (downstream) angle at 2 s, case " + n});
  }
  for (const char* q : {"h_eq", "crest", "build", "drawdown"})
    for (const char* k : {"3", "2"}) {
      const Dim d = std::string_view(q) == "build" || std::string_view(q) == "drawdown" ? Dim::angle : Dim::length;
      s.quantities.push_back({fmt::format("{}_case{}_minus_case1", q, k), d,
                              fmt::format("{} of case {} less that of case 1", q, k)});
    }
  s.quantities.push_back({"ustar_eq_ratio_case3_case1", Dim::dimensionless,
                          "u* over the bank at h_eq, case 3 over case 1 (each at its own h_eq)"});
  s.quantities.push_back({"eq27_shear_ratio", Dim::dimensionless,
                          "Eq. 27 at equal flux through the closure set's creep law: u*_3 / u*_1"});
  s.quantities.push_back({"eq27_shear_ratio_literal", Dim::dimensionless,
                          "Eq. 27 as printed (mu_m = mu_s, mu_d = mu_r): u*_3 / u*_1"});
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    Figure fig{"table8-profiles", "ROM bank profiles at 2 s, seed Table 8 cases", "x (m)", "h (mm)", {}};
    std::map<int, rom::EquilibriumEstimate> eq;
    std::map<int, DuneMetrics> fin;
    for (int k = 1; k <= 3; ++k) {
      const std::string file = fmt::format("table8-case{}.toml", k);
      say(ctx, "ROM " + file);
      const Case c = io::read_case(ctx.validation_dir / file);
      const auto set = closures::load_closure_set(c.numerics.closure_set);
      const rom::SlotModel model(c, set);
      eq.emplace(k, rom::estimate_equilibrium(model, c));
      const auto r = rom::simulate(model, c);
      fin.emplace(k, r.snapshots.back().metrics);
      out.case_files.push_back(file);
      out.closure_set = set.name;
      if (k == 1) {
        const auto ratio = rom::paper_shear_ratio(set);
        out.values["eq27_shear_ratio"] = ratio.computed;
        out.values["eq27_shear_ratio_literal"] = ratio.literal;
      }
      fig.curves.push_back({fmt::format("case {}", k), r.x, scaled(r.snapshots.back().h, 1e3), false});
      const std::string n = std::to_string(k);
      out.values["h_eq_case" + n] = eq.at(k).height;
      out.values["ustar_eq_case" + n] = eq.at(k).shear_velocity;
      const auto& m = fin.at(k);
      out.values["crest_case" + n] = m.crest_height;
      if (m.build_angle_deg) out.values["build_case" + n] = *m.build_angle_deg * deg;
      if (m.drawdown_angle_deg) out.values["drawdown_case" + n] = *m.drawdown_angle_deg * deg;
    }
    for (const char* q : {"h_eq", "crest", "build", "drawdown"})
      for (const char* k : {"3", "2"}) {
        const auto a = out.values.find(fmt::format("{}_case{}", q, k)), b = out.values.find(fmt::format("{}_case1", q));
        if (a != out.values.end() && b != out.values.end())
          out.values[fmt::format("{}_case{}_minus_case1", q, k)] = a->second - b->second;
      }
    if (eq.at(1).shear_velocity > 0)
      out.values["ustar_eq_ratio_case3_case1"] = eq.at(3).shear_velocity / eq.at(1).shear_velocity;
    out.notes.push_back("each case simulated over its 2 s schedule; the instant estimate beside it");
    out.figures.push_back(std::move(fig));
    return out;
  };
  return s;
}

// ----------------------------------------------------------------------------------------------
// chun2020-slot-rom

constexpr double chun_times[] = {10, 12.5, 15, 17.5, 20, 22.5, 25, 27.5, 30};

std::string chun_tag(double t) { return fmt::format("t{:g}", t); }

Suite chun2020_rom() {
  Suite s{"chun2020-slot-rom", "The ROM on the Chun et al. (2020) laboratory slot (6 gpm, 1.5 ppa, 30/50 sand)", {},
          {}};
  for (double t : chun_times) {
    s.quantities.push_back({"bank_area_fraction_" + chun_tag(t), Dim::dimensionless,
                            fmt::format("bank area (integral of h dx) over the slot face L H at t = {:g} s", t)});
    s.quantities.push_back({"bank_length_fraction_" + chun_tag(t), Dim::dimensionless,
                            fmt::format("bank length (where h > 10 % of the crest) over L at t = {:g} s", t)});
  }
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    const std::string file = "references/chun2020-slot.toml";
    say(ctx, "ROM " + file);
    const Case c = io::read_case(ctx.validation_dir / file);
    const auto set = closures::load_closure_set(c.numerics.closure_set);
    const rom::SlotModel model(c, set);
    rom::SimulateOptions opt;
    opt.extra_output_times.assign(std::begin(chun_times), std::end(chun_times));
    const auto r = rom::simulate(model, c, opt);
    out.case_files.push_back(file);
    out.closure_set = set.name;
    const double L = c.slot.length, H = c.slot.height, dx = L / static_cast<double>(r.x.size());
    Curve area{"ROM", {}, {}, false}, length{"ROM", {}, {}, false};
    for (const auto& snap : r.snapshots) {
      const double a = std::accumulate(snap.h.begin(), snap.h.end(), 0.0) * dx / (L * H);
      area.x.push_back(snap.t);
      area.y.push_back(a);
      length.x.push_back(snap.t);
      length.y.push_back(snap.metrics.dune_length / L);
      for (double t : chun_times)
        if (std::abs(snap.t - t) < 1e-9 * (1 + t)) {
          out.values["bank_area_fraction_" + chun_tag(t)] = a;
          out.values["bank_length_fraction_" + chun_tag(t)] = snap.metrics.dune_length / L;
        }
    }
    Curve measured_area{"measured (Chun et al. 2020, via GEOS)", {}, {}, true}, measured_length = measured_area;
    for (double t : chun_times) {
      measured_area.x.push_back(t);
      measured_area.from_references.push_back("bank_area_fraction_" + chun_tag(t));
      measured_length.x.push_back(t);
      measured_length.from_references.push_back("bank_length_fraction_" + chun_tag(t));
    }
    out.figures.push_back({"chun2020-bank-area", "Chun et al. (2020) slot: bank area over L H", "t (s)",
                           "bank area / (L H)", {measured_area, area}});
    out.figures.push_back({"chun2020-bank-length", "Chun et al. (2020) slot: bank length over L", "t (s)",
                           "bank length / L", {measured_length, length}});
    out.notes.push_back("the three 0.5 in ports taken as a full-height inlet; sand density 2650 kg/m3 (not given)");
    return out;
  };
  return s;
}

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

std::string pair_tag(double mu_s, double mu_r) { return fmt::format("mu_s_{:g}_mu_r_{:g}", mu_s, mu_r); }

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

// ----------------------------------------------------------------------------------------------
// seed-slot-cfd-dem

constexpr const char* slot_cases[] = {"case1", "case2", "case3", "case1-rough", "case1-polydisperse"};

std::string ident(std::string s) {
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

// ----------------------------------------------------------------------------------------------
// analytic-limits

Suite analytic_limits() {
  Suite s{"analytic-limits", "The closures and the ROM in limits with an exact answer", {}, {}};
  s.quantities = {
      {"stokes_settling_ratio", Dim::dimensionless,
       "terminal velocity of a 20 um sand grain in water (each drag curve's) over Stokes' (rho_s - rho_f) g d^2 / 18 mu"},
      {"laminar_slot_f_re", Dim::dimensionless, "darcy_friction_slot(Re = 100) x Re: parallel plates, laminar"},
      {"duct_f_re_square", Dim::dimensionless, "laminar square duct (laminar_duct_shear): f Re on the hydraulic diameter"},
      {"duct_f_re_aspect_0.1", Dim::dimensionless, "laminar duct of aspect ratio 0.1: f Re on the hydraulic diameter"},
      {"rom_mass_balance_paper_slot", Dim::dimensionless,
       "|injected - bed - suspended - out| / injected, the seed slot's 2 s through the ROM"},
  };
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    const double d = 20e-6, rho_s = 2650, rho_f = 1000, mu = 1e-3, g = 9.81;
    const double stokes = (rho_s - rho_f) * g * d * d / (18 * mu);
    double worst = 1;
    for (auto curve : {closures::DragCurve::schiller_naumann, closures::DragCurve::brown_lawler,
                       closures::DragCurve::clift_grace_weber}) {
      const double r = closures::terminal_velocity(d, rho_s, rho_f, mu, g, curve) / stokes;
      if (std::abs(r - 1) >= std::abs(worst - 1)) worst = r;
    }
    out.values["stokes_settling_ratio"] = worst;
    out.values["laminar_slot_f_re"] = closures::darcy_friction_slot(100, 0) * 100;
    const double W = 6e-3;
    out.values["duct_f_re_square"] = closures::laminar_duct_shear(W, W).f_re(W, W);
    out.values["duct_f_re_aspect_0.1"] = closures::laminar_duct_shear(W, 0.1 * W).f_re(W, 0.1 * W);
    const std::string file = "../examples/paper-slot-vertical.toml";
    say(ctx, "ROM " + file);
    const Case c = io::read_case(ctx.validation_dir / file);
    const auto set = closures::load_closure_set(c.numerics.closure_set);
    const rom::SlotModel model(c, set);
    const auto r = rom::simulate(model, c);
    out.values["rom_mass_balance_paper_slot"] = r.balance.relative_error;
    out.case_files.push_back(file);
    out.closure_set = set.name;
    out.notes.push_back("the settling ratio is the worst of the three drag curves (Schiller-Naumann, Brown-Lawler, "
                        "Clift-Grace-Weber)");
    return out;
  };
  return s;
}

// ----------------------------------------------------------------------------------------------
// bedload-share

Suite bedload_share() {
  Suite s{"bedload-share", "The share of the grain flux carried as bedload at the ROM's equilibrium, lab slot and field", {},
          {}};
  s.quantities = {
      {"bedload_share_seed_slot", Dim::dimensionless,
       "bedload / (bedload + suspended) flux at the instant estimate's h_eq, the seed's slot (Table 8 case 1)"},
      {"bedload_share_field", Dim::dimensionless,
       "bedload / (bedload + suspended) flux at the instant estimate's h_eq, examples/field-design.toml (its first "
       "proppant stage)"},
      {"equilibrium_time_over_job_seed_slot", Dim::dimensionless,
       "the instant estimate's time to equilibrium over the pump schedule's duration, the seed's slot"},
      {"equilibrium_time_over_job_field", Dim::dimensionless,
       "the instant estimate's time to equilibrium over the pump schedule's duration, the field case"},
  };
  s.run = [](const SuiteContext& ctx) {
    SuiteRun out;
    for (const auto& [file, tag] : {std::pair<std::string, std::string>{"table8-case1.toml", "seed_slot"},
                                    {"../examples/field-design.toml", "field"}}) {
      const Case c = io::read_case(ctx.validation_dir / file);
      const auto set = closures::load_closure_set(c.numerics.closure_set);
      const rom::SlotModel model(c, set);
      const auto e = rom::estimate_equilibrium(model, c);
      const double total = e.bedload_flux + e.suspended_flux;
      double job = 0;
      for (const auto& st : c.schedule) job += st.duration;
      if (e.regime == rom::EquilibriumRegime::bank && total > 0) {
        out.values["bedload_share_" + tag] = e.bedload_flux / total;
        out.values["equilibrium_time_over_job_" + tag] = e.time_to_equilibrium / job;
      }
      out.case_files.push_back(file);
      out.closure_set = set.name;
    }
    return out;
  };
  return s;
}

} // namespace

const std::vector<Suite>& suites() {
  static const std::vector<Suite> all = {table8_rom(),    chun2020_rom(), calibration_dem(),
                                         table5_repose(), slot_cfd_dem(), rom_vs_cfd_dem(),
                                         analytic_limits(), bedload_share()};
  return all;
}

const Suite* find_suite(std::string_view name) {
  for (const auto& s : suites())
    if (s.name == name) return &s;
  return nullptr;
}

const QuantityDecl* find_quantity(const Suite& suite, std::string_view quantity) {
  for (const auto& q : suite.quantities)
    if (q.name == quantity) return &q;
  return nullptr;
}

fs::path validation_dir() { return io::bundled_data_dir("validation", "PROPDUNE_VALIDATION"); }

} // namespace propdune::validate
