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

((fails == 0)) && echo "cmd_dem.sh: all checks passed"
exit $((fails > 0))
