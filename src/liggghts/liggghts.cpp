// propdune's DEM experiments as LIGGGHTS decks, and LIGGGHTS' dumps read back (see liggghts.hpp).
#include "propdune/liggghts/liggghts.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "propdune/calib/experiments.hpp"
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
} // namespace

ExportedDeck export_deck(const Case& c, Experiment experiment, const fs::path& dir) {
  (void)experiment; // one experiment so far: the collapse test
  const calib::ReposeBuild b = calib::build_repose(c);
  const auto& e = b.engine;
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
  io::make_folder(dir);
  ExportedDeck out;
  const double dt = e.settings.dt;
  const auto [settle_steps, run_steps, dump_every] = deck_schedule(c, dt);
  out.steps = settle_steps + run_steps;
  out.grains = b.grains.size();

  // grains.data: atom_style granular, columns id type diameter density x y z.
  const auto& lo = e.settings.domain_lo;
  const auto& hi = e.settings.domain_hi;
  std::string data = fmt::format("LIGGGHTS data file written by propdune {}: the collapse test of case '{}'\n\n{} atoms\n"
                                 "2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms\n\n",
                                 PROPDUNE_VERSION, printable(c.name), b.grains.size(), exact(lo.x()), exact(hi.x()),
                                 exact(lo.y()), exact(hi.y()), exact(lo.z()), exact(hi.z()));
  for (std::size_t i = 0; i < b.grains.size(); ++i) {
    const auto& g = b.grains[i];
    data += fmt::format("{} 1 {} {} {} {} {}\n", i + 1, exact(g.diameter), exact(grain.density), exact(g.x.x()),
                        exact(g.x.y()), exact(g.x.z()));
  }
  io::write_file_atomic(dir / "grains.data", data);

  const auto& pp = e.pp;
  const auto& pw = e.pw;
  auto pair = [](double grains, double walls) {
    return fmt::format("{} {} {} {}", exact(grains), exact(walls), exact(walls), exact(walls));
  };
  const std::string model = "model hertz tangential history" + rolling_model(e.settings);
  std::string deck = fmt::format(
      "# LIGGGHTS input written by propdune {} (`propdune export liggghts`): the collapse test (seed\n"
      "# Energies 2020, 13, 2099, Fig. 5) of the case in grains.data. Run: mpirun -np N liggghts -in in.liggghts\n"
      "# Type 1: grains; type 2: walls. The 2-2 pair values are never used (no wall-wall contact).\n"
      "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\n"
      "units si\nread_data grains.data\nneighbor {} bin\nneigh_modify delay 0\n"
      "fix m1 all property/global youngsModulus peratomtype {} {}\n"
      "fix m2 all property/global poissonsRatio peratomtype {} {}\n"
      "fix m3 all property/global coefficientRestitution peratomtypepair 2 {}\n"
      "fix m4 all property/global coefficientFriction peratomtypepair 2 {}\n"
      "fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {}\n",
      PROPDUNE_VERSION, exact(e.settings.skin), exact(grain.young_modulus), exact(wall.young_modulus),
      exact(grain.poisson_ratio), exact(wall.poisson_ratio), pair(pp.restitution, pw.restitution),
      pair(pp.static_friction, pw.static_friction), pair(rolling_lever_factor * pp.rolling_friction, pw.rolling_friction));
  deck += fmt::format("pair_style gran {}\npair_coeff * *\ntimestep {}\n", model, exact(dt));
  const auto& gv = e.settings.gravity;
  deck += fmt::format("fix gravity all gravity {} vector {} {} {}\n", exact(gv.norm()), exact(gv.x() / gv.norm()),
                      exact(gv.y() / gv.norm()), exact(gv.z() / gv.norm()));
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

namespace {

std::optional<double> number(std::string_view s) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

} // namespace

DumpFrame read_dump(const fs::path& file, std::size_t max_bytes) {
  const std::string text = io::read_regular_file(file, max_bytes, "LIGGGHTS dump");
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
  bool have_n = false;
  while (next()) {
    if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
      if (!next()) throw fail("no step after ITEM: TIMESTEP");
      const auto v = number(line);
      if (!v || *v < 0 || *v > 1e15 || *v != std::floor(*v)) throw fail("the step is not a whole number in [0, 1e15]");
      f.step = static_cast<long>(*v);
    } else if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      if (!next()) throw fail("no count after ITEM: NUMBER OF ATOMS");
      const auto v = number(line);
      if (!v || *v < 0 || *v > 1e9 || *v != std::floor(*v)) throw fail("the atom count is not a count");
      n = static_cast<std::size_t>(*v);
      have_n = true;
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      if (!have_n) throw fail("ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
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
      std::vector<double*> dst;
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
      return f;
    }
  }
  throw InputError(fmt::format("{}: no ITEM: ATOMS section (not a LIGGGHTS dump custom file)", file.string()));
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

} // namespace propdune::liggghts
