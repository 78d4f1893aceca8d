// Bounce test (seed Energies 2020, 13, 2099, section 2.1.3, Fig. 4): a grain dropped on a 45 deg
// plate; its landing points at two depths below the impact give the restitution e by seed
// Eqs 2-4 (calib/lab_reduction.hpp), reported beside the direct normal-speed ratio.
#include "propdune/calib/experiments.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include <fmt/format.h>

#include "propdune/calib/lab_reduction.hpp"
#include "propdune/core/error.hpp"
#include "recorder.hpp"

namespace propdune::calib {

using dem::EngineSetup;
using dem::Vec3;
using dem::engine_setup;
using nlohmann::json;
using namespace detail;

namespace {
// The duration of a Hertz impact, t_c = 2.9432 d_max / v_n with d_max the largest overlap
// (Johnson 1985, section 11.4), resolved in at least this many steps.
constexpr double hertz_duration_factor = 2.9432;
constexpr int steps_per_contact = 60;
constexpr double margin = 0.05;     // m: the DEM domain around the grain's path
constexpr double time_margin = 0.01; // s: run past the deeper landing's free-fall time
} // namespace

BounceBuild build_bounce(const Case& c) {
  const double d = c.proppant.diameter(), r = 0.5 * d;
  const BounceTest& b = c.bounce;
  BounceBuild out{engine_setup(c, r), {}, Vec3::Zero(), r, 0.0};
  EngineSetup& e = out.engine;
  const double g = c.numerics.gravity;
  // The grain's path: it falls H, rebounds, and crosses the depths H1 and H2 below the impact.
  const double reach = 4 * (b.drop_height + b.depth2) + margin;
  e.settings.domain_lo = Vec3(-margin, -margin, -b.depth2 - margin);
  e.settings.domain_hi = Vec3(reach, margin, b.drop_height + margin);
  e.settings.skin = std::max(e.settings.skin, 10 * d); // one grain: a wide skin means few rebuilds
  e.settings.threads = 1;
  {
    // The Rayleigh criterion keeps the integration stable, not one impact accurate: at V0 the
    // Hertz contact lasts t_c = 2.94 d_max / v_n (Johnson 1985, 11.4); resolve it in >= 60 steps
    // (at 13 steps per contact the rebound of e = 0.24 comes out 6 % low).
    const double v_n = std::sqrt(2 * g * b.drop_height) * std::cos(b.plate_angle);
    const auto pc = dem::pair_coefficients(e.materials[0], e.materials[1], e.pw);
    const double m = e.materials[0].density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double d_max = std::pow(15.0 * m * v_n * v_n / (16.0 * pc.E_star * std::sqrt(r)), 0.4);
    const double t_c = hertz_duration_factor * d_max / v_n;
    if (t_c / steps_per_contact < e.settings.dt) {
      e.derived.warnings.push_back(fmt::format("bounce: time step {:.3g} s lowered to {:.3g} s to resolve the {:.3g} s "
                                               "impact in {} steps", e.settings.dt, t_c / steps_per_contact, t_c, steps_per_contact));
      e.settings.dt = e.derived.dt = t_c / steps_per_contact;
    }
  }
  const double th = b.plate_angle;
  dem::Wall& plate = out.plate;
  plate.name = "inclined plate";
  plate.material = 1;
  plate.normal = Vec3(std::sin(th), 0, std::cos(th)); // rebound towards +x
  plate.u_axis = Vec3(std::cos(th), 0, -std::sin(th));
  plate.half_u = plate.half_w = 3 * d; // a small plate: the grain cannot come back to it
  const double z_contact = r / std::cos(th); // centre height at first touch, on the line x = 0
  out.start = Vec3(0, 0, z_contact + b.drop_height);
  out.duration = std::sqrt(2 * b.drop_height / g) + 4 * std::sqrt(2 * (b.depth2 + b.drop_height) / g) + time_margin;
  return out;
}

BounceResult run_bounce(const Case& c, const ExperimentOptions& opt) {
  const BounceTest& b = c.bounce;
  BounceBuild build = build_bounce(c);
  const EngineSetup& e = build.engine;
  const double g = c.numerics.gravity;
  const double th = b.plate_angle;
  dem::System s = e.make_system();
  const dem::Wall& plate = build.plate;
  s.add_wall(plate);
  s.add_particle(build.start, Vec3::Zero(), build.radius, 0);
  Recorder rec(opt, c, "bounce", {"t_s", "x_m", "z_m", "vx_m_s", "vz_m_s"});
  const double total = build.duration;
  const double dt_out = interval_or(c.dem.output_interval, total / default_outputs_per_run);
  bool touched = false, left = false;
  Vec3 x_c = Vec3::Zero(), v_in = Vec3::Zero(), v_out = Vec3::Zero();
  std::optional<double> S1, S2;
  double next_out = s.time() + dt_out;
  while (s.time() < total && !S2) {
    const Vec3 x_prev = s.particles().x[0], v_prev = s.particles().v[0];
    s.step();
    if (s.particles().size() == 0) break;
    const Vec3& x = s.particles().x[0];
    const bool in_contact = s.statistics().contacts > 0;
    if (in_contact && !touched) {
      touched = true;
      v_in = v_prev;
    }
    if (touched && !in_contact && !left) {
      left = true;
      x_c = x; // the virtual lab's collision position (centre at the end of the contact)
      v_out = s.particles().v[0];
    }
    if (left) {
      auto crossing = [&](double depth) -> std::optional<double> {
        const double z = x_c.z() - depth;
        if (x_prev.z() > z && x.z() <= z) {
          const double f = (x_prev.z() - z) / (x_prev.z() - x.z());
          return x_prev.x() + f * (x.x() - x_prev.x()) - x_c.x();
        }
        return std::nullopt;
      };
      if (!S1) S1 = crossing(b.depth1);
      if (!S2) S2 = crossing(b.depth2);
    }
    if (s.time() >= next_out) {
      rec.row({s.time(), x.x(), x.z(), s.particles().v[0].x(), s.particles().v[0].z()});
      rec.frame(s, c.dem.vtk);
      rec.progress(s.time(), total, "bounce");
      next_out += dt_out;
    }
  }
  rec.flush();
  if (!S1 || !S2)
    throw SolverError(fmt::format("bounce: the grain did not reach both landing depths ({} and {} m) within {:.3g} s "
                                  "(touched the plate: {}, left it: {})",
                                  b.depth1, b.depth2, total, touched, left));
  BounceResult res;
  res.e_given = c.contacts.pw_restitution;
  res.H = b.drop_height;
  res.H1 = b.depth1;
  res.H2 = b.depth2;
  res.S1 = *S1;
  res.S2 = *S2;
  const BounceReduction red = reduce_bounce({res.H, res.H1, res.H2, res.S1, res.S2, th, g});
  res.V0 = red.V0;
  res.Vx = red.Vx;
  res.Vy = red.Vy;
  res.e_measured = red.e;
  res.e_direct = v_out.dot(plate.normal) / -v_in.dot(plate.normal);
  json j = base_summary(c, e, "bounce");
  j["result"] = {{"e_given", res.e_given}, {"e_measured_eqs_2_4", res.e_measured}, {"e_direct", res.e_direct},
                 {"H_m", res.H},           {"H1_m", res.H1},                      {"H2_m", res.H2},
                 {"S1_m", res.S1},         {"S2_m", res.S2},                      {"V0_m_s", res.V0},
                 {"Vx_m_s", res.Vx},       {"Vy_m_s", res.Vy}};
  rec.summary(j);
  return res;
}

} // namespace propdune::calib
