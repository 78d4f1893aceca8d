// DEM hot loop benchmark (issue #3): a dense settled bed of about 6000 polydisperse spheres
// (0.5-0.8 mm, rho = 3223 kg/m^3, E = 5e6 Pa, nu = 0.25, mu_s = 0.6, CDT mu_r = 0.05, e = 0.53,
// dt = 20 % of the Rayleigh time) in a 10 mm x 10 mm box. The bed is settled once (not timed);
// each benchmark copies it and times steps. Reported: particle-steps per second ("items"), the
// bytes per particle with contact history, contacts per particle and list pairs per particle.
#include <random>

#include <benchmark/benchmark.h>

#include "propdune/dem/system.hpp"

namespace {
using namespace propdune::dem;

System make_bed() {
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
  s.run(static_cast<long>(0.2 / st.dt)); // fall and settle
  return s;
}

const System& settled_bed() {
  static const System bed = make_bed();
  return bed;
}

void BM_dem_settled_bed(benchmark::State& state) {
  System s = settled_bed();
  s.mutable_settings().threads = static_cast<int>(state.range(0));
  s.run(50); // warm the buffers
  const long steps0 = s.statistics().steps;
  for (auto _ : state) s.run(100);
  const double n = static_cast<double>(s.particles().size());
  state.SetItemsProcessed(static_cast<int64_t>(n * static_cast<double>(s.statistics().steps - steps0)));
  state.counters["particles"] = n;
  state.counters["bytes_per_particle"] = s.bytes_per_particle();
  state.counters["contacts_per_particle"] = static_cast<double>(s.statistics().contacts) / n;
  state.counters["list_pairs_per_particle"] = static_cast<double>(s.statistics().list_pairs) / n;
  state.counters["max_speed_m_s"] = s.rest_state().max_speed;
}
BENCHMARK(BM_dem_settled_bed)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace
