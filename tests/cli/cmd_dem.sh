#!/usr/bin/env bash
# CLI test of the DEM commands: help, one experiment end to end (files written), bad inputs
# (exit 2, the key named), and a sweep that does not redo a finished run.
# Usage: cmd_dem.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_dem.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_dem.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

out=$("$bin" dem --help 2>&1) || fail "dem --help exited $?"
for sub in tilt roll bounce repose; do grep -q "$sub" <<<"$out" || fail "dem --help does not list $sub"; done
"$bin" calibrate repose-sweep --help 2>&1 | grep -q -- "--mu-r" || fail "repose-sweep --help does not document --mu-r"

# One experiment end to end.
ex=$src/examples/dem/calibration-plexiglass.toml
out=$("$bin" dem bounce "$ex" --out "$tmp/bounce" --quiet 2>&1) || fail "dem bounce exited $?: $out"
grep -q "e measured (Eq. 4)" <<<"$out" || fail "dem bounce does not print the measured e: $out"
for f in bounce_series.csv bounce_summary.json bounce_grains.pvd bounce_walls.pvd; do
  [[ -s "$tmp/bounce/$f" ]] || fail "dem bounce did not write $f"
done
ls "$tmp/bounce/vtk/"*.vtu >/dev/null 2>&1 || fail "dem bounce wrote no VTK frames"
[[ -e "$tmp/bounce/checkpoint.bin" ]] && fail "a finished run left its checkpoint"

# Bad inputs: exit 2, the key named, nothing on stdout.
cat > "$tmp/bad-depth.toml" <<'T'
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[repose]
cell_depth = "1 mm"
T
cat > "$tmp/bad-bounce.toml" <<'T'
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[bounce]
depth1 = "0.1 m"
depth2 = "0.05 m"
T
cat > "$tmp/bad-key.toml" <<'T'
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[dem]
youngs_modulus = "5e6 Pa"
T
for pair in "bad-depth:repose.cell_depth" "bad-bounce:bounce.depth2" "bad-key:young_modulus"; do
  file=${pair%%:*}; key=${pair#*:}
  stdout=$("$bin" dem repose "$tmp/$file.toml" --out "$tmp/x" --quiet 2>"$tmp/err"); rc=$?
  [[ $rc == 2 ]] || fail "$file: exit $rc, expected 2"
  grep -q "$key" "$tmp/err" || fail "$file: the message does not name $key: $(cat "$tmp/err")"
  [[ -z "$stdout" ]] || fail "$file: printed on stdout: $stdout"
done

# A small sweep of one pair, then again: the finished run is not redone.
sed -e 's/^column_height = .*/column_height = "5 mm"/' -e 's/^column_width = .*/column_width = "5 mm"/' \
    -e 's/^cell_depth = .*/cell_depth = "3 mm"/' -e 's/^cell_length = .*/cell_length = "20 mm"/' \
    "$src/validation/dem/repose-table5.toml" > "$tmp/small.toml"
"$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.6 --mu-r 0.05 --out "$tmp/sweep" >"$tmp/s1" 2>&1 ||
  fail "sweep exited $?: $(tail -3 "$tmp/s1")"
grep -q "best pair" "$tmp/s1" || fail "sweep printed no best pair"
[[ -s "$tmp/sweep/sweep.csv" ]] || fail "sweep wrote no sweep.csv"
"$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.6 --mu-r 0.05 --out "$tmp/sweep" >"$tmp/s2" 2>&1 ||
  fail "second sweep exited $?"
grep -q "done before" "$tmp/s2" || fail "the second sweep redid the finished run"

# Issue 9: a corrupt saved run is named (exit 2, told what to do); a non-finite or out-of-range
# --mu-s / --mu-r exits 2 naming the option and the range.
echo '{"mu_s": 0.6, "mu_r": 0.05, "angle_eq5' > "$tmp/sweep/runs/mu_s_0.6_mu_r_0.05.json"
"$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.6 --mu-r 0.05 --out "$tmp/sweep" >"$tmp/s3" 2>&1; rc=$?
[[ $rc == 2 ]] || fail "a corrupt saved run: exit $rc, expected 2: $(tail -2 "$tmp/s3")"
grep -q "mu_s_0.6_mu_r_0.05.json" "$tmp/s3" || fail "a corrupt saved run is not named: $(tail -2 "$tmp/s3")"
grep -q "delete it" "$tmp/s3" || fail "a corrupt saved run: no advice: $(tail -2 "$tmp/s3")"
for arg in "--mu-s nan" "--mu-s inf" "--mu-s -0.1" "--mu-s 2.5" "--mu-r nan" "--mu-r 1.5" "--mu-s 0.5x"; do
  opt=${arg%% *}
  "$bin" calibrate repose-sweep "$tmp/small.toml" $arg --out "$tmp/sweep-bad" >"$tmp/s4" 2>&1; rc=$?
  [[ $rc == 2 ]] || fail "repose-sweep $arg: exit $rc, expected 2"
  grep -q -- "$opt" "$tmp/s4" || fail "repose-sweep $arg: the option is not named: $(cat "$tmp/s4")"
  [[ -e "$tmp/sweep-bad/sweep.json" ]] && fail "repose-sweep $arg wrote a result"
done

# --out is checked before any work: a file in the way, a folder another run holds.
touch "$tmp/occupied"
"$bin" dem bounce "$ex" --out "$tmp/occupied" --quiet >"$tmp/o1" 2>&1; rc=$?
[[ $rc == 5 ]] || fail "--out on a file: exit $rc, expected 5 (file error): $(cat "$tmp/o1")"
grep -q "occupied" "$tmp/o1" || fail "--out on a file: the folder is not named: $(cat "$tmp/o1")"
mkdir -p "$tmp/held"
(flock -x "$tmp/held/.propdune.lock" sleep 5) &
holder=$!
sleep 0.5
"$bin" dem bounce "$ex" --out "$tmp/held" --quiet >"$tmp/o2" 2>&1; rc=$?
[[ $rc == 5 ]] || fail "--out held by another run: exit $rc, expected 5: $(cat "$tmp/o2")"
grep -q "another propdune run" "$tmp/o2" || fail "--out held: not said: $(cat "$tmp/o2")"
kill "$holder" 2>/dev/null; wait "$holder" 2>/dev/null

# A resume with a changed case is refused naming the key (and the file); dem.threads may change.
cat > "$tmp/roll.toml" <<'T'
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[dem]
young_modulus = "5e6 Pa"
vtk = false
checkpoint_interval = "0.005 s"
[roll]
plate_speed = 0.1
duration = "0.4 s"
T
"$bin" dem roll "$tmp/roll.toml" --out "$tmp/roll" --quiet >/dev/null 2>&1 &
runner=$!
for _ in $(seq 1 100); do [[ -e "$tmp/roll/checkpoint.bin" ]] && break; sleep 0.1; done
kill -9 "$runner" 2>/dev/null; wait "$runner" 2>/dev/null
if [[ -e "$tmp/roll/checkpoint.bin" && ! -e "$tmp/roll/roll_summary.json" ]]; then
  sed 's/^plate_speed = .*/plate_speed = 0.2/' "$tmp/roll.toml" > "$tmp/roll2.toml"
  "$bin" dem roll "$tmp/roll2.toml" --out "$tmp/roll" --resume --quiet >"$tmp/r1" 2>&1; rc=$?
  [[ $rc == 2 ]] || fail "resume with a changed case: exit $rc, expected 2: $(cat "$tmp/r1")"
  grep -q "resume refused: roll.plate_speed was 0.1 in the checkpoint, is 0.2 now" "$tmp/r1" ||
    fail "resume with a changed case: the key is not named: $(cat "$tmp/r1")"
  grep -q "checkpoint.bin" "$tmp/r1" || fail "resume refused: the file is not named: $(cat "$tmp/r1")"
  head -c 100 "$tmp/roll/checkpoint.bin" > "$tmp/roll/cut" && mv "$tmp/roll/cut" "$tmp/roll/checkpoint.bin"
  "$bin" dem roll "$tmp/roll.toml" --out "$tmp/roll" --resume --quiet >"$tmp/r2" 2>&1; rc=$?
  [[ $rc == 2 ]] || fail "resume from a truncated checkpoint: exit $rc, expected 2: $(cat "$tmp/r2")"
  grep -q "checkpoint.bin: not a usable DEM checkpoint: truncated" "$tmp/r2" ||
    fail "a truncated checkpoint is not named: $(cat "$tmp/r2")"
else
  echo "note: the roll run finished or wrote no checkpoint before the kill; resume checks skipped" >&2
fi

# dem slot: --out locked and checked; a killed run resumed with another case is refused naming
# the key; resumed with its own case it completes (summary written, checkpoint gone).
sed 's/^\[cfd\]/[cfd]\nend_time = "0.12 s"/' "$src/examples/cfd-dem/vertical.toml" |
  sed 's/^\[dem\]/[dem]\ncheckpoint_interval = "0.01 s"\nvtk = false/' > "$tmp/slot.toml"
if grep -q '^\[dem\]' "$tmp/slot.toml"; then
  "$bin" dem slot "$tmp/slot.toml" --out "$tmp/occupied" --quiet >"$tmp/d0" 2>&1; rc=$?
  [[ $rc == 5 ]] || fail "dem slot --out on a file: exit $rc, expected 5: $(tail -2 "$tmp/d0")"
  "$bin" dem slot "$tmp/slot.toml" --out "$tmp/slot" --quiet >/dev/null 2>&1 &
  runner=$!
  for _ in $(seq 1 200); do [[ -e "$tmp/slot/checkpoint.bin" ]] && break; sleep 0.05; done
  kill -9 "$runner" 2>/dev/null; wait "$runner" 2>/dev/null
  if [[ -e "$tmp/slot/checkpoint.bin" && ! -e "$tmp/slot/slot_summary.json" ]]; then
    sed 's/^pp_static_friction = .*/pp_static_friction = 0.45/' "$tmp/slot.toml" > "$tmp/slot2.toml"
    grep -q '^pp_static_friction = 0.45' "$tmp/slot2.toml" || fail "slot2.toml: no pp_static_friction to edit"
    "$bin" dem slot "$tmp/slot2.toml" --out "$tmp/slot" --resume --quiet >"$tmp/d1" 2>&1; rc=$?
    [[ $rc == 2 ]] || fail "dem slot resume with another case: exit $rc, expected 2: $(tail -2 "$tmp/d1")"
    grep -q "resume refused: contacts.pp_static_friction was" "$tmp/d1" ||
      fail "dem slot resume with another case: the key is not named: $(tail -2 "$tmp/d1")"
    "$bin" dem slot "$tmp/slot.toml" --out "$tmp/slot" --resume --quiet >"$tmp/d2" 2>&1 ||
      fail "dem slot resume exited $?: $(tail -2 "$tmp/d2")"
    [[ -s "$tmp/slot/slot_summary.json" ]] || fail "dem slot resume wrote no slot_summary.json"
    [[ -e "$tmp/slot/checkpoint.bin" ]] && fail "dem slot: a finished run left its checkpoint"
  else
    echo "note: the slot run finished or wrote no checkpoint before the kill; its resume checks skipped" >&2
  fi
else
  fail "slot.toml: the example has no [dem] table to edit"
fi

((fails == 0)) && echo "cmd_dem.sh: all checks passed"
exit $((fails > 0))
