#!/usr/bin/env bash
# CLI test of the CFD-DEM slot commands: `dem slot` on a short run of the example (files written,
# mass balance printed), `compare` (both models, metrics side by side), a resumed folder, and bad
# input (exit 2, the key named).
# Usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

"$bin" dem --help 2>&1 | grep -q "slot" || fail "dem --help does not list slot"
"$bin" compare --help >/dev/null 2>&1 || fail "compare --help failed"

# A short run of the example: 0.1 s of injection.
sed -e 's/^\[cfd\]/[cfd]\nend_time = "0.1 s"/' -e 's/^output_interval = .*/output_interval = "0.05 s"/' \
  "$src/examples/cfd-dem/vertical.toml" > "$tmp/short.toml"
out=$("$bin" dem slot "$tmp/short.toml" --out "$tmp/slot" 2>"$tmp/err") || fail "dem slot exited $?: $out $(cat "$tmp/err")"
grep -q "inserted [0-9]* (.* kg) = in slot" <<<"$out" || fail "dem slot does not print the mass balance: $out"
grep -q "particle-steps/s" <<<"$out" || fail "dem slot does not print its speed: $out"
grep -q "ETA" "$tmp/err" || fail "dem slot shows no progress with ETA"
for f in bed_profiles.csv slot_series.csv slot_summary.json slot_grains.pvd slot_fluid.pvd; do
  [[ -s "$tmp/slot/$f" ]] || fail "dem slot did not write $f"
done
ls "$tmp/slot/vtk/"*_fluid.vti >/dev/null 2>&1 || fail "dem slot wrote no fluid VTK"
[[ -e "$tmp/slot/checkpoint.bin" ]] && fail "a finished run left its checkpoint"
[[ $(wc -l < "$tmp/slot/slot_series.csv") -eq 4 ]] || fail "slot_series.csv should hold t = 0, 0.05, 0.1 s"
grep -q '"resolved_inputs"' "$tmp/slot/slot_summary.json" || fail "the summary does not echo the inputs"

# Resume on a finished folder: nothing to resume, the run starts over and ends the same.
"$bin" dem slot "$tmp/short.toml" --out "$tmp/slot" --resume --quiet > "$tmp/out2" || fail "dem slot --resume exited $?"
diff <(grep "^grains:" <<<"$out") <(grep "^grains:" "$tmp/out2") >/dev/null || fail "a rerun differs: $(cat "$tmp/out2")"

# compare: ROM and CFD-DEM side by side.
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet 2>&1) || fail "compare exited $?: $out"
grep -q "crest_height_m" <<<"$out" || fail "compare does not print the metrics: $out"
grep -q "CFD-DEM / ROM" <<<"$out" || fail "compare does not print the time ratio: $out"
for f in compare.csv compare.json compare.gp compare_profiles.dat rom/summary.json cfd-dem/slot_summary.json; do
  [[ -s "$tmp/cmp/$f" ]] || fail "compare did not write $f"
done

# Bad input: exit 2, key and allowed values named.
sed 's/^time_step = .*/time_step = "5e-4 s"\nturbulence = "rans"/' "$tmp/short.toml" > "$tmp/bad.toml"
err=$("$bin" dem slot "$tmp/bad.toml" --out "$tmp/bad" 2>&1 >/dev/null)
rc=$?
[[ $rc -eq 2 ]] || fail "bad cfd.turbulence: exit $rc, expected 2"
grep -q "turbulence" <<<"$err" && grep -q "laminar" <<<"$err" || fail "bad cfd.turbulence: message does not name the key and the choices: $err"
[[ -e "$tmp/bad/slot_summary.json" ]] && fail "a bad case wrote a summary"

if [[ $fails -gt 0 ]]; then echo "$fails failure(s)" >&2; exit 1; fi
echo "cmd_slot: all passed"
