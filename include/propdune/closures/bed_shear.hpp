#pragma once
// The bank's share of the friction in the open channel over it (docs/design.md section 2.2.1).
//
// The channel over the bank is a rectangular duct: aperture W between the two fracture faces,
// gap G = H - h between the bank and the slot top. Its wetted perimeter has two classes of wall:
// the "walls" (both faces and the slot top, P_w = 2 G + W, roughness k_w) and the bank (P_b = W,
// a bed of grains, roughness k_b that grows once it moves). One mean shear for the whole
// perimeter, the law of a smooth duct, is what a bed-load law must not be fed: in a 6 mm
// aperture the faces are most of the perimeter and the bank is rough at the grain scale.
//
// Partition: Einstein's (1942) equal-velocity hypothesis, the side-wall correction of flume
// practice (Vanoni & Brooks 1957; Cheng & Chua 2005, J. Hydraul. Eng. 131(6), 482-488). Each wall
// class k drives its own sub-area A_k = P_k R_k at the channel's mean velocity U and the common
// pressure gradient G_p: tau_k = G_p R_k = rho U^2 f_k / 8, with f_k the friction law of that
// wall class at its own Reynolds number 4 U R_k / nu and relative roughness k_k / (4 R_k), and
// sum_k P_k R_k = A = W G. The friction law is Churchill's (1977) all-regime form whose laminar
// constant C_k is set per class from the exact laminar flow in the rectangular duct (Shah &
// London 1978; series in laminar_duct_shear): in laminar flow the partition returns the exact
// duct's mean shear on the faces + top and on the bank, in fully rough turbulent flow Einstein's
// partition, and Churchill's blend between them.
//
// A hot path: the ROM evaluates it per cell in its right-hand side (through BedShearTable). No
// allocation, no throw.

#include <vector>

#include "propdune/closures/laws.hpp"

namespace propdune::closures {

/// Exact laminar flow in a W x G rectangular duct (no-slip on all four sides) at unit pressure
/// gradient and unit viscosity, by the Fourier series of the Poisson equation summed on the short
/// side (exponentially convergent for any aspect ratio). Shear on a side = mean over that side.
struct LaminarDuct {
  double flow;          // Q mu / G_p (m^4): volume flow rate at G_p = mu = 1
  double shear_w_sides; // tau / G_p (m) on each of the two sides of length W (the bank, the top)
  double shear_g_sides; // tau / G_p (m) on each of the two sides of length G (the faces)
  /// Darcy friction factor times Re on the hydraulic diameter 2 W G / (W + G): 96 for G/W -> 0 or
  /// infinity, 56.91 for a square (Shah & London 1978).
  double f_re(double W, double G) const;
};
LaminarDuct laminar_duct_shear(double W, double G);

/// Inputs of the partition: the channel's walls, whatever its gap; SI.
struct ChannelWalls {
  double aperture;       // W, m
  double wall_roughness; // k_w of the faces and the top, m (>= 0)
  double nu;             // kinematic viscosity, m^2/s
  // Bank roughness k_b = d (grain_roughness + mobile_roughness theta_b): Nikuradse's grain
  // roughness of a flat bed and Wilson's (1989) sheet-flow growth k_s = 5 theta d.
  double grain_diameter;   // d, m
  double grain_roughness;  // k_b / d at rest
  double mobile_roughness; // d(k_b / d) / d(theta_b)
  double shields_denominator; // R g d, m^2/s^2: theta_b = (tau_b / rho_f) / (R g d)
};

struct BedShear {
  double tau_bank_over_rho;  // m^2/s^2: tau_b / rho_f, the bank's shear
  double tau_walls_over_rho; // m^2/s^2: the mean shear of the faces and the top
  double pressure_gradient_over_rho; // m/s^2: G_p / rho_f
  double bank_roughness;     // k_b, m
  double bank_hydraulic_radius; // R_b = A_b / P_b, m: the bank's sub-area per unit width
};

/// The partition at mean velocity U >= 0 (m/s) over a gap G > 0 (m). Laminar below a channel Reynolds number of 1,
/// where Churchill's turbulent terms are below 1e-100 of the laminar one (the two forms agree
/// there to rounding). Newton in ln R_b from bank_radius_guess (m; 0: the laminar split) to a last
/// step below 1e-7, applied to first order (error ~1e-14).
BedShear partition_bed_shear(double U, double gap, const ChannelWalls& c, double bank_radius_guess = 0);

/// partition_bed_shear tabulated for one channel (its walls and grains fixed, the gap and the
/// velocity free), for the ROM's right-hand side, which needs it per cell per call: a solve costs
/// about 0.8 us, a look-up about 0.09 us. Tabulated is chi = ln((tau_b / tau_b,laminar)^12 - 1)
/// (smooth through Churchill's transition, see bed_shear.cpp) on a grid uniform in ln G and in a
/// coordinate of ln Re packed across the transition (Re = U D_h / nu, from 1 to reynolds_max;
/// below 1 the laminar duct), and
/// ln(tau_b,laminar / (nu U)) on the ln G grid; interpolating cubic B-splines in both, so the
/// result is C2 (BDF's error estimate sees no kinks). Outside its range it
/// solves. Accuracy: tests/test_bed_shear.cpp checks it against the solve.
class BedShearTable {
public:
  BedShearTable(const ChannelWalls& walls, double gap_min, double gap_max, double reynolds_max);
  /// tau_b / rho_f (m^2/s^2) at mean velocity U >= 0 and gap G.
  double tau_bank_over_rho(double U, double gap) const;
  int nodes() const { return static_cast<int>(chi_.size()); }
  /// The grid (for tests): the gap of gap node i and the Reynolds number of Re node j.
  int gap_nodes() const { return n_gap_; }
  int reynolds_nodes() const { return n_re_; }
  double node_gap(int i) const;
  double node_reynolds(int j) const;

private:
  ChannelWalls walls_;
  double ln_gap0_, ln_gap_step_, ln_re_step_, re_coord0_ = 0;
  int n_gap_, n_re_;
  double ln_gap_min_ = 0, ln_gap_max_, ln_re_max_;
  // B-spline coefficients (not node values) of ln(tau_b,laminar / (nu U)) over the gap nodes and
  // of chi over the n_gap x n_re nodes, row-major in the gap.
  std::vector<double> ln_laminar_;
  std::vector<double> chi_;
};

} // namespace propdune::closures
