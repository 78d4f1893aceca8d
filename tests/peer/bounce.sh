#!/usr/bin/env bash
# Peer check (ctest label `peer`): the seed's bounce test (one 0.72 mm grain dropped 0.1 m on a 45 deg
# plate, examples/dem/calibration-plexiglass.toml) in propdune's DEM and in LIGGGHTS, the same build
# (`propdune export liggghts --experiment bounce`: the grain, the plate as a two-triangle mesh, the
# time step), measured the same way (`propdune import liggghts --experiment bounce`: seed Eqs 2-4
# on the landings S1, S2, and the normal-speed ratio). The two engines' restitution must agree
# within 1 % (issue 14: a binary impact). Run at the case's pw restitution and at a second one
# (E_PW, default 0.24, seed Table 8 case 1). Skipped (exit 77) when `liggghts` is not on the PATH.
# Usage: bounce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [E_PW]
set -euo pipefail
bin=${1:?usage: bounce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [E_PW]}
src=${2:?usage: bounce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR [E_PW]}
e_pw=${3:-}
command -v liggghts >/dev/null || { echo "bounce.sh: liggghts is not on the PATH: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ -n $e_pw ]]; then
  sed "/^\[contacts\]/a pw_restitution = $e_pw" "$src/examples/dem/calibration-plexiglass.toml" >"$tmp/case.toml"
else
  cp "$src/examples/dem/calibration-plexiglass.toml" "$tmp/case.toml"
fi
"$bin" dem bounce "$tmp/case.toml" --out "$tmp/propdune" --quiet >"$tmp/propdune.txt"
"$bin" export liggghts "$tmp/case.toml" --out "$tmp/liggghts" --experiment bounce >"$tmp/export.txt"
(cd "$tmp/liggghts" && liggghts -in in.liggghts >log.txt 2>&1) || { tail -20 "$tmp/liggghts/log.txt"; exit 1; }
"$bin" import liggghts "$tmp/liggghts" --case "$tmp/case.toml" --experiment bounce >"$tmp/import.txt"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
own = json.load(open(f"{tmp}/propdune/bounce_summary.json"))["result"]
lig = json.load(open(f"{tmp}/liggghts/import_summary.json"))["result"]
ok = True
for key, what in (("e_measured_eqs_2_4", "Eqs 2-4"), ("e_direct", "normal-speed ratio")):
    a, b = own[key], lig[key]
    rel = (b - a) / a
    ok &= abs(rel) <= 0.01
    print(f"bounce test, pw e = {own['e_given']:g}, {what}: propdune {a:.4f}, LIGGGHTS {b:.4f} ({100 * rel:+.2f} %)")
print(f"  landings S1 / S2: propdune {own['S1_m']:.6f} / {own['S2_m']:.6f} m, LIGGGHTS {lig['S1_m']:.6f} / {lig['S2_m']:.6f} m")
print("[ok]" if ok else "[FAIL]", "the two engines' restitution within 1 %")
sys.exit(0 if ok else 1)
PY
