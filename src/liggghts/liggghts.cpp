// propdune's DEM experiments as LIGGGHTS decks, and LIGGGHTS' dumps read back (see liggghts.hpp).
#include "propdune/liggghts/liggghts.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "propdune/calib/experiments.hpp"
#include "propdune/calib/lab_reduction.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"

namespace propdune::liggghts {
namespace fs = std::filesystem;

namespace {

constexpr double liggghts_min_young = 5e6; // Pa: LIGGGHTS refuses a softer material in SI units
// LIGGGHTS' rolling torque (cdt, epsd) has the lever R* = R1 R2 / (R1 + R2) between two grains
// (its rolling_friction_cdt source: reff = radi radj / (radi + radj)); propdune's has R_r = 2 R*,
// the seed's centre-to-contact distance (dem/contact_law.hpp). The grain-grain coefficient is
// written doubled so that the two torques are equal; on a wall both levers are the grain's R.
constexpr double rolling_lever_factor = 2.0;

/// Shortest text that reads back to the same double.
std::string exact(double v) { return fmt::format("{}", v); }

std::string rolling_model(const dem::Settings& s) {
  switch (s.rolling) {
  case dem::RollingModel::constant_torque: return " rolling_friction cdt";
  case dem::RollingModel::epsd: return ""; // refused by export_deck
  case dem::RollingModel::none: return "";
  }
  return "";
}

/// A propdune plane wall as a LIGGGHTS primitive ("xplane 0.02"): axis-aligned planes only.
std::string primitive(const dem::Wall& w) {
  const auto& n = w.normal;
  for (int k = 0; k < 3; ++k)
    if (std::abs(std::abs(n[k]) - 1) < 1e-12)
      return fmt::format("{}plane {}", "xyz"[k], exact(w.point[k]));
  throw InputError(fmt::format("export liggghts: wall '{}' is not axis-aligned (no LIGGGHTS primitive plane)", w.name));
}

/// The pair and wall contact model: Hertz with tangential history and the case's rolling law.
std::string contact_model(const dem::EngineSetup& e) { return "model hertz tangential history" + rolling_model(e.settings); }

std::string wall_id(const std::string& name) {
  std::string id;
  for (char ch : name) id += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return "wall_" + id;
}

} // namespace

namespace {
/// The deck's steps: with the gate, after it, and between dumps (export and import agree on them).
struct DeckSchedule {
  long settle_steps, run_steps, dump_every;
};
DeckSchedule deck_schedule(const Case& c, double dt) {
  const ReposeTest& t = c.repose;
  const long settle = std::lround(t.settle_time / dt);
  const long run = std::lround((t.settle_time + t.max_time) / dt) - settle;
  const double interval = c.dem.output_interval > 0 ? c.dem.output_interval : (t.settle_time + t.max_time) / 50;
  return {settle, run, std::max(1L, std::lround(interval / dt))};
}

/// What LIGGGHTS refuses or has no equivalent of, named by the case key.
void check_exportable(const dem::EngineSetup& e) {
  const auto& grain = e.materials.at(0);
  const auto& wall = e.materials.at(1);
  if (grain.young_modulus < liggghts_min_young)
    throw InputError(fmt::format("dem.young_modulus = {:g} Pa: LIGGGHTS refuses a Young's modulus below {:g} Pa "
                                 "in SI units; export a case with dem.young_modulus >= 5e6 Pa",
                                 grain.young_modulus, liggghts_min_young));
  if (wall.young_modulus < liggghts_min_young)
    throw InputError(fmt::format("dem.wall_young_modulus = {:g} Pa: LIGGGHTS refuses a Young's modulus below {:g} "
                                 "Pa in SI units",
                                 wall.young_modulus, liggghts_min_young));
  if (e.settings.rolling == dem::RollingModel::epsd)
    throw InputError("dem.rolling_model = \"epsd\": not exported. LIGGGHTS' epsd rolling spring is 2.25 k_n mu_r^2 "
                     "R*^2 with k_n = 4/3 E* sqrt(R* delta), propdune's 2.25 S_n mu_r^2 R_r^2 with S_n = 2 E* "
                     "sqrt(R* delta): no one coefficient matches both the torque limit and the stiffness (the peer "
                     "collapse test differs by 2 deg). Export with dem.rolling_model = \"constant-torque\" or \"none\"");
}

/// The deck's materials, contact model, time step and gravity (one for every experiment).
std::string deck_physics(const dem::EngineSetup& e) {
  const auto& grain = e.materials.at(0);
  const auto& wall = e.materials.at(1);
  const auto& pp = e.pp;
  const auto& pw = e.pw;
  auto pair = [](double grains, double walls) {
    return fmt::format("{} {} {} {}", exact(grains), exact(walls), exact(walls), exact(walls));
  };
  std::string deck = fmt::format(
      "fix m1 all property/global youngsModulus peratomtype {} {}\n"
      "fix m2 all property/global poissonsRatio peratomtype {} {}\n"
      "fix m3 all property/global coefficientRestitution peratomtypepair 2 {}\n"
      "fix m4 all property/global coefficientFriction peratomtypepair 2 {}\n"
      "fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {}\n",
      exact(grain.young_modulus), exact(wall.young_modulus), exact(grain.poisson_ratio), exact(wall.poisson_ratio),
      pair(pp.restitution, pw.restitution), pair(pp.static_friction, pw.static_friction),
      pair(rolling_lever_factor * pp.rolling_friction, pw.rolling_friction));
  deck += fmt::format("pair_style gran {}\npair_coeff * *\ntimestep {}\n", contact_model(e), exact(e.settings.dt));
  const auto& gv = e.settings.gravity;
  deck += fmt::format("fix gravity all gravity {} vector {} {} {}\n", exact(gv.norm()), exact(gv.x() / gv.norm()),
                      exact(gv.y() / gv.norm()), exact(gv.z() / gv.norm()));
  return deck;
}

/// grains.data (atom_style granular: id type diameter density x y z) in the engine's domain.
std::string data_file(const Case& c, const dem::EngineSetup& e, std::string_view what,
                      const std::vector<dem::Sphere>& grains, std::optional<double> density_override = {}) {
  const auto& lo = e.settings.domain_lo;
  const auto& hi = e.settings.domain_hi;
  std::string data = fmt::format("LIGGGHTS data file written by propdune {}: {} of case '{}'\n\n{} atoms\n"
                                 "2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms\n\n",
                                 PROPDUNE_VERSION, what, printable(c.name), grains.size(), exact(lo.x()), exact(hi.x()),
                                 exact(lo.y()), exact(hi.y()), exact(lo.z()), exact(hi.z()));
  const double density = density_override.value_or(e.materials.at(0).density);
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const auto& g = grains[i];
    data += fmt::format("{} 1 {} {} {} {} {}\n", i + 1, exact(g.diameter), exact(density), exact(g.x.x()),
                        exact(g.x.y()), exact(g.x.z()));
  }
  return data;
}

/// A deck's opening: its comment (what it is, how to run it), the atom style, the ranks' grid
/// (`processors`, before the box exists; empty: LIGGGHTS' default), the data file, the neighbour
/// list, and deck_physics.
std::string deck_head(std::string_view comment, const dem::EngineSetup& e, std::string_view processors = {}) {
  return fmt::format("{}atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
                     "communicate single vel yes\nunits si\n{}read_data grains.data\nneighbor {} bin\n"
                     "neigh_modify delay 0\n",
                     comment, processors.empty() ? std::string() : fmt::format("processors {}\n", processors),
                     exact(e.settings.skin)) +
         deck_physics(e);
}

/// The ranks' grid of a slot-like domain: all ranks along its narrowest axis (the slot's aperture),
/// which the grains fill at every stage, so the ranks hold equal shares as a pile collapses or a
/// bank grows; along the long axis (LIGGGHTS' default for 2 ranks) the grains sit in one rank's
/// part. LIGGGHTS-PUBLIC 3.8 has no balance command to shift the cuts as the grains move.
std::string aperture_decomposition(const dem::EngineSetup& e) {
  const dem::Vec3 extent = e.settings.domain_hi - e.settings.domain_lo;
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (extent[k] < extent[axis]) axis = k;
  return axis == 0 ? "* 1 1" : axis == 1 ? "1 * 1" : "1 1 *";
}

ExportedDeck export_repose(const Case& c, const fs::path& dir) {
  const calib::ReposeBuild b = calib::build_repose(c);
  const auto& e = b.engine;
  check_exportable(e);
  io::make_folder(dir);
  ExportedDeck out;
  const double dt = e.settings.dt;
  const auto [settle_steps, run_steps, dump_every] = deck_schedule(c, dt);
  out.steps = settle_steps + run_steps;
  out.time_step = dt;
  out.grains = b.grains.size();

  io::write_file_atomic(dir / "grains.data", data_file(c, e, "the collapse test", b.grains));
  const std::string model = contact_model(e);
  std::string deck = deck_head(
      fmt::format("# LIGGGHTS input written by propdune {} (`propdune export liggghts`): the collapse test (seed\n"
                  "# Energies 2020, 13, 2099, Fig. 5) of the case in grains.data. Run: mpirun -np N liggghts -in "
                  "in.liggghts\n# Type 1: grains; type 2: walls. The 2-2 pair values are never used (no wall-wall "
                  "contact).\n",
                  PROPDUNE_VERSION),
      e, aperture_decomposition(e));
  std::string gate;
  for (const auto& w : b.walls) {
    deck += fmt::format("fix {} all wall/gran {} primitive type 2 {}\n", wall_id(w.name), model, primitive(w));
    if (std::isfinite(w.remove_time)) gate = wall_id(w.name);
  }
  deck += fmt::format("fix integrate all nve/sphere\n"
                      "fix timestep_check all check/timestep/gran {} 0.2 0.2\n"
                      "compute rke all erotate/sphere\nthermo_style custom step atoms ke c_rke\nthermo_modify lost ignore norm no\nthermo {}\n"
                      "dump grains all custom {} dump.*.liggghts id type radius x y z vx vy vz\n"
                      "run {}\n",
                      dump_every, dump_every, dump_every, settle_steps);
  if (!gate.empty()) deck += fmt::format("unfix {}\n", gate);
  deck += fmt::format("run {}\n", run_steps);
  io::write_file_atomic(dir / "in.liggghts", deck);

  out.notes.push_back("propdune stops the collapse test once 99 % of the grains are slower than repose.rest_speed; "
                      "the deck runs to repose.max_time after the gate (import measures its last dump)");
  if (e.settings.rolling == dem::RollingModel::constant_torque)
    out.notes.push_back("cdt: propdune's constant-torque law keeps a static rolling torque at rest (a settled pile "
                        "does not creep); LIGGGHTS' cdt is the torque of Ai et al. (2011) model A without it");
  if (e.settings.rolling != dem::RollingModel::none)
    out.notes.push_back("the grain-grain coefficientRollingFriction is 2 mu_r: LIGGGHTS' lever is R* = R1 R2 / (R1 + "
                        "R2), propdune's 2 R* (the grain-wall one is mu_r: both levers are R there)");
  out.notes.push_back("tangential: LIGGGHTS' history model caps the spring alone at mu_s F_n and drops the damping "
                      "while sliding; propdune caps spring plus damping at mu_s max(F_n, 0)");
  if (e.settings.rolling == dem::RollingModel::constant_torque)
    out.notes.push_back("cdt: LIGGGHTS takes the elastic normal force k_n delta_n in the rolling torque, propdune the "
                        "whole normal force");
  out.notes.push_back("grains leaving the domain: propdune removes them, LIGGGHTS loses them (thermo_modify lost "
                      "ignore)");
  out.notes.push_back(fmt::format("ranks: `processors {}` puts them all along the domain's narrowest axis, which the "
                                  "grains fill throughout (no balance command in LIGGGHTS 3.8); more ranks than the "
                                  "axis holds grain diameters make each rank mostly ghosts",
                                  aperture_decomposition(e)));
  std::string readme = fmt::format(
      "# LIGGGHTS deck of propdune's collapse test, case '{}'\n\nWritten by propdune {} (`propdune export liggghts`).\n"
      "{} grains, time step {} s, {} steps ({} with the gate, then {}), a dump every {} steps.\n\n"
      "Run on N ranks, from this folder:\n\n    mpirun -np N liggghts -in in.liggghts\n\n"
      "Then measure the pile as propdune does:\n\n    propdune import liggghts THIS_FOLDER --case CASE.toml\n\n"
      "What maps only approximately:\n\n",
      printable(c.name), PROPDUNE_VERSION, b.grains.size(), exact(dt), out.steps, settle_steps, run_steps, dump_every);
  for (const auto& n : out.notes) readme += "- " + n + "\n";
  io::write_file_atomic(dir / "README.md", readme);
  out.files = {"in.liggghts", "grains.data", "README.md"};
  return out;
}

// The bounce test's trajectory is dumped every kBounceDumpInterval (s): the free flights between
// dumps are parabolas, which import solves exactly, so the interval sets only the file's size.
constexpr double kBounceDumpInterval = 2e-4;

/// The finite plate as an ASCII STL of two triangles (LIGGGHTS fix mesh/surface), wound about its normal.
std::string plate_stl(const dem::Wall& w) {
  const dem::Vec3 n = w.normal, u = w.u_axis, v = n.cross(u);
  const dem::Vec3 a = w.point - w.half_u * u - w.half_w * v, b = w.point + w.half_u * u - w.half_w * v,
                  cc = w.point + w.half_u * u + w.half_w * v, d = w.point - w.half_u * u + w.half_w * v;
  auto vertex = [](const dem::Vec3& x) { return fmt::format("      vertex {} {} {}\n", exact(x.x()), exact(x.y()), exact(x.z())); };
  auto facet = [&](const dem::Vec3& p, const dem::Vec3& q, const dem::Vec3& r) {
    return fmt::format("  facet normal {} {} {}\n    outer loop\n{}{}{}    endloop\n  endfacet\n", exact(n.x()),
                       exact(n.y()), exact(n.z()), vertex(p), vertex(q), vertex(r));
  };
  return "solid plate\n" + facet(a, b, cc) + facet(a, cc, d) + "endsolid plate\n";
}

/// The bounce deck's steps and dump interval (export and import agree on them).
struct BounceSchedule {
  long steps, dump_every;
};
BounceSchedule bounce_schedule(const calib::BounceBuild& b) {
  const double dt = b.engine.settings.dt;
  return {std::lround(b.duration / dt), std::max(1L, std::lround(kBounceDumpInterval / dt))};
}

ExportedDeck export_bounce(const Case& c, const fs::path& dir) {
  const calib::BounceBuild b = calib::build_bounce(c);
  const auto& e = b.engine;
  check_exportable(e);
  if (!std::isfinite(b.plate.half_u) || !std::isfinite(b.plate.half_w))
    throw InputError("export liggghts: the bounce plate must be finite (a mesh of two triangles)");
  io::make_folder(dir);
  ExportedDeck out;
  const double dt = e.settings.dt;
  const auto [steps, dump_every] = bounce_schedule(b);
  out.steps = steps;
  out.time_step = dt;
  out.grains = 1;
  io::write_file_atomic(dir / "grains.data",
                        data_file(c, e, "the bounce test", {dem::Sphere{b.start, 2 * b.radius, 0}}));
  io::write_file_atomic(dir / "plate.stl", plate_stl(b.plate));
  const std::string model = contact_model(e);
  std::string deck = deck_head(
      fmt::format("# LIGGGHTS input written by propdune {} (`propdune export liggghts --experiment bounce`): the "
                  "bounce\n# test (seed Energies 2020, 13, 2099, section 2.1.3, Fig. 4) of the case: one grain "
                  "dropped from rest on\n# the inclined plate (plate.stl). Run: liggghts -in in.liggghts (one grain: "
                  "one rank).\n# Type 1: the grain; type 2: the plate.\n",
                  PROPDUNE_VERSION),
      e);
  deck += fmt::format("fix plate all mesh/surface file plate.stl type 2\n"
                      "fix walls all wall/gran {} mesh n_meshes 1 meshes plate\n"
                      "fix integrate all nve/sphere\n"
                      "thermo_style custom step atoms ke\nthermo_modify lost ignore norm no\nthermo {}\n"
                      "dump path all custom {} {} id type radius x y z vx vy vz\n"
                      "dump_modify path format \"%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\"\n"
                      "run {}\n",
                      model, std::max(1L, steps / 20), dump_every, bounce_trajectory_file, steps);
  io::write_file_atomic(dir / "in.liggghts", deck);
  out.notes.push_back(fmt::format("the grain's path is dumped every {} steps ({:g} s) into {}; import solves the "
                                  "free flights between dumps exactly (gravity only: no air drag in either engine)",
                                  dump_every, static_cast<double>(dump_every) * dt, bounce_trajectory_file));
  out.notes.push_back("the plate is a mesh of two triangles (propdune: a finite plane face, no edges)");
  std::string readme = fmt::format(
      "# LIGGGHTS deck of propdune's bounce test, case '{}'\n\nWritten by propdune {} (`propdune export liggghts "
      "--experiment bounce`).\nOne grain, time step {} s, {} steps.\n\nRun, from this folder:\n\n    liggghts -in "
      "in.liggghts\n\nThen measure the bounce as propdune does (seed Eqs 2-4):\n\n    propdune import liggghts "
      "THIS_FOLDER --case CASE.toml --experiment bounce\n\nNotes:\n\n",
      printable(c.name), PROPDUNE_VERSION, exact(dt), steps);
  for (const auto& n : out.notes) readme += "- " + n + "\n";
  io::write_file_atomic(dir / "README.md", readme);
  out.files = {"in.liggghts", "grains.data", "plate.stl", "README.md"};
  return out;
}


/// The tilt deck's steps (export and import agree on them).
long tilt_steps(const calib::TiltBuild& b) { return std::lround(b.total / b.engine.settings.dt); }

ExportedDeck export_tilt(const Case& c, const fs::path& dir) {
  const calib::TiltBuild b = calib::build_tilt(c);
  const auto& e = b.engine;
  check_exportable(e);
  io::make_folder(dir);
  ExportedDeck out;
  const double dt = e.settings.dt;
  out.steps = tilt_steps(b);
  out.time_step = dt;
  out.grains = b.grains.size();
  // propdune's block (dem::Group) is its grains plus the plate's mass, moving with one velocity and
  // not rotating. In LIGGGHTS each grain carries a quarter of the plate (a denser grain: the same
  // size, so the same contacts), `fix aveforce 0 0 0` gives the four the mean force, so one
  // acceleration, and `fix nve` integrates no rotation. (LIGGGHTS damps a contact with the atom's
  // mass, propdune with the grain's: the damping differs, the elastic and friction forces do not.)
  const double rho = e.materials.at(0).density, r = b.radius;
  const double grain_mass = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double block_density = rho * (1 + b.plate_mass / (static_cast<double>(b.grains.size()) * grain_mass));
  std::vector<dem::Sphere> spheres;
  for (const auto& x : b.grains) spheres.push_back({x, 2 * r, 0});
  io::write_file_atomic(dir / "grains.data", data_file(c, e, "the tilt test", spheres, block_density));
  const std::string model = contact_model(e);
  const TiltTest& t = c.tilt;
  const double g = c.numerics.gravity;
  // A wall across the plane near the domain's end stops the slid block inside the domain (propdune
  // stops its run once the block has slid; the deck runs the whole ramp).
  const double catch_x = e.settings.domain_hi.x() - 4 * r;
  std::string deck = deck_head(
      fmt::format("# LIGGGHTS input written by propdune {} (`propdune export liggghts --experiment tilt`): the tilt "
                  "test\n# (seed Energies 2020, 13, 2099, section 2.1.1, Fig. 1) of the case, in the plane's frame: "
                  "the plane z = 0\n# fixed, gravity turning about y. Four grains glued into one block with the "
                  "plate's mass.\n# Run: liggghts -in in.liggghts (four grains: one rank). Type 1: grains; type 2: "
                  "the plane.\n",
                  PROPDUNE_VERSION),
      e);
  deck += fmt::format(
      "unfix gravity\n" // deck_physics' gravity is fixed; here it turns with the ramp
      // the ramp's time clamp(t - settle, 0, ramp) by logical factors: min and max in a LIGGGHTS 3.8
      // formula are its reductions over a compute, not the functions of two numbers
      "variable ramp_t equal step*dt-{}\n"
      "variable tilt equal {}+{}*((v_ramp_t>0)*(v_ramp_t<{})*v_ramp_t+(v_ramp_t>={})*{})\n"
      "variable gx equal {}*sin(v_tilt)\nvariable gz equal -{}*cos(v_tilt)\n"
      "fix gravity all gravity {} vector v_gx 0 v_gz\n"
      "fix plane all wall/gran {} primitive type 2 zplane 0\n"
      "fix catch all wall/gran {} primitive type 2 xplane {}\n"
      "fix integrate all nve\n"
      "fix block all aveforce 0 0 0\n"
      "compute block all com\n"
      "fix track all ave/time {} 1 {} c_block[1] c_block[3] v_tilt file {}\n"
      "thermo_style custom step atoms ke c_block[1] v_tilt\nthermo_modify lost ignore norm no\nthermo {}\n"
      "run {}\n",
      exact(b.settle), exact(t.start_angle), exact((t.end_angle - t.start_angle) / t.ramp_time), exact(t.ramp_time),
      exact(t.ramp_time), exact(t.ramp_time), exact(g), exact(g), exact(g), model, model, exact(catch_x),
      b.watch_steps, b.watch_steps, tilt_track_file,
      std::max(1L, out.steps / 20), out.steps);
  io::write_file_atomic(dir / "in.liggghts", deck);
  out.notes.push_back(fmt::format("the block is four grains of density {:.6g} kg/m3 (a quarter of the plate's mass "
                                  "each) under fix aveforce 0 0 0 and fix nve: one translating block without "
                                  "rotation, as propdune's dem::Group",
                                  block_density));
  out.notes.push_back(fmt::format("the block's centroid is written every {} steps into {} (propdune looks at it as "
                                  "often); import finds the onset by propdune's rule",
                                  b.watch_steps, tilt_track_file));
  out.notes.push_back(fmt::format("the deck runs the whole ramp ({} steps); a wall at x = {:.4g} m stops the slid "
                                  "block inside the domain (propdune stops once it has slid)",
                                  out.steps, catch_x));
  std::string readme = fmt::format(
      "# LIGGGHTS deck of propdune's tilt test, case '{}'\n\nWritten by propdune {} (`propdune export liggghts "
      "--experiment tilt`).\nFour grains, time step {} s, {} steps.\n\nRun, from this folder:\n\n    liggghts -in "
      "in.liggghts\n\nThen measure the onset as propdune does (mu_s = tan alpha):\n\n    propdune import liggghts "
      "THIS_FOLDER --case CASE.toml --experiment tilt\n\nNotes:\n\n",
      printable(c.name), PROPDUNE_VERSION, exact(dt), out.steps);
  for (const auto& n : out.notes) readme += "- " + n + "\n";
  io::write_file_atomic(dir / "README.md", readme);
  out.files = {"in.liggghts", "grains.data", "README.md"};
  return out;
}

constexpr double kRollPlateHalf = 0.04;   // m: the meshed plates' least half size
constexpr long roll_sensor_fileRows = 2000;    // about this many averaged rows of the sensor per run
constexpr double kRollLoadTolerance = 0.01; // the upper plate's load within 1 % of its weight

/// The roll deck's steps and sensor averaging (export and import agree on them).
struct RollSchedule {
  long settle_steps, pull_steps, every;
};
RollSchedule roll_schedule(const calib::RollBuild& b) {
  const double dt = b.engine.settings.dt;
  const long settle = std::lround(b.settle / dt);
  const long pull = std::lround(b.total / dt) - settle;
  return {settle, pull, std::max(1L, (settle + pull) / roll_sensor_fileRows)};
}

/// A square plate of the roll test as a finite wall for plate_stl: at height z, facing `nz` (+1 up,
/// -1 down), of half size `half`.
dem::Wall roll_plate(double z, double nz, double half) {
  dem::Wall w;
  w.point = dem::Vec3(0, 0, z);
  w.normal = dem::Vec3(0, 0, nz);
  w.u_axis = dem::Vec3(1, 0, 0);
  w.half_u = w.half_w = half;
  return w;
}

ExportedDeck export_roll(const Case& c, const fs::path& dir) {
  const calib::RollBuild b = calib::build_roll(c);
  const auto& e = b.engine;
  check_exportable(e);
  io::make_folder(dir);
  ExportedDeck out;
  const double dt = e.settings.dt;
  const auto [settle_steps, pull_steps, every] = roll_schedule(b);
  out.steps = settle_steps + pull_steps;
  out.time_step = dt;
  out.grains = b.grains.size();
  // propdune's upper plate is a free body loaded by its weight (load control, with the rig's
  // dashpot). LIGGGHTS has no such wall; the deck holds the plate at the height where Hertz
  // contacts carry that weight (displacement control), and import takes the normal load the
  // plate then measures. Rolling between flat plates keeps that height, so the two tests load
  // the grains alike once settled.
  const double r = b.radius, per_grain = b.weight / static_cast<double>(b.grains.size());
  const double K = dem::hertz_k(dem::pair_coefficients(e.materials[0], e.materials[1], e.pw).E_star, r);
  const double grain_weight = e.materials[0].density * 4.0 / 3.0 * std::numbers::pi * r * r * r * c.numerics.gravity;
  const double overlap_top = std::pow(per_grain / K, 2.0 / 3.0);
  const double overlap_bottom = std::pow((per_grain + grain_weight) / K, 2.0 / 3.0);
  const double z_top = 2 * r - overlap_top - overlap_bottom;
  std::vector<dem::Sphere> spheres;
  for (const auto& x : b.grains) spheres.push_back({x - dem::Vec3(0, 0, overlap_bottom), 2 * r, 0});
  // The grains roll travel / 2 along x from within sqrt(3) d of the axis: both plates reach past
  // them to the end (the lower one moving by the whole travel). LIGGGHTS stops when a mesh leaves
  // its box: the box reaches as far along x as the plates go.
  const double travel = c.roll.plate_speed * static_cast<double>(pull_steps) * dt;
  const double half = std::max(kRollPlateHalf, 0.5 * travel + 10 * r);
  dem::EngineSetup box = e;
  box.settings.domain_lo.x() = std::min(box.settings.domain_lo.x(), -half - 4 * r);
  box.settings.domain_hi.x() = std::max(box.settings.domain_hi.x(), half + travel + 4 * r);
  io::write_file_atomic(dir / "grains.data", data_file(c, box, "the rolling test", spheres));
  io::write_file_atomic(dir / "lower.stl", plate_stl(roll_plate(0, 1, half)));
  io::write_file_atomic(dir / "upper.stl", plate_stl(roll_plate(z_top, -1, half)));
  const std::string model = contact_model(e);
  std::string deck = deck_head(
      fmt::format("# LIGGGHTS input written by propdune {} (`propdune export liggghts --experiment roll`): the "
                  "rolling test\n# (seed Energies 2020, 13, 2099, section 2.1.2, Figs 2-3) of the case: three "
                  "grains between two plates,\n# the lower (lower.stl) pulled along x, the upper (upper.stl) the "
                  "force sensor. Run: liggghts -in in.liggghts\n# (three grains: one rank). Type 1: grains; type "
                  "2: the plates.\n",
                  PROPDUNE_VERSION),
      e);
  deck += fmt::format(
      "fix lower all mesh/surface file lower.stl type 2\n"
      "fix upper all mesh/surface/stress file upper.stl type 2\n"
      "fix walls all wall/gran {} mesh n_meshes 2 meshes lower upper\n"
      "fix integrate all nve/sphere\n"
      "variable sensor_x equal abs(f_upper[1])\n" // the sensor's reading, step by step as propdune's
      "fix sensor all ave/time 1 {} {} v_sensor_x f_upper[3] file {}\n"
      "thermo_style custom step atoms ke f_upper[1] f_upper[3]\nthermo_modify lost ignore norm no\nthermo {}\n"
      "run {}\n"
      "fix pull all move/mesh mesh lower linear {} 0 0\n"
      "run {}\n",
      model, every, every, roll_sensor_file, std::max(1L, out.steps / 20), settle_steps, exact(c.roll.plate_speed),
      pull_steps);
  io::write_file_atomic(dir / "in.liggghts", deck);
  out.notes.push_back(fmt::format("the upper plate is held at z = {:.6g} m, where Hertz contacts carry its weight "
                                  "{:.4g} N (displacement control; propdune's plate is load-controlled): import "
                                  "takes the normal load the plate measures",
                                  z_top, b.weight));
  out.notes.push_back(fmt::format("the size of the upper plate's x force (fix mesh/surface/stress) and its z force "
                                  "are averaged over {} steps into {}; import averages them over the pull's second "
                                  "half, as propdune averages its sensor",
                                  every, roll_sensor_file));
  out.notes.push_back(fmt::format("the plates are meshes of two triangles, {:.4g} m square (propdune: infinite planes)",
                                  2 * half));
  // LIGGGHTS' cdt torque on a wall is mu_r F_n R against the spin, with no rest branch: where its
  // two contacts' torques change a grain's spin by more in one step than its rolling spin v / 2R,
  // the spin reverses from step to step and the mean torque, so its mu_r, comes out low (a third
  // of the full value measured at mu_r = 0.05, 0.01 m/s). propdune's law holds the full torque.
  const double inertia = 0.4 * (grain_weight / c.numerics.gravity) * r * r;
  const double spin_step = c.contacts.pw_rolling_friction * r * (2 * per_grain + grain_weight) * dt / inertia;
  const double spin = c.roll.plate_speed / (2 * r); // the grain rolls between a still and a pulled plate
  if (e.settings.rolling == dem::RollingModel::constant_torque && spin_step >= spin)
    out.notes.push_back(fmt::format("WARNING: the rolling torques change a grain's spin by {:.3g} rad/s in one step, "
                                    "its rolling spin is {:.3g} rad/s: in LIGGGHTS' cdt (no rest branch) the spin "
                                    "reverses step by step and its mu_r comes out low; raise roll.plate_speed above "
                                    "{:.3g} m/s",
                                    spin_step, spin, 2 * r * spin_step));
  std::string readme = fmt::format(
      "# LIGGGHTS deck of propdune's rolling test, case '{}'\n\nWritten by propdune {} (`propdune export liggghts "
      "--experiment roll`).\nThree grains, time step {} s, {} steps ({} settling, then {} pulled).\n\nRun, from "
      "this folder:\n\n    liggghts -in in.liggghts\n\nThen measure mu_r as propdune does (the torque balance and "
      "seed Eq. 1):\n\n    propdune import liggghts THIS_FOLDER --case CASE.toml --experiment roll\n\nNotes:\n\n",
      printable(c.name), PROPDUNE_VERSION, exact(dt), out.steps, settle_steps, pull_steps);
  for (const auto& n : out.notes) readme += "- " + n + "\n";
  io::write_file_atomic(dir / "README.md", readme);
  out.files = {"in.liggghts", "grains.data", "lower.stl", "upper.stl", "README.md"};
  return out;
}

} // namespace

ExportedDeck export_deck(const Case& c, Experiment experiment, const fs::path& dir) {
  switch (experiment) {
  case Experiment::repose: return export_repose(c, dir);
  case Experiment::bounce: return export_bounce(c, dir);
  case Experiment::tilt: return export_tilt(c, dir);
  case Experiment::roll: return export_roll(c, dir);
  }
  throw InputError("export liggghts: unknown experiment");
}

namespace {

std::optional<double> number(std::string_view s) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

} // namespace

namespace {
/// The frames of a dump file's text, the first only or all of them.
std::vector<DumpFrame> parse_dump(const fs::path& file, const std::string& text, bool all_frames) {
  std::vector<DumpFrame> frames;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_no;
    return true;
  };
  auto fail = [&](const std::string& what) {
    return InputError(fmt::format("{}:{}: {}", file.string(), line_no, what));
  };
  DumpFrame f;
  std::size_t n = 0;
  bool have_n = false, have_step = false;
  while (next()) {
    if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
      if (!next()) throw fail("no step after ITEM: TIMESTEP");
      const auto v = number(line);
      if (!v || *v < 0 || *v > 1e15 || *v != std::floor(*v)) throw fail("the step is not a whole number in [0, 1e15]");
      f.step = static_cast<long>(*v);
      have_step = true;
    } else if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      if (!next()) throw fail("no count after ITEM: NUMBER OF ATOMS");
      const auto v = number(line);
      if (!v || *v < 0 || *v > 1e9 || *v != std::floor(*v)) throw fail("the atom count is not a count");
      n = static_cast<std::size_t>(*v);
      have_n = true;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      if (!have_n) throw fail("ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
      if (!have_step) throw fail("ITEM: ATOMS before ITEM: TIMESTEP");
      std::istringstream cols(line.substr(11));
      std::vector<std::string> names;
      for (std::string w; cols >> w;) names.push_back(w);
      const std::vector<std::string> want = {"id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"};
      std::vector<int> at(want.size(), -1);
      for (std::size_t k = 0; k < want.size(); ++k) {
        const auto it = std::find(names.begin(), names.end(), want[k]);
        if (it == names.end()) throw fail(fmt::format("the dump has no column '{}' (export's deck writes it)", want[k]));
        at[k] = static_cast<int>(it - names.begin());
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (!next()) throw fail(fmt::format("{} atoms announced, {} read", n, i));
        std::istringstream row(line);
        std::vector<std::string> cells;
        for (std::string w; row >> w;) cells.push_back(w);
        if (cells.size() != names.size()) throw fail(fmt::format("{} columns, the header has {}", cells.size(), names.size()));
        double v[9];
        for (std::size_t k = 0; k < want.size(); ++k) {
          const auto x = number(cells[static_cast<std::size_t>(at[k])]);
          if (!x) throw fail(fmt::format("column '{}' is not a finite number", want[k]));
          v[k] = *x;
        }
        if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 2e9 || v[1] != std::floor(v[1]) || v[1] < 1 || v[1] > 64)
          throw fail("id or type is not a whole number in range");
        if (v[2] <= 0) throw fail("a radius is not positive");
        f.id.push_back(static_cast<int>(v[0]));
        f.type.push_back(static_cast<int>(v[1]));
        f.radius.push_back(v[2]);
        f.x.push_back(v[3]);
        f.y.push_back(v[4]);
        f.z.push_back(v[5]);
        f.vx.push_back(v[6]);
        f.vy.push_back(v[7]);
        f.vz.push_back(v[8]);
      }
      frames.push_back(std::move(f));
      if (!all_frames) return frames;
      f = DumpFrame{};
      have_n = have_step = false;
    }
  }
  if (frames.empty())
    throw InputError(fmt::format("{}: no ITEM: ATOMS section (not a LIGGGHTS dump custom file)", file.string()));
  return frames;
}
} // namespace

DumpFrame read_dump(const fs::path& file, std::size_t max_bytes) {
  return parse_dump(file, io::read_regular_file(file, max_bytes, "LIGGGHTS dump"), false).front();
}

std::vector<DumpFrame> read_dump_frames(const fs::path& file, std::size_t max_bytes) {
  return parse_dump(file, io::read_regular_file(file, max_bytes, "LIGGGHTS dump"), true);
}

std::vector<fs::path> dump_files(const fs::path& dir) {
  std::vector<std::pair<long, fs::path>> found;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(dir, ec)) {
    const std::string name = d.path().filename().string();
    if (name.rfind("dump.", 0) != 0 || name.size() <= 14 || name.substr(name.size() - 9) != ".liggghts") continue;
    const auto step = number(std::string_view(name).substr(5, name.size() - 14));
    if (!step || *step < 0 || *step != std::floor(*step)) continue;
    std::error_code kind;
    if (!d.is_regular_file(kind) || d.is_symlink(kind))
      throw InputError(fmt::format("{}: a dump that is not a regular file (a link, a FIFO or a folder)", d.path().string()));
    found.emplace_back(static_cast<long>(*step), d.path());
  }
  if (ec) throw InputError(fmt::format("{}: {}", dir.string(), ec.message()));
  std::sort(found.begin(), found.end());
  std::vector<fs::path> out;
  for (auto& [s, p] : found) out.push_back(p);
  return out;
}

ImportedRepose import_repose(const Case& c, const fs::path& dir) {
  const auto files = dump_files(dir);
  if (files.empty())
    throw InputError(fmt::format("{}: no dump.<step>.liggghts file (run the exported deck there first)", dir.string()));
  // The deck's build: its time step, its grain count (a dump of another case is refused).
  const calib::ReposeBuild b = calib::build_repose(c);
  const DumpFrame f = read_dump(files.back(), (64u << 10) + 1024 * b.grains.size());
  if (f.x.empty()) throw InputError(fmt::format("{}: no grains in the last dump", files.back().string()));
  if (f.x.size() > b.grains.size())
    throw InputError(fmt::format("{}: {} grains, the case's collapse test has {}: a dump of another case?",
                                 files.back().string(), f.x.size(), b.grains.size()));
  ImportedRepose r;
  r.step = f.step;
  r.time = static_cast<double>(f.step) * b.engine.settings.dt - c.repose.settle_time;
  if (r.time < calib::rest_after_gate)
    throw InputError(fmt::format("{}: the last dump is {:.3g} s after the gate is lifted; a pile is measured from "
                                 "{:g} s after it (propdune's rule): run the deck to its end",
                                 files.back().string(), r.time, calib::rest_after_gate));
  const DeckSchedule sched = deck_schedule(c, b.engine.settings.dt);
  r.deck_steps = sched.settle_steps + sched.run_steps;
  r.complete = f.step + sched.dump_every > r.deck_steps; // the deck's last dump (or its very last step)
  r.lost = b.grains.size() - f.x.size();
  r.grains = f.x.size();
  std::vector<dem::Vec3> x;
  std::vector<double> speed;
  for (std::size_t i = 0; i < f.x.size(); ++i) {
    x.emplace_back(f.x[i], f.y[i], f.z[i]);
    speed.push_back(std::sqrt(f.vx[i] * f.vx[i] + f.vy[i] * f.vy[i] + f.vz[i] * f.vz[i]));
  }
  const double bin = c.proppant.sizes.mass_mean();
  const auto a = calib::pile_angles(calib::surface_profile(x, f.radius, c.repose.cell_length, bin), bin, bin);
  r.angle_eq5 = a.angle_eq5;
  r.angle_fit = a.angle_fit;
  r.H = a.H;
  r.L = a.L;
  r.p99_speed = calib::speed_quantile(std::move(speed), calib::rest_quantile);
  r.at_rest = r.p99_speed < c.repose.rest_speed;
  return r;
}

namespace {

/// A dumped state of the bounce test's grain (s, m, m/s).
struct GrainState {
  double t;
  dem::Vec3 x, v;
};

/// The smallest tau >= 0 with c0 + b tau + a tau^2 = 0 (a free flight's distance or height as a
/// function of the time from a state), or nothing. The stable form of the roots (no cancellation).
std::optional<double> first_root(double a, double b, double c0) {
  if (a == 0) {
    if (b == 0) return std::nullopt;
    const double t = -c0 / b;
    return t >= 0 ? std::optional<double>(t) : std::nullopt;
  }
  const double disc = b * b - 4 * a * c0;
  if (disc < 0) return std::nullopt;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  std::optional<double> best;
  for (double t : {q / a, q != 0 ? c0 / q : -1.0})
    if (t >= 0 && (!best || t < *best)) best = t;
  return best;
}

} // namespace

ImportedBounce import_bounce(const Case& c, const fs::path& dir) {
  const calib::BounceBuild b = calib::build_bounce(c);
  const fs::path file = dir / bounce_trajectory_file;
  std::error_code ec;
  if (fs::symlink_status(file, ec).type() == fs::file_type::symlink)
    throw InputError(fmt::format("{}: a link, not the run's own trajectory: refused", file.string()));
  // One grain a frame, a few hundred bytes each: at most 1 KiB a frame the deck can write.
  const auto sched = bounce_schedule(b);
  const auto max_frames = static_cast<std::size_t>(sched.steps / sched.dump_every + 2);
  const auto frames = read_dump_frames(file, (std::size_t{64} << 10) + 1024 * max_frames);
  const double dt = b.engine.settings.dt;
  const dem::Vec3 g = b.engine.settings.gravity;
  const dem::Vec3 n = b.plate.normal;
  const double plane = n.dot(b.plate.point), r = b.radius;
  std::vector<GrainState> path;
  long last_step = -1;
  for (const auto& f : frames) {
    if (f.x.empty()) break; // the grain left the domain
    if (f.x.size() != 1)
      throw InputError(fmt::format("{}: step {} holds {} grains; the bounce deck has one", file.string(), f.step,
                                   f.x.size()));
    if (f.step <= last_step || f.id[0] != 1)
      throw InputError(fmt::format("{}: step {} (grain id {}) after step {}: the steps must rise and the grain be the "
                                   "deck's one (an appended or restarted run?)",
                                   file.string(), f.step, f.id[0], last_step));
    last_step = f.step;
    path.push_back({static_cast<double>(f.step) * dt, dem::Vec3(f.x[0], f.y[0], f.z[0]),
                    dem::Vec3(f.vx[0], f.vy[0], f.vz[0])});
  }
  auto gap = [&](const GrainState& s) { return n.dot(s.x) - plane - r; }; // > 0: not touching
  // The impact: the last free state moving into the plate before the first free state moving out.
  std::optional<std::size_t> before, after;
  for (std::size_t i = 0; i < path.size() && !after; ++i) {
    if (gap(path[i]) < 0) continue;
    const double vn = n.dot(path[i].v);
    if (vn < 0) before = i;
    else if (vn > 0 && before) after = i;
  }
  if (!before || !after)
    throw InputError(fmt::format("{}: no impact on the plate in {} frames (the run stopped early, or is not this case's "
                                 "bounce deck)",
                                 file.string(), path.size()));
  const double gn = n.dot(g);
  const GrainState& sb = path[*before];
  const GrainState& sa = path[*after];
  // Forward from the last state before: the touch. Backward from the first state after: the end of
  // the contact, the virtual lab's collision point x_c.
  const auto tb = first_root(0.5 * gn, n.dot(sb.v), gap(sb));
  const auto ta = first_root(0.5 * gn, -n.dot(sa.v), gap(sa));
  if (!tb || !ta) throw InputError(fmt::format("{}: the flights either side of the impact do not meet the plate", file.string()));
  const dem::Vec3 v_in = sb.v + g * *tb;
  const dem::Vec3 x_c = sa.x - sa.v * *ta + 0.5 * g * (*ta * *ta);
  const dem::Vec3 v_out = sa.v - g * *ta;
  ImportedBounce out;
  out.frames = static_cast<long>(path.size());
  out.e_given = c.contacts.pw_restitution;
  out.e_direct = n.dot(v_out) / -n.dot(v_in);
  // The landings: the flight from the last state above each depth, solved for the crossing.
  auto landing = [&](double depth) -> double {
    const double z = x_c.z() - depth;
    for (std::size_t i = *after + 1; i < path.size(); ++i) {
      if (path[i].x.z() > z) continue;
      const GrainState& s = path[i - 1];
      const auto t = first_root(0.5 * g.z(), s.v.z(), s.x.z() - z);
      if (!t) break;
      return s.x.x() + s.v.x() * *t + 0.5 * g.x() * *t * *t - x_c.x();
    }
    throw InputError(fmt::format("{}: the grain does not fall {:g} m below the collision point within the dumps "
                                 "(the run stopped early?)",
                                 file.string(), depth));
  };
  const BounceTest& bt = c.bounce;
  out.S1 = landing(bt.depth1);
  out.S2 = landing(bt.depth2);
  const auto red = calib::reduce_bounce({bt.drop_height, bt.depth1, bt.depth2, out.S1, out.S2, bt.plate_angle,
                                         c.numerics.gravity});
  out.e_measured = red.e;
  out.V0 = red.V0;
  return out;
}

namespace {
/// One row of a `fix ave/time` file: its step and its values.
struct AveTimeRow {
  long step = 0;
  std::vector<double> values;
};
/// The rows of a `fix ave/time ... file` record (lines starting '#' are its header): each a step
/// and `columns` finite numbers, the steps whole and rising within [0, max_step]; at most
/// `max_bytes`, never through a link. InputError naming the file and line on anything else
/// (`row_words` names the row's columns in the message, e.g. "step x z tilt").
std::vector<AveTimeRow> read_ave_time(const fs::path& file, std::size_t max_bytes, std::size_t columns, long max_step,
                                      std::string_view what, std::string_view row_words) {
  std::error_code ec;
  if (fs::symlink_status(file, ec).type() == fs::file_type::symlink)
    throw InputError(fmt::format("{}: a link, not the run's own {}: refused", file.string(), what));
  const std::string text = io::read_regular_file(file, max_bytes, fmt::format("LIGGGHTS {}", what));
  std::vector<AveTimeRow> rows;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    AveTimeRow row;
    bool ok = w.size() == columns + 1;
    for (std::size_t k = 0; ok && k < w.size(); ++k) {
      const auto v = number(w[k]);
      ok = v.has_value();
      if (ok && k > 0) row.values.push_back(*v);
      if (ok && k == 0) {
        const long last = rows.empty() ? -1 : rows.back().step;
        if (*v != std::floor(*v) || *v <= static_cast<double>(last) || *v > static_cast<double>(max_step))
          throw InputError(fmt::format("{}:{}: step {} after step {}: the steps must rise within the deck's {} (an "
                                       "appended or restarted run?)",
                                       file.string(), line_no, *v, last, max_step));
        row.step = static_cast<long>(*v);
      }
    }
    if (!ok) throw InputError(fmt::format("{}:{}: not a row '{}' of finite numbers", file.string(), line_no, row_words));
    rows.push_back(std::move(row));
  }
  return rows;
}
} // namespace

ImportedTilt import_tilt(const Case& c, const fs::path& dir) {
  const calib::TiltBuild b = calib::build_tilt(c);
  const long steps = tilt_steps(b);
  const auto max_rows = static_cast<std::size_t>(steps / b.watch_steps + 2);
  const fs::path file = dir / tilt_track_file;
  const auto rows = read_ave_time(file, (std::size_t{4} << 10) + 128 * max_rows, 3, steps, "tilt track", "step x z tilt");
  if (rows.empty()) throw InputError(fmt::format("{}: no rows (run the exported deck there first)", file.string()));
  const double dt = b.engine.settings.dt;
  const double d_slide = c.tilt.slide_distance * 2 * b.radius, d_first = d_slide / 8;
  // propdune's rule (calib::run_tilt): the reference is the centroid at the last look within the
  // settling, the onset from the first looks past slide_distance / 8 and slide_distance.
  double x_ref = 0, t_first = -1, t_slide = -1;
  for (const auto& row : rows) {
    const double time = static_cast<double>(row.step) * dt, x = row.values[0];
    const double disp = x - x_ref;
    if (time <= b.settle) x_ref = x;
    if (t_first < 0 && disp > d_first) t_first = time;
    if (t_slide < 0 && disp > d_slide) t_slide = time;
  }
  ImportedTilt out;
  out.rows = static_cast<long>(rows.size());
  out.last_step = rows.back().step;
  out.deck_steps = steps;
  out.complete = out.last_step + b.watch_steps > steps;
  out.result = calib::tilt_result(c, b.settle, t_first, t_slide);
  return out;
}

ImportedRoll import_roll(const Case& c, const fs::path& dir) {
  const calib::RollBuild b = calib::build_roll(c);
  const auto [settle_steps, pull_steps, every] = roll_schedule(b);
  const long steps = settle_steps + pull_steps;
  const auto max_rows = static_cast<std::size_t>(steps / every + 2);
  const fs::path file = dir / roll_sensor_file;
  const auto rows = read_ave_time(file, (std::size_t{4} << 10) + 128 * max_rows, 2, steps, "sensor record", "step fx fz");
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (rows[k].step != static_cast<long>(k + 1) * every)
      throw InputError(fmt::format("{}: the record's row {} is step {}, the deck writes every {} steps from {}: not "
                                   "this case's record (or one with gaps)",
                                   file.string(), k + 1, rows[k].step, every, every));
  const double dt = b.engine.settings.dt;
  // A row is the mean of the `every` steps up to its own: used when all of them are in the
  // average's window (propdune's: the pull's second half).
  double sum_x = 0, sum_z = 0;
  long used = 0;
  for (const auto& row : rows)
    if (static_cast<double>(row.step - every + 1) * dt >= b.average_from) {
      sum_x += row.values[0];
      sum_z += row.values[1];
      ++used;
    }
  if (used == 0)
    throw InputError(fmt::format("{}: no record of the pull's second half (from {:.4g} s; the run stopped early, or "
                                 "has not run)",
                                 file.string(), b.average_from));
  ImportedRoll out;
  out.rows = static_cast<long>(rows.size());
  out.rows_averaged = used;
  out.last_step = rows.back().step;
  out.deck_steps = steps;
  out.complete = out.last_step + every > steps;
  // The grains push the upper plate up (+z) and, rolling, drag it along the pull (the sensor's
  // reading is its magnitude).
  out.normal_load = std::abs(sum_z / static_cast<double>(used));
  // The deck holds the plate where it carries its weight: another load means grains off the plate,
  // or a record of another case.
  if (!(std::abs(out.normal_load / b.weight - 1) <= kRollLoadTolerance))
    throw InputError(fmt::format("{}: the upper plate carried {:.6g} N over the pull's second half, its weight is "
                                 "{:.6g} N (more than {:g} % apart): grains left the plate, or this is not the case's "
                                 "record",
                                 file.string(), out.normal_load, b.weight, 100 * kRollLoadTolerance));
  out.result = calib::roll_result(c, std::abs(sum_x / static_cast<double>(used)), out.normal_load);
  return out;
}

} // namespace propdune::liggghts
