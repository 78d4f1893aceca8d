#pragma once
// Two-way coupling of the DEM grains and the aperture-averaged fluid (seed Eqs 8-9, 24-26).
//
// Fluid fraction. Each grain's volume is spread over the four nearest cell centres with bilinear
// (cloud-in-cell) weights in x-z (the fluid is averaged across the aperture, so a grain counts in
// the whole aperture), then smoothed `smoothing_passes` times with the conservative filter
// eps_s += (1/8) (sum of the 4 neighbours - 4 eps_s) (reflecting at the boundaries), and capped
// at max_solid_fraction (cloud-in-cell can overshoot the packing locally).
//
// Sphere slices (GrainWeights::sphere_slices, for rows finer than a grain: the near-bed
// resolution of the bedload cell, column_flow.hpp). In z the grain's volume goes to the rows it
// cuts in proportion to the exact slab volumes of the sphere, pi [r^2 t - t^3/3] between heights,
// the part outside [0, H] to the row it leaves by; in x the weights stay linear between the two
// nearest columns. The same weights, on the rows of the x faces and on the dual rows of the z
// faces (the slabs between the w faces' midpoints), give the grain's fluid velocity as the
// volume-weighted mean over its slices and carry the reaction back, so the exchange stays
// conservative to round-off. Point (bilinear) weights on rows finer than a grain would put a
// packed bed's volume into two rows per grain layer and leave the rows between nearly empty.
// The cap max_solid_fraction applies after the slices, and a layered packing's rows can pass it
// (a simple cubic lattice's middle third holds 0.756): the volume above the cap is not counted.
//
// Force on a grain of volume V and diameter d (seed Eq. 9 with Eqs 24-26):
//   F = V (beta / eps_s) (v_f - v_p)   drag, toward the fluid velocity (Eq. 24 as printed has the
//                                      opposite sign: it would accelerate the slip)
//     - V grad p' - V rho_f g          pressure gradient, with buoyancy from the hydrostatic part.
// The fluid's averaged velocity has no y component, so the drag also damps the grains' motion
// across the aperture; that y reaction goes to the slot faces, not to the 2-D fluid.
// Gidaspow (1994) as the seed's Eq. 25, with Re_s = rho_f d |v_f - v_p| / mu:
//   eps_f <= 0.8: beta = 150 eps_s^2 mu / (eps_f d^2) + 1.75 rho_f eps_s |dv| / d   (Ergun)
//   eps_f >  0.8: beta = (3/4) C_D rho_f eps_s |dv| / d  eps_f^-1.65                (Wen & Yu)
//   C_D = 24 / (eps_f Re_s) [1 + 0.15 (eps_f Re_s)^0.687] below eps_f Re_s = 1000, else 0.44
// (Eq. 26 switches at Re_s = 1000; the switch is taken on eps_f Re_s, where the two branches meet,
// so C_D is continuous). The blended form replaces the jump at eps_f = 0.8 by the weight of
// Huilin & Gidaspow (2003): phi = 1/2 + atan(262.5 (eps_s - 0.2)) / pi,
//   beta = (1 - phi) beta_WenYu + phi beta_Ergun.
// Both are evaluated as beta / eps_s, finite as eps_s -> 0 (a lone grain).
//
// Reaction. The drag of each grain is sent, with the opposite sign, to the fluid faces with the
// bilinear weights of the same stencil from which the grain's fluid velocity was interpolated
// (x to u faces, z to w faces), so the sum over the fluid equals minus the sum over the grains
// (to round-off) and the exchange is conservative. The pressure-gradient force is not sent
// (Eq. 8 carries it as -eps_f grad p). The forces are held during the coupling interval: the
// grains' drag relaxation time rho_s eps_s / beta, estimated from the Ergun branch for 1.4 mm
// grains at eps_s = 0.6 (beta ~ 7e4 kg/(m^3 s)), is about 0.03 s, 50 times the seed's 5e-4 s.
#include <vector>

#include "propdune/cfd/slot_flow.hpp"
#include "propdune/dem/system.hpp"

namespace propdune::cfd {

enum class DragForm { gidaspow, gidaspow_blended };
/// How a grain is spread over the rows (file header): bilinear at its centre, or its sphere's slices.
enum class GrainWeights { bilinear, sphere_slices };

/// beta / eps_s (kg/(m^3 s)) of Gidaspow's law, so that F = V (beta / eps_s) (v_f - v_p).
/// eps_f in (0, 1], slip = |v_f - v_p| >= 0 (m/s), d > 0 (m), rho_f, mu > 0.
double drag_beta_over_solid(double eps_f, double slip, double d, double rho_f, double mu, DragForm form);

struct CouplingSettings {
  DragForm drag = DragForm::gidaspow;
  GrainWeights weights = GrainWeights::bilinear;
  int smoothing_passes = 1;
  double max_solid_fraction = 0.7;
  bool two_way = true; // false: the fluid does not feel the grains (tests)
};

/// A grain's weights on one staggered grid (cells, x faces or z faces): at most 2 columns times
/// max_rows rows, the weights summing to 1.
struct GrainStencil {
  static constexpr int max_rows = 24;
  int n = 0;
  int i[2 * max_rows], j[2 * max_rows];
  double weight[2 * max_rows];
};
enum class Grid { cells, x_faces, z_faces };
/// The weights of the grain at (x, z) of radius r on `grid` (file header); throws
/// std::invalid_argument when the sphere spans more than max_rows rows.
GrainStencil grain_stencil(const SlotFlow& flow, Grid grid, double x, double z, double r, GrainWeights weights);
/// Volume of a sphere of radius r, centre zc, between heights z0 < z1 (m^3; exact).
double sphere_slab_volume(double zc, double r, double z0, double z1);

/// Fluid fraction per cell of `flow`'s grid from the grains (see the file header).
std::vector<double> fluid_fraction_field(const dem::Particles& p, const SlotFlow& flow, const CouplingSettings& s);

struct ExchangeTotals {
  dem::Vec3 drag_on_grains{0, 0, 0}; // N, sum over the grains
  dem::Vec3 drag_on_fluid{0, 0, 0};  // N, sum of the fluid sources times the cell volume (x, z)
  double max_slip = 0;               // m/s
};

/// Sets p.f_ext of every grain (drag, pressure gradient, buoyancy) from the current fluid and
/// the fluid's source terms (the reaction, when two-way). `gravity` as in the DEM (m/s^2).
ExchangeTotals exchange(dem::Particles& p, SlotFlow& flow, const CouplingSettings& s, const dem::Vec3& gravity);

} // namespace propdune::cfd
