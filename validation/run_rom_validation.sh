#!/usr/bin/env bash
# ROM validation against the seed's slot cases: Table 8 cases 1-3 through `propdune equilibrium`
# and `propdune simulate` (t = 2 s), printed as a table beside the paper's reported trends, each
# checked. Usage: validation/run_rom_validation.sh [path/to/propdune]. Exit 1 if a trend fails.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../build/bin/propdune}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for k in 1 2 3; do
  "$bin" equilibrium --json "$here/table8-case$k.toml" > "$tmp/eq$k.json"
  "$bin" simulate --quiet "$here/table8-case$k.toml" --out "$tmp/sim$k" > /dev/null
done
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
rows = []
for k in (1, 2, 3):
    eq = json.load(open(f"{tmp}/eq{k}.json"))["equilibrium"]
    m = json.load(open(f"{tmp}/sim{k}/summary.json"))["final_metrics"]
    rows.append((k, eq["height_m"], eq["shear_velocity_m_per_s"], m["crest_height_m"],
                 m["build_angle_deg"], m["drawdown_angle_deg"]))
fmt = lambda v: "n/a" if v is None else f"{v:.4g}"
print("Seed Table 8 slot cases through the ROM (closure set 'default'), t = 2 s")
print(f"{'case':>4} {'h_eq (m)':>10} {'u*_eq (m/s)':>12} {'crest 2 s (m)':>14} {'build (deg)':>12} {'drawdown (deg)':>15}")
for r in rows:
    print(f"{r[0]:>4} {fmt(r[1]):>10} {fmt(r[2]):>12} {fmt(r[3]):>14} {fmt(r[4]):>12} {fmt(r[5]):>15}")
c1, c2, c3 = rows
ratio = c3[2] / c1[2]
checks = [
    ("case 3 bank above case 1 (seed 3.3 (1))", c3[1] > c1[1] and c3[3] > c1[3]),
    ("case 3 build and drawdown angles above case 1 (seed 3.3 (1))",
     None not in (c1[4], c3[4], c1[5], c3[5]) and c3[4] > c1[4] and c3[5] > c1[5]),
    # Case 2 differs from case 1 only in the restitution coefficients and the wall's sliding
    # friction, which no ROM closure reads: every ROM answer must be the same number (the seed
    # finds restitution has little effect; the ROM gives it none, and any drift is a closure
    # that started to read an input it does not model).
    ("case 2 identical to case 1 (the ROM reads neither restitution nor wall sliding friction)",
     c2[1:] == c1[1:]),
    (f"u*_3 / u*_1 = {ratio:.4f} > 1 (seed: 1.1236 from Eq. 27)", ratio > 1.0),
]
bad = 0
for name, ok in checks:
    print(("PASS " if ok else "FAIL ") + name)
    bad += not ok
sys.exit(1 if bad else 0)
PY
