// The bedload cell's fluid column (see include/propdune/cfd/column_flow.hpp for the model).
#include "propdune/cfd/column_flow.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>

#include "propdune/cfd/slot_flow.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/core/error.hpp"
#include "propdune/core/gsl_error_guard.hpp"

namespace propdune::cfd {

namespace {

// van Driest (1956): the damping length of the mixing length near a smooth wall, in wall units.
constexpr double kVanDriestA = 26.0;

/// Volume of the sphere slab between heights a < b relative to the centre (|a|, |b| <= r):
/// pi [r^2 z - z^3/3] from a to b.
double slab_volume(double r, double a, double b) {
  auto prim = [r](double z) { return r * r * z - z * z * z / 3.0; };
  return std::numbers::pi * (prim(b) - prim(a));
}

} // namespace

ColumnFlow::ColumnFlow(const ColumnFlowSettings& s) : s_(s), n_(s.cells) {
  if (!(s.height > 0) || !std::isfinite(s.height))
    throw InputError(fmt::format("column flow: height {} m must be positive", s.height));
  if (n_ < 2) throw InputError(fmt::format("column flow: {} cells; at least 2", n_));
  if (!(s.aperture > 0)) throw InputError(fmt::format("column flow: aperture {} m must be positive", s.aperture));
  if (!(s.density > 0) || !(s.viscosity > 0))
    throw InputError(fmt::format("column flow: density {} kg/m^3 and viscosity {} Pa s must be positive", s.density,
                                 s.viscosity));
  if (!(s.max_solid_fraction > 0 && s.max_solid_fraction < 1))
    throw InputError(fmt::format("column flow: max_solid_fraction {} outside (0, 1)", s.max_solid_fraction));
  dz_ = s.height / n_;
  nu_ = s.viscosity / s.density;
  const auto n = static_cast<std::size_t>(n_);
  u_.assign(n, 0.0);
  phi_.assign(n, 0.0);
  K_.assign(n, 0.0);
  KV_.assign(n, 0.0);
  nu_t_.assign(n + 1, 0.0);
  diag_.assign(n, 0.0);
  off_.assign(n - 1, 0.0);
}

void ColumnFlow::set_solid_fraction(std::vector<double> phi) {
  if (phi.size() != u_.size())
    throw InputError(fmt::format("column flow: {} solid fractions for {} cells", phi.size(), u_.size()));
  for (double p : phi)
    if (!(p >= 0 && p < 1)) throw SolverError(fmt::format("column flow: solid fraction {} outside [0, 1)", p));
  phi_ = std::move(phi);
}

void ColumnFlow::set_drag(std::vector<double> K, std::vector<double> KV) {
  if (K.empty() && KV.empty()) {
    std::fill(K_.begin(), K_.end(), 0.0);
    std::fill(KV_.begin(), KV_.end(), 0.0);
    return;
  }
  if (K.size() != u_.size() || KV.size() != u_.size())
    throw InputError(fmt::format("column flow: drag given on {} / {} cells for {}", K.size(), KV.size(), u_.size()));
  for (std::size_t k = 0; k < K.size(); ++k)
    if (!(K[k] >= 0) || !std::isfinite(KV[k]))
      throw SolverError(fmt::format("column flow: drag coefficient {} (K V {}) in cell {} is not usable", K[k], KV[k], k));
  K_ = std::move(K);
  KV_ = std::move(KV);
}

void ColumnFlow::set_velocity(std::vector<double> u) {
  if (u.size() != u_.size())
    throw InputError(fmt::format("column flow: {} velocities for {} cells", u.size(), u_.size()));
  for (double v : u)
    if (!std::isfinite(v)) throw InputError("column flow: a velocity to restore is not finite");
  u_ = std::move(u);
}

double ColumnFlow::face_friction_rate(double speed) const {
  if (!s_.face_friction) return 0.0;
  return cfd::face_friction_rate(speed, s_.aperture, nu_, s_.face_roughness, !s_.turbulent);
}

double ColumnFlow::shear_stress(int f) const {
  const auto F = static_cast<std::size_t>(f);
  if (f <= 0) return s_.density * (1 - phi_[0]) * (nu_ + nu_t_[0]) * u_[0] / (0.5 * dz_);
  if (f >= n_) return -s_.density * (1 - phi_[F - 1]) * (nu_ + nu_t_[F]) * u_[F - 1] / (0.5 * dz_);
  const double eps = 0.5 * ((1 - phi_[F - 1]) + (1 - phi_[F]));
  return s_.density * eps * (nu_ + nu_t_[F]) * (u_[F] - u_[F - 1]) / dz_;
}

double ColumnFlow::flow_rate() const {
  double q = 0;
  for (std::size_t k = 0; k < u_.size(); ++k) q += (1 - phi_[k]) * u_[k] * dz_;
  return q;
}

void ColumnFlow::update_eddy_viscosity() {
  std::fill(nu_t_.begin(), nu_t_.end(), 0.0);
  if (!s_.turbulent) {
    turbulent_share_ = 0; // laminar by choice
    return;
  }
  // Friction velocities of the two walls: at the top, its own shear; at the bottom, the largest
  // fluid shear below the velocity maximum (the bed surface when there is a bed, else the floor).
  const auto top = static_cast<std::size_t>(std::max_element(u_.begin(), u_.end()) - u_.begin());
  double tau_b = 0;
  for (int f = 0; f <= static_cast<int>(top); ++f) tau_b = std::max(tau_b, std::abs(shear_stress(f)));
  const double u_tau_b = std::sqrt(tau_b / s_.density), u_tau_t = std::sqrt(std::abs(shear_stress(n_)) / s_.density);
  auto damped = [this](double y, double u_tau) {
    return closures::von_karman * y * (1 - std::exp(-y * u_tau / (nu_ * kVanDriestA)));
  };
  // The regime of the open channel over the bed: Churchill's turbulent share on its hydraulic
  // diameter, the same transition as the ROM's friction law (closures::slot_turbulent_share), so
  // the cell is laminar where the ROM's slot is. The open height is Li & Sawamoto's integral over
  // the whole column (the bed's pores add nothing).
  double open_height = 0;
  for (double p : phi_) open_height += std::max(0.0, 1 - p / s_.max_solid_fraction) * dz_;
  if (open_height > 0) {
    const double Dh = s_.face_friction ? 2 * s_.aperture * open_height / (s_.aperture + open_height) : 2 * open_height;
    const double Re = std::abs(flow_rate()) / open_height * Dh / nu_;
    turbulent_share_ = closures::slot_turbulent_share(Re, s_.face_roughness / Dh);
  } else {
    turbulent_share_ = 0;
  }
  double open_depth = 0; // Li & Sawamoto's integral of (1 - phi/phi_max) from the floor
  for (int f = 1; f < n_; ++f) {
    const auto F = static_cast<std::size_t>(f);
    open_depth += std::max(0.0, 1 - phi_[F - 1] / s_.max_solid_fraction) * dz_;
    const double l = std::min(damped(open_depth, u_tau_b), damped(s_.height - f * dz_, u_tau_t));
    nu_t_[F] = turbulent_share_ * l * l * std::abs(u_[F] - u_[F - 1]) / dz_;
  }
}

void ColumnFlow::solve(const std::vector<double>& rhs, std::vector<double>& x) const {
  const auto n = static_cast<std::size_t>(n_);
  x.assign(n, 0.0);
  gsl_vector_const_view d = gsl_vector_const_view_array(diag_.data(), n);
  gsl_vector_const_view e = gsl_vector_const_view_array(off_.data(), n - 1);
  gsl_vector_const_view b = gsl_vector_const_view_array(rhs.data(), n);
  gsl_vector_view xv = gsl_vector_view_array(x.data(), n);
  const GslErrorHandlerOff gsl_errors_as_status;
  const int status = gsl_linalg_solve_symm_tridiag(&d.vector, &e.vector, &b.vector, &xv.vector);
  if (status != GSL_SUCCESS)
    throw SolverError(fmt::format("column flow: the tridiagonal solve failed ({})", gsl_strerror(status)));
}

double ColumnFlow::step(double dt, const ColumnDrive& drive) {
  if (!(dt > 0) || !std::isfinite(dt)) throw SolverError(fmt::format("column flow: time step {} s", dt));
  update_eddy_viscosity();
  const double rho = s_.density;
  const auto n = static_cast<std::size_t>(n_);
  // Conductances rho eps (nu + nu_t) / distance of each face (walls: half a cell to the wall).
  std::vector<double> c(n + 1, 0.0);
  c[0] = rho * (1 - phi_[0]) * (nu_ + nu_t_[0]) / (0.5 * dz_);
  c[n] = rho * (1 - phi_[n - 1]) * (nu_ + nu_t_[n]) / (0.5 * dz_);
  for (std::size_t f = 1; f < n; ++f)
    c[f] = rho * 0.5 * ((1 - phi_[f - 1]) + (1 - phi_[f])) * (nu_ + nu_t_[f]) / dz_;
  std::vector<double> lambda(n), rhs0(n), rhs1(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double eps = 1 - phi_[k];
    lambda[k] = face_friction_rate(std::abs(u_[k]));
    diag_[k] = rho * eps * dz_ / dt + dz_ * (rho * eps * lambda[k] + K_[k]) + c[k] + c[k + 1];
    if (k + 1 < n) off_[k] = -c[k + 1];
    rhs0[k] = rho * eps * dz_ / dt * u_[k] + dz_ * KV_[k];
    rhs1[k] = dz_ * eps; // the response to a unit pressure gradient
  }
  std::vector<double> a, b;
  solve(rhs0, a);
  solve(rhs1, b);
  if (drive.kind == ColumnDrive::Kind::pressure_gradient) {
    G_ = drive.value;
  } else {
    double qa = 0, qb = 0;
    for (std::size_t k = 0; k < n; ++k) {
      qa += (1 - phi_[k]) * a[k] * dz_;
      qb += (1 - phi_[k]) * b[k] * dz_;
    }
    G_ = (drive.value - qa) / qb;
  }
  ColumnBalance bal;
  std::vector<double> u_new(n);
  for (std::size_t k = 0; k < n; ++k) u_new[k] = a[k] + G_ * b[k];
  for (std::size_t k = 0; k < n; ++k) {
    const double eps = 1 - phi_[k];
    bal.driving += eps * G_ * dz_;
    bal.face_friction += rho * eps * lambda[k] * u_new[k] * dz_;
    bal.drag += (K_[k] * u_new[k] - KV_[k]) * dz_;
    bal.storage += rho * eps * (u_new[k] - u_[k]) / dt * dz_;
  }
  bal.floor_shear = c[0] * u_new[0];
  bal.top_shear = c[n] * u_new[n - 1];
  for (double v : u_new)
    if (!std::isfinite(v)) throw SolverError("column flow: the velocity is not finite: the fluid blew up");
  u_ = std::move(u_new);
  balance_ = bal;
  return G_;
}

SphereSlices ColumnFlow::sphere_slices(double z, double r) const {
  SphereSlices s;
  const int lo = std::clamp(static_cast<int>(std::floor((z - r) / dz_)), 0, n_ - 1);
  const int hi = std::clamp(static_cast<int>(std::floor((z + r) / dz_)), 0, n_ - 1);
  s.first = lo;
  s.volume.assign(static_cast<std::size_t>(hi - lo + 1), 0.0);
  for (int k = lo; k <= hi; ++k) {
    // The cell's extent relative to the centre, the end cells reaching past the column's ends.
    const double a = k == 0 ? -r : std::clamp(k * dz_ - z, -r, r);
    const double b = k == n_ - 1 ? r : std::clamp((k + 1) * dz_ - z, -r, r);
    if (b > a) s.volume[static_cast<std::size_t>(k - lo)] = slab_volume(r, a, b);
  }
  return s;
}

double ColumnFlow::mean_velocity(const SphereSlices& s) const {
  double vu = 0, v = 0;
  for (std::size_t i = 0; i < s.volume.size(); ++i) {
    vu += s.volume[i] * u_[static_cast<std::size_t>(s.first) + i];
    v += s.volume[i];
  }
  return v > 0 ? vu / v : 0.0;
}

} // namespace propdune::cfd
