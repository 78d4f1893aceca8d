#pragma once
// The resolved inputs of a run, all SI. Built by io::read_case() from a TOML case file; every
// field is set by its declaration in core/params.cpp (bounds, default or derivation, rules), so a
// value a file omits is already derived here (and range-checked), except the two intervals of
// [dem] that only the experiment run knows (0 there: never a value a file can give).
#include <algorithm>
#include <string>
#include <vector>

#include "propdune/core/params.hpp"
#include "propdune/core/proppant_size.hpp"

namespace propdune {

enum class WellType { vertical, horizontal };

/// The fracture slot (one wing): x along the fracture, z up, y across the aperture.
/// One perforation of a horizontal well: a square hole of side `size` facing the slot at x = 0,
/// its centre `height` above the slot bottom, passing `share` of each stage's rate.
struct Perforation {
  double height; // m
  double size;   // m
  double share;  // of the rate, in (0, 1]; the shares of a well sum to 1
  /// Flow area, m^2: size x min(size, aperture).
  double area(double aperture) const { return size * std::min(size, aperture); }
};

struct Slot {
  double length;             // L, m
  double height;             // H, m
  double aperture;           // W, m
  double wall_roughness;     // k_s of the fracture faces, m
  WellType well;             // vertical: full-height inlet; horizontal: perforations
  double perforation_size;   // m, side of a perforation (horizontal well; the default of [[perforation]].size)
  double perforation_height; // m, centre height of the one perforation when no [[perforation]] tables are given
  /// Horizontal well: the perforations (a cluster, or a lab slot's ports), from [[perforation]]
  /// tables or, without them, the one of perforation_size and perforation_height. Empty for a
  /// vertical well (a full-height line source).
  std::vector<Perforation> perforations;

  /// Flow area of the perforations, m^2: the sum of theirs.
  double perforation_area() const {
    double a = 0;
    for (const auto& p : perforations) a += p.area(aperture);
    return a;
  }
  /// Flow area of the inlet, m^2: the full section for a vertical well, the perforations otherwise.
  double inlet_area() const { return well == WellType::vertical ? height * aperture : perforation_area(); }
};

struct Fluid {
  double density;   // kg/m^3
  double viscosity; // Pa s
  double kinematic_viscosity() const { return viscosity / density; }
};

struct Proppant {
  std::string description;   // "1.4 mm", "40/70 mesh", "4 sieve groups"
  double density;            // grain density rho_s, kg/m^3
  double packing_fraction;   // solid fraction of a settled bank, phi_b
  double bulk_density;       // kg/m^3, for sand-ratio concentrations
  SizeDistribution sizes;    // classes of actual diameter with mass fractions
  /// Diameter the ROM uses for one size class: the Sauter mean (drag-equivalent).
  double diameter() const { return sizes.sauter_mean(); }
};

/// Contact parameters (seed Tables 6 and 8). The DEM uses them all; the ROM reads the
/// friction coefficients through its closure set; restitution does not enter the ROM.
struct Contacts {
  double pp_restitution, pp_static_friction, pp_rolling_friction;
  double pw_restitution, pw_static_friction, pw_rolling_friction;
  std::string wall_material{}; // table6, plexiglass, shale: where the pw defaults came from
  std::string medium{};        // slickwater or air
};

/// DEM engine settings (case table [dem]); the engine derives stiffness, damping and step.
struct DemSettings {
  double young_modulus, poisson_ratio;           // grains, Pa and -
  double wall_young_modulus, wall_poisson_ratio; // walls
  double time_step_fraction;                     // of the smallest grain's Rayleigh time
  std::string rolling_model;                     // constant-torque, epsd, none
  double rolling_damping;                        // eta_r (epsd)
  double skin;                                   // Verlet skin / smallest diameter
  int threads;                                   // 0: all cores
  long seed;                                     // 0 .. max_seed
  static constexpr long max_seed = 2'000'000'000; // the key's largest value (core/params.cpp)
  bool vtk;
  double output_interval;     // s simulated; 0 (not given): the experiment's duration / 50
  double checkpoint_interval; // s simulated; 0 (not given): the experiment's duration / 10
};

/// The seed's calibration tests run as DEM experiments (tables [tilt], [roll], [bounce], [repose]).
/// Coupled CFD-DEM slot run settings (case table [cfd]).
struct CfdSettings {
  double cell_size;          // m, fluid cells in x (and z unless cell_height is given)
  double cell_height;        // m, fluid cells in z; derived: cell_size
  std::string grain_weights; // bilinear, sphere-slices (cfd/coupling.hpp)
  std::string inlet_fluid;   // mean, balanced (cfd/slot_run.hpp)
  double time_step;          // s, CFD step = coupling interval
  double dem_time_step;      // s; derived: dem.time_step_fraction x the Rayleigh time
  std::string turbulence;    // k-epsilon, laminar
  std::string drag;          // gidaspow, gidaspow-blended
  int smoothing_passes;
  double max_solid_fraction;
  double wall_jrc;           // 0: smooth faces
  double wall_rolloff_length; // m
  double profile_bin;        // m; derived: 2 x mass-mean diameter
  double end_time;           // s; derived: the schedule's total duration
  long max_particles;
};

struct TiltTest {
  double plate_mass, start_angle, end_angle, ramp_time, slide_distance; // kg, rad, rad, s, diameters
};
struct RollTest {
  double plate_mass, plate_speed, duration; // kg, m/s, s
};
struct BounceTest {
  double drop_height, plate_angle, depth1, depth2; // m, rad, m, m
};
struct ReposeTest {
  double column_height, column_width, cell_depth, cell_length; // m
  double settle_time, max_time;                                // s
  double rest_speed;                                           // m/s
  double solid_fraction;                                       // -
};

/// The periodic bedload cell (case table [bedload]; calib/bedload.hpp).
struct BedloadCell {
  double length;            // m, periodic length L along x
  double bed_depth;         // m, mobile bed above the glued floor layer (settled)
  double gap;               // m, open gap over the settled bed up to the slot top
  std::string drive;        // flow-rate or pressure-gradient
  double flow_rate;         // m^2/s per unit aperture (drive = flow-rate)
  double pressure_gradient; // Pa/m, -dp/dx (drive = pressure-gradient)
  double settle_time;       // s, the bed settles with no flow
  double spin_up;           // s, the drive on, not averaged
  double duration;          // s, averaged
  int batches;              // batch means of the flux
  double coupling_interval; // s, fluid step = coupling interval
  double cells_per_diameter; // fluid cells per mass-mean diameter
  bool cessation;           // run the stepped-down cessation run after the steady one
  double cessation_factor;  // drive multiplier per step, < 1
  double cessation_step;    // s per step (the first fifth not averaged)
  double cessation_flux;    // q_s / sqrt(R g d^3) below which transport has stopped
  int cessation_max_steps;
};

/// A pump-schedule stage: constant rate and concentration for a duration.
struct Stage {
  std::string name;
  double duration;      // s
  double rate;          // m^3/s of slurry entering this slot
  double concentration; // solid volume fraction of the injected slurry
};

struct Numerics {
  int cells;                   // finite volumes along x
  double rel_tol;              // CVODE relative tolerance
  double output_interval;      // s between written profiles
  std::string closure_set;     // name of a file in closures/ (without .toml) or a path (read_case: from the case's folder)
  double gravity;              // m/s^2
  bool stop_at_equilibrium;    // end the run when the equilibrium event fires
  double equilibrium_tolerance;// crest growth rate below this fraction of the mean fill rate
  long max_steps;              // CVODE step limit per output interval
};

struct Case {
  std::string name;
  std::string description;
  std::string source_file;
  Slot slot;
  Fluid fluid;
  Proppant proppant;
  Contacts contacts;
  std::vector<Stage> schedule; // empty in a DEM experiment case
  Numerics numerics;
  DemSettings dem;             // read for DEM uses only
  CfdSettings cfd;             // read for DEM uses with a schedule (slot runs)
  TiltTest tilt;
  RollTest roll;
  BounceTest bounce;
  ReposeTest repose;
  BedloadCell bedload;
  std::vector<ResolvedParam> resolved; // every parameter with its source, for the echo

  double total_duration() const {
    double t = 0;
    for (const auto& s : schedule) t += s.duration;
    return t;
  }
};

} // namespace propdune
