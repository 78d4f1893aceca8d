#pragma once
// The coarse fluid of the CFD-DEM slot runs: volume-averaged incompressible Navier-Stokes (seed
// Eqs 7-8) on an x-z grid averaged across the aperture W of the slot.
//
// Model. x along the slot, z up, y across the aperture. The unknowns are aperture averages of
// the interstitial fluid velocity (u, w), the fluid fraction eps and the pressure. With rho_f
// constant, Eq. 7 is div(eps v) = -d(eps)/dt and Eq. 8 reads, per unit volume,
//   d(eps v)/dt + div(eps v v) = -eps grad(p')/rho + div(eps nu_eff grad v) - eps lambda_w v + S/rho,
// where p' = p - rho g.x is the pressure less its hydrostatic part (the eps rho g term of Eq. 8
// and -eps grad of the hydrostatic pressure cancel: buoyancy acts on the grains, see
// coupling.hpp), S = -(1/V_cell) sum F_d is the reaction of the grains' drag, and the last
// resistance is the friction of the two slot faces, which the aperture average turns into a
// body force: lambda_w = f |v| / (4 W) with the Darcy factor f of flow between parallel plates
// on D_h = 2W (closures::darcy_friction_slot, Churchill 1977 rescaled to 96/Re, so laminar and
// turbulent in one law; the laminar option takes 96/Re: lambda_w = 12 nu / W^2, Hele-Shaw).
// The in-plane stress keeps the Laplacian form div(eps nu_eff grad v) (the transpose term of a
// variable viscosity is dropped: the slot faces dominate the momentum loss).
//
// Grid and projection. Staggered (MAC): p, eps, k, epsilon at cell centres, u on the x faces,
// w on the z faces, so the projection has no checkerboard mode. Time step: Chorin's
// non-incremental projection, first order in time. Predictor: explicit donor-cell advection
// (first-order upwind: robust on a coarse grid with sharp fluid-fraction jumps at the bed),
// explicit diffusion, semi-implicit face friction; then
//   div(eps^{n+1} grad phi) = [div((eps v)*) + (eps^{n+1} - eps^n)/dt] / dt,
//   (eps v)^{n+1} = (eps v)* - dt eps^{n+1} grad phi,   p' = rho phi,
// a symmetric positive definite system (the outlet pressure fixes the constant) solved with
// Eigen's sparse Cholesky (SimplicialLDLT), pattern analysed once and refactorised each step
// because eps changes. The step is sub-cycled when the advective CFL number would exceed 0.5 or
// the diffusion number 0.4; the step's pressure p' is then its sub-steps' mean (the force the
// fluid took over the step, and the one the grains take over the next).
//
// Boundaries. x = 0: a velocity inlet on the rows the caller opens (superficial velocity given
// per row), a no-slip wall elsewhere; x = L: constant pressure (p' = 0) with zero-gradient
// velocity; z = 0 and z = H: no-slip walls (or free slip, for tests).
// Wall treatment: the no-slip walls take the viscous shear of the molecular viscosity over half a
// cell (ghost value -v), no wall function; the slot faces are the friction body force above.
//
// Turbulence. Standard k-epsilon (Launder & Spalding 1974: C_mu 0.09, C1 1.44, C2 1.92,
// sigma_k 1.0, sigma_e 1.3) on the aperture-averaged flow, with the production of the slot faces
// added as in depth-averaged models (Rastogi & Rodi 1978, J. Hydraul. Div. 104, 397): with
// c_f = f/8 and the half aperture h = W/2 as the "depth",
//   P_kv = gamma c_f |v|^3 / h,   P_ev = gamma 3.6 C2 sqrt(C_mu) c_f^{5/4} |v|^4 / h^2,
// gamma = 0 below Re_Dh = 2000 (laminar faces), 1 above 3000, linear between. Momentum advection
// uses the face fluxes eps v of the continuity equation.
// In-plane walls: zero-flux for k and epsilon (their shear is small against the faces'); inlet
// k = 1.5 (I U)^2, epsilon = C_mu^{3/4} k^{3/2} / (0.07 D_h). nu_t = C_mu k^2 / epsilon, capped at
// 1e3 nu. The laminar option sets nu_t = 0.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <array>
#include <string>
#include <vector>

namespace propdune::cfd {

enum class Turbulence { laminar, k_epsilon };

/// lambda_w (1/s): the friction of the two slot faces on the aperture-averaged flow at `speed`
/// (m/s), per unit mass: f speed / (4 W) with Churchill's Darcy factor on D_h = 2W
/// (closures::darcy_friction_slot, k_s = roughness), or Hele-Shaw's 12 nu / W^2 when `laminar`
/// or below Re = 1.
double face_friction_rate(double speed, double aperture, double nu, double roughness, bool laminar);

struct FlowSettings {
  double length = 0, height = 0, aperture = 0; // m
  int nx = 0, nz = 0;                          // cells along x and z
  double density = 1000, viscosity = 1e-3;     // kg/m^3, Pa s
  Turbulence turbulence = Turbulence::k_epsilon;
  bool face_friction = true;           // friction of the two slot faces (off: tests of the in-plane terms)
  double face_roughness = 0;           // k_s of the faces, m
  bool no_slip_top_bottom = true;      // false: free slip at z = 0 and z = H (tests)
  double inlet_turbulence_intensity = 0.05;
};

/// The aperture-averaged fluid of the slot (see the file header).
class SlotFlow {
public:
  explicit SlotFlow(const FlowSettings& s);

  const FlowSettings& settings() const { return s_; }
  int nx() const { return nx_; }
  int nz() const { return nz_; }
  double dx() const { return dx_; }
  double dz() const { return dz_; }
  double cell_volume() const { return dx_ * dz_ * s_.aperture; }

  // Storage: u(i, j) on x face i = 0..nx of row j; w(i, j) on z face j = 0..nz of column i;
  // cell fields c(i, j), i = 0..nx-1, j = 0..nz-1. Interstitial velocities (m/s), p' (Pa).
  double& u(int i, int j) { return u_[static_cast<std::size_t>(j * (nx_ + 1) + i)]; }
  double u(int i, int j) const { return u_[static_cast<std::size_t>(j * (nx_ + 1) + i)]; }
  double& w(int i, int j) { return w_[static_cast<std::size_t>(j * nx_ + i)]; }
  double w(int i, int j) const { return w_[static_cast<std::size_t>(j * nx_ + i)]; }
  double pressure(int i, int j) const { return p_[cell(i, j)]; } // p' (Pa): the last step's, its sub-steps' mean
  double fluid_fraction(int i, int j) const { return eps_[cell(i, j)]; }
  double tke(int i, int j) const { return k_[cell(i, j)]; }
  double dissipation(int i, int j) const { return e_[cell(i, j)]; }
  double eddy_viscosity(int i, int j) const { return nut_[cell(i, j)]; }
  std::size_t cell(int i, int j) const { return static_cast<std::size_t>(j * nx_ + i); }

  /// Superficial inlet velocity (m/s) per row j (size nz): (eps u) on the inlet face; 0 = wall.
  void set_inlet(const std::vector<double>& superficial);
  const std::vector<double>& inlet() const { return inlet_; }
  /// The fluid fraction at the end of the coming step (cells, size nx*nz, each in (0, 1]).
  void set_fluid_fraction(const std::vector<double>& eps);
  /// Momentum source of the grains (N/m^3) on the x faces (size (nx+1)*nz) and z faces
  /// (size nx*(nz+1)), held during the coming step.
  std::vector<double>& source_u() { return su_; }
  std::vector<double>& source_w() { return sw_; }
  const std::vector<double>& source_u() const { return su_; }
  const std::vector<double>& source_w() const { return sw_; }

  /// Advances by dt (sub-cycled for CFL <= 0.5 and diffusion number <= 0.4); returns the number
/// of sub-steps.
  int step(double dt);

  /// The x-momentum equation's terms on each x face (size (nx+1)*nz; the inlet and outlet faces,
  /// which take no momentum equation, hold 0), integrated over the last step and its sub-steps,
  /// per unit density (m/s of eps u): change = advection + diffusion + drag + friction + pressure
  /// to round-off, where change = (eps u)^{n+1} - (eps u)^n, advection = -dt div(eps u v),
  /// diffusion = dt div(eps nu_eff grad u) (with the walls' shear), drag = dt S / rho (the grains'
  /// reaction), friction = the faces' semi-implicit -dt lambda_w (eps u)* and pressure =
  /// -dt eps grad(phi). Divided by dt and times rho, the force per unit volume each term exerts.
  struct XMomentumTerms {
    std::vector<double> change, advection, diffusion, drag, friction, pressure;
    static constexpr std::array<const char*, 6> names{"change", "advection", "diffusion", "drag", "friction", "pressure"};
    std::array<std::vector<double>*, 6> all() { return {&change, &advection, &diffusion, &drag, &friction, &pressure}; }
    std::array<const std::vector<double>*, 6> all() const {
      return {&change, &advection, &diffusion, &drag, &friction, &pressure};
    }
  };
  const XMomentumTerms& last_x_momentum() const { return xm_; }

  /// Bilinear interpolation on the staggered grid, stencil kept on faces that the solver updates
  /// (so interpolation and the distribution of the reaction use the same weights).
  struct Stencil {
    int i[4], j[4];
    double weight[4];
  };
  Stencil u_stencil(double x, double z) const;
  Stencil w_stencil(double x, double z) const;
  Stencil cell_stencil(double x, double z) const; // cell centres (clamped to the grid)
  double velocity_x(double x, double z) const;
  double velocity_z(double x, double z) const;
  double fluid_fraction_at(double x, double z) const;
  /// grad p' (Pa/m) at a point, interpolated from the gradients on the interior faces (the
  /// stencil is clamped as for the velocity: next to a wall the first interior gradient).
  void pressure_gradient(double x, double z, double& dpdx, double& dpdz) const;

  /// max over cells of |div(eps v) + (eps - eps_old)/dt| dt (dimensionless; 0 = exact).
  double continuity_residual() const;
  /// Volume flux (m^3/s) of fluid through the inlet and through the outlet.
  double inlet_flux() const;
  double outlet_flux() const;
  /// Volume flux (m^3/s) of fluid through x face i = 0..nx (0 the inlet, nx the outlet).
  double section_flux(int i) const;

  /// State as arrays (checkpoint): u, w, p, eps, k, epsilon, inlet.
  std::vector<std::vector<double>> state() const;
  void restore(const std::vector<std::vector<double>>& st);

private:
  double eps_u_face(int i, int j) const; // eps on x face i of row j
  double eps_w_face(int i, int j) const;
  double face_friction_rate(double speed) const; // lambda_w, 1/s
  void substep(double dt, const std::vector<double>& eps_old, const std::vector<double>& eps_new);
  void turbulence_step(double dt, const std::vector<double>& eps_old);
  void project(double dt, const std::vector<double>& eps_old);
  void assemble_pattern();
  void check_point(double x, double z) const; // SolverError for a non-finite point

  FlowSettings s_;
  int nx_, nz_;
  double dx_, dz_, nu_;
  std::vector<double> u_, w_, p_, eps_, eps_prev_, k_, e_, nut_, su_, sw_, inlet_;
  std::vector<double> eps_step_old_; // eps at the start of the last (sub)step, for the residual
  XMomentumTerms xm_;                 // the last step's, summed over its sub-steps
  double last_dt_ = 0;
  Eigen::SparseMatrix<double> A_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false;
  bool seeded_ = false; // the inlet turbulence has seeded k and epsilon
};

} // namespace propdune::cfd
