// The DEM system (conventions: include/propdune/dem/system.hpp): materials and pair coefficients
// (the seed's Eqs 13, 17, 21 corrected), adding grains, groups and walls, the velocity-Verlet
// step, the health checks and the energy diagnostics.
#include "propdune/dem/system.hpp"
#include "system_internal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/core/rayleigh_time.hpp"

namespace propdune::dem {

namespace {

// The state's health (finite values, kBlowUpSpeed) is checked every this many steps: a scan of
// all grains, kept off most steps.
constexpr long kHealthCheckInterval = 256;
// A grain faster than this (m/s) in these experiments means the energy blew up: far above the
// speeds of the calibration tests and of the slot flows.
constexpr double kBlowUpSpeed = 100.0;

} // namespace

PairCoefficients pair_coefficients(const Material& a, const Material& b, const ContactSpec& spec,
                                   double rolling_viscous) {
  if (!(spec.restitution > 0 && spec.restitution <= 1))
    throw std::invalid_argument(fmt::format("restitution {} outside (0, 1]", spec.restitution));
  if (!(spec.static_friction >= 0) || !(spec.rolling_friction >= 0))
    throw std::invalid_argument("friction coefficients must be >= 0");
  PairCoefficients c;
  // Eq. 13: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2.
  c.E_star = 1.0 / ((1 - a.poisson_ratio * a.poisson_ratio) / a.young_modulus +
                    (1 - b.poisson_ratio * b.poisson_ratio) / b.young_modulus);
  // Eq. 21 corrected (Mindlin): 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2.
  c.G_star = 1.0 / ((2 - a.poisson_ratio) / a.shear_modulus() + (2 - b.poisson_ratio) / b.shear_modulus());
  // Eqs 15-18 (Tsuji et al. 1992): eta = 2 sqrt(5/6) |beta| sqrt(S m*); the constant part here.
  c.damping = 2.0 * std::sqrt(5.0 / 6.0) * std::abs(restitution_beta(spec.restitution));
  c.tangential_damping = c.damping * std::sqrt(4.0 * c.G_star / c.E_star); // S_t / S_n = 8 G* / (2 E*)
  c.mu_s = spec.static_friction;
  c.mu_r = spec.rolling_friction;
  c.rolling_viscous = rolling_viscous;
  return c;
}

double rayleigh_time(const Material& m, double radius) {
  return propdune::rayleigh_time(m.density, m.young_modulus, m.poisson_ratio, radius); // core/rayleigh_time.hpp
}

System::System(Settings settings, std::vector<Material> materials)
    : settings_(settings), materials_(std::move(materials)), nmat_(static_cast<int>(materials_.size())) {
  if (materials_.empty()) throw std::invalid_argument("DEM system without materials");
  for (const auto& m : materials_)
    if (!(m.density > 0 && m.young_modulus > 0 && m.poisson_ratio > -1 && m.poisson_ratio < 0.5))
      throw std::invalid_argument(fmt::format("material '{}': density, Young's modulus > 0 and Poisson ratio in "
                                              "(-1, 0.5) required", m.name));
  if (!(settings_.dt > 0)) throw std::invalid_argument("DEM time step must be > 0");
  if (!(settings_.skin > 0)) throw std::invalid_argument("DEM neighbour skin must be > 0");
  settings_.threads = std::max(1, settings_.threads);
  check_periodic();
  coeff_.resize(static_cast<std::size_t>(nmat_ * nmat_));
  for (int a = 0; a < nmat_; ++a)
    for (int b = 0; b < nmat_; ++b) coeff_[a * nmat_ + b] = pair_coefficients(materials_[a], materials_[b], {});
}

void System::set_contact(int a, int b, const ContactSpec& spec, double rolling_viscous) {
  if (a < 0 || b < 0 || a >= nmat_ || b >= nmat_) throw std::invalid_argument("set_contact: no such material");
  coeff_[a * nmat_ + b] = pair_coefficients(materials_[a], materials_[b], spec, rolling_viscous);
  coeff_[b * nmat_ + a] = coeff_[a * nmat_ + b];
}

int System::add_particle(const Vec3& x, const Vec3& v, double radius, int material, int group) {
  if (!(radius > 0) || material < 0 || material >= nmat_ || group >= static_cast<int>(groups_.size()))
    throw std::invalid_argument(fmt::format("add_particle: radius {} m, material {}, group {}", radius, material, group));
  stash_history();
  const double m = detail::sphere_mass(materials_[material].density, radius);
  p_.x.push_back(x);
  p_.v.push_back(v);
  p_.w.push_back(Vec3::Zero());
  p_.f.push_back(Vec3::Zero());
  p_.t.push_back(Vec3::Zero());
  p_.f_ext.push_back(Vec3::Zero());
  p_.radius.push_back(radius);
  p_.mass.push_back(m);
  p_.inv_mass.push_back(1.0 / m);
  p_.inv_inertia.push_back(1.0 / detail::sphere_inertia(m, radius));
  p_.material.push_back(material);
  p_.id.push_back(next_id_);
  p_.group.push_back(group);
  for (std::size_t k = 0; k < walls_.size(); ++k) wall_hist_t_.push_back(Vec3::Zero());
  if (!wall_hist_r_.empty()) // else allocated (zero) when the EPSD model first needs it
    for (std::size_t k = 0; k < walls_.size(); ++k) wall_hist_r_.push_back(Vec3::Zero());
  return next_id_++;
}

int System::add_group(const Group& g) {
  groups_.push_back(g);
  return static_cast<int>(groups_.size()) - 1;
}

int System::add_wall(const Wall& w) {
  if (w.material < 0 || w.material >= nmat_) throw std::invalid_argument("add_wall: no such material");
  if (!p_.x.empty()) throw std::logic_error("add walls before particles");
  Wall c = w;
  c.normal.normalize();
  c.u_axis = (c.u_axis - c.u_axis.dot(c.normal) * c.normal).normalized();
  walls_.push_back(std::move(c));
  wall_force_.push_back(Vec3::Zero());
  try {
    check_periodic();
  } catch (...) {
    walls_.pop_back();
    wall_force_.pop_back();
    throw;
  }
  return static_cast<int>(walls_.size()) - 1;
}

long System::index_of(int id) const {
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.id[i] == id) return static_cast<long>(i);
  return -1;
}

void System::check_periodic() const {
  const double len = settings_.periodic_x_length;
  if (len == 0) return;
  const double extent = settings_.domain_hi.x() - settings_.domain_lo.x();
  if (!(std::isfinite(len) && len > 0 && len <= extent))
    throw std::invalid_argument(fmt::format("DEM periodic_x_length = {} m: must be 0 (not periodic) or in (0, {}] m, "
                                            "the domain's x extent domain_hi.x - domain_lo.x", len, extent));
  // The list's cells wrap along x: at least 3 of them (so the 3 cells around one are distinct,
  // which also makes L > 2 (d_max + skin): one image of a pair within reach).
  if (!p_.x.empty()) {
    const double reach = 2 * *std::max_element(p_.radius.begin(), p_.radius.end()) + settings_.skin;
    if (static_cast<long>(len / reach) < detail::kMinPeriodicCells)
      throw std::invalid_argument(fmt::format(
          "DEM periodic_x_length = {:.6g} m: at least {} list cells of 2 r_max + skin = {:.6g} m required, so "
          "periodic_x_length >= {:.6g} m (more than 2 (largest diameter + skin) = {:.6g} m)",
          len, detail::kMinPeriodicCells, reach, detail::kMinPeriodicCells * reach, 2 * reach));
  }
  // A wall that is (or tilts to) not parallel to x would cut the periodic direction.
  for (const Wall& w : walls_) {
    const Vec3 n = w.normal.normalized(), k = w.hinge_axis.normalized();
    const bool tilts = w.tilt_rate != 0 && w.tilt_end > w.tilt_start;
    // Rodrigues: the rotated normal keeps n_x = 0 iff (k x n)_x = 0 and k_x (k . n) = 0.
    const bool tilts_off_x =
        tilts && (std::abs(k.cross(n).x()) > detail::kParallelTolerance ||
                  std::abs(k.x() * k.dot(n)) > detail::kParallelTolerance);
    if (std::abs(n.x()) > detail::kParallelTolerance || tilts_off_x)
      throw std::invalid_argument(fmt::format(
          "DEM wall '{}': its normal ({:.3g}, {:.3g}, {:.3g}){} has an x component, but periodic_x_length = {:.6g} m "
          "makes x periodic: walls must be parallel to x (normal_x = 0 at all times)",
          w.name, n.x(), n.y(), n.z(), tilts_off_x ? " tilts to one that" : "", len));
  }
}

void System::compute_forces_now() {
  settings_.threads = std::max(1, settings_.threads);
  if (list_needs_rebuild()) build_list();
  predict_end_velocities();
  compute_forces(false);
}

void System::predict_end_velocities() {
  // End-of-step velocity estimates for the damping (see RelativeMotion): v + a dt/2 with the
  // forces of the previous step. The kick-drift pass computes them on the fly; this is for the
  // first step and after a rebuild (which reorders the grains).
  const std::size_t n = p_.size();
  const double h = 0.5 * settings_.dt;
  v_end_.resize(n);
  w_end_.resize(n);
#pragma omp parallel for num_threads(settings_.threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    v_end_[i] = p_.v[i] + (h * p_.inv_mass[i]) * p_.f[i];
    w_end_[i] = p_.w[i] + (h * p_.inv_inertia[i]) * p_.t[i];
  }
}

// ---------------------------------------------------------------------------------------------
// Integration

void System::step() {
  const double dt = settings_.dt;
  settings_.threads = std::max(1, settings_.threads); // (mutable_settings may have set 0)
  if (stats_.steps == 0 || !list_valid_) {
    if (list_needs_rebuild()) build_list();
    if (stats_.steps == 0) { // forces at t = 0 for the first half kick
      predict_end_velocities();
      compute_forces(false);
    }
  }
  const bool stale = settings_.periodic_x_length > 0 ? kick_drift<true>() : kick_drift<false>();
  kick_load_walls(true); // load-controlled walls: the same kick-drift (walls.cpp)
  time_ += dt;
  if (stale) { // (the list is valid here unless grains were added or removed by hand)
    build_list();
    predict_end_velocities(); // the grains were reordered (and maybe some removed)
  }
  compute_forces(true);
  kick_load_walls(false);
  ++stats_.steps;
  if (stats_.steps % kHealthCheckInterval == 0) check_health();
}

template <bool Periodic> bool System::kick_drift() {
  // Kick and drift; on the way, the end-of-step velocity estimates for the damping (v + a dt/2
  // with the forces of the previous step, as predict_end_velocities), the wrap of a periodic x
  // and the rebuild check (its drift the minimum image: a grain crossing the seam keeps the list).
  const double dt = settings_.dt, h = 0.5 * dt;
  const double len = settings_.periodic_x_length, half = 0.5 * len, x_lo = settings_.domain_lo.x();
  const std::size_t n = p_.size();
  v_end_.resize(n);
  w_end_.resize(n);
  const bool check = list_valid_ && x_ref_.size() == n;
  const double lim2 = detail::list_drift_limit2(settings_.skin);
  bool moved = false;
#pragma omp parallel for num_threads(settings_.threads) schedule(static) reduction(|| : moved)
  for (std::size_t i = 0; i < n; ++i) {
    const double a = h * p_.inv_mass[i], b = h * p_.inv_inertia[i];
    const Vec3 vh = p_.v[i] + a * p_.f[i], wh = p_.w[i] + b * p_.t[i];
    p_.v[i] = vh;
    p_.w[i] = wh;
    v_end_[i] = vh + a * p_.f[i];
    w_end_[i] = wh + b * p_.t[i];
    p_.x[i] += dt * vh;
    if constexpr (Periodic) p_.x[i].x() = detail::wrap_periodic(p_.x[i].x(), x_lo, len);
    if (check && detail::separation<Periodic>(p_.x[i], x_ref_[i], len, half).squaredNorm() > lim2) moved = true;
  }
  return !check || moved;
}

void System::run(long steps) {
  for (long s = 0; s < steps; ++s) step();
}

void System::check_health() const {
  double vmax = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.x[i].allFinite() || !p_.v[i].allFinite() || !p_.w[i].allFinite())
      throw SolverError(fmt::format("DEM: grain {} has a non-finite position or velocity at t = {:.6g} s: the "
                                    "time step ({:.3g} s) is far too large or a wall moved through the grains",
                                    p_.id[i], time_, settings_.dt));
    vmax = std::max(vmax, p_.v[i].norm());
  }
  if (vmax > kBlowUpSpeed)
    throw SolverError(fmt::format("DEM: a grain moves at {:.3g} m/s at t = {:.6g} s: the energy blew up. Likely "
                                  "causes: the time step ({:.3g} s) is too large or overlapping grains were inserted",
                                  vmax, time_, settings_.dt));
}

// ---------------------------------------------------------------------------------------------
// Diagnostics

double System::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * p_.v[i].squaredNorm() + 0.5 * p_.w[i].squaredNorm() / p_.inv_inertia[i];
  return e;
}

double System::potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e -= p_.mass[i] * settings_.gravity.dot(p_.x[i]);
  return e;
}

double System::elastic_energy() const {
  double e = 0;
  auto spring = [&](const PairCoefficients& c, double R, double d, const Vec3& xi) {
    // (2/5) k d^{5/2} with k = (4/3) E* sqrt(R*); tangential S_t xi^2 / 2 with S_t = 8 G* sqrt(R* d)
    // at this overlap (contact_law.hpp).
    return 0.4 * hertz_k(c.E_star, R) * d * d * std::sqrt(d) + 4.0 * c.G_star * std::sqrt(R * d) * xi.squaredNorm();
  };
  for (std::size_t i = 0; i + 1 < list_start_.size(); ++i)
    for (std::size_t k = list_start_[i]; k < list_start_[i + 1]; ++k) {
      const std::size_t j = static_cast<std::size_t>(list_j_[k]);
      Vec3 d = p_.x[i] - p_.x[j];
      if (settings_.periodic_x_length > 0)
        d.x() = detail::min_image(d.x(), settings_.periodic_x_length, 0.5 * settings_.periodic_x_length);
      const double rs = p_.radius[i] + p_.radius[j], dist = d.norm();
      if (dist < rs)
        e += spring(coefficients(p_.material[i], p_.material[j]), p_.radius[i] * p_.radius[j] / rs, rs - dist,
                    hist_t_[k]);
    }
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    const detail::WallFace face = detail::wall_face(walls_[k], time_);
    if (!face.pose.active) continue;
    for (std::size_t i = 0; i < p_.size(); ++i) {
      Vec3 n, q;
      double d;
      if (detail::wall_contact(face, p_.x[i], p_.radius[i], n, d, q))
        e += spring(coefficients(p_.material[i], walls_[k].material), p_.radius[i], d,
                    wall_hist_t_[i * walls_.size() + k]);
    }
  }
  return e;
}

RestState System::rest_state() const {
  RestState s;
  std::size_t count = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.group[i] >= 0) continue;
    s.max_speed = std::max(s.max_speed, p_.v[i].norm());
    s.mean_kinetic += 0.5 * p_.mass[i] * p_.v[i].squaredNorm();
    s.max_spin_speed = std::max(s.max_spin_speed, p_.w[i].norm() * p_.radius[i]);
    ++count;
  }
  if (count) s.mean_kinetic /= static_cast<double>(count);
  return s;
}

double System::bytes_per_particle() const {
  const double n = std::max<double>(1.0, static_cast<double>(p_.size()));
  auto bytes = [](const auto& v) { return static_cast<double>(v.size() * sizeof(v[0])); };
  const double per = 6 * sizeof(Vec3) /*x v w f t x_ref*/ + 4 * sizeof(double) + 3 * sizeof(int);
  const double list = bytes(list_j_) + bytes(hist_t_) + bytes(hist_r_) + bytes(list_start_);
  const double walls = bytes(wall_hist_t_) + bytes(wall_hist_r_);
  const double scratch = bytes(v_end_) + bytes(w_end_) + bytes(wall_mask_) + bytes(block_) + bytes(cross_base_) +
                         bytes(cross_in_start_) + bytes(cross_in_) + bytes(cross_f_) + bytes(cross_t_) +
                         bytes(buf_wall_);
  return per + (list + walls + scratch) / n;
}

} // namespace propdune::dem
