#!/usr/bin/env bash
# Peer check (ctest label `peer`): the seed's tilt test (four grains glued under a plate on a
# slowly tilted plexiglass plane, examples/dem/calibration-plexiglass.toml) in propdune's DEM and in
# LIGGGHTS, the same build (`propdune export liggghts --experiment tilt`: the block one translating
# body, gravity turning at the case's rate), measured by the same rule (`propdune import liggghts
# --experiment tilt`: the onset from the looks past slide_distance / 8 and slide_distance). The two
# engines' mu_s = tan(alpha) must agree within 1 %. Run at the case's pw mu_s (0.1944) and at a
# second one (MU_S, default 0.45); the ramp keeps the case's 1.5 deg/s and ends 9 deg past the
# expected onset (LIGGGHTS runs its deck to the end). Skipped (exit 77) without liggghts on the PATH.
# Usage: tilt.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_S]
set -euo pipefail
bin=${1:?usage: tilt.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_S]}
src=${2:?usage: tilt.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [MU_S]}
mu_s=${3:-0.1944}
command -v liggghts >/dev/null || { echo "tilt.sh: liggghts is not on the PATH: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
end=$(python3 -c "import math; print(math.degrees(math.atan($mu_s)) + 9)")
ramp=$(python3 -c "print($end / 1.5)")
sed -e "/^\[contacts\]/a pw_static_friction = $mu_s" "$src/examples/dem/calibration-plexiglass.toml" >"$tmp/case.toml"
printf '\n[tilt]\nend_angle = "%s deg"\nramp_time = "%s s"\n' "$end" "$ramp" >>"$tmp/case.toml"
"$bin" dem tilt "$tmp/case.toml" --out "$tmp/propdune" --quiet >"$tmp/propdune.txt"
"$bin" export liggghts "$tmp/case.toml" --out "$tmp/liggghts" --experiment tilt >"$tmp/export.txt"
(cd "$tmp/liggghts" && liggghts -in in.liggghts >log.txt 2>&1) || { tail -20 "$tmp/liggghts/log.txt"; exit 1; }
"$bin" import liggghts "$tmp/liggghts" --case "$tmp/case.toml" --experiment tilt >"$tmp/import.txt"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
own = json.load(open(f"{tmp}/propdune/tilt_summary.json"))["result"]
lig = json.load(open(f"{tmp}/liggghts/import_summary.json"))["result"]
a, b = own["mu_s_measured"], lig["mu_s_measured"]
ok = own["slid"] and lig["slid"] and abs(b / a - 1) <= 0.01
print(f"tilt test, pw mu_s = {own['mu_s_given']:g}: propdune {a:.5f} (onset {own['onset_angle_deg']:.3f} deg), "
      f"LIGGGHTS {b:.5f} (onset {lig['onset_angle_deg']:.3f} deg), {100 * (b / a - 1):+.3f} %")
print("[ok]" if ok else "[FAIL]", "the two engines' mu_s within 1 %")
sys.exit(0 if ok else 1)
PY
