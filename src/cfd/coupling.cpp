// Grain-fluid coupling: fluid fraction, Gidaspow drag, pressure force and reaction (see
// cfd/coupling.hpp).
#include "propdune/cfd/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

namespace propdune::cfd {

using dem::Vec3;

double drag_beta_over_solid(double eps_f, double slip, double d, double rho_f, double mu, DragForm form) {
  const double es = 1.0 - eps_f;
  auto ergun = [&] { return 150.0 * es * mu / (eps_f * d * d) + 1.75 * rho_f * slip / d; };
  auto wen_yu = [&] {
    const double x = eps_f * rho_f * d * slip / mu; // eps_f Re_s
    // C_D |dv|, finite at zero slip: 24 mu / (eps_f rho_f d) (1 + 0.15 x^0.687) below x = 1000
    const double cd_slip = x < 1000.0 ? 24.0 * mu / (eps_f * rho_f * d) * (1.0 + 0.15 * std::pow(x, 0.687))
                                      : 0.44 * slip;
    return 0.75 * cd_slip * rho_f / d * std::pow(eps_f, -1.65);
  };
  if (form == DragForm::gidaspow) return eps_f <= 0.8 ? ergun() : wen_yu();
  const double phi = 0.5 + std::atan(262.5 * (es - 0.2)) / std::numbers::pi;
  return (1.0 - phi) * wen_yu() + phi * ergun();
}

double sphere_slab_volume(double zc, double r, double z0, double z1) {
  // pi [r^2 t - t^3 / 3] is the volume below zc + t, less half the sphere; t clamped to [-r, r]
  auto below = [&](double z) {
    const double t = std::clamp(z - zc, -r, r);
    return std::numbers::pi * (r * r * t - t * t * t / 3.0);
  };
  return z1 > z0 ? below(z1) - below(z0) : 0.0;
}

namespace {
GrainStencil from_bilinear(const SlotFlow::Stencil& b) {
  GrainStencil g;
  g.n = 4;
  for (int a = 0; a < 4; ++a) {
    g.i[a] = b.i[a];
    g.j[a] = b.j[a];
    g.weight[a] = b.weight[a];
  }
  return g;
}
} // namespace

GrainStencil grain_stencil(const SlotFlow& flow, Grid grid, double x, double z, double r, GrainWeights weights) {
  if (weights == GrainWeights::bilinear) {
    switch (grid) {
    case Grid::cells: return from_bilinear(flow.cell_stencil(x, z));
    case Grid::x_faces: return from_bilinear(flow.u_stencil(x, z));
    case Grid::z_faces: return from_bilinear(flow.w_stencil(x, z));
    }
  }
  // Columns: x faces i = 1 .. nx-1 at i dx; cells and z faces at (i + 1/2) dx (as the bilinear
  // stencils, so the x weights are the same in both modes).
  const int nx = flow.nx(), nz = flow.nz();
  const double dx = flow.dx(), dz = flow.dz();
  const double fi = grid == Grid::x_faces ? std::clamp(x / dx, 1.0, nx - 1.0) : std::clamp(x / dx - 0.5, 0.0, nx - 1.0);
  const int i0 = std::min(static_cast<int>(fi), nx - 2);
  const double tx = fi - i0;
  // Rows: cells and x faces own the slabs [j dz, (j + 1) dz], j = 0 .. nz-1; the interior z faces
  // j = 1 .. nz-1 the dual slabs [(j - 1/2) dz, (j + 1/2) dz]. The end rows reach to infinity, so
  // the sphere's part outside the grid goes to the row it leaves by and the weights sum to 1.
  const bool dual = grid == Grid::z_faces;
  const int j_first = dual ? 1 : 0, j_last = nz - 1;
  const double offset = dual ? 0.5 : 0.0; // row j spans [(j - offset) dz, (j + 1 - offset) dz]
  auto row_of = [&](double zz) {
    const double f = std::floor(zz / dz + offset);
    return static_cast<int>(std::clamp(f, static_cast<double>(j_first), static_cast<double>(j_last)));
  };
  if (!std::isfinite(x) || !std::isfinite(z)) flow.cell_stencil(x, z); // throws, naming the point
  const int ja = row_of(z - r), jb = row_of(z + r);
  if (jb - ja + 1 > GrainStencil::max_rows)
    throw std::invalid_argument(fmt::format("cfd: a grain of diameter {:.3g} m spans {} rows of {:.3g} m: at most {} "
                                            "(coarser rows, or bilinear weights)",
                                            2 * r, jb - ja + 1, dz, GrainStencil::max_rows));
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  GrainStencil g;
  for (int j = ja; j <= jb; ++j) {
    const double lo = j == j_first ? -inf : (j - offset) * dz, hi = j == j_last ? inf : (j + 1 - offset) * dz;
    const double share = sphere_slab_volume(z, r, lo, hi) / volume;
    g.i[g.n] = i0, g.j[g.n] = j, g.weight[g.n] = (1 - tx) * share, ++g.n;
    g.i[g.n] = i0 + 1, g.j[g.n] = j, g.weight[g.n] = tx * share, ++g.n;
  }
  return g;
}

std::vector<double> fluid_fraction_field(const dem::Particles& p, const SlotFlow& flow, const CouplingSettings& s) {
  const int nx = flow.nx(), nz = flow.nz();
  const double vcell = flow.cell_volume();
  std::vector<double> es(static_cast<std::size_t>(nx * nz), 0.0);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double r = p.radius[k], v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const auto st = grain_stencil(flow, Grid::cells, p.x[k].x(), p.x[k].z(), r, s.weights);
    for (int a = 0; a < st.n; ++a) es[flow.cell(st.i[a], st.j[a])] += st.weight[a] * v / vcell;
  }
  std::vector<double> tmp(es.size());
  for (int pass = 0; pass < s.smoothing_passes; ++pass) {
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i < nx; ++i) {
        const double c = es[flow.cell(i, j)];
        double lap = 0; // reflecting boundaries: a missing neighbour counts as the cell itself
        lap += (i > 0 ? es[flow.cell(i - 1, j)] : c) - c;
        lap += (i < nx - 1 ? es[flow.cell(i + 1, j)] : c) - c;
        lap += (j > 0 ? es[flow.cell(i, j - 1)] : c) - c;
        lap += (j < nz - 1 ? es[flow.cell(i, j + 1)] : c) - c;
        tmp[flow.cell(i, j)] = c + 0.125 * lap;
      }
    es.swap(tmp);
  }
  for (double& e : es) e = 1.0 - std::min(e, s.max_solid_fraction);
  return es;
}

ExchangeTotals exchange(dem::Particles& p, SlotFlow& flow, const CouplingSettings& s, const Vec3& gravity) {
  ExchangeTotals tot;
  std::vector<double>& su = flow.source_u();
  std::vector<double>& sw = flow.source_w();
  std::fill(su.begin(), su.end(), 0.0);
  std::fill(sw.begin(), sw.end(), 0.0);
  const double rho = flow.settings().density, mu = flow.settings().viscosity;
  const double inv_v = 1.0 / flow.cell_volume();
  const int nx = flow.nx();
  double fluid_x = 0, fluid_z = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec3& x = p.x[k];
    const double r = p.radius[k], d = 2 * r, vol = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const auto su_st = grain_stencil(flow, Grid::x_faces, x.x(), x.z(), r, s.weights);
    const auto sw_st = grain_stencil(flow, Grid::z_faces, x.x(), x.z(), r, s.weights);
    double uf = 0, wf = 0;
    for (int a = 0; a < su_st.n; ++a) uf += su_st.weight[a] * flow.u(su_st.i[a], su_st.j[a]);
    for (int a = 0; a < sw_st.n; ++a) wf += sw_st.weight[a] * flow.w(sw_st.i[a], sw_st.j[a]);
    const Vec3 vf(uf, 0.0, wf);
    const Vec3 slip = vf - p.v[k];
    double eps_f = 0;
    if (s.weights == GrainWeights::bilinear) {
      eps_f = flow.fluid_fraction_at(x.x(), x.z());
    } else {
      const auto sc_st = grain_stencil(flow, Grid::cells, x.x(), x.z(), r, s.weights);
      for (int a = 0; a < sc_st.n; ++a) eps_f += sc_st.weight[a] * flow.fluid_fraction(sc_st.i[a], sc_st.j[a]);
    }
    const double b = drag_beta_over_solid(eps_f, slip.norm(), d, rho, mu, s.drag);
    const Vec3 drag = vol * b * slip;
    double dpdx, dpdz;
    flow.pressure_gradient(x.x(), x.z(), dpdx, dpdz);
    p.f_ext[k] = drag - vol * Vec3(dpdx, 0.0, dpdz) - vol * rho * gravity;
    tot.drag_on_grains += drag;
    tot.max_slip = std::max(tot.max_slip, slip.norm());
    if (!s.two_way) continue;
    for (int a = 0; a < su_st.n; ++a) {
      const double fx = -su_st.weight[a] * drag.x();
      su[static_cast<std::size_t>(su_st.j[a] * (nx + 1) + su_st.i[a])] += fx * inv_v;
      fluid_x += fx;
    }
    for (int a = 0; a < sw_st.n; ++a) {
      const double fz = -sw_st.weight[a] * drag.z();
      sw[static_cast<std::size_t>(sw_st.j[a] * nx + sw_st.i[a])] += fz * inv_v;
      fluid_z += fz;
    }
  }
  tot.drag_on_fluid = Vec3(fluid_x, 0.0, fluid_z);
  return tot;
}

} // namespace propdune::cfd
