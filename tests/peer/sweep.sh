#!/usr/bin/env bash
# Peer check (ctest label `peer`): `calibrate repose-sweep --engine liggghts` (issue 14: calibrate
# hands its runs to LIGGGHTS). One Table 5 pair (0.6 / 0.05, constant-torque rolling: LIGGGHTS' cdt)
# on the small collapse case of collapse.sh, swept in propdune's engine and in LIGGGHTS on 2 ranks
# (1 on a one-core machine) under mpirun. Checks: the two sweeps' angles within 1.5 deg and both
# piles at rest (the peer bound of collapse.sh); the LIGGGHTS sweep's saved angle is the one
# `import liggghts` measures on the run's folder (its deck and dumps kept there); a second sweep
# reuses the saved run. Skipped (exit 77) when liggghts or mpirun is not on the PATH.
# Usage: sweep.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -euo pipefail
bin=${1:?usage: sweep.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: sweep.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
for p in liggghts mpirun; do command -v $p >/dev/null || { echo "sweep.sh: $p is not on the PATH: skipped"; exit 77; }; done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e 's/^column_height = .*/column_height = "0.01 m"/' -e 's/^column_width = .*/column_width = "0.01 m"/' \
    -e 's/^cell_length = .*/cell_length = "0.04 m"/' -e 's/^rolling_model = .*/rolling_model = "constant-torque"/' \
    -e '/^\[repose\]/a max_time = "0.7 s"' "$src/validation/dem/repose-table5.toml" >"$tmp/case.toml"
ranks=$(( $(nproc) >= 2 ? 2 : 1 ))
pair=(--mu-s 0.6 --mu-r 0.05)
"$bin" calibrate repose-sweep "$tmp/case.toml" "${pair[@]}" --out "$tmp/own" --quiet >"$tmp/own.txt"
"$bin" calibrate repose-sweep "$tmp/case.toml" "${pair[@]}" --out "$tmp/lig" --engine liggghts --ranks $ranks \
  --quiet >"$tmp/lig.txt"
"$bin" calibrate repose-sweep "$tmp/case.toml" "${pair[@]}" --out "$tmp/lig" --engine liggghts --ranks $ranks \
  >"$tmp/again.txt" 2>&1
run=$tmp/lig/runs/mu_s_0.6_mu_r_0.05
"$bin" import liggghts "$run" --case "$tmp/case.toml" >"$tmp/import.txt"
python3 - "$tmp" "$run" "$ranks" <<'PY'
import json, sys
tmp, run, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
own = json.load(open(f"{tmp}/own/sweep.json"))["runs"][0]
lig = json.load(open(f"{tmp}/lig/sweep.json"))["runs"][0]
imp = json.load(open(f"{run}/import_summary.json"))["result"]
again = open(f"{tmp}/again.txt").read()
d = own["angle_fit_deg"] - lig["angle_fit_deg"]
print(f"repose sweep, pair 0.6 / 0.05, cdt: surface fit propdune {own['angle_fit_deg']:.2f} deg "
      f"(engine {own['engine']}), LIGGGHTS {lig['angle_fit_deg']:.2f} deg (engine {lig['engine']}, {lig.get('ranks')} "
      f"ranks, {lig['wall_seconds']:.1f} s); difference {d:+.2f} deg; import of the run folder "
      f"{imp['angle_fit_deg']:.6f} deg")
checks = [
    (abs(d) <= 1.5 and own["at_rest"] and lig["at_rest"], "the two engines' angles within 1.5 deg, both at rest"),
    (own["engine"] == "propdune" and lig["engine"] == "liggghts" and lig.get("ranks") == ranks, "engines saved"),
    (abs(imp["angle_fit_deg"] - lig["angle_fit_deg"]) < 1e-9 and abs(imp["angle_eq5_deg"] - lig["angle_eq5_deg"]) < 1e-9,
     "the sweep's angles are import liggghts' of its run folder"),
    ("done before" in again, "a second sweep reuses the saved run"),
]
for ok, what in checks:
    print("[ok]" if ok else "[FAIL]", what)
sys.exit(0 if all(ok for ok, _ in checks) else 1)
PY
