// The validate suites that run the ROM, and the analytic limits (suite_builders.hpp).
#include "suite_builders.hpp"

#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/io/case_file.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/shear_ratio.hpp"
#include "propdune/rom/simulate.hpp"

namespace propdune::validate::detail {
namespace fs = std::filesystem;
using units::Dim;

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

static std::string chun_tag(double t) { return fmt::format("t{:g}", t); }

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

} // namespace propdune::validate::detail
