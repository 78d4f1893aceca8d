// The DEM engine set up from a case (see dem/case_setup.hpp).
#include "propdune/dem/case_setup.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <omp.h>

namespace propdune::dem {

// ---------------------------------------------------------------------------------------------
// Engine setup from a case

EngineSetup engine_setup(const Case& c, double smallest_radius) {
  EngineSetup e;
  const DemSettings& d = c.dem;
  const bool shale = c.contacts.wall_material == "shale";
  e.materials = {{"proppant", c.proppant.density, d.young_modulus, d.poisson_ratio},
                 {shale ? "shale" : "plexiglass", shale ? 2600.0 : 1130.0, d.wall_young_modulus,
                  d.wall_poisson_ratio}};
  const Contacts& k = c.contacts;
  e.pp = {k.pp_restitution, k.pp_static_friction, k.pp_rolling_friction};
  e.pw = {k.pw_restitution, k.pw_static_friction, k.pw_rolling_friction};
  e.rolling_damping = d.rolling_damping;
  e.derived.rayleigh_time = rayleigh_time(e.materials[0], smallest_radius);
  e.derived.dt = d.time_step_fraction * e.derived.rayleigh_time;
  e.derived.skin = d.skin * 2 * smallest_radius;
  e.derived.threads = d.threads > 0 ? d.threads : omp_get_num_procs();
  if (d.time_step_fraction > 0.3)
    e.derived.warnings.push_back(fmt::format(
        "dem.time_step_fraction = {:.3g} is above 0.3 of the Rayleigh time ({:.3g} s): contacts may be under-resolved "
        "(the seed uses 0.21)", d.time_step_fraction, e.derived.rayleigh_time));
  Settings& s = e.settings;
  s.dt = e.derived.dt;
  s.skin = e.derived.skin;
  s.threads = e.derived.threads;
  s.gravity = Vec3(0, 0, -c.numerics.gravity);
  s.rolling = d.rolling_model == "epsd"   ? RollingModel::epsd
              : d.rolling_model == "none" ? RollingModel::none
                                          : RollingModel::constant_torque;
  return e;
}

System EngineSetup::make_system() const {
  System s(settings, materials);
  s.set_contact(0, 0, pp, rolling_damping);
  s.set_contact(0, 1, pw, rolling_damping);
  return s;
}

CaseRecord checkpoint_record(const Case& c, std::string_view run) {
  // Keys a resumed run may change: its results do not depend on them (dem.threads changes only
  // the order of a few sums, see dem/system.hpp; the next checkpoint time is in the checkpoint;
  // the case's name and description are labels).
  static constexpr std::string_view may_differ[] = {"dem.threads", "dem.checkpoint_interval", "case.name",
                                                    "case.description"};
  static constexpr std::string_view experiments[] = {"tilt", "roll", "bounce", "repose", "bedload"};
  CaseRecord r;
  for (const auto& p : c.resolved) {
    const std::string_view key = p.key;
    if (std::find(std::begin(may_differ), std::end(may_differ), key) != std::end(may_differ)) continue;
    const std::string_view table = key.substr(0, key.find('.'));
    if (table != run && std::find(std::begin(experiments), std::end(experiments), table) != std::end(experiments))
      continue; // another experiment's table
    r.emplace_back(p.key, p.value);
  }
  return r;
}

} // namespace propdune::dem
