// DEM hot loop benchmark (issue #3): a dense settled bed of about 6000 polydisperse spheres
// (0.5-0.8 mm, rho = 3223 kg/m^3, E = 5e6 Pa, nu = 0.25, mu_s = 0.6, CDT mu_r = 0.05, e = 0.53,
// dt = 20 % of the Rayleigh time) in a 10 mm x 10 mm box. The bed is settled once (not timed);
// each benchmark copies it and times steps. Reported: particle-steps per second ("items"), the
// bytes per particle with contact history, contacts per particle, list pairs per particle and
// list rebuilds per 1000 steps.
//
// Settling: the grains fall from a loose lattice 34 mm high into a bed about 18 mm high. The
// column has landed and compacted after 0.1 s; what is left is the slow decay of rattling
// grains. That tail is cut short by quenching: 5 times, all velocities are set to zero and the
// bed relaxes for 300 steps (2 ms), all at the real settings: 16,000 steps instead of the 29,000
// of 0.2 s. The bed matches one settled for 0.2 s: 2.23 contacts and 3.48 list pairs per grain
// (against 2.25 and 3.49), a mean kinetic energy of 1e-13 J per grain (0.6 mm/s; 2e-13 J after
// 0.2 s), and in both a few grains creeping into voids at 2-5 cm/s, which set the rebuild rate
// (5-8 per 1000 steps).
// PROPDUNE_BENCH_DEM_BED=file keeps the settled bed in a checkpoint (written if missing, read if
// present), so that variants of the engine can be timed on the very same bed (it is the engine's
// state: remove it when the engine's state layout changes).
#include <cstdlib>
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "propdune/dem/system.hpp"

namespace {
using namespace propdune::dem;

System empty_box() {
  const Material grain{"ceramic", 3223.0, 5e6, 0.25};
  const Material wall{"plexiglass", 1130.0, 5e6, 0.3};
  Settings st;
  st.dt = 0.2 * rayleigh_time(grain, 0.25e-3);
  st.skin = 0.1e-3;
  st.threads = 1;
  st.rolling = RollingModel::constant_torque;
  st.domain_lo = Vec3(-1e-3, -1e-3, -1e-3);
  st.domain_hi = Vec3(11e-3, 11e-3, 60e-3);
  System s(st, {grain, wall});
  s.set_contact(0, 0, {0.53, 0.6, 0.05});
  s.set_contact(0, 1, {0.53, 0.6, 0.05});
  const double L = 10e-3;
  auto add_wall = [&](Vec3 p, Vec3 n, Vec3 u) {
    Wall w;
    w.material = 1;
    w.point = p;
    w.normal = n;
    w.u_axis = u;
    s.add_wall(w);
  };
  add_wall(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0));
  add_wall(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  add_wall(Vec3(L, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0));
  add_wall(Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 0, 0));
  add_wall(Vec3(0, L, 0), Vec3(0, -1, 0), Vec3(1, 0, 0));
  return s;
}

System make_bed() {
  System s = empty_box();
  const char* cache = std::getenv("PROPDUNE_BENCH_DEM_BED");
  if (cache && std::filesystem::exists(cache)) {
    s.read_checkpoint(cache);
    return s;
  }
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  const double a = 0.82e-3; // lattice spacing > largest diameter
  int n = 0;
  for (int k = 0; n < 6000; ++k)
    for (int j = 0; j < 12 && n < 6000; ++j)
      for (int i = 0; i < 12 && n < 6000; ++i, ++n) {
        const double r = 0.25e-3 + 0.15e-3 * u(rng);
        s.add_particle(Vec3((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a) +
                           Vec3(u(rng) - 0.5, u(rng) - 0.5, 0) * 0.02e-3,
                       Vec3::Zero(), r, 0);
      }
  s.mutable_settings().threads = 2;
  s.run(static_cast<long>(0.1 / s.settings().dt)); // fall and compact
  for (int quench = 0; quench < 5; ++quench) {     // and come to rest
    auto& p = s.mutable_particles();
    for (auto& v : p.v) v.setZero();
    for (auto& w : p.w) w.setZero();
    s.run(300);
  }
  if (cache) s.write_checkpoint(cache);
  return s;
}

const System& settled_bed() {
  static const System bed = make_bed();
  return bed;
}

void BM_dem_settled_bed(benchmark::State& state) {
  System s = settled_bed();
  s.mutable_settings().threads = static_cast<int>(state.range(0));
  s.run(50); // warm the caches and the thread layout
  const long steps0 = s.statistics().steps, rebuilds0 = s.statistics().rebuilds;
  for (auto _ : state) s.run(100);
  const double n = static_cast<double>(s.particles().size());
  state.SetItemsProcessed(static_cast<int64_t>(n * static_cast<double>(s.statistics().steps - steps0)));
  state.counters["particles"] = n;
  state.counters["bytes_per_particle"] = s.bytes_per_particle();
  state.counters["contacts_per_particle"] = static_cast<double>(s.statistics().contacts) / n;
  state.counters["list_pairs_per_particle"] = static_cast<double>(s.statistics().list_pairs) / n;
  state.counters["rebuilds_per_kstep"] =
      1000.0 * static_cast<double>(s.statistics().rebuilds - rebuilds0) / static_cast<double>(s.statistics().steps - steps0);
  state.counters["max_speed_m_s"] = s.rest_state().max_speed;
}
BENCHMARK(BM_dem_settled_bed)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace
