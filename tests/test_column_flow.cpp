// The bedload cell's fluid column (cfd/column_flow.hpp): analytic laminar profile between the
// faces and the floor with its convergence order, the law of the wall in a turbulent channel,
// the flow-rate drive, the momentum balance to round-off, and the grains' volume slices.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "propdune/cfd/column_coupling.hpp"
#include "propdune/cfd/column_flow.hpp"
#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/core/error.hpp"

using namespace propdune;

namespace {

/// Marches to a steady state (the largest change of u per step below tol m/s).
void march(cfd::ColumnFlow& f, double dt, const cfd::ColumnDrive& drive, int max_steps, double tol = 1e-13) {
  for (int i = 0; i < max_steps; ++i) {
    const auto before = f.velocity();
    f.step(dt, drive);
    double change = 0;
    for (std::size_t k = 0; k < before.size(); ++k) change = std::max(change, std::abs(f.velocity()[k] - before[k]));
    if (change < tol) return;
  }
}

/// Hele-Shaw between the faces, no slip at floor and top: mu u'' - 12 mu / W^2 u + G = 0,
/// u = G W^2 / (12 mu) (1 - cosh(a (z - H/2)) / cosh(a H / 2)), a = sqrt(12) / W.
double laminar_error(int cells, bool turbulence_model = false) {
  cfd::ColumnFlowSettings s;
  s.height = 0.02;
  s.cells = cells;
  s.aperture = 6e-3;
  s.turbulent = turbulence_model;
  const double G = 2.0, mu = s.viscosity;
  cfd::ColumnFlow f(s);
  march(f, 0.5, {cfd::ColumnDrive::Kind::pressure_gradient, G}, 20000, 1e-15);
  const double a = std::sqrt(12.0) / s.aperture, scale = G * s.aperture * s.aperture / (12 * mu);
  double err2 = 0, ref2 = 0;
  for (int k = 0; k < cells; ++k) {
    const double z = f.z_centre(k);
    const double exact = scale * (1 - std::cosh(a * (z - s.height / 2)) / std::cosh(a * s.height / 2));
    err2 += std::pow(f.velocity()[static_cast<std::size_t>(k)] - exact, 2);
    ref2 += exact * exact;
  }
  return std::sqrt(err2 / ref2);
}

} // namespace

TEST_CASE("column flow: the laminar profile between the faces and the floor, second order", "[cfd][column]") {
  const double e40 = laminar_error(40), e80 = laminar_error(80), e160 = laminar_error(160);
  INFO("relative L2 errors " << e40 << ", " << e80 << ", " << e160);
  CHECK(e40 < 0.02);
  CHECK(std::log2(e80 / e160) > 1.8);
  CHECK(std::log2(e40 / e80) > 1.8);
}

TEST_CASE("column flow: with the turbulence model on, a laminar Reynolds number keeps the laminar profile",
          "[cfd][column]") {
  // The same Hele-Shaw channel (Re on D_h about 50): the eddy viscosity is weighted by Churchill's
  // turbulent share, ~0 here; without that weight the mixing length would sustain itself.
  CHECK(laminar_error(80, true) < 0.01);
  CHECK(laminar_error(80, true) == Approx(laminar_error(80, false)).epsilon(1e-6));
  // The share itself: laminar below Re ~ 2000, turbulent above ~ 4000 (smooth faces).
  CHECK(closures::slot_turbulent_share(1000, 0) < 1e-6);
  CHECK(closures::slot_turbulent_share(2000, 0) < 0.01);
  CHECK(closures::slot_turbulent_share(4000, 0) > 0.99);
  CHECK(closures::slot_turbulent_share(1e5, 0) > 0.999999);
}

TEST_CASE("column flow: the law of the wall in a turbulent channel", "[cfd][column]") {
  // A channel of height H between two smooth walls, faces far apart, at Re_tau = u_tau (H/2)/nu
  // = 5000: the wall shear is G H / 2 on each wall. Viscous sublayer u+ = y+; log layer
  // u+ = ln(y+) / kappa + B with kappa = 0.41, B = 5.2 (Pope 2000, Turbulent Flows, 7.1.4), over
  // 30 < y+ < 0.1 Re_tau (the stress falls linearly to the channel's centre, so the log layer ends).
  cfd::ColumnFlowSettings s;
  s.height = 0.05;
  s.cells = 5000;
  s.aperture = 1.0;
  s.face_friction = false;
  const double nu = s.viscosity / s.density, u_tau = 5000 * nu / (s.height / 2);
  const double G = s.density * u_tau * u_tau / (s.height / 2);
  cfd::ColumnFlow f(s);
  march(f, 0.02, {cfd::ColumnDrive::Kind::pressure_gradient, G}, 20000, 1e-11);
  CHECK(f.shear_stress(0) == Approx(G * s.height / 2).epsilon(1e-6)); // steady: the walls take G H
  double worst_edge = 0, worst_log = 0;
  int in_log_layer = 0;
  for (int k = 0; k < s.cells / 2; ++k) {
    const double yp = f.z_centre(k) * u_tau / nu, upk = f.velocity()[static_cast<std::size_t>(k)] / u_tau;
    const double departure = std::abs(upk / (std::log(yp) / 0.41 + 5.2) - 1);
    if (yp < 2) CHECK(upk == Approx(yp).epsilon(0.02));
    if (yp > 30 && yp <= 50) worst_edge = std::max(worst_edge, departure); // the buffer layer's edge
    if (yp > 50 && yp < 500) {                                          // the log layer, y < 0.1 H/2
      worst_log = std::max(worst_log, departure);
      ++in_log_layer;
    }
  }
  INFO("largest relative departure from the log law: " << worst_edge << " at 30 < y+ <= 50, " << worst_log
                                                        << " at 50 < y+ < 500");
  CHECK(in_log_layer > 100);
  CHECK(worst_edge < 0.03);
  CHECK(worst_log < 0.01);
}

TEST_CASE("column flow against the ROM's channel: clear turbulent fluid, the two levels' friction agree",
          "[cfd][column][bed_shear]") {
  // The bedload cell's fluid over a smooth floor (no grains) and the ROM's channel over a smooth bank
  // (closures::partition_bed_shear, no roughness) at the same gap, aperture and flow rate per unit
  // aperture, in turbulent flow (the cell's turbulent share 1): the levels' consistency where no
  // bed takes part (docs/results.md section 6.1; with a rough bed they part in transitional flow).
  // Measured: -dp/dx of the cell over the ROM's 0.94-1.01, the floor's shear over the bank's
  // 1.00-1.16 (Einstein's equal-velocity split gives a near-square channel's bank less than the
  // resolved profile does).
  const double W = 6e-3, nu = 1e-6;
  for (const auto& [gap, q] : {std::pair{4.2e-3, 4e-3}, std::pair{4.2e-3, 2e-2}, std::pair{7e-3, 6e-3},
                              std::pair{7e-3, 2e-2}, std::pair{11.2e-3, 6e-3}, std::pair{11.2e-3, 2e-2}}) {
    CAPTURE(gap, q);
    cfd::ColumnFlowSettings s;
    s.height = gap;
    s.cells = 100;
    s.aperture = W;
    cfd::ColumnFlow f(s);
    march(f, 1e-4, {cfd::ColumnDrive::Kind::flow_rate, q}, 40000, 1e-9);
    REQUIRE(f.turbulent_share() > 0.99);
    const closures::ChannelWalls walls{W, 0.0, nu, 1.4e-3, 0.0, 0.0, 1.0};
    const closures::BedShear rom = closures::partition_bed_shear(q / gap, gap, walls);
    const double ratio_dpdx = f.pressure_gradient() / (s.density * rom.pressure_gradient_over_rho);
    const double ratio_floor = f.shear_stress(0) / (s.density * rom.tau_bank_over_rho);
    INFO("cell / ROM: -dp/dx " << ratio_dpdx << ", floor shear " << ratio_floor);
    CHECK(std::abs(ratio_dpdx - 1) < 0.08);
    CHECK(ratio_floor > 0.95);
    CHECK(ratio_floor < 1.25);
  }
}

TEST_CASE("column flow: the flow-rate drive carries the given rate in every step", "[cfd][column]") {
  cfd::ColumnFlowSettings s;
  s.height = 0.01;
  s.cells = 100;
  s.aperture = 6e-3;
  cfd::ColumnFlow f(s);
  std::vector<double> phi(100, 0.0);
  for (int k = 0; k < 30; ++k) phi[static_cast<std::size_t>(k)] = 0.55;
  f.set_solid_fraction(phi);
  const double q = 0.6 * 0.01; // m^2/s: 0.6 m/s over the open part
  for (int i = 0; i < 50; ++i) {
    const double G = f.step(1e-3, {cfd::ColumnDrive::Kind::flow_rate, q});
    CHECK(G > 0);
    CHECK(f.flow_rate() == Approx(q).epsilon(1e-12));
  }
}

TEST_CASE("column flow: momentum balance to round-off, with drag of moving grains", "[cfd][column]") {
  cfd::ColumnFlowSettings s;
  s.height = 0.01;
  s.cells = 64;
  s.aperture = 6e-3;
  cfd::ColumnFlow f(s);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<double> phi(64), K(64), KV(64);
  for (int step = 0; step < 200; ++step) {
    for (std::size_t k = 0; k < 64; ++k) {
      phi[k] = k < 20 ? 0.5 + 0.1 * U(rng) : 0.05 * U(rng);
      K[k] = k < 20 ? 1e5 * U(rng) : 1e3 * U(rng);
      KV[k] = K[k] * 0.1 * U(rng); // grains moving at up to 0.1 m/s
    }
    f.set_solid_fraction(phi);
    f.set_drag(K, KV);
    f.step(2e-4, {cfd::ColumnDrive::Kind::flow_rate, 4e-3});
    const auto& b = f.balance();
    CHECK(std::abs(b.residual()) < 1e-12 * std::abs(b.driving));
  }
  // Steady, grains at rest in the bed: the storage vanishes and the balance still closes.
  std::fill(KV.begin(), KV.end(), 0.0);
  f.set_drag(K, KV);
  march(f, 0.05, {cfd::ColumnDrive::Kind::flow_rate, 4e-3}, 20000, 1e-14);
  const auto& b = f.balance();
  CHECK(std::abs(b.storage) < 1e-9 * b.driving);
  CHECK(b.driving == Approx(b.floor_shear + b.top_shear + b.face_friction + b.drag).epsilon(1e-9));
}

TEST_CASE("column flow: a grain's volume slices", "[cfd][column]") {
  cfd::ColumnFlowSettings s;
  s.height = 0.01;
  s.cells = 50; // 0.2 mm cells, grains of 1.4 mm
  s.aperture = 6e-3;
  cfd::ColumnFlow f(s);
  const double r = 0.7e-3, V = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (double z : {3.3e-3, 5.0e-3, 0.2e-3, -1e-3, 9.9e-3, 12e-3}) {
    const auto sl = f.sphere_slices(z, r);
    double sum = 0;
    for (double v : sl.volume) {
      CHECK(v >= 0);
      sum += v;
    }
    CHECK(sum == Approx(V).epsilon(1e-12));
  }
  // Symmetric about a face: a centre on the face 5 mm splits its volume in mirrored slices.
  const auto sl = f.sphere_slices(5.0e-3, r);
  for (std::size_t i = 0; i < sl.volume.size(); ++i)
    CHECK(sl.volume[i] == Approx(sl.volume[sl.volume.size() - 1 - i]).epsilon(1e-9));
  CHECK_THROWS_AS(cfd::ColumnFlow([] {
                    cfd::ColumnFlowSettings b;
                    b.height = 0.01;
                    b.cells = 1;
                    b.aperture = 6e-3;
                    return b;
                  }()),
                  InputError);
}

TEST_CASE("column coupling: the grains' volume and drag, momentum exchanged to round-off", "[cfd][column]") {
  cfd::ColumnFlowSettings s;
  s.height = 0.01;
  s.cells = 100; // 0.1 mm cells, grains of about 1.4 mm
  s.aperture = 6e-3;
  cfd::ColumnFlow flow(s);
  const double Lx = 0.02, A = Lx * s.aperture;
  dem::Particles p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  double volume = 0;
  for (int i = 0; i < 60; ++i) { // a loose layer near the floor, moving slowly
    const double r = 0.6e-3 + 0.2e-3 * U(rng);
    p.x.emplace_back(Lx * U(rng), s.aperture * U(rng), r + 2e-3 * U(rng));
    p.v.emplace_back(0.05 * U(rng), 0.01 * (U(rng) - 0.5), 0.01 * (U(rng) - 0.5));
    p.radius.push_back(r);
    p.f_ext.emplace_back(0, 0, 0);
    volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  cfd::ColumnCoupling coupling({A, cfd::DragForm::gidaspow, 0.9});
  for (int step = 0; step < 20; ++step) {
    coupling.grains_to_fluid(p, flow);
    double held = 0;
    for (double f : flow.solid_fraction()) held += f * A * flow.dz();
    CHECK(held == Approx(volume).epsilon(1e-12)); // no cell reached the cap
    flow.step(5e-4, {cfd::ColumnDrive::Kind::flow_rate, 3e-3});
    const double on_grains = coupling.fluid_to_grains(p, flow, dem::Vec3(0, 0, -9.81));
    INFO("step " << step << ": drag on the grains " << on_grains << " N, from the fluid "
                 << flow.balance().drag * A << " N");
    CHECK(on_grains == Approx(flow.balance().drag * A).epsilon(1e-11));
    CHECK(std::abs(flow.balance().residual()) < 1e-12 * flow.balance().driving);
  }
  // A grain at rest: no drag across the flow, buoyancy rho_f V g up, and downstream the drag of
  // the flow over it plus the driving pressure gradient on its volume.
  p.v[0] = dem::Vec3(0, 0, 0);
  coupling.grains_to_fluid(p, flow);
  flow.step(5e-4, {cfd::ColumnDrive::Kind::flow_rate, 3e-3});
  coupling.fluid_to_grains(p, flow, dem::Vec3(0, 0, -9.81));
  const double r0 = p.radius[0], V0 = 4.0 / 3.0 * std::numbers::pi * r0 * r0 * r0;
  CHECK(p.f_ext[0].z() == Approx(1000 * V0 * 9.81).epsilon(1e-12));
  CHECK(p.f_ext[0].y() == 0);
  CHECK(p.f_ext[0].x() > V0 * flow.pressure_gradient());
  dem::Particles fewer = p;
  fewer.x.pop_back();
  fewer.v.pop_back();
  fewer.radius.pop_back();
  fewer.f_ext.pop_back();
  CHECK_THROWS_AS(coupling.fluid_to_grains(fewer, flow, dem::Vec3(0, 0, -9.81)), SolverError);
}
