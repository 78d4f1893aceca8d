#pragma once
// The periodic bedload cell (case table [bedload]; docs/design.md section 6): a section of the
// slot, periodic along x, in which a bed of grains between the two fracture faces is sheared by
// the flow over it, as in the DEM bedload models of Durán, Andreotti & Claudin (2012, Phys. Fluids
// 24, 103306), Maurin et al. (2015, Phys. Fluids 27, 113302) and Pähtz & Durán (2018, JGR Earth
// Surface 123, 1638).
//
// Geometry (z up, x along the slot, y across the aperture W):
//   z = 0        a plane floor, with one layer of fixed grains glued on it (a rough floor of one
//                grain size, Group::fixed);
//   the bed      bed_depth of mobile grains rained in and settled with no flow;
//   the gap      the open gap above the settled bed, up to the slot top z = H (a plane wall);
//   y = 0, W     the fracture faces (plane walls, the grain-wall contact parameters);
//   x            periodic with length L (dem::Settings::periodic_x_length).
// The fluid is one profile u(z) averaged over x and the aperture (cfd::ColumnFlow: molecular and
// mixing-length eddy viscosity damped inside the bed, the faces' friction, the grains' drag
// implicit), coupled both ways by cfd::ColumnCoupling (Gidaspow drag, pressure gradient,
// buoyancy; momentum conserved to round-off).
//
// The run: settle (no flow), then the drive (a flow rate per unit aperture, the ROM's U (H - h)
// over a bank, or a pressure gradient) for spin_up (the bed adjusts; not averaged) and then
// duration (averaged in `batches` batch means). Measured (all SI):
//   q_s = sum_p V_p v_x,p / (L W)   the grains' volume flux per unit aperture (m^2/s), sampled
//                                   every coupling step; its error the standard error of the
//                                   batch means;
//   z_b                             the bed surface: the height where the time-mean solid
//                                   fraction falls below half the bed's own (its mean between
//                                   one grain above the floor layer and two below the settled top);
//   tau_b                           the total shear stress at z_b: the fluid's own
//                                   (ColumnFlow::shear_stress) plus the fluid's x force (drag and
//                                   pressure gradient) on the grains above z_b per plan area, which
//                                   they pass to the bed (Durán et al. 2012); u* = sqrt(tau_b / rho_f),
//                                   theta = tau_b / ((rho_s - rho_f) g d), d the Sauter mean (the ROM's);
//   tau_total                       the drag on all the grains per plan area: the shear the bed
//                                   takes from the fluid in all (steady state);
//   h = z_f + V_mobile / (L W phi_b) the bank height the ROM would give this cell (z_f the glued
//                                   layer's top, 1.05 d_max; the ROM's state is the
//                                   bank's grain volume at the packing phi_b): robust where the
//                                   sheared bed dilates and z_b rises.
// The coupling interval is rounded to a whole number of DEM steps (one clock for fluid and grains).
//   transport layer                 the heights below which 5 % and 95 % of the flux travels.
// Optionally a cessation run: after the steady run, the drive steps down by cessation_factor
// every cessation_step until the mean flux of a step falls below cessation_flux (in units of
// sqrt(R g d^3)); theta_c is then the mean of the last transporting window's theta (a step, or the
// steady window when the first step is already quiet) and the quiet step's, its uncertainty half
// their difference (the cessation threshold of Pähtz & Durán
// 2018, the one a steady transport law carries).
#include <cstddef>
#include <vector>

#include "propdune/calib/experiments.hpp"
#include "propdune/core/case.hpp"

namespace propdune::calib {

/// Time-mean profiles over the fluid cells (cell centres z, from the floor).
struct BedloadProfiles {
  std::vector<double> z;              // m
  std::vector<double> solid_fraction; // -
  std::vector<double> grain_velocity; // m/s, mean v_x of the grains' volume in the cell
  std::vector<double> fluid_velocity; // m/s, u(z)
  std::vector<double> flux_density;   // m/s, phi v_x: its integral over z is q_s
};

/// One step of a cessation run.
struct CessationStep {
  double drive = 0;      // m^2/s or Pa/m, as bedload.drive
  double shields = 0;    // theta at the bed surface, mean over the step
  double flux = 0;       // m^2/s, mean q_s over the step
  double flux_star = 0;  // q_s / sqrt(R g d^3)
};

struct BedloadResult {
  // The conditions (inputs and what the cell made of them).
  double length = 0, aperture = 0, height = 0; // m: L, W, H (floor to slot top)
  double grain_diameter = 0;   // m, d: the Sauter mean (the ROM's diameter)
  double density_ratio = 0;    // rho_s / rho_f
  double flow_rate = 0;        // m^2/s per unit aperture, time mean over the averaging window
  double pressure_gradient = 0; // Pa/m, -dp/dx, time mean
  double bed_surface = 0;      // m, z_b
  double gap = 0;              // m, H - z_b: the open gap over the bed
  double packed_height = 0;    // m, h: the glued layer's top + the mobile grains' volume / (L W phi_b), the ROM's bank
  double packed_gap = 0;       // m, H - h: the ROM's open gap for this cell (the fit uses it)
  // The bed shear.
  double bed_shear = 0;        // Pa, tau_b: the total shear at z_b (fluid + the fluid's force on the grains above)
  double bed_fluid_shear = 0;  // Pa: the fluid's own shear stress at z_b
  double total_drag_shear = 0; // Pa, the drag on all grains per plan area
  double u_star = 0;           // m/s, sqrt(tau_b / rho_f)
  double shields = 0;          // theta from tau_b
  // The transport.
  double flux = 0;             // m^2/s, q_s, mean over the averaging window
  double flux_stderr = 0;      // m^2/s, standard error of the batch means
  double flux_star = 0;        // q_s / sqrt(R g d^3)
  double flux_first_half = 0, flux_second_half = 0; // m^2/s: a drift check of the mean
  double transport_layer_bottom = 0, transport_layer_top = 0; // m: 5 % and 95 % of the flux below
  double transport_layer = 0;  // m, top - bottom
  int batches = 0;
  double averaging_time = 0;   // s
  BedloadProfiles profiles;
  // Cessation (empty unless bedload.cessation).
  std::vector<CessationStep> cessation;
  double theta_c = 0, theta_c_uncertainty = 0; // 0 when not run or transport never stopped
  bool cessation_reached = false;
  // Cost.
  std::size_t mobile_grains = 0, floor_grains = 0;
  long steps = 0;
  double wall_seconds = 0;
};

/// m, the top of the cell's glued floor layer (its box: 1.05 d_max), the base every bed height
/// of the cell is measured from.
double bedload_floor_top(const Case& c);

/// Runs the cell of the case's [bedload] table. Writes (when opt.out_dir is set) bedload.csv
/// (time series), bedload_profiles.csv, VTK frames, checkpoints (a killed run resumes) and
/// bedload_summary.json (the commit marker, last).
BedloadResult run_bedload(const Case& c, const ExperimentOptions& opt = {});

} // namespace propdune::calib
