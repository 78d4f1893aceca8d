// The coarse CFD-DEM module (cfd/): the fluid against analytic flows, the coupling against the
// drag law and Ergun, the conservation of the exchange, and short slot runs.
#include "propdune/cfd/coupling.hpp"
#include "propdune/cfd/slot_flow.hpp"
#include "propdune/cfd/slot_run.hpp"
#include "propdune/closures/laws.hpp"
#include "propdune/core/error.hpp"
#include "propdune/io/case_file.hpp"

#include <catch2/catch.hpp>

#include "test_helpers.hpp"

#include <cmath>
#include <numbers>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

using namespace propdune;
using propdune::dem::Vec3;

namespace {

cfd::FlowSettings box(double L, double H, double W, int nx, int nz, cfd::Turbulence t = cfd::Turbulence::laminar) {
  cfd::FlowSettings s;
  s.length = L;
  s.height = H;
  s.aperture = W;
  s.nx = nx;
  s.nz = nz;
  s.turbulence = t;
  return s;
}

/// A DEM system of one grain material (proppant), no walls.
dem::System grains(double dt, double young = 5e6) {
  dem::Settings st;
  st.dt = dt;
  st.skin = 2e-4;
  st.domain_lo = Vec3(-10, -10, -10);
  st.domain_hi = Vec3(10, 10, 10);
  dem::System s(st, {{"proppant", 3223.0, young, 0.25}});
  s.set_contact(0, 0, {0.5, 0.5, 0.0});
  return s;
}

/// Mean dp/dx (Pa/m) over rows, between columns i0 and i1.
double pressure_gradient(const cfd::SlotFlow& f, int i0, int i1) {
  double g = 0;
  for (int j = 0; j < f.nz(); ++j) g += (f.pressure(i1, j) - f.pressure(i0, j)) / ((i1 - i0) * f.dx());
  return g / f.nz();
}

/// A small slot (0.1 m x 0.03 m x 6 mm) of the seed's slurry; `well` holds the [slot] well keys.
Case slot_case(const std::string& extra, const std::string& well = "well = \"vertical\"\n",
               const std::string& duration = "0.6 s") {
  return io::read_case_string(R"(
[slot]
length = "0.1 m"
height = "0.03 m"
aperture = "6 mm"
)" + well + testing::seed_slurry_toml() + R"(
[[schedule]]
name = "slurry"
duration = ")" + duration + R"("
inlet_velocity = "0.3 m/s"
concentration = "20 % sand ratio"
[numerics]
output_interval = "0.1 s"
[dem]
young_modulus = "5e6 Pa"
threads = 1
vtk = false
)" + extra,
                              "slot-test.toml", io::CaseUse::dem);
}

/// A Float64 array of a VTK XML file of the slot run with a raw appended block (per array a
/// UInt64 byte count, then the doubles), read here independently of the writer.
std::vector<double> read_vtk_array(const std::filesystem::path& path, const std::string& name) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto data = all.find("<AppendedData encoding=\"raw\">");
  REQUIRE(data != std::string::npos);
  const std::size_t block = all.find('_', data) + 1;
  const auto at = all.find("Name=\"" + name + "\"");
  REQUIRE(at < data);
  const auto o = all.find("offset=\"", at) + 8;
  const std::size_t offset = std::stoull(all.substr(o, all.find('"', o) - o));
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, all.data() + block + offset, sizeof bytes);
  std::vector<double> v(bytes / sizeof(double));
  std::memcpy(v.data(), all.data() + block + offset + sizeof bytes, bytes);
  return v;
}

/// Grain centres and radii from a grains VTU file of the slot run.
struct GrainFrame {
  std::vector<Vec3> x;
  std::vector<double> radius;
};
GrainFrame read_grains_vtu(const std::filesystem::path& path) {
  GrainFrame g;
  g.radius = read_vtk_array(path, "radius");
  const auto xyz = read_vtk_array(path, "Points");
  REQUIRE(xyz.size() == 3 * g.radius.size());
  for (std::size_t i = 0; i < g.radius.size(); ++i) g.x.emplace_back(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return g;
}

/// The fluid frame's interval means (slot_run.cpp, write_vtk): cell fields in SlotFlow::cell order.
struct MeanFields {
  std::vector<double> velocity, pressure, fraction, drag; // vectors with 3 components per cell
};
MeanFields read_mean_fields(const std::filesystem::path& vti) {
  return {read_vtk_array(vti, "mean_fluid_velocity"), read_vtk_array(vti, "mean_pressure_dynamic"),
          read_vtk_array(vti, "mean_fluid_fraction"), read_vtk_array(vti, "mean_drag_on_grains")};
}

/// The slot run with its files in a fresh folder; the grains of its last frame (written with the
/// last sample) counted from their positions, and that frame's interval means of the fluid.
struct CountedRun {
  cfd::SlotRunResult r;
  GrainFrame last;
  MeanFields means;
};
CountedRun run_and_count(Case c, const std::string& tag) {
  c.dem.vtk = true;
  const propdune::testing::ScratchDir scratch("slot-count-" + tag);
  const auto& dir = scratch.path;
  cfd::SlotRunOptions o;
  o.out_dir = dir;
  CountedRun out{cfd::run_slot(c, o), {}, {}};
  const auto frame = dir / "vtk" / fmt::format("slot_{:05d}_grains.vtu", out.r.samples.size() - 1);
  REQUIRE(std::filesystem::exists(frame));
  REQUIRE_FALSE(std::filesystem::exists(dir / "vtk" / fmt::format("slot_{:05d}_grains.vtu", out.r.samples.size())));
  out.last = read_grains_vtu(frame);
  out.means = read_mean_fields(dir / "vtk" / fmt::format("slot_{:05d}_fluid.vti", out.r.samples.size() - 1));
  // bed_profiles.csv reads back (as compare --resume reads a finished run) to its 6 digits.
  cfd::SlotRunResult back;
  back.samples = out.r.samples;
  REQUIRE(cfd::read_bed_profiles(dir / "bed_profiles.csv", out.r.x, c.slot.height, back));
  REQUIRE(back.profiles.size() == out.r.profiles.size());
  REQUIRE(back.x.size() == out.r.x.size());
  for (std::size_t k = 0; k < back.profiles.size(); ++k)
    for (std::size_t b = 0; b < back.x.size(); ++b)
      REQUIRE(back.profiles[k][b] == Approx(out.r.profiles[k][b]).epsilon(1e-5).margin(1e-12));
  return out;
}

/// The balance of a slot run counted independently of its insertion and removal counters: the
/// grains found inside the slot by position, and the mass the schedule injects, c Q t rho_s
/// (paid to the nearest grain each interval), must account for the counted in-slot and outflow.
void check_balance_by_position(const Case& c, const CountedRun& run, double t_end) {
  const auto& last = run.r.samples.back();
  const double L = c.slot.length, H = c.slot.height, W = c.slot.aperture, rho = c.proppant.density;
  long inside = 0;
  double mass_inside = 0;
  for (std::size_t i = 0; i < run.last.x.size(); ++i) {
    const Vec3& x = run.last.x[i];
    const double r = run.last.radius[i];
    // centre within the slot: x in [0, L], the faces and the floor/roof within a radius overlap
    if (x.x() >= 0 && x.x() <= L && x.y() > 0.5 * r && x.y() < W - 0.5 * r && x.z() > 0.5 * r && x.z() < H - 0.5 * r) {
      ++inside;
      mass_inside += rho * std::numbers::pi / 6 * std::pow(2 * r, 3);
    }
  }
  INFO("grains by position " << inside << " of " << run.last.x.size() << " in the frame; counters: inserted "
                             << last.inserted << ", in slot " << last.grains_in_slot << ", out " << last.flowed_out);
  CHECK(static_cast<long>(run.last.x.size()) == inside);      // every grain of the frame is inside the slot
  CHECK(inside == last.inserted - last.flowed_out);            // removal counted once per grain gone
  CHECK(mass_inside == Approx(last.slot_mass).epsilon(1e-12)); // the in-slot mass is the grains' mass
  REQUIRE(run.r.deferred_insertions == 0);
  const auto& st = c.schedule.front();
  const double injected = st.concentration * st.rate * t_end * rho;
  const double grain = rho * std::numbers::pi / 6 * std::pow(c.proppant.diameter(), 3);
  INFO("schedule injects " << injected << " kg; in slot " << mass_inside << " + out " << last.out_mass);
  CHECK(std::abs(injected - mass_inside - last.out_mass) < grain);
}

} // namespace

TEST_CASE("cfd: Gidaspow drag pulls the grain toward the fluid and is continuous in the blended form",
          "[cfd][drag]") {
  using cfd::DragForm;
  // beta / eps_s > 0 for any slip: F = V (beta/eps_s)(v_f - v_p) points from the grain to the fluid velocity.
  for (double e : {0.4, 0.79, 0.81, 0.999})
    for (double slip : {0.0, 1e-3, 0.1, 2.0})
      CHECK(cfd::drag_beta_over_solid(e, slip, 1.4e-3, 1000, 1e-3, DragForm::gidaspow) > 0);
  // The seed's form jumps at eps_f = 0.8; the blended one does not.
  auto b = [](double e, DragForm f) { return cfd::drag_beta_over_solid(e, 0.05, 1.4e-3, 1000, 1e-3, f); };
  const double jump = b(0.8 + 1e-9, DragForm::gidaspow) / b(0.8, DragForm::gidaspow);
  CHECK(std::abs(jump - 1) > 0.05);
  CHECK(b(0.8 + 1e-9, DragForm::gidaspow_blended) == Approx(b(0.8, DragForm::gidaspow_blended)).epsilon(1e-6));
  // Lone grain: V beta/eps_s |dv| = C_D (pi d^2 / 8) rho |dv|^2 with Schiller-Naumann (Eq. 26).
  const double d = 1.4e-3, slip = 0.1, Re = 1000 * d * slip / 1e-3;
  const double cd = 24 / Re * (1 + 0.15 * std::pow(Re, 0.687));
  const double f = std::numbers::pi / 6 * d * d * d * cfd::drag_beta_over_solid(1.0, slip, d, 1000, 1e-3, DragForm::gidaspow) * slip;
  CHECK(f == Approx(cd * std::numbers::pi * d * d / 8 * 1000 * slip * slip).epsilon(1e-12));
}

TEST_CASE("cfd: one grain settling in still fluid reaches the drag law's terminal velocity within 3 %",
          "[cfd][settling]") {
  const double d = 1.4e-3, rho_s = 3223, rho_f = 1000, mu = 1e-3, g = 9.81;
  const double vt = closures::terminal_velocity(d, rho_s, rho_f, mu, g, closures::DragCurve::schiller_naumann);
  for (auto form : {cfd::DragForm::gidaspow, cfd::DragForm::gidaspow_blended}) {
    // Fluid at rest in large cells (eps_f = 1 - 1e-6): one-way, the fluid is not stepped.
    cfd::SlotFlow flow(box(3.0, 3.0, 0.1, 3, 3));
    flow.set_fluid_fraction(std::vector<double>(9, 1.0));
    cfd::CouplingSettings cs;
    cs.drag = form;
    cs.two_way = false;
    dem::System s = grains(1e-4); // no contacts: the step only has to resolve the drag relaxation (~0.05 s)
    s.mutable_settings().skin = 0.05; // one grain: no list to keep fresh
    s.add_particle(Vec3(1.5, 0.05, 2.5), Vec3::Zero(), 0.5 * d, 0);
    flow.set_fluid_fraction(cfd::fluid_fraction_field(s.particles(), flow, cs));
    for (int k = 0; k < 2000; ++k) { // 1 s: about 20 relaxation times
      cfd::exchange(s.mutable_particles(), flow, cs, s.settings().gravity);
      s.run(5);
    }
    const double v = -s.particles().v[0].z();
    INFO("terminal velocity: drag law " << vt << " m/s, DEM grain " << v << " m/s");
    CHECK(v == Approx(vt).epsilon(0.03));
    CHECK(std::abs(s.particles().v[0].x()) < 1e-9);
  }
}

TEST_CASE("cfd: the empty slot matches the laminar Hele-Shaw-Brinkman profile and the friction laws",
          "[cfd][friction]") {
  SECTION("laminar: u(z) = A (1 - cosh(k (z - H/2)) / cosh(k H / 2)), k = sqrt(12) / W") {
    const double L = 0.1, H = 0.02, W = 6e-3, U = 0.01;
    cfd::SlotFlow f(box(L, H, W, 25, 40));
    f.set_inlet(std::vector<double>(40, U));
    for (int n = 0; n < 3000; ++n) f.step(5e-3); // 15 s: five friction times W^2 / (12 nu)
    const double kap = std::sqrt(12.0) / W, m = kap * H / 2;
    const double A = U / (1 - std::tanh(m) / m);
    const int i = 20; // x = 0.08 m, developed
    double err = 0;
    for (int j = 0; j < f.nz(); ++j) {
      const double z = (j + 0.5) * f.dz();
      const double ua = A * (1 - std::cosh(kap * (z - H / 2)) / std::cosh(m));
      err = std::max(err, std::abs(f.u(i, j) - ua) / A);
    }
    INFO("largest deviation from the analytic profile: " << 100 * err << " % of the centre velocity");
    CHECK(err < 0.02);
    // dp/dx = -rho 12 nu A / W^2 (the core is a Hele-Shaw flow)
    CHECK(pressure_gradient(f, 12, 22) == Approx(-1000 * 12 * 1e-6 * A / (W * W)).epsilon(0.02));
  }
  SECTION("turbulent, free slip in-plane: dp/dx = -f rho U^2 / (2 D_h), f of Prandtl and Colebrook") {
    // Fully turbulent (Re_Dh = 12000, D_h = 2 W) between smooth faces and faces of relative
    // roughness k_s / D_h = 0.01. The reference is computed here, independently of the Churchill
    // (1977) fit the solver uses: Prandtl's universal law for smooth walls, 1/sqrt(f) =
    // 2 log10(Re sqrt(f)) - 0.8 (Nikuradse's data within ~1 %), and Colebrook (1939),
    // 1/sqrt(f) = -2 log10(eps / 3.7 + 2.51 / (Re sqrt(f))); Churchill's fit is within 0.2 % and
    // 2 % of them there.
    const double L = 0.1, H = 0.02, W = 6e-3, U = 1.0, Re = U * 2 * W / 1e-6;
    auto colebrook = [&](double eps) {
      double f = 0.03;
      for (int k = 0; k < 60; ++k) {
        const double r = eps > 0 ? -2 * std::log10(eps / 3.7 + 2.51 / (Re * std::sqrt(f)))
                                 : 2 * std::log10(Re * std::sqrt(f)) - 0.8;
        f = 1 / (r * r);
      }
      return f;
    };
    for (double eps : {0.0, 0.01}) {
      CAPTURE(eps);
      auto s = box(L, H, W, 25, 8, cfd::Turbulence::k_epsilon);
      s.no_slip_top_bottom = false;
      s.face_roughness = eps * 2 * W;
      cfd::SlotFlow f(s);
      f.set_inlet(std::vector<double>(8, U));
      for (int n = 0; n < 1000; ++n) f.step(5e-4);
      const double fd = colebrook(eps);
      const double measured = -pressure_gradient(f, 8, 20) * 2 * 2 * W / (1000 * U * U);
      INFO("Darcy friction factor from the pressure drop " << measured << ", Prandtl / Colebrook " << fd);
      CHECK(measured == Approx(fd).epsilon(eps > 0 ? 0.04 : 0.02));
      CHECK(f.outlet_flux() == Approx(U * H * W).epsilon(1e-9));
    }
  }
}

TEST_CASE("cfd: the projection makes div(eps v) = -d(eps)/dt to round-off, with moving grains", "[cfd][projection]") {
  cfd::SlotFlow f(box(0.1, 0.03, 6e-3, 20, 6, cfd::Turbulence::k_epsilon));
  f.set_inlet(std::vector<double>(6, 0.2));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.4, 1.0), S(-2e4, 2e4);
  for (int n = 0; n < 50; ++n) {
    std::vector<double> eps(120);
    for (auto& e : eps) e = U(rng);
    f.set_fluid_fraction(eps);
    for (auto& v : f.source_u()) v = S(rng);
    for (auto& v : f.source_w()) v = S(rng);
    f.step(5e-4);
    CHECK(f.continuity_residual() < 1e-10);
  }
  // Steady fraction: the outflow equals the inflow.
  f.set_fluid_fraction(std::vector<double>(120, 0.7));
  f.step(5e-4);
  f.step(5e-4);
  CHECK(f.outlet_flux() == Approx(f.inlet_flux()).epsilon(1e-9));
}

TEST_CASE("cfd: the pressure drop through a fixed packed bed matches Ergun within 5 %", "[cfd][ergun]") {
  const double L = 0.1, H = 0.02, W = 6e-3, d = 1e-3, U = 0.02;
  auto s = box(L, H, W, 40, 8);
  s.face_friction = false;     // the bed alone resists
  s.no_slip_top_bottom = false; // plug flow
  cfd::SlotFlow f(s);
  // A simple cubic lattice of touching grains over x in [0.03, 0.07] m, the whole height and
  // aperture: eps_s = pi / 6.
  dem::System g = grains(1e-5);
  for (double x = 0.03 + d / 2; x < 0.07; x += d)
    for (double y = d / 2; y < W; y += d)
      for (double z = d / 2; z < H; z += d) g.add_particle(Vec3(x, y, z), Vec3::Zero(), d / 2, 0);
  cfd::CouplingSettings cs;
  cs.smoothing_passes = 2;
  f.set_inlet(std::vector<double>(8, U));
  const auto eps = cfd::fluid_fraction_field(g.particles(), f, cs);
  f.set_fluid_fraction(eps);
  for (int n = 0; n < 400; ++n) {
    cfd::exchange(g.mutable_particles(), f, cs, Vec3::Zero());
    f.step(5e-4);
  }
  // Interior of the bed: columns 16..24 (x = 0.04 .. 0.0625 m).
  double ef = 0;
  for (int i = 16; i <= 24; ++i)
    for (int j = 0; j < 8; ++j) ef += f.fluid_fraction(i, j) / (9 * 8);
  const double es = 1 - ef, mu = 1e-3, rho = 1000;
  const double ergun = 150 * mu * U * es * es / (ef * ef * ef * d * d) + 1.75 * rho * U * U * es / (ef * ef * ef * d);
  INFO("bed fluid fraction " << ef << " (lattice " << 1 - std::numbers::pi / 6 << "), Ergun " << ergun << " Pa/m");
  CHECK(ef == Approx(1 - std::numbers::pi / 6).epsilon(0.02));
  CHECK(-pressure_gradient(f, 16, 24) == Approx(ergun).epsilon(0.05));
}

TEST_CASE("cfd: a step's x-momentum terms add up to its change on every face, and a fixed bed's pore fluid "
          "trades its pressure for drag", "[cfd][budget]") {
  // A packed bed in the lower half of a slot with face friction and no-slip walls: every term of
  // the x-momentum equation is at work somewhere.
  const double L = 0.1, H = 0.02, W = 6e-3, d = 1e-3, U = 0.1;
  cfd::SlotFlow f(box(L, H, W, 40, 8));
  dem::System g = grains(1e-5);
  for (double x = 0.03 + d / 2; x < 0.07; x += d)
    for (double y = d / 2; y < W; y += d)
      for (double z = d / 2; z < H / 2; z += d) g.add_particle(Vec3(x, y, z), Vec3::Zero(), d / 2, 0);
  cfd::CouplingSettings cs;
  f.set_inlet(std::vector<double>(8, U));
  const auto bed = cfd::fluid_fraction_field(g.particles(), f, cs);
  const int nx = f.nx(), nz = f.nz();
  auto face = [nx](int i, int j) { return static_cast<std::size_t>(j * (nx + 1) + i); };
  // One step of dt, checked on every face when `check`; returns its number of sub-steps.
  auto step_and_check = [&](double dt, bool check, bool eps_fixed) {
    std::vector<double> u0(static_cast<std::size_t>((nx + 1) * nz));
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i <= nx; ++i) u0[face(i, j)] = f.u(i, j);
    const int sub = f.step(dt);
    if (!check) return sub;
    const auto& t = f.last_x_momentum();
    double worst = 0, scale = 0;
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i <= nx; ++i) {
        const auto k = face(i, j);
        const double sum = t.advection[k] + t.diffusion[k] + t.drag[k] + t.friction[k] + t.pressure[k];
        if (i == 0 || i == nx) { // no momentum equation on the inlet and outlet faces
          CHECK(sum == 0.0);
          CHECK(t.change[k] == 0.0);
          continue;
        }
        for (double v : {t.advection[k], t.diffusion[k], t.drag[k], t.friction[k], t.pressure[k]})
          scale = std::max(scale, std::abs(v));
        worst = std::max(worst, std::abs(t.change[k] - sum));
        // the change itself, from the velocities before and after (with eps fixed over the step)
        const double eps_face = 0.5 * (f.fluid_fraction(i - 1, j) + f.fluid_fraction(i, j));
        if (eps_fixed) worst = std::max(worst, std::abs(t.change[k] - eps_face * (f.u(i, j) - u0[k])));
        // and the pressure's share is -dt eps grad p' / rho with the step's p' (its sub-steps' mean)
        const double grad = (f.pressure(i, j) - f.pressure(i - 1, j)) / f.dx();
        worst = std::max(worst, std::abs(t.pressure[k] + dt * eps_face * grad / 1000.0));
        // the faces' friction, Hele-Shaw's 12 nu / W^2 here, on the predictor's (eps u)*, which is
        // the new eps u less the pressure's share (one sub-step)
        if (sub == 1)
          worst = std::max(worst, std::abs(t.friction[k] + dt * 12e-6 / (W * W) * (eps_face * f.u(i, j) - t.pressure[k])));
      }
    INFO("step of " << dt << " s in " << sub << " sub-steps: largest |change - sum of the terms| " << worst
                    << " against terms up to " << scale);
    CHECK(worst <= 1e-12 * scale);
    return sub;
  };
  for (int n = 0; n < 600; ++n) {
    if (n <= 100) { // the bed faded in over 0.05 s: at once it would displace its volume in one step
      std::vector<double> eps(bed.size());
      for (std::size_t c = 0; c < eps.size(); ++c) eps[c] = 1 - n / 100.0 * (1 - bed[c]);
      f.set_fluid_fraction(eps);
    }
    cfd::exchange(g.mutable_particles(), f, cs, Vec3::Zero());
    step_and_check(5e-4, n % 100 == 0 || n == 599, n > 100);
  }
  // Steady: inside the bed (columns 16-24, rows 1-2, away from its ends and its top) the pressure
  // the pore fluid takes goes to the grains' drag (the faces' laminar friction on the slow pore
  // flow takes a fraction of a per cent), as in Ergun's balance eps grad p = beta u.
  const auto& t = f.last_x_momentum();
  double pressure = 0, drag = 0;
  for (int i = 16; i <= 24; ++i)
    for (int j = 1; j <= 2; ++j) pressure += t.pressure[face(i, j)], drag += t.drag[face(i, j)];
  INFO("pressure " << pressure << ", drag " << drag << " (m/s of eps u in the last step)");
  CHECK(pressure > 0);
  CHECK(-drag == Approx(pressure).epsilon(0.05));
  // A step ten times as long is sub-cycled: the same closure, with the sub-steps' mean pressure.
  cfd::exchange(g.mutable_particles(), f, cs, Vec3::Zero());
  CHECK(step_and_check(5e-3, true, true) >= 2);
}

TEST_CASE("cfd: the drag on the grains is minus the drag on the fluid", "[cfd][exchange]") {
  // Rows of 5 mm (coarser than the grains) and of 0.5 mm (finer: the sphere-slice weights).
  const int nz = GENERATE(6, 60);
  const auto weights = GENERATE(cfd::GrainWeights::bilinear, cfd::GrainWeights::sphere_slices);
  cfd::SlotFlow f(box(0.1, 0.03, 6e-3, 20, nz, cfd::Turbulence::k_epsilon));
  f.set_inlet(std::vector<double>(static_cast<std::size_t>(nz), 0.3));
  for (int n = 0; n < 20; ++n) f.step(5e-4); // a developing, non-uniform flow
  dem::System g = grains(1e-5);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> X(-0.005, 0.105), Z(-0.002, 0.032), V(-0.5, 0.5);
  for (int k = 0; k < 3000; ++k) // also outside the grid: the stencils clamp, the balance holds
    g.add_particle(Vec3(X(rng), 0.003, Z(rng)), Vec3(V(rng), V(rng), V(rng)), 0.7e-3, 0);
  cfd::CouplingSettings cs;
  cs.weights = weights;
  for (auto form : {cfd::DragForm::gidaspow, cfd::DragForm::gidaspow_blended}) {
    cs.drag = form;
    f.set_fluid_fraction(cfd::fluid_fraction_field(g.particles(), f, cs));
    const auto tot = cfd::exchange(g.mutable_particles(), f, cs, Vec3(0, 0, -9.81));
    double sx = 0, sz = 0;
    for (double v : f.source_u()) sx += v * f.cell_volume();
    for (double v : f.source_w()) sz += v * f.cell_volume();
    const double scale = std::abs(tot.drag_on_grains.x()) + std::abs(tot.drag_on_grains.z());
    REQUIRE(scale > 0);
    CHECK(std::abs(sx + tot.drag_on_grains.x()) < 1e-12 * scale);
    CHECK(std::abs(sz + tot.drag_on_grains.z()) < 1e-12 * scale);
  }
}

TEST_CASE("cfd: a sphere's slab volumes are the cap formula's and sum to the sphere", "[cfd][slices]") {
  const double r = 0.7e-3, zc = 0.01, V = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  CHECK(cfd::sphere_slab_volume(zc, r, zc - 1, zc + 1) == Approx(V).epsilon(1e-14));
  CHECK(cfd::sphere_slab_volume(zc, r, zc, zc + 1) == Approx(V / 2).epsilon(1e-14));
  for (double h : {0.1 * r, 0.5 * r, 1.3 * r}) // a cap of height h: pi h^2 (3 r - h) / 3
    CHECK(cfd::sphere_slab_volume(zc, r, zc + r - h, zc + 2 * r) ==
          Approx(std::numbers::pi * h * h * (3 * r - h) / 3).epsilon(1e-12));
  CHECK(cfd::sphere_slab_volume(zc, r, zc + r, zc + 2 * r) == 0.0);
  CHECK(cfd::sphere_slab_volume(zc, r, zc + 0.2 * r, zc - 0.2 * r) == 0.0); // empty slab
}

TEST_CASE("cfd: sphere-slice weights give a lattice's solid fraction per row, where bilinear ones stripe it",
          "[cfd][slices]") {
  // A simple cubic lattice of grains d = 1.5 mm touching, over rows of d / 3 = 0.5 mm and columns
  // of 2 d: each grain layer covers three rows, and the sphere's slabs put 28/108, 52/108 and
  // 28/108 of its volume in them, so the rows hold (pi/2)(28, 52, 28)/108 exactly (the lattice's
  // plane average; the mean is pi/6).
  const double d = 1.5e-3, L = 0.024, W = 6e-3, H = 30 * d / 3;
  cfd::SlotFlow f(box(L, H, W, 8, 30));
  dem::System g = grains(1e-5);
  for (double x = d / 2; x < L; x += d)
    for (double y = d / 2; y < W; y += d)
      for (double z = d / 2; z < H; z += d) g.add_particle(Vec3(x, y, z), Vec3::Zero(), d / 2, 0);
  cfd::CouplingSettings cs;
  cs.smoothing_passes = 0;
  cs.max_solid_fraction = 0.9; // the middle rows hold 0.756
  cs.weights = cfd::GrainWeights::sphere_slices;
  const auto eps = cfd::fluid_fraction_field(g.particles(), f, cs);
  const double unit = std::numbers::pi / 2 / 108;
  for (int j = 0; j < 30; ++j) {
    const double want = (j % 3 == 1 ? 52 : 28) * unit;
    for (int i = 1; i < 7; ++i) { // columns away from the ends (the x weights reflect no volume in)
      INFO("row " << j << " column " << i);
      CHECK(1 - eps[f.cell(i, j)] == Approx(want).epsilon(1e-10));
    }
  }
  // The point weights put each layer's volume in its middle row alone (the centres sit on it).
  cs.weights = cfd::GrainWeights::bilinear;
  const auto eb = cfd::fluid_fraction_field(g.particles(), f, cs);
  CHECK(1 - eb[f.cell(3, 15)] < 1e-12);
  CHECK(1 - eb[f.cell(3, 16)] == Approx(0.9)); // pi/2 of solid, capped
}

TEST_CASE("cfd: sphere-slice weights put each face row's exact share on interior faces only", "[cfd][slices]") {
  // Rows of 0.5 mm, columns of 5 mm. x faces own the rows [j dz, (j+1) dz] (as the cells), z faces
  // the dual rows [(j - 1/2) dz, (j + 1/2) dz]; the end rows reach past the grid, so a grain that
  // pokes out of the floor leaves its lower part on the first row (x faces) or on the first
  // interior z face (j = 1). The x weights are the bilinear stencil's.
  const cfd::SlotFlow f(box(0.1, 0.03, 6e-3, 20, 60));
  const double dz = f.dz(), dx = f.dx(), r = 0.7e-3, V = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (const double z : {0.01012, 0.0003, 0.0298}) {
    const double x = 0.0437;
    for (const auto grid : {cfd::Grid::x_faces, cfd::Grid::z_faces, cfd::Grid::cells}) {
      const bool dual = grid == cfd::Grid::z_faces;
      const auto st = cfd::grain_stencil(f, grid, x, z, r, cfd::GrainWeights::sphere_slices);
      const double fi = grid == cfd::Grid::x_faces ? x / dx : x / dx - 0.5;
      const int i0 = static_cast<int>(fi);
      const double tx = fi - i0;
      const int j_first = dual ? 1 : 0, j_last = f.nz() - 1;
      double sum = 0;
      for (int a = 0; a < st.n; ++a) {
        INFO("z " << z << " grid " << static_cast<int>(grid) << " entry " << a);
        const int j = st.j[a];
        REQUIRE(j >= j_first);
        REQUIRE(j <= j_last);
        REQUIRE((st.i[a] == i0 || st.i[a] == i0 + 1));
        if (grid == cfd::Grid::x_faces) CHECK((st.i[a] >= 1 && st.i[a] <= f.nx() - 1)); // not the inlet or outlet face
        const double lo = j == j_first ? -inf : (j - (dual ? 0.5 : 0.0)) * dz;
        const double hi = j == j_last ? inf : (j + 1 - (dual ? 0.5 : 0.0)) * dz;
        const double want = (st.i[a] == i0 ? 1 - tx : tx) * cfd::sphere_slab_volume(z, r, lo, hi) / V;
        CHECK(st.weight[a] == Approx(want).margin(1e-15));
        sum += st.weight[a];
      }
      CHECK(sum == Approx(1).epsilon(1e-13));
    }
  }
}

TEST_CASE("cfd: sphere-slice weights keep the grains' volume, and a stream's velocity, exactly", "[cfd][slices]") {
  auto st = box(0.1, 0.03, 6e-3, 20, 60);
  st.face_friction = false;
  st.no_slip_top_bottom = false;
  cfd::SlotFlow f(st);
  const double U = 0.2;
  f.set_inlet(std::vector<double>(60, U));
  for (int n = 0; n < 10; ++n) f.step(5e-4); // plug flow: u = U on every face
  dem::System g = grains(1e-5);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> X(0.0, 0.1), Z(-0.0005, 0.0305), R(0.5e-3, 0.9e-3);
  double volume = 0;
  for (int k = 0; k < 400; ++k) { // some poking out of the floor or the top: their part goes to the end row
    const double r = R(rng);
    g.add_particle(Vec3(X(rng), 0.003, Z(rng)), Vec3::Zero(), r, 0);
    volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  cfd::CouplingSettings cs;
  cs.weights = cfd::GrainWeights::sphere_slices;
  cs.two_way = false;
  const auto eps = cfd::fluid_fraction_field(g.particles(), f, cs);
  double held = 0;
  for (double e : eps) held += (1 - e) * f.cell_volume();
  CHECK(held == Approx(volume).epsilon(1e-12));
  // Each grain's fluid velocity is the weighted mean of u = U: its weights sum to one.
  for (std::size_t k = 0; k < g.particles().size(); ++k) {
    const auto st_u = cfd::grain_stencil(f, cfd::Grid::x_faces, g.particles().x[k].x(), g.particles().x[k].z(),
                                         g.particles().radius[k], cs.weights);
    const auto st_w = cfd::grain_stencil(f, cfd::Grid::z_faces, g.particles().x[k].x(), g.particles().x[k].z(),
                                         g.particles().radius[k], cs.weights);
    double su = 0, sw = 0, uf = 0;
    for (int a = 0; a < st_u.n; ++a) su += st_u.weight[a], uf += st_u.weight[a] * f.u(st_u.i[a], st_u.j[a]);
    for (int a = 0; a < st_w.n; ++a) sw += st_w.weight[a];
    CHECK(su == Approx(1).epsilon(1e-13));
    CHECK(sw == Approx(1).epsilon(1e-13));
    CHECK(uf == Approx(U).epsilon(1e-9));
  }
  // A grain spanning more rows than the stencil holds is refused, not truncated.
  CHECK_THROWS_AS(cfd::grain_stencil(f, cfd::Grid::cells, 0.05, 0.015, 0.02, cs.weights), std::invalid_argument);
}

TEST_CASE("cfd: a grain at rest in a uniform stream feels Eq. 24 with the corrected sign", "[cfd][exchange]") {
  // Uniform plug flow U along x through empty cells; the grain's force is the drag toward +x
  // (seed Eq. 24 as printed would push it upstream) plus buoyancy, nothing else.
  auto st = box(0.1, 0.03, 6e-3, 20, 6);
  st.face_friction = false;
  st.no_slip_top_bottom = false;
  cfd::SlotFlow f(st);
  const double U = 0.2, d = 1.4e-3, mu = 1e-3, rho = 1000;
  f.set_inlet(std::vector<double>(6, U));
  for (int n = 0; n < 10; ++n) f.step(5e-4); // past the start-up pressure pulse of the first step
  dem::System g = grains(1e-5);
  g.add_particle(Vec3(0.05, 0.003, 0.015), Vec3::Zero(), d / 2, 0);
  cfd::CouplingSettings cs;
  f.set_fluid_fraction(cfd::fluid_fraction_field(g.particles(), f, cs));
  const double eps = f.fluid_fraction_at(0.05, 0.015);
  REQUIRE(eps > 0.99);
  cfd::exchange(g.mutable_particles(), f, cs, Vec3(0, 0, -9.81));
  const Vec3 F = g.particles().f_ext[0];
  // Wen & Yu at eps_f: F = V (3/4) C_D rho U^2 / d eps^-1.65, C_D = 24/(eps Re)(1 + 0.15 (eps Re)^0.687)
  const double V = std::numbers::pi / 6 * d * d * d, Re = rho * d * U / mu;
  const double cd = 24 / (eps * Re) * (1 + 0.15 * std::pow(eps * Re, 0.687));
  CHECK(F.x() == Approx(V * 0.75 * cd * rho * U * U / d * std::pow(eps, -1.65)).epsilon(1e-9));
  CHECK(F.z() == Approx(V * rho * 9.81).epsilon(1e-9)); // buoyancy; the plug flow has no pressure gradient in z
  CHECK(F.y() == 0.0);
}

TEST_CASE("cfd: k-epsilon stays finite in still fluid, and the inlet seeds it once", "[cfd][turbulence]") {
  cfd::SlotFlow f(box(0.1, 0.03, 6e-3, 20, 6, cfd::Turbulence::k_epsilon));
  for (int n = 0; n < 20; ++n) f.step(5e-4); // no inflow at all: zero speed everywhere
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 20; ++i) {
      CHECK(std::isfinite(f.tke(i, j)));
      CHECK(std::isfinite(f.eddy_viscosity(i, j)));
      CHECK(f.u(i, j) == 0.0);
    }
  f.set_inlet(std::vector<double>(6, 0.3));
  for (int n = 0; n < 200; ++n) f.step(5e-4);
  const double k_before = f.tke(10, 3);
  f.set_inlet(std::vector<double>(6, 0.3)); // a later call (every coupling step) must not reset k
  CHECK(f.tke(10, 3) == k_before);
  // Turbulent slot flow (Re_Dh = 3600): the faces produce k; nu_t is positive and bounded.
  CHECK(f.eddy_viscosity(10, 3) > 0);
  CHECK(f.eddy_viscosity(10, 3) <= 1e3 * 1e-6);
}

TEST_CASE("cfd: a horizontal-well slot takes its flow through the perforation rows only", "[cfd][slot]") {
  // the mean inlet: its fluid is (1 - c) Q in every step (the balanced one: a test below)
  const Case c = slot_case("[cfd]\ninlet_fluid = \"mean\"\n",
                           "well = \"horizontal\"\nperforation_size = \"6 mm\"\nperforation_height = \"15 mm\"\n",
                           "0.2 s");
  const auto run = run_and_count(c, "horizontal");
  const auto& r = run.r;
  const auto& last = r.samples.back();
  const auto& st = c.schedule.front();
  // fluid through the inlet: (1 - c) Q, Q = 0.3 m/s x 6 mm x 6 mm
  CHECK(last.inlet_flux == Approx((1 - st.concentration) * 0.3 * 36e-6).epsilon(1e-9));
  check_balance_by_position(c, run, 0.2);
  CHECK(last.leaked == 0);
  CHECK(last.inserted_mass == Approx(st.concentration * st.rate * 0.2 * c.proppant.density).epsilon(0.03));
}

TEST_CASE("cfd: a two-perforation slot takes each share of the flow through its own rows", "[cfd][slot][perforations]") {
  // Holes of 6 mm at 7 and 22 mm, a quarter and three quarters of the rate: the mean inlet's fluid
  // flux is the whole (1 - c) Q, Q = 0.3 m/s x their 72 mm^2, and the grains enter in proportion.
  const Case c = slot_case("[cfd]\ninlet_fluid = \"mean\"\n[[perforation]]\nheight = \"7 mm\"\nshare = 0.25\n"
                           "[[perforation]]\nheight = \"22 mm\"\nshare = 0.75\n",
                           "well = \"horizontal\"\nperforation_size = \"6 mm\"\n", "0.2 s");
  REQUIRE(c.slot.perforations.size() == 2);
  const auto run = run_and_count(c, "two-perforations");
  const auto& last = run.r.samples.back();
  const auto& st = c.schedule.front();
  CHECK(st.rate == Approx(0.3 * 72e-6).epsilon(1e-12));
  CHECK(last.inlet_flux == Approx((1 - st.concentration) * st.rate).epsilon(1e-9));
  check_balance_by_position(c, run, 0.2);
  CHECK(last.leaked == 0);
  CHECK(last.inserted_mass == Approx(st.concentration * st.rate * 0.2 * c.proppant.density).epsilon(0.03));
  // The grains come in through both holes in proportion: 0.03 s in (about 50 grains, none has yet
  // fallen more than 7 mm), a quarter of them lie below the gap between the holes (4-10 and 19-25 mm).
  const Case early = slot_case("[[perforation]]\nheight = \"7 mm\"\nshare = 0.25\n"
                               "[[perforation]]\nheight = \"22 mm\"\nshare = 0.75\n",
                               "well = \"horizontal\"\nperforation_size = \"6 mm\"\n", "0.03 s");
  const auto e = run_and_count(early, "two-perforations-early");
  std::size_t low = 0;
  for (const Vec3& x : e.last.x) low += x.z() < 14.5e-3;
  const double n = static_cast<double>(e.last.x.size()), share_low = static_cast<double>(low) / n;
  INFO(low << " of " << n << " grains below 14.5 mm");
  REQUIRE(n > 30);
  CHECK(share_low > 0.25 - 3 * std::sqrt(0.25 * 0.75 / n)); // binomial: 3 standard deviations
  CHECK(share_low < 0.25 + 3 * std::sqrt(0.25 * 0.75 / n));
}

TEST_CASE("cfd: [[perforation]] tables need a [slot]", "[cfd][perforations]") {
  std::ifstream in(std::string(PROPDUNE_SOURCE_DIR) + "/examples/dem/calibration-plexiglass.toml");
  std::stringstream text;
  text << in.rdbuf();
  REQUIRE(text.str().find("[slot]") == std::string::npos);
  CHECK_THROWS_WITH(io::read_case_string(text.str() + "\n[[perforation]]\nheight = \"1 cm\"\n", "no-slot.toml",
                                         io::CaseUse::dem),
                    Catch::Contains("perforation") && Catch::Contains("need a [slot]"));
}

TEST_CASE("cfd: the grain flux of a bed moving at u is phi u h, split at the surface + band", "[cfd][slot][flux]") {
  // A simple cubic lattice of grains of diameter d, 4 layers deep over [0, L) x [0, W), moving
  // at u_b, and two loose grains moving at u_s: one inside the band above the surface, one above it.
  const double d = 1e-3, W = 6 * d, L = 8 * d, H = 20 * d, bin = 2 * d, layer = d, packing = 0.6;
  const double u_b = 0.05, u_s = 0.7, band = 3 * d;
  dem::System g = grains(1e-5);
  for (double x = d / 2; x < L; x += d)
    for (double y = d / 2; y < W; y += d)
      for (double z = d / 2; z < 4 * d; z += d) g.add_particle(Vec3(x, y, z), Vec3(u_b, 0, 0), d / 2, 0);
  g.add_particle(Vec3(0.5 * d, 0.5 * W, 4 * d + 2 * d), Vec3(u_s, 0, 0), d / 2, 0);  // bin 0, in the band
  g.add_particle(Vec3(2.5 * d, 0.5 * W, 4 * d + 4 * d), Vec3(u_s, 0, 0), d / 2, 0);  // bin 1, above it
  g.add_particle(Vec3(L + d, 0.5 * W, 2 * d), Vec3(u_s, 0, 0), d / 2, 0);            // past the end: not counted
  const auto bed = cfd::bed_columns(g.particles(), L, H, W, bin, layer, packing);
  REQUIRE(bed.surface.size() == 4);
  const double phi = std::numbers::pi / 6, v = std::numbers::pi * d * d * d / 6;
  for (std::size_t b = 0; b < 4; ++b) {
    CHECK(bed.surface[b] == Approx(4 * d).epsilon(1e-12));
    CHECK(bed.height[b] == Approx(4 * d * phi / packing).epsilon(1e-12)); // min(phi / phi_b, 1) per layer
  }
  CHECK(bed.height == cfd::bed_profile(g.particles(), L, H, W, bin, layer, packing));
  const auto q = cfd::grain_flux_profile(g.particles(), L, W, bin, bed.surface, band);
  const double q_bed = phi * u_b * 4 * d, q_one = v * u_s / (bin * W);
  CHECK(q.grains[0] == Approx(q_bed + q_one).epsilon(1e-12));
  CHECK(q.bed_layer[0] == Approx(q_bed + q_one).epsilon(1e-12));
  CHECK(q.grains[1] == Approx(q_bed + q_one).epsilon(1e-12));
  CHECK(q.bed_layer[1] == Approx(q_bed).epsilon(1e-12));
  CHECK(q.grains[3] == Approx(q_bed).epsilon(1e-12));
  // the surface must be bed_columns' (one height per bin)
  CHECK_THROWS_AS(cfd::grain_flux_profile(g.particles(), L, W, bin, std::vector<double>(5, 4 * d), band),
                  std::invalid_argument);
}

TEST_CASE("cfd: a bed_profiles.csv that is not the run's, as the run wrote it, is refused", "[cfd][slot][resume]") {
  // A 4 mm slot in 2 mm bins (centres 1 and 3 mm), 50 mm high; samples at 0 and 0.1 s.
  const propdune::testing::ScratchDir scratch("bed-profiles");
  const auto file = scratch.path / "bed_profiles.csv";
  const std::vector<double> bins = cfd::profile_bin_centres(0.004, 0.002);
  REQUIRE(bins == std::vector<double>{0.001, 0.003});
  const std::vector<double> cut = cfd::profile_bin_centres(0.005, 0.002); // the last bin cut at 5 mm
  REQUIRE(cut.size() == 3);
  CHECK(cut[2] == Approx(0.0045).epsilon(1e-12));
  auto read = [&](const std::string& text, int samples) {
    { std::ofstream(file) << text; }
    cfd::SlotRunResult r;
    for (int k = 0; k < samples; ++k) r.samples.push_back({});
    r.samples.back().t = samples > 1 ? 0.1 : 0.0;
    return cfd::read_bed_profiles(file, bins, 0.05, r) ? r : cfd::SlotRunResult{};
  };
  const std::string head = "t_s,x_m,h_m\n", t0 = "0,0.001,0\n0,0.003,0\n";
  const std::string good = head + t0 + "0.1,0.001,0.002\n0.1,0.003,0.001\n";
  const auto r = read(good, 2);
  REQUIRE(r.profiles.size() == 2);
  CHECK(r.x == bins);
  CHECK(r.profiles[1] == std::vector<double>{0.002, 0.001});
  CHECK(read(good.substr(0, good.size() - 1), 2).profiles.empty());            // cut short: no last newline
  CHECK(read(good.substr(0, good.size() - 3), 2).profiles.empty());            // cut inside a number (0.001 read 0.0)
  CHECK(read("t_s,x_m,h\n" + t0, 1).profiles.empty());                        // another header
  CHECK(read(head + "0,0.001,nan\n0,0.003,0\n", 1).profiles.empty());        // not finite
  CHECK(read(head + "0,0.001,0 7\n0,0.003,0\n", 1).profiles.empty());        // text after h
  CHECK(read(head + "0,0.001;0\n0,0.003,0\n", 1).profiles.empty());          // not a comma
  CHECK(read(head + "0,0.001,-0.001\n0,0.003,0\n", 1).profiles.empty());     // a bank below the floor
  CHECK(read(head + "0,0.001,0.06\n0,0.003,0\n", 1).profiles.empty());       // above the slot top
  CHECK(read(head + "0,0.001,0\n", 1).profiles.empty());                      // one sample, a bin short
  CHECK(read(head + "0,0.003,0\n0,0.001,0\n", 1).profiles.empty());          // the bins out of order
  CHECK(read(head + "0,0.001,0\n0,0.0031,0\n", 1).profiles.empty());         // other bins (another case)
  CHECK(read(head + "0,0.001,0\n0,0.003,0\n0,0.005,0\n", 1).profiles.empty()); // a bin too many
  CHECK(read(head + t0 + "0.1,0.001,0\n", 2).profiles.empty());               // a later time a bin short
  CHECK(read(head + t0 + "0.1,0.001,0\n0.1,0.003,0\n0.2,0.001,0\n0.2,0.003,0\n", 2).profiles.empty()); // a time too many
  CHECK(read(head + t0 + "0.2,0.001,0\n0.2,0.003,0\n", 2).profiles.empty()); // not the samples' time
  CHECK(read(good, 3).profiles.empty());                                      // a sample without a profile
  CHECK(read(head, 1).profiles.empty());                                      // no rows at all
}

TEST_CASE("cfd: a short slot run builds a growing bank, closes the mass balance and leaks nothing",
          "[cfd][slot]") {
  const Case c = slot_case("");
  const auto run = run_and_count(c, "vertical");
  const auto& r = run.r;
  REQUIRE(r.samples.size() == 7); // t = 0, 0.1, ..., 0.6 s
  const auto& last = r.samples.back();
  INFO("grains inserted " << last.inserted << ", in slot " << last.grains_in_slot << ", out " << last.flowed_out);
  CHECK(last.inserted > 1500); // a few thousand grains
  CHECK(last.flowed_out > 0);  // the outflow term of the balance is exercised
  // Mass balance, counted independently of the run's counters: the grains by position and the
  // schedule's injected mass.
  check_balance_by_position(c, run, 0.6);
  CHECK(last.leaked == 0);
  // The injected mass follows the rate the concentration implies (to a grain per interval).
  const auto& st = c.schedule.front();
  const double expected = st.concentration * st.rate * 0.6 * c.proppant.density;
  CHECK(last.inserted_mass == Approx(expected).epsilon(0.01));
  // The bank grows and stays below the roof; its downstream end is inside the slot.
  const double h2 = r.samples[2].metrics.crest_height, h4 = r.samples[4].metrics.crest_height;
  CHECK(h2 > 0);
  CHECK(h4 > h2);
  CHECK(last.metrics.crest_height > h4);
  CHECK(last.metrics.crest_height < c.slot.height);
  // Nothing passed the floor, roof or faces (leaked == 0 above); the fluid kept its continuity.
  CHECK(r.max_continuity_residual < 1e-10);
  // Placed mass from the profile is the bed only: at most what is in the slot.
  CHECK(last.metrics.placed_mass < last.slot_mass);
  CHECK(last.metrics.placed_mass > 0.5 * last.slot_mass);
  // The mixture is incompressible: through every section the fluid's and the grains' volume
  // fluxes add up to the slurry's rate Q / W (the grains' mean over a bin, the fluid's at the
  // nearest face: within 1 %; 0.8 % measured on the seed's slot), downstream of the inlet box
  // (3 largest diameters) where grains are placed. The bed layer carries some.
  const double inlet_box = 3 * c.proppant.sizes.largest_diameter();
  REQUIRE(r.fluxes.size() == 6); // one row per output interval
  const double q_slurry = st.rate / c.slot.aperture;
  double worst = 0, bed_max = 0;
  const double bin = r.x[1] - r.x[0];
  for (const auto& row : r.fluxes) {
    REQUIRE(row.grains.size() == r.x.size());
    CHECK(row.t_end - row.t_start == Approx(0.1).epsilon(1e-9));
    for (std::size_t b = 0; b < r.x.size(); ++b) {
      if (r.x[b] - 0.5 * bin < inlet_box) continue; // grains are placed there: not a section's flux
      worst = std::max(worst, std::abs((row.fluid[b] + row.grains[b]) / q_slurry - 1));
      bed_max = std::max(bed_max, row.bed_layer[b]);
    }
  }
  INFO("worst |(fluid + grain flux) / (Q / W) - 1| = " << worst);
  CHECK(worst < 0.01);
  CHECK(bed_max > 0);
  // The top row's time-mean pressure: its slope over the bins past the bank, where the channel is
  // the open slot, is the faces' friction on the mean flow there, rho lambda_w(U) U (the law of
  // slot_flow.hpp; the in-plane walls and the grains add a little), to 15 %.
  const auto& last_row = r.fluxes[2];
  const auto& h = r.profiles[3];
  double sx = 0, sp = 0, sxx = 0, sxp = 0, u_sum = 0;
  int n = 0;
  for (std::size_t b = 0; b < r.x.size(); ++b) {
    if (r.x[b] < 0.06 || r.x[b] > 0.095 || h[b] > 0.1 * c.slot.height) continue;
    sx += r.x[b], sp += last_row.top_pressure[b], sxx += r.x[b] * r.x[b], sxp += r.x[b] * last_row.top_pressure[b];
    u_sum += last_row.fluid[b] / (c.slot.height - h[b]);
    ++n;
  }
  REQUIRE(n >= 5);
  const double slope = (n * sxp - sx * sp) / (n * sxx - sx * sx), U = u_sum / n;
  const double rho = c.fluid.density, nu = c.fluid.viscosity / rho;
  const double faces = rho * cfd::face_friction_rate(U, c.slot.aperture, nu, 0.0, false) * U;
  INFO("-dp'/dx " << -slope << " Pa/m over " << n << " bins, faces' friction at U = " << U << " m/s: " << faces);
  CHECK(-slope == Approx(faces).epsilon(0.15));
  CHECK(std::abs(last_row.top_pressure.back()) < 0.2 * std::abs(last_row.top_pressure.front())); // p' = 0 at the outlet
  // The last frame's interval means of the fluid's cells (the interval of fluxes[5]), on the
  // fluid's grid: 40 x 12 cells of 2.5 mm here (the default cell size, H / 12).
  const auto& m = run.means;
  const int nx = 40, nz = 12;
  const double dz = c.slot.height / nz;
  REQUIRE(m.fraction.size() == static_cast<std::size_t>(nx * nz));
  REQUIRE(m.velocity.size() == 3 * m.fraction.size());
  REQUIRE(m.pressure.size() == m.fraction.size());
  REQUIRE(m.drag.size() == 3 * m.fraction.size());
  const auto& row5 = r.fluxes[5];
  for (std::size_t b = 0; b < r.x.size(); ++b) {
    const int i = static_cast<int>(r.x[b] / (c.slot.length / nx));
    // the top row's mean p' at the bin's centre, as grain_flux.csv's mean of the same interval
    // (the two columns about the centre, linear in x)
    const double xi = r.x[b] / (c.slot.length / nx) - 0.5;
    const int i0 = std::clamp(static_cast<int>(std::floor(xi)), 0, nx - 2);
    const double s = std::clamp(xi - i0, 0.0, 1.0);
    const auto top = static_cast<std::size_t>((nz - 1) * nx);
    CHECK(row5.top_pressure[b] == Approx((1 - s) * m.pressure[top + i0] + s * m.pressure[top + i0 + 1]).epsilon(1e-9));
    // past the bank the column's mean interstitial velocity carries the bin's mean fluid flux
    // (the face nearest the centre against the column's centres: 2 %)
    if (r.x[b] < 0.06 || r.x[b] > 0.095 || r.profiles.back()[b] > 0.1 * c.slot.height) continue;
    double q = 0;
    for (int j = 0; j < nz; ++j) {
      const auto k = static_cast<std::size_t>(j * nx + i);
      q += m.fraction[k] * m.velocity[3 * k] * dz;
    }
    CHECK(q == Approx(row5.fluid[b]).epsilon(0.02));
  }
  // The drag of the fluid on the grains: none in a cell no grain reached over the interval, and
  // over the slot it pushes the grains downstream and holds the settling ones up.
  double drag_x = 0, drag_z = 0;
  for (std::size_t k = 0; k < m.fraction.size(); ++k) {
    if (m.fraction[k] == 1.0) CHECK(m.drag[3 * k] == 0.0);
    drag_x += m.drag[3 * k], drag_z += m.drag[3 * k + 2];
  }
  CHECK(drag_x > 0);
  CHECK(drag_z > 0);
}

TEST_CASE("cfd: a balanced inlet keeps the grains placed at the inlet from jolting the slot's fluid",
          "[cfd][slot][inlet]") {
  // Placing a grain of volume V in the inlet box in one coupling step dt displaces V of fluid. With
  // the mean inlet the fluid inflow stays (1 - c) Q, so in that step the whole slot's fluid leaves
  // by V / dt more than the mean c Q (and by c Q less in a step that places none): at half the
  // helper's concentration a step places a grain about every other step (c Q dt = 0.7 grain), each
  // 5 % of Q here. With the balanced inlet the inflow is Q less V / dt: the slurry's volume rate is
  // Q in every step, and the outlet's fluid flux with it (no grain leaves by 0.3 s).
  auto outlet_deviation = [](const std::string& mode, const std::string& well = "well = \"vertical\"\n",
                             const std::string& holes = "") {
    Case c = slot_case("[cfd]\nend_time = \"0.3 s\"\ninlet_fluid = \"" + mode + "\"\n" + holes, well);
    c.schedule.front().concentration *= 0.5;
    c.numerics.output_interval = 0.01; // 30 samples: steps that place a grain and steps that do not
    const auto r = cfd::run_slot(c, {});
    REQUIRE(r.samples.back().flowed_out == 0);
    double dev = 0;
    for (std::size_t f = 1; f < r.samples.size(); ++f)
      dev = std::max(dev, std::abs(r.samples[f].outlet_flux / c.schedule.front().rate - 1));
    return dev;
  };
  const double mean = outlet_deviation("mean"), balanced = outlet_deviation("balanced");
  INFO("outlet fluid flux off Q by up to " << mean << " (mean inlet) and " << balanced << " (balanced)");
  CHECK(mean > 0.03);
  CHECK(balanced < 1e-9);
  // Two perforations: each step's grains go into one hole's box, whose fluid gives way to them.
  const std::string well = "well = \"horizontal\"\nperforation_size = \"6 mm\"\n",
                    holes = "[[perforation]]\nheight = \"7 mm\"\nshare = 0.25\n"
                            "[[perforation]]\nheight = \"22 mm\"\nshare = 0.75\n";
  CHECK(outlet_deviation("balanced", well, holes) < 1e-9);
}

TEST_CASE("cfd: the balanced inlet gives way where the grains went, then in turn, and carries what it owes",
          "[cfd][inlet]") {
  const double Q = 9e-5, dt = 5e-4, Qdt = Q * dt; // the seed slot's rate and coupling step
  const std::vector<double> shares{0.25, 0.75};
  SECTION("the inlet that took the grains gives way alone while its share covers them") {
    const auto b = cfd::balanced_inlet(shares, Q, 1, 0.1 * Qdt, 0, dt);
    CHECK(b.fluid_rate[0] == Approx(0.25 * Q).epsilon(1e-14));
    CHECK(b.fluid_rate[1] == Approx(0.65 * Q).epsilon(1e-14));
    CHECK(b.owed == 0);
  }
  SECTION("beyond its share the next inlet gives the rest, wrapping past the last") {
    const auto b = cfd::balanced_inlet(shares, Q, 0, 0.4 * Qdt, 0, dt); // box 0 holds 0.25 Q dt
    CHECK(b.fluid_rate[0] == 0);
    CHECK(b.fluid_rate[1] == Approx(0.6 * Q).epsilon(1e-14));
    const auto w = cfd::balanced_inlet(shares, Q, 1, 0.9 * Qdt, 0, dt); // box 1 first, then box 0
    CHECK(w.fluid_rate[1] == 0);
    CHECK(w.fluid_rate[0] == Approx(0.1 * Q).epsilon(1e-12));
  }
  SECTION("a step that places more than Q dt owes the rest, and the next steps pay it") {
    const auto a = cfd::balanced_inlet(shares, Q, 1, 1.5 * Qdt, 0, dt);
    CHECK(a.fluid_rate[0] == 0);
    CHECK(a.fluid_rate[1] == 0);
    CHECK(a.owed == Approx(0.5 * Qdt).epsilon(1e-12));
    const auto b = cfd::balanced_inlet(shares, Q, 1, 0, a.owed, dt); // nothing placed: the debt alone
    CHECK(b.fluid_rate[0] == Approx(0.25 * Q).epsilon(1e-12));
    CHECK(b.fluid_rate[1] == Approx(0.25 * Q).epsilon(1e-12));
    CHECK(b.owed == 0);
  }
  SECTION("over many steps the fluid held back is the grains placed, less what is still owed") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (const auto& sh : {std::vector<double>{1.0}, shares, std::vector<double>{0.2, 0.3, 0.5}}) {
      double owed = 0, placed = 0, held = 0;
      for (int step = 0; step < 2000; ++step) {
        // mostly steps placing a grain or none; now and then a deferred debt paid at once
        const double v = u(rng) < 0.02 ? 3.0 * Qdt * u(rng) : (u(rng) < 0.5 ? 0.7 * Qdt : 0.0);
        const auto k = std::min(sh.size() - 1, static_cast<std::size_t>(u(rng) * static_cast<double>(sh.size())));
        const auto b = cfd::balanced_inlet(sh, Q, k, v, owed, dt);
        for (std::size_t j = 0; j < sh.size(); ++j) {
          CHECK(b.fluid_rate[j] >= 0);
          CHECK(b.fluid_rate[j] <= sh[j] * Q * (1 + 1e-15));
          held += (sh[j] * Q - b.fluid_rate[j]) * dt;
        }
        CHECK(b.owed >= 0);
        placed += v;
        owed = b.owed;
      }
      CHECK(held + owed == Approx(placed).epsilon(1e-12));
      CHECK(placed > 500 * Qdt); // the loop did place grains
    }
  }
}

TEST_CASE("cfd: a killed slot run resumes from its checkpoint and ends as the uninterrupted run", "[cfd][slot]") {
  Case c = slot_case("[cfd]\nend_time = \"0.3 s\"\n");
  c.dem.vtk = true; // the frames' interval means are carried too
  const propdune::testing::ScratchDir scratch("slot-resume");
  const auto& dir = scratch.path;
  cfd::SlotRunOptions a;
  a.out_dir = dir / "a";
  const auto ra = cfd::run_slot(c, a);
  cfd::SlotRunOptions b;
  b.out_dir = dir / "b";
  b.checkpoint_interval = 0.15; // inside an output interval: the flux sums are carried half-way
  b.progress = [](double t, double, const std::string&) {
    if (t > 0.2) throw std::runtime_error("killed");
  };
  CHECK_THROWS_WITH(cfd::run_slot(c, b), "killed");
  REQUIRE(std::filesystem::exists(dir / "b" / "checkpoint.bin"));
  double first_t = -1; // the resumed run's first step ends past the checkpoint's 0.15 s
  b.progress = [&first_t](double t, double, const std::string&) {
    if (first_t < 0) first_t = t;
  };
  b.resume = true;
  const auto rb = cfd::run_slot(c, b);
  CHECK(first_t > 0.15);
  CHECK(first_t < 0.151);
  REQUIRE(rb.samples.size() == ra.samples.size());
  CHECK(rb.samples.back().inserted == ra.samples.back().inserted);
  CHECK(rb.samples.back().flowed_out == ra.samples.back().flowed_out);
  CHECK(rb.profiles.back() == ra.profiles.back()); // bit for bit
  CHECK(rb.samples.back().slot_mass == ra.samples.back().slot_mass);
  REQUIRE(rb.fluxes.size() == ra.fluxes.size());
  for (std::size_t q = 0; q < ra.fluxes.size(); ++q) { // bit for bit
    CHECK(rb.fluxes[q].grains == ra.fluxes[q].grains);
    CHECK(rb.fluxes[q].bed_layer == ra.fluxes[q].bed_layer);
    CHECK(rb.fluxes[q].fluid == ra.fluxes[q].fluid);
    CHECK(rb.fluxes[q].top_pressure == ra.fluxes[q].top_pressure);
  }
  for (std::size_t f = 1; f < ra.samples.size(); ++f) { // bit for bit, the interval of the checkpoint (0.1-0.2 s) included
    const auto frame = fmt::format("slot_{:05d}_fluid.vti", f);
    const MeanFields ma = read_mean_fields(dir / "a" / "vtk" / frame), mb = read_mean_fields(dir / "b" / "vtk" / frame);
    CHECK(mb.velocity == ma.velocity);
    CHECK(mb.pressure == ma.pressure);
    CHECK(mb.fraction == ma.fraction);
    CHECK(mb.drag == ma.drag);
    for (const char* term : {"change", "advection", "diffusion", "drag", "friction", "pressure"}) {
      const std::string name = std::string("mean_x_momentum_") + term;
      CHECK(read_vtk_array(dir / "b" / "vtk" / frame, name) == read_vtk_array(dir / "a" / "vtk" / frame, name));
    }
  }
  CHECK_FALSE(std::filesystem::exists(dir / "b" / "checkpoint.bin")); // finished: nothing to resume
}

TEST_CASE("cfd: bad slot-run input names the key, the value and the allowed range", "[cfd][input]") {
  const std::string m = [] {
    try {
      slot_case("[cfd]\ncell_size = \"0.02 m\"\n");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  CHECK(m.find("cell_size") != std::string::npos);
  CHECK(m.find("0.01") != std::string::npos); // the largest allowed: H / 3
  auto message = [](const std::string& cfd) {
    try {
      slot_case(cfd);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string tall = message("[cfd]\ncell_height = \"0.02 m\"\n");
  CHECK(tall.find("cell_height") != std::string::npos);
  CHECK(tall.find("0.01") != std::string::npos); // H / 3 of the 3 cm slot
  // Rows finer than a grain / 20 would overflow a sphere's stencil.
  const std::string thin = message("[cfd]\ncell_height = \"0.05 mm\"\ngrain_weights = \"sphere-slices\"\n");
  CHECK(thin.find("cell_height") != std::string::npos);
  CHECK(thin.find("sphere-slices") != std::string::npos);
  CHECK(message("[cfd]\ncell_height = \"0.05 mm\"\n").empty()); // bilinear: allowed (with a warning)
  // With the rows given, a column may be taller than H / 3, not longer than L / 3.
  CHECK(message("[cfd]\ncell_size = \"0.02 m\"\ncell_height = \"2.5 mm\"\n").empty());
  const std::string long_cols = message("[cfd]\ncell_size = \"0.04 m\"\ncell_height = \"2.5 mm\"\n");
  CHECK(long_cols.find("cell_size") != std::string::npos);
  CHECK(long_cols.find("slot length") != std::string::npos);

  CHECK(message("[cfd]\ngrain_weights = \"slices\"\n").find("grain_weights") != std::string::npos);
}
