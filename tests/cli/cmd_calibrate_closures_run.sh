#!/usr/bin/env bash
# The closure fit from bedload cells (propdune calibrate closures; docs/design.md section 6), end
# to end on the bounded matrix validation/bedload/matrix-ci.toml (4 short cells, saltation.K
# fitted; about 15 s on 2 cores): the runs are saved, the fit reports its coefficient with an error
# and its hold-out error, the written set loads and a ROM equilibrium runs on it (its JSON carries
# the range warnings), a second call without --resume is refused, and --resume reads every run
# back and fits the same coefficient. PROPDUNE_VALIDATION_FULL=1 runs the calibration matrix
# validation/bedload/matrix.toml (33 cells of 2.5 s) instead and prints its fit.
# Usage: cmd_calibrate_closures_run.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR. Exit 1 if a check fails.
set -euo pipefail
bin=${1:?usage: cmd_calibrate_closures_run.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
here=${2:?usage: cmd_calibrate_closures_run.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}/validation
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
matrix=$here/bedload/matrix-ci.toml
[[ "${PROPDUNE_VALIDATION_FULL:-0}" == 1 ]] && matrix=$here/bedload/matrix.toml
"$bin" calibrate closures "$matrix" --out "$tmp/fit" --quiet | tee "$tmp/first.txt"
rc=0
"$bin" calibrate closures "$matrix" --out "$tmp/fit" --quiet >"$tmp/refused.txt" 2>&1 || rc=$?
"$bin" calibrate closures "$matrix" --out "$tmp/fit" --resume --write-set "$tmp/again.toml" 2>"$tmp/resume-progress.txt" \
  >"$tmp/resumed.txt"
# A ROM case on the fitted set: the seed's Table 8 case 1 slot.
sed -e '/^\[numerics\]/a closures = "'"$tmp"'/fit/dem.toml"' "$here/table8-case1.toml" >"$tmp/rom.toml"
"$bin" equilibrium "$tmp/rom.toml" --json >"$tmp/equilibrium.json"
python3 - "$tmp" "$rc" <<'PY'
import json, re, sys
tmp, refused_rc = sys.argv[1], int(sys.argv[2])
m = json.load(open(f"{tmp}/fit/matrix.json"))
fit = m["fit"]
eq = json.load(open(f"{tmp}/equilibrium.json"))
progress = open(f"{tmp}/resume-progress.txt").read()
coef = lambda text: re.findall(r"^(saltation\.K|creep\.K|shields\.\S+)\s+(\S+)\s+(\S+)", text, re.M)
first, resumed = coef(open(f"{tmp}/first.txt").read()), coef(open(f"{tmp}/resumed.txt").read())
n = len(m["runs"])
print(f"{n} cells; fit: " + ", ".join(f"{c['name']} = {c['value']:.4g} +- {c['standard_error']:.2g}" for c in fit["coefficients"]))
print(f"  chi2/dof {fit['chi2_per_dof']:.3g}; hold-out rms {fit['hold_out_rms_m2_per_s']:.3g} m^2/s, "
      f"max relative {fit['hold_out_max_relative']:.3g}; ROM equilibrium on the set: h_eq = {eq['equilibrium']['height_m']:.4g} m, "
      f"{len(eq['warnings'])} range warning(s)")
for w in eq["warnings"]: print("  warning:", w)
checks = [
    ("every run transported and was saved", all(not r["no_transport"] for r in fit["runs"]) and n >= 4),
    ("each coefficient has a positive, finite standard error",
     all(0 < c["standard_error"] < float("inf") for c in fit["coefficients"])),
    ("runs were held out and their error reported", len(fit["held_out_ids"]) >= 1 and fit["hold_out_rms_m2_per_s"] > 0),
    ("the written set is the matrix's", m["closure_set"]["name"] == "dem"),
    ("the ROM runs on the set (equilibrium JSON, with its warnings list)",
     eq["closure_set"]["name"] == "dem" and isinstance(eq["warnings"], list) and eq["equilibrium"]["height_m"] >= 0),
    ("a second run without --resume is refused (exit 5, names --resume)",
     refused_rc == 5 and "--resume" in open(f"{tmp}/refused.txt").read()),
    ("--resume runs nothing again", progress.count("done before") == n and "running" not in progress),
    ("--resume fits the same coefficients", first == resumed and len(first) >= 1),
    ("each run names the build that ran it, one build: no mixed-build note in the set or on stderr",
     len({r["git_commit"] for r in m["runs"]}) == 1 and m["runs"][0]["git_commit"]
     and all(json.load(open(f"{tmp}/fit/runs/{r['id']}.json"))["git_commit"] == r["git_commit"] for r in m["runs"])
     and "other builds" not in open(f"{tmp}/again.toml").read() and "mixes builds" not in progress),
]
for name, ok in checks: print(f"  [{'ok' if ok else 'FAIL'}] {name}")
sys.exit(0 if all(ok for _, ok in checks) else 1)
PY
