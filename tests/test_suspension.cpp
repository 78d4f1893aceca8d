// The suspension's vertical structure (docs/design.md section 2.3.8): the cloud profile family, and
// the ROM's settling of an injected slurry over a flat bed that does not erode against a resolved
// x-z advection-settling-diffusion solve written here (no ROM code shared with it).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "propdune/closures/closure_set.hpp"
#include "propdune/closures/suspension_profile.hpp"
#include "propdune/rom/model.hpp"
#include "propdune/rom/simulate.hpp"
#include "rom_fixtures.hpp"

using namespace propdune;
using propdune::test::load_case;

namespace {

/// Mean height and bank / top values over the mean of c(s) = 1 (s <= a), exp(-(s - a) / l) above,
/// on [0, 1], by the midpoint rule on a fine grid (independent of the closed forms of the library).
struct Quadrature {
  double mean_height, bed_ratio, top_ratio;
};
Quadrature integrate_profile(double a, double l) {
  const int n = 200000;
  double m0 = 0, m1 = 0;
  auto c = [&](double s) { return s <= a ? 1.0 : (l > 0 ? std::exp(-(s - a) / l) : 0.0); };
  for (int k = 0; k < n; ++k) {
    const double s = (k + 0.5) / n;
    m0 += c(s) / n;
    m1 += s * c(s) / n;
  }
  return {m1 / m0, 1.0 / m0, c(1.0) / m0};
}

} // namespace

TEST_CASE("cloud profile: the family's moments, its limits and the equilibrium", "[closures][suspension]") {
  using closures::cloud_profile;
  for (double lambda : {0.0, 0.003, 0.05, 0.3, 2.0}) {
    for (double zeta : {0.01, 0.05, 0.15, 0.3, 0.45, 0.499}) {
      CAPTURE(lambda, zeta);
      const auto p = cloud_profile(zeta, lambda);
      REQUIRE(p.uniform_height >= 0.0);
      REQUIRE(p.uniform_height <= 1.0);
      const Quadrature q = integrate_profile(p.uniform_height, p.tail_length);
      CHECK(q.mean_height == Approx(zeta).epsilon(1e-4));           // the inversion holds the moment
      CHECK(p.bed_ratio == Approx(q.bed_ratio).epsilon(1e-4));
      CHECK(p.top_ratio == Approx(q.top_ratio).epsilon(1e-3).margin(1e-9));
      if (p.uniform_height > 0) { // the tail length of a cloud that still has its uniform part
        // The matched edge's length l_e, the root of l_e^2 + 2 lambda l_e = 2 lambda (1 - a) (the header).
        const double a = p.uniform_height, edge = 2 * lambda * (1 - a);
        const double l_edge = -lambda + std::sqrt(lambda * lambda + edge);
        CHECK(p.tail_length == Approx(std::sqrt(lambda * lambda + edge * a / (a + l_edge))).margin(1e-12));
      }
      if (lambda > 0 && lambda <= 1) { // a start guess changes the root by no more than rounding
        for (double guess : {0.0, 0.5, 1.0}) {
          const auto pg = cloud_profile(zeta, lambda, guess);
          CHECK(pg.bed_ratio == Approx(p.bed_ratio).epsilon(1e-12));
          CHECK(pg.uniform_height == Approx(p.uniform_height).margin(1e-11));
        }
      }
    }
  }
  // No mixing: a top-hat of height 2 zeta, whose bank value is the cloud's own concentration.
  CHECK(cloud_profile(0.2, 0.0).bed_ratio == Approx(2.5).epsilon(1e-12));
  CHECK(cloud_profile(0.2, 0.0).top_ratio == 0.0);
  // A uniform cloud, and above it the C1 continuation to a cloud at the top.
  CHECK(cloud_profile(0.5, 0.1).bed_ratio == Approx(1.0));
  CHECK(cloud_profile(0.75, 0.1).bed_ratio == Approx(0.5));
  const double slope_below = (cloud_profile(0.5 - 1e-4, 0.1).bed_ratio - 1.0) / -1e-4;
  CHECK(slope_below == Approx(-2.0).epsilon(0.02));
  // The equilibrium (settling against mixing, w_s c + eps dc/dz = 0): the exponential profile.
  for (double lambda : {0.02, 0.2, 1.0}) {
    CAPTURE(lambda);
    const double zeta_eq = closures::exponential_mean_height(lambda);
    const auto p = cloud_profile(zeta_eq, lambda);
    CHECK(p.uniform_height == Approx(0.0).margin(1e-6));
    CHECK(p.tail_length == Approx(lambda).epsilon(1e-5));
    CHECK(p.bed_ratio == Approx(closures::exponential_bed_ratio(lambda)).epsilon(1e-5));
    CHECK(integrate_profile(0.0, lambda).mean_height == Approx(zeta_eq).epsilon(1e-5));
  }
  // Monotone: a lower cloud settles faster, at every mixing.
  for (double lambda : {0.0, 0.01, 0.1, 1.0}) {
    double last = INFINITY;
    for (double zeta = 0.01; zeta < 0.5; zeta += 0.01) {
      const double r = cloud_profile(zeta, lambda).bed_ratio;
      CHECK(r <= last);
      last = r;
    }
  }
}

namespace {

/// The resolved reference: plug flow U over a flat bed that does not erode, settling w and a
/// constant diffusivity eps, fluid entering mixed at c_in over the gap G. Without x-diffusion the
/// steady x-z problem U dc/dx = w dc/dz + eps d2c/dz2 is a 1-D z problem in t = x / U: solved on
/// nz finite volumes, settling as an exact shift of one cell per step (dt = dz / w, no numerical
/// diffusion), then implicit diffusion (tridiagonal, no flux through the top; the bed takes what
/// settles onto it and gives nothing back). Returns the deposition rate per bed area (m/s of grain
/// volume per unit c_in) at x_k = U t_k on the grid t_k = k dt, and the fraction still suspended.
struct Reference {
  std::vector<double> x, deposition, suspended;
};
Reference resolved_reference(double U, double G, double w, double eps, double length, int nz = 4000) {
  const double dz = G / nz, dt = dz / w;
  std::vector<double> c(nz, 1.0), lower(nz), diag(nz), upper(nz), cp(nz), dp(nz);
  const double r = eps * dt / (dz * dz);
  Reference ref;
  for (double t = 0; U * t <= length * (1 + 1e-12); t += dt) {
    double total = 0;
    for (double v : c) total += v * dz;
    ref.x.push_back(U * t);
    ref.deposition.push_back(w * c[0]);
    ref.suspended.push_back(total / G);
    // Settling: every cell's content moves one cell down; the bottom cell's lands on the bed.
    std::rotate(c.begin(), c.begin() + 1, c.end());
    c[nz - 1] = 0.0;
    if (r > 0) { // (1 - r delta^2) c_new = c, zero-flux ends: Thomas algorithm
      for (int k = 0; k < nz; ++k) {
        lower[k] = k > 0 ? -r : 0.0;
        upper[k] = k < nz - 1 ? -r : 0.0;
        diag[k] = 1.0 + (k > 0 ? r : 0.0) + (k < nz - 1 ? r : 0.0);
      }
      cp[0] = upper[0] / diag[0];
      dp[0] = c[0] / diag[0];
      for (int k = 1; k < nz; ++k) {
        const double den = diag[k] - lower[k] * cp[k - 1];
        cp[k] = upper[k] / den;
        dp[k] = (c[k] - lower[k] * dp[k - 1]) / den;
      }
      c[nz - 1] = dp[nz - 1];
      for (int k = nz - 2; k >= 0; --k) c[k] = dp[k] - cp[k] * c[k + 1];
    }
  }
  return ref;
}

double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t k = static_cast<std::size_t>(it - xs.begin());
  const double f = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
  return ys[k - 1] + f * (ys[k] - ys[k - 1]);
}

} // namespace

TEST_CASE("ROM suspension: an injected slurry over a flat bed against a resolved x-z solve, from no to strong mixing",
          "[rom][suspension]") {
  // The seed slot's grains and fluid, a dilute slurry (c_in = 1e-4: the bed grows by < 0.2 % of the
  // gap, the flat bed of the reference), no bedload, no resuspension, no avalanche.
  auto set = closures::load_closure_set("default");
  set.suspension_profile = closures::SuspensionProfile::cloud;
  set.saltation_K = 0;
  set.creep_K = 0;
  set.entrainment_scale = 0;
  set.avalanche_K = 0;
  set.inflow_clears_inlet = false; // the bed takes what lands on it, at the inlet too
  struct Mixing {
    const char* name;
    double velocity; // m/s, inlet (empty slot)
    double peclet;   // w_s G / eps; 0: what the flow gives (laminar here: no mixing)
    double l2_tolerance;
  };
  // The issue asks for 5 % on the deposit at no, weak and strong mixing; measured 3.4 % (laminar)
  // and 2.0, 1.5, 1.9, 1.6 % at Pe = 100, 20, 6, 2. The mixing cases are held to 3 %, which the tail
  // damped by a alone (l^2 = lambda^2 + 2 lambda a (1 - a): 6.3 and 4.3 % at Pe = 100 and 20) and the
  // older, narrower tail (lambda^2 + lambda a (1 - a): 7.5, 6.1, 3.9 %) both fail.
  for (const Mixing mix : {Mixing{"none (laminar)", 0.05, 0, 0.05}, Mixing{"very weak", 1.0, 100, 0.03},
                           Mixing{"weak", 1.0, 20, 0.03}, Mixing{"moderate", 1.0, 6, 0.03},
                           Mixing{"strong", 1.0, 2, 0.03}}) {
    CAPTURE(mix.name);
    const std::string rate = "inlet_velocity = \"" + std::to_string(mix.velocity) + " m/s\"";
    auto case_of = [&](double length, int cells, double duration) {
      return load_case("examples/paper-slot-vertical.toml",
                       {{"length = \"0.25 m\"", "length = \"" + std::to_string(length) + " m\""},
                        {"inlet_velocity = \"0.3 m/s\"", rate},
                        {"concentration = \"20 % sand ratio\"", "concentration = 1e-4"},
                        {"duration = \"2 s\"", "duration = \"" + std::to_string(duration) + " s\""},
                        {"cells = 250", "cells = " + std::to_string(cells) + "\nrel_tol = 1e-6"},
                        {"output_interval = \"0.25 s\"", "output_interval = \"" + std::to_string(duration / 4) + " s\""}});
    };
    // The flow's diffusivity over the empty slot, scaled to the Peclet number of the case.
    Case probe = case_of(1.0, 10, 1.0);
    const double Q = probe.schedule[0].rate, G = probe.slot.height;
    const double U = Q / (probe.slot.aperture * G);
    double eps = 0;
    {
      const rom::SlotModel m(probe, set);
      const double eps1 = m.local(0.0, 0.0, Q, 0.5).mixing;
      if (mix.peclet > 0) {
        REQUIRE(eps1 > 0);
        set.suspension_diffusivity *= m.settling_velocity() * G / (mix.peclet * eps1);
      } else {
        REQUIRE(eps1 * 1e4 < m.settling_velocity() * G); // laminar: Pe > 1e4, ballistic
      }
    }
    const double w = rom::SlotModel(probe, set).settling_velocity();
    // Two settling lengths U G / w_s; the steady state between 2 and 4 transits of the slot.
    const double settling_length = U * G / w, L = 2.0 * settling_length, transit = L / U;
    const Case c = case_of(L, 400, 4.0 * transit);
    const rom::SlotModel model(c, set);
    eps = model.local(0.0, 0.0, Q, 0.5 * L).mixing;
    CAPTURE(U, w, eps, w * G / std::max(eps, 1e-300));
    rom::SimulateOptions opt;
    opt.extra_output_times = {2.0 * transit};
    const rom::SimulationResult res = rom::simulate(model, c, opt);
    const rom::Snapshot* s2 = nullptr;
    for (const auto& s : res.snapshots)
      if (std::abs(s.t - 2.0 * transit) < 1e-9 * transit) s2 = &s;
    REQUIRE(s2 != nullptr);
    const rom::Snapshot& s4 = res.snapshots.back();
    REQUIRE(s4.t == Approx(4.0 * transit));
    // Mass closes to round-off.
    CHECK(res.balance.relative_error < 1e-10);

    // The deposition rate over the steady window, per unit c_in, against the reference's.
    const Reference ref = resolved_reference(U, G, w, eps, L);
    const double c_in = c.schedule[0].concentration;
    double num = 0, den = 0;
    for (int i = 0; i < model.cells(); ++i) {
      const double rate_rom = model.packing() * (s4.h[i] - s2->h[i]) / (2.0 * transit) / c_in;
      const double rate_ref = interpolate(ref.x, ref.deposition, model.x_center(i));
      num += (rate_rom - rate_ref) * (rate_rom - rate_ref);
      den += rate_ref * rate_ref;
    }
    const double l2 = std::sqrt(num / den);
    // The share that leaves the slot: the outlet cell's suspension over the inflow's, steady.
    const double out_rom = s4.c.back() / c_in;
    const double out_ref = ref.suspended.back();
    INFO("deposit L2 error " << l2 << "; share out ROM " << out_rom << ", reference " << out_ref);
    CHECK(l2 < mix.l2_tolerance);
    CHECK(std::abs(out_rom - out_ref) < 0.005); // the 0.02; measured 0.003 at most
  }
}
