// The coupled CFD-DEM slot run (see cfd/slot_run.hpp).
#include "propdune/cfd/slot_run.hpp"

#include <algorithm>
#include <numbers>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "propdune/core/build_info.hpp"
#include "propdune/core/error.hpp"
#include "propdune/dem/case_setup.hpp"
#include "propdune/dem/checkpoint_format.hpp"
#include "propdune/dem/insertion.hpp"
#include "propdune/dem/roughness.hpp"
#include "propdune/io/files.hpp"
#include "propdune/io/results.hpp"
#include "propdune/io/vtk.hpp"

namespace propdune::cfd {

using dem::Vec3;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {
/// The number of bins of width `bin` over [0, length), the last one possibly shorter.
int bin_count(double length, double bin) { return std::max(1, static_cast<int>(std::ceil(length / bin - 1e-9))); }
} // namespace

BedColumns bed_columns(const dem::Particles& p, double length, double height, double aperture, double bin,
                       double layer, double packing) {
  const int nb = bin_count(length, bin);
  const int nl = std::max(1, static_cast<int>(std::ceil(height / layer - 1e-9)));
  std::vector<double> vol(static_cast<std::size_t>(nb * nl), 0.0);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double x = p.x[k].x(), z = p.x[k].z();
    if (x < 0 || x >= length || z < 0 || z >= height) continue;
    const int b = std::min(nb - 1, static_cast<int>(x / bin)), l = std::min(nl - 1, static_cast<int>(z / layer));
    vol[static_cast<std::size_t>(b * nl + l)] += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[k], 3);
  }
  BedColumns out{std::vector<double>(static_cast<std::size_t>(nb), 0.0),
                 std::vector<double>(static_cast<std::size_t>(nb), 0.0)};
  for (int b = 0; b < nb; ++b) {
    const double wb = std::min(bin, length - b * bin);
    int top = -1;
    for (int l = nl - 1; l >= 0 && top < 0; --l) {
      const double lh = std::min(layer, height - l * layer);
      if (vol[static_cast<std::size_t>(b * nl + l)] / (wb * lh * aperture) >= 0.5 * packing) top = l;
    }
    double hb = 0;
    for (int l = 0; l <= top; ++l) {
      const double lh = std::min(layer, height - l * layer);
      hb += std::min(vol[static_cast<std::size_t>(b * nl + l)] / (wb * lh * aperture) / packing, 1.0) * lh;
    }
    out.height[static_cast<std::size_t>(b)] = hb;
    out.surface[static_cast<std::size_t>(b)] = top < 0 ? 0.0 : std::min(height, (top + 1) * layer);
  }
  return out;
}

std::vector<double> bed_profile(const dem::Particles& p, double length, double height, double aperture, double bin,
                                double layer, double packing) {
  return bed_columns(p, length, height, aperture, bin, layer, packing).height;
}

GrainFlux grain_flux_profile(const dem::Particles& p, double length, double aperture, double bin,
                             const std::vector<double>& surface, double band) {
  const int nb = bin_count(length, bin); // bed_columns' bins
  if (surface.size() != static_cast<std::size_t>(nb))
    throw std::invalid_argument(fmt::format("grain_flux_profile: {} surface heights for {} bins", surface.size(), nb));
  GrainFlux out{std::vector<double>(surface.size(), 0.0), std::vector<double>(surface.size(), 0.0)};
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double x = p.x[k].x();
    if (x < 0 || x >= length) continue;
    const auto b = static_cast<std::size_t>(std::min(nb - 1, static_cast<int>(x / bin)));
    const double vu = 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[k], 3) * p.v[k].x();
    out.grains[b] += vu;
    if (p.x[k].z() < surface[b] + band) out.bed_layer[b] += vu;
  }
  for (int b = 0; b < nb; ++b) {
    const double area = std::min(bin, length - b * bin) * aperture; // the bin's length x the aperture
    out.grains[static_cast<std::size_t>(b)] /= area;
    out.bed_layer[static_cast<std::size_t>(b)] /= area;
  }
  return out;
}

namespace {

/// Stage in force at time t (the last one after the schedule).
const Stage& stage_at(const Case& c, double t) {
  double t0 = 0;
  for (const auto& s : c.schedule) {
    if (t < t0 + s.duration) return s;
    t0 += s.duration;
  }
  return c.schedule.back();
}

/// Superficial velocity per row (m/s) of a unit volume rate (1 m^3/s) through inlet k: the full
/// height of a vertical well (k = 0), or perforation k's rows in proportion to its overlap.
std::vector<double> inlet_rows(const Case& c, const SlotFlow& flow, std::size_t k) {
  const Slot& sl = c.slot;
  const int nz = flow.nz();
  const double dz = flow.dz(), W = sl.aperture;
  std::vector<double> v(static_cast<std::size_t>(nz), 0.0);
  if (sl.well == WellType::vertical) {
    for (auto& x : v) x = 1 / (sl.height * W);
    return v;
  }
  const Perforation& p = sl.perforations[k];
  const double a = p.size, lo = p.height - 0.5 * a, hi = p.height + 0.5 * a;
  for (int j = 0; j < nz; ++j) {
    const double overlap = std::max(0.0, std::min(hi, (j + 1) * dz) - std::max(lo, j * dz));
    v[static_cast<std::size_t>(j)] = (overlap / a) / (dz * W);
  }
  return v;
}

/// Superficial fluid velocity per row for the fluid rates q[k] (m^3/s) through the inlets k.
std::vector<double> inlet_velocity(const Case& c, const SlotFlow& flow, const std::vector<double>& q) {
  std::vector<double> v(static_cast<std::size_t>(flow.nz()), 0.0);
  for (std::size_t k = 0; k < q.size(); ++k) {
    const auto rows = inlet_rows(c, flow, k);
    for (std::size_t j = 0; j < v.size(); ++j) v[j] += q[k] * rows[j];
  }
  return v;
}

struct Counters {
  long inserted = 0, flowed_out = 0, leaked = 0, deferred = 0;
  double inserted_mass = 0, out_mass = 0, leaked_mass = 0, debt = 0; // kg; debt in m^3 of grains
  double inlet_owed = 0; // m^3: placed grains the balanced inlet's fluid has not yet given way to
  double particle_steps = 0;
  long dem_steps = 0, cfd_steps = 0, fluid_substeps = 0;
  int frames = 0;
};

// The slot run's part of the checkpoint (the DEM system's caller blob, dem/checkpoint_format.hpp),
// field by field: every counter, and a sample without its metrics (they are recomputed from the
// saved profile). The tables are a count and that many arrays.
void put(dem::CheckpointWriter& w, const Counters& k) {
  for (long v : {k.inserted, k.flowed_out, k.leaked, k.deferred}) w.pod(v);
  for (double v : {k.inserted_mass, k.out_mass, k.leaked_mass, k.debt, k.inlet_owed, k.particle_steps}) w.pod(v);
  for (long v : {k.dem_steps, k.cfd_steps, k.fluid_substeps}) w.pod(v);
  w.pod(k.frames);
}
void get(dem::CheckpointReader& in, Counters& k) {
  for (long* v : {&k.inserted, &k.flowed_out, &k.leaked, &k.deferred}) *v = in.pod<long>();
  for (double* v : {&k.inserted_mass, &k.out_mass, &k.leaked_mass, &k.debt, &k.inlet_owed, &k.particle_steps})
    *v = in.pod<double>();
  for (long* v : {&k.dem_steps, &k.cfd_steps, &k.fluid_substeps}) *v = in.pod<long>();
  k.frames = in.pod<int>();
}
void put(dem::CheckpointWriter& w, const SlotSample& q) {
  w.pod(q.t);
  for (long v : {q.grains_in_slot, q.inserted, q.flowed_out, q.leaked}) w.pod(v);
  for (double v : {q.slot_mass, q.inserted_mass, q.out_mass, q.inlet_flux, q.outlet_flux}) w.pod(v);
}
void get(dem::CheckpointReader& in, SlotSample& q) {
  q.t = in.pod<double>();
  for (long* v : {&q.grains_in_slot, &q.inserted, &q.flowed_out, &q.leaked}) *v = in.pod<long>();
  for (double* v : {&q.slot_mass, &q.inserted_mass, &q.out_mass, &q.inlet_flux, &q.outlet_flux}) *v = in.pod<double>();
}
void put(dem::CheckpointWriter& w, const FluxRow& r) {
  w.pod(r.t_start);
  w.pod(r.t_end);
  for (const auto* v : {&r.grains, &r.bed_layer, &r.fluid, &r.top_pressure}) w.vec(*v);
}
void get(dem::CheckpointReader& in, FluxRow& r) {
  r.t_start = in.pod<double>();
  r.t_end = in.pod<double>();
  for (auto* v : {&r.grains, &r.bed_layer, &r.fluid, &r.top_pressure}) in.vec(*v);
}
void put(dem::CheckpointWriter& w, const SlotTimings& t) {
  for (double v : {t.dem, t.cfd, t.coupling, t.other}) w.pod(v);
}
void get(dem::CheckpointReader& in, SlotTimings& t) {
  for (double* v : {&t.dem, &t.cfd, &t.coupling, &t.other}) *v = in.pod<double>();
}

std::string fmt_opt(const std::optional<double>& v) { return v ? fmt::format("{:.6g}", *v) : ""; }

// ---- named numbers of the slot run
// m: the sample spacing of a rough face's JRC profile: finer than Tse & Cruden's (1979) 1.27 mm
// and than a grain, so the DEM sees the profile's slopes (its numbers: dem/roughness.hpp).
constexpr double rough_profile_spacing = 0.5e-3;
// m: the DEM domain's margin beyond the closed walls, and past the open outlet (a grain that
// flowed out is removed after its step; it must still be inside the domain then).
constexpr double domain_margin = 0.01, outlet_margin = 0.05;
// The inlet box is this many largest diameters long (x): room for a coupling interval's grains.
constexpr double inlet_box_diameters = 3;
// The inlet's position stream is seeded apart from the size sampler's (dem.seed) and the rough
// profile's (dem.seed): dem.seed + 7.
constexpr std::uint64_t inlet_rng_seed_offset = 7;
// Tries per grain before the inlet box counts as crowded (the rest is deferred).
constexpr int inlet_max_attempts = 50;
// A DEM step above this fraction of the Rayleigh time is warned about (the engine's own bound).
constexpr double rayleigh_fraction_warning = 0.3;
// A checkpoint every run length / this when neither the option nor dem.checkpoint_interval says.
constexpr double default_checkpoints_per_run = 10;
// The profile bins are this many mass-mean diameters wide when cfd.profile_bin is not given.
constexpr double profile_bin_diameters = 2;
// The grain flux's bed layer reaches this many mass-mean diameters above the bed surface: the
// saltation hop height of grains in water, 1.5-3 d (Abbott & Francis 1977; slot_run.hpp).
constexpr double bed_layer_band_diameters = 3;
// Values per fluid cell in an output interval's sums and means (SlotRun::add_cell_fields).
constexpr std::size_t cell_fields = 12;

double seconds_since(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

/// One coupled slot run. The constructor sets up the DEM engine, the walls, the fluid and the
/// inlet box; each coupling step calls, in the seed's sequence (3.1.3), exchange_forces (fluid ->
/// grains), dem_substeps, remove_outflow and insert, exchange_fraction (grains -> fluid), fluid_step,
/// then accumulate_flux and sample_and_checkpoint; finish writes the summary.
class SlotRun {
public:
  SlotRun(const Case& c, const SlotRunOptions& opt);

  /// Continues from the folder's checkpoint when resuming and one is there; else false.
  bool resume();
  /// The fresh run's t = 0: the first stage's inlet, the first sample and frame.
  void start();
  bool finished() const { return step_ >= n_steps_; }

  void exchange_forces();   // forces on the grains from the fluid at t0 (the fluid fraction is the fluid's own)
  void dem_substeps();      // the dt_c / dt_DEM DEM steps under those forces
  void remove_outflow();    // grains past the outlet (flowed out) or out of the slot (leaked)
  void insert();            // the stage's solid volume c Q dt_c as a debt, paid at the inlet box
  void exchange_fraction(); // the grains' volume fraction to the fluid
  void fluid_step();        // one fluid step with the stage's inlet and the grains' drag reaction
  void accumulate_flux();   // this step's grain and fluid fluxes along the slot, into the interval's sums
  void sample_and_checkpoint();
  SlotRunResult finish();

private:
  static const Case& checked(const Case& c);
  dem::EngineSetup dem_engine();
  void rough_faces();
  dem::System dem_system();
  FlowSettings fluid_settings() const;
  /// The fluid's inlet velocity per row for stage st (cfd.inlet_fluid; slot_run.hpp).
  std::vector<double> fluid_inlet(const Stage& st);
  /// Adds the fluid's cell fields now to `sums` (cell_fields values per cell, in SlotFlow::cell
  /// order): interstitial u and w at the centre (the faces' means), p', eps, the drag of the
  /// fluid on the grains per unit cell volume in x and z (N/m^3; minus the faces' reaction,
  /// averaged), and the last step's x-momentum terms (SlotFlow::XMomentumTerms) as forces per unit
  /// volume (N/m^3), the two x faces' mean.
  void add_cell_fields(std::vector<double>& sums) const;
  CouplingSettings coupling_settings() const;
  /// The inlet boxes: one over the full height (vertical well) or one per perforation, with the
  /// share of the grains each receives and its exit velocity per unit rate.
  struct InletBox {
    dem::Box box;
    double share; // of the stage's rate and grains
    double area;  // m^2: the inlet's flow area (the grains enter at share Q / area)
  };
  std::vector<InletBox> inlet_boxes();
  void set_up_outputs();
  double face_y(double x) const; // front face y at x (rough: the profile)
  double t0() const { return static_cast<double>(step_) * dt_c_; }
  double t1() const { return static_cast<double>(step_ + 1) * dt_c_; }
  double slot_mass() const;
  void sample(double t);
  void write_vtk(double t);
  void write_tables() const;
  void checkpoint() const;
  void write_summary();

  const Clock::time_point wall_start_ = Clock::now();
  const Case& c_;
  const SlotRunOptions& opt_;
  const Slot& sl_;
  const CfdSettings& cf_;
  const double L_, H_, W_;
  const SizeDistribution& sz_;
  SlotRunResult res_;
  // DEM: time steps (set with the engine), engine, faces, system
  double dt_c_ = 0; // s, the coupling interval
  int nsub_ = 1;    // DEM steps per coupling interval
  dem::EngineSetup e_;
  std::vector<double> rough_; // the front face's profile (empty: smooth faces)
  double ds_ = 0, hmin_ = 0, hmax_ = 0;
  double dmax_ = 0; // largest diameter, m
  dem::System s_;
  // fluid and coupling
  FlowSettings fs_;
  SlotFlow flow_;
  CouplingSettings cs_;
  // insertion
  dem::SizeSampler sampler_;
  std::mt19937_64 rng_;
  double box_len_ = 0;
  std::vector<InletBox> inlet_boxes_;
  // m^3 of grains this step's insert placed, all in inlet box placed_inlet_: set by insert() and
  // read by the same step's fluid_step() (run_slot's order), so not part of the checkpoint
  double placed_volume_ = 0;
  std::size_t placed_inlet_ = 0;
  // outputs and the run's state
  double t_end_ = 0, dt_out_ = 0, dt_ck_ = 0, bin_ = 0, layer_ = 0;
  bool files_ = false;
  std::filesystem::path ck_file_, summary_file_;
  dem::CaseRecord record_;
  Counters k_;
  std::vector<double> frame_times_;
  // the output interval's sums of the fluxes per bin (m^2/s, summed over coupling steps), since
  // flux_t0_; the fluid's x face nearest each bin's centre
  double bed_layer_band_ = 0, flux_t0_ = 0;
  std::vector<double> sum_grains_, sum_bed_layer_, sum_fluid_, sum_pressure_;
  // the interval's sums of the fluid's cell fields (cell_fields, summed over coupling steps) and
  // their means at the last sample, written into that sample's VTK frame
  std::vector<double> sum_cells_, interval_means_;
  std::vector<int> flux_face_;         // the x face nearest each bin's centre
  std::vector<SlotFlow::Stencil> pressure_at_; // the top row's cell centres about each bin's centre
  long flux_steps_ = 0;
  SlotTimings tm_;
  double next_out_ = 0, next_ck_ = 0;
  long n_steps_ = 0, step_ = 0;
};

const Case& SlotRun::checked(const Case& c) {
  if (c.schedule.empty()) throw InputError(fmt::format("{}: a slot run needs a [[schedule]]", c.source_file));
  return c;
}

SlotRun::SlotRun(const Case& c, const SlotRunOptions& opt)
    : c_(checked(c)), opt_(opt), sl_(c.slot), cf_(c.cfd), L_(sl_.length), H_(sl_.height), W_(sl_.aperture),
      sz_(c.proppant.sizes), e_(dem_engine()), s_(dem_system()), fs_(fluid_settings()), flow_(fs_),
      cs_(coupling_settings()), sampler_(sz_, static_cast<std::uint64_t>(c.dem.seed)),
      rng_(static_cast<std::uint64_t>(c.dem.seed) + inlet_rng_seed_offset), inlet_boxes_(inlet_boxes()) {
  set_up_outputs();
}

// ---- set-up

/// Materials, contacts and the time steps: dt_c the coupling interval, nsub DEM steps in it.
dem::EngineSetup SlotRun::dem_engine() {
  const auto& lows = sz_.lower.empty() ? sz_.diameter : sz_.lower;
  const double r_min = 0.5 * *std::min_element(lows.begin(), lows.end());
  dem::EngineSetup e = dem::engine_setup(c_, r_min);
  dt_c_ = cf_.time_step;
  const double dt_d0 = cf_.dem_time_step > 0 ? cf_.dem_time_step : e.derived.dt;
  nsub_ = std::max(1, static_cast<int>(std::ceil(dt_c_ / dt_d0 - 1e-9)));
  e.settings.dt = dt_c_ / nsub_;
  res_.dem_dt = e.settings.dt;
  res_.cfd_dt = dt_c_;
  res_.dem_substeps = nsub_;
  res_.rayleigh_time = e.derived.rayleigh_time;
  res_.threads = e.derived.threads;
  res_.warnings = e.derived.warnings;
  if (res_.dem_dt > rayleigh_fraction_warning * res_.rayleigh_time)
    res_.warnings.push_back(fmt::format("the DEM step {:.3g} s is {:.0f} % of the Rayleigh time {:.3g} s (above 30 %)",
                                        res_.dem_dt, 100 * res_.dem_dt / res_.rayleigh_time, res_.rayleigh_time));
  return e;
}

/// Rough faces: one mated profile y = h(x) (front) and y = W + h(x) (rear): the aperture stays W.
void SlotRun::rough_faces() {
  if (cf_.wall_jrc <= 0) return;
  dem::RoughProfileSpec rs;
  rs.jrc = cf_.wall_jrc;
  rs.length = L_;
  rs.spacing = rough_profile_spacing;
  rs.rolloff_length = std::min(cf_.wall_rolloff_length, L_);
  rs.seed = static_cast<std::uint64_t>(c_.dem.seed);
  const dem::RoughProfile prof = dem::rough_profile(rs);
  rough_ = prof.height;
  ds_ = prof.spacing;
  hmin_ = *std::min_element(rough_.begin(), rough_.end());
  hmax_ = *std::max_element(rough_.begin(), rough_.end());
}

/// The DEM system in its domain with the slot's walls (file header: geometry).
dem::System SlotRun::dem_system() {
  rough_faces();
  dmax_ = sz_.largest_diameter();
  e_.settings.domain_lo = Vec3(-domain_margin, hmin_ - domain_margin, -domain_margin);
  e_.settings.domain_hi = Vec3(L_ + outlet_margin, W_ + hmax_ + domain_margin, H_ + domain_margin);
  dem::System s = e_.make_system();
  s.add_wall(dem::plane_wall("floor", Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0)));
  s.add_wall(dem::plane_wall("roof", Vec3(0, 0, H_), Vec3(0, 0, -1), Vec3(1, 0, 0)));
  s.add_wall(dem::plane_wall("inlet plane", Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)));
  dem::Wall front = dem::plane_wall("front face", Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0));
  dem::Wall rear = dem::plane_wall("rear face", Vec3(0, W_, 0), Vec3(0, -1, 0), Vec3(1, 0, 0));
  if (!rough_.empty()) {
    front.profile = rough_;
    rear.profile = rough_;
    for (double& v : rear.profile) v = -v; // heights along the rear face's normal (-y)
    front.profile_spacing = rear.profile_spacing = ds_;
  }
  s.add_wall(front);
  s.add_wall(rear);
  return s;
}

double SlotRun::face_y(double x) const {
  if (rough_.empty()) return 0.0;
  const double f = std::clamp(x / ds_, 0.0, static_cast<double>(rough_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(f), rough_.size() - 2);
  return rough_[i] + (f - static_cast<double>(i)) * (rough_[i + 1] - rough_[i]);
}

/// The fluid on the x-z grid of cells about cfd.cell_size by cfd.cell_height.
FlowSettings SlotRun::fluid_settings() const {
  FlowSettings fs;
  fs.length = L_;
  fs.height = H_;
  fs.aperture = W_;
  fs.nx = std::max(3, static_cast<int>(std::lround(L_ / cf_.cell_size)));
  fs.nz = std::max(3, static_cast<int>(std::lround(H_ / cf_.cell_height)));
  fs.density = c_.fluid.density;
  fs.viscosity = c_.fluid.viscosity;
  fs.turbulence = cf_.turbulence == "laminar" ? Turbulence::laminar : Turbulence::k_epsilon;
  fs.face_roughness = sl_.wall_roughness;
  return fs;
}

CouplingSettings SlotRun::coupling_settings() const {
  CouplingSettings cs;
  cs.drag = cf_.drag == "gidaspow-blended" ? DragForm::gidaspow_blended : DragForm::gidaspow;
  cs.weights = cf_.grain_weights == "sphere-slices" ? GrainWeights::sphere_slices : GrainWeights::bilinear;
  cs.smoothing_passes = cf_.smoothing_passes;
  cs.max_solid_fraction = cf_.max_solid_fraction;
  return cs;
}

/// The inlet boxes (file header: insertion): clear of the rough faces over their length.
std::vector<SlotRun::InletBox> SlotRun::inlet_boxes() {
  res_.nx = fs_.nx;
  res_.nz = fs_.nz;
  if (flow_.dx() < dmax_ || (flow_.dz() < dmax_ && cs_.weights == GrainWeights::bilinear))
    res_.warnings.push_back(fmt::format("fluid cells ({:.3g} x {:.3g} m) smaller than the largest grain ({:.3g} m): "
                                        "unresolved CFD-DEM needs cells larger than the grains",
                                        flow_.dx(), flow_.dz(), dmax_));
  box_len_ = inlet_box_diameters * dmax_;
  double ylo = 0, yhi = W_;
  if (!rough_.empty()) {
    for (double x = 0; x <= box_len_ + ds_; x += ds_) {
      ylo = std::max(ylo, face_y(x));
      yhi = std::min(yhi, W_ + face_y(x));
    }
    ylo = std::max(ylo, face_y(0));
  }
  auto box = [&](double zlo, double zhi) {
    if (yhi - ylo <= dmax_ || zhi - zlo <= dmax_)
      throw InputError(fmt::format("slot: the inlet box ({:.3g} x {:.3g} m across y and z) does not hold the largest "
                                   "grain ({:.3g} m): raise slot.aperture or the perforation's size",
                                   yhi - ylo, zhi - zlo, dmax_));
    return dem::Box{Vec3(0, ylo, zlo), Vec3(box_len_, yhi, zhi)};
  };
  if (sl_.well == WellType::vertical) return {{box(0.0, H_), 1.0, sl_.inlet_area()}};
  if (sl_.perforations.empty()) throw InputError("slot: a horizontal well without a perforation has no inlet");
  std::vector<InletBox> boxes;
  for (const Perforation& p : sl_.perforations)
    boxes.push_back({box(std::max(0.0, p.height - 0.5 * p.size), std::min(H_, p.height + 0.5 * p.size)), p.share,
                     p.area(W_)});
  return boxes;
}

/// Output times, profile bins and the output folder (its summary removed: the set's commit marker).
void SlotRun::set_up_outputs() {
  t_end_ = cf_.end_time > 0 ? cf_.end_time : c_.total_duration();
  dt_out_ = c_.numerics.output_interval;
  dt_ck_ = opt_.checkpoint_interval > 0       ? opt_.checkpoint_interval
           : c_.dem.checkpoint_interval > 0 ? c_.dem.checkpoint_interval
                                            : t_end_ / default_checkpoints_per_run;
  bin_ = cf_.profile_bin > 0 ? cf_.profile_bin : profile_bin_diameters * sz_.mass_mean();
  layer_ = sz_.mass_mean();
  res_.x = profile_bin_centres(L_, bin_);
  bed_layer_band_ = bed_layer_band_diameters * sz_.mass_mean();
  res_.bed_layer_band = bed_layer_band_;
  for (auto* v : {&sum_grains_, &sum_bed_layer_, &sum_fluid_, &sum_pressure_}) v->assign(res_.x.size(), 0.0);
  sum_cells_.assign(cell_fields * static_cast<std::size_t>(flow_.nx() * flow_.nz()), 0.0);
  for (double x : res_.x) {
    flux_face_.push_back(std::clamp(static_cast<int>(std::lround(x / flow_.dx())), 0, flow_.nx()));
    pressure_at_.push_back(flow_.cell_stencil(x, H_)); // clamped to the top row's centres: linear in x
  }
  files_ = !opt_.out_dir.empty();
  ck_file_ = opt_.out_dir / "checkpoint.bin";
  summary_file_ = opt_.out_dir / "slot_summary.json";
  if (files_) {
    io::make_folder(opt_.out_dir);
    io::remove_file(summary_file_); // the set's commit marker: until it stands again, the folder reads as unfinished
  }
  record_ = dem::checkpoint_record(c_, "slot");
  // The slot run's own part of the checkpoint changes with the code: a checkpoint of another layout
  // is refused by name (flux rows per interval, the fluxes taken after the fluid step).
  record_.emplace_back("slot_run.checkpoint_layout", "4"); // 3: the top row's pressure per bin; 4: the cells' interval sums
  next_out_ = dt_out_;
  next_ck_ = dt_ck_;
  n_steps_ = std::lround(t_end_ / dt_c_);
}

// ---- checkpoint / resume

bool SlotRun::resume() {
  std::error_code ck_ec;
  if (!(files_ && opt_.resume && std::filesystem::exists(ck_file_, ck_ec))) {
    if (ck_ec)
      throw FileError(fmt::format("{}: cannot look for the checkpoint: {}", printable(ck_file_.string()),
                                  ck_ec.message()));
    return false;
  }
  // The DEM state is checked by read_checkpoint; the slot run's own part here (it is under the
  // checksum: a failure means a file written by another build, or crafted).
  const std::string name = printable(ck_file_.string());
  dem::CheckpointReader in(s_.read_checkpoint(ck_file_, record_), name);
  auto bad = [&](const std::string& why) {
    return InputError(fmt::format("{}: not a usable slot-run checkpoint: {}; delete it or run without --resume", name,
                                  why));
  };
  try {
    std::vector<std::vector<double>> fluid;
    in.table(fluid);
    flow_.restore(fluid);
    sampler_.load(in);
    std::istringstream rs(in.str()); // the standard's text state of the engine
    if (!(rs >> rng_)) throw bad("bad random-engine state");
    get(in, k_);
    in.vec(res_.profile_times);
    in.table(res_.profiles);
    const auto n_samples = in.pod<std::uint64_t>();
    if (n_samples > in.left() / sizeof(double)) in.fail("the samples run past the end of the file");
    res_.samples.assign(n_samples, {});
    for (auto& q : res_.samples) get(in, q);
    in.vec(frame_times_);
    in.vec(sum_grains_);
    in.vec(sum_bed_layer_);
    in.vec(sum_fluid_);
    in.vec(sum_pressure_);
    in.vec(sum_cells_);
    flux_t0_ = in.pod<double>();
    flux_steps_ = in.pod<long>();
    const auto n_rows = in.pod<std::uint64_t>();
    if (n_rows > in.left() / (6 * sizeof(double))) in.fail("the flux rows run past the end of the file"); // 2 times, 4 counts
    res_.fluxes.assign(n_rows, {});
    for (auto& r : res_.fluxes) get(in, r);
    next_out_ = in.pod<double>();
    next_ck_ = in.pod<double>();
    res_.max_continuity_residual = in.pod<double>();
    get(in, tm_);
    if (in.left() != 0) throw bad(fmt::format("{} bytes after the slot run's state", in.left()));
  } catch (const InputError& err) { // the reader's, the fluid's or the sampler's own check
    if (std::string_view(err.what()).starts_with(name)) throw;
    throw bad(err.what());
  }
  if (res_.profiles.size() != res_.profile_times.size() || res_.samples.size() != res_.profiles.size())
    throw bad(fmt::format("{} profiles, {} profile times and {} samples", res_.profiles.size(),
                          res_.profile_times.size(), res_.samples.size()));
  for (const auto& h : res_.profiles) {
    if (h.size() != res_.x.size()) throw bad(fmt::format("a profile of {} bins ({} here)", h.size(), res_.x.size()));
    for (double v : h)
      if (!(std::isfinite(v) && v >= 0)) throw bad("a profile height that is not a finite number >= 0");
  }
  // The flux sums and rows: one row per output interval (samples - 1), each on the profile bins,
  // its times those of two consecutive samples, every value finite; the sums since the last sample.
  auto finite = [](const std::vector<double>& v) { return std::all_of(v.begin(), v.end(), [](double z) { return std::isfinite(z); }); };
  const std::size_t nbins = res_.x.size();
  if (sum_grains_.size() != nbins || sum_bed_layer_.size() != nbins || sum_fluid_.size() != nbins ||
      sum_pressure_.size() != nbins || flux_steps_ < 0 || !finite(sum_grains_) || !finite(sum_bed_layer_) ||
      !finite(sum_fluid_) || !finite(sum_pressure_))
    throw bad("flux sums that are not finite or do not match the profile bins");
  if (sum_cells_.size() != cell_fields * static_cast<std::size_t>(flow_.nx() * flow_.nz()) || !finite(sum_cells_))
    throw bad("cell sums that are not finite or do not match the fluid's cells");
  if (res_.fluxes.size() + 1 != res_.samples.size())
    throw bad(fmt::format("{} flux rows for {} samples", res_.fluxes.size(), res_.samples.size()));
  for (std::size_t q = 0; q < res_.fluxes.size(); ++q) {
    const FluxRow& r = res_.fluxes[q];
    if (r.grains.size() != nbins || r.bed_layer.size() != nbins || r.fluid.size() != nbins ||
        r.top_pressure.size() != nbins || !finite(r.grains) || !finite(r.bed_layer) || !finite(r.fluid) ||
        !finite(r.top_pressure) || r.t_start != res_.samples[q].t || r.t_end != res_.samples[q + 1].t)
      throw bad(fmt::format("flux row {} does not match the samples and bins, or holds a non-finite value", q));
  }
  if (flux_t0_ != res_.samples.back().t) throw bad("the flux sums do not start at the last sample");
  if (k_.frames < 0 || static_cast<std::size_t>(k_.frames) != frame_times_.size())
    throw bad(fmt::format("{} frames counted, {} frame times", k_.frames, frame_times_.size()));
  if (k_.inserted < 0 || k_.flowed_out < 0 || k_.leaked < 0 || k_.deferred < 0 || k_.dem_steps < 0 ||
      k_.cfd_steps < 0 || k_.fluid_substeps < 0)
    throw bad("a negative counter");
  if (!(std::isfinite(next_out_) && std::isfinite(next_ck_) && std::isfinite(k_.debt) &&
        std::isfinite(res_.max_continuity_residual) && std::isfinite(k_.inlet_owed) && k_.inlet_owed >= 0))
    throw bad("a non-finite output time, debt or residual, or an owed inlet volume that is not a finite number >= 0");
  for (std::size_t q = 0; q < res_.samples.size(); ++q)
    res_.samples[q].metrics =
        dune_metrics(res_.x, res_.profiles[q], H_, c_.proppant.packing_fraction, W_, c_.proppant.density);
  step_ = std::lround(s_.time() / dt_c_);
  return true;
}

void SlotRun::checkpoint() const {
  if (!files_) return;
  std::ostringstream rs;
  rs << rng_;
  dem::CheckpointWriter w;
  w.table(flow_.state());
  sampler_.save(w);
  w.str(rs.str());
  put(w, k_);
  w.vec(res_.profile_times);
  w.table(res_.profiles);
  w.pod(static_cast<std::uint64_t>(res_.samples.size()));
  for (const auto& q : res_.samples) put(w, q);
  w.vec(frame_times_);
  w.vec(sum_grains_);
  w.vec(sum_bed_layer_);
  w.vec(sum_fluid_);
  w.vec(sum_pressure_);
  w.vec(sum_cells_);
  w.pod(flux_t0_);
  w.pod(flux_steps_);
  w.pod(static_cast<std::uint64_t>(res_.fluxes.size()));
  for (const auto& r : res_.fluxes) put(w, r);
  w.pod(next_out_);
  w.pod(next_ck_);
  w.pod(res_.max_continuity_residual);
  put(w, tm_);
  s_.write_checkpoint(ck_file_, w.buf, record_);
}

void SlotRun::start() {
  flow_.set_inlet(fluid_inlet(stage_at(c_, 0)));
  sample(0.0);
  write_vtk(0.0);
  step_ = std::lround(s_.time() / dt_c_);
}

// ---- one coupling step

void SlotRun::exchange_forces() {
  const auto tc = Clock::now();
  exchange(s_.mutable_particles(), flow_, cs_, e_.settings.gravity);
  tm_.coupling += seconds_since(tc);
}

void SlotRun::dem_substeps() {
  const auto td = Clock::now();
  k_.particle_steps += static_cast<double>(s_.particles().size()) * nsub_;
  s_.run(nsub_);
  k_.dem_steps += nsub_;
  tm_.dem += seconds_since(td);
}

void SlotRun::remove_outflow() {
  const auto to = Clock::now();
  const auto& p = s_.particles();
  // leaked: more than a largest diameter outside the slot (the rough faces' extremes included)
  const double ymin = hmin_ - dmax_, ymax = W_ + hmax_ + dmax_;
  // (remove_if may call its predicate twice per grain: decide and count first)
  std::vector<char> gone(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.x[i];
    if (x.x() > L_) {
      ++k_.flowed_out;
      k_.out_mass += p.mass[i];
      gone[i] = 1;
    } else if (x.x() < -dmax_ || x.z() < -dmax_ || x.z() > H_ + dmax_ || x.y() < ymin || x.y() > ymax) {
      ++k_.leaked;
      k_.leaked_mass += p.mass[i];
      gone[i] = 1;
    }
  }
  s_.remove_if([&](std::size_t i) { return gone[i] != 0; });
  if (s_.statistics().removed > 0)
    throw SolverError(fmt::format("slot: {} grains left the DEM domain through a wall at t = {:.4g} s",
                                  s_.statistics().removed, t1()));
  tm_.other += seconds_since(to);
}

void SlotRun::accumulate_flux() {
  const auto to = Clock::now();
  const auto& p = s_.particles();
  const BedColumns bed = bed_columns(p, L_, H_, W_, bin_, layer_, c_.proppant.packing_fraction);
  const GrainFlux q = grain_flux_profile(p, L_, W_, bin_, bed.surface, bed_layer_band_);
  for (std::size_t b = 0; b < res_.x.size(); ++b) {
    sum_grains_[b] += q.grains[b];
    sum_bed_layer_[b] += q.bed_layer[b];
    sum_fluid_[b] += flow_.section_flux(flux_face_[b]) / W_;
    const SlotFlow::Stencil& st = pressure_at_[b];
    for (int a = 0; a < 4; ++a) sum_pressure_[b] += st.weight[a] * flow_.pressure(st.i[a], st.j[a]);
  }
  add_cell_fields(sum_cells_);
  ++flux_steps_;
  tm_.other += seconds_since(to);
}

void SlotRun::add_cell_fields(std::vector<double>& sums) const {
  const int nx = flow_.nx(), nz = flow_.nz();
  const std::vector<double>& su = flow_.source_u();
  const std::vector<double>& sw = flow_.source_w();
  const SlotFlow::XMomentumTerms& xm = flow_.last_x_momentum();
  const double rho = c_.fluid.density;
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      double* m = &sums[cell_fields * flow_.cell(i, j)];
      const auto fu = static_cast<std::size_t>(j * (nx + 1) + i), fw = static_cast<std::size_t>(j * nx + i);
      m[0] += 0.5 * (flow_.u(i, j) + flow_.u(i + 1, j));
      m[1] += 0.5 * (flow_.w(i, j) + flow_.w(i, j + 1));
      m[2] += flow_.pressure(i, j);
      m[3] += flow_.fluid_fraction(i, j);
      m[4] -= 0.5 * (su[fu] + su[fu + 1]); // the source is the grains' reaction on the fluid
      m[5] -= 0.5 * (sw[fw] + sw[fw + static_cast<std::size_t>(nx)]);
      std::size_t t = 6;
      for (const auto* v : xm.all()) m[t++] += rho / dt_c_ * 0.5 * ((*v)[fu] + (*v)[fu + 1]);
    }
}

void SlotRun::insert() {
  const auto to = Clock::now();
  const auto& p = s_.particles();
  const double rho_s = c_.proppant.density;
  const Stage& st = stage_at(c_, t0());
  k_.debt += st.concentration * st.rate * dt_c_;
  placed_volume_ = 0;
  const double v_next = dem::sphere_volume(sampler_.peek().diameter);
  if (k_.debt >= 0.5 * v_next) { // paid to the nearest grain
    std::vector<dem::Sphere> present;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.x[i].x() < box_len_ + dmax_) present.push_back({p.x[i], 2 * p.radius[i], 0});
    // Several perforations: each exchange pays the whole debt into one box, drawn by the boxes'
    // shares (an exchange holds a grain or three, so a split by share would leave a small share's
    // box below half a grain for ever). One box draws nothing: the same random stream as before.
    std::size_t k = 0;
    if (inlet_boxes_.size() > 1) {
      const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
      double below = 0;
      for (; k + 1 < inlet_boxes_.size(); ++k) {
        below += inlet_boxes_[k].share;
        if (u < below) break;
      }
    }
    const InletBox& ib = inlet_boxes_[k];
    dem::FillTarget target;
    target.density = rho_s;
    target.mass = k_.debt * rho_s;
    target.max_attempts = inlet_max_attempts;
    const auto fill = dem::random_fill(ib.box, present, sampler_, rng_, target);
    const double u_in = ib.share * st.rate / ib.area;
    for (const auto& sp : fill.spheres) {
      s_.add_particle(sp.x, Vec3(u_in, 0, 0), 0.5 * sp.diameter, 0);
      const double m = rho_s * dem::sphere_volume(sp.diameter);
      ++k_.inserted;
      k_.inserted_mass += m;
      k_.debt -= m / rho_s;
      placed_volume_ += m / rho_s;
    }
    placed_inlet_ = k;
    if (!fill.report.target_met()) ++k_.deferred;
  }
  if (static_cast<long>(p.size()) > cf_.max_particles)
    throw SolverError(fmt::format("slot: {} grains in the slot at t = {:.4g} s exceed cfd.max_particles = {}",
                                  p.size(), t1(), cf_.max_particles));
  tm_.other += seconds_since(to);
}

void SlotRun::exchange_fraction() {
  const auto tc = Clock::now();
  flow_.set_fluid_fraction(fluid_fraction_field(s_.particles(), flow_, cs_));
  tm_.coupling += seconds_since(tc);
}

std::vector<double> SlotRun::fluid_inlet(const Stage& st) {
  std::vector<double> shares(inlet_boxes_.size());
  for (std::size_t k = 0; k < shares.size(); ++k) shares[k] = inlet_boxes_[k].share;
  if (cf_.inlet_fluid == "mean") { // each inlet its share of the slurry's fluid part (m^3/s)
    std::vector<double> q(shares.size());
    for (std::size_t k = 0; k < q.size(); ++k) q[k] = shares[k] * (1 - st.concentration) * st.rate;
    return inlet_velocity(c_, flow_, q);
  }
  // Balanced: the slurry's volume rate Q in this step, fluid and placed grains together.
  const BalancedInlet b = balanced_inlet(shares, st.rate, placed_inlet_, placed_volume_, k_.inlet_owed, dt_c_);
  k_.inlet_owed = b.owed;
  return inlet_velocity(c_, flow_, b.fluid_rate);
}

void SlotRun::fluid_step() {
  const auto tf = Clock::now();
  flow_.set_inlet(fluid_inlet(stage_at(c_, t1() - 0.5 * dt_c_)));
  k_.fluid_substeps += flow_.step(dt_c_);
  ++k_.cfd_steps;
  res_.max_continuity_residual = std::max(res_.max_continuity_residual, flow_.continuity_residual());
  tm_.cfd += seconds_since(tf);
  ++step_;
}

// ---- sample: profiles, mass balance, outputs

void SlotRun::sample_and_checkpoint() {
  const auto to = Clock::now();
  const double t = static_cast<double>(step_) * dt_c_;
  if (t >= next_out_ - 0.5 * dt_c_ || step_ == n_steps_) {
    sample(t);
    write_vtk(t);
    write_tables();
    next_out_ += dt_out_;
  }
  if (files_ && t >= next_ck_ - 0.5 * dt_c_ && step_ < n_steps_) {
    checkpoint();
    next_ck_ += dt_ck_;
  }
  tm_.other += seconds_since(to);
  if (opt_.progress) opt_.progress(t, t_end_, "slot");
}

double SlotRun::slot_mass() const {
  double m = 0;
  for (double v : s_.particles().mass) m += v;
  return m;
}

void SlotRun::sample(double t) {
  const auto h = bed_profile(s_.particles(), L_, H_, W_, bin_, layer_, c_.proppant.packing_fraction);
  SlotSample q;
  q.t = t;
  q.metrics = dune_metrics(res_.x, h, H_, c_.proppant.packing_fraction, W_, c_.proppant.density);
  q.grains_in_slot = static_cast<long>(s_.particles().size());
  q.inserted = k_.inserted;
  q.flowed_out = k_.flowed_out;
  q.leaked = k_.leaked;
  q.slot_mass = slot_mass();
  q.inserted_mass = k_.inserted_mass;
  q.out_mass = k_.out_mass;
  q.inlet_flux = flow_.inlet_flux();
  q.outlet_flux = flow_.outlet_flux();
  res_.samples.push_back(q);
  res_.profile_times.push_back(t);
  res_.profiles.push_back(h);
  if (flux_steps_ > 0) { // the interval's means, and fresh sums for the next one
    FluxRow r{flux_t0_, t, sum_grains_, sum_bed_layer_, sum_fluid_, sum_pressure_};
    for (auto* v : {&r.grains, &r.bed_layer, &r.fluid, &r.top_pressure})
      for (double& x : *v) x /= static_cast<double>(flux_steps_);
    res_.fluxes.push_back(std::move(r));
    for (auto* v : {&sum_grains_, &sum_bed_layer_, &sum_fluid_, &sum_pressure_}) std::fill(v->begin(), v->end(), 0.0);
    interval_means_ = sum_cells_;
    for (double& x : interval_means_) x /= static_cast<double>(flux_steps_);
    std::fill(sum_cells_.begin(), sum_cells_.end(), 0.0);
    flux_steps_ = 0;
  } else { // t = 0: no interval yet, the frame's means are the fields now
    interval_means_.assign(sum_cells_.size(), 0.0);
    add_cell_fields(interval_means_);
  }
  flux_t0_ = t;
}

void SlotRun::write_vtk(double t) {
  if (!files_ || !c_.dem.vtk) return;
  const auto dir = opt_.out_dir / "vtk";
  io::make_subfolder(dir);
  const auto& p = s_.particles();
  io::VtkField radius{"radius", 1, {}}, vel{"velocity", 3, {}}, id{"id", 1, {}}, fext{"fluid_force", 3, {}};
  for (std::size_t i = 0; i < p.size(); ++i) {
    radius.values.push_back(p.radius[i]);
    id.values.push_back(p.id[i]);
    for (int a = 0; a < 3; ++a) {
      vel.values.push_back(p.v[i][a]);
      fext.values.push_back(p.f_ext[i][a]);
    }
  }
  const std::string stem = fmt::format("slot_{:05d}", k_.frames);
  io::write_vtu_points(dir / (stem + "_grains.vtu"), p.x, {radius, vel, fext, id});
  const int nx = flow_.nx(), nz = flow_.nz();
  io::VtkField fv{"fluid_velocity", 3, {}}, pr{"pressure_dynamic", 1, {}}, ef{"fluid_fraction", 1, {}},
      tk{"k", 1, {}}, te{"epsilon", 1, {}};
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      fv.values.insert(fv.values.end(), {0.5 * (flow_.u(i, j) + flow_.u(i + 1, j)), 0.0,
                                         0.5 * (flow_.w(i, j) + flow_.w(i, j + 1))});
      pr.values.push_back(flow_.pressure(i, j));
      ef.values.push_back(flow_.fluid_fraction(i, j));
      tk.values.push_back(flow_.tke(i, j));
      te.values.push_back(flow_.dissipation(i, j));
    }
  // The interval's means (cell_fields), as vectors and scalars like the fields above.
  io::VtkField mv{"mean_fluid_velocity", 3, {}}, mp{"mean_pressure_dynamic", 1, {}}, me{"mean_fluid_fraction", 1, {}},
      md{"mean_drag_on_grains", 3, {}};
  for (std::size_t c = 0; c < interval_means_.size(); c += cell_fields) {
    const double* m = &interval_means_[c];
    mv.values.insert(mv.values.end(), {m[0], 0.0, m[1]});
    mp.values.push_back(m[2]);
    me.values.push_back(m[3]);
    md.values.insert(md.values.end(), {m[4], 0.0, m[5]});
  }
  std::vector<io::VtkField> fields{fv, pr, ef, tk, te, mv, mp, me, md};
  std::size_t at = 6;
  for (const char* term : SlotFlow::XMomentumTerms::names) {
    io::VtkField f{fmt::format("mean_x_momentum_{}", term), 1, {}};
    for (std::size_t c = at; c < interval_means_.size(); c += cell_fields) f.values.push_back(interval_means_[c]);
    fields.push_back(std::move(f));
    ++at;
  }
  io::write_vti_cells(dir / (stem + "_fluid.vti"), Vec3(0, 0, 0), Vec3(flow_.dx(), W_, flow_.dz()), {nx, 1, nz},
                      fields);
  frame_times_.push_back(t);
  ++k_.frames;
  io::PvdCollection grains(opt_.out_dir / "slot_grains.pvd"), fluid(opt_.out_dir / "slot_fluid.pvd");
  for (int f = 0; f < k_.frames; ++f) {
    const std::string st = fmt::format("slot_{:05d}", f);
    grains.add(frame_times_[static_cast<std::size_t>(f)], dir / (st + "_grains.vtu"));
    fluid.add(frame_times_[static_cast<std::size_t>(f)], dir / (st + "_fluid.vti"));
  }
  grains.write();
  fluid.write();
}

void SlotRun::write_tables() const {
  if (!files_) return;
  std::string prof = std::string(kBedProfilesHeader) + "\n";
  for (std::size_t q = 0; q < res_.profiles.size(); ++q)
    for (std::size_t b = 0; b < res_.x.size(); ++b)
      prof += fmt::format("{:.6g},{:.6g},{:.6g}\n", res_.profile_times[q], res_.x[b], res_.profiles[q][b]);
  io::write_file_atomic(opt_.out_dir / "bed_profiles.csv", prof);
  std::string ser = "t_s,crest_height_m,crest_fraction,build_angle_deg,drawdown_angle_deg,unfilled_area_m2,"
                    "dune_length_m,placed_mass_kg,slot_mass_kg,inserted_mass_kg,flowed_out_mass_kg,grains_in_slot,"
                    "inserted,flowed_out,leaked,inlet_flux_m3_s,outlet_flux_m3_s\n";
  for (const auto& q : res_.samples)
    ser += fmt::format("{:.6g},{:.6g},{:.6g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{},{},{},{:.6g},{:.6g}\n",
                       q.t, q.metrics.crest_height, q.metrics.crest_fraction, fmt_opt(q.metrics.build_angle_deg),
                       fmt_opt(q.metrics.drawdown_angle_deg), q.metrics.unfilled_area, q.metrics.dune_length,
                       q.metrics.placed_mass, q.slot_mass, q.inserted_mass, q.out_mass, q.grains_in_slot,
                       q.inserted, q.flowed_out, q.leaked, q.inlet_flux, q.outlet_flux);
  io::write_file_atomic(opt_.out_dir / "slot_series.csv", ser);
  std::string flux =
      "t_start_s,t_end_s,x_m,grain_flux_m2_s,bed_layer_flux_m2_s,suspended_flux_m2_s,fluid_flux_m2_s,top_pressure_pa\n";
  for (const auto& r : res_.fluxes)
    for (std::size_t b = 0; b < res_.x.size(); ++b)
      flux += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.8g}\n", r.t_start, r.t_end, res_.x[b],
                          r.grains[b], r.bed_layer[b], r.grains[b] - r.bed_layer[b], r.fluid[b], r.top_pressure[b]);
  io::write_file_atomic(opt_.out_dir / "grain_flux.csv", flux);
}

SlotRunResult SlotRun::finish() {
  res_.timing = tm_;
  res_.dem_steps = k_.dem_steps;
  res_.cfd_steps = k_.cfd_steps;
  res_.fluid_substeps = k_.fluid_substeps;
  res_.particle_steps = k_.particle_steps;
  res_.deferred_insertions = k_.deferred;
  if (k_.deferred > 0)
    res_.warnings.push_back(fmt::format("the inlet box was too crowded to take the grains at {} of {} coupling steps: "
                                        "the injected rate fell behind (screen-out at the inlet); {:.3g} m^3 of grains "
                                        "were not injected at the end",
                                        k_.deferred, k_.cfd_steps, k_.debt));
  res_.wall_seconds = seconds_since(wall_start_);
  if (files_) write_summary();
  return std::move(res_);
}

/// The tables, then the summary (last: the set is complete); the checkpoint is dropped.
void SlotRun::write_summary() {
  write_tables();
  json samples = json::array();
  for (const auto& q : res_.samples) {
    json j = io::metrics_json(q.metrics);
    j["t_s"] = q.t;
    j["grains_in_slot"] = q.grains_in_slot;
    j["inserted"] = q.inserted;
    j["flowed_out"] = q.flowed_out;
    j["slot_mass_kg"] = q.slot_mass;
    j["inserted_mass_kg"] = q.inserted_mass;
    j["flowed_out_mass_kg"] = q.out_mass;
    samples.push_back(j);
  }
  const double steps_per_s = res_.timing.dem > 0 ? res_.particle_steps / res_.timing.dem : 0.0;
  json summary = {
      {"propdune_version", PROPDUNE_VERSION},
      {"git_commit", std::string(build_commit())},
      {"run", "cfd-dem slot"},
      {"case", c_.name},
      {"numerics",
       {{"dem_time_step_s", res_.dem_dt},
        {"rayleigh_time_s", res_.rayleigh_time},
        {"dem_time_step_fraction_of_rayleigh", res_.dem_dt / res_.rayleigh_time},
        {"cfd_time_step_s", res_.cfd_dt},
        {"dem_steps_per_cfd_step", res_.dem_substeps},
        {"fluid_grid", {res_.nx, res_.nz}},
        {"fluid_cell_m", {flow_.dx(), flow_.dz()}},
        {"threads", res_.threads},
        {"profile_bin_m", bin_},
        {"profile_layer_m", layer_},
        {"bed_layer_band_m", bed_layer_band_},
        {"warnings", res_.warnings}}},
      {"final", samples.back()},
      {"samples", samples},
      {"mass_balance_kg",
       {{"inserted", k_.inserted_mass},
        {"in_slot", slot_mass()},
        {"flowed_out", k_.out_mass},
        {"leaked", k_.leaked_mass},
        {"residual", k_.inserted_mass - slot_mass() - k_.out_mass - k_.leaked_mass}}},
      {"grains", {{"inserted", k_.inserted}, {"in_slot", s_.particles().size()}, {"flowed_out", k_.flowed_out},
                  {"leaked", k_.leaked}}},
      {"performance",
       {{"wall_seconds", res_.wall_seconds},
        {"dem_seconds", tm_.dem},
        {"cfd_seconds", tm_.cfd},
        {"coupling_seconds", tm_.coupling},
        {"other_seconds", tm_.other},
        {"dem_steps", res_.dem_steps},
        {"cfd_steps", res_.cfd_steps},
        {"fluid_substeps", res_.fluid_substeps},
        {"particle_steps", res_.particle_steps},
        {"particle_steps_per_dem_second", steps_per_s}}},
      {"max_continuity_residual", res_.max_continuity_residual},
      {"resolved_inputs", io::resolved_json(c_)}};
  io::write_file_atomic(summary_file_, summary.dump(2) + "\n"); // last: the set is complete
  io::remove_file(ck_file_);                                     // finished: nothing to resume
}

} // namespace

std::vector<double> profile_bin_centres(double length, double bin) {
  std::vector<double> x;
  const int nbins = bin_count(length, bin);
  for (int b = 0; b < nbins; ++b) x.push_back(std::min((b + 0.5) * bin, 0.5 * (b * bin + length)));
  return x;
}

/// The largest bed_profiles.csv read back (a 0.5 m slot's 2 s at 0.05 s intervals: about 1 MB).
constexpr std::size_t kMaxProfilesBytes = 256u << 20;

bool read_bed_profiles(const std::filesystem::path& file, std::span<const double> bins, double height,
                       SlotRunResult& r) {
  const std::string text = io::read_regular_file(file, kMaxProfilesBytes, "bed profiles", io::Links::refuse);
  if (text.empty() || text.back() != '\n') return false; // cut short: the writer ends every row
  // The file's 6 significant digits against the value it was written from.
  auto same6 = [](double file_value, double value) {
    return std::abs(file_value - value) <= 1e-5 * std::max(std::abs(value), 1e-9);
  };
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != kBedProfilesHeader) return false;
  while (std::getline(in, line)) {
    double t = 0, x = 0, h = 0;
    char c1 = 0, c2 = 0;
    std::istringstream row(line);
    if (!(row >> t >> c1 >> x >> c2 >> h) || c1 != ',' || c2 != ',' || !std::isfinite(t + x + h)) return false;
    if (!(row >> std::ws).eof()) return false; // nothing after h
    if (!(h >= 0 && h <= height * (1 + 1e-5))) return false; // a bank inside the slot
    if (r.profile_times.empty() || t != r.profile_times.back()) {
      if (r.profiles.size() >= r.samples.size()) return false; // more times than samples
      if (!r.profiles.empty() && r.profiles.back().size() != bins.size()) return false; // a time short of bins
      r.profile_times.push_back(t);
      r.profiles.emplace_back();
    }
    const std::size_t b = r.profiles.back().size();
    if (b >= bins.size() || !same6(x, bins[b])) return false; // the run's bins, in order, at every time
    r.profiles.back().push_back(h);
  }
  if (r.profiles.empty() || r.profiles.size() != r.samples.size() || r.profiles.back().size() != bins.size())
    return false;
  for (std::size_t k = 0; k < r.profiles.size(); ++k)
    if (!same6(r.profile_times[k], r.samples[k].t)) return false;
  r.x.assign(bins.begin(), bins.end());
  return true;
}

BalancedInlet balanced_inlet(const std::vector<double>& shares, double rate, std::size_t placed_inlet,
                             double placed_volume, double owed_volume, double dt) {
  BalancedInlet b;
  b.fluid_rate.resize(shares.size());
  double owed = (owed_volume + placed_volume) / dt; // m^3/s
  for (std::size_t k = 0; k < shares.size(); ++k) b.fluid_rate[k] = shares[k] * rate;
  for (std::size_t n = 0; n < shares.size() && owed > 0; ++n) {
    const std::size_t k = (placed_inlet + n) % shares.size();
    const double take = std::min(b.fluid_rate[k], owed);
    b.fluid_rate[k] -= take;
    owed -= take;
  }
  b.owed = owed * dt;
  return b;
}

SlotRunResult run_slot(const Case& c, const SlotRunOptions& opt) {
  SlotRun run(c, opt); // set-up: DEM engine and walls, fluid, inlet box, outputs
  if (!run.resume()) run.start();
  while (!run.finished()) {
    run.exchange_forces();   // fluid -> grains
    run.dem_substeps();
    run.remove_outflow();
    run.insert();
    run.exchange_fraction(); // grains -> fluid
    run.fluid_step();
    run.accumulate_flux();   // grains and fluid at the step's end
    run.sample_and_checkpoint();
  }
  return run.finish();
}

} // namespace propdune::cfd
