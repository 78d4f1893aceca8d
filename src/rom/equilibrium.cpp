// Instant equilibrium estimate and classic criteria (see equilibrium.hpp).
#include "propdune/rom/equilibrium.hpp"

#include <cmath>
#include <functional>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/core/root_find.hpp"

namespace propdune::rom {
namespace {

/// The estimator's roots (bank height, criteria) in m: 1e-14 m absolute, 1e-12 relative.
constexpr RootTolerances kHeightTolerance{1e-14, 1e-12};

/// The estimator's root finder, its failures named as the estimator's.
double height_root(const std::function<double(double)>& f, double lo, double hi, std::string_view what) {
  return brent_root(f, lo, hi, kHeightTolerance, fmt::format("equilibrium: {}", what));
}

} // namespace

EquilibriumEstimate estimate_equilibrium(const SlotModel& model, const Case& c, std::optional<int> stage) {
  int k = 0;
  if (stage) {
    k = *stage;
  } else {
    while (k < static_cast<int>(c.schedule.size()) && c.schedule[k].concentration <= 0) ++k;
    if (k == static_cast<int>(c.schedule.size())) k = 0;
  }
  if (k < 0 || k >= static_cast<int>(c.schedule.size()))
    throw InputError(fmt::format("equilibrium: stage {} does not exist (1 .. {})", k + 1, c.schedule.size()));
  const Stage& s = c.schedule[k];
  const double Q = s.rate, W = c.slot.aperture, H = c.slot.height, L = c.slot.length;
  const double x_far = L; // far from a perforation jet

  EquilibriumEstimate e{};
  e.stage = k;
  e.injected_flux = Q * s.concentration;
  auto capacity = [&](double h) {
    const LocalTransport lt = model.local(h, 0.0, Q, x_far);
    const double ceq = model.equilibrium_concentration(lt, h);
    return W * (lt.q_salt + lt.q_creep) + Q * ceq;
  };
  const double h_top = model.plug_height();
  auto excess = [&](double h) { return capacity(h) - e.injected_flux; };
  if (Q <= 0 || e.injected_flux <= 0 || excess(0.0) >= 0) {
    e.regime = EquilibriumRegime::no_bank;
    e.height = 0;
  } else if (excess(h_top) < 0) {
    e.regime = EquilibriumRegime::screen_out;
    e.height = h_top;
  } else {
    e.regime = EquilibriumRegime::bank;
    e.height = height_root(excess, 0.0, h_top, "the bedload balance");
  }
  // The flow state at the root (for a no-bank answer too: the thin bed the flow keeps moving).
  const LocalTransport lt = model.local(e.height, 0.0, Q, x_far);
  if (e.regime == EquilibriumRegime::bank && e.height < model.availability_height()) {
    // A "bank" thinner than the mobile layer is a bed the flow keeps in motion: no bank.
    e.regime = EquilibriumRegime::no_bank;
    e.height = 0.0;
  }
  e.height_fraction = e.height / H;
  e.velocity = lt.U;
  e.shear_velocity = lt.u_star;
  e.shields = lt.theta;
  e.critical_shields = lt.theta_c;
  e.bedload_flux = W * (lt.q_salt + lt.q_creep);
  e.saltation_share = e.bedload_flux > 0 ? W * lt.q_salt / e.bedload_flux : 0.0;
  e.suspended_flux = Q * model.equilibrium_concentration(lt, e.height);
  const double U0 = Q / (W * H);
  e.settling_length = U0 * H / model.settling_velocity();
  e.time_to_equilibrium = e.injected_flux > 0
                              ? model.packing() * W * e.height * std::min(L, e.settling_length) / e.injected_flux
                              : 0.0;

  // Classic criteria: each gives a velocity over the bank; U = Q / (W (H - h)) gives the bank.
  // The root is sought on h in [-10 H, h_top]: a "negative bank" (an open channel taller than
  // the slot) finds the criterion's velocity even when the flow over the empty slot already
  // exceeds it; the bank height is then reported as none.
  auto criterion = [&](std::string name, std::string ref, const std::function<double(double)>& g,
                       const std::function<double(double)>& velocity) {
    Criterion cr{std::move(name), std::move(ref), 0.0, std::nullopt, ""};
    const double lo = -10.0 * H;
    if (Q <= 0 || g(lo) >= 0 || g(h_top) < 0) {
      cr.velocity = Q > 0 && g(h_top) < 0 ? velocity(h_top) : 0.0;
      cr.note = Q <= 0 ? "no flow" : g(h_top) < 0 ? "not reached below the slot top" : "out of bracket";
      e.criteria.push_back(cr);
      return;
    }
    const double h = height_root(g, lo, h_top, cr.name);
    cr.velocity = velocity(h);
    if (h >= 0) cr.bank_height = h;
    else cr.note = "already exceeded over the empty slot";
    e.criteria.push_back(cr);
  };
  auto channel_velocity = [&](double h) { return model.local(h, 0.0, Q, x_far).U; };
  // Clear fluid starts to move the bank surface: theta = theta_c on a flat bank.
  criterion("clear-fluid erosion threshold (theta = theta_c)",
            "Soulsby & Whitehouse 1997, scaled by the bank friction angle",
            [&](double h) {
              const LocalTransport l = model.local(h, 0.0, Q, x_far);
              return l.theta - l.theta_c;
            },
            channel_velocity);
  // Kern et al. (1959): the bank grows until the velocity over it reaches an equilibrium
  // velocity at which it carries the arriving sand; taken here at the suspension criterion
  // u* = w_s (Bagnold 1966), where turbulence keeps the grains off the bank.
  criterion("equilibrium velocity, suspension criterion u* = w_s (Kern's view)",
            "Kern, Perkins & Wyant 1959 (JPT 11(7)); Bagnold 1966 (USGS PP 422-I)",
            [&](double h) { return model.local(h, 0.0, Q, x_far).u_star - model.settling_velocity(); },
            channel_velocity);
  // Durand (1952) limit deposition velocity of a settling slurry in a conduit:
  // V_D = F_L sqrt(2 g D_h (s - 1)), F_L = 1.34 (coarse sand, c > 5 %), on the open channel's
  // hydraulic diameter.
  const double g0 = c.numerics.gravity, sm1 = c.proppant.density / c.fluid.density - 1.0;
  auto VD = [&](double h) {
    const double gap = H - h, Dh = 2 * W * gap / (W + gap);
    return 1.34 * std::sqrt(2 * g0 * Dh * sm1);
  };
  criterion("slurry deposition-velocity limit (Durand)", "Durand 1952; F_L = 1.34",
            [&](double h) { return Q / (W * (H - h)) - VD(h); }, VD);
  return e;
}

} // namespace propdune::rom
