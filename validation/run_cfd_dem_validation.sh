#!/usr/bin/env bash
# CFD-DEM validation against the seed's slot runs (section 3.3, Table 8, Figs 15-17): Table 8
# cases 1-3 in a smooth slot, case 1 with rough faces (JRC 10) and with a sieve-group size
# distribution, all vertical well.
# Bounded by default (CI, about 3 minutes on 2 cores): each case to t = 0.5 s; checks that hold
# at any time: the mass balance closes (inserted = in slot + flowed out, no leak), the bank grows,
# the crest stays below the roof.
# PROPDUNE_VALIDATION_FULL=1 runs the seed's 2 s (about 2.5 minutes per case on 2 cores) and also
# reports the seed's trends beside the runs (case 3 above case 1, case 2 within a few percent,
# rough and polydisperse at or slightly above smooth single-size; lower friction carries more
# proppant out): reported, not asserted, because the coarse model reproduces only some of them.
# PROPDUNE_VALIDATION_OUT=DIR keeps the run folders there.
# Usage: validation/run_cfd_dem_validation.sh [path/to/propdune]. Exit 1 if a check fails.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../build/bin/propdune}
if [[ -n "${PROPDUNE_VALIDATION_OUT:-}" ]]; then
  out=$PROPDUNE_VALIDATION_OUT
  mkdir -p "$out"
else
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
full=${PROPDUNE_VALIDATION_FULL:-0}
cases=(case1 case2 case3 case1-rough case1-polydisperse)
for c in "${cases[@]}"; do
  src=$here/cfd-dem/$c.toml
  if [[ "$full" != 1 ]]; then
    sed 's/^\[cfd\]/[cfd]\nend_time = "0.5 s"/' "$src" > "$out/$c.toml"
    src=$out/$c.toml
  fi
  "$bin" dem slot "$src" --out "$out/$c" --quiet > "$out/$c.log"
done
python3 - "$out" "$full" "${cases[@]}" <<'PY'
import json, sys
out, full, cases = sys.argv[1], sys.argv[2] == "1", sys.argv[3:]
S = {c: json.load(open(f"{out}/{c}/slot_summary.json")) for c in cases}
fmt = lambda v, f: "n/a" if v is None else format(v, f)
def late_mean(c, key):  # mean over the samples of the last 20 % of the run (the crest of one profile is noisy)
    smp = S[c]["samples"]
    t_end = smp[-1]["t_s"]
    v = [s[key] for s in smp if s["t_s"] >= 0.8 * t_end - 1e-9 and s[key] is not None]
    return sum(v) / len(v) if v else None
print("CFD-DEM slot runs, vertical well (seed Table 8, Figs 15-17): metrics of the bed profile at the end")
print("  (crest, build and drawdown: at the end / mean over the last 20 % of the run)")
print(f"  {'case':<20} {'t (s)':>6} {'crest (mm)':>13} {'h/H':>6} {'build (deg)':>11} {'drawdown':>11} {'out (g)':>8} {'grains':>7} {'wall (s)':>8}")
for c in cases:
    f, g = S[c]["final"], S[c]["grains"]
    print(f"  {c:<20} {f['t_s']:>6.3g} {1e3*f['crest_height_m']:>6.2f}/{1e3*late_mean(c, 'crest_height_m'):<6.2f} "
          f"{f['crest_fraction_of_H']:>6.3f} {fmt(f['build_angle_deg'], '5.1f')}/{fmt(late_mean(c, 'build_angle_deg'), '<5.1f')} "
          f"{fmt(f['drawdown_angle_deg'], '5.1f')}/{fmt(late_mean(c, 'drawdown_angle_deg'), '<5.1f')} "
          f"{1e3*S[c]['mass_balance_kg']['flowed_out']:>8.3f} {g['in_slot']:>7} {S[c]['performance']['wall_seconds']:>8.1f}")
checks = []
for c in cases:
    mb, g, smp = S[c]["mass_balance_kg"], S[c]["grains"], S[c]["samples"]
    checks.append((f"{c}: mass balance closes (inserted = in slot + out) and nothing leaks",
                   abs(mb["residual"]) <= 1e-9 * mb["inserted"] and g["leaked"] == 0
                   and g["inserted"] == g["in_slot"] + g["flowed_out"]))
    h = [s["crest_height_m"] for s in smp]
    half = len(h) // 2
    checks.append((f"{c}: the bank grows (crest at the end > crest at mid-run > 0)", h[-1] > h[half] > 0))
    H = float(next(r["value"] for r in S[c]["resolved_inputs"] if r["key"] == "slot.height"))
    checks.append((f"{c}: the crest stays below the roof", h[-1] < H))
if full:
    # The seed's trends (sections 3.3 and 5) are reported beside the runs, not asserted: the
    # coarse model reproduces some and not others (README, "CFD-DEM results").
    h = {c: late_mean(c, "crest_height_m") for c in cases}
    out_g = {c: S[c]["mass_balance_kg"]["flowed_out"] for c in cases}
    trends = [
        ("case 3 (higher friction) has a higher equilibrium height than case 1", h["case3"] > h["case1"]),
        ("case 2 (higher restitution) within a few percent (5 %) of case 1", abs(h["case2"] / h["case1"] - 1) < 0.05),
        ("rough wall at or slightly above smooth (> -1 %)", h["case1-rough"] > 0.99 * h["case1"]),
        ("polydisperse at or slightly above single size (> -1 %)", h["case1-polydisperse"] > 0.99 * h["case1"]),
        ("case 1 (lower friction) carries more proppant out of the slot than case 3", out_g["case1"] > out_g["case3"]),
    ]
    print("  seed trends (crest, mean over the last 20 %% of %.3g s, relative to case 1):" % S["case1"]["final"]["t_s"])
    for c in cases[1:]:
        print(f"    {c:<20} {100 * (h[c] / h['case1'] - 1):+6.2f} %")
    for n, ok in trends: print(f"  [{'agrees' if ok else 'differs'}] {n}")
bad = [n for n, ok in checks if not ok]
for n, ok in checks: print(f"  [{'ok' if ok else 'FAIL'}] {n}")
sys.exit(1 if bad else 0)
PY
