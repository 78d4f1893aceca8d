// Properties of the 1-D dune model: conservation, grid convergence, transient plateau versus the
// instant estimate, the seed's trends, and analytic limits of the estimator.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>
#include <numeric>
#include <numbers>

#include "propdune/closures/closure_set.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/results.hpp"
#include "propdune/rom/shear_ratio.hpp"
#include "propdune/rom/simulate.hpp"
#include "rom_fixtures.hpp"

using namespace propdune;
using propdune::test::load_case;

namespace {

struct Run {
  Case c;
  closures::ClosureSet set;
  rom::EquilibriumEstimate est;
  rom::SimulationResult res;
};

Run run(const Case& c, const closures::ClosureSet& set) {
  Run r{c, set, {}, {}};
  const rom::SlotModel model(r.c, r.set);
  r.est = rom::estimate_equilibrium(model, r.c);
  r.res = rom::simulate(model, r.c);
  return r;
}
Run run(const Case& c) { return run(c, closures::load_closure_set(c.numerics.closure_set)); }

const char* kPaper = "examples/paper-slot-vertical.toml";

} // namespace

TEST_CASE("ROM conserves proppant: injected = bed + suspended + flowed out", "[rom][conservation]") {
  SECTION("paper slot, bank reaching the outlet (4 s)") {
    const auto r = run(load_case(kPaper, {{"duration = \"2 s\"", "duration = \"4 s\""}}));
    const auto& b = r.res.balance;
    INFO("injected " << b.injected << " bed " << b.bed << " susp " << b.suspended << " out " << b.flowed_out);
    CHECK(b.flowed_out > 0.01 * b.injected); // the bank reached the outlet: all three terms matter
    // The balance is a linear invariant that BDF keeps to round-off (model.hpp); measured 1e-14.
    CHECK(b.relative_error < 1e-12);
    // The injected mass is the schedule's integral, Q c_in T rho_s.
    const auto& s = r.c.schedule[0];
    CHECK(b.injected == Approx(s.rate * s.concentration * s.duration * r.c.proppant.density).epsilon(1e-6));
  }
  SECTION("field design: pad, four ramp stages, 300 cells") {
    const auto r = run(load_case("examples/field-design.toml", {{"cells = 3000", "cells = 300"}}));
    const auto& b = r.res.balance;
    CHECK(b.relative_error < 1e-12);
    double expected = 0;
    for (const auto& s : r.c.schedule) expected += s.rate * s.concentration * s.duration;
    CHECK(b.injected == Approx(expected * r.c.proppant.density).epsilon(1e-6));
    CHECK(r.res.stats.reinits == 4); // one per stage boundary
  }
}

TEST_CASE("ROM right-hand side telescopes: w^T f = 0 for arbitrary states", "[rom][conservation]") {
  const Case c = load_case(kPaper, {{"cells = 250", "cells = 40"}});
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel m(c, set);
  std::vector<double> y(m.state_size()), f(m.state_size());
  for (int k = 0; k < 20; ++k) {
    for (int i = 0; i < m.cells(); ++i) {
      y[m.height_index(i)] = 0.045 * std::abs(std::sin(1.3 * i + k));        // ragged bank, 0..0.045 m
      y[m.suspension_index(i)] = 0.004 * std::abs(std::cos(0.7 * i * k + 1)); // suspended volume per area
      if (m.per_cell() > 2) y[m.moment_index(i)] = y[m.suspension_index(i)] * 0.5 * std::abs(std::sin(0.3 * i + k));
    }
    m.rhs(m.stage_forcing(0), y, f);
    double sum = 0, scale = 0;
    for (int i = 0; i < m.cells(); ++i) {
      sum += (m.packing() * f[m.height_index(i)] + f[m.suspension_index(i)]) * m.dx();
      scale += (m.packing() * std::abs(f[m.height_index(i)]) + std::abs(f[m.suspension_index(i)])) * m.dx();
    }
    sum += f[m.outflow_index()] - f[m.injected_index()];
    CHECK(std::abs(sum) <= 1e-13 * scale);
  }
}

TEST_CASE("ROM right-hand side is a pure function of the state: its per-cell memo reuses exact inputs only",
          "[rom][rhs]") {
  // The right-hand side keeps each cell's last two terms with their inputs (model.hpp) for the
  // difference-quotient Jacobian. Whatever was evaluated before, f(y) must equal a fresh model's
  // f(y) bit for bit; a memo keyed on too few inputs (the next cell's bank, the rate) would not.
  const Case c = load_case(kPaper, {{"cells = 250", "cells = 30"}});
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel warm(c, set);
  const auto F = warm.stage_forcing(0);
  const auto n = static_cast<std::size_t>(warm.state_size());
  auto state = [&](int k) {
    std::vector<double> y(n);
    for (int i = 0; i < warm.cells(); ++i) {
      y[warm.height_index(i)] = 0.04 * std::abs(std::sin(1.3 * i + k));
      y[warm.suspension_index(i)] = 0.003 * std::abs(std::cos(0.7 * i + k));
      if (warm.per_cell() > 2) y[warm.moment_index(i)] = y[warm.suspension_index(i)] * 0.4 * std::abs(std::sin(0.3 * i + 2 * k));
    }
    return y;
  };
  const std::vector<double> base = state(0);
  std::vector<double> f(n), f_fresh(n), scratch(n);
  // Every column group of the Jacobian's nine (each perturbs one state in nine: banks, suspensions
  // and moments alike), in the Jacobian's order about one base, then a bank alone (the upstream
  // cell's face slope sees it) and whole new states.
  std::vector<std::vector<double>> ys;
  for (std::size_t g = 0; g < 9; ++g) {
    std::vector<double> y = base;
    for (std::size_t j = g; j + 2 < n; j += 9) y[j] = y[j] * (1.0 + 1e-7) + 1e-12;
    ys.push_back(y);
  }
  for (int k = 0; k < 3; ++k) {
    std::vector<double> y = base;
    y[static_cast<std::size_t>(warm.height_index(7 * k + 1))] += 1e-9;
    ys.push_back(y);
    ys.push_back(state(k + 1));
  }
  warm.rhs(F, base, scratch);
  for (const std::vector<double>& y : ys) {
    warm.rhs(F, y, f);
    const rom::SlotModel fresh(c, set);
    fresh.rhs(F, y, f_fresh);
    CHECK(f == f_fresh);
  }
  // The rate is an input too: the same state at another rate is a miss (against a model that has
  // evaluated nothing before).
  rom::SlotModel::Forcing slow = F;
  slow.Q *= 0.5;
  for (const std::vector<double>& y : ys) {
    warm.rhs(F, y, scratch);
    warm.rhs(slow, y, f);
    const rom::SlotModel fresh(c, set);
    fresh.rhs(slow, y, f_fresh);
    CHECK(f == f_fresh);
  }
}

TEST_CASE("ROM right-hand side: a Jacobian about a held base computes each cell's terms once per perturbed input",
          "[rom][rhs]") {
  // The difference-quotient Jacobian's nine column groups perturb each cell's four inputs (its h,
  // m, n and the next cell's h) in four groups; every other group sees the base. With the base
  // held, a cell's terms are computed 4 times and the base never again; without, the perturbed
  // inputs evict the base and it is recomputed.
  const Case c = load_case(kPaper, {{"cells = 250", "cells = 30"}});
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel model(c, set);
  REQUIRE(model.per_cell() == 3);
  const auto F = model.stage_forcing(0);
  const auto n = static_cast<std::size_t>(model.state_size());
  std::vector<double> base(n), f(n), f_base(n);
  for (int i = 0; i < model.cells(); ++i) {
    base[model.height_index(i)] = 0.01 + 0.001 * i;
    base[model.suspension_index(i)] = 0.003;
    base[model.moment_index(i)] = 0.0012;
  }
  auto jacobian_calls = [&](bool hold) {
    model.rhs(F, base, f_base);
    const std::size_t before = model.cell_term_evaluations();
    if (hold) model.hold_memo_base();
    for (std::size_t g = 0; g < 9; ++g) {
      std::vector<double> y = base;
      for (std::size_t j = g; j < n; j += 9) y[j] = y[j] * (1.0 + 1e-7) + 1e-12;
      model.rhs(F, y, f);
    }
    if (hold) model.release_memo_base();
    model.rhs(F, base, f);
    CHECK(f == f_base);
    return model.cell_term_evaluations() - before;
  };
  const auto cells = static_cast<std::size_t>(model.cells());
  const std::size_t held = jacobian_calls(true);
  const std::size_t unheld = jacobian_calls(false);
  std::cout << "cell terms computed in one nine-group Jacobian of " << cells << " cells: " << held << " with the base held, "
            << unheld << " without\n";
  CHECK(held <= 4 * cells);      // the last cell has no next bank: 3 inputs there
  CHECK(held >= 4 * cells - 1);
  CHECK(unheld > held + cells / 2); // the base recomputed in most cells
}

TEST_CASE("grid convergence of the transient crest height at t = 2 s", "[rom][convergence]") {
  std::vector<double> h;
  for (int N : {100, 200, 400}) {
    const auto r = run(load_case(kPaper, {{"cells = 250", "cells = " + std::to_string(N) + "\nrel_tol = 1e-7"}}));
    h.push_back(r.res.snapshots.back().metrics.crest_height);
  }
  const double e1 = std::abs(h[1] - h[0]), e2 = std::abs(h[2] - h[1]);
  const double order = std::log2(e1 / e2);
  std::cout << "grid convergence (paper slot, crest at 2 s): h(100, 200, 400) = " << h[0] << ", " << h[1] << ", "
            << h[2] << " m; observed order " << order << "\n";
  CHECK(e2 < e1);
  // First-order upwind fluxes: the observed order must be about 1.
  CHECK(order > 0.7);
  CHECK(order < 1.6);
  // Measured 0.19 % (6.8e-5 m) with the inlet cleared by the inflow, 0.07 % with the inlet a wall:
  // the first-order error's constant is larger (observed order 1.04 either way).
  CHECK(e2 < 2.5e-3 * h[2]);
}

TEST_CASE("transient plateau equals the instant estimate", "[rom][equilibrium]") {
  for (const char* set : {"default"}) { // ("paper" plugs this slot: no plateau to compare)
    CAPTURE(set);
    const auto r = run(load_case(kPaper, {{"duration = \"2 s\"", "duration = \"8 s\""},
                                          {"cells = 250", std::string("cells = 250\nclosures = \"") + set + "\""}}));
    REQUIRE(r.est.regime == rom::EquilibriumRegime::bank);
    const double plateau = r.res.snapshots.back().metrics.crest_height;
    CHECK(plateau == Approx(r.est.height).epsilon(0.02));
    CHECK(r.res.equilibrium_time.has_value());
  }
}

TEST_CASE("the paper closure set (Eq. 27 as printed, creep alone) needs a far higher bank", "[rom][equilibrium]") {
  // Eq. 27 with the aeolian weighting rho_s g and no saltation carries so little under water
  // that no bank below the top passes the load (docs/design.md 2.3.4: "taken literally for water it makes
  // the dune nearly fill the slot"); the default set's bank stays below 90 % of H.
  const Case c = load_case(kPaper);
  const auto paper = closures::load_closure_set("paper");
  const auto def = closures::load_closure_set("default");
  const auto e_paper = rom::estimate_equilibrium(rom::SlotModel(c, paper), c);
  const auto e_def = rom::estimate_equilibrium(rom::SlotModel(c, def), c);
  // With the bank's own share of the friction (docs/design.md 2.2.1) its bank stands just below
  // the plug height instead of plugging: creep alone needs a far faster flow than saltation.
  REQUIRE(e_def.regime == rom::EquilibriumRegime::bank);
  CHECK((e_paper.regime == rom::EquilibriumRegime::screen_out || e_paper.height_fraction > e_def.height_fraction + 0.08));
  CHECK(e_def.height_fraction < 0.9);
  // Bedload, not suspension, carries the proppant over the default bank (seed section 3.2).
  CHECK(e_def.bedload_flux > 10 * e_def.suspended_flux);
}

TEST_CASE("seed trends: case 3 above case 1, and restitution alone changes nothing", "[rom][trends]") {
  auto estimate = [](const Case& c) {
    const auto set = closures::load_closure_set(c.numerics.closure_set);
    return rom::estimate_equilibrium(rom::SlotModel(c, set), c);
  };
  const Case c1 = load_case("validation/table8-case1.toml");
  const Case c2 = load_case("validation/table8-case2.toml");
  const Case c3 = load_case("validation/table8-case3.toml");
  const auto e1 = estimate(c1), e3 = estimate(c3);
  CHECK(e3.height > e1.height);
  CHECK(e3.shear_velocity > e1.shear_velocity);
  // Transient too, at t = 2 s.
  const double t1 = run(c1).res.snapshots.back().metrics.crest_height;
  const double t3 = run(c3).res.snapshots.back().metrics.crest_height;
  CHECK(t3 > t1);
  // Regression guard: case 2 differs from case 1 in restitution (and wall friction), which no
  // closure of these cases' set reads (the `default` set: no repose wall term, design.md 2.3.5);
  // the answers must stay identical.
  CHECK(estimate(c2).height == Approx(e1.height).epsilon(1e-12));
  const Case c1e = load_case("validation/table8-case1.toml",
                             {{"pp_restitution = 0.21", "pp_restitution = 0.9"}, {"pw_restitution = 0.24", "pw_restitution = 0.9"}});
  CHECK(estimate(c1e).height == Approx(e1.height).epsilon(1e-12));
}

TEST_CASE("estimator: the bedload balance holds at h_eq and responds to the load", "[rom][equilibrium]") {
  const auto set = closures::load_closure_set("default");
  double last = 0;
  for (const char* conc : {"5 % sand ratio", "10 % sand ratio", "20 % sand ratio", "40 % sand ratio"}) {
    const Case c = load_case(kPaper, {{"\"20 % sand ratio\"", std::string("\"") + conc + "\""}});
    const rom::SlotModel m(c, set);
    const auto e = rom::estimate_equilibrium(m, c);
    REQUIRE(e.regime == rom::EquilibriumRegime::bank);
    CHECK(e.bedload_flux + e.suspended_flux == Approx(e.injected_flux).epsilon(1e-8));
    CHECK(e.height > last); // more proppant needs a faster flow: a higher bank
    last = e.height;
  }
  // No proppant: no bank. A trickle of proppant in a fast flow: a bank of a few grains only
  // (transport needs a bed to draw from: its capacity vanishes with the bank, model.hpp).
  const Case clean = load_case(kPaper, {{"\"20 % sand ratio\"", "0"}});
  CHECK(rom::estimate_equilibrium(rom::SlotModel(clean, set), clean).regime == rom::EquilibriumRegime::no_bank);
  const Case fast = load_case(kPaper, {{"\"20 % sand ratio\"", "1e-5"}, {"\"0.3 m/s\"", "\"3 m/s\""}});
  CHECK(rom::estimate_equilibrium(rom::SlotModel(fast, set), fast).height < 2 * fast.proppant.diameter());
}

TEST_CASE("events: screen-out when the slot cannot carry the load", "[rom][events]") {
  // A slow, heavily loaded flow: no bank below the top carries it; the run must stop at plugging.
  const Case c = load_case(kPaper, {{"\"0.3 m/s\"", "\"0.02 m/s\""}, {"duration = \"2 s\"", "duration = \"200 s\""},
                                    {"output_interval = \"0.25 s\"", "output_interval = \"10 s\""}});
  const auto r = run(c);
  CHECK(r.est.regime == rom::EquilibriumRegime::screen_out);
  CHECK(r.res.status == "screen-out");
  CHECK(r.res.end_time < 200.0);
  CHECK(r.res.snapshots.back().metrics.crest_height >= rom::SlotModel(c, r.set).plug_height() * (1 - 1e-6));
}

TEST_CASE("seed shear-velocity ratio case 3 / case 1", "[rom][paper]") {
  const auto r = rom::paper_shear_ratio(closures::load_closure_set("default"));
  const double hand = std::pow(std::pow(0.8 / 0.6, 2) * std::sqrt((0.6 - 0.05) / (0.8 - 0.1)), 0.25);
  CHECK(r.literal == Approx(hand).epsilon(1e-12));
  CHECK(r.literal == Approx(1.1204).margin(5e-5));
  // The ratio is the ROM's own: through SlotModel::local, the transport the simulation uses, the
  // Table 8 cases 1 and 3 see the same flow at the same bank (their hydraulics are equal), and
  // their creep fluxes differ by ratio^4, so equal flux needs u*_3 / u*_1 = ratio. With the
  // "paper" set (Eq. 27 as printed: mu_m = mu_s, mu_d = mu_r) that is the literal ratio.
  const Case c1 = load_case("validation/table8-case1.toml");
  const Case c3 = load_case("validation/table8-case3.toml");
  for (const char* name : {"default", "paper"}) {
    CAPTURE(name);
    const auto set = closures::load_closure_set(name);
    const double ratio = rom::paper_shear_ratio(set).computed;
    const rom::SlotModel m1(c1, set), m3(c3, set);
    const double Q = c1.schedule[0].rate;
    for (double h : {0.01, 0.03}) {
      const auto l1 = m1.local(h, 0.0, Q, c1.slot.length), l3 = m3.local(h, 0.0, Q, c3.slot.length);
      REQUIRE(l1.u_star == Approx(l3.u_star).epsilon(1e-14));
      REQUIRE(l3.q_creep > 0);
      CHECK(std::pow(l1.q_creep / l3.q_creep, 0.25) == Approx(ratio).epsilon(1e-12));
    }
    if (std::string(name) == "paper") CHECK(ratio == Approx(r.literal).epsilon(1e-12));
  }
}

TEST_CASE("horizontal well: the jet scours near the perforation only", "[rom][horizontal]") {
  const Case hz = load_case("examples/paper-slot-horizontal.toml");
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel mh(hz, set);
  const double Q = hz.schedule[0].rate, h = 0.01;
  // Far from the perforation (the jet has filled the channel) the flow is the channel flow.
  const double U_channel = Q / (hz.slot.aperture * (hz.slot.height - h));
  CHECK(mh.local(h, 0.0, Q, hz.slot.length).U == Approx(U_channel).epsilon(1e-3));
  // Near it, the jet at the bank is faster than the channel flow.
  CHECK(mh.local(0.02, 0.0, Q, 0.01).U > 1.2 * Q / (hz.slot.aperture * (hz.slot.height - 0.02)));
  // In the transient, at t = 1 s (the bank near the inlet at about the perforation's height,
  // 25 mm): the jet scours the bank in front of the perforation below the vertical well's, and
  // the grains it moves settle just downstream of it; past the reach of the jet (where its
  // half-width b = 0.1 x + s/2 exceeds half the open channel) the two banks agree. The inlet holds
  // the bank like a wall in both runs ([inlet] blocking = "wall"), so the jet is the one difference.
  const std::vector<std::pair<std::string, std::string>> one_s{{"duration = \"2 s\"", "duration = \"1 s\""}};
  auto walled = set;
  walled.inflow_clears_inlet = false;
  // The well-mixed suspension, which has no memory of its height: with the cloud model the jet's
  // scour leaves the cloud lower downstream, and the far banks differ by the cloud's history.
  walled.suspension_profile = closures::SuspensionProfile::rouse;
  const auto rv = run(load_case(kPaper, one_s), walled);
  const auto rh = run(load_case("examples/paper-slot-horizontal.toml", one_s), walled);
  const auto& hv = rv.res.snapshots.back().h;
  const auto& hh = rh.res.snapshots.back().h;
  REQUIRE(hv.size() == hh.size());
  INFO("bank at the inlet: vertical " << hv[0] << " m, horizontal " << hh[0] << " m");
  CHECK(hh[0] < 0.9 * hv[0]);
  const double gap = hz.slot.height - *std::max_element(hh.begin(), hh.end());
  const double x_reach = (0.5 * gap - 0.5 * hz.slot.perforation_size) / 0.1;
  double beyond = 0, upstream_excess = 0;
  for (std::size_t i = 0; i < hh.size(); ++i) {
    if (rh.res.x[i] > 1.5 * x_reach) beyond = std::max(beyond, std::abs(hh[i] - hv[i]) / hv[i]);
    else upstream_excess = std::max(upstream_excess, hh[i] - hv[i]);
  }
  INFO("jet reach " << x_reach << " m; largest relative difference beyond 1.5 x reach " << beyond);
  CHECK(upstream_excess > 0); // the scoured grains are deposited within the jet's reach
  CHECK(beyond < 1e-2);
  // Both pump the same mass and conserve it.
  CHECK(rh.res.balance.injected == Approx(rv.res.balance.injected).epsilon(1e-12));
  CHECK(rh.res.balance.relative_error < 1e-12);
}

TEST_CASE("perforations: one [[perforation]] table is the [slot] perforation, and a cluster's low jets scour the bank",
          "[rom][horizontal][perforations]") {
  const std::string hz = "examples/paper-slot-horizontal.toml";
  const std::string slot_keys = "perforation_size = \"6 mm\"\nperforation_height = \"25 mm\"\n";
  auto with = [&](const std::string& tables) {
    return load_case(hz, {{slot_keys, "perforation_size = \"6 mm\"\n"}, {"[fluid]", tables + "\n[fluid]"}});
  };
  // The same well written both ways: the same model, bit for bit.
  const Case one = with("[[perforation]]\nheight = \"25 mm\"\n");
  REQUIRE(one.slot.perforations.size() == 1);
  const auto set = closures::load_closure_set("default");
  const auto r_slot = run(load_case(hz, {{"duration = \"2 s\"", "duration = \"0.5 s\""}}));
  const auto r_table = run(load_case(hz, {{slot_keys, "perforation_size = \"6 mm\"\n"},
                                          {"[fluid]", "[[perforation]]\nheight = \"25 mm\"\n\n[fluid]"},
                                          {"duration = \"2 s\"", "duration = \"0.5 s\""}}));
  CHECK(r_table.res.snapshots.back().h == r_slot.res.snapshots.back().h);
  // And the one jet is Rajaratnam's plane jet of the design (docs/design.md 2.2) under the faces'
  // friction: at the bank of a 20 mm bank, 10 mm from the inlet,
  // U = U_channel + softplus(u_j - U_channel, 0.05 U_channel) fill^2, u_m with e^(-x f / 8W).
  {
    const double Qr = one.schedule[0].rate, hb = 0.02, xr = 0.01, W = one.slot.aperture, s = 6e-3;
    const double gap = one.slot.height - hb, Uc = Qr / (W * gap), U_exit = Qr / (s * std::min(s, W));
    const double f_exit = closures::darcy_friction_slot(U_exit * 2 * W / one.fluid.kinematic_viscosity(),
                                                        one.slot.wall_roughness / (2 * W));
    const double um = U_exit * std::min(1.0, 2.47 * std::sqrt(s / xr)) * std::exp(-xr * f_exit / (8 * W));
    const double b = 0.1 * xr + 0.5 * s, dz = (0.025 - hb) / b;
    const double uj = um * std::exp(-std::log(2.0) * dz * dz), fill = std::max(0.0, 1.0 - 2.0 * b / gap);
    const double expected = Uc + closures::softplus(uj - Uc, 0.05 * Uc) * fill * fill;
    CHECK(rom::SlotModel(one, set).local(hb, 0.0, Qr, xr).U == Approx(expected).epsilon(1e-13));
  }
  // Equal shares by default; the cluster's area is the sum of its holes'.
  const Case two = with("[[perforation]]\nheight = \"8 mm\"\n[[perforation]]\nheight = \"42 mm\"\n");
  REQUIRE(two.slot.perforations.size() == 2);
  CHECK(two.slot.perforations[0].share == 0.5);
  CHECK(two.slot.inlet_area() == Approx(2 * 36e-6).epsilon(1e-12));
  // Field units: inches and feet like any length.
  const Case fu = with("[[perforation]]\nheight = \"1 in\"\nsize = \"0.25 in\"\n");
  CHECK(fu.slot.perforations[0].height == Approx(0.0254).epsilon(1e-12));
  CHECK(fu.slot.perforations[0].size == Approx(0.00635).epsilon(1e-12));
  // Over a bank 5 mm high, 5 mm from the inlet: a hole near the bank scours it, one near the top
  // does not; the more of the rate the low hole takes, the faster the flow over the bank.
  const Case low_quarter = with("[[perforation]]\nheight = \"8 mm\"\nshare = 0.25\n"
                                "[[perforation]]\nheight = \"42 mm\"\nshare = 0.75\n");
  const Case high = with("[[perforation]]\nheight = \"42 mm\"\n");
  const Case low = with("[[perforation]]\nheight = \"8 mm\"\n");
  const double Q = one.schedule[0].rate, h = 5e-3, x = 5e-3;
  auto U = [&](const Case& c) { return rom::SlotModel(c, set).local(h, 0.0, Q, x).U; };
  const double U_channel = Q / (one.slot.aperture * (one.slot.height - h));
  INFO("U over the bank: channel " << U_channel << ", high hole " << U(high) << ", 1/4 low " << U(low_quarter)
                                   << ", 1/2 low " << U(two) << ", all low " << U(low) << " m/s");
  CHECK(U(high) == Approx(U_channel).epsilon(0.02));
  CHECK(U(low_quarter) > 1.05 * U(high)); // a quarter of the rate: its jet barely exceeds the channel flow
  CHECK(U(two) > U(low_quarter));
  CHECK(U(low) > U(two));
  // A cluster conserves the proppant like any well.
  const auto r_two = run(with("[[perforation]]\nheight = \"8 mm\"\n[[perforation]]\nheight = \"42 mm\"\n"));
  CHECK(r_two.res.balance.relative_error < 1e-12);
  CHECK(r_two.res.balance.injected == Approx(r_slot.res.balance.injected * 4).epsilon(1e-12)); // 2 s against 0.5 s
}

TEST_CASE("output times, stage labels and the stop-at-equilibrium path", "[rom][events]") {
  const Case c = load_case(kPaper, {{"duration = \"2 s\"", "duration = \"1 s\""},
                                    {"concentration = \"20 % sand ratio\"",
                                     "concentration = \"20 % sand ratio\"\n\n[[schedule]]\nname = \"more\"\n"
                                     "duration = \"7 s\"\ninlet_velocity = \"0.3 m/s\"\nconcentration = \"20 % sand ratio\""},
                                    {"output_interval = \"0.25 s\"", "output_interval = \"0.4 s\""}});
  const auto r = run(c);
  const auto& sn = r.res.snapshots;
  for (std::size_t i = 1; i < sn.size(); ++i) CHECK(sn[i].t > sn[i - 1].t);
  // The end of stage 1 is an output and belongs to stage 1; the final output is at 8 s.
  bool stage_end = false;
  for (const auto& s : sn)
    if (std::abs(s.t - 1.0) < 1e-9) stage_end = (s.stage == 0);
  CHECK(stage_end);
  CHECK(sn.back().t == Approx(8.0));
  CHECK(r.res.equilibrium_time.has_value());
  // With stop_at_equilibrium the run ends at the event, and its last profile is there.
  const Case cs = load_case(kPaper, {{"duration = \"2 s\"", "duration = \"8 s\""},
                                     {"cells = 250", "cells = 250\nstop_at_equilibrium = true"}});
  const auto rs = run(cs);
  REQUIRE(rs.res.equilibrium_time.has_value());
  CHECK(rs.res.status == "equilibrium");
  CHECK(rs.res.end_time == Approx(*rs.res.equilibrium_time));
  CHECK(rs.res.snapshots.back().t == Approx(*rs.res.equilibrium_time));
  CHECK(rs.res.snapshots.back().metrics.crest_height > 0.95 * rs.est.height);
  // The event does not depend on how often profiles are written.
  const Case co = load_case(kPaper, {{"duration = \"2 s\"", "duration = \"8 s\""},
                                     {"output_interval = \"0.25 s\"", "output_interval = \"0.05 s\""}});
  const auto ro = run(co);
  REQUIRE(ro.res.equilibrium_time.has_value());
  CHECK(*ro.res.equilibrium_time == Approx(*rs.res.equilibrium_time).epsilon(0.01));
}

TEST_CASE("no equilibrium event while nothing is pumped", "[rom][events]") {
  // 0.5 s of slurry (far from equilibrium, t_eq ~ 1 s), then 3 s shut in: the crest stops
  // growing, but that is not an equilibrium.
  const Case c = load_case(kPaper, {{"duration = \"2 s\"", "duration = \"0.5 s\""},
                                    {"concentration = \"20 % sand ratio\"",
                                     "concentration = \"20 % sand ratio\"\n\n[[schedule]]\nname = \"shut-in\"\n"
                                     "duration = \"3 s\"\nrate = 0\nconcentration = 0"}});
  const auto r = run(c);
  CHECK_FALSE(r.res.equilibrium_time.has_value());
  CHECK(r.res.balance.relative_error < 1e-6);
}

TEST_CASE("the drawdown face stands at or above the angle of repose, within the avalanche's onset", "[rom][metrics]") {
  // At t = 2 s the front is at x ~ 0.2 m, inside the 0.25 m slot (by 4 s it has left it). A fed
  // face stands where the avalanche carries its feed: above repose (none flows below it), within
  // the ramp's 2 w unless fed faster than K w (closures::avalanche_ramp). Measured 32.2 deg for
  // 24.4 deg of repose and an onset's top at 33.2 deg.
  const auto r = run(load_case(kPaper));
  const auto& m = r.res.snapshots.back().metrics;
  const double tan_r = std::tan(r.set.repose_angle(r.c.contacts));
  const double repose = std::atan(tan_r) * 180.0 / std::numbers::pi;
  const double onset_top = std::atan(tan_r + 2 * r.set.avalanche_onset_width) * 180.0 / std::numbers::pi;
  REQUIRE(m.drawdown_angle_deg);
  INFO("drawdown " << *m.drawdown_angle_deg << " deg, repose " << repose << ", onset's top " << onset_top);
  CHECK(*m.drawdown_angle_deg > repose);
  CHECK(*m.drawdown_angle_deg < onset_top + 1.0);
}

TEST_CASE("avalanche: a heap at or below repose stays at rest, one steeper flows downhill", "[rom][avalanche]") {
  // No flow, no suspension: only the avalanche can move the bank. A granular face at or below its
  // static angle does not flow (design.md 2.3.5); a softplus onset, positive everywhere, failed
  // the first half (its flux at repose is K w ln 2).
  const Case c = load_case(kPaper, {{"cells = 250", "cells = 100"}});
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel m(c, set);
  const double tan_r = std::tan(m.repose_angle());
  const rom::SlotModel::Forcing still{0.0, 0.0, 0};
  auto heap = [&](double slope_ratio) { // a ridge at mid-slot whose two faces stand at slope_ratio tan phi_r
    std::vector<double> y(m.state_size(), 0.0);
    for (int i = 0; i < m.cells(); ++i)
      y[m.height_index(i)] = std::max(0.0, 0.02 - slope_ratio * tan_r * std::abs(m.x_center(i) - 0.125));
    return y;
  };
  std::vector<double> f(m.state_size());
  for (double ratio : {0.5, 0.9, 0.999}) { // (at 1.0 the differences of h round to either side of it)
    const auto y = heap(ratio);
    m.rhs(still, y, f);
    for (int i = 0; i < m.cells(); ++i) {
      INFO("faces at " << ratio << " tan phi_r, cell " << i);
      CHECK(f[m.height_index(i)] == 0.0);
    }
  }
  // Steeper than repose: the crest loses, its feet gain, and the bank's volume is kept.
  const auto y = heap(1.5);
  m.rhs(still, y, f);
  const int crest = static_cast<int>(std::max_element(y.begin(), y.end()) - y.begin()) / m.per_cell();
  CHECK(f[m.height_index(crest)] < 0.0);
  double gain = 0, sum = 0, scale = 0;
  for (int i = 0; i < m.cells(); ++i) {
    sum += f[m.height_index(i)];
    scale += std::abs(f[m.height_index(i)]);
    if (f[m.height_index(i)] > 0) gain += f[m.height_index(i)];
  }
  CHECK(gain > 0.0);
  CHECK(std::abs(sum) <= 1e-13 * scale);
}

TEST_CASE("avalanche ramp: zero at and below repose, C2, then the excess less the width", "[closures][avalanche]") {
  using closures::avalanche_ramp;
  const double w = 0.1;
  for (double e : {-1.0, -1e-9, 0.0}) CHECK(avalanche_ramp(e, w) == 0.0);
  CHECK(avalanche_ramp(std::nan(""), w) == 0.0);
  CHECK(avalanche_ramp(0.5, w) == Approx(0.4).epsilon(1e-15));
  CHECK(avalanche_ramp(0.3, 0.0) == 0.3); // w = 0: the bare excess
  // Value, slope and curvature continuous at both joints (0 and 2w), by one-sided differences.
  auto d1 = [&](double e, double h) { return (avalanche_ramp(e + h, w) - avalanche_ramp(e, w)) / h; };
  auto d2 = [&](double e, double h) {
    return (avalanche_ramp(e + h, w) - 2 * avalanche_ramp(e, w) + avalanche_ramp(e - h, w)) / (h * h);
  };
  const double h = 1e-5;
  CHECK(std::abs(avalanche_ramp(h, w)) < 1e-12);     // ~ e^3 / (4 w^2)
  CHECK(std::abs(d1(0.0, h)) < 1e-8);
  CHECK(std::abs(d2(0.0, h)) < 1e-3);                 // g(h) / h^2 = h / (4 w^2) = 2.5e-4
  CHECK(avalanche_ramp(2 * w, w) == Approx(w).epsilon(1e-14));
  CHECK(d1(2 * w, h) == Approx(1.0).epsilon(1e-6));
  CHECK(d1(2 * w - h, h) == Approx(1.0).epsilon(1e-4));
  CHECK(std::abs(d2(2 * w, 1e-4)) < 2e-2);           // a few 1e-3: the left side's curvature ~ (3 / w) (2w - e) / 2w
  // Monotone, and between 0 and the excess.
  double prev = 0;
  for (double e = 0; e < 1; e += 1e-3) {
    const double r = avalanche_ramp(e, w);
    CHECK(r >= prev);
    CHECK(r <= e);
    prev = r;
  }
}

TEST_CASE("a CVODE failure names the time and the cell", "[rom][errors]") {
  const Case c = load_case(kPaper, {{"cells = 250", "cells = 250\nmax_steps = 100\nrel_tol = 1e-10"},
                                    {"output_interval = \"0.25 s\"", "output_interval = \"2 s\""}});
  const auto set = closures::load_closure_set("default");
  const rom::SlotModel m(c, set);
  REQUIRE_THROWS_WITH(rom::simulate(m, c), Catch::Contains("CVODE failed at t = ") && Catch::Contains("cell"));
}

TEST_CASE("inlet: the inflow clears a velocity inlet of the bank, whose build face stands as an avalanche face from it",
          "[rom][inlet]") {
  const Case c = load_case(kPaper);
  const auto cleared = closures::load_closure_set("default");
  REQUIRE(cleared.inflow_clears_inlet);
  auto walled = cleared;
  walled.inflow_clears_inlet = false;
  SECTION("the right-hand side: cell 0's excess over the opening is carried into suspension at U_in - U_hold") {
    const rom::SlotModel mc(c, cleared), mw(c, walled);
    std::vector<double> y(mc.state_size(), 0.0), fc(y.size()), fw(y.size());
    const double h0 = 0.004;
    y[mc.height_index(0)] = h0;
    y[mc.height_index(1)] = h0;
    const auto F = mc.stage_forcing(0);
    mc.rhs(F, y, fc);
    mw.rhs(F, y, fw);
    const double U_in = F.Q / (c.slot.aperture * c.slot.height), d = c.proppant.diameter();
    const double U_hold = closures::face_holding_velocity(d, mc.packing(), c.proppant.density, c.fluid.density,
                                                          c.fluid.viscosity, 9.81, std::tan(mc.repose_angle()));
    const double carried = mc.packing() * h0 * h0 / (h0 + 0.1 * d) * (U_in - U_hold) / mc.dx(); // m/s of grains
    CHECK(mc.packing() * (fw[mc.height_index(0)] - fc[mc.height_index(0)]) == Approx(carried).epsilon(1e-12));
    CHECK(fc[mc.suspension_index(0)] - fw[mc.suspension_index(0)] == Approx(carried).epsilon(1e-12));
    for (int i = 1; i < mc.cells(); ++i) CHECK(fc[mc.height_index(i)] == fw[mc.height_index(i)]);
    // An inflow slower than the face withstands (about 1 cm/s for these grains) is a wall.
    const Case slow = load_case(kPaper, {{"inlet_velocity = \"0.3 m/s\"", "inlet_velocity = \"0.005 m/s\""}});
    const rom::SlotModel sc(slow, cleared), sw(slow, walled);
    sc.rhs(sc.stage_forcing(0), y, fc);
    sw.rhs(sw.stage_forcing(0), y, fw);
    CHECK(fc[sc.height_index(0)] == fw[sw.height_index(0)]);
    // Twice the sweep speed, twice the rate (the set's sweep_speed_ratio).
    auto fast = cleared;
    fast.inlet_sweep_ratio = 2.0;
    const rom::SlotModel mf(c, fast);
    std::vector<double> ff(y.size());
    mf.rhs(F, y, ff);
    mc.rhs(F, y, fc);
    mw.rhs(F, y, fw);
    CHECK(fw[mc.height_index(0)] - ff[mc.height_index(0)] ==
          Approx(2.0 * (fw[mc.height_index(0)] - fc[mc.height_index(0)])).epsilon(1e-12));
  }
  SECTION("a cluster: the lowest perforation's bottom edge is the opening, its exit velocity the inflow") {
    // examples/paper-slot-cluster.toml: 6 mm perforations at 10, 25 and 40 mm, equal shares.
    const Case k = load_case("examples/paper-slot-cluster.toml");
    const rom::SlotModel mc(k, cleared), mw(k, walled);
    const auto F = mc.stage_forcing(0);
    const double d = k.proppant.diameter(), s = 0.006, share = 1.0 / 3.0;
    const double U_exit = share * F.Q / (s * std::min(s, k.slot.aperture));
    const double U_hold = closures::face_holding_velocity(d, mc.packing(), k.proppant.density, k.fluid.density,
                                                          k.fluid.viscosity, 9.81, std::tan(mc.repose_angle()));
    std::vector<double> y(mc.state_size(), 0.0), fc(y.size()), fw(y.size());
    for (double h0 : {0.006, 0.0075, 0.02}) { // below the opening (7 mm), above it, above the perforation's top
      CAPTURE(h0);
      y[mc.height_index(0)] = h0;
      mc.rhs(F, y, fc);
      mw.rhs(F, y, fw);
      const double e = std::min(h0 - 0.007, s);
      const double expected = e > 0 ? mc.packing() * e * e / (e + 0.1 * d) * (U_exit - U_hold) / mc.dx() : 0.0;
      CHECK(mc.packing() * (fw[mc.height_index(0)] - fc[mc.height_index(0)]) ==
            Approx(expected).epsilon(1e-12).margin(1e-15));
    }
  }
  SECTION("the paper slot at 2 s: a low toe at the inlet and an avalanche build face, not a bank against the wall") {
    const auto rc = run(c, cleared), rw = run(c, walled);
    const auto& mc = rc.res.snapshots.back().metrics;
    const auto& hc = rc.res.snapshots.back().h;
    const auto& hw = rw.res.snapshots.back().h;
    const double phi_r = cleared.repose_angle(c.contacts) * 180 / std::numbers::pi;
    INFO("bank at the inlet: cleared " << hc[0] << " m, walled " << hw[0] << " m; crest " << mc.crest_height
                                       << " m; build angle " << mc.build_angle_deg.value_or(-1) << " deg, repose " << phi_r);
    CHECK(hc[0] < 0.2 * mc.crest_height);                                    // measured 0.15
    CHECK(hw[0] > 0.6 * rw.res.snapshots.back().metrics.crest_height);       // the wall holds it (0.70)
    REQUIRE(mc.build_angle_deg.has_value());
    // An avalanche face: above repose, within the onset's 2 w (29.3 deg against 24.4 and 33.2)
    CHECK(*mc.build_angle_deg > phi_r);
    CHECK(std::tan(*mc.build_angle_deg * std::numbers::pi / 180) <
          std::tan(phi_r * std::numbers::pi / 180) + 2 * cleared.avalanche_onset_width);
    CHECK(mc.unfilled_area > 2.0 * rw.res.snapshots.back().metrics.unfilled_area); // 9.0 vs 3.2 cm^2 (10.1 vs 2.6 with a softplus onset)
    CHECK(rc.res.balance.relative_error < 1e-12);
    // The toe is the layer that carries the face's avalanche off at the inflow's velocity: its height
    // does not depend on the grid (125 against 250 cells within 5 %).
    const auto r125 = run(load_case(kPaper, {{"cells = 250", "cells = 125"}}), cleared);
    CHECK(r125.res.snapshots.back().h[0] == Approx(hc[0]).epsilon(0.05));
  }
}

TEST_CASE("perforation jet: the fracture faces' friction takes its momentum", "[rom][horizontal][jet]") {
  // Laminar limit: Darcy's f = 96 / Re on D_h = 2W, so l_f = 8 W / f = U_j W^2 / (6 nu).
  const double W = 6e-3, nu = 1e-6;
  for (double U_j : {0.005, 0.01, 0.02}) { // Re = 60 .. 240
    CAPTURE(U_j);
    CHECK(rom::jet_friction_length(U_j, W, nu, 0.0) == Approx(U_j * W * W / (6 * nu)).epsilon(1e-9));
  }
  // Turbulent, rough faces: f from Colebrook's law (an independent form of the slot law's turbulent
  // branch, within a few per cent of Churchill's), 1/sqrt(f) = -2 log10(k/3.7 D_h + 2.51/(Re sqrt f)).
  auto colebrook_length = [&](double U_j, double ks) {
    const double Dh = 2 * W, Re = U_j * Dh / nu;
    double f = 0.02;
    for (int it = 0; it < 50; ++it) f = std::pow(-2 * std::log10(ks / (3.7 * Dh) + 2.51 / (Re * std::sqrt(f))), -2);
    return 8 * W / f;
  };
  for (double U_j : {2.5, 20.0, 83.3}) { // Re 3e4 .. 1e6
    CAPTURE(U_j);
    CHECK(rom::jet_friction_length(U_j, W, nu, 1e-4) == Approx(colebrook_length(U_j, 1e-4)).epsilon(0.05));
  }
  // A field wing's jet (3 m3/min through one 10 cm x 6 mm perforation, 83 m/s) is the channel flow
  // ten friction lengths on (about 13 m). A free plane jet would still be 9.65 m/s there, eleven
  // times the channel's 0.83 m/s over a bank at the perforation's height.
  const Case f = load_case("examples/field-design.toml",
                           {{"well = \"vertical\"",
                             "well = \"horizontal\"\nperforation_size = \"10 cm\"\nperforation_height = \"10 m\""}});
  const rom::SlotModel m(f, closures::load_closure_set("default"));
  const double Q = f.schedule[1].rate, h = 10.0, gap = f.slot.height - h;
  const double U_c = Q / (f.slot.aperture * gap), U_j = Q / (0.1 * f.slot.aperture);
  const double l_f = colebrook_length(U_j, f.slot.wall_roughness);
  INFO("friction length " << l_f << " m");
  CHECK(m.local(h, 0.0, Q, 0.1 * l_f).U > 5 * U_c); // near the hole the jet scours
  CHECK(m.local(h, 0.0, Q, 10 * l_f).U == Approx(U_c).epsilon(1e-3));
  // The grains' flight rides the same jet: with the stream entry the wing's grains leave the jet
  // within a few metres and land about where the channel flow carries a grain falling from the
  // perforation, x = U_channel z / w_s (the empty slot's U; the lines' +-5 cm and the relaxation
  // aside). A free jet (no face friction) would fly them all past the 150 m wing.
  auto stream_set = closures::load_closure_set("default");
  stream_set.perforation_stream = true;
  const Case one_stage = io::read_case_string(R"(
[case]
name = "field-wing-stream"
[slot]
length = "150 m"
height = "20 m"
aperture = "6 mm"
wall_roughness = "0.1 mm"
well = "horizontal"
perforation_size = "10 cm"
perforation_height = "10 m"
[fluid]
density = "1000 kg/m3"
viscosity = "1 cP"
[proppant]
density = "2.65 g/cm3"
mesh = "40/70"
[[schedule]]
name = "slurry"
duration = "2 min"
rate = "3 m3/min"
concentration = "1 ppa"
[numerics]
cells = 150
)", "field-wing-stream");
  const auto r = run(one_stage, stream_set);
  const rom::SlotModel ms(one_stage, stream_set);
  const double x_land = Q / (f.slot.aperture * f.slot.height) * 10.0 / ms.settling_velocity();
  CHECK(r.res.balance.flowed_out < 0.05 * r.res.balance.injected);
  const auto& hs = r.res.snapshots.back().h;
  const double x_peak = r.res.x[static_cast<std::size_t>(std::max_element(hs.begin(), hs.end()) - hs.begin())];
  INFO("landing: peak of the bank at " << x_peak << " m, U z / w_s = " << x_land << " m");
  CHECK(x_peak == Approx(x_land).epsilon(0.15));
}

TEST_CASE("perforation stream: the grains' flight from a perforation and their landing on the bank", "[rom][stream]") {
  SECTION("a uniform stream: the grain relaxes to the fluid's speed and to the settling velocity") {
    // A channel thinner than the perforation: the jet's excess is faded out at once, the fluid is the
    // floor velocity U_f everywhere. The grain leaves at U_j: u = U_f + (U_j - U_f) e^(-t/tau),
    // x = U_f t + (U_j - U_f) tau (1 - e^(-t/tau)), z = z0 - w_s (t - tau (1 - e^(-t/tau))).
    const double U_f = 0.2, U_j = 0.6, w_s = 0.2, tau = 0.04, z0 = 0.025;
    const rom::JetKinematics uniform{z0, 0.006, U_j, U_f, 0.001};
    const std::vector<double> xs{0.0, 0.004, 0.012, 0.03, 0.045};
    const auto z = rom::stream_heights(z0, uniform, w_s, tau, xs);
    REQUIRE(z.size() == xs.size());
    for (std::size_t k = 0; k < xs.size(); ++k) {
      auto x_of = [&](double t) { return U_f * t + (U_j - U_f) * tau * -std::expm1(-t / tau); };
      double t = xs[k] / U_j; // x(t) is increasing: Newton from below converges
      for (int it = 0; it < 50; ++it) t -= (x_of(t) - xs[k]) / (U_f + (U_j - U_f) * std::exp(-t / tau));
      const double fall = w_s * (t - tau * -std::expm1(-t / tau));
      CAPTURE(xs[k], t, z[k], z0 - fall);
      // Heun's steps and the linear interpolation between them: within 1e-5 m (a hundredth of a grain)
      // and 0.5 % of the fall; past the floor only that it is below it.
      if (z0 - fall >= 0) CHECK(z[k] == Approx(z0 - fall).margin(1e-5 + 5e-3 * fall));
      else CHECK(z[k] < 0);
    }
    // Below the floor the grain has landed on any bank: the rest is its height there.
    const auto far = rom::stream_heights(z0, uniform, w_s, tau, std::vector<double>{0.5, 1.0});
    CHECK(far[0] < 0);
    CHECK(far[1] == far[0]);
  }
  const auto mixed = closures::load_closure_set("default");
  REQUIRE_FALSE(mixed.perforation_stream);
  auto stream = mixed;
  stream.perforation_stream = true;
  SECTION("the seed's horizontal well (0.3 m/s through the perforation): a heap downstream of the wall") {
    const Case c = load_case("validation/cfd-dem/horizontal.toml");
    const auto rs = run(c, stream), rm = run(c, mixed);
    auto peak_x = [](const Run& r) {
      const auto& h = r.res.snapshots.back().h;
      return r.res.x[static_cast<std::size_t>(std::max_element(h.begin(), h.end()) - h.begin())];
    };
    INFO("peak of the bank: stream " << peak_x(rs) << " m, mixed " << peak_x(rm) << " m (CFD-DEM: 0.015 m)");
    CHECK(peak_x(rs) > 0.01);
    CHECK(peak_x(rm) < 0.005);
    CHECK(rs.res.balance.relative_error < 1e-12);
    CHECK(rs.res.balance.suspended < 1e-3 * rs.res.balance.injected); // the grains fly, then land on the bank
  }
  SECTION("lines that fly past the outlet leave the slot, and the balance still closes") {
    const Case c = load_case("examples/paper-slot-horizontal.toml",
                             {{"length = \"0.25 m\"", "length = \"0.03 m\""}, {"cells = 250", "cells = 30"},
                              {"duration = \"2 s\"", "duration = \"0.2 s\""}});
    const auto r = run(c, stream);
    CHECK(r.res.balance.flowed_out > 0.5 * r.res.balance.injected);
    CHECK(r.res.balance.relative_error < 1e-12);
  }
}

TEST_CASE("run warnings: a face that stands far above repose is reported", "[rom][warnings]") {
  const Case c = load_case(kPaper, {{"duration = \"2 s\"", "duration = \"0.5 s\""}});
  auto r = run(c);
  const rom::SlotModel m(r.c, r.set);
  CHECK(rom::run_warnings(m, r.res).empty()); // the paper slot's faces stand within the avalanche's onset
  const double onset_top =
      std::atan(std::tan(m.repose_angle()) + 2 * m.avalanche_onset_width()) * 180 / std::numbers::pi;
  r.res.snapshots.back().metrics.build_angle_deg = onset_top + 4.9;
  CHECK(rom::run_warnings(m, r.res).empty());
  r.res.snapshots.back().metrics.build_angle_deg = onset_top + 5.1;
  const auto w = rom::run_warnings(m, r.res);
  REQUIRE(w.size() == 1);
  CHECK_THAT(w[0], Catch::Contains("build face") && Catch::Contains("avalanche.K"));
}
