#!/usr/bin/env bash
# Peer check (ctest label `peer`): the seed's rolling test (three grains between two plexiglass
# plates, the lower pulled, examples/dem/calibration-plexiglass.toml) in propdune's DEM and in
# LIGGGHTS, the same build (`propdune export liggghts --experiment roll`: the plates as meshes, the
# upper held where Hertz carries its weight, its force recorded by fix mesh/surface/stress),
# measured the same way (`propdune import liggghts --experiment roll`: the sensor force over the
# pull's second half, the torque balance F_s / F_n). The two engines' mu_r must agree within 1 %
# (LIGGGHTS' cdt against propdune's constant-torque law on a wall, both with the lever R). Run at
# the case's pw mu_r (6.5e-4) and at a second one (MU_R, default 0.005). Skipped (exit 77) without
# liggghts on the PATH. Usage: roll.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_R]
set -euo pipefail
bin=${1:?usage: roll.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_R]}
src=${2:?usage: roll.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_R]}
mu_r=${3:-}
command -v liggghts >/dev/null || { echo "roll.sh: liggghts is not on the PATH: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ -n $mu_r ]]; then
  sed "/^\[contacts\]/a pw_rolling_friction = $mu_r" "$src/examples/dem/calibration-plexiglass.toml" >"$tmp/case.toml"
else
  cp "$src/examples/dem/calibration-plexiglass.toml" "$tmp/case.toml"
fi
"$bin" dem roll "$tmp/case.toml" --out "$tmp/propdune" --quiet >"$tmp/propdune.txt"
"$bin" export liggghts "$tmp/case.toml" --out "$tmp/liggghts" --experiment roll >"$tmp/export.txt"
(cd "$tmp/liggghts" && liggghts -in in.liggghts >log.txt 2>&1) || { tail -20 "$tmp/liggghts/log.txt"; exit 1; }
"$bin" import liggghts "$tmp/liggghts" --case "$tmp/case.toml" --experiment roll >"$tmp/import.txt"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
own = json.load(open(f"{tmp}/propdune/roll_summary.json"))["result"]
lig = json.load(open(f"{tmp}/liggghts/import_summary.json"))["result"]
a, b = own["mu_r_torque_balance"], lig["mu_r_torque_balance"]
# The deck holds the plate where Hertz carries its weight: the load it measured must be that weight
# (the ratio F_s / F_n alone hardly sees a wrong height).
ok = a > 0 and b > 0 and abs(b / a - 1) <= 0.01 and abs(lig["normal_load_N"] / own["plate_weight_N"] - 1) < 1e-3
print(f"rolling test, pw mu_r = {own['mu_r_given']:g}: torque balance propdune {a:.6g}, LIGGGHTS {b:.6g} "
      f"({100 * (b / a - 1):+.3f} %); sensor {own['sensor_force_N']:.6g} / {lig['sensor_force_N']:.6g} N, "
      f"normal load {own['plate_weight_N']:.6g} / {lig['normal_load_N']:.6g} N")
print("[ok]" if ok else "[FAIL]", "the two engines' mu_r within 1 %, LIGGGHTS' plate loaded by its weight")
sys.exit(0 if ok else 1)
PY
