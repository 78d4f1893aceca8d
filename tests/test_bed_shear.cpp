// Tests of the bank's share of the friction (src/closures/bed_shear.cpp, docs/design.md 2.2.1):
// the exact laminar duct against Shah & London's published f Re and against a finite-volume solve
// written here; the partition's limits (equal walls, wide channel); a duct with one rough and
// three smooth walls against a resolved mixing-length solve written here; the table against the
// solve. Nothing in the reference solves is shared with the code under test.
#include <catch2/catch.hpp>

#include <Eigen/Sparse>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <vector>

#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/laws.hpp"

using namespace propdune::closures;

namespace {

double rel_err(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

/// Steady fully developed duct flow, nu_eff(y, z) d2u = -g on [0, W] x [0, G], u = 0 on the
/// sides: cell-centred finite volumes on a tensor grid (faces given), face diffusivity the
/// harmonic mean of its cells', and the wall face's given per side. Returns the velocity field and
/// the mean shear (as tau / rho) on each side: bottom (z = 0, the bank), top, left, right.
struct DuctGrid {
  std::vector<double> yf, zf; // face coordinates, y across the aperture, z across the gap
  int ny() const { return static_cast<int>(yf.size()) - 1; }
  int nz() const { return static_cast<int>(zf.size()) - 1; }
  double yc(int i) const { return 0.5 * (yf[i] + yf[i + 1]); }
  double zc(int k) const { return 0.5 * (zf[k] + zf[k + 1]); }
};

/// Faces of [0, L] packed geometrically towards both ends (first cell h0, ratio r, uniform where
/// the geometric cells would exceed the uniform size).
std::vector<double> packed_faces(double L, int n, double h0) {
  // Find the ratio r with 2 h0 (r^(n/2) - 1)/(r - 1) = L by bisection (n even).
  const int half = n / 2;
  double lo = 1.0 + 1e-12, hi = 2.0;
  for (int it = 0; it < 200; ++it) {
    const double r = 0.5 * (lo + hi);
    const double len = 2.0 * h0 * (std::pow(r, half) - 1.0) / (r - 1.0);
    (len > L ? hi : lo) = r;
  }
  const double r = 0.5 * (lo + hi);
  std::vector<double> f(n + 1);
  f[0] = 0;
  double h = h0;
  for (int i = 0; i < half; ++i, h *= r) f[i + 1] = f[i] + h;
  for (int i = half; i < n; ++i) f[i + 1] = L - f[n - i - 1];
  f[n] = L;
  return f;
}

std::vector<double> uniform_faces(double L, int n) {
  std::vector<double> f(n + 1);
  for (int i = 0; i <= n; ++i) f[i] = L * i / n;
  return f;
}

struct DuctSolution {
  std::vector<double> u; // per cell, row-major in y
  std::array<double, 4> wall_shear{}; // bottom, top, left, right: mean tau / rho
  double flow = 0; // m^3/s
};

/// nu_cell: diffusivity per cell; nu_wall: the wall face's diffusivity per side and position
/// (bottom/top indexed by y cell, left/right by z cell).
template <class WallNu>
DuctSolution solve_duct(const DuctGrid& g, const std::vector<double>& nu_cell, WallNu nu_wall, double source) {
  const int ny = g.ny(), nz = g.nz(), n = ny * nz;
  auto id = [&](int i, int k) { return k * ny + i; };
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(5 * static_cast<std::size_t>(n));
  Eigen::VectorXd b(n);
  auto wall_conductance = [](double nu, double dist) { return nu / dist; };
  for (int k = 0; k < nz; ++k) {
    for (int i = 0; i < ny; ++i) {
      const double hy = g.yf[i + 1] - g.yf[i], hz = g.zf[k + 1] - g.zf[k];
      const int p = id(i, k);
      double diag = 0;
      auto neighbour = [&](int q, double nu_q, double dist, double area) {
        const double nu_f = 2.0 * nu_cell[p] * nu_q / (nu_cell[p] + nu_q);
        const double c = nu_f / dist * area;
        diag += c;
        t.emplace_back(p, q, -c);
      };
      if (i > 0) neighbour(id(i - 1, k), nu_cell[id(i - 1, k)], g.yc(i) - g.yc(i - 1), hz);
      else diag += wall_conductance(nu_wall(2, k), 0.5 * hy) * hz;
      if (i < ny - 1) neighbour(id(i + 1, k), nu_cell[id(i + 1, k)], g.yc(i + 1) - g.yc(i), hz);
      else diag += wall_conductance(nu_wall(3, k), 0.5 * hy) * hz;
      if (k > 0) neighbour(id(i, k - 1), nu_cell[id(i, k - 1)], g.zc(k) - g.zc(k - 1), hy);
      else diag += wall_conductance(nu_wall(0, i), 0.5 * hz) * hy;
      if (k < nz - 1) neighbour(id(i, k + 1), nu_cell[id(i, k + 1)], g.zc(k + 1) - g.zc(k), hy);
      else diag += wall_conductance(nu_wall(1, i), 0.5 * hz) * hy;
      t.emplace_back(p, p, diag);
      b[p] = source * hy * hz;
    }
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
  REQUIRE(ldlt.info() == Eigen::Success);
  const Eigen::VectorXd u = ldlt.solve(b);
  DuctSolution s;
  s.u.assign(u.data(), u.data() + n);
  const double W = g.yf.back(), G = g.zf.back();
  for (int i = 0; i < ny; ++i) {
    const double hy = g.yf[i + 1] - g.yf[i];
    s.wall_shear[0] += nu_wall(0, i) * u[id(i, 0)] / (0.5 * (g.zf[1] - g.zf[0])) * hy / W;
    s.wall_shear[1] += nu_wall(1, i) * u[id(i, nz - 1)] / (0.5 * (g.zf[nz] - g.zf[nz - 1])) * hy / W;
  }
  for (int k = 0; k < nz; ++k) {
    const double hz = g.zf[k + 1] - g.zf[k];
    s.wall_shear[2] += nu_wall(2, k) * u[id(0, k)] / (0.5 * (g.yf[1] - g.yf[0])) * hz / G;
    s.wall_shear[3] += nu_wall(3, k) * u[id(ny - 1, k)] / (0.5 * (g.yf[ny] - g.yf[ny - 1])) * hz / G;
  }
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < ny; ++i) s.flow += u[id(i, k)] * (g.yf[i + 1] - g.yf[i]) * (g.zf[k + 1] - g.zf[k]);
  return s;
}

} // namespace

TEST_CASE("laminar duct: f Re of Shah & London (1978) for rectangular ducts", "[closures][bed_shear]") {
  // Shah, R. K. & London, A. L. (1978), "Laminar Flow Forced Convection in Ducts", Academic Press,
  // Table 42 (Fanning f Re x 4 = Darcy): aspect 1: 56.908, 1/2: 62.192, 1/4: 72.932, 1/8: 82.347,
  // 0: 96. Published to 5 digits: 2e-4 relative.
  struct Row {
    double aspect, f_re;
  };
  for (const Row r : {Row{1.0, 56.908}, Row{0.5, 62.192}, Row{0.25, 72.932}, Row{0.125, 82.347}}) {
    CHECK(rel_err(laminar_duct_shear(1.0, r.aspect).f_re(1.0, r.aspect), r.f_re) < 2e-4);
    CHECK(rel_err(laminar_duct_shear(r.aspect, 1.0).f_re(r.aspect, 1.0), r.f_re) < 2e-4); // either way round
  }
  CHECK(rel_err(laminar_duct_shear(1.0, 1e4).f_re(1.0, 1e4), 96.0) < 1e-3);
  // A square has four equal sides; a thin slot's end wall carries 7 zeta(3) / pi^3 / (1/2) of the
  // faces' shear (the series' closed limit): 0.54305.
  const LaminarDuct sq = laminar_duct_shear(2.0, 2.0);
  CHECK(rel_err(sq.shear_w_sides, sq.shear_g_sides) < 1e-12);
  const LaminarDuct thin = laminar_duct_shear(1.0, 1e3);
  CHECK(rel_err(thin.shear_w_sides / thin.shear_g_sides, 7.0 * 1.2020569031595942 / std::pow(M_PI, 3) * 2.0) < 1e-3);
}

TEST_CASE("laminar duct: the series' side shears and flow against a finite-volume solve", "[closures][bed_shear]") {
  // Second-order FV on 160 x 160 uniform cells: the side means and the flow agree to ~1e-4; 2e-3
  // holds them with margin (the wall gradient from the half-cell is first-order there).
  for (const double G : {0.5, 1.0, 3.0}) {
    const double W = 1.0;
    DuctGrid g{uniform_faces(W, 160), uniform_faces(G, 160)};
    const std::vector<double> nu(static_cast<std::size_t>(g.ny()) * g.nz(), 1.0);
    const DuctSolution s = solve_duct(g, nu, [](int, int) { return 1.0; }, 1.0);
    const LaminarDuct d = laminar_duct_shear(W, G);
    INFO("G / W = " << G);
    CHECK(rel_err(s.flow, d.flow) < 2e-3);
    CHECK(rel_err(s.wall_shear[0], d.shear_w_sides) < 5e-3);
    CHECK(rel_err(s.wall_shear[2], d.shear_g_sides) < 5e-3);
  }
}

TEST_CASE("partition: equal walls give one shear, and a wide channel recovers the wall-only law", "[closures][bed_shear]") {
  const double nu = 1e-6;
  // A square duct with every wall smooth, fully turbulent: each class at the mean hydraulic
  // radius, tau = Churchill's f (laminar constant 56.91, negligible at Re 1e5) U^2 / 8.
  {
    const double W = 0.01, U = 10.0; // Re = 1e5
    const ChannelWalls c{W, 0.0, nu, 1e-3, 0.0, 0.0, 1.0};
    const BedShear b = partition_bed_shear(U, W, c);
    CHECK(rel_err(b.tau_bank_over_rho, b.tau_walls_over_rho) < 1e-9);
    CHECK(rel_err(b.bank_hydraulic_radius, W / 4) < 1e-8);
    const double f = churchill_friction(U * W / nu, 0.0, 56.908, U * W / nu).f;
    CHECK(rel_err(b.tau_bank_over_rho, f * U * U / 8) < 1e-9);
  }
  // Wide channel (W = 1e4 G), bank and top alike: the faces drop out and the bank's shear is the
  // parallel-plate law on D_h = 2 G: laminar, transitional and turbulent, smooth and rough.
  for (const double Re : {500.0, 3000.0, 1e5}) {
    for (const double k : {0.0, 1e-5}) {
      const double G = 1e-3, W = 1e4 * G, Dh = 2.0 * W * G / (W + G), U = Re * nu / Dh;
      const ChannelWalls c{W, k, nu, k, 1.0, 0.0, 1.0}; // bank roughness k_b = 1 x d = k
      const BedShear b = partition_bed_shear(U, G, c);
      INFO("Re " << Re << ", k_s " << k);
      CHECK(rel_err(b.tau_bank_over_rho, darcy_friction_slot(Re, k / Dh) * U * U / 8) < 2e-3);
    }
  }
}

TEST_CASE("partition: a rough bank takes a larger share, the faces a smaller one", "[closures][bed_shear]") {
  // The seed slot: 6 mm aperture, 7 mm gap over a bank of 1.4 mm grains, 1 m/s (Re 6500).
  const double W = 6e-3, G = 7e-3, U = 1.0, nu = 1e-6, d = 1.4e-3;
  const ChannelWalls smooth{W, 0.0, nu, d, 0.0, 0.0, 1.0};
  const ChannelWalls rough{W, 0.0, nu, d, 2.5, 0.0, 1.0};
  const BedShear s = partition_bed_shear(U, G, smooth), r = partition_bed_shear(U, G, rough);
  CHECK(r.tau_bank_over_rho > 2.0 * s.tau_bank_over_rho); // k_s / 4 R_b ~ 0.4: fully rough
  CHECK(r.bank_hydraulic_radius > s.bank_hydraulic_radius); // the bank's sub-area grew, the walls' shrank
  CHECK(r.pressure_gradient_over_rho > s.pressure_gradient_over_rho);
  // Force balance of the channel: G_p A = tau_b P_b + tau_w P_w.
  for (const BedShear& b : {s, r}) {
    CHECK(rel_err(b.pressure_gradient_over_rho * W * G, b.tau_bank_over_rho * W + b.tau_walls_over_rho * (2 * G + W)) < 1e-10);
  }
  // Laminar (Re 0.5): the exact duct, whatever the roughness.
  const double u_lam = 0.5 * nu * (W + G) / (2 * W * G);
  const LaminarDuct lam = laminar_duct_shear(W, G);
  const double Gp = nu * u_lam * W * G / lam.flow;
  CHECK(rel_err(partition_bed_shear(u_lam, G, rough).tau_bank_over_rho, Gp * lam.shear_w_sides) < 1e-12);
}

namespace {

/// Resolved turbulent flow in a square duct of side L at mean velocity U: Prandtl's mixing length
/// to the nearest wall with Nikuradse's pipe profile l / delta = 0.14 - 0.08 (1 - y/delta)^2 -
/// 0.06 (1 - y/delta)^4 (delta = L / 2; l -> 0.4 y at a wall), van Driest damping (A+ = 26) at
/// the smooth walls, and at a rough bottom (k_s > 0) the log law's origin shifted by k_s / 30
/// (Nikuradse). Cell-centred FV on a 100 x 100 grid packed to 3 um at the walls (y+ < 1), Picard
/// iteration on nu_t; each sweep scales the pressure gradient to the flow (linear at fixed nu_t).
struct ResolvedDuct {
  double tau_bottom, tau_others, pressure_gradient; // tau / rho on the bottom, mean of the others; G_p / rho
};
ResolvedDuct resolved_duct(double L, double U_target, double nu, double ks) {
  const double kappa = 0.4, y0 = ks / 30.0;
  DuctGrid g{packed_faces(L, 100, 3e-6), packed_faces(L, 100, 3e-6)};
  const int ny = g.ny(), nz = g.nz();
  const double half = 0.5 * L;
  auto nikuradse = [&](double y) {
    const double s = 1.0 - std::min(y / half, 1.0), s2 = s * s;
    return half * (0.14 - 0.08 * s2 - 0.06 * s2 * s2);
  };
  double source = 0;
  std::vector<double> nu_cell(static_cast<std::size_t>(ny) * nz, nu);
  std::array<double, 4> us{};
  DuctSolution sol;
  double rough_wall_nu_t = 0;
  for (int sweep = 0; sweep < 120; ++sweep) {
    auto nu_wall = [&](int side, int) { return side == 0 ? nu + rough_wall_nu_t : nu; };
    sol = solve_duct(g, nu_cell, nu_wall, 1.0);
    source = U_target / (sol.flow / (L * L));
    for (double& v : sol.u) v *= source;
    for (double& w : sol.wall_shear) w *= source;
    for (int w = 0; w < 4; ++w) us[w] = std::sqrt(std::max(sol.wall_shear[w], 1e-12));
    auto u_at = [&](int i, int k) { return (i < 0 || k < 0 || i >= ny || k >= nz) ? 0.0 : sol.u[k * ny + i]; };
    auto coord = [](const std::vector<double>& f, int j, int n) { return j < 0 ? f[0] : j >= n ? f[n] : 0.5 * (f[j] + f[j + 1]); };
    auto smooth = [&](double dist, double u_star) { return nikuradse(dist) * (1.0 - std::exp(-dist * u_star / (26.0 * nu))); };
    for (int k = 0; k < nz; ++k) {
      for (int i = 0; i < ny; ++i) {
        const double y = g.yc(i), z = g.zc(k);
        const double dudy = (u_at(i + 1, k) - u_at(i - 1, k)) / (coord(g.yf, i + 1, ny) - coord(g.yf, i - 1, ny));
        const double dudz = (u_at(i, k + 1) - u_at(i, k - 1)) / (coord(g.zf, k + 1, nz) - coord(g.zf, k - 1, nz));
        const double l_bottom = ks > 0 ? nikuradse(z + y0) : smooth(z, us[0]);
        const double l = std::min({l_bottom, smooth(L - z, us[1]), smooth(y, us[2]), smooth(L - y, us[3])});
        const std::size_t p = static_cast<std::size_t>(k) * ny + i;
        nu_cell[p] = 0.5 * nu_cell[p] + 0.5 * (nu + l * l * std::hypot(dudy, dudz));
      }
    }
    if (ks > 0) { // the rough wall's face: nu_t = (kappa y0)^2 |du/dz| there
      double grad = 0;
      for (int i = 0; i < ny; ++i) grad += u_at(i, 0) / (0.5 * (g.zf[1] - g.zf[0])) * (g.yf[i + 1] - g.yf[i]) / L;
      rough_wall_nu_t = 0.5 * rough_wall_nu_t + 0.5 * (kappa * y0) * (kappa * y0) * grad;
    }
  }
  return {sol.wall_shear[0], (sol.wall_shear[1] + sol.wall_shear[2] + sol.wall_shear[3]) / 3.0, source};
}

} // namespace

TEST_CASE("partition: one rough and three smooth walls against a resolved mixing-length solve", "[closures][bed_shear]") {
  // Square duct L = 10 mm, water, 3 m/s (Re 3e4); the bottom rough with k_s = 0.5 mm (k+ ~ 100:
  // fully rough), the other three smooth; against the same duct all smooth.
  const double L = 0.01, U = 3.0, nu = 1e-6, ks = 5e-4;
  const ResolvedDuct smooth = resolved_duct(L, U, nu, 0.0), rough = resolved_duct(L, U, nu, ks);
  const BedShear p_smooth = partition_bed_shear(U, L, ChannelWalls{L, 0.0, nu, ks, 0.0, 0.0, 1.0});
  const BedShear p_rough = partition_bed_shear(U, L, ChannelWalls{L, 0.0, nu, ks, 1.0, 0.0, 1.0});
  INFO("resolved smooth: tau " << smooth.tau_bottom << ", G_p " << smooth.pressure_gradient << "; rough: tau_b "
                               << rough.tau_bottom << ", tau_w " << rough.tau_others << ", G_p " << rough.pressure_gradient);
  INFO("partition smooth: tau " << p_smooth.tau_bank_over_rho << ", G_p " << p_smooth.pressure_gradient_over_rho
                                << "; rough: tau_b " << p_rough.tau_bank_over_rho << ", tau_w " << p_rough.tau_walls_over_rho
                                << ", G_p " << p_rough.pressure_gradient_over_rho);
  // The reference itself: its all-smooth duct against Churchill's smooth law (the square duct's
  // turbulent friction is a few % below the pipe's on D_h: Jones 1976, J. Fluids Eng. 98, 173).
  CHECK(rel_err(smooth.pressure_gradient, p_smooth.pressure_gradient_over_rho) < 0.10);
  // What the partition is for: how much more the rough wall takes, and how much the duct's
  // resistance grows. As ratios to the all-smooth duct, so the reference's own bias in the smooth
  // friction cancels. Measured (2026-12-18): the rough wall's gain 2.45 against the reference's
  // 2.19 (+12 %), the smooth walls' +4 %, the pressure gradient's +2 %; the reference is grid-
  // converged to 0.5 % (60, 100, 160 cells). Einstein's equal-velocity hypothesis ignores the
  // momentum exchange between the sub-areas, and the side-wall correction is credited with 10-20 %
  // against flume measurements (e.g. Knight & Macdonald 1979, J. Hydraul. Div. 105(7)): 15 % for
  // the rough wall, 10 % for the rest. The mean-shear closure (one shear for every wall) gives 1
  // for the first ratio, against 2.19.
  const double ref_bank_ratio = rough.tau_bottom / smooth.tau_bottom;
  const double bank_ratio = p_rough.tau_bank_over_rho / p_smooth.tau_bank_over_rho;
  CHECK(ref_bank_ratio > 1.5);
  CHECK(rel_err(bank_ratio, ref_bank_ratio) < 0.15);
  CHECK(rel_err(p_rough.tau_walls_over_rho / p_smooth.tau_walls_over_rho, rough.tau_others / smooth.tau_others) < 0.10);
  CHECK(rel_err(p_rough.pressure_gradient_over_rho / p_smooth.pressure_gradient_over_rho,
                rough.pressure_gradient / smooth.pressure_gradient) < 0.10);
}

TEST_CASE("partition table: within 2e-5 of the solve over its whole range, and C2", "[closures][bed_shear]") {
  // The seed slot's table as SlotModel builds it: gaps from half a grain to H, Re to twice the
  // channel's largest, 2 Q / (nu (W + d/2)) at Q = 9e-5 m^3/s.
  const double W = 6e-3, H = 0.05, d = 1.4e-3, nu = 1e-6, Rgd = 2.223 * 9.81 * d;
  const ChannelWalls c{W, 0.0, nu, d, 2.5, 0.0, Rgd};
  const double Re_max = 2.0 * 2.0 * 9e-5 / (nu * (W + 0.5 * d));
  const BedShearTable table(c, 0.5 * d, H, Re_max);
  double worst = 0;
  for (double G = 0.5 * d; G <= H; G *= 1.013) {
    const double Dh = 2.0 * W * G / (W + G);
    for (double Re = 0.5; Re < Re_max; Re *= 1.017) {
      const double U = Re * nu / Dh;
      worst = std::max(worst, rel_err(table.tau_bank_over_rho(U, G), partition_bed_shear(U, G, c).tau_bank_over_rho));
    }
  }
  CHECK(worst < 2e-5);
  // C2 across a node: at Re nodes through the transition (Re 2000-6000, on a gap node), the
  // second derivative in ln Re from the left and from the right agree. An interpolant that is
  // only C1 (Catmull-Rom) jumps there by O(1) of the second derivative.
  const int ig = 30;
  const double G = table.node_gap(ig), Dh = 2.0 * W * G / (W + G);
  int checked = 0;
  for (int j = 1; j + 1 < table.reynolds_nodes(); ++j) {
    const double Re = table.node_reynolds(j);
    if (Re < 2000 || Re > 6000) continue;
    const double x = std::log(Re), h = 1e-3 * (std::log(table.node_reynolds(j + 1)) - x);
    auto F = [&](double ln_re) { return std::log(table.tau_bank_over_rho(std::exp(ln_re) * nu / Dh, G)); };
    const double left = (F(x) - 2 * F(x - h) + F(x - 2 * h)) / (h * h);
    const double right = (F(x + 2 * h) - 2 * F(x + h) + F(x)) / (h * h);
    INFO("Re node " << Re << ": second derivative " << left << " from the left, " << right << " from the right");
    CHECK(std::fabs(left - right) < 0.02 * std::max(std::fabs(left), std::fabs(right)) + 1e-3);
    ++checked;
  }
  CHECK(checked >= 10);
  // Outside its range it solves: the same value.
  CHECK(table.tau_bank_over_rho(500.0, 0.02) == partition_bed_shear(500.0, 0.02, c).tau_bank_over_rho);
}
