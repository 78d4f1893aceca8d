#!/usr/bin/env python3
"""The x-momentum budget of the slot CFD-DEM run's fluid over its plateau, from the interval means
of its VTK frames (docs/results.md section 5.6): per unit plan area, the mean over the fluid
columns whose centre lies in [x0, x1) and over the given frames, each frame's means being those
of the output interval that ends at it (mean_* fields of vtk/slot_NNNNN_fluid.vti; slot_run.cpp).

The fluid's terms (SlotFlow's momentum equation, include/propdune/cfd/slot_flow.hpp):
  pressure      -sum_j eps dp'/dx dz       dp'/dx centred between the neighbouring columns
  faces         sum_j rho eps lambda_w(u) u dz   the smooth faces' Churchill law as the solver's
  top wall      mu u_top / (dz / 2)        the molecular shear over half a cell, as the solver's
  growth        d/dx sum_j rho eps u^2 dz  centred, the advection of the mean flow along x
  drag          sum_j D_x dz               the fluid's drag on the grains (mean_drag_on_grains)
and the residual, pressure - faces - top wall - growth - drag: the part the means do not carry
(the mean of a product against the product of the means, the in-plane stress, the interval's
change). The drag and the grains' own pressure force -sum_j (1 - eps) dp'/dx dz (coupling.hpp:
each grain takes -V grad p') are split by distance below the bed surface (the top of the highest
layer one grain deep whose solid fraction over the column and the aperture is at least 0.3, from
the frame's grains, as fluid_columns.py takes it; higher than the packed-equivalent bed height of
bed_profiles.csv), counted in whole fluid rows: over the surface, the top 3 grains, 3-10 grains and
deeper. Frame k's means are those of the output interval ending at it. Reads the frames' raw
appended VTK arrays.

usage: plateau_budget.py RUN_DIR FRAMES X0 X1 [--aperture W] [--layer D] [--height H]"""
import math

from fluid_columns import darcy_smooth, frame_arguments, read_frame

SOLVER_TERMS = ("change", "advection", "diffusion", "drag", "friction", "pressure")
BANDS = ((0.0, math.inf, "over the surface"), (-3.0, 0.0, "top 3 grains"), (-10.0, -3.0, "3-10 grains deep"),
         (-math.inf, -10.0, "deeper than 10 grains"))


def bed_surface(P, R, x0, x1, aperture, layer, height):
    """The bed surface of the column [x0, x1) from the grains (fluid_columns.py's rule)."""
    nl = int(height / layer) + 1
    vol = [0.0] * nl
    for k in range(len(R)):
        if x0 <= P[3 * k] < x1 and 0 <= P[3 * k + 2] < height:
            vol[int(P[3 * k + 2] / layer)] += 4 / 3 * math.pi * R[k] ** 3
    top = max((l for l in range(nl) if vol[l] / ((x1 - x0) * layer * aperture) >= 0.3), default=-1)
    return (top + 1) * layer


def main():
    ap = frame_arguments(__doc__)
    ap.add_argument("--rows", action="store_true", help="print the solver's terms by distance from the surface")
    a = ap.parse_args()
    rho, mu = a.density, a.viscosity
    terms = {k: 0.0 for k in ("pressure", "faces", "top", "growth", "drag", "eps", "gap", "mixture")}
    own = {t: 0.0 for t in SOLVER_TERMS}  # the solver's own terms (mean_x_momentum_*)
    rows = {}  # by distance from the surface in cells: count, mean solid fraction, the terms' sums
    drag_band = [0.0] * len(BANDS)
    pres_band = [0.0] * len(BANDS)
    fluid_band = {t: [0.0] * len(BANDS) for t in SOLVER_TERMS}  # the solver's terms by band
    n = 0
    for fr in (int(v) for v in a.frames.split(",")):
        fluid, grains, (nx, nz, dx, dz) = read_frame(a.run_dir, fr)
        u, p = fluid["mean_fluid_velocity"], fluid["mean_pressure_dynamic"]
        eps, drag = fluid["mean_fluid_fraction"], fluid["mean_drag_on_grains"]
        solver = {t: fluid[f"mean_x_momentum_{t}"] for t in SOLVER_TERMS}

        def mflux(i):
            return sum(rho * eps[j * nx + i] * u[3 * (j * nx + i)] ** 2 * dz for j in range(nz))

        for i in range(1, nx - 1):
            if not a.x0 <= (i + 0.5) * dx < a.x1:
                continue
            zs = bed_surface(grains["Points"], grains["radius"], i * dx, (i + 1) * dx, a.aperture, a.layer, a.height)
            n += 1
            for j in range(nz):
                c = j * nx + i
                dpdx = (p[c + 1] - p[c - 1]) / (2 * dx)
                ux = u[3 * c]
                lam = darcy_smooth(abs(ux) * 2 * a.aperture * rho / mu) * abs(ux) / (4 * a.aperture)
                terms["pressure"] -= eps[c] * dpdx * dz
                terms["mixture"] -= dpdx * dz
                terms["faces"] += rho * eps[c] * lam * ux * dz
                terms["drag"] += drag[3 * c] * dz
                terms["eps"] += eps[c] * dz
                row = rows.setdefault(round(((j + 0.5) * dz - zs) / dz), [0, 0.0] + [0.0] * len(SOLVER_TERMS))
                row[0] += 1
                row[1] += 1.0 - eps[c]
                for t, name in enumerate(SOLVER_TERMS):
                    own[name] += solver[name][c] * dz
                    row[2 + t] += solver[name][c] * dz
                depth = ((j + 0.5) * dz - zs) / a.layer
                if depth > 0:
                    terms["gap"] += dz
                for b, (lo, hi, _) in enumerate(BANDS):
                    if lo <= depth < hi:
                        drag_band[b] += drag[3 * c] * dz
                        pres_band[b] -= (1 - eps[c]) * dpdx * dz
                        for name in SOLVER_TERMS:
                            fluid_band[name][b] += solver[name][c] * dz
            terms["top"] += mu * u[3 * ((nz - 1) * nx + i)] / (0.5 * dz)
            terms["growth"] += (mflux(i + 1) - mflux(i - 1)) / (2 * dx)
    if n == 0:
        raise SystemExit("no fluid column in [x0, x1) with neighbours on both sides")
    t = {k: v / n for k, v in terms.items()}
    res = t["pressure"] - t["faces"] - t["top"] - t["growth"] - t["drag"]
    print(f"x-momentum over x = {a.x0:g}-{a.x1:g} m, frames {a.frames} (interval means), per unit plan area, "
          f"mean of {n} column-frames:")
    print(f"  column: integral of eps dz {t['eps'] * 1e3:.2f} mm; fluid cells over the surface {t['gap'] * 1e3:.2f} mm; "
          f"-dp'/dx over the column's height {t['mixture'] / a.height:.0f} Pa/m")
    print(f"  fluid: pressure {t['pressure']:.1f} Pa = faces {t['faces']:.1f} + top wall {t['top']:.2f} + growth "
          f"{t['growth']:.1f} + drag on the grains {t['drag']:.1f} + residual {res:.1f}")
    o = {k: v / n for k, v in own.items()}
    print("  the solver's own terms (mean_x_momentum_*, the faces' means): "
          + ", ".join(f"{k} {v:.1f}" for k, v in o.items())
          + f" Pa; change - the others {o['change'] - sum(v for k, v in o.items() if k != 'change'):.2g}")
    if a.rows:
        print(f"  the solver's terms by distance from the bed surface in cells of {dz * 1e3:.4g} mm, Pa per row "
              "(mean over the column-frames that have the row): solid fraction; " + ", ".join(SOLVER_TERMS))
        for key in sorted(rows):
            r = rows[key]
            print(f"    {key:+3d} ({r[0]:3d}): {r[1] / r[0]:.3f}; " + ", ".join(f"{v / r[0]:7.2f}" for v in r[2:]))
    print("  on the grains, by distance below the bed surface (grain diameters): drag / pressure force, Pa;"
          " the fluid's own terms there: " + ", ".join(SOLVER_TERMS))
    for b, (_, _, name) in enumerate(BANDS):
        print(f"    {name:24s} {drag_band[b] / n:8.1f} / {pres_band[b] / n:8.1f};  "
              + ", ".join(f"{fluid_band[t][b] / n:6.1f}" for t in SOLVER_TERMS))
    print(f"    {'all':24s} {sum(drag_band) / n:8.1f} / {sum(pres_band) / n:8.1f}")


if __name__ == "__main__":
    main()
