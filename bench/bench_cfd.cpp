// CFD-DEM coupling benchmarks (issue #4): one fluid step of the seed's slot grid (100 x 20 cells
// of 2.5 mm, k-epsilon, with a packed bed in the lower half so the pressure matrix has the
// bed's coefficients) and one exchange (fluid fraction + forces on 10^4 grains of 1.4 mm + the
// reaction). The DEM share of a slot run is BM_dem_settled_bed's loop; the whole-run split is
// bench/slot_timing.sh.
#include <random>

#include <benchmark/benchmark.h>

#include "propdune/cfd/coupling.hpp"
#include "propdune/cfd/slot_flow.hpp"

namespace {
using namespace propdune;

cfd::FlowSettings seed_slot() {
  cfd::FlowSettings s;
  s.length = 0.25;
  s.height = 0.05;
  s.aperture = 0.006;
  s.nx = 100;
  s.nz = 20;
  return s;
}

void develop(cfd::SlotFlow& f) {
  f.set_inlet(std::vector<double>(20, 0.28));
  std::vector<double> eps(2000, 1.0);
  for (int j = 0; j < 10; ++j)
    for (int i = 10; i < 90; ++i) eps[f.cell(i, j)] = 0.42;
  f.set_fluid_fraction(eps);
  for (int n = 0; n < 200; ++n) f.step(5e-4); // a developed flow over the bed
}

dem::Particles grains(std::size_t n) {
  dem::Particles p;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> X(0, 0.25), Y(0.0007, 0.0053), Z(0, 0.05), V(-0.1, 0.1);
  for (std::size_t k = 0; k < n; ++k) {
    p.x.emplace_back(X(rng), Y(rng), Z(rng));
    p.v.emplace_back(V(rng), V(rng), V(rng));
    p.f_ext.emplace_back(0, 0, 0);
    p.radius.push_back(0.7e-3);
  }
  return p;
}

void BM_cfd_fluid_step(benchmark::State& state) {
  cfd::SlotFlow f(seed_slot());
  develop(f);
  for (auto _ : state) benchmark::DoNotOptimize(f.step(5e-4));
  state.counters["cells"] = 2000;
}
BENCHMARK(BM_cfd_fluid_step)->Unit(benchmark::kMillisecond);

void BM_cfd_exchange(benchmark::State& state) {
  cfd::SlotFlow f(seed_slot());
  develop(f);
  dem::Particles p = grains(static_cast<std::size_t>(state.range(0)));
  const cfd::CouplingSettings cs;
  for (auto _ : state) {
    f.set_fluid_fraction(cfd::fluid_fraction_field(p, f, cs));
    benchmark::DoNotOptimize(cfd::exchange(p, f, cs, dem::Vec3(0, 0, -9.81)));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_cfd_exchange)->Arg(10000)->Unit(benchmark::kMillisecond);

} // namespace
