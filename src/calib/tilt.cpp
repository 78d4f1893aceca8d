// Tilt test (seed Energies 2020, 13, 2099, section 2.1.1, Fig. 1): four grains glued under a
// plate on a slowly tilted plane; the sliding onset angle alpha gives mu_s = tan(alpha) for the
// grain-wall pair (see calib/experiments.hpp).
#include "propdune/calib/experiments.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "propdune/calib/lab_reduction.hpp"
#include "recorder.hpp"

namespace propdune::calib {

using dem::EngineSetup;
using dem::Vec3;
using dem::engine_setup;
using nlohmann::json;
using namespace detail;

namespace {
constexpr double settle = 0.02;     // s on the plane at start_angle before the ramp
constexpr double domain_half = 0.05; // m: the DEM domain's half-width around the block
// Steps between two looks at the displacement (the gravity turns by < 1e-3 deg between them).
constexpr long watch = 20;
} // namespace

TiltBuild build_tilt(const Case& c) {
  const double d = c.proppant.diameter(), r = 0.5 * d;
  TiltBuild b;
  b.engine = engine_setup(c, r);
  b.engine.settings.domain_lo = Vec3(-domain_half, -domain_half, -domain_half);
  b.engine.settings.domain_hi = Vec3(domain_half, domain_half, domain_half);
  b.engine.settings.threads = 1; // four grains: threads would only add synchronisation
  // The experiment runs in the plane's frame: the plane z = 0 is fixed and gravity turns about y
  // at the ramp's rate. A slowly tilting plate and a fixed plate under turning gravity differ by
  // the centrifugal and Euler accelerations (w^2 r and w' r: below 1e-6 g here). The frame matters
  // because the glued block does not rotate (dem::Group): on a plate that rotates under it, its
  // grains would slide at w r relative to the plate and mobilise friction from the start.
  b.plane.name = "tilting plane (its frame)";
  b.plane.material = 1;
  // Four equal grains at the corners of a square of side 2d, glued under the plate.
  for (auto [i, j] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) b.grains.emplace_back(i * d, j * d, r);
  b.radius = r;
  b.plate_mass = c.tilt.plate_mass;
  b.settle = settle;
  b.watch_steps = watch;
  b.total = settle + c.tilt.ramp_time;
  return b;
}

double tilt_angle_at(const Case& c, double settle_time, double time) {
  const TiltTest& t = c.tilt;
  const double rate = (t.end_angle - t.start_angle) / t.ramp_time;
  return t.start_angle + rate * std::clamp(time - settle_time, 0.0, t.ramp_time);
}

TiltResult tilt_result(const Case& c, double settle_time, double t_first, double t_slide) {
  TiltResult res;
  res.mu_s_given = c.contacts.pw_static_friction;
  res.slid = t_slide >= 0;
  if (res.slid) {
    const double t0 = std::max(settle_time, 2 * t_first - t_slide);
    res.onset_angle = tilt_angle_at(c, settle_time, t0);
    res.threshold_angle = tilt_angle_at(c, settle_time, t_slide);
    res.mu_s_measured = static_friction_from_tilt(res.onset_angle);
  }
  return res;
}

TiltResult run_tilt(const Case& c, const ExperimentOptions& opt) {
  const TiltBuild b = build_tilt(c);
  const EngineSetup& e = b.engine;
  dem::System s = e.make_system();
  const double d = 2 * b.radius, g = c.numerics.gravity;
  s.add_wall(b.plane);
  const int block = s.add_group({b.plate_mass});
  for (const auto& x : b.grains) s.add_particle(x, Vec3::Zero(), b.radius, 0, block);
  auto angle_at = [&](double time) { return tilt_angle_at(c, b.settle, time); };
  auto set_gravity = [&] {
    const double a = angle_at(s.time());
    s.mutable_settings().gravity = g * Vec3(std::sin(a), 0, -std::cos(a)); // down-slope is +x
  };
  Recorder rec(opt, c, "tilt", {"t_s", "angle_deg", "displacement_m", "speed_m_s"});
  const double total = b.total;
  const double dt_out = interval_or(c.dem.output_interval, total / default_outputs_per_run);
  const double dt_ck = interval_or(c.dem.checkpoint_interval, total / default_checkpoints_per_run);
  const double d_slide = c.tilt.slide_distance * d, d_first = d_slide / 8;
  double x_ref = 0, t_first = -1, t_slide = -1;
  auto centroid_x = [&] {
    double xc = 0;
    for (const auto& x : s.particles().x) xc += x.x();
    return xc / 4.0;
  };
  OutputClock clock;
  if (auto st = rec.resume(s, clock, dt_out, dt_ck)) {
    x_ref = state_number(*st, "x_ref");
    t_first = state_number(*st, "t_first");
    state_end(*st);
  }
  set_gravity();
  while (s.time() < total && t_slide < 0) {
    s.run(b.watch_steps);
    set_gravity();
    const double disp = centroid_x() - x_ref;
    if (s.time() <= b.settle) x_ref = centroid_x();
    if (t_first < 0 && disp > d_first) t_first = s.time();
    if (t_slide < 0 && disp > d_slide) t_slide = s.time();
    if (s.time() >= clock.next_out || t_slide >= 0) {
      rec.row({s.time(), angle_at(s.time()) * 180 / std::numbers::pi, disp, s.particles().v[0].norm()});
      rec.frame(s, c.dem.vtk);
      rec.progress(s.time(), total, "tilt");
      clock.next_out += dt_out;
    }
    rec.checkpoint_if_due(s, clock, dt_ck, [&] { return state_of(x_ref, t_first); });
  }
  rec.flush();
  const TiltResult res = tilt_result(c, b.settle, t_first, t_slide);
  json j = base_summary(c, e, "tilt");
  j["result"] = {{"mu_s_given", res.mu_s_given},  {"mu_s_measured", res.mu_s_measured},
                 {"slid", res.slid},              {"onset_angle_deg", res.onset_angle * 180 / std::numbers::pi},
                 {"threshold_angle_deg", res.threshold_angle * 180 / std::numbers::pi},
                 {"expected_angle_deg", std::atan(res.mu_s_given) * 180 / std::numbers::pi}};
  rec.summary(j);
  return res;
}

} // namespace propdune::calib
