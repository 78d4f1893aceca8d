#pragma once
// The fluid of the periodic bedload cell: one vertical profile u(z) of the interstitial velocity
// along the slot, averaged over the periodic length L_x and across the aperture W, as in the DEM
// bedload models of Durán, Andreotti & Claudin (2012, Phys. Fluids 24, 103306) and Maurin et al.
// (2015, Phys. Fluids 27, 113302). The averaging plane holds many grains, so the cells may be much
// finer than a grain (docs/design.md section 6).
//
// Momentum per unit volume (z up from the floor of the cell, 0 <= z <= H):
//   rho eps du/dt = d/dz[rho eps (nu + nu_t) du/dz] + eps G - rho eps lambda_w(u) u + S,
// G = -dp/dx the driving pressure gradient (Pa/m), lambda_w the friction of the two slot faces
// on the aperture-averaged flow, the same law as the slot model (face_friction_rate in
// slot_flow.hpp: f |u| / (4 W), Churchill's factor on D_h = 2W, or Hele-Shaw's 12 nu / W^2),
// S the reaction of the grains' drag. No slip at z = 0 and z = H (the slot top).
//
// Eddy viscosity nu_t = l^2 |du/dz| with a mixing length that vanishes inside a packed bed
// (Li & Sawamoto 1995, J. Hydraul. Eng. 121, 544): l_b(z) = kappa int_0^z (1 - phi/phi_max) dz',
// phi the solid fraction, kappa von Karman's constant; the same from the top wall,
// l_t = kappa (H - z); l = min(l_b, l_t), each damped by van Driest's factor
// 1 - exp(-y+/A+), A+ = 26 (van Driest 1956), y+ from the local shear stress, so the viscous
// sublayer of a smooth wall is resolved. Laminar flow sets nu_t = 0. The transition: nu_t is
// weighted by the turbulent share of Churchill's friction blend (closures::slot_turbulent_share)
// at the Reynolds number of the open channel over the bed, U D_h / nu with U = q / h_open,
// h_open = int (1 - phi/phi_max) dz and D_h = 2 W h_open / (W + h_open) (2 h_open without faces):
// ~0 below Re ~ 2000, ~1 above ~ 4000, the same transition as the ROM's slot friction. Without it
// a mixing length sustains itself at any Re (its own shear makes y+ large).
//
// Drag. The caller gives per cell the drag coefficient K (kg/(m^3 s)) and K V (V the grains'
// velocity there), both sums over the grains with the volume weights of sphere_slices(), so that
// S = K V - K u. The step treats it implicitly (a packed bed has K of 1e5 kg/(m^3 s): an explicit
// source would limit the step to rho/K ~ 1e-2 s). The grains then feel
// F_p = V_p (beta/eps_s)_p (u_p - v_p) with u_p = sum_k w_pk u_k and the same weights, so the
// fluid's momentum gain is minus the grains' to round-off.
//
// Time step: backward Euler on a cell-centred grid, the diffusion, face friction and drag
// implicit with nu_t and lambda_w lagged (one tridiagonal solve per step, GSL), so any step is
// stable. At a given flow rate per unit aperture q = int eps u dz, G is chosen in the step so
// that the new profile carries q exactly (the solution is linear in G: two solves).
#include <cstddef>
#include <vector>

namespace propdune::cfd {

struct ColumnFlowSettings {
  double height = 0;        // m, floor to slot top
  int cells = 0;            // cells over the height
  double aperture = 0;      // m, W
  double density = 1000;    // kg/m^3
  double viscosity = 1e-3;  // Pa s
  bool turbulent = true;    // mixing-length eddy viscosity and Churchill's face friction
  bool face_friction = true; // false: faces far apart (tests of the law of the wall)
  double face_roughness = 0; // m, k_s of the faces
  double max_solid_fraction = 0.64; // phi_max of the mixing-length integral (random close packing)
};

/// How the flow is driven: at a given flow rate per unit aperture (m^2/s, the ROM's U (H - h)
/// over a bank) or at a given pressure gradient G = -dp/dx (Pa/m).
struct ColumnDrive {
  enum class Kind { flow_rate, pressure_gradient } kind = Kind::flow_rate;
  double value = 0;
};

/// The terms of the momentum balance per unit plan area (Pa), over the last step: the driving
/// force int eps G dz equals the floor and top shear, the face friction, the drag on the grains
/// and the storage rate, to round-off.
struct ColumnBalance {
  double driving = 0;       // int eps G dz
  double floor_shear = 0;   // viscous shear on the floor z = 0
  double top_shear = 0;     // viscous shear on the slot top z = H
  double face_friction = 0; // int rho eps lambda_w u dz
  double drag = 0;          // int (K u - K V) dz: the force the fluid gives the grains
  double storage = 0;       // int rho eps (u^{n+1} - u^n) / dt dz
  double residual() const { return driving - floor_shear - top_shear - face_friction - drag - storage; }
};

/// A grain's share of the cells: the volume of the sphere (centre z, radius r) in each cell
/// it cuts, first cell `first`; the part outside [0, H] goes to the cell it leaves by.
struct SphereSlices {
  int first = 0;
  std::vector<double> volume; // m^3, cells first, first + 1, ...
};

class ColumnFlow {
public:
  explicit ColumnFlow(const ColumnFlowSettings& s);

  /// Solid fraction per cell (0 <= phi < 1); the fluid fraction is 1 - phi.
  void set_solid_fraction(std::vector<double> phi);
  /// Drag coefficient K and K V per cell (see the header); empty vectors: no grains.
  void set_drag(std::vector<double> K, std::vector<double> KV);

  /// Restores the velocity profile (a resumed run: the profile is the column's whole state; the
  /// eddy viscosity follows from it and the solid fraction at the next step).
  void set_velocity(std::vector<double> u);

  /// Advances by dt (s) at `drive`; returns the pressure gradient G (Pa/m) it used.
  double step(double dt, const ColumnDrive& drive);

  /// The sphere's volume per cell (exact slab intersections).
  SphereSlices sphere_slices(double z, double r) const;
  /// Volume-weighted mean of u over a grain's slices (m/s).
  double mean_velocity(const SphereSlices& s) const;

  const std::vector<double>& velocity() const { return u_; } // m/s, cell centres
  const std::vector<double>& eddy_viscosity() const { return nu_t_; } // m^2/s, faces 0..n
  const std::vector<double>& solid_fraction() const { return phi_; }
  double z_centre(int k) const { return (k + 0.5) * dz_; }
  double dz() const { return dz_; }
  int cells() const { return n_; }
  /// Flow rate per unit aperture int eps u dz (m^2/s).
  double flow_rate() const;
  /// Fluid shear stress rho eps (nu + nu_t) du/dz at face k (0 = floor, n = top), Pa.
  double shear_stress(int face) const;
  const ColumnBalance& balance() const { return balance_; }
  const ColumnFlowSettings& settings() const { return s_; }
  double pressure_gradient() const { return G_; }
  /// The weight of the eddy viscosity at the last step (see the header), 0..1.
  double turbulent_share() const { return turbulent_share_; }

private:
  void update_eddy_viscosity();
  double face_friction_rate(double speed) const;
  void solve(const std::vector<double>& rhs, std::vector<double>& x) const;

  ColumnFlowSettings s_;
  int n_;
  double dz_, nu_;
  std::vector<double> u_, phi_, K_, KV_, nu_t_;
  // The symmetric tridiagonal system of the step (diagonal, off-diagonal), built once per step.
  std::vector<double> diag_, off_;
  double G_ = 0;
  double turbulent_share_ = 0;
  ColumnBalance balance_;
};

} // namespace propdune::cfd
