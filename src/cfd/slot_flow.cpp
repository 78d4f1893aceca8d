// The aperture-averaged fluid of the slot: staggered grid, Chorin projection, k-epsilon (see
// cfd/slot_flow.hpp for the model and its references).
#include "propdune/cfd/slot_flow.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "propdune/closures/laws.hpp"
#include "propdune/core/error.hpp"

namespace propdune::cfd {

namespace {
// Launder & Spalding (1974) constants.
constexpr double kCmu = 0.09, kC1 = 1.44, kC2 = 1.92, kSigmaK = 1.0, kSigmaE = 1.3;
constexpr double kFloorK = 1e-12, kFloorE = 1e-14;

double upwind(double mass_flux, double up, double down) { return mass_flux * (mass_flux > 0 ? up : down); }
} // namespace

SlotFlow::SlotFlow(const FlowSettings& s) : s_(s), nx_(s.nx), nz_(s.nz) {
  if (nx_ < 3 || nz_ < 3)
    throw InputError(fmt::format("cfd: the grid needs at least 3 x 3 cells (got {} x {})", nx_, nz_));
  if (!(s.length > 0 && s.height > 0 && s.aperture > 0 && s.density > 0 && s.viscosity > 0))
    throw InputError("cfd: slot size, fluid density and viscosity must be positive");
  dx_ = s.length / nx_;
  dz_ = s.height / nz_;
  nu_ = s.viscosity / s.density;
  const auto nc = static_cast<std::size_t>(nx_ * nz_);
  u_.assign(static_cast<std::size_t>((nx_ + 1) * nz_), 0.0);
  w_.assign(static_cast<std::size_t>(nx_ * (nz_ + 1)), 0.0);
  su_.assign(u_.size(), 0.0);
  sw_.assign(w_.size(), 0.0);
  for (auto* v : xm_.all()) v->assign(u_.size(), 0.0);
  p_.assign(nc, 0.0);
  eps_.assign(nc, 1.0);
  eps_prev_ = eps_;
  eps_step_old_ = eps_;
  nut_.assign(nc, 0.0);
  k_.assign(nc, kFloorK);
  e_.assign(nc, kFloorE);
  inlet_.assign(static_cast<std::size_t>(nz_), 0.0);
}

void SlotFlow::set_inlet(const std::vector<double>& superficial) {
  if (superficial.size() != inlet_.size()) throw std::invalid_argument("SlotFlow::set_inlet: one value per row");
  inlet_ = superficial;
  for (int j = 0; j < nz_; ++j) u(0, j) = inlet_[static_cast<std::size_t>(j)] / eps_u_face(0, j);
  // Inlet turbulence: k = 1.5 (I U)^2, epsilon from a mixing length 0.07 D_h; the initial field.
  double umax = 0;
  for (double v : inlet_) umax = std::max(umax, std::abs(v));
  if (s_.turbulence == Turbulence::k_epsilon && umax > 0 && !seeded_) {
    seeded_ = true;
    const double kin = 1.5 * std::pow(s_.inlet_turbulence_intensity * umax, 2);
    const double ein = std::pow(kCmu, 0.75) * std::pow(kin, 1.5) / (0.07 * 2 * s_.aperture);
    for (std::size_t c = 0; c < k_.size(); ++c)
      if (k_[c] <= kFloorK) {
        k_[c] = kin;
        e_[c] = ein;
      }
  }
}

void SlotFlow::set_fluid_fraction(const std::vector<double>& eps) {
  if (eps.size() != eps_.size()) throw std::invalid_argument("SlotFlow::set_fluid_fraction: one value per cell");
  for (double e : eps)
    if (!(e > 0 && e <= 1)) throw SolverError(fmt::format("cfd: fluid fraction {} outside (0, 1]", e));
  eps_prev_ = eps_;
  eps_ = eps;
}

double SlotFlow::eps_u_face(int i, int j) const {
  if (i == 0) return eps_[cell(0, j)];
  if (i == nx_) return eps_[cell(nx_ - 1, j)];
  return 0.5 * (eps_[cell(i - 1, j)] + eps_[cell(i, j)]);
}

double SlotFlow::eps_w_face(int i, int j) const {
  if (j == 0) return eps_[cell(i, 0)];
  if (j == nz_) return eps_[cell(i, nz_ - 1)];
  return 0.5 * (eps_[cell(i, j - 1)] + eps_[cell(i, j)]);
}

double face_friction_rate(double speed, double aperture, double nu, double roughness, bool laminar) {
  const double W = aperture, Re = speed * 2 * W / nu;
  if (laminar || Re < 1.0) return 12.0 * nu / (W * W);
  return closures::darcy_friction_slot(Re, roughness / (2 * W)) * speed / (4 * W);
}

double SlotFlow::face_friction_rate(double speed) const {
  if (!s_.face_friction) return 0.0;
  return cfd::face_friction_rate(speed, s_.aperture, nu_, s_.face_roughness, s_.turbulence == Turbulence::laminar);
}

int SlotFlow::step(double dt) {
  if (!(dt > 0)) throw std::invalid_argument("SlotFlow::step: dt must be positive");
  double umax = 0, numax = nu_;
  bool finite = true; // (std::max drops a NaN: test explicitly)
  for (double v : u_) {
    umax = std::max(umax, std::abs(v));
    finite = finite && std::isfinite(v);
  }
  for (double v : w_) {
    umax = std::max(umax, std::abs(v));
    finite = finite && std::isfinite(v);
  }
  for (double v : nut_) {
    numax = std::max(numax, nu_ + v);
    finite = finite && std::isfinite(v);
  }
  if (!finite) throw SolverError("cfd: the fluid velocity or eddy viscosity is not finite: the fluid blew up");
  // Explicit donor-cell advection and diffusion in 2-D are stable while |v| dt (1/dx + 1/dz) <= 1
  // and 2 nu dt (1/dx^2 + 1/dz^2) <= 1 (von Neumann); the sub-steps keep margins below both.
  constexpr double kMaxCfl = 0.5, kMaxDiffusionNumber = 0.4;
  constexpr int kMaxSubsteps = 1000; // more means the flow has blown up, not that it is fast
  const double cfl = umax * dt * (1 / dx_ + 1 / dz_);
  const double dif = 2 * numax * dt * (1 / (dx_ * dx_) + 1 / (dz_ * dz_));
  const int n = std::max(1, static_cast<int>(std::ceil(std::max(cfl / kMaxCfl, dif / kMaxDiffusionNumber))));
  if (n > kMaxSubsteps)
    throw SolverError(fmt::format("cfd: the flow needs {} sub-steps in one step of {:.3g} s (|v| up to {:.3g} m/s): "
                                  "the fluid blew up",
                                  n, dt, umax));
  const std::vector<double> eps_old = eps_prev_, eps_new = eps_;
  for (auto* v : xm_.all()) v->assign(u_.size(), 0.0);
  std::vector<double> a(eps_.size()), b(eps_.size()), p_mean(n > 1 ? p_.size() : 0, 0.0);
  for (int s = 0; s < n; ++s) {
    const double fa = static_cast<double>(s) / n, fb = static_cast<double>(s + 1) / n;
    for (std::size_t c = 0; c < a.size(); ++c) {
      a[c] = eps_old[c] + fa * (eps_new[c] - eps_old[c]);
      b[c] = eps_old[c] + fb * (eps_new[c] - eps_old[c]);
    }
    substep(dt / n, a, b);
    for (std::size_t c = 0; c < p_mean.size(); ++c) p_mean[c] += p_[c] / n;
  }
  // The step's pressure is the mean of its sub-steps': the pressure force the fluid took over the
  // step, and the one the grains take over the next. The last sub-step's alone would miss the
  // others' pulses: the first sub-step after an insertion's kick undoes it at -6e4 Pa/m on the
  // seed's slot, which the last one's +4e3 does not show (docs/results.md section 5.6).
  if (n > 1) p_ = std::move(p_mean);
  eps_prev_ = eps_; // a step without a new fraction keeps it fixed
  last_dt_ = dt / n;
  return n;
}

void SlotFlow::substep(double dt, const std::vector<double>& eps_old, const std::vector<double>& eps_new) {
  const int nx = nx_, nz = nz_;
  const double rho = s_.density;
  eps_ = eps_old; // the predictor works on the old fractions
  auto E = [&](int i, int j) { return eps_[cell(std::clamp(i, 0, nx - 1), std::clamp(j, 0, nz - 1))]; };
  auto nueff = [&](int i, int j) {
    return nu_ + nut_[cell(std::clamp(i, 0, nx - 1), std::clamp(j, 0, nz - 1))];
  };
  const bool slip = !s_.no_slip_top_bottom;
  std::vector<double> qu(u_.size(), 0.0), qw(w_.size(), 0.0);
  // ---- x momentum on the interior x faces
  for (int j = 0; j < nz; ++j)
    for (int i = 1; i < nx; ++i) {
      const double uc = u(i, j);
      // advection (donor cell)
      // mass fluxes eps v from the face values, as in the continuity equation
      const double qc = eps_u_face(i, j) * uc;
      const double me = 0.5 * (qc + eps_u_face(i + 1, j) * u(i + 1, j));
      const double mw = 0.5 * (eps_u_face(i - 1, j) * u(i - 1, j) + qc);
      double adv = (upwind(me, uc, u(i + 1, j)) - upwind(mw, u(i - 1, j), uc)) / dx_;
      double fn = 0, fs = 0, dn, ds;
      if (j < nz - 1) {
        const double ec = 0.25 * (E(i - 1, j) + E(i, j) + E(i - 1, j + 1) + E(i, j + 1));
        fn = upwind(0.5 * (eps_w_face(i - 1, j + 1) * w(i - 1, j + 1) + eps_w_face(i, j + 1) * w(i, j + 1)), uc,
                    u(i, j + 1));
        dn = ec * 0.25 * (nueff(i - 1, j) + nueff(i, j) + nueff(i - 1, j + 1) + nueff(i, j + 1)) *
             (u(i, j + 1) - uc) / dz_;
      } else {
        dn = slip ? 0.0 : 0.5 * (E(i - 1, j) + E(i, j)) * nu_ * (-2 * uc) / dz_;
      }
      if (j > 0) {
        const double ec = 0.25 * (E(i - 1, j) + E(i, j) + E(i - 1, j - 1) + E(i, j - 1));
        fs = upwind(0.5 * (eps_w_face(i - 1, j) * w(i - 1, j) + eps_w_face(i, j) * w(i, j)), u(i, j - 1), uc);
        ds = ec * 0.25 * (nueff(i - 1, j) + nueff(i, j) + nueff(i - 1, j - 1) + nueff(i, j - 1)) *
             (uc - u(i, j - 1)) / dz_;
      } else {
        ds = slip ? 0.0 : 0.5 * (E(i - 1, j) + E(i, j)) * nu_ * (2 * uc) / dz_;
      }
      adv += (fn - fs) / dz_;
      const double de = E(i, j) * nueff(i, j) * (u(i + 1, j) - uc) / dx_;
      const double dw = E(i - 1, j) * nueff(i - 1, j) * (uc - u(i - 1, j)) / dx_;
      const double diff = (de - dw) / dx_ + (dn - ds) / dz_;
      const double wbar = 0.25 * (w(i - 1, j) + w(i, j) + w(i - 1, j + 1) + w(i, j + 1));
      const double lam = face_friction_rate(std::hypot(uc, wbar));
      const double q0 = eps_u_face(i, j) * uc;
      const auto f = static_cast<std::size_t>(j * (nx + 1) + i);
      const double explicit_q = q0 + dt * (-adv + diff + su_[f] / rho);
      qu[f] = explicit_q / (1 + dt * lam);
      xm_.change[f] -= q0;
      xm_.advection[f] -= dt * adv;
      xm_.diffusion[f] += dt * diff;
      xm_.drag[f] += dt * su_[f] / rho;
      xm_.friction[f] += qu[f] - explicit_q;
    }
  // ---- z momentum on the interior z faces
  for (int j = 1; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const double wc = w(i, j);
      const double qc = eps_w_face(i, j) * wc;
      const double mn = 0.5 * (qc + eps_w_face(i, j + 1) * w(i, j + 1));
      const double ms = 0.5 * (eps_w_face(i, j - 1) * w(i, j - 1) + qc);
      double adv = (upwind(mn, wc, w(i, j + 1)) - upwind(ms, w(i, j - 1), wc)) / dz_;
      double fe, fw, de, dw;
      const double ece = 0.25 * (E(i, j - 1) + E(i, j) + E(i + 1, j - 1) + E(i + 1, j));
      const double ecw = 0.25 * (E(i, j - 1) + E(i, j) + E(i - 1, j - 1) + E(i - 1, j));
      if (i < nx - 1) {
        fe = upwind(0.5 * (eps_u_face(i + 1, j - 1) * u(i + 1, j - 1) + eps_u_face(i + 1, j) * u(i + 1, j)), wc,
                    w(i + 1, j));
        de = ece * 0.25 * (nueff(i, j - 1) + nueff(i, j) + nueff(i + 1, j - 1) + nueff(i + 1, j)) * (w(i + 1, j) - wc) /
             dx_;
      } else { // outlet: zero gradient
        fe = upwind(0.5 * (eps_u_face(nx, j - 1) * u(nx, j - 1) + eps_u_face(nx, j) * u(nx, j)), wc, wc);
        de = 0;
      }
      if (i > 0) {
        fw = upwind(0.5 * (eps_u_face(i, j - 1) * u(i, j - 1) + eps_u_face(i, j) * u(i, j)), w(i - 1, j), wc);
        dw = ecw * 0.25 * (nueff(i - 1, j - 1) + nueff(i - 1, j) + nueff(i, j - 1) + nueff(i, j)) *
             (wc - w(i - 1, j)) / dx_;
      } else { // inlet or wall: no tangential velocity
        fw = upwind(0.5 * (eps_u_face(0, j - 1) * u(0, j - 1) + eps_u_face(0, j) * u(0, j)), 0.0, wc); // inflow: w = 0
        dw = ecw * nu_ * 2 * wc / dx_;
      }
      adv += (fe - fw) / dx_;
      const double dn = E(i, j) * nueff(i, j) * (w(i, j + 1) - wc) / dz_;
      const double ds = E(i, j - 1) * nueff(i, j - 1) * (wc - w(i, j - 1)) / dz_;
      const double diff = (de - dw) / dx_ + (dn - ds) / dz_;
      const double ubar = 0.25 * (u(i, j - 1) + u(i + 1, j - 1) + u(i, j) + u(i + 1, j));
      const double lam = face_friction_rate(std::hypot(ubar, wc));
      const double q0 = eps_w_face(i, j) * wc;
      qw[static_cast<std::size_t>(j * nx + i)] =
          (q0 + dt * (-adv + diff + sw_[static_cast<std::size_t>(j * nx + i)] / rho)) / (1 + dt * lam);
    }
  // ---- boundary faces of the predictor, at the new fractions
  eps_ = eps_new;
  for (int j = 0; j < nz; ++j) {
    qu[static_cast<std::size_t>(j * (nx + 1))] = inlet_[static_cast<std::size_t>(j)];
    // outlet: zero-gradient velocity, corrected by the projection (p' = 0 on the face)
    const double un = qu[static_cast<std::size_t>(j * (nx + 1) + nx - 1)] / eps_u_face(nx - 1, j);
    qu[static_cast<std::size_t>(j * (nx + 1) + nx)] = eps_u_face(nx, j) * un;
  }
  // q* -> velocities, then projection onto div(eps v) = -d(eps)/dt
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i <= nx; ++i) u(i, j) = qu[static_cast<std::size_t>(j * (nx + 1) + i)] / eps_u_face(i, j);
  for (int j = 0; j <= nz; ++j)
    for (int i = 0; i < nx; ++i) w(i, j) = qw[static_cast<std::size_t>(j * nx + i)] / eps_w_face(i, j);
  project(dt, eps_old);
  for (int j = 0; j < nz; ++j)
    for (int i = 1; i < nx; ++i) { // (eps u)^{n+1}, the projection's share being its difference from q*
      const auto f = static_cast<std::size_t>(j * (nx + 1) + i);
      const double q1 = eps_u_face(i, j) * u_[f];
      xm_.pressure[f] += q1 - qu[f];
      xm_.change[f] += q1;
    }
  eps_step_old_ = eps_old;
  if (s_.turbulence == Turbulence::k_epsilon) turbulence_step(dt, eps_old);
}

void SlotFlow::assemble_pattern() {
  const int n = nx_ * nz_;
  A_.resize(n, n);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(5 * n));
  for (int j = 0; j < nz_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const int c = j * nx_ + i;
      t.emplace_back(c, c, 1.0);
      if (i > 0) t.emplace_back(c, c - 1, 1.0);
      if (i < nx_ - 1) t.emplace_back(c, c + 1, 1.0);
      if (j > 0) t.emplace_back(c, c - nx_, 1.0);
      if (j < nz_ - 1) t.emplace_back(c, c + nx_, 1.0);
    }
  A_.setFromTriplets(t.begin(), t.end());
  ldlt_.analyzePattern(A_);
  analysed_ = true;
}

void SlotFlow::project(double dt, const std::vector<double>& eps_old) {
  if (!analysed_) assemble_pattern();
  const int nx = nx_, nz = nz_;
  // Matrix -div(eps grad .): coefficient a = eps_face / d^2 per interior face, 2 eps / dx^2 at the
  // outlet face (phi = 0 there), nothing at inlet and wall faces (the flux is given).
  A_.coeffs().setZero();
  auto add = [&](int r, int c, double v) { A_.coeffRef(r, c) += v; };
  Eigen::VectorXd rhs(nx * nz);
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const int c = j * nx + i;
      if (i > 0) {
        const double a = eps_u_face(i, j) / (dx_ * dx_);
        add(c, c, a);
        add(c, c - 1, -a);
      }
      if (i < nx - 1) {
        const double a = eps_u_face(i + 1, j) / (dx_ * dx_);
        add(c, c, a);
        add(c, c + 1, -a);
      } else {
        add(c, c, 2 * eps_u_face(nx, j) / (dx_ * dx_));
      }
      if (j > 0) {
        const double a = eps_w_face(i, j) / (dz_ * dz_);
        add(c, c, a);
        add(c, c - nx, -a);
      }
      if (j < nz - 1) {
        const double a = eps_w_face(i, j + 1) / (dz_ * dz_);
        add(c, c, a);
        add(c, c + nx, -a);
      }
      const double div = (eps_u_face(i + 1, j) * u(i + 1, j) - eps_u_face(i, j) * u(i, j)) / dx_ +
                         (eps_w_face(i, j + 1) * w(i, j + 1) - eps_w_face(i, j) * w(i, j)) / dz_;
      rhs[c] = -(div + (eps_[cell(i, j)] - eps_old[cell(i, j)]) / dt) / dt;
    }
  ldlt_.factorize(A_);
  if (ldlt_.info() != Eigen::Success) throw SolverError("cfd: the pressure matrix could not be factorised");
  const Eigen::VectorXd phi = ldlt_.solve(rhs);
  // Correct the face velocities: (eps v) -= dt eps grad(phi), i.e. v -= dt grad(phi).
  for (int j = 0; j < nz; ++j) {
    for (int i = 1; i < nx; ++i) u(i, j) -= dt * (phi[j * nx + i] - phi[j * nx + i - 1]) / dx_;
    u(nx, j) -= dt * (0.0 - phi[j * nx + nx - 1]) / (0.5 * dx_);
  }
  for (int j = 1; j < nz; ++j)
    for (int i = 0; i < nx; ++i) w(i, j) -= dt * (phi[j * nx + i] - phi[(j - 1) * nx + i]) / dz_;
  for (int c = 0; c < nx * nz; ++c) p_[static_cast<std::size_t>(c)] = s_.density * phi[c];
}

void SlotFlow::turbulence_step(double dt, const std::vector<double>& eps_old) {
  const int nx = nx_, nz = nz_;
  const double W = s_.aperture, h = 0.5 * W;
  auto uc = [&](int i, int j) { return 0.5 * (u(std::clamp(i, 0, nx - 1), std::clamp(j, 0, nz - 1)) +
                                              u(std::clamp(i, 0, nx - 1) + 1, std::clamp(j, 0, nz - 1))); };
  auto wc = [&](int i, int j) { return 0.5 * (w(std::clamp(i, 0, nx - 1), std::clamp(j, 0, nz - 1)) +
                                              w(std::clamp(i, 0, nx - 1), std::clamp(j, 0, nz - 1) + 1)); };
  double umax = 0;
  for (double v : inlet_) umax = std::max(umax, std::abs(v));
  const double kin = 1.5 * std::pow(s_.inlet_turbulence_intensity * umax, 2);
  const double ein = std::pow(kCmu, 0.75) * std::pow(std::max(kin, kFloorK), 1.5) / (0.07 * 2 * W);
  std::vector<double> kn(k_.size()), en(e_.size());
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = cell(i, j);
      // face mass fluxes (eps v, m/s) and upwinded transport of k and epsilon
      const double qe = eps_u_face(i + 1, j) * u(i + 1, j), qw = eps_u_face(i, j) * u(i, j);
      const double qn = eps_w_face(i, j + 1) * w(i, j + 1), qs = eps_w_face(i, j) * w(i, j);
      auto transport = [&](const std::vector<double>& f, double f_in, double sigma) {
        const double fc = f[c];
        const double fe = i < nx - 1 ? f[cell(i + 1, j)] : fc;
        const double fw = i > 0 ? f[cell(i - 1, j)] : f_in;
        const double fn = j < nz - 1 ? f[cell(i, j + 1)] : fc, fs = j > 0 ? f[cell(i, j - 1)] : fc;
        double adv = (upwind(qe, fc, fe) - upwind(qw, fw, fc)) / dx_ + (upwind(qn, fc, fn) - upwind(qs, fs, fc)) / dz_;
        auto D = [&](int i2, int j2, double ef) { return ef * (nu_ + 0.5 * (nut_[c] + nut_[cell(i2, j2)]) / sigma); };
        double diff = 0;
        if (i < nx - 1) diff += D(i + 1, j, eps_u_face(i + 1, j)) * (fe - fc) / (dx_ * dx_);
        if (i > 0) diff -= D(i - 1, j, eps_u_face(i, j)) * (fc - fw) / (dx_ * dx_);
        if (j < nz - 1) diff += D(i, j + 1, eps_w_face(i, j + 1)) * (fn - fc) / (dz_ * dz_);
        if (j > 0) diff -= D(i, j - 1, eps_w_face(i, j)) * (fc - fs) / (dz_ * dz_);
        return diff - adv;
      };
      const double ux = (u(i + 1, j) - u(i, j)) / dx_, wz = (w(i, j + 1) - w(i, j)) / dz_;
      const double uz = (uc(i, j + 1) - uc(i, j - 1)) / ((j > 0 && j < nz - 1 ? 2 : 1) * dz_);
      const double wx = (wc(i + 1, j) - wc(i - 1, j)) / ((i > 0 && i < nx - 1 ? 2 : 1) * dx_);
      const double pk = nut_[c] * (2 * ux * ux + 2 * wz * wz + (uz + wx) * (uz + wx));
      const double speed = std::hypot(uc(i, j), wc(i, j));
      // Slot-face production (Rastogi & Rodi) from turbulent faces only: none below Re_Dh = 2000,
      // full above 3000, linear between (laminar face shear is viscous dissipation, not k).
      const double Re = speed * 2 * W / nu_;
      const double gamma = s_.face_friction ? std::clamp((Re - 2000.0) / 1000.0, 0.0, 1.0) : 0.0;
      double pkv = 0, pev = 0;
      if (gamma > 0) {
        const double cf = closures::darcy_friction_slot(Re, s_.face_roughness / (2 * W)) / 8;
        pkv = gamma * cf * speed * speed * speed / h;
        pev = gamma * 3.6 * kC2 * std::sqrt(kCmu) * std::pow(cf, 1.25) * std::pow(speed, 4) / (h * h);
      }
      const double kc = std::max(k_[c], kFloorK), ec = std::max(e_[c], kFloorE), en_c = eps_[c];
      kn[c] = (eps_old[c] * kc + dt * (transport(k_, kin, kSigmaK) + en_c * (pk + pkv))) / (en_c * (1 + dt * ec / kc));
      en[c] = (eps_old[c] * ec + dt * (transport(e_, ein, kSigmaE) + en_c * (kC1 * pk * ec / kc + pev))) /
              (en_c * (1 + dt * kC2 * ec / kc));
    }
  for (std::size_t c = 0; c < k_.size(); ++c) {
    k_[c] = std::max(kn[c], kFloorK);
    e_[c] = std::max(en[c], kFloorE);
    nut_[c] = std::min(kCmu * k_[c] * k_[c] / e_[c], 1e3 * nu_);
  }
}

// ---- interpolation

void SlotFlow::check_point(double x, double z) const {
  if (!std::isfinite(x) || !std::isfinite(z))
    throw SolverError(fmt::format("cfd: a grain at a non-finite position (x = {}, z = {}): the coupled run blew up", x, z));
}

namespace {
/// Bilinear weights at fractional indices (fi, fj), already clamped to [lo, hi] per axis: the
/// lower corner (i0, j0) is kept at least one below the upper bound, so i0 + 1 <= i_hi.
SlotFlow::Stencil bilinear(double fi, double fj, int i_hi, int j_hi) {
  const int i0 = std::min(static_cast<int>(fi), i_hi - 1), j0 = std::min(static_cast<int>(fj), j_hi - 1);
  const double tx = fi - i0, tz = fj - j0;
  return {{i0, i0 + 1, i0, i0 + 1}, {j0, j0, j0 + 1, j0 + 1},
          {(1 - tx) * (1 - tz), tx * (1 - tz), (1 - tx) * tz, tx * tz}};
}
} // namespace

SlotFlow::Stencil SlotFlow::u_stencil(double x, double z) const {
  check_point(x, z);
  // u at (i dx, (j + 1/2) dz), interior faces i = 1 .. nx-1
  return bilinear(std::clamp(x / dx_, 1.0, static_cast<double>(nx_ - 1)),
                  std::clamp(z / dz_ - 0.5, 0.0, static_cast<double>(nz_ - 1)), nx_ - 1, nz_ - 1);
}

SlotFlow::Stencil SlotFlow::w_stencil(double x, double z) const {
  check_point(x, z);
  // w at ((i + 1/2) dx, j dz), interior faces j = 1 .. nz-1
  return bilinear(std::clamp(x / dx_ - 0.5, 0.0, static_cast<double>(nx_ - 1)),
                  std::clamp(z / dz_, 1.0, static_cast<double>(nz_ - 1)), nx_ - 1, nz_ - 1);
}

SlotFlow::Stencil SlotFlow::cell_stencil(double x, double z) const {
  check_point(x, z);
  // cell centres ((i + 1/2) dx, (j + 1/2) dz)
  return bilinear(std::clamp(x / dx_ - 0.5, 0.0, static_cast<double>(nx_ - 1)),
                  std::clamp(z / dz_ - 0.5, 0.0, static_cast<double>(nz_ - 1)), nx_ - 1, nz_ - 1);
}

double SlotFlow::velocity_x(double x, double z) const {
  const Stencil s = u_stencil(x, z);
  double v = 0;
  for (int k = 0; k < 4; ++k) v += s.weight[k] * u(s.i[k], s.j[k]);
  return v;
}

double SlotFlow::velocity_z(double x, double z) const {
  const Stencil s = w_stencil(x, z);
  double v = 0;
  for (int k = 0; k < 4; ++k) v += s.weight[k] * w(s.i[k], s.j[k]);
  return v;
}

double SlotFlow::fluid_fraction_at(double x, double z) const {
  const Stencil s = cell_stencil(x, z);
  double v = 0;
  for (int k = 0; k < 4; ++k) v += s.weight[k] * eps_[cell(s.i[k], s.j[k])];
  return v;
}

void SlotFlow::pressure_gradient(double x, double z, double& dpdx, double& dpdz) const {
  const Stencil a = u_stencil(x, z), b = w_stencil(x, z);
  dpdx = dpdz = 0;
  for (int k = 0; k < 4; ++k) {
    dpdx += a.weight[k] * (p_[cell(a.i[k], a.j[k])] - p_[cell(a.i[k] - 1, a.j[k])]) / dx_;
    dpdz += b.weight[k] * (p_[cell(b.i[k], b.j[k])] - p_[cell(b.i[k], b.j[k] - 1)]) / dz_;
  }
}

// ---- diagnostics and state

double SlotFlow::continuity_residual() const {
  double r = 0;
  for (int j = 0; j < nz_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const double div = (eps_u_face(i + 1, j) * u(i + 1, j) - eps_u_face(i, j) * u(i, j)) / dx_ +
                         (eps_w_face(i, j + 1) * w(i, j + 1) - eps_w_face(i, j) * w(i, j)) / dz_;
      r = std::max(r, std::abs(div * last_dt_ + (eps_[cell(i, j)] - eps_step_old_[cell(i, j)])));
    }
  return r;
}

double SlotFlow::section_flux(int i) const {
  double q = 0;
  for (int j = 0; j < nz_; ++j) q += eps_u_face(i, j) * u(i, j) * dz_ * s_.aperture;
  return q;
}

double SlotFlow::inlet_flux() const { return section_flux(0); }

double SlotFlow::outlet_flux() const { return section_flux(nx_); }

std::vector<std::vector<double>> SlotFlow::state() const { return {u_, w_, p_, eps_, k_, e_, nut_, inlet_}; }

void SlotFlow::restore(const std::vector<std::vector<double>>& st) {
  if (st.size() != 8 || st[0].size() != u_.size() || st[1].size() != w_.size() || st[2].size() != p_.size() ||
      st[3].size() != eps_.size() || st[4].size() != k_.size() || st[5].size() != e_.size() ||
      st[6].size() != nut_.size() || st[7].size() != inlet_.size())
    throw InputError("cfd: the checkpoint's fluid state does not match the grid");
  // Values: finite everywhere, a fluid fraction in (0, 1], no negative turbulence or viscosity
  // (the solver keeps them so; a file that does not is corrupt or crafted).
  static constexpr const char* names[] = {"u", "w", "pressure", "fluid fraction", "k", "epsilon", "eddy viscosity",
                                          "inlet velocity"};
  for (std::size_t a = 0; a < st.size(); ++a)
    for (const double v : st[a]) {
      const bool ok = std::isfinite(v) && (a != 3 || (v > 0 && v <= 1)) && ((a != 4 && a != 5 && a != 6) || v >= 0);
      if (!ok) throw InputError(fmt::format("cfd: the checkpoint's fluid state holds {} = {}", names[a], v));
    }
  u_ = st[0];
  w_ = st[1];
  p_ = st[2];
  eps_ = st[3];
  eps_prev_ = eps_;
  eps_step_old_ = eps_;
  k_ = st[4];
  e_ = st[5];
  nut_ = st[6];
  inlet_ = st[7];
  seeded_ = true; // the turbulence of a restored run is its own
}

} // namespace propdune::cfd
