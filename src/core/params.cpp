// The declaration of every case-file key (see params.hpp). Bounds are physical or practical
// limits in SI; the doc line is what the generated reference and `propdune check` show.
#include "propdune/core/params.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace propdune {

using units::Dim;
using K = ParamKind;

const std::vector<TableSpec>& case_file_spec() {
  static const std::vector<TableSpec> spec = {
      {"case", false, false, "Identification of the case.",
       {
           {"name", K::text, Dim::dimensionless, {}, 0, 0, "Case name used in result files.", {},
            "the file name without .toml"},
           {"description", K::text, Dim::dimensionless, {}, 0, 0, "Free description.", {}, ""},
       }},
      {"slot", false, true, "The fracture slot (one wing): x along it, z up, y across the aperture.",
       {
           {"length", K::quantity, Dim::length, {}, 1e-3, 1e4, "Slot length L along x (inlet at x = 0)."},
           {"height", K::quantity, Dim::length, {}, 1e-3, 1e3, "Slot height H."},
           {"aperture", K::quantity, Dim::length, {}, 1e-4, 0.1, "Aperture (width) W between the faces."},
           {"wall_roughness", K::quantity, Dim::length, 0.0, 0.0, 1e-2,
            "Equivalent sand roughness k_s of the fracture faces (0: smooth)."},
           {"well", K::choice, Dim::dimensionless, {}, 0, 0,
            "vertical: inlet over the full height; horizontal: inlet through one perforation.",
            {"vertical", "horizontal"}},
           {"perforation_size", K::quantity, Dim::length, 6e-3, 1e-4, 1.0,
            "Side of the (square) perforation, horizontal well (seed 3.1.3: 6 mm)."},
           {"perforation_height", K::quantity, Dim::length, {}, 0.0, 1e3,
            "Height of the perforation centre above the slot bottom, horizontal well.", {},
            "H / 2"},
       }},
      {"fluid", false, false, "The carrying fluid (slickwater: water-thin, Newtonian).",
       {
           {"density", K::quantity, Dim::density, 1000.0, 500.0, 2500.0, "Fluid density."},
           {"viscosity", K::quantity, Dim::viscosity, 1e-3, 1e-4, 10.0, "Dynamic viscosity."},
       }},
      {"proppant", false, true,
       "The proppant. Give its size by exactly one of: diameter, mesh, or [[proppant.sieve]] groups.",
       {
           {"density", K::quantity, Dim::density, {}, 1000.0, 8000.0, "Grain (particle) density rho_s."},
           {"diameter", K::quantity, Dim::length, {}, 1e-5, 1e-2, "Single grain diameter."},
           {"mesh", K::special, Dim::dimensionless, {}, 0, 0,
            "API mesh designation: 12/20, 16/30, 20/40, 30/50, 40/70, 70/140 or 100; diameter = "
            "geometric mean of the two sieve openings."},
           {"sieve", K::special, Dim::dimensionless, {}, 0, 0,
            "Array of tables {lower, upper, mass_fraction}: sieve groups (seed Tables 2-3). The ROM "
            "uses their Sauter mean diameter."},
           {"sieve_correction", K::choice, Dim::dimensionless, {}, 0, 0,
            "Sieve-to-actual diameter: paper-eq6 (seed Eq. 6, d_a = 0.9525 d_s + 0.1253 in mm) or none.",
            {"paper-eq6", "none"}},
           {"packing_fraction", K::quantity, Dim::dimensionless, 0.6, 0.3, 0.74,
            "Solid fraction phi_b of a settled bank."},
           {"bulk_density", K::quantity, Dim::density, {}, 300.0, 6000.0,
            "Bulk density of the dry proppant (for sand-ratio concentrations).", {},
            "packing_fraction x density"},
       }},
      {"contacts", false, false,
       "Contact parameters, proppant-proppant (pp) and proppant-wall (pw); defaults: seed Table 6, or "
       "seed Table 1 when wall_material is given. Restitution is used by the DEM only: the ROM's "
       "closures do not depend on it.",
       {
           {"wall_material", K::choice, Dim::dimensionless, {}, 0, 0,
            "Wall material whose seed Table 1 values become the pw defaults: table6 (seed Table 6: "
            "plexiglass in slickwater, mu_r 0.005), plexiglass or shale (Table 1).",
            {"table6", "plexiglass", "shale"}},
           {"medium", K::choice, Dim::dimensionless, {}, 0, 0,
            "Medium of the restitution defaults: slickwater (pp 0.21, Table 1 x 0.4) or air (the lab "
            "tests: pp 0.53 after Mack et al., Table 1 in air).",
            {"slickwater", "air"}},
           {"pp_restitution", K::quantity, Dim::dimensionless, {}, 0.01, 1.0, "Restitution e, pp.", {},
            "0.21 in slickwater, 0.53 in air"},
           {"pp_static_friction", K::quantity, Dim::dimensionless, 0.6, 0.0, 2.0, "Static friction mu_s, pp."},
           {"pp_rolling_friction", K::quantity, Dim::dimensionless, 0.05, 0.0, 1.0, "Rolling friction mu_r, pp."},
           {"pw_restitution", K::quantity, Dim::dimensionless, {}, 0.01, 1.0, "Restitution e, pw.", {},
            "wall_material and medium: 0.24 (Table 6); plexiglass 0.6 air / 0.24; shale 0.36 / 0.144"},
           {"pw_static_friction", K::quantity, Dim::dimensionless, {}, 0.0, 2.0, "Static friction mu_s, pw.", {},
            "0.1944 (Table 6, plexiglass); shale 0.84"},
           {"pw_rolling_friction", K::quantity, Dim::dimensionless, {}, 0.0, 1.0, "Rolling friction mu_r, pw.", {},
            "0.005 (Table 6); plexiglass 6.5e-4; shale 0.24"},
       }},
      {"schedule", true, true,
       "Pump schedule: one [[schedule]] table per stage, pumped in order (pad, ramps, flush). "
       "Give the rate by exactly one of rate or inlet_velocity.",
       {
           {"name", K::text, Dim::dimensionless, {}, 0, 0, "Stage name.", {}, "stage-<n>"},
           {"duration", K::quantity, Dim::time, {}, 1e-6, 1e7, "Stage duration."},
           {"rate", K::quantity, Dim::flow_rate, {}, 0.0, 10.0,
            "Slurry rate entering this slot (one wing), e.g. \"20 bpm\", \"3 m3/min\"."},
           {"inlet_velocity", K::quantity, Dim::velocity, {}, 0.0, 50.0,
            "Mean slurry velocity through the inlet (full height x aperture for a vertical well, the "
            "perforation for a horizontal one); rate = velocity x inlet area."},
           {"concentration", K::concentration, Dim::dimensionless, 0.0, 0.0, 0.6,
            "Proppant concentration: volume fraction (\"0.1\", \"10 %\"), ppa (\"2 ppa\"), mass per "
            "fluid volume (\"240 kg/m3\") or sand ratio (\"20 % sand ratio\"); below packing_fraction."},
       }},
      {"dem", false, false,
       "DEM engine settings (propdune dem ... and calibrate ...). Physical inputs; the engine derives the "
       "stiffness, damping and time step and reports them.",
       {
           {"young_modulus", K::quantity, Dim::pressure, 5e6, 1e5, 1e12,
            "Young's modulus of the grains. Default: a reduced modulus (issue benchmark); the seed's step "
            "(5e-6 s = 21 % of the Rayleigh time of 1.4 mm grains) implies about 8e7 Pa at nu = 0.25."},
           {"poisson_ratio", K::quantity, Dim::dimensionless, 0.25, 0.0, 0.49, "Poisson ratio of the grains."},
           {"wall_young_modulus", K::quantity, Dim::pressure, {}, 1e5, 1e12, "Young's modulus of the walls.", {},
            "young_modulus (reduced like the grains)"},
           {"wall_poisson_ratio", K::quantity, Dim::dimensionless, 0.3, 0.0, 0.49, "Poisson ratio of the walls."},
           {"time_step_fraction", K::quantity, Dim::dimensionless, 0.2, 0.001, 1.0,
            "Time step as a fraction of the Rayleigh time of the smallest grain (seed: 0.21; a warning "
            "above 0.3)."},
           {"rolling_model", K::choice, Dim::dimensionless, {}, 0, 0,
            "Rolling resistance: constant-torque (seed Eq. 23), epsd (elastic-plastic spring-dashpot, Ai "
            "et al. 2011) or none.",
            {"constant-torque", "epsd", "none"}},
           {"rolling_damping", K::quantity, Dim::dimensionless, 0.3, 0.0, 1.0,
            "Viscous damping ratio eta_r of the epsd rolling model."},
           {"skin", K::quantity, Dim::dimensionless, 0.2, 0.01, 2.0,
            "Verlet-list skin as a fraction of the smallest grain diameter."},
           {"threads", K::integer, Dim::dimensionless, 0.0, 0.0, 256.0,
            "OpenMP threads of the force loop (0: all cores)."},
           {"seed", K::integer, Dim::dimensionless, 1.0, 0.0, 2e9, "Random seed (sizes, positions)."},
           {"vtk", K::boolean, Dim::dimensionless, 1.0, 0, 1, "Write VTK files (particles, walls) for ParaView."},
           {"output_interval", K::quantity, Dim::time, {}, 1e-6, 1e5,
            "Simulated time between VTK frames and time-series rows.", {}, "the experiment's duration / 50"},
           {"checkpoint_interval", K::quantity, Dim::time, {}, 1e-5, 1e5,
            "Simulated time between checkpoints (a killed run resumes from the last).", {},
            "the experiment's duration / 10"},
       }},
      {"cfd", false, false,
       "Coupled CFD-DEM slot run (propdune dem slot, propdune compare): the aperture-averaged fluid grid, the "
       "coupling and the outputs. The grains use [dem]; profiles are written every numerics.output_interval.",
       {
           {"cell_size", K::quantity, Dim::length, 2.5e-3, 1e-4, 1.0,
            "Fluid cell size in x and z (unresolved CFD-DEM: larger than the grains; the grid is rounded to whole "
            "cells of the slot)."},
           {"time_step", K::quantity, Dim::time, 5e-4, 1e-6, 0.1,
            "CFD time step, which is also the coupling interval (seed: 5e-4 s)."},
           {"dem_time_step", K::quantity, Dim::time, {}, 1e-8, 1e-3,
            "DEM time step (seed: 5e-6 s); rounded down to a whole number of steps per CFD step.", {},
            "dem.time_step_fraction x the Rayleigh time"},
           {"turbulence", K::choice, Dim::dimensionless, {}, 0, 0,
            "k-epsilon (standard, seed 3.1.1, with the slot-face production of depth-averaged models) or laminar.",
            {"k-epsilon", "laminar"}},
           {"drag", K::choice, Dim::dimensionless, {}, 0, 0,
            "Gidaspow drag as the seed's Eq. 25 (switch at eps_f = 0.8) or blended (Huilin & Gidaspow 2003).",
            {"gidaspow", "gidaspow-blended"}},
           {"smoothing_passes", K::integer, Dim::dimensionless, 1.0, 0.0, 20.0,
            "Passes of the conservative filter that smooths the grains' volume fraction over neighbouring cells."},
           {"max_solid_fraction", K::quantity, Dim::dimensionless, 0.7, 0.5, 0.74,
            "Cap of the cell solid fraction (bilinear deposition can overshoot the packing locally)."},
           {"wall_jrc", K::quantity, Dim::dimensionless, 0.0, 0.0, 20.0,
            "Barton JRC of the two fracture faces, mated (0: smooth; seed Fig. 14: 10). The faces are DEM "
            "height-field walls; the fluid stays aperture-averaged."},
           {"wall_rolloff_length", K::quantity, Dim::length, 0.1, 0.0, 10.0,
            "Roll-off length of the rough profile (0: self-affine up to the slot length; 0.1 m: Barton's "
            "profile length)."},
           {"profile_bin", K::quantity, Dim::length, {}, 1e-4, 1.0,
            "Width of the x bins of the bed profile taken from the grains.", {}, "2 x the mass-mean diameter"},
           {"end_time", K::quantity, Dim::time, {}, 1e-4, 1e5,
            "Stop the run here (s of injection).", {}, "the schedule's total duration"},
           {"max_particles", K::integer, Dim::dimensionless, 300000.0, 10.0, 1e8,
            "Stop with an error when the slot would hold more grains (guards against a case too large)."},
       }},
      {"tilt", false, false,
       "Virtual tilt test (seed 2.1.1, Fig. 1): four grains glued under a glass plate on a plane tilted "
       "slowly; the sliding angle gives mu_s = tan(alpha).",
       {
           {"plate_mass", K::quantity, Dim::mass, 2e-4, 1e-7, 1.0, "Mass of the glass plate carrying the four grains."},
           {"start_angle", K::quantity, Dim::angle, 0.0, 0.0, 1.4, "Tilt at the start."},
           {"end_angle", K::quantity, Dim::angle, 0.7853981633974483, 0.01, 1.5, "Tilt at the end of the ramp."},
           {"ramp_time", K::quantity, Dim::time, 30.0, 1e-3, 1e4,
            "Time of the ramp from start_angle to end_angle (default: 1.5 deg/s)."},
           {"slide_distance", K::quantity, Dim::dimensionless, 0.1, 1e-3, 10.0,
            "Sliding is declared when the block has moved this many grain diameters down the plane."},
       }},
      {"roll", false, false,
       "Virtual rolling test (seed 2.1.2, Figs 2-3): three grains between two plates; the lower plate is "
       "pulled at constant speed, the upper one is held by a force sensor.",
       {
           {"plate_mass", K::quantity, Dim::mass, 1e-3, 1e-6, 10.0, "Mass of the upper plate (its weight loads the grains)."},
           {"plate_speed", K::quantity, Dim::velocity, 0.01, 1e-6, 1.0,
            "Speed of the pulled lower plate. The grains must roll faster than one step of the full "
            "constant rolling torque turns them (mu_r F_n R dt / I); the run warns otherwise."},
           {"duration", K::quantity, Dim::time, 0.3, 1e-3, 1e3,
            "Time the lower plate is pulled (the sensor force is averaged over its second half)."},
       }},
      {"bounce", false, false,
       "Virtual bounce test (seed 2.1.3, Fig. 4): a grain dropped from H on a plate at 45 deg; its landing "
       "points at two depths below the impact give e through Eqs 2-4.",
       {
           {"drop_height", K::quantity, Dim::length, 0.1, 1e-3, 10.0, "Drop height H above the impact point."},
           {"plate_angle", K::quantity, Dim::angle, 0.7853981633974483, 0.1, 1.4, "Angle of the plate (seed: 45 deg)."},
           {"depth1", K::quantity, Dim::length, 0.05, 1e-3, 10.0, "Depth H1 of the first landing plane below the impact."},
           {"depth2", K::quantity, Dim::length, 0.1, 1e-3, 10.0, "Depth H2 of the second landing plane (> depth1)."},
       }},
      {"repose", false, false,
       "Virtual collapse test (seed 2.2, Fig. 5): a column of grains behind a gate in a plexiglass cell; the "
       "gate is removed and the pile comes to rest; alpha = atan(H/L) (Eq. 5) and a line fit of the surface.",
       {
           {"column_height", K::quantity, Dim::length, 0.02, 1e-3, 1.0, "Settled height of the column (seed: 0.02 m)."},
           {"column_width", K::quantity, Dim::length, 0.02, 1e-3, 1.0, "Width of the column along x, behind the gate."},
           {"cell_depth", K::quantity, Dim::length, 4e-3, 1e-3, 1.0,
            "Depth of the cell along y between the plexiglass faces (a thin cell keeps the run short)."},
           {"cell_length", K::quantity, Dim::length, 0.08, 2e-3, 2.0, "Length of the cell floor along x (run-out room)."},
           {"settle_time", K::quantity, Dim::time, 0.12, 0.0, 100.0, "Time the column settles before the gate goes."},
           {"max_time", K::quantity, Dim::time, 1.5, 0.01, 1000.0, "Longest time after the gate is removed."},
           {"rest_speed", K::quantity, Dim::velocity, 5e-3, 1e-6, 1.0,
            "The pile is at rest when 99 % of the grains translate slower (spin is not counted: twist is undamped)."},
           {"solid_fraction", K::quantity, Dim::dimensionless, 0.58, 0.3, 0.7,
            "Settled solid fraction used to size the column's mass."},
       }},
      {"numerics", false, false, "Discretisation and solver settings.",
       {
           {"cells", K::integer, Dim::dimensionless, 250.0, 4.0, 200000.0, "Finite volumes along x."},
           {"rel_tol", K::quantity, Dim::dimensionless, 1e-4, 1e-10, 1e-2, "CVODE relative tolerance."},
           {"output_interval", K::quantity, Dim::time, {}, 1e-6, 1e7,
            "Time between written profiles.", {}, "total duration / 10"},
           {"closures", K::text, Dim::dimensionless, {}, 0, 0,
            "Closure set: a name in closures/ (default, paper, ...) or a path to a .toml.", {}, "default"},
           {"gravity", K::quantity, Dim::acceleration, 9.81, 1.0, 30.0, "Gravitational acceleration."},
           {"stop_at_equilibrium", K::boolean, Dim::dimensionless, 0.0, 0, 1,
            "End the run when the bank reaches equilibrium."},
           {"equilibrium_tolerance", K::quantity, Dim::dimensionless, 0.01, 1e-6, 0.5,
            "Equilibrium event: crest growth rate below this fraction of h_eq / t_eq (instant estimate)."},
           {"max_steps", K::integer, Dim::dimensionless, 500000.0, 100.0, 1e9,
            "CVODE step limit per solver call (each output interval is integrated in 20 calls)."},
       }},
  };
  return spec;
}

const TableSpec& table_spec(std::string_view table) {
  for (const auto& t : case_file_spec())
    if (t.name == table) return t;
  throw std::logic_error(fmt::format("undeclared case-file table [{}]", table));
}

const ParamSpec& param_spec(std::string_view table, std::string_view key) {
  for (const auto& p : table_spec(table).params)
    if (p.key == key) return p;
  throw std::logic_error(fmt::format("undeclared case-file key {}.{}", table, key));
}

std::string_view source_name(Source s) {
  switch (s) {
  case Source::file: return "file";
  case Source::default_value: return "default";
  case Source::derived: return "derived";
  }
  return "?";
}

namespace {
std::string kind_text(const ParamSpec& p) {
  switch (p.kind) {
  case K::quantity: return fmt::format("quantity [{}]", units::si_unit(p.dim));
  case K::integer: return "integer";
  case K::boolean: return "boolean";
  case K::choice: {
    std::string s = "one of";
    for (auto c : p.choices) s += fmt::format(" `{}`", c);
    return s;
  }
  case K::text: return "string";
  case K::concentration: return "concentration";
  case K::special: return "see description";
  }
  return "?";
}
std::string default_text(const ParamSpec& p) {
  if (p.kind == K::choice) return p.default_text.empty() ? std::string(p.choices.front()) + " (first)"
                                                         : std::string(p.default_text);
  if (p.kind == K::boolean && p.default_si) return *p.default_si != 0 ? "true" : "false";
  if (p.default_si) return fmt::format("{:g}", *p.default_si);
  if (!p.default_text.empty()) return fmt::format("derived: {}", p.default_text);
  if (p.kind == K::text) return "empty";
  if (p.kind == K::special) return "see description";
  return "required";
}
std::string range_text(const ParamSpec& p) {
  if (p.kind == K::quantity || p.kind == K::integer || p.kind == K::concentration)
    return fmt::format("{:g} .. {:g}", p.min, p.max);
  return "";
}
} // namespace

std::string case_file_reference_markdown() {
  std::string md =
      "# Case-file reference\n\n"
      "Generated by `propdune reference` from the parameter declarations (src/core/params.cpp); "
      "do not edit by hand.\n\n"
      "A quantity is a bare number in SI or a string `\"<number> <unit>\"`; the accepted units are "
      "listed in [units.md](units.md). Ranges are in SI and inclusive. Unknown keys are errors.\n";
  for (const auto& t : case_file_spec()) {
    md += fmt::format("\n## {}{}{}\n\n{}{}\n\n", t.array_of_tables ? "[[" : "[", t.name,
                      t.array_of_tables ? "]]" : "]", t.doc, t.required ? " (required)" : "");
    md += "| key | kind | default | range (SI) | description |\n|---|---|---|---|---|\n";
    for (const auto& p : t.params)
      md += fmt::format("| `{}` | {} | {} | {} | {} |\n", p.key, kind_text(p), default_text(p),
                        range_text(p), p.doc);
  }
  return md;
}

} // namespace propdune
