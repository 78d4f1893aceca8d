#!/usr/bin/env python3
"""The slot CFD-DEM run's fluid over its plateau, by distance from the bed surface (docs/results.md
section 5.3): for the fluid columns whose centre lies in [x0, x1) in the given VTK frames, the bed
surface from the grains (the top of the highest layer one diameter deep whose solid fraction over
the column's width and the aperture is at least 0.3, as the slot run's bed profile takes it), and
per fluid cell its interstitial velocity u, solid fraction 1 - eps and k-epsilon eddy viscosity
nu_t = 0.09 k^2 / epsilon (0 in a laminar run), averaged by its distance
from that surface in whole cells; then the pressure gradient -dp'/dx over those columns (the
least-squares slope of p' along x in each row that is open fluid, eps > 0.99, in all of them;
the mean over such rows and the frames), the figure a bedload cell at the plateau's gap and fluid
flux reports as its pressure_gradient_pa_per_m (a frame's p' carries the projection's pulses:
grain_flux.csv's time-mean top_pressure_pa, through plateau_flux.py, is the steadier figure);
and two terms of the columns' x-momentum budget per unit plan area, means over the frames: the
slot faces' friction on the fluid, the integral of rho eps lambda_w(u) u dz over the whole column
(lambda_w = f |u| / (4 W), f the smooth faces' Churchill factor rescaled to 96/Re as
closures::darcy_friction_slot), and the growth of the momentum flux along the columns,
d/dx of the integral of rho eps u^2 dz between the first and the last column (with the flux
itself: their ratio is the length over which the flow is still developing). What the pressure
gradient puts into a column, G times the integral of eps dz (printed too), less these two, goes
to the grains' drag and the top wall. Reads the frames' raw appended VTK arrays only.

usage: fluid_columns.py RUN_DIR FRAMES X0 X1 [--aperture W] [--layer D] [--height H]
  FRAMES: comma-separated frame numbers (vtk/slot_NNNNN_*.vt?)"""
import argparse
import math
import os
import re
import struct


def appended_arrays(path):
    """The Float64 arrays of a VTK XML file with raw appended data, and its header."""
    with open(path, "rb") as f:
        b = f.read()
    at = b.index(b"<AppendedData")
    head, start = b[:at], b.index(b"_", at) + 1
    arrays = {}
    for m in re.finditer(rb'type="Float64" Name="([^"]+)" NumberOfComponents="(\d+)" format="appended" offset="(\d+)"', head):
        off = int(m.group(3))
        n = struct.unpack("<Q", b[start + off:start + off + 8])[0]
        arrays[m.group(1).decode()] = struct.unpack("<%dd" % (n // 8), b[start + off + 8:start + off + 8 + n])
    return head, arrays


def read_frame(run_dir, frame):
    """A slot run's VTK frame: its fluid arrays, its grain arrays and the grid (nx, nz, dx, dz)."""
    stem = os.path.join(run_dir, "vtk", f"slot_{frame:05d}")
    head, fluid = appended_arrays(stem + "_fluid.vti")
    ext = [int(v) for v in re.search(rb'WholeExtent="([^"]+)"', head).group(1).split()]
    sp = [float(v) for v in re.search(rb'Spacing="([^"]+)"', head).group(1).split()]
    _, grains = appended_arrays(stem + "_grains.vtu")
    return fluid, grains, (ext[1], ext[5], sp[0], sp[2])


def darcy_smooth(re):
    """Churchill's (1977) Darcy factor of smooth walls, laminar term rescaled to 96/Re."""
    re = max(re, 1e-3)
    a = (2.457 * math.log(1 / (7 / re) ** 0.9)) ** 16
    b = (37530 / re) ** 16
    return 8 * ((12 / re) ** 12 + (a + b) ** -1.5) ** (1 / 12)


def frame_arguments(doc):
    """The command line of the frame readers: the run, its frames, the columns and the slot's data."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("frames")
    ap.add_argument("x0", type=float)
    ap.add_argument("x1", type=float)
    ap.add_argument("--aperture", type=float, default=0.006, help="slot aperture W, m")
    ap.add_argument("--layer", type=float, default=1.4e-3, help="layer depth for the surface (the grain), m")
    ap.add_argument("--height", type=float, default=0.05, help="slot height H, m")
    ap.add_argument("--density", type=float, default=1000.0, help="fluid density, kg/m^3")
    ap.add_argument("--viscosity", type=float, default=1e-3, help="fluid viscosity, Pa s")
    return ap


def main():
    a = frame_arguments(__doc__).parse_args()
    acc = {}
    gradients = []  # per frame: -dp'/dx over the open rows, Pa/m
    budget = []  # per frame: (integral of eps dz, faces' friction, momentum-flux growth)
    for fr in (int(v) for v in a.frames.split(",")):
        fluid, grains, (nx, nz, dx, dz) = read_frame(a.run_dir, fr)
        P, R = grains["Points"], grains["radius"]
        u, eps, tke, dis = fluid["fluid_velocity"], fluid["fluid_fraction"], fluid["k"], fluid["epsilon"]
        cols = [i for i in range(nx) if a.x0 <= (i + 0.5) * dx < a.x1]
        slopes = []
        for j in range(nz):
            if len(cols) < 2 or min(eps[j * nx + i] for i in cols) <= 0.99:
                continue
            xs = [(i + 0.5) * dx for i in cols]
            ps = [fluid["pressure_dynamic"][j * nx + i] for i in cols]
            xm, pm = sum(xs) / len(xs), sum(ps) / len(ps)
            slopes.append(-sum((x - xm) * (q - pm) for x, q in zip(xs, ps)) / sum((x - xm) ** 2 for x in xs))
        if slopes:
            gradients.append(sum(slopes) / len(slopes))
        if len(cols) >= 2:
            rho, nu = a.density, a.viscosity / a.density
            faces = eps_int = 0.0
            for i in cols:
                for j in range(nz):
                    c = j * nx + i
                    ux = u[3 * c]
                    lam = darcy_smooth(abs(ux) * 2 * a.aperture / nu) * abs(ux) / (4 * a.aperture)
                    faces += rho * eps[c] * lam * ux * dz
                    eps_int += eps[c] * dz

            def momentum_flux(i):
                return sum(rho * eps[j * nx + i] * u[3 * (j * nx + i)] ** 2 * dz for j in range(nz))

            growth = (momentum_flux(cols[-1]) - momentum_flux(cols[0])) / ((cols[-1] - cols[0]) * dx)
            budget.append((eps_int / len(cols), faces / len(cols), growth,
                           sum(momentum_flux(i) for i in cols) / len(cols)))
        nl = int(a.height / a.layer) + 1
        for i in range(nx):
            if not a.x0 <= (i + 0.5) * dx < a.x1:
                continue
            vol = [0.0] * nl
            for k in range(len(R)):
                if i * dx <= P[3 * k] < (i + 1) * dx and 0 <= P[3 * k + 2] < a.height:
                    vol[int(P[3 * k + 2] / a.layer)] += 4 / 3 * math.pi * R[k] ** 3
            top = max((l for l in range(nl) if vol[l] / (dx * a.layer * a.aperture) >= 0.3), default=-1)
            zs = (top + 1) * a.layer
            for j in range(nz):
                key = round(((j + 0.5) * dz - zs) / dz)
                s = acc.setdefault(key, [0, 0.0, 0.0, 0.0])
                c = j * nx + i
                s[0] += 1
                s[1] += u[3 * c]
                s[2] += 1 - eps[c]
                s[3] += 0.09 * tke[c] ** 2 / dis[c] if dis[c] > 0 else 0.0
        cell = dz
    print(f"fluid over x = {a.x0:g}-{a.x1:g} m, frames {a.frames}: by distance from the bed surface "
          f"in cells of {cell * 1e3:.4g} mm")
    for key in sorted(acc):
        n, su, sf, sn = acc[key]
        print(f"  {key:+3d} cells ({key * cell * 1e3:+6.2f} mm): u {su / n:.3f} m/s, solid fraction {sf / n:.3f}, "
              f"nu_t {sn / n:.2e} m^2/s ({n} cells)")
    if gradients:
        print(f"-dp'/dx over the open rows: {sum(gradients) / len(gradients):.0f} Pa/m (frames: "
              + ", ".join(f"{g:.0f}" for g in gradients) + ")")
    if budget:
        m = [sum(b[k] for b in budget) / len(budget) for k in range(4)]
        print(f"per unit plan area, mean of {len(budget)} frames: integral of eps dz {m[0] * 1e3:.2f} mm; "
              f"faces' friction {m[1]:.1f} Pa; growth of the momentum flux along x {m[2]:.1f} Pa "
              f"(the momentum flux, integral of rho eps u^2 dz, {m[3]:.1f} Pa m: it changes by its own size "
              f"over {m[3] / m[2] if m[2] else float('inf'):.2g} m)")


if __name__ == "__main__":
    main()
