// The 1-D slot model: prepared constants and the right-hand side (see model.hpp for the PDEs,
// the discretisation and the state layout). The RHS is a hot path: no allocation, O(N).
#include "propdune/rom/model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/closures/suspension_profile.hpp"
#include "propdune/core/root_find.hpp"

namespace propdune::rom {

namespace cl = propdune::closures;

namespace {

// Perforation jet: a plane turbulent jet (Rajaratnam, N. 1976, "Turbulent Jets", Elsevier, ch. 2),
// centreline velocity u_m = U_j min(1, kJetDecay sqrt(b0 / x)), half-width b = kJetSpread x + b0/2.
constexpr double kJetDecay = 2.47;
constexpr double kJetSpread = 0.1;
constexpr double kJetMinDistance = 1e-9; // m: x floored so that sqrt(b0 / x) is finite at x = 0
constexpr double kJetExcessWidth = 0.05; // width of the smooth max of jet and channel velocity, x U

/// A perforation's plane jet (exit velocity U_j, side b0, centre height z_c) at distance x and height
/// z: its velocity u_m exp(-ln2 ((z - z_c) / b)^2), u_m = U_j min(1, 2.47 sqrt(b0 / x)) e^(-x / l_f),
/// b = 0.1 x + b0/2, l_f the faces' friction length (jet_friction_length), and the fade (1 - 2b/gap)^2
/// of its excess over the channel flow as it fills the open channel gap (0 once 2b reaches it). The
/// bank's scour (SlotModel::local) and the grains' flight (stream_heights) both ride this jet.
struct JetSample {
  double velocity, fade;
};
JetSample plane_jet(double U_j, double b0, double z_c, double x, double z, double gap, double friction_length) {
  const double xe = std::max(x, kJetMinDistance);
  const double um = U_j * std::min(1.0, kJetDecay * std::sqrt(b0 / xe)) * std::exp(-xe / friction_length);
  const double b = kJetSpread * xe + 0.5 * b0, dz = (z - z_c) / b;
  const double fill = std::max(0.0, 1.0 - 2.0 * b / gap);
  return {um * std::exp(-std::numbers::ln2 * dz * dz), fill * fill};
}

// Floors that keep the RHS finite and smooth where the flow stops or the bank fills the slot.
constexpr double kMinGapDiameters = 0.5;       // open channel over the bank >= half a grain
constexpr double kMinReynolds = 1e-12;         // channel Re: the friction law stays finite at Q = 0
constexpr double kMinShearVelocity = 1e-12;    // m/s: Rouse number w_s / (kappa u*) finite in still fluid
constexpr double kSlopeRegularisation = 1e-12; // |S| as sqrt(S^2 + 1e-12): smooth at S = 0 (1e-6 in S)

// Root of c F(c) = E_s to a few ulps: 1e-18 absolute (the volume fractions the estimate reaches
// are far larger) and 4 machine epsilons relative.
constexpr RootTolerances kConcentrationTolerance{1e-18, 4 * std::numeric_limits<double>::epsilon()};

} // namespace

double jet_friction_length(double U_j, double aperture, double nu, double wall_roughness) {
  // Two faces W apart each take tau = (f/8) rho u^2 (f Darcy's, f/4 Fanning's) from the jet, whose
  // momentum flux per unit aperture J = int rho u^2 dz then falls as dJ/dx = -(f / 4W) J. At a given
  // spread the centreline velocity goes as sqrt(J): e^(-x f / 8W). f is the slot law's at the exit
  // (D_h = 2W), held along the jet (docs/design.md 2.2).
  const double Dh = 2.0 * aperture;
  const double f = cl::darcy_friction_slot(std::max(U_j * Dh / nu, kMinReynolds), wall_roughness / Dh);
  return 8.0 * aperture / f;
}

std::vector<double> stream_heights(double z0, const JetKinematics& jet, double w_s, double tau_p,
                                   std::span<const double> xs) {
  if (!(w_s > 0 && tau_p > 0 && std::isfinite(w_s) && std::isfinite(tau_p)))
    return std::vector<double>(xs.size(), z0);
  auto fluid = [&](double x, double z) {
    const JetSample js =
        plane_jet(jet.exit_velocity, jet.size, jet.height, x, z, jet.channel, jet.friction_length);
    return jet.floor_velocity + std::max(js.velocity - jet.floor_velocity, 0.0) * js.fade;
  };
  // State (x, z, u, w); the grain relaxes to the fluid's u and to the settling -w_s at the rate 1 / tau_p.
  struct S { double x, z, u, w; };
  auto rate = [&](const S& q) {
    return S{q.u, q.w, (fluid(q.x, q.z) - q.u) / tau_p, (-w_s - q.w) / tau_p};
  };
  std::vector<double> out;
  out.reserve(xs.size());
  S q{0.0, z0, jet.exit_velocity, 0.0};
  // Heun's method; the step resolves the relaxation and the jet's near field.
  const double dt = std::min(0.1 * tau_p, 0.125 * jet.size / std::max(jet.exit_velocity, jet.floor_velocity));
  std::size_t k = 0;
  while (k < xs.size() && xs[k] <= 0) out.push_back(z0), ++k;
  while (k < xs.size()) {
    if (q.z < 0) { // landed on any bank
      out.resize(xs.size(), q.z);
      break;
    }
    const S a = rate(q);
    const S p{q.x + dt * a.x, q.z + dt * a.z, q.u + dt * a.u, q.w + dt * a.w};
    const S c = rate(p);
    const S n{q.x + 0.5 * dt * (a.x + c.x), q.z + 0.5 * dt * (a.z + c.z), q.u + 0.5 * dt * (a.u + c.u),
              q.w + 0.5 * dt * (a.w + c.w)};
    for (; k < xs.size() && xs[k] <= n.x; ++k) out.push_back(q.z + (n.z - q.z) * (xs[k] - q.x) / (n.x - q.x));
    q = n;
  }
  return out;
}

SlotModel::SlotModel(const Case& c, const cl::ClosureSet& set)
    : N_(c.numerics.cells), per_cell_(set.suspension_profile == cl::SuspensionProfile::cloud ? 3 : 2),
      H_(c.slot.height), W_(c.slot.aperture),
      dx_(c.slot.length / c.numerics.cells), ks_(c.slot.wall_roughness), rho_f_(c.fluid.density),
      nu_(c.fluid.kinematic_viscosity()), rho_s_(c.proppant.density), d_(c.proppant.diameter()),
      R_(c.proppant.density / c.fluid.density - 1.0), g_(c.numerics.gravity),
      phi_b_(c.proppant.packing_fraction) {
  // A horizontal well's perforations (a vertical well has none: its inlet is the full height).
  for (const Perforation& p : c.slot.perforations) jets_.push_back({p.height, p.size, p.share, p.area(W_), {}});
  // Settling: terminal velocity from the drag curve (not Stokes: Re_p is O(100) for frac sand),
  // wall retardation between the faces, Richardson-Zaki exponent at the terminal Re.
  v_t_ = cl::terminal_velocity(d_, rho_s_, rho_f_, c.fluid.viscosity, g_, set.drag_curve);
  Re_t_ = v_t_ * d_ / nu_;
  n_rz_ = cl::richardson_zaki_exponent(Re_t_);
  f_w_ = set.wall_factor ? cl::wall_factor(d_ / W_, Re_t_) : 1.0;
  w_s_ = v_t_ * f_w_;

  // Threshold: Soulsby-Whitehouse on a flat bed, scaled by the bank's friction (its repose angle
  // from the DEM-fitted law) relative to the natural sand the curve was made for.
  phi_r_ = set.repose_angle(c.contacts, d_ / W_); // between the faces W apart (design.md 2.3.5)
  tan_phi_ = std::tan(phi_r_);
  const double Dstar = cl::dimensionless_diameter(d_, R_, g_, nu_);
  theta_c0_ = cl::critical_shields_soulsby(Dstar) * tan_phi_ / std::tan(set.shields_reference_angle);
  shields_width_ = set.shields_width;
  salt_K_ = set.saltation_K;
  creep_coefficient_ = cl::creep_coefficient(set.creep_params(c));
  entrainment_A_ = set.entrainment_A;
  entrainment_scale_ = set.entrainment_scale;
  suspension_profile_ = set.suspension_profile;
  diffusivity_coefficient_ = set.suspension_diffusivity;
  particle_reynolds_06_ = std::pow(std::sqrt(R_ * g_ * d_) * d_ / nu_, 0.6);
  avalanche_K_ = set.avalanche_K;
  avalanche_onset_width_ = set.avalanche_onset_width;
  availability_height_ = set.availability_diameters * d_;
  einstein_partition_ = set.einstein_partition;
  // The inlet's lowest opening and the inflow through it: a vertical well's full height, or the
  // lowest perforation (the first a rising bank would block).
  clears_inlet_ = set.inflow_clears_inlet;
  inlet_open_height_ = 0.0;
  inlet_flow_area_ = W_ * H_;
  inlet_opening_size_ = H_;
  inlet_sweep_ratio_ = set.inlet_sweep_ratio;
  if (!jets_.empty()) {
    const Jet* low = &jets_.front();
    for (const Jet& j : jets_)
      if (j.height - 0.5 * j.size < low->height - 0.5 * low->size) low = &j;
    inlet_open_height_ = std::max(low->height - 0.5 * low->size, 0.0);
    inlet_flow_area_ = low->area / low->share;
    inlet_opening_size_ = low->size;
  }
  face_holding_velocity_ = cl::face_holding_velocity(d_, phi_b_, rho_s_, rho_f_, c.fluid.viscosity, g_, tan_phi_);
  walls_ = {W_, ks_, nu_, d_, set.bank_grain_roughness, set.bank_mobile_roughness, R_ * g_ * d_};

  work_.stream_deposit.resize(N_);
  work_.memo.resize(static_cast<std::size_t>(N_));
  work_.terms.resize(static_cast<std::size_t>(N_));
  double t = 0;
  double Q_max = 0;
  for (const auto& s : c.schedule) {
    t += s.duration;
    stage_ends_.push_back(t);
    stage_Q_.push_back(s.rate);
    stage_c_.push_back(s.concentration);
    Q_max = std::max(Q_max, s.rate);
  }
  // Each jet's friction length at each stage's rate (the right-hand side asks for it per cell).
  for (Jet& j : jets_)
    for (double Q : stage_Q_)
      j.stage_friction_length.push_back(jet_friction_length(j.exit_velocity(Q), W_, nu_, ks_));
  // The slurry's stream lines from each perforation, per stage (docs/design.md 2.3.10).
  if (!jets_.empty() && set.perforation_stream) {
    // The grains' velocity relaxation time under their weight and drag, with the added mass of a
    // sphere (C_m = 1/2): tau_p = w_s (rho_s + rho_f / 2) / ((rho_s - rho_f) g).
    const double tau_p = w_s_ * (rho_s_ + 0.5 * rho_f_) / ((rho_s_ - rho_f_) * g_);
    std::vector<double> xs(static_cast<std::size_t>(N_));
    for (int i = 0; i < N_; ++i) xs[static_cast<std::size_t>(i)] = x_center(i);
    for (std::size_t k = 0; k < stage_Q_.size(); ++k) {
      std::vector<double> lines;
      const double Q = stage_Q_[k];
      if (Q > 0) {
        lines.resize(jets_.size() * static_cast<std::size_t>(N_ * kStreamLines));
        for (std::size_t j = 0; j < jets_.size(); ++j) {
          const Jet& jt = jets_[j];
          const double U_j = jt.exit_velocity(Q);
          const JetKinematics kin{jt.height, jt.size, U_j, Q / (W_ * H_), H_, jt.stage_friction_length[k]};
          for (int r = 0; r < kStreamLines; ++r) {
            const double z0 = jt.height + jt.size * (static_cast<double>(r) / (kStreamLines - 1) - 0.5);
            const std::vector<double> z = stream_heights(z0, kin, w_s_, tau_p, xs);
            for (int i = 0; i < N_; ++i)
              lines[(j * static_cast<std::size_t>(N_) + static_cast<std::size_t>(i)) * kStreamLines +
                    static_cast<std::size_t>(r)] = z[static_cast<std::size_t>(i)];
          }
          // The lines cannot cross (one trajectory through each point), but landed_fraction() relies on
          // their order: sort each cell's heights so that rounding cannot break it.
          for (int i = 0; i < N_; ++i) {
            auto* first = &lines[(j * static_cast<std::size_t>(N_) + static_cast<std::size_t>(i)) * kStreamLines];
            std::sort(first, first + kStreamLines);
          }
        }
      }
      stream_.push_back(std::move(lines));
    }
  }
  // With a mobile roughness the bank's shear grows like U^5 where it runs away and the table's
  // spline is 3e-3 off there (review): such a set solves per call.
  if (einstein_partition_ && Q_max > 0 && walls_.mobile_roughness == 0) {
    // The right-hand side looks the partition up (closures::BedShearTable, built at its first
    // call): over every gap the bank leaves and up to twice the largest Reynolds number a stage
    // reaches. The channel's Re = U D_h / nu = 2 Q / (nu (W + gap)) is largest over the highest
    // bank; a jet's U is at most its exit velocity Q / a_perf, on D_h < 2 W.
    const double Re_channel = 2.0 * Q_max / (nu_ * (W_ + kMinGapDiameters * d_));
    double Re_jet = 0; // the perforations do not overlap (a case-file rule): no jet adds to another's core
    for (const Jet& j : jets_) Re_jet = std::max(Re_jet, j.exit_velocity(Q_max) * 2.0 * W_ / nu_);
    table_reynolds_max_ = 2.0 * std::max(Re_channel, Re_jet);
  }
}

void SlotModel::tabulate_bed_shear() const {
  if (table_reynolds_max_ > 0 && !bed_shear_table_)
    bed_shear_table_.emplace(walls_, kMinGapDiameters * d_, H_, table_reynolds_max_);
}

SlotModel::Forcing SlotModel::stage_forcing(int k) const {
  const auto i = static_cast<std::size_t>(k);
  return {stage_Q_.at(i), stage_c_.at(i), k};
}

double SlotModel::availability(double h) const {
  // a(h) = s^2 / (1 + s^2), s = h / h_a: C1 at h = 0, -> 1 for a bank of a few grains.
  const double s = std::max(h, 0.0) / availability_height_;
  return s * s / (1.0 + s * s);
}

double SlotModel::jet_friction(const Jet& j, double Q) const {
  for (std::size_t k = 0; k < stage_Q_.size(); ++k)
    if (stage_Q_[k] == Q) return j.stage_friction_length[k];
  return jet_friction_length(j.exit_velocity(Q), W_, nu_, ks_);
}

double SlotModel::gap(double h) const { return std::max(H_ - std::max(h, 0.0), kMinGapDiameters * d_); }

LocalTransport SlotModel::local(double h, double slope, double Q, double x) const {
  LocalTransport lt{};
  const double gap = std::max(H_ - h, kMinGapDiameters * d_); // the open channel over the bank
  double U = Q / (W_ * gap);
  if (!jets_.empty() && Q > 0) {
    // Perforation jets (plane turbulent jets, Rajaratnam 1976): centreline decay
    // u_m = U_j min(1, 2.47 sqrt(b0/x)), Gaussian profile of half-width b = 0.1 x + b0/2, taken
    // at the bank surface. Only a jet's excess over the channel velocity scours (smooth max, width
    // 5 % of U), and that excess fades as the jet fills the open channel: by (1 - 2b/gap)^2, 0
    // once 2b reaches the gap, beyond which the jet is the channel flow. The faces' friction takes
    // its momentum: e^(-x / l_f) on u_m (jet_friction_length, as a shallow jet's bed friction, Dracos,
    // Giger & Jirka 1992). Several perforations' excesses add in their squares (momentum flux),
    // Reichardt's superposition of parallel jets (Reichardt 1942, VDI-Forschungsheft 414); one jet is
    // itself.
    double excess2 = 0;
    for (const Jet& j : jets_) {
      const double U_j = j.exit_velocity(Q);
      const JetSample js = plane_jet(U_j, j.size, j.height, x, std::max(h, 0.0), gap, jet_friction(j, Q));
      const double e = cl::softplus(js.velocity - U, kJetExcessWidth * U) * js.fade;
      excess2 += e * e;
    }
    U += std::sqrt(excess2);
  }
  lt.U = U;
  lt.Re = std::max(U * 2.0 * W_ * gap / (W_ + gap) / nu_, kMinReynolds);
  // The bank's own share of the friction (closures/bed_shear.hpp, docs/design.md 2.2.1), looked up
  // once the right-hand side has tabulated it; or the duct's mean wall shear ("mean").
  const double tau_over_rho = !einstein_partition_ ? mean_wall_shear(U, gap)
                              : bed_shear_table_   ? bed_shear_table_->tau_bank_over_rho(U, gap)
                                                   : cl::partition_bed_shear(U, gap, walls_).tau_bank_over_rho;
  lt.u_star = std::sqrt(tau_over_rho);
  lt.theta = tau_over_rho / (R_ * g_ * d_);
  lt.theta_c = theta_c0_ * cl::slope_factor(slope, tan_phi_);
  const double a = availability(h);
  lt.q_salt = a * cl::saltation_flux(lt.theta, lt.theta_c, R_, g_, d_, salt_K_, shields_width_);
  const double us2 = tau_over_rho;
  lt.q_creep = a * creep_coefficient_ * us2 * us2;
  const double Z = lt.u_star / w_s_ * particle_reynolds_06_;
  // Resuspension, Garcia & Parker (1991) with the set's A: E_s is the near-bed concentration the
  // flow can hold, so E = w_s E_s balances the settling flux at the bank, w_s c_b, at c_b = E_s.
  // The cloud model knows c_b (its profile); the well-mixed sets settle at the layer mean and
  // divide E by the Rouse-profile ratio r0(P) = c_b / c_mean ("rouse") or not ("uniform"), so that
  // E = D holds at the layer-averaged equilibrium c = E_s / r0 (docs/design.md sections 2.3.6 and 2.3.8).
  const double Es = cl::garcia_parker_entrainment(Z, entrainment_A_);
  const double r0 = suspension_profile_ == cl::SuspensionProfile::rouse
                        ? cl::rouse_profile_factor(w_s_ / (cl::von_karman * std::max(lt.u_star, kMinShearVelocity)))
                        : 1.0;
  lt.entrain = a * entrainment_scale_ * w_s_ * Es / r0;
  // Vertical mixing of the grains: the depth mean of the parabolic eddy diffusivity of the channel,
  // coefficient x u*_b x R_h (kappa / 6 for Schmidt number 1; Fischer et al. 1979, Mixing in Inland
  // and Coastal Waters, 5.1), times the flow's turbulent share (Churchill's blend: 0 in laminar flow,
  // 1 past Re ~ 4000), so a laminar slot settles ballistically.
  if (suspension_profile_ == cl::SuspensionProfile::cloud) {
    const double Dh = 2.0 * W_ * gap / (W_ + gap);
    lt.mixing = diffusivity_coefficient_ * cl::slot_turbulent_share(lt.Re, ks_ / Dh) * lt.u_star * 0.25 * Dh;
  }
  return lt;
}

double SlotModel::mean_wall_shear(double U, double gap) const {
  const double Dh = 2.0 * W_ * gap / (W_ + gap);
  return cl::darcy_friction_slot(std::max(U * Dh / nu_, kMinReynolds), ks_ / Dh) / 8.0 * U * U;
}

cl::BedShear SlotModel::channel_friction(double h, double Q) const {
  const double gap = std::max(H_ - h, kMinGapDiameters * d_);
  const double U = Q / (W_ * gap);
  if (einstein_partition_) return cl::partition_bed_shear(U, gap, walls_);
  const double tau = mean_wall_shear(U, gap), R = W_ * gap / (2.0 * (W_ + gap)); // one shear on every wall
  return {tau, tau, tau / R, 0.0, R};
}

double SlotModel::equilibrium_concentration(const LocalTransport& lt, double h) const {
  // c (1 - c)^n = E / w_s on the rising branch c < 1/(1+n), where it is monotone.
  const double Es = lt.entrain / w_s_;
  const double cmax = 1.0 / (1.0 + n_rz_);
  auto flux = [&](double c) { return c * cl::hindered_settling_factor(c, n_rz_); };
  double c_bed = cmax;
  if (Es <= 0) return 0.0;
  if (Es < flux(cmax))
    c_bed = brent_root([&](double c) { return flux(c) - Es; }, 0.0, cmax, kConcentrationTolerance,
                       "equilibrium concentration c F(c) = E_s");
  if (suspension_profile_ != cl::SuspensionProfile::cloud) return c_bed; // well mixed: c_b is the mean
  // The exponential profile of settling w_s F(c_b) against mixing eps (model.cpp, rhs()).
  const double lambda = lt.mixing / (w_s_ * cl::hindered_settling_factor(c_bed, n_rz_) * gap(h));
  return lambda > 0 ? c_bed / cl::exponential_bed_ratio(lambda) : 0.0;
}

double SlotModel::face_flux(double Q, std::span<const double> y, int i, LocalTransport* lt_out) const {
  // Bedload and avalanche through face i+1/2, from the upstream cell i and the face slope.
  const double h = std::max(y[height_index(i)], 0.0);
  const bool last = (i == N_ - 1);
  const double h_next = last ? h : std::max(y[height_index(i + 1)], 0.0); // zero gradient at x = L
  const double slope = (h_next - h) / dx_;
  const LocalTransport lt = local(h, slope, Q, x_center(i));
  if (lt_out) *lt_out = lt;
  double q_aval = 0.0;
  if (!last && avalanche_K_ > 0) {
    // Avalanche where the face is steeper than repose: downhill flux, from the uphill cell; none
    // at or below repose (a face at rest stays at rest).
    const double s_abs = std::sqrt(slope * slope + kSlopeRegularisation);
    const double excess = cl::avalanche_ramp(s_abs - tan_phi_, avalanche_onset_width_);
    q_aval = -avalanche_K_ * (slope / s_abs) * excess * availability(slope > 0 ? h_next : h);
  }
  return lt.q_salt + lt.q_creep + q_aval;
}

double SlotModel::concentration(std::span<const double> y, int i) const {
  return std::min(std::max(y[suspension_index(i)], 0.0) / gap(y[height_index(i)]), phi_b_);
}

double SlotModel::cloud_height(std::span<const double> y, int i) const {
  if (per_cell_ < 3) return 0.5; // well mixed
  const double m = y[suspension_index(i)];
  if (!(m > 0)) return 0.5;
  return std::clamp(y[moment_index(i)] / m, 0.0, 1.0);
}

double SlotModel::settling_height(double zeta, double h) const {
  // A cloud is at least a tenth of a grain thick (a top-hat of height d / 10: mean height d / 20G),
  // through a C1 floor, so the last of a landing cloud settles in about d / (10 w_s), not in no
  // time. (A whole grain, d / 2G, rounded the ballistic deposit's end off: 11.5 % L2 against 10 %
  // at a tenth, tests/test_suspension.cpp before the advective form of n.)
  const double floor = 0.05 * d_ / gap(h), z = std::max(zeta, 0.0);
  return std::min(std::sqrt(z * z + floor * floor), 1.0);
}

double SlotModel::landed_fraction(int stage, std::size_t jet, int i, double h) const {
  // The share of the perforation's stream lines at or below the bank at x_i, linear between the
  // lines (released evenly over the perforation's side, so each carries an equal share of its flow).
  const double* z =
      &stream_[static_cast<std::size_t>(stage)][(jet * static_cast<std::size_t>(N_) + static_cast<std::size_t>(i)) *
                                                kStreamLines];
  if (h < z[0]) return 0.0;
  for (int r = 0; r + 1 < kStreamLines; ++r)
    if (h < z[r + 1]) return (r + (h - z[r]) / (z[r + 1] - z[r])) / (kStreamLines - 1);
  return 1.0;
}

bool SlotModel::has_stream(int stage) const {
  return stage >= 0 && static_cast<std::size_t>(stage) < stream_.size() &&
         !stream_[static_cast<std::size_t>(stage)].empty();
}

double SlotModel::inlet_clearing(double Q, double h0) const {
  // A bank piled against a velocity inlet above its lowest opening would have to pass the inflow
  // through its pores: where the inflow U_in is faster than the face withstands, U_hold (Ergun
  // against the friction-held weight, laws.hpp), the face is pushed off and the inflow carries its
  // grains in suspension through the cell: a flux phi_b e ratio (U_in - U_hold) per unit aperture,
  // e the excess over the opening (at most the opening's size: the grains the opening's own flow
  // sweeps), taken over the cell's width. As dx -> 0 this holds the bank at the opening (a Dirichlet
  // condition at the rate U_in / dx); an inflow no faster than U_hold is a wall. The excess is
  // ramped in as e^2 / (e + d / 10), so the rate is C1 at the opening.
  if (!clears_inlet_ || !(Q > 0)) return 0.0;
  const double sweep = inlet_sweep_ratio_ * (Q / inlet_flow_area_ - face_holding_velocity_);
  if (!(sweep > 0)) return 0.0;
  const double e = std::min(h0 - inlet_open_height_, inlet_opening_size_);
  if (!(e > 0)) return 0.0;
  return phi_b_ * e * e / (e + 0.1 * d_) * sweep / dx_;
}

SlotModel::CellInputs SlotModel::cell_inputs(double Q, std::span<const double> y, int i) const {
  const bool cloud = per_cell_ > 2;
  return {y[height_index(i)], i + 1 < N_ ? y[height_index(i + 1)] : 0.0, y[suspension_index(i)],
          cloud ? y[moment_index(i)] : 0.0, Q};
}

SlotModel::CellTerms SlotModel::cell_terms(double Q, std::span<const double> y, int i) const {
  // The flux through the cell's downstream face, its suspended fraction c and mean height zeta
  // (what the flow carries on), its net settling D - E, and the source of n: settling lowers the
  // cloud at w_s F, mixing lifts it by (eps / G) (c_b - c_top).
  CellTerms t{};
  LocalTransport lt;
  t.face_flux = face_flux(Q, y, i, &lt);
  t.concentration = concentration(y, i);
  const double zeta = cloud_height(y, i), ci = t.concentration;
  t.cloud_height = zeta;
  if (suspension_profile_ == cl::SuspensionProfile::cloud) {
    const double h = y[height_index(i)], G = gap(h);
    const double zeta_s = settling_height(zeta, h);
    // The cloud settles at w_s F(c_b) (hindered at the bank), so its equilibrium length is
    // eps / (w_s F G): F from the unhindered profile's c_b, then the profile at that length (one
    // fixed-point pass; exact where F is 1). c_b is capped at the hindered flux's maximum
    // 1 / (1 + n) (Kynch), as the instant estimate's.
    const double lambda = lt.mixing / (w_s_ * G), c_kynch = 1.0 / (1.0 + n_rz_);
    const cl::CloudProfile p0 = cl::cloud_profile(zeta_s, lambda);
    const double F0 = cl::hindered_settling_factor(std::min(p0.bed_ratio * ci, c_kynch), n_rz_);
    const cl::CloudProfile p = cl::cloud_profile(zeta_s, lambda / F0, p0.uniform_height); // from p0's a
    const double c_bed = std::min(p.bed_ratio * ci, c_kynch);
    const double wF = w_s_ * cl::hindered_settling_factor(c_bed, n_rz_);
    t.net_deposition = wF * c_bed - lt.entrain;
    // The cloud's grains fall at w_s F; a cloud held at the grain-thick floor falls in proportion
    // zeta / zeta_s, so n tends to 0 with m (and returns to it from rounding's n < 0).
    t.moment_source = -wF * ci * (zeta / zeta_s) + lt.mixing / G * (c_bed - p.top_ratio * ci);
  } else {
    // Well mixed: the suspension settles at its mean (a uniform cloud; no n is carried).
    t.net_deposition = w_s_ * cl::hindered_settling_factor(ci, n_rz_) * ci - lt.entrain;
  }
  return t;
}

void SlotModel::hold_memo_base() const {
  for (CellMemo& memo : work_.memo) memo.held = memo.valid[memo.recent] ? memo.recent : -1;
}

void SlotModel::release_memo_base() const {
  for (CellMemo& memo : work_.memo) memo.held = -1;
}

void SlotModel::rhs(const Forcing& F, std::span<const double> y, std::span<double> ydot) const {
  tabulate_bed_shear(); // before any cell's terms: a memo never holds a value of the direct solve
  // Pass 1, per cell and independent: cell_terms().
  std::vector<const CellTerms*>& terms = work_.terms;
  const bool cloud = per_cell_ > 2;
  for (int i = 0; i < N_; ++i) {
    // A cell's terms depend on its own state, the next cell's bank and the rate only. The
    // difference-quotient Jacobian perturbs a few states per call, each call a different group
    // about the same base state, so most cells' inputs equal the base's or the last call's bit for
    // bit: those reuse the terms computed then (the same values, not an approximation).
    CellMemo& memo = work_.memo[static_cast<std::size_t>(i)];
    const CellInputs in = cell_inputs(F.Q, y, i);
    int k = memo.recent;
    if (!(memo.valid[k] && memo.in[k].same_bits(in))) {
      k = 1 - k;
      if (!(memo.valid[k] && memo.in[k].same_bits(in))) { // a miss: overwrite the older entry,
        if (k == memo.held) k = 1 - k;                       // or the other one when that is held
        memo.terms[k] = cell_terms(F.Q, y, i);
        ++work_.evaluations;
        memo.in[k] = in;
        memo.valid[k] = true;
      }
    }
    memo.recent = k;
    terms[static_cast<std::size_t>(i)] = &memo.terms[k];
  }
  const double clearing = inlet_clearing(F.Q, y[height_index(0)]); // taken off cell 0's D - E
  // Pass 2: finite-volume balances. No bedload enters at x = 0; the suspension enters at c_in,
  // mixed over the inlet's height (mean height 1/2). The suspension m is upwinded conservatively;
  // its moment n = m zeta through zeta's advective form, U dzeta/dx = (sources of n - zeta sources
  // of m) / m, upwinded: d(n_i)/dt = zeta_i dm_i/dt + m_i dzeta_i/dt, with m_i U = flow c_i. (The
  // conservative upwind of n differs by c_{i-1} for c_i in the last term: both are first order,
  // but this one holds a ballistic cloud's linear descent exactly in the steady state, where the
  // conservative one rounds its landing off by ~10 % of the settling length at 200 cells per
  // length: tests/test_suspension.cpp. n is not conserved; m is, and stays so.)
  const double flow = F.Q / W_; // m^2/s, fluid flux per unit aperture
  // A horizontal well's slurry flies from its perforations and lands on the bank (docs/design.md
  // 2.3.10): each stream line lands in the first cell whose bank reaches it. The landed share G of a
  // stream is the running maximum over x of the local share below the bank, so the deposits
  // flow c_in share (G_i - G_{i-1}) / dx are >= 0 and sum, with what flies past x = L, to the inflow.
  // G_i depends on every bank upstream of i: the band Jacobian of these rows is approximate.
  std::vector<double>& landing = work_.stream_deposit;
  double stream_out = 0.0; // m^2/s of grains flying past x = L
  const bool stream = has_stream(F.stage);
  if (stream) {
    std::fill(landing.begin(), landing.end(), 0.0);
    for (std::size_t j = 0; j < jets_.size(); ++j) {
      const double feed = flow * F.c_in * jets_[j].share; // m^2/s of grains through this perforation
      double G = 0.0;
      for (int i = 0; i < N_; ++i) {
        const double f = landed_fraction(F.stage, j, i, std::max(y[height_index(i)], 0.0));
        if (f > G) {
          landing[i] += feed * (f - G) / dx_;
          G = f;
        }
      }
      stream_out += feed * (1.0 - G);
    }
  }
  for (int i = 0; i < N_; ++i) {
    const CellTerms& t = *terms[static_cast<std::size_t>(i)];
    const CellTerms* up = i > 0 ? terms[static_cast<std::size_t>(i - 1)] : nullptr;
    const double net = i > 0 ? t.net_deposition : t.net_deposition - clearing;
    const double c = t.concentration, zh = t.cloud_height;
    const double q_in = up ? up->face_flux : 0.0;
    const double c_up = up ? up->concentration : (stream ? 0.0 : F.c_in); // a stream's grains fly, not in suspension
    const double zeta_up = up ? up->cloud_height : (stream ? zh : 0.5); // nothing enters with a stream
    ydot[height_index(i)] = (net + (stream ? landing[i] : 0.0) - (t.face_flux - q_in) / dx_) / phi_b_;
    ydot[suspension_index(i)] = -net - flow * (c - c_up) / dx_;
    if (cloud) ydot[moment_index(i)] = t.moment_source - flow * (zh * (c - c_up) + c * (zh - zeta_up)) / dx_;
  }
  const CellTerms& last = *terms.back();
  ydot[injected_index()] = flow * F.c_in;                                         // M_in
  ydot[outflow_index()] = flow * last.concentration + last.face_flux + stream_out; // M_out: suspension, bedload, stream through x = L
}

double SlotModel::bed_volume(std::span<const double> y) const {
  double v = 0;
  for (int i = 0; i < N_; ++i) v += phi_b_ * y[height_index(i)];
  return v * dx_;
}

double SlotModel::suspended_volume(std::span<const double> y) const {
  double v = 0;
  for (int i = 0; i < N_; ++i) v += y[suspension_index(i)];
  return v * dx_;
}

} // namespace propdune::rom
