// Rolling test (seed Energies 2020, 13, 2099, section 2.1.2, Figs 2-3): three grains between two
// plates, the lower one pulled; the force sensor on the upper plate gives mu_r by the torque
// balance and by seed Eq. 1 (calib/lab_reduction.hpp).
#include "propdune/calib/experiments.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "propdune/calib/lab_reduction.hpp"
#include "recorder.hpp"

namespace propdune::calib {

using dem::EngineSetup;
using dem::Vec3;
using dem::engine_setup;
using nlohmann::json;
using namespace detail;

namespace {
constexpr double settle = 0.03; // s: the upper plate comes to rest on the grains before the pull
// m: the DEM domain around the three grains (they roll a few mm; the plates are infinite)
constexpr double domain_half_xy = 0.05, domain_half_z = 0.01;
constexpr int grains = 3; // at the corners of an equilateral triangle under the plate
} // namespace

RollBuild build_roll(const Case& c) {
  const double d = c.proppant.diameter(), r = 0.5 * d;
  RollBuild b;
  b.engine = engine_setup(c, r);
  b.engine.settings.domain_lo = Vec3(-domain_half_xy, -domain_half_xy, -domain_half_z);
  b.engine.settings.domain_hi = Vec3(domain_half_xy, domain_half_xy, domain_half_z);
  b.engine.settings.threads = 1; // three grains
  const RollTest& t = c.roll;
  b.weight = t.plate_mass * c.numerics.gravity;
  b.lower.name = "pulled plate";
  b.lower.material = 1;
  b.lower.velocity = Vec3(t.plate_speed, 0, 0);
  b.lower.move_start = settle;
  b.upper.name = "upper plate (force sensor)";
  b.upper.material = 1;
  b.upper.point = Vec3(0, 0, d);
  b.upper.normal = Vec3(0, 0, -1);
  b.upper.mass = t.plate_mass;
  b.upper.load = b.weight; // its weight, along its normal (down)
  // Three grains at the corners of an equilateral triangle (side 3d, no grain-grain contact).
  for (int k = 0; k < grains; ++k) {
    const double a = 2 * std::numbers::pi * k / grains;
    b.grains.push_back(Vec3(std::cos(a), std::sin(a), 0) * (std::sqrt(3.0) * d) + Vec3(0, 0, r));
  }
  b.radius = r;
  b.settle = settle;
  b.total = settle + t.duration;
  b.average_from = settle + 0.5 * t.duration;
  return b;
}

RollResult roll_result(const Case& c, double sensor_force, double normal_load) {
  RollResult res;
  res.mu_r_given = c.contacts.pw_rolling_friction;
  res.plate_weight = normal_load;
  res.sensor_force = sensor_force;
  if (sensor_force > 0 && normal_load > 0) {
    const ContactForces f = plate_test_contact_forces(sensor_force, normal_load, grains);
    res.mu_r_torque_balance = rolling_friction_torque_balance(f);
    res.mu_r_eq1 = rolling_friction_eq1(f);
  }
  return res;
}

RollResult run_roll(const Case& c, const ExperimentOptions& opt) {
  const RollBuild b = build_roll(c);
  const EngineSetup& e = b.engine;
  dem::System s = e.make_system();
  const RollTest& t = c.roll;
  const double r = b.radius, W = b.weight;
  s.add_wall(b.lower);
  s.add_wall(b.upper);
  for (const auto& x : b.grains) s.add_particle(x, Vec3::Zero(), r, 0);
  Recorder rec(opt, c, "roll", {"t_s", "sensor_force_N", "normal_load_N", "mu_r_torque_balance", "mu_r_eq1"});
  const double total = b.total;
  const double dt_out = interval_or(c.dem.output_interval, total / default_outputs_per_run);
  const double dt_ck = interval_or(c.dem.checkpoint_interval, total / default_checkpoints_per_run);
  double sum = 0;
  long samples = 0;
  OutputClock clock;
  if (auto st = rec.resume(s, clock, dt_out, dt_ck)) {
    sum = state_number(*st, "sum");
    samples = st->pod<long>();
    if (samples < 0) st->fail("its state's 'samples' is negative");
    state_end(*st);
  }
  const double avg_from = b.average_from;
  // The plate on three grains is a mass on stiff springs whose contact damping is sized for the
  // grains' mass: it would ring for the whole test. The rig damps it: a dashpot on the plate's
  // vertical motion, critical for the grains' stiffness at the static load (quasi-static test).
  const auto pc = dem::pair_coefficients(e.materials[0], e.materials[1], e.pw);
  const double k_n = 1.5 * dem::hertz_k(pc.E_star, r) * std::sqrt(std::pow(W / 3 / dem::hertz_k(pc.E_star, r), 2.0 / 3.0));
  const double dashpot = 2.0 * std::sqrt(3.0 * k_n * t.plate_mass);
  while (s.time() < total) {
    s.mutable_walls()[1].load = W - dashpot * s.walls()[1].offset_velocity;
    s.step();
    // The sensor holds the upper plate in x: it reads the grains' pull on the plate.
    const double sensor = std::abs(s.wall_force(1).x());
    if (s.time() >= avg_from) {
      sum += sensor;
      ++samples;
    }
    if (s.time() >= clock.next_out) {
      const ContactForces f = plate_test_contact_forces(std::max(sensor, 1e-300), W, grains);
      rec.row({s.time(), sensor, -s.wall_force(1).z(), rolling_friction_torque_balance(f), rolling_friction_eq1(f)});
      rec.frame(s, c.dem.vtk);
      rec.progress(s.time(), total, "roll");
      clock.next_out += dt_out;
    }
    rec.checkpoint_if_due(s, clock, dt_ck, [&] { return state_of(sum, samples); });
  }
  rec.flush();
  const RollResult res = roll_result(c, samples ? sum / static_cast<double>(samples) : 0.0, W);
  json j = base_summary(c, e, "roll");
  j["result"] = {{"mu_r_given", res.mu_r_given},
                 {"mu_r_torque_balance", res.mu_r_torque_balance},
                 {"mu_r_seed_eq1", res.mu_r_eq1},
                 {"sensor_force_N", res.sensor_force},
                 {"plate_weight_N", W},
                 {"note", "seed Eq. 1 (F_s / 2 F_n) is half the torque balance of a grain rolling between two "
                          "plates with a rolling torque mu_r F_n R at each contact; see calib/lab_reduction.hpp"}};
  rec.summary(j);
  return res;
}

} // namespace propdune::calib
