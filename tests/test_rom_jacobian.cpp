// The Newton matrix of the ROM's CVODE integration against a dense finite-difference Jacobian of
// the right-hand side it integrates (model state + the crest filter of the equilibrium event),
// on random ragged states, and its linear solve against dense Gaussian elimination.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "propdune/closures/closure_set.hpp"
#include "propdune/rom/simulate.hpp"
#include "rom_fixtures.hpp"

using namespace propdune;
using propdune::test::load_case;

namespace {

/// Random ragged state: bank 5-85 % of H (slopes well past repose: the avalanche is active),
/// suspension up to 5 % of the gap at a mean height of 2-48 % of it, counters arbitrary, the crest filter below the crest. The
/// crest is made unique by at least `gap` so that max_i h_i is differentiable there.
std::vector<double> random_state(const rom::SlotModel& m, std::mt19937_64& rng, double gap) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int N = m.cells();
  const double H = m.height();
  std::vector<double> y(rom::detail::integrated_size(m));
  for (int i = 0; i < N; ++i) {
    y[m.height_index(i)] = H * (0.05 + 0.8 * u(rng));
    y[m.suspension_index(i)] = 0.05 * (H - y[m.height_index(i)]) * u(rng);
    if (m.per_cell() > 2) // the cloud's mean height, 0.02-0.48 of the gap
      y[m.moment_index(i)] = y[m.suspension_index(i)] * (0.02 + 0.46 * u(rng));
  }
  int crest = 0;
  for (int i = 1; i < N; ++i)
    if (y[m.height_index(i)] > y[m.height_index(crest)]) crest = i;
  for (int i = 0; i < N; ++i)
    if (i != crest) y[m.height_index(i)] = std::min(y[m.height_index(i)], y[m.height_index(crest)] - gap);
  y[m.injected_index()] = 1e-3 * u(rng);
  y[m.outflow_index()] = 1e-4 * u(rng);
  y[m.state_size()] = 0.5 * y[m.height_index(crest)];
  return y;
}

/// Dense central-difference Jacobian of the integrated RHS, step delta_j = 1e-6 x the scale of
/// component j (1e-6 H for a bank height: far below the crest gap of random_state).
std::vector<double> fd_jacobian(const rom::SlotModel& m, const Case& c, int stage, std::vector<double> y) {
  const std::size_t n = y.size();
  std::vector<double> J(n * n), fp(n), fm(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double y0 = y[j];
    const double delta = 1e-6 * std::max(std::abs(y0), 1e-3 * m.height());
    y[j] = y0 + delta;
    rom::detail::integrated_rhs(m, c, stage, y, fp);
    y[j] = y0 - delta;
    rom::detail::integrated_rhs(m, c, stage, y, fm);
    y[j] = y0;
    for (std::size_t i = 0; i < n; ++i) J[i * n + j] = (fp[i] - fm[i]) / (2 * delta);
  }
  return J;
}

/// Dense Gaussian elimination with partial pivoting: A x = b (A row-major n x n).
std::vector<double> dense_solve(std::vector<double> A, std::vector<double> b) {
  const std::size_t n = b.size();
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t p = k;
    for (std::size_t i = k + 1; i < n; ++i)
      if (std::abs(A[i * n + k]) > std::abs(A[p * n + k])) p = i;
    for (std::size_t j = 0; j < n; ++j) std::swap(A[k * n + j], A[p * n + j]);
    std::swap(b[k], b[p]);
    for (std::size_t i = k + 1; i < n; ++i) {
      const double f = A[i * n + k] / A[k * n + k];
      for (std::size_t j = k; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
      b[i] -= f * b[k];
    }
  }
  std::vector<double> x(n);
  for (std::size_t k = n; k-- > 0;) {
    double s = b[k];
    for (std::size_t j = k + 1; j < n; ++j) s -= A[k * n + j] * x[j];
    x[k] = s / A[k * n + k];
  }
  return x;
}

} // namespace

TEST_CASE("ROM: CVODE's Newton matrix is the Jacobian of the right-hand side it integrates",
          "[rom][jacobian]") {
  // The well-mixed default set (2 values per cell) and the cloud model (3: the band is wider).
  auto cloud = closures::load_closure_set("default");
  cloud.suspension_profile = closures::SuspensionProfile::cloud;
  for (const auto& set : {closures::load_closure_set("default"), cloud})
  // The vertical and the horizontal (perforation jet) slot, 24 cells: small enough for a dense
  // Jacobian, with every row of the stencil (inlet, interior, outlet, counters, crest filter).
  for (const char* file : {"examples/paper-slot-vertical.toml", "examples/paper-slot-horizontal.toml"}) {
    const Case c = load_case(file, {{"cells = 250", "cells = 24"}});
    const rom::SlotModel m(c, set);
    const std::size_t n = rom::detail::integrated_size(m);
    REQUIRE(n == static_cast<std::size_t>(m.per_cell() * 24 + 3));
    std::mt19937_64 rng(2020);
    for (int trial = 0; trial < 6; ++trial) {
      CAPTURE(file, trial, set.suspension_profile == closures::SuspensionProfile::cloud);
      const auto y = random_state(m, rng, 1e-3 * m.height());
      const auto Jn = rom::detail::newton_jacobian(m, c, 0, y);
      const auto Jf = fd_jacobian(m, c, 0, y);
      // Entry by entry, relative to the largest entry of its row and its column: the solver's
      // one-sided quotients (increment sqrt(eps) |y|) carry ~1e-7 of that scale, and the dropped
      // or misplaced entry of a wrong band would be of order 1 of it.
      std::vector<double> row(n, 0.0), col(n, 0.0);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) {
          row[i] = std::max(row[i], std::abs(Jf[i * n + j]));
          col[j] = std::max(col[j], std::abs(Jf[i * n + j]));
        }
      double worst = 0;
      std::size_t wi = 0, wj = 0;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) {
          const double scale = std::max({row[i], col[j], 1e-300});
          const double e = std::abs(Jn[i * n + j] - Jf[i * n + j]) / scale;
          if (e > worst) worst = e, wi = i, wj = j;
        }
      INFO("worst entry (" << wi << ", " << wj << "): solver " << Jn[wi * n + wj] << ", finite differences "
                           << Jf[wi * n + wj] << ", relative error " << worst);
      CHECK(worst < 1e-4);
      // The crest filter's row reaches the crest cell, outside the band (it is in the last row).
      const std::size_t z = n - 1;
      double jzc = 0;
      for (std::size_t j = 0; j + 3 < z; ++j) jzc = std::max(jzc, std::abs(Jn[z * n + j]));
      CHECK(jzc > 0);

      // The Newton solve (I - gamma J) x = b of the solver equals the dense solve with the
      // finite-difference Jacobian, for a gamma where I - gamma J is far from the identity.
      const double gamma = 1e-3;
      std::vector<double> b(n), A(n * n);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (auto& v : b) v = u(rng);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) A[i * n + j] = (i == j ? 1.0 : 0.0) - gamma * Jf[i * n + j];
      const auto xs = rom::detail::newton_solve(m, c, 0, y, gamma, b);
      const auto xd = dense_solve(A, b);
      double xerr = 0, xscale = 0;
      for (std::size_t k = 0; k < n; ++k) {
        xerr = std::max(xerr, std::abs(xs[k] - xd[k]));
        xscale = std::max(xscale, std::abs(xd[k]));
      }
      INFO("Newton solve: largest difference " << xerr << " of " << xscale << "; z: " << xs[z] << " vs " << xd[z]);
      CHECK(xerr < 1e-4 * xscale);
      CHECK(std::abs(xs[z] - xd[z]) < 1e-4 * (std::abs(xd[z]) + 1e-3 * xscale));
    }
  }
}

TEST_CASE("ROM: a non-finite right-hand side or Jacobian entry is a recoverable CVODE failure",
          "[rom][jacobian][errors]") {
  auto cloud = closures::load_closure_set("default");
  cloud.suspension_profile = closures::SuspensionProfile::cloud;
  for (const auto& set : {closures::load_closure_set("default"), cloud}) {
    const Case c = load_case("examples/paper-slot-vertical.toml", {{"cells = 250", "cells = 24"}});
    const rom::SlotModel m(c, set);
    std::mt19937_64 rng(7);
    auto y = random_state(m, rng, 1e-3 * m.height());
    CHECK(rom::detail::rhs_flag(m, c, 0, y) == 0);
    CHECK(rom::detail::jacobian_flag(m, c, 0, y) == 0);
    // One cell's bank height, suspension or (the cloud model's) moment NaN: its entries of the
    // Jacobian are NaN. The callbacks must answer > 0 (CVODE retries with a smaller step), not 0
    // (factor NaN) nor < 0 (abort).
    std::vector<int> ks = {m.height_index(5), m.suspension_index(5)};
    if (m.per_cell() > 2) ks.push_back(m.moment_index(5));
    for (const int k : ks) {
      CAPTURE(m.per_cell(), k);
      auto bad = y;
      bad[static_cast<std::size_t>(k)] = std::nan("");
      CHECK(rom::detail::rhs_flag(m, c, 0, bad) > 0);
      CHECK(rom::detail::jacobian_flag(m, c, 0, bad) > 0);
    }
  }
}
