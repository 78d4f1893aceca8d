#pragma once
// The seed's slot experiment (Energies 2020, 13, 2099, section 3.1.3, Figs 9-17) as a coupled
// CFD-DEM run: slurry enters a 0.25 m x 6 mm x 0.05 m slot, the grains settle into a dune, and
// the bed profile h(x, t) taken from the grains gives the same dune metrics as the ROM
// (dune_metrics, core/dune_metrics.hpp).
//
// Geometry (x along the slot from the inlet, y across the aperture, z up): DEM plane walls at the
// floor z = 0, the roof z = H, the inlet plane x = 0 and the two fracture faces y = 0 and y = W
// (height-field walls with a mated Barton JRC profile when cfd.wall_jrc > 0); the outlet x = L
// is open: a grain whose centre passes it is removed and counted as flowed out. The fluid is a
// cfd::SlotFlow on the x-z grid (inlet over the full height for a vertical well, over the rows of
// the perforation for a horizontal well).
//
// Insertion (seed 3.1.3: "particle factory at the inlet ... at a fixed rate ... same horizontal
// speed as the injected fluid"): each coupling interval the solid volume c Q dt is added to a
// debt, and grains are placed at random free positions of a box at the inlet (3 largest
// diameters long; the full height, or the perforation's height band) until the debt is paid to
// the nearest grain (dem::random_fill, sizes by mass from the distribution). A crowded box defers
// the rest to the next interval (counted; a lasting debt is reported as a screen-out warning).
// The fluid inlet carries Q less the volume of the grains placed in that coupling step (divided by
// the step), so the slurry's volume rate is Q in every step and on average the fluid is (1 - c) Q
// (cfd.inlet_fluid = "balanced"). With "mean" the inlet carries (1 - c) Q in every step: then the
// step that places a grain pushes the whole slot's fluid out by its volume, and the next pulls it
// back, a pressure gradient of +-2e4 Pa/m from step to step on the seed's slot (docs/results.md
// section 5.6).
//
// Coupling sequence per CFD step dt_c (the seed's three steps, 3.1.3): fluid fraction from the
// grains -> forces on the grains from the fluid (held for the dt_c / dt_DEM DEM steps) -> DEM ->
// outflow, insertion -> new fluid fraction -> one fluid step with the grains' reaction. In
// src/cfd/slot_run.cpp the run is a class, SlotRun, with one method per step; run_slot calls them
// in this order.
//
// Bed profile (bed_profile()): the grains' volume by centre in x bins of width `bin` and z layers
// one mass-mean diameter high gives a solid fraction per layer; the bed surface is the top of
// the highest layer at or above half the packing fraction, and h = sum over the layers up to it
// of min(phi / phi_b, 1) x layer height, so suspended grains above the bed do not count.
//
// Grain flux along the slot (grain_flux_profile(), grain_flux.csv): per x bin, the grains' volume
// flux per unit aperture q = sum_i V_i u_x,i / (bin W) over the grains whose centre is in the bin
// (m^2/s, the bedload cell's q_s), split at the bed surface + bed_layer_band (3 mass-mean
// diameters, the saltation hop height of grains in water: Abbott & Francis 1977, Phil. Trans. R.
// Soc. A 284, 225) into the bed layer (bedload) below and the suspension above. Each output row
// is the mean over the coupling steps since the last output (each step after the fluid's, so
// grains and fluid are at one time), with the bed surface taken afresh at each step; beside it
// the fluid's volume flux per unit aperture through the x face nearest the bin's centre,
// averaged alike: the flow rate over the bank that a bedload cell is run at (docs/design.md
// section 6, the two levels' consistency check). The band is a fixed multiple of d, not the
// measured transport-layer depth, so a thicker sheet flow counts partly as suspension. Downstream of the inlet box
// the two add up to the slurry's Q / W (the mixture is incompressible); in the inlet box's bins
// grains are placed, so their flux there is not a section's. Last, the time-mean fluid pressure p'
// (hydrostatic part removed) in the top row of the column over the bin's centre: its slope along
// a plateau is the pressure gradient that drives the channel over the bank, the figure a bedload
// cell reports (with the mean inlet a single frame's p' carries the projection's spikes from each
// insertion, up to 4e4 Pa/m on the seed's slot; the mean over an interval does not). p' varies
// over the column: the top row's slope is not the column's mean (docs/results.md section 5.6).
//
// VTK frames (dem.vtk): the grains (radius, velocity, the fluid's force, id) and the fluid cells
// (velocity, p', eps, k, epsilon as at the frame's time), and the means over the output interval
// that ends at the frame: mean_fluid_velocity, mean_pressure_dynamic, mean_fluid_fraction,
// mean_drag_on_grains (N/m^3) and mean_x_momentum_{change, advection, diffusion, drag, friction,
// pressure} (N/m^3, SlotFlow::last_x_momentum on the cell's two x faces; they add up to the
// change), from which validation/consistency/plateau_budget.py takes a column's budget.
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/cfd/coupling.hpp"
#include "propdune/core/case.hpp"
#include "propdune/core/dune_metrics.hpp"

namespace propdune::cfd {

struct SlotRunOptions {
  std::filesystem::path out_dir; // empty: no files
  bool resume = false;           // continue from out_dir/checkpoint.bin when present
  std::function<void(double t, double t_end, const std::string& what)> progress{};
  double checkpoint_interval = 0; // s simulated; 0: dem.checkpoint_interval, else end / 10
};

/// One output time.
struct SlotSample {
  double t = 0;                  // s
  DuneMetrics metrics{};    // of the bed profile
  long grains_in_slot = 0, inserted = 0, flowed_out = 0, leaked = 0;
  double slot_mass = 0, inserted_mass = 0, out_mass = 0; // kg
  double inlet_flux = 0, outlet_flux = 0;                // m^3/s of fluid
};

/// One output interval's mean fluxes along the slot, per profile bin (file header).
struct FluxRow {
  double t_start = 0, t_end = 0;        // s
  std::vector<double> grains, bed_layer; // grain volume flux per unit aperture, m^2/s: all, and the bed layer's
  std::vector<double> fluid;             // fluid volume flux per unit aperture, m^2/s
  std::vector<double> top_pressure;      // p' (Pa, hydrostatic part removed) in the top row over the bin
};

struct SlotTimings {
  double dem = 0, cfd = 0, coupling = 0, other = 0; // s of wall time
};

struct SlotRunResult {
  std::vector<double> x;                   // bin centres of the profiles, m
  std::vector<double> profile_times;       // s
  std::vector<std::vector<double>> profiles; // h per bin at each profile time, m
  std::vector<SlotSample> samples;         // at the same times
  std::vector<FluxRow> fluxes;             // one row per output interval
  double bed_layer_band = 0;               // m: the bed layer's top above the bed surface
  SlotTimings timing;
  double wall_seconds = 0;
  double dem_dt = 0, cfd_dt = 0, rayleigh_time = 0;
  int dem_substeps = 0, nx = 0, nz = 0, threads = 1;
  long dem_steps = 0, cfd_steps = 0, fluid_substeps = 0, deferred_insertions = 0;
  double particle_steps = 0;               // sum over DEM steps of the grains in the slot
  double max_continuity_residual = 0;
  std::vector<std::string> warnings;
};

/// Runs the case's schedule (or to cfd.end_time). Throws InputError for a case the run cannot
/// take and SolverError when the DEM or the fluid fails.
SlotRunResult run_slot(const Case& c, const SlotRunOptions& opt = {});

/// The header line of bed_profiles.csv (written by run_slot, read by read_bed_profiles).
inline constexpr std::string_view kBedProfilesHeader = "t_s,x_m,h_m";
/// The x bins' centres (m) of a slot of `length` cut into bins of width `bin`: ceil(length / bin)
/// bins, the last one cut at `length` and centred on what is left of it.
std::vector<double> profile_bin_centres(double length, double bin);
/// A finished run's bed_profiles.csv into r's x, profile_times and profiles, r.samples already read
/// (from its slot_summary.json). True only for the file as run_slot writes it: the header, one row
/// per bin and time, the bins `bins` (to the file's 6 digits) in order at every time, heights in
/// [0, height], one profile per sample at the sample's time, the last row ended by its newline (a
/// file cut short is not taken). InputError where it cannot be read or is a link.
bool read_bed_profiles(const std::filesystem::path& file, std::span<const double> bins, double height,
                       SlotRunResult& r);

/// Bed height (m) per x bin [k bin, (k+1) bin) over [0, length) from the grains (file header).
std::vector<double> bed_profile(const dem::Particles& p, double length, double height, double aperture, double bin,
                                double layer, double packing);

/// The bed per x bin: its height h (as bed_profile) and its surface, the top of the highest layer
/// at or above half the packing fraction (m; 0 where no layer is).
struct BedColumns {
  std::vector<double> height, surface;
};
BedColumns bed_columns(const dem::Particles& p, double length, double height, double aperture, double bin,
                       double layer, double packing);

/// The grains' volume flux per unit aperture per x bin (m^2/s, file header): all the grains with
/// their centre in [0, length), and those below surface[bin] + band. `surface` holds one height
/// per bin of bed_columns (std::invalid_argument otherwise).
struct GrainFlux {
  std::vector<double> grains, bed_layer;
};
GrainFlux grain_flux_profile(const dem::Particles& p, double length, double aperture, double bin,
                             const std::vector<double>& surface, double band);

/// The balanced inlet's fluid rates for one coupling step (cfd.inlet_fluid = "balanced", file
/// header): inlet k carries shares[k] Q, less the grains the step placed. The inlet that took the
/// step's grains (placed_inlet) gives way first, then the next ones in turn (wrapping); what no
/// inlet's fluid can give way to in this step (a deferred debt paid at once) is owed to the next
/// steps. Volumes in m^3, rates in m^3/s. Over any run of steps, Q dt minus the fluid let in sums
/// to the grains placed, less what is still owed: the slurry's volume rate is Q.
struct BalancedInlet {
  std::vector<double> fluid_rate; // m^3/s per inlet, each in [0, shares[k] Q]
  double owed = 0;                // m^3 of placed grains still owed to the next steps
};
BalancedInlet balanced_inlet(const std::vector<double>& shares, double rate, std::size_t placed_inlet,
                             double placed_volume, double owed_volume, double dt);

} // namespace propdune::cfd
