#pragma once
// The 1-D slot-averaged dune model (docs/design.md section 2).
//
// PDEs, per unit aperture, x in [0, L], t >= 0:
//   bed (Exner):      phi_b dh/dt = D - E - d(q_b + q_a)/dx
//   suspension:       dm/dt + d(U m)/dx = E - D,           m = int c dz = c (H - h)
//   its mean height:  dn/dt + d(U n)/dx = -w_s F c + (eps / G) (c_b - c_top),  n = int c sigma dz = m zeta
// with sigma = (z - h) / G the height over the bank in gap units (G = H - h), U = Q / (W G) (all of
// the flow passes over the bank, as a plug), D = w_s F(c_b) c_b the settling flux at the bank,
// E = a(h) w_s E_s(u*) (E_s the near-bed concentration the flow holds), eps the vertical grain
// diffusivity of the flow (0 in laminar flow), and (c_b, c_top) from the cloud profile of mean height
// n / m (closures/suspension_profile.hpp, docs/design.md section 2.3.8). The well-mixed sets
// (suspension.profile = rouse | uniform) settle at c_b = c instead (E scaled by the Rouse ratio r0
// for rouse), with n = m / 2 throughout.
// q_b = a(h) [q_salt(theta, theta_c(slope)) + q_creep(u*)] (bedload: saltation + the seed's
// Eq. 27 creep), q_a the avalanche flux where |dh/dx| exceeds tan(phi_r).
// BCs: m and n enter at c_in (H - h) and c_in (H - h) / 2 (slurry mixed over the inlet's height),
// no bedload through x = 0, free outflow at x = L; a bank in cell 0 above the inlet's lowest opening
// is carried into suspension by the inflow (closure set [inlet], docs/design.md section 2.3.9);
// with [inlet] perforation_slurry = "stream" a horizontal well's grains enter no suspension at x = 0
// but land on the bank along their trajectories from the perforations (2.3.10).
// IC: empty slot, h = m = n = 0.
//
// Discretisation: N finite volumes of width dx; upwind suspension fluxes (flow is in +x), n through
// zeta's advective form (model.cpp, rhs());
// bedload at face i+1/2 from the upstream cell i with the face slope (h_{i+1} - h_i)/dx.
// State (interleaved per cell so the Jacobian is banded: upper bandwidth 3, lower 5):
//   y = [h_0, m_0, n_0, h_1, m_1, n_1, ..., h_{N-1}, m_{N-1}, n_{N-1}, M_in, M_out]
// (the well-mixed sets carry no n: y = [h_0, m_0, h_1, m_1, ..., M_in, M_out], bandwidths 2 and 3)
// M_in, M_out: grain volume per unit aperture injected and flowed out (m^2), so the balance
//   sum_i (phi_b h_i + m_i) dx + M_out - M_in = 0
// is a linear invariant of the ODE that BDF preserves to round-off (the mass-balance check).
#include <bit>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "propdune/closures/bed_shear.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"

namespace propdune::rom {

/// Local transport state of the flow over the bank at one place.
struct LocalTransport {
  double U;        // m/s, mean velocity over the bank (with the jet near a perforation)
  double Re;       // on the hydraulic diameter of the open channel
  double u_star;   // m/s, bed shear velocity sqrt(tau_b / rho_f)
  double theta;    // Shields number
  double theta_c;  // critical Shields number at the local slope
  double q_salt;   // m^2/s, saltation (with bed availability)
  double q_creep;  // m^2/s, creep (with bed availability)
  double entrain;  // m/s, resuspension volume flux per bed area
  double mixing;   // m^2/s, vertical grain diffusivity eps of the flow over the bank (0: laminar)
};

/// The length (m) over which the two fracture faces' friction takes a perforation jet's centreline
/// velocity down by e: 8 W / f, f the slot law's Darcy factor (closures::darcy_friction_slot) at the
/// exit velocity U_j (m/s) on the hydraulic diameter 2W, for aperture W > 0 (m), kinematic viscosity
/// nu > 0 (m^2/s) and face roughness k_s >= 0 (m). Each face takes (f/8) rho u^2, so the jet's
/// momentum flux decays as e^(-x f / 4W), as a shallow jet's does under its bed friction (Dracos,
/// Giger & Jirka 1992, J. Fluid Mech. 241, 587; the derivation is docs/design.md 2.2's); f is held at
/// its exit value. About 2 m for the seed's slot, 1.3 m for a field wing's 83 m/s jet in 6 mm.
double jet_friction_length(double U_j, double aperture, double nu, double wall_roughness);

/// A perforation's plane jet as it carries grains: centre height and side (m), exit velocity (m/s),
/// the channel velocity it stands on (m/s: the empty slot's mean Q / (W H), state-independent), the
/// open channel it fills (m: the slot's height H), and the faces' friction length (m,
/// jet_friction_length; infinite: a free jet).
struct JetKinematics {
  double height, size, exit_velocity, floor_velocity, channel;
  double friction_length = std::numeric_limits<double>::infinity();
};
/// Heights z(x) (m) at the points xs (ascending) of a grain released at z0 from a perforation (x = 0)
/// with the jet's exit velocity and no vertical velocity (as the seed's particle factory injects
/// them), whose velocity relaxes at the rate 1 / tau_p (linear drag) to the fluid's horizontal
/// velocity at its height and to the settling velocity -w_s. The fluid is the channel velocity plus
/// the excess of the plane jet of the bank's scour (Rajaratnam 1976: centreline U_j min(1, 2.47
/// sqrt(b0/x)) e^(-x / friction_length), Gaussian half-width b = 0.1 x + b0/2), faded by
/// (1 - 2b/channel)^2 as the jet fills the channel, as in SlotModel::local() (docs/design.md 2.3.10).
/// Heun's method in time. Once the grain is below the floor (z < 0) it has landed on any bank: the
/// rest of xs gets that z. Non-finite or non-positive w_s or tau_p: every point gets z0 (the grain
/// never falls).
std::vector<double> stream_heights(double z0, const JetKinematics& jet, double w_s, double tau_p,
                                   std::span<const double> xs);

/// Constants of one case prepared once (settling velocity, thresholds, coefficients) and the
/// right-hand side. Pure functions of (t, y): what is kept between calls (a per-cell memo of the
/// right-hand side's terms) is reused for bit-identical inputs only.
class SlotModel {
public:
  SlotModel(const Case& c, const closures::ClosureSet& set);

  int cells() const { return N_; }
  int state_size() const { return per_cell_ * N_ + 2; }
  // The state's layout (header comment): per cell h, m and (the cloud model only) n, then the two
  // counters. The well-mixed sets carry no n (their cloud is uniform, n = m / 2 throughout).
  int per_cell() const { return per_cell_; }
  int height_index(int i) const { return per_cell_ * i; }          // h_i, m
  int suspension_index(int i) const { return per_cell_ * i + 1; }  // m_i, m^2/m
  int moment_index(int i) const { return per_cell_ * i + 2; }      // n_i, m^2/m (cloud model)
  /// The Jacobian's bandwidths: row h_i reaches h_{i+1}; the last suspension row of cell i reaches h_{i-1}.
  int upper_bandwidth() const { return per_cell_; }
  int lower_bandwidth() const { return 2 * per_cell_ - 1; }
  int injected_index() const { return per_cell_ * N_; }                        // M_in, m^2
  int outflow_index() const { return per_cell_ * N_ + 1; }                     // M_out, m^2
  double dx() const { return dx_; }
  double x_center(int i) const { return (i + 0.5) * dx_; }

  /// Pump schedule: rate and concentration of a stage (piecewise constant in time).
  struct Forcing {
    double Q;     // m^3/s
    double c_in;  // volume fraction
    int stage;
  };
  /// The forcing of stage k on its whole closed interval: the integrator uses this, so a step
  /// that ends exactly at a stage boundary still sees its own stage.
  Forcing stage_forcing(int k) const;
  std::span<const double> stage_ends() const { return stage_ends_; }

  /// Bed-transport capacity and resuspension at bed height h, bed slope dh/dx = slope, rate Q,
  /// at x (the jet of a horizontal well depends on x). Shared by the RHS and the estimator.
  LocalTransport local(double h, double slope, double Q, double x) const;

  /// Friction of the open channel over a bank of height h at rate Q, without a jet: the bank's
  /// shear, the faces' and the top's, and the pressure gradient (closures::partition_bed_shear; with
  /// the "mean" partition the duct's mean shear on every wall). For checks against the bedload cell.
  closures::BedShear channel_friction(double h, double Q) const;

  /// Equilibrium mean suspended fraction over a flat bank of height h with the local transport lt,
  /// where E = D: c_b F(c_b) = E / w_s on the rising branch (capped at the maximum of the hindered
  /// flux), and the mean c_b / r over the gap, r the bank-to-mean ratio of the equilibrium profile
  /// (the exponential one for the cloud model: 0 in laminar flow, which holds nothing up; 1 for the
  /// well-mixed sets). Used by the instant estimate (rom/equilibrium.cpp), not by the right-hand side.
  double equilibrium_concentration(const LocalTransport& lt, double h) const;

  /// Right-hand side dy/dt under the forcing F (the autonomous system of one stage).
  void rhs(const Forcing& F, std::span<const double> y, std::span<double> ydot) const;
  /// For a difference-quotient Jacobian about the state of the last rhs() call: hold each cell's
  /// memo entry of that call, so the perturbed calls that follow overwrite only the other entry
  /// and the base is never recomputed (each cell's terms then 4 times per nine-group Jacobian, not
  /// 5). Values are unchanged (a memo reuses bit-identical inputs only); release_memo_base() ends it.
  void hold_memo_base() const;
  void release_memo_base() const;
  /// How many times a cell's terms have been computed (memo misses), for tests and profiles.
  std::size_t cell_term_evaluations() const { return work_.evaluations; }
  /// Suspended volume fraction of cell i: m / (H - h), the gap floored at half a grain, capped
  /// at the packing fraction (the same value the RHS uses).
  double concentration(std::span<const double> y, int i) const;
  /// Mean height of cell i's suspension over the bank, gap units: n / m, at most 1; 1/2, a uniform
  /// cloud, where the cell holds none.
  double cloud_height(std::span<const double> y, int i) const;

  /// Grain volume in the slot per unit aperture (m^2): bed + suspension.
  double bed_volume(std::span<const double> y) const;
  double suspended_volume(std::span<const double> y) const;

  double height() const { return H_; }
  double aperture() const { return W_; }
  double packing() const { return phi_b_; }
  /// Bank height at which the slot counts as plugged (screen-out): two grains below the top.
  double plug_height() const { return H_ - 2.0 * d_; }

  // Derived constants, reported by `equilibrium` and `simulate`.
  double settling_velocity() const { return w_s_; }  // m/s, terminal x wall factor
  double terminal_velocity() const { return v_t_; }  // m/s, unbounded fluid
  double terminal_reynolds() const { return Re_t_; }
  double hindered_exponent() const { return n_rz_; }
  double wall_factor() const { return f_w_; }
  double critical_shields_flat() const { return theta_c0_; }
  double repose_angle() const { return phi_r_; }      // rad
  double avalanche_onset_width() const { return avalanche_onset_width_; } // closures::avalanche_ramp's w, slope

  double creep_coefficient() const { return creep_coefficient_; } // q = coef u*^4, s^3/m^2
  double availability(double h) const;
  double availability_height() const { return availability_height_; } // m, the mobile-layer scale of a(h)

private:
  // Pieces of the RHS for cell i: bedload + avalanche flux through face i+1/2 (and the cell's
  // resuspension) and the settling flux onto the bank at suspended fraction c.
  double face_flux(double Q, std::span<const double> y, int i, LocalTransport* lt) const;
  double gap(double h) const; // m, the open channel over a bank of height h (>= half a grain)
  double settling_height(double zeta, double h) const; // the mean height the profile sees: >= a grain thick
  double mean_wall_shear(double U, double gap) const; // m^2/s^2: the smooth duct's mean tau / rho

  // Slot and grid.
  int N_;          // number of cells
  int per_cell_;   // state values per cell: 3 with the cloud model's n, else 2
  double H_, W_;   // m, slot height and aperture
  double dx_;      // m, cell width
  double ks_;      // m, wall roughness k_s
  // Fluid and grains.
  double rho_f_;         // kg/m^3, fluid density
  double nu_;            // m^2/s, kinematic viscosity
  double rho_s_;         // kg/m^3, grain density
  double d_;             // m, grain diameter
  double R_;             // submerged specific gravity rho_s / rho_f - 1
  double g_;             // m/s^2
  double phi_b_;         // packing fraction of the bank
  // Settling.
  double v_t_;  // m/s, terminal velocity in an unbounded fluid
  double Re_t_; // its Reynolds number v_t d / nu
  double n_rz_; // Richardson-Zaki exponent at Re_t
  double f_w_;  // wall factor between the fracture faces (1 without)
  double w_s_;  // m/s, settling velocity v_t f_w
  // Threshold and transport, from the closure set.
  double theta_c0_;             // critical Shields number on a flat bank
  double phi_r_, tan_phi_;      // rad, repose angle of the bank, and its tangent
  double shields_width_;        // softplus width of the threshold, Shields units
  double salt_K_;               // saltation prefactor K (Meyer-Peter & Mueller form)
  double creep_coefficient_;    // s^3/m^2, q_creep = coefficient u*^4 (seed Eq. 27)
  double entrainment_A_;        // Garcia-Parker coefficient A of E_s
  double entrainment_scale_;    // multiplier of the resuspension rate
  double particle_reynolds_06_; // Re_p^0.6, Re_p = sqrt(R g d) d / nu: Garcia-Parker's Z = (u*/w_s) Re_p^0.6
  closures::SuspensionProfile suspension_profile_; // the cloud model, or well mixed (rouse | uniform)
  double diffusivity_coefficient_; // eps = coefficient x turbulent share x u*_b x R_h
  double avalanche_K_;          // m^2/s, avalanche flux coefficient K_a
  double avalanche_onset_width_; // slope units, the width w of closures::avalanche_ramp
  double availability_height_;  // m, mobile-layer scale h_a of the availability a(h)
  bool einstein_partition_;     // the bank's own share of the friction (else the duct's mean shear)
  closures::ChannelWalls walls_; // the channel's walls (the partition takes the gap per call)
  // The partition tabulated for the right-hand side (about 12 ms to build, 0.09 us a look-up
  // against 0.9 us a solve), built at the first rhs() call of a model with a pump schedule, so the
  // instant estimate, which calls local() a few hundred times, never pays for it. local() uses it
  // once it exists (within 2e-5 of the solve). Not thread-safe, like rhs() itself.
  double table_reynolds_max_ = 0; // 0: no table
  mutable std::optional<closures::BedShearTable> bed_shear_table_;
  void tabulate_bed_shear() const;
  // Horizontal well: the perforations' jets.
  struct Jet {
    double height;            // m, centre above the slot bottom
    double size;              // m, side (the jet's slot width b0)
    double share;             // of the rate
    double area;              // m^2
    std::vector<double> stage_friction_length; // m, jet_friction_length at each stage's rate
    double exit_velocity(double Q) const { return share * Q / area; } // m/s at the slot's rate Q
  };
  double jet_friction(const Jet& j, double Q) const; // the stage's length at Q, else computed
  std::vector<Jet> jets_;
  // The inlet (docs/design.md section 2.3.9): a bank piled against a velocity inlet above its lowest
  // opening is carried into suspension once the inflow passes faster than the face withstands.
  bool clears_inlet_;          // closure set [inlet] blocking = "cleared"
  double inlet_open_height_;   // m, the inlet's lowest opening: 0 for a vertical well, else the lowest perforation's bottom
  double inlet_flow_area_;     // m^2, the flow area of that opening: W H, or the perforation's area over its share
  double inlet_opening_size_;  // m, its height: H, or the perforation's side (the swept layer is at most this thick)
  double inlet_sweep_ratio_;   // the swept layer's speed over U_in - U_hold
  double face_holding_velocity_; // m/s, the seepage a packed face withstands (closures::face_holding_velocity)
  double inlet_clearing(double Q, double h0) const; // m/s, grain volume per bed area carried off cell 0
  // A horizontal well's slurry flies from the perforations and lands on the bank (docs/design.md
  // 2.3.10): per stage, the heights at x_i of kStreamLines grains released evenly over each
  // perforation's side, [stage][(jet * N + i) * kStreamLines + line], ascending in line; empty for a
  // vertical well or Q = 0.
  static constexpr int kStreamLines = 9;
  std::vector<std::vector<double>> stream_;
  bool has_stream(int stage) const;
  double landed_fraction(int stage, std::size_t jet, int i, double h) const; // of the jet's lines below h at x_i
  // Pump schedule: end time (s), rate (m^3/s) and concentration (volume fraction) of each stage.
  std::vector<double> stage_ends_, stage_Q_, stage_c_;
  // Scratch of rhs(): sized once. What it carries between calls is each cell's last two terms with
  // their inputs, reused only for identical inputs, so rhs() stays a pure function of (F, y). It is
  // not re-entrant across threads; CVODE calls it sequentially.
  // Pass 1 of rhs(), one cell: what the cell's terms depend on (its h, m, n, the next cell's h,
  // the rate; the rest is fixed per case and cell), and the terms.
  struct CellInputs {
    double h, h_next, m, n, Q;
    // Bit for bit (not ==, which equates -0.0 and 0.0): a memo reuses identical inputs only.
    bool same_bits(const CellInputs& o) const {
      auto eq = [](double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); };
      return eq(h, o.h) && eq(h_next, o.h_next) && eq(m, o.m) && eq(n, o.n) && eq(Q, o.Q);
    }
  };
  struct CellTerms {
    double face_flux, concentration, cloud_height, net_deposition, moment_source;
  };
  CellInputs cell_inputs(double Q, std::span<const double> y, int i) const;
  CellTerms cell_terms(double Q, std::span<const double> y, int i) const;
  struct CellMemo { // the two most recent distinct inputs and their terms
    CellInputs in[2];
    CellTerms terms[2];
    bool valid[2] = {false, false};
    int recent = 0;  // the entry used last
    int held = -1;   // the entry a miss must not overwrite (hold_memo_base), or none
  };
  struct Workspace {
    std::vector<double> stream_deposit;  // a horizontal well's landing per cell (m/s), this call
    std::vector<CellMemo> memo;          // per cell, the terms of its two most recent inputs
    std::vector<const CellTerms*> terms; // per cell, the memo entry of this call's inputs
    std::size_t evaluations = 0;         // cell_terms() calls so far
  };
  mutable Workspace work_;
};

} // namespace propdune::rom
