// The periodic bedload cell (see include/propdune/calib/bedload.hpp for the model and what is
// measured; docs/design.md section 6).
#include "propdune/calib/bedload.hpp"
#include "propdune/calib/bedload_json.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>

#include <fmt/format.h>

#include "propdune/cfd/column_coupling.hpp"
#include "propdune/cfd/column_flow.hpp"
#include "propdune/core/error.hpp"
#include "propdune/dem/insertion.hpp"
#include "propdune/io/files.hpp"
#include "recorder.hpp"

namespace propdune::calib {

using dem::Vec3;
using nlohmann::json;
using namespace detail;

namespace {

// The floor layer: one grain deep, its centres within 5 % of the largest diameter of the floor
// (a little height jitter adds to the roughness).
constexpr double floor_layer_height = 1.05;
// The rained-in bed is looser than the settled one (random sequential addition jams near 0.38,
// insertion.hpp): its box is this many settled depths tall; the lid comes down over it.
constexpr double loose_depth_factor = 3.0;
constexpr double lid_travel_fraction = 0.5; // of settle_time: the lid reaches the slot top by then
constexpr double margin = 0.002;            // m: the DEM domain around the cell (y, z)
// Threads pay only above this many grains (measured on 2 cores: docs/results.md section 2).
constexpr std::size_t threads_from_grains = 2000;
// The bed's own solid fraction is the mean between one grain above the floor layer and two below
// the settled top; the surface is where the mean fraction falls to half of it.
constexpr double surface_fraction = 0.5;
constexpr double layer_low = 0.05, layer_high = 0.95; // flux quantiles of the transport layer
constexpr double cessation_skip = 0.2;                // first fifth of a cessation step not averaged

/// Time sums over the fluid cells and faces, for the profiles and the bed surface.
struct ProfileSums {
  std::vector<double> phi, u, flux; // per cell: solid fraction, fluid velocity, phi v_x of the grains
  std::vector<double> force;        // per cell: the fluid's x force on the mobile grains per volume, N/m^3
  std::vector<double> shear;        // per face: the fluid's shear stress
  double samples = 0;
  void reset(std::size_t cells) {
    phi.assign(cells, 0.0);
    u.assign(cells, 0.0);
    flux.assign(cells, 0.0);
    force.assign(cells, 0.0);
    shear.assign(cells + 1, 0.0);
    samples = 0;
  }
  void save(dem::CheckpointWriter& w) const {
    w.vec(phi);
    w.vec(u);
    w.vec(flux);
    w.vec(force);
    w.vec(shear);
    w.pod(samples);
  }
  void load(dem::CheckpointReader& r, std::size_t cells) {
    r.vec(phi);
    r.vec(u);
    r.vec(flux);
    r.vec(force);
    r.vec(shear);
    samples = r.pod<double>();
    if (phi.size() != cells || u.size() != cells || flux.size() != cells || force.size() != cells ||
        shear.size() != cells + 1 ||
        !(samples >= 0))
      r.fail("its profile sums do not match the fluid column");
  }
};

/// Running sums of the scalar series of an averaging window.
struct WindowSums {
  std::vector<double> flux;          // q_s at each coupling step, m^2/s
  double flow_rate = 0, pressure_gradient = 0, drag = 0; // sums
  void reset() { *this = {}; }
  void save(dem::CheckpointWriter& w) const {
    w.vec(flux);
    w.pod(flow_rate);
    w.pod(pressure_gradient);
    w.pod(drag);
  }
  void load(dem::CheckpointReader& r) {
    r.vec(flux);
    flow_rate = r.pod<double>();
    pressure_gradient = r.pod<double>();
    drag = r.pod<double>();
  }
  double n() const { return static_cast<double>(flux.size()); }
};

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t k = from; k < to; ++k) s += v[k];
  return to > from ? s / static_cast<double>(to - from) : 0.0;
}

/// Mean and standard error from `batches` contiguous batch means (the series' correlation time
/// must be shorter than a batch: a standard assumption, reported with the drift check).
std::pair<double, double> batch_mean(const std::vector<double>& v, int batches) {
  const std::size_t n = v.size(), b = static_cast<std::size_t>(batches);
  if (n < b || b < 2) return {mean(v, 0, n), 0.0};
  std::vector<double> m(b);
  for (std::size_t k = 0; k < b; ++k) m[k] = mean(v, k * n / b, (k + 1) * n / b);
  const double mu = mean(m, 0, b);
  double var = 0;
  for (double x : m) var += (x - mu) * (x - mu);
  var /= static_cast<double>(b - 1);
  return {mu, std::sqrt(var / static_cast<double>(b))};
}

/// Bed surface z_b (m): scanning down from the top, the first height where the mean solid
/// fraction reaches surface_fraction of the bed's own, linearly interpolated between cell centres.
double bed_surface(const std::vector<double>& phi, double dz, double bed_low, double bed_high) {
  const auto n = phi.size();
  double sum = 0, cnt = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double z = (static_cast<double>(k) + 0.5) * dz;
    if (z >= bed_low && z <= bed_high) sum += phi[k], cnt += 1;
  }
  const double packed = cnt >= 2 ? sum / cnt : *std::max_element(phi.begin(), phi.end());
  const double level = surface_fraction * packed;
  for (std::size_t k = n; k-- > 0;) {
    if (phi[k] < level) continue;
    if (k + 1 == n) return static_cast<double>(n) * dz;
    const double z0 = (static_cast<double>(k) + 0.5) * dz;
    return z0 + dz * (phi[k] - level) / (phi[k] - phi[k + 1]);
  }
  return 0.0;
}

/// The fluid's shear stress at height z from the face values (linear between faces).
double shear_at(const std::vector<double>& face_shear, double dz, double z) {
  const double f = std::clamp(z / dz, 0.0, static_cast<double>(face_shear.size() - 1));
  const auto k = std::min(static_cast<std::size_t>(f), face_shear.size() - 2);
  const double a = f - static_cast<double>(k);
  return (1 - a) * face_shear[k] + a * face_shear[k + 1];
}

/// The total shear stress at height z (Pa): the fluid's own plus the x force the fluid gives the
/// grains above z per plan area (drag and pressure gradient), which they pass on to the bed below
/// (and in part to the faces): the stress the bed takes from the flow, the one the Shields number of
/// the bedload literature is made of (Durán et al. 2012).
double total_shear_at(const std::vector<double>& face_shear, const std::vector<double>& force, double dz, double z) {
  double above = 0;
  for (std::size_t k = 0; k < force.size(); ++k) {
    const double lo = static_cast<double>(k) * dz, hi = lo + dz;
    above += force[k] * std::clamp(hi - std::max(lo, z), 0.0, dz);
  }
  return shear_at(face_shear, dz, z) + above;
}

/// Heights below which the fractions `lo` and `hi` of the (positive) flux travel.
std::pair<double, double> flux_quantiles(const std::vector<double>& flux, double dz, double lo, double hi) {
  std::vector<double> cum(flux.size() + 1, 0.0);
  for (std::size_t k = 0; k < flux.size(); ++k) cum[k + 1] = cum[k] + std::max(flux[k], 0.0) * dz;
  const double total = cum.back();
  if (!(total > 0)) return {0.0, 0.0};
  auto at = [&](double q) {
    const double target = q * total;
    for (std::size_t k = 0; k < flux.size(); ++k)
      if (cum[k + 1] >= target) {
        const double piece = cum[k + 1] - cum[k];
        return (static_cast<double>(k) + (piece > 0 ? (target - cum[k]) / piece : 0.0)) * dz;
      }
    return static_cast<double>(flux.size()) * dz;
  };
  return {at(lo), at(hi)};
}


} // namespace

double bedload_floor_top(const Case& c) { return floor_layer_height * c.proppant.sizes.largest_diameter(); }

BedloadResult run_bedload(const Case& c, const ExperimentOptions& opt) {
  const auto wall_start = std::chrono::steady_clock::now();
  const BedloadCell& b = c.bedload;
  if (!(c.slot.aperture > 0))
    throw InputError(fmt::format("{}: dem bedload needs the slot's aperture: give [slot] aperture (the cell lies "
                                 "between the two fracture faces)", printable(c.source_file)));
  if (b.drive == "flow-rate" && !(b.flow_rate > 0))
    throw InputError(fmt::format("{}: bedload.flow_rate = {} m^2/s: drive = flow-rate needs a flow rate > 0 (give "
                                 "bedload.flow_rate, or [slot] height for its default)",
                                 printable(c.source_file), b.flow_rate));
  if (b.drive == "pressure-gradient" && !(b.pressure_gradient > 0))
    throw InputError(fmt::format("{}: bedload.pressure_gradient = {} Pa/m: drive = pressure-gradient needs it > 0",
                                 printable(c.source_file), b.pressure_gradient));
  const double W = c.slot.aperture, L = b.length;
  const double d = c.proppant.diameter();            // the ROM's diameter (Sauter mean)
  const double d_max = c.proppant.sizes.largest_diameter();
  const double rho_f = c.fluid.density, rho_s = c.proppant.density, R = rho_s / rho_f - 1;
  const double g = c.numerics.gravity;
  const double z_floor = bedload_floor_top(c);
  const double H = z_floor + b.bed_depth + b.gap;
  const double r_min = smallest_radius(c);

  dem::EngineSetup e = dem::engine_setup(c, r_min);
  e.settings.periodic_x_length = L;
  e.settings.domain_lo = Vec3(0, -margin, -margin);
  e.settings.domain_hi = Vec3(L, W + margin, H + margin);
  dem::System s = e.make_system();
  s.add_wall(dem::plane_wall("floor", Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0)));
  s.add_wall(dem::plane_wall("front face", Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0)));
  s.add_wall(dem::plane_wall("rear face", Vec3(0, W, 0), Vec3(0, -1, 0), Vec3(1, 0, 0)));
  // The slot top: a lid that comes down from above the loose fill to z = H while the bed settles.
  const double loose_top = z_floor + loose_depth_factor * b.bed_depth;
  dem::Wall lid = dem::plane_wall("slot top", Vec3(0, 0, std::max(loose_top, H)), Vec3(0, 0, -1), Vec3(1, 0, 0));
  lid.move_end = lid_travel_fraction * b.settle_time;
  lid.velocity = Vec3(0, 0, -(std::max(loose_top, H) - H) / lid.move_end);
  s.add_wall(lid);
  s.mutable_settings().domain_hi.z() = std::max(loose_top, H) + margin;

  // The floor: a random monolayer of glued grains (fixed group), then the mobile bed rained in.
  dem::SizeSampler sampler(c.proppant.sizes, static_cast<std::uint64_t>(c.dem.seed));
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.dem.seed) + 1);
  const int floor_group = s.add_group(dem::Group{0.0, true});
  dem::FillTarget floor_target;
  floor_target.density = rho_s;
  floor_target.count = static_cast<std::size_t>(2 * L * W / (d_max * d_max)); // more than fit: the fill jams
  floor_target.max_attempts = 2000;
  const auto floor = dem::random_fill(dem::Box{Vec3(0, 0, 0), Vec3(L, W, z_floor)}, {}, sampler, rng, floor_target);
  for (const auto& sp : floor.spheres) s.add_particle(sp.x, Vec3::Zero(), 0.5 * sp.diameter, 0, floor_group);
  const dem::Box bed_box{Vec3(0, 0, z_floor), Vec3(L, W, loose_top)};
  dem::FillTarget bed_target;
  bed_target.density = rho_s;
  bed_target.mass = dem::column_mass_for_height(bed_box, b.bed_depth, c.proppant.packing_fraction, rho_s);
  const auto bed = dem::random_fill(bed_box, floor.spheres, sampler, rng, bed_target);
  if (!bed.report.target_met())
    throw InputError(fmt::format("bedload: the mobile bed does not fit its loose box ({}); lower bedload.bed_depth",
                                 bed.report.message));
  for (const auto& sp : bed.spheres) s.add_particle(sp.x, Vec3::Zero(), 0.5 * sp.diameter, 0);
  if (c.dem.threads == 0 && s.particles().size() < threads_from_grains) s.mutable_settings().threads = e.derived.threads = 1;

  // The fluid column over the whole height and its coupling to the grains.
  cfd::ColumnFlowSettings fs;
  fs.height = H;
  fs.cells = std::max(8, static_cast<int>(std::ceil(b.cells_per_diameter * H / d)));
  fs.aperture = W;
  fs.density = rho_f;
  fs.viscosity = c.fluid.viscosity;
  fs.face_roughness = c.slot.wall_roughness;
  cfd::ColumnFlow flow(fs);
  cfd::ColumnCouplingSettings cs; // Gidaspow drag, the cap of a cell's solid fraction by default
  cs.plan_area = L * W;
  cfd::ColumnCoupling coupling(cs);
  const auto cells = static_cast<std::size_t>(flow.cells());
  const double dz = flow.dz();

  // The coupling interval is a whole number of DEM steps, so the fluid and the grains keep one clock.
  const long substeps = std::max(1L, std::lround(b.coupling_interval / s.settings().dt));
  const double dt_c = static_cast<double>(substeps) * s.settings().dt;
  const double t_drive = b.settle_time, t_avg = b.settle_time + b.spin_up, t_steady = t_avg + b.duration;
  const double t_end_max = t_steady + (b.cessation ? b.cessation_max_steps * b.cessation_step : 0.0);
  const double drive0 = b.drive == "flow-rate" ? b.flow_rate : b.pressure_gradient;
  const auto kind = b.drive == "flow-rate" ? cfd::ColumnDrive::Kind::flow_rate : cfd::ColumnDrive::Kind::pressure_gradient;
  const double flux_scale = std::sqrt(R * g * d * d * d); // sqrt(R g d^3), m^2/s
  const double bed_low = z_floor + d, bed_high = z_floor + b.bed_depth - 2 * d;

  Recorder rec(opt, c, "bedload",
               {"t_s", "phase", "drive", "flow_rate_m2_s", "pressure_gradient_Pa_m", "flux_m2_s", "drag_shear_Pa",
                "max_speed_m_s", "grains"});
  const double dt_out = interval_or(c.dem.output_interval, t_steady / default_outputs_per_run);
  const double dt_ck = interval_or(c.dem.checkpoint_interval, t_steady / default_checkpoints_per_run);

  // State carried by checkpoints: the fluid profile, the sums of the window under way, the
  // steady window's sums once it has closed, the cessation steps so far.
  ProfileSums prof, steady_prof;
  prof.reset(cells);
  steady_prof.reset(cells);
  WindowSums win, steady_win;
  std::vector<CessationStep> steps_done;
  std::uint8_t stopped = 0;
  OutputClock clock;
  if (auto st = rec.resume(s, clock, dt_out, dt_ck)) {
    std::vector<double> u;
    st->vec(u);
    if (u.size() != cells) st->fail("its fluid profile does not match the fluid column");
    flow.set_velocity(std::move(u));
    prof.load(*st, cells);
    steady_prof.load(*st, cells);
    win.load(*st);
    steady_win.load(*st);
    std::vector<double> flat;
    st->vec(flat);
    if (flat.size() % 4 != 0) st->fail("its cessation steps are damaged");
    for (std::size_t k = 0; k < flat.size(); k += 4) steps_done.push_back({flat[k], flat[k + 1], flat[k + 2], flat[k + 3]});
    stopped = st->pod<std::uint8_t>();
    state_end(*st);
  }
  auto state = [&] {
    dem::CheckpointWriter w;
    w.vec(flow.velocity());
    prof.save(w);
    steady_prof.save(w);
    win.save(w);
    steady_win.save(w);
    std::vector<double> flat;
    for (const auto& k : steps_done) flat.insert(flat.end(), {k.drive, k.shields, k.flux, k.flux_star});
    w.vec(flat);
    w.pod(stopped);
    return w;
  };

  // Phase at time t: 0 settle, 1 spin-up, 2 averaging, 3 + k cessation step k.
  auto phase_at = [&](double t) -> int {
    if (t < t_drive) return 0;
    if (t < t_avg) return 1;
    if (t < t_steady) return 2;
    return 3 + static_cast<int>((t - t_steady) / b.cessation_step);
  };
  auto drive_at = [&](int ph) {
    if (ph == 0) return 0.0;
    if (ph < 3) return drive0;
    return drive0 * std::pow(b.cessation_factor, ph - 2);
  };
  auto averaged = [&](double t, int ph) {
    if (ph == 2) return true;
    if (ph < 3) return false;
    return t - t_steady - (ph - 3) * b.cessation_step >= cessation_skip * b.cessation_step;
  };
  const double grain_cell_volume = L * W * dz;
  auto mobile_flux = [&] {
    const auto& p = s.particles();
    double q = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.group[i] != floor_group) q += dem::sphere_volume(2 * p.radius[i]) * p.v[i].x();
    return q / (L * W);
  };
  auto add_sample = [&](double drag) {
    const auto& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.group[i] == floor_group) continue;
      const auto sl = flow.sphere_slices(p.x[i].z(), p.radius[i]);
      const double w = 1.0 / dem::sphere_volume(2 * p.radius[i]);
      for (std::size_t j = 0; j < sl.volume.size(); ++j) {
        const auto k = static_cast<std::size_t>(sl.first) + j;
        prof.flux[k] += sl.volume[j] * p.v[i].x() / grain_cell_volume;
        prof.force[k] += sl.volume[j] * w * p.f_ext[i].x() / grain_cell_volume; // drag + pressure gradient
      }
    }
    for (std::size_t k = 0; k < cells; ++k) {
      prof.phi[k] += flow.solid_fraction()[k];
      prof.u[k] += flow.velocity()[k];
    }
    for (std::size_t f = 0; f <= cells; ++f) prof.shear[f] += flow.shear_stress(static_cast<int>(f));
    prof.samples += 1;
    win.flux.push_back(mobile_flux());
    win.flow_rate += flow.flow_rate();
    win.pressure_gradient += flow.pressure_gradient();
    win.drag += drag / (L * W);
  };
  auto mean_of = [](const ProfileSums& ps) {
    ProfileSums m = ps;
    const double n = std::max(ps.samples, 1.0);
    for (auto* v : {&m.phi, &m.u, &m.flux, &m.force, &m.shear})
      for (double& x : *v) x /= n;
    return m;
  };
  auto shields_of = [&](const ProfileSums& mean_prof) {
    const double zb = bed_surface(mean_prof.phi, dz, bed_low, bed_high);
    return total_shear_at(mean_prof.shear, mean_prof.force, dz, zb) / ((rho_s - rho_f) * g * d);
  };
  const auto phase_name = [](int ph) {
    if (ph == 0) return std::string("settle");
    if (ph == 1) return std::string("spin-up");
    if (ph == 2) return std::string("averaging");
    return fmt::format("cessation step {}", ph - 2);
  };
  const double half_dt = 0.5 * s.settings().dt;
  auto finished = [&] {
    if (stopped) return true;
    if (s.time() < t_steady - half_dt) return false;
    return !b.cessation || steps_done.size() >= static_cast<std::size_t>(b.cessation_max_steps);
  };

  while (!finished()) {
    const int ph = phase_at(s.time() + half_dt);
    // One coupling step: the grains into the fluid, the fluid's step, its forces on the grains,
    // the DEM sub-steps under them.
    coupling.grains_to_fluid(s.particles(), flow);
    flow.step(dt_c, {kind, drive_at(ph)});
    const double drag = coupling.fluid_to_grains(s.mutable_particles(), flow, s.settings().gravity);
    s.run(substeps);
    if (averaged(s.time() - 0.5 * dt_c, ph)) add_sample(drag);
    // A window closes when the next coupling step lies in the next phase.
    const int ph_next = phase_at(s.time() + half_dt);
    if (ph_next != ph && ph >= 2) {
      if (ph == 2) {
        steady_prof = prof;
        steady_win = win;
      } else {
        const double q = mean(win.flux, 0, win.flux.size());
        steps_done.push_back({drive_at(ph), shields_of(mean_of(prof)), q, q / flux_scale});
        if (q / flux_scale < b.cessation_flux) stopped = 1;
      }
      prof.reset(cells);
      win.reset();
    }
    if (s.time() >= clock.next_out - half_dt) {
      const dem::RestState rs = s.rest_state();
      rec.row({s.time(), static_cast<double>(ph), drive_at(ph), flow.flow_rate(), flow.pressure_gradient(), mobile_flux(),
               drag / (L * W), rs.max_speed, static_cast<double>(s.particles().size())});
      rec.frame(s, c.dem.vtk);
      clock.next_out += dt_out;
      rec.progress(s.time(), b.cessation ? t_end_max : t_steady, phase_name(ph));
    }
    rec.checkpoint_if_due(s, clock, dt_ck, state);
  }
  rec.flush();

  // The steady window's results.
  BedloadResult res;
  res.length = L;
  res.aperture = W;
  res.height = H;
  res.grain_diameter = d;
  res.density_ratio = rho_s / rho_f;
  const double n = std::max(steady_win.n(), 1.0);
  res.flow_rate = steady_win.flow_rate / n;
  res.pressure_gradient = steady_win.pressure_gradient / n;
  res.total_drag_shear = steady_win.drag / n;
  const ProfileSums m = mean_of(steady_prof);
  res.bed_surface = bed_surface(m.phi, dz, bed_low, bed_high);
  res.gap = H - res.bed_surface;
  // The ROM's bank: the mobile grains at the bank's packing on top of the glued layer's box (the
  // floor layer is a monolayer, far looser than phi_b: counted at phi_b it would lower h by ~0.6 d).
  double mobile_volume = 0;
  const auto& pp = s.particles();
  for (std::size_t i = 0; i < pp.size(); ++i)
    if (pp.group[i] != floor_group) mobile_volume += dem::sphere_volume(2 * pp.radius[i]);
  res.packed_height = z_floor + mobile_volume / (L * W * c.proppant.packing_fraction);
  res.packed_gap = H - res.packed_height;
  res.bed_shear = total_shear_at(m.shear, m.force, dz, res.bed_surface);
  res.bed_fluid_shear = shear_at(m.shear, dz, res.bed_surface);
  res.u_star = std::sqrt(std::max(res.bed_shear, 0.0) / rho_f);
  res.shields = res.bed_shear / ((rho_s - rho_f) * g * d);
  res.batches = b.batches;
  std::tie(res.flux, res.flux_stderr) = batch_mean(steady_win.flux, b.batches);
  res.flux_star = res.flux / flux_scale;
  const std::size_t ns = steady_win.flux.size();
  res.flux_first_half = mean(steady_win.flux, 0, ns / 2);
  res.flux_second_half = mean(steady_win.flux, ns / 2, ns);
  std::tie(res.transport_layer_bottom, res.transport_layer_top) = flux_quantiles(m.flux, dz, layer_low, layer_high);
  res.transport_layer = res.transport_layer_top - res.transport_layer_bottom;
  res.averaging_time = static_cast<double>(ns) * dt_c;
  for (std::size_t k = 0; k < cells; ++k) {
    res.profiles.z.push_back(flow.z_centre(static_cast<int>(k)));
    res.profiles.solid_fraction.push_back(m.phi[k]);
    res.profiles.fluid_velocity.push_back(m.u[k]);
    res.profiles.flux_density.push_back(m.flux[k]);
    res.profiles.grain_velocity.push_back(m.phi[k] > 1e-3 ? m.flux[k] / m.phi[k] : 0.0);
  }
  res.cessation = steps_done;
  res.cessation_reached = stopped != 0;
  if (res.cessation_reached && !steps_done.empty()) {
    // The last transporting window: the step before the quiet one, or the steady window itself.
    const double above = steps_done.size() >= 2 ? steps_done[steps_done.size() - 2].shields : res.shields;
    const double below = steps_done.back().shields;
    res.theta_c = 0.5 * (above + below);
    res.theta_c_uncertainty = 0.5 * std::abs(above - below);
  }
  res.floor_grains = floor.spheres.size();
  res.mobile_grains = bed.spheres.size();
  res.steps = s.statistics().steps;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  if (rec.enabled()) {
    std::string csv = "z_m,solid_fraction,grain_velocity_m_s,fluid_velocity_m_s,flux_density_m_s\n";
    for (std::size_t k = 0; k < cells; ++k)
      csv += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", res.profiles.z[k], res.profiles.solid_fraction[k],
                         res.profiles.grain_velocity[k], res.profiles.fluid_velocity[k], res.profiles.flux_density[k]);
    io::write_file_atomic(opt.out_dir / "bedload_profiles.csv", csv);
    json j = base_summary(c, e, "bedload");
    j["result"] = bedload_result_to_json(res);
    rec.summary(j);
  }
  return res;
}

} // namespace propdune::calib
