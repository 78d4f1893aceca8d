#!/usr/bin/env bash
# DEM validation against the seed's calibration (section 2): the four virtual lab tests return
# the coefficients they were given (seed Table 1 walls), and the collapse-test sweep of Table 5.
# Bounded by default (CI): a 10 mm column and three (mu_s, mu_r) pairs; the trends are checked
# (the angle rises with mu_r, and depends less on mu_s). PROPDUNE_VALIDATION_FULL=1 runs the 12
# pairs of Table 5 at the default 20 mm column instead (about 40 minutes on 2 cores) and prints
# the table beside the seed's.
# Usage: validation/run_dem_validation.sh [path/to/propdune]. Exit 1 if a check fails.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../build/bin/propdune}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
case_file=$here/dem/repose-table5.toml
"$bin" dem tilt "$here/../examples/dem/calibration-plexiglass.toml" --out "$tmp/tilt" --quiet
"$bin" dem roll "$here/../examples/dem/calibration-plexiglass.toml" --out "$tmp/roll" --quiet
"$bin" dem bounce "$here/../examples/dem/calibration-plexiglass.toml" --out "$tmp/bounce" --quiet
if [[ "${PROPDUNE_VALIDATION_FULL:-0}" == 1 ]]; then
  "$bin" calibrate repose-sweep "$case_file" --out "$tmp/sweep" --quiet
else
  sed -e 's/^column_height = .*/column_height = "0.01 m"/' -e 's/^column_width = .*/column_width = "0.01 m"/' \
      -e 's/^cell_length = .*/cell_length = "0.04 m"/' "$case_file" > "$tmp/repose-small.toml"
  "$bin" calibrate repose-sweep "$tmp/repose-small.toml" --mu-s 0.6 --mu-r 0.005 0.05 --out "$tmp/sweep" --quiet
  "$bin" calibrate repose-sweep "$tmp/repose-small.toml" --mu-s 0.3 --mu-r 0.05 --out "$tmp/sweep" --quiet
fi
python3 - "$tmp" <<'PY'
import csv, json, sys
tmp = sys.argv[1]
res = lambda name: json.load(open(f"{tmp}/{name}/{name}_summary.json"))["result"]
t, r, b = res("tilt"), res("roll"), res("bounce")
print("Virtual lab tests (seed 2.1), proppant on plexiglass in air (seed Table 1):")
print(f"  tilt   mu_s  given {t['mu_s_given']:.4f}  measured {t['mu_s_measured']:.4f}  (onset {t['onset_angle_deg']:.3f} deg, atan {t['expected_angle_deg']:.3f})")
print(f"  roll   mu_r  given {r['mu_r_given']:.3g}  measured {r['mu_r_torque_balance']:.3g} (torque balance), {r['mu_r_seed_eq1']:.3g} (seed Eq. 1)")
print(f"  bounce e     given {b['e_given']:.4f}  measured {b['e_measured_eqs_2_4']:.4f} (Eqs 2-4)")
sweep = json.load(open(f"{tmp}/sweep/sweep.json"))["runs"]
# The second bounded sweep call rewrites sweep.json with its own pairs: read every saved run.
import glob, os
runs = {}
for f in glob.glob(f"{tmp}/sweep/runs/*.json"):
    j = json.load(open(f)); runs[(j["mu_s"], j["mu_r"])] = j
print("Collapse test (seed Table 5): angle of repose by Eq. 5 / surface fit (deg), seed value, measured 24.22")
seed = {(0.6,0.005):17.05,(0.5,0.005):16.69,(0.4,0.005):15.99,(0.3,0.005):15.64,(0.6,0.01):18.43,(0.5,0.01):18.09,
        (0.4,0.01):17.74,(0.3,0.01):17.05,(0.6,0.05):24.39,(0.5,0.05):23.75,(0.4,0.05):23.43,(0.3,0.05):23.11}
for k in sorted(runs):
    j = runs[k]
    print(f"  mu_s {k[0]:.2f} mu_r {k[1]:.3f}: {j['angle_eq5_deg']:6.2f} / {j['angle_fit_deg']:6.2f}   seed {seed.get(k, float('nan')):.2f}   at rest {j['at_rest']}")
checks = [
    ("tilt returns mu_s within 0.3 deg", abs(t["onset_angle_deg"] - t["expected_angle_deg"]) < 0.3),
    ("roll returns mu_r within 5 %", abs(r["mu_r_torque_balance"] / r["mu_r_given"] - 1) < 0.05),
    ("bounce returns e within 2 %", abs(b["e_measured_eqs_2_4"] / b["e_given"] - 1) < 0.02),
    ("repose angle rises with mu_r (mu_s 0.6: 0.005 -> 0.05) by > 3 deg",
     runs[(0.6, 0.05)]["angle_eq5_deg"] > runs[(0.6, 0.005)]["angle_eq5_deg"] + 3),
    ("at mu_r 0.05 the angle depends less on mu_s (0.3 -> 0.6) than on mu_r",
     abs(runs[(0.6, 0.05)]["angle_eq5_deg"] - runs[(0.3, 0.05)]["angle_eq5_deg"]) <
     runs[(0.6, 0.05)]["angle_eq5_deg"] - runs[(0.6, 0.005)]["angle_eq5_deg"]),
]
bad = [name for name, ok in checks if not ok]
for name, ok in checks: print(f"  [{'ok' if ok else 'FAIL'}] {name}")
sys.exit(1 if bad else 0)
PY
