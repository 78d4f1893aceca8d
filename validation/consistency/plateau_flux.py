#!/usr/bin/env python3
"""The slot CFD-DEM run's plateau, read for the two levels' consistency check (docs/design.md
section 6): over the profile times in [t0, t1], the bins whose bed height is within `tol` of that
time's crest (the plateau), and their mean gap H - h, fluid flux per unit aperture and grain
fluxes (all, bed layer, suspension) from the run's bed_profiles.csv and grain_flux.csv, and the
pressure gradient -dp'/dx that drives the channel there (per interval the least-squares slope of
the top row's time-mean pressure over that time's plateau bins; the mean over the intervals). A
periodic bedload cell run at that gap and fluid flux should carry the bed layer's flux, at the
pressure gradient it reports.

usage: plateau_flux.py RUN_DIR --height H [--t0 S] [--t1 S] [--tol F] [--x-min M] [--segments N]
  --segments N: also the same figures in N equal lengths of x over the plateau (does the flow over
  it still develop along x?)
Only reads the two CSV files; prints the figures and the [bedload] keys of the matching cell."""
import argparse
import csv
import math
import os
import sys


def read(path):
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def gradients(picked, times):
    """Per profile time, -dp'/dx over the picked bins: the least-squares slope of the top row's
    time-mean pressure along x (at least 3 bins); empty for a run without top_pressure_pa."""
    out = []
    for t in times:
        pts = [(p[1], p[3]["top_pressure_pa"]) for p in picked if p[0] == t and "top_pressure_pa" in p[3]]
        if len(pts) < 3:
            continue
        xm = sum(x for x, _ in pts) / len(pts)
        pm = sum(q for _, q in pts) / len(pts)
        den = sum((x - xm) ** 2 for x, _ in pts)
        if den > 0:
            out.append(-sum((x - xm) * (q - pm) for x, q in pts) / den)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--height", type=float, required=True, help="slot height H, m")
    ap.add_argument("--t0", type=float, default=2.0, help="first profile time, s")
    ap.add_argument("--t1", type=float, default=3.0, help="last profile time, s")
    ap.add_argument("--tol", type=float, default=0.05, help="plateau: h >= (1 - tol) x crest")
    ap.add_argument("--x-min", type=float, default=0.0, help="ignore bins upstream of this x, m (inlet box)")
    ap.add_argument("--segments", type=int, default=0, help="also in N equal lengths of x over the plateau")
    a = ap.parse_args()
    prof = read(os.path.join(a.run_dir, "bed_profiles.csv"))
    flux = read(os.path.join(a.run_dir, "grain_flux.csv"))
    by_t = {}
    for r in prof:
        by_t.setdefault(r["t_s"], {})[r["x_m"]] = r["h_m"]
    fl = {(r["t_end_s"], r["x_m"]): r for r in flux}
    picked = []
    for t in sorted(by_t):
        if t < a.t0 - 1e-9 or t > a.t1 + 1e-9:
            continue
        h = by_t[t]
        crest = max(h.values())
        for x, hx in h.items():
            if x >= a.x_min and hx >= (1 - a.tol) * crest and (t, x) in fl:
                picked.append((t, x, hx, fl[(t, x)]))
    if not picked:
        sys.exit("no plateau bins in the window")
    n = len(picked)

    def stats(vals):
        m = sum(vals) / len(vals)
        sd = math.sqrt(sum((v - m) ** 2 for v in vals) / max(1, len(vals) - 1))
        return m, sd

    times = sorted({p[0] for p in picked})
    xs = sorted({p[1] for p in picked})
    gap = stats([a.height - p[2] for p in picked])
    qf = stats([p[3]["fluid_flux_m2_s"] for p in picked])
    qt = stats([p[3]["grain_flux_m2_s"] for p in picked])
    qb = stats([p[3]["bed_layer_flux_m2_s"] for p in picked])
    qs = stats([p[3]["suspended_flux_m2_s"] for p in picked])
    # the time series of the plateau's mean bed-layer flux, for its standard error (one value a row)
    per_t = [sum(p[3]["bed_layer_flux_m2_s"] for p in picked if p[0] == t) /
             sum(1 for p in picked if p[0] == t) for t in times]
    m_t, sd_t = stats(per_t)
    slopes = gradients(picked, times)
    print(f"plateau: {n} bin-times, {len(times)} profile times {times[0]:g}-{times[-1]:g} s, "
          f"x {xs[0]:.4g}-{xs[-1]:.4g} m (within {100 * a.tol:g} % of each crest)")
    print(f"  gap H - h              {gap[0] * 1e3:.3f} mm (sd {gap[1] * 1e3:.3f})")
    print(f"  fluid flux             {qf[0]:.4e} m^2/s (sd {qf[1]:.2e})")
    print(f"  grain flux, all        {qt[0]:.4e} m^2/s (sd {qt[1]:.2e})")
    print(f"  grain flux, bed layer  {qb[0]:.4e} m^2/s (sd {qb[1]:.2e}; "
          f"standard error over the {len(times)} intervals {sd_t / math.sqrt(len(times)):.2e})")
    print(f"  grain flux, suspension {qs[0]:.4e} m^2/s (sd {qs[1]:.2e})")
    if slopes:
        g = stats(slopes)
        print(f"  -dp'/dx                {g[0]:.0f} Pa/m (sd {g[1]:.0f} over {len(slopes)} intervals; "
              f"standard error {g[1] / math.sqrt(len(slopes)):.0f})")
    else:
        print("  -dp'/dx                not in this run's grain_flux.csv (no top_pressure_pa column)")
    if a.segments > 0:
        lo, hi = xs[0], xs[-1]
        width = (hi - lo) / a.segments if hi > lo else 1.0
        print(f"by x, {a.segments} equal lengths of the plateau:")
        for k in range(a.segments):
            seg = [p for p in picked if min(a.segments - 1, int((p[1] - lo) / width)) == k]
            if not seg:
                continue
            slopes_k = gradients(seg, times)
            g_k = f"{sum(slopes_k) / len(slopes_k):.0f} Pa/m" if slopes_k else "-"
            print(f"  x {lo + k * width:.4g}-{lo + (k + 1) * width:.4g} m: gap {stats([a.height - p[2] for p in seg])[0] * 1e3:.2f} mm, "
                  f"fluid {stats([p[3]['fluid_flux_m2_s'] for p in seg])[0]:.4e}, "
                  f"bed layer {stats([p[3]['bed_layer_flux_m2_s'] for p in seg])[0]:.4e} m^2/s, -dp'/dx {g_k} "
                  f"({len(seg)} bin-times)")
    print("the matching cell's [bedload] keys:")
    print(f'  gap = "{gap[0] * 1e3:.2f} mm"\n  drive = "flow-rate"\n  flow_rate = "{qf[0]:.4e} m2/s"')


if __name__ == "__main__":
    main()
