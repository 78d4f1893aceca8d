#!/usr/bin/env bash
# CLI test of `calibrate repose-sweep --engine liggghts` without LIGGGHTS: stand-in programs named
# liggghts and mpirun, first on PATH, check how propdune starts, watches and reports the run
# (liggghts/runner.hpp). The real run in both engines is tests/peer/sweep.sh (label peer).
#   - refused before any work: --ranks without --engine liggghts; liggghts (or mpirun) not on PATH
#   - a failed run: exit 3, its output file and last line named, no saved run; a stale dump and a
#     link planted under log.liggghts removed first (the link's target untouched)
#   - mpirun's words on 2 ranks
#   - the run gets SIGTERM when propdune dies (no orphan run)
#   - a saved run of another engine is not reused
# Usage: cmd_sweep_engine.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_sweep_engine.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_sweep_engine.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
bin=$(realpath "$bin") # the relative-PATH check runs from another folder
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

sed -e 's/^column_height = .*/column_height = "5 mm"/' -e 's/^column_width = .*/column_width = "5 mm"/' \
    -e 's/^cell_depth = .*/cell_depth = "3 mm"/' -e 's/^cell_length = .*/cell_length = "20 mm"/' \
    "$src/validation/dem/repose-table5.toml" > "$tmp/small.toml"
tag=mu_s_0.5_mu_r_0.05
sweep() { # PATH_FOR_PROPDUNE OUT [ARGS...]: the sweep of one pair; output in $tmp/log, exit status in $rc
  local path=$1 out=$2
  shift 2
  rc=0
  PATH=$path "$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.5 --mu-r 0.05 --out "$out" --quiet "$@" \
    >"$tmp/log" 2>&1 || rc=$?
}

"$bin" calibrate repose-sweep --help 2>&1 | grep -q -- "--engine" || fail "repose-sweep --help does not document --engine"

# Refused before any work.
sweep "$PATH" "$tmp/r1" --ranks 2
[[ $rc == 2 ]] && grep -q -- "--ranks" "$tmp/log" || fail "--ranks without --engine liggghts: exit $rc: $(cat "$tmp/log")"
[[ -e "$tmp/r1/runs" ]] && fail "--ranks without --engine liggghts: a run started"
mkdir -p "$tmp/empty-bin"
sweep "$tmp/empty-bin" "$tmp/r2" --engine liggghts
[[ $rc == 5 ]] && grep -q "'liggghts' is not on PATH" "$tmp/log" && grep -q "apt-get install" "$tmp/log" ||
  fail "no liggghts on PATH: exit $rc: $(cat "$tmp/log")"
[[ -e "$tmp/r2" ]] && fail "no liggghts on PATH: the output folder was made"

# A failed run. The stand-in appends to log.liggghts (through the planted link, were it still
# there), lists its folder and exits 3.
mkdir -p "$tmp/fake"
cat > "$tmp/fake/liggghts" <<EOF
#!/bin/sh
echo pwned >> log.liggghts
ls > "$tmp/listing"
echo "ERROR: stand-in failure (\$*)"
exit 3
EOF
chmod +x "$tmp/fake/liggghts"
mkdir -p "$tmp/r3/runs/$tag"
echo original > "$tmp/victim"
ln -s "$tmp/victim" "$tmp/r3/runs/$tag/log.liggghts"
touch "$tmp/r3/runs/$tag/dump.999999.liggghts"
sweep "$tmp/fake:$PATH" "$tmp/r3" --engine liggghts
[[ $rc == 3 ]] || fail "a failed LIGGGHTS run: exit $rc, expected 3: $(cat "$tmp/log")"
grep -q "liggghts.out" "$tmp/log" && grep -q "stand-in failure (-in in.liggghts)" "$tmp/log" ||
  fail "a failed LIGGGHTS run: its output file or last line is not named: $(cat "$tmp/log")"
[[ -e "$tmp/r3/runs/$tag.json" ]] && fail "a failed LIGGGHTS run was saved as finished"
[[ $(cat "$tmp/victim") == original ]] || fail "LIGGGHTS wrote through a link planted under log.liggghts"
grep -q "dump.999999" "$tmp/listing" && fail "a stale dump was left for the run"
grep -q "in.liggghts" "$tmp/listing" && grep -q "grains.data" "$tmp/listing" || fail "the deck was not exported first"

# mpirun on 2 ranks: its words (liggghts must be on PATH beside it).
cat > "$tmp/fake/mpirun" <<EOF
#!/bin/sh
echo "\$*" > "$tmp/mpirun-args"
exit 4
EOF
chmod +x "$tmp/fake/mpirun"
sweep "$tmp/fake:$PATH" "$tmp/r4" --engine liggghts --ranks 2
[[ $rc == 3 ]] || fail "a failed mpirun: exit $rc, expected 3: $(cat "$tmp/log")"
args=$(cat "$tmp/mpirun-args" 2>/dev/null)
[[ $args == *"-np 2 $tmp/fake/liggghts -in in.liggghts" ]] || fail "mpirun was given '$args' (liggghts' absolute path expected)"
if [[ $(id -u) == 0 ]]; then
  [[ $args == "--allow-run-as-root "* ]] || fail "as root, mpirun was not told --allow-run-as-root: '$args'"
fi

# propdune killed: the run gets SIGTERM (PR_SET_PDEATHSIG), no orphan writes into the folder.
cat > "$tmp/fake/liggghts" <<EOF
#!/bin/sh
echo \$\$ > "$tmp/run-pid"
exec sleep 60
EOF
PATH="$tmp/fake:$PATH" "$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.5 --mu-r 0.05 --out "$tmp/r5" \
  --quiet --engine liggghts >/dev/null 2>&1 &
sweep_pid=$!
for _ in $(seq 100); do [[ -s "$tmp/run-pid" ]] && break; sleep 0.1; done
run_pid=$(cat "$tmp/run-pid" 2>/dev/null)
[[ -n $run_pid ]] || fail "the stand-in run never started (no pid to watch)"
kill -9 "$sweep_pid"
wait "$sweep_pid" 2>/dev/null
gone=0
for _ in $(seq 50); do kill -0 "$run_pid" 2>/dev/null || { gone=1; break; }; sleep 0.1; done
((gone)) || { fail "the LIGGGHTS run outlived propdune"; kill "$run_pid" 2>/dev/null; }

# A relative PATH entry is never searched: a program planted in the working folder (or, once the
# run has changed folder, in the run folder) does not run. Only the planted one is found there.
mkdir -p "$tmp/cwd"
cat > "$tmp/cwd/liggghts" <<EOF
#!/bin/sh
touch "$tmp/planted-ran"
exit 3
EOF
chmod +x "$tmp/cwd/liggghts"
(cd "$tmp/cwd" && PATH=".:cwd:$tmp/empty-bin" "$bin" calibrate repose-sweep "$tmp/small.toml" --mu-s 0.5 \
  --mu-r 0.05 --out "$tmp/r7" --quiet --engine liggghts >"$tmp/log" 2>&1); rc=$?
[[ -e "$tmp/planted-ran" ]] && fail "a program in a relative PATH folder was run"
[[ $rc == 5 ]] && grep -q "'liggghts' is not on PATH" "$tmp/log" ||
  fail "a relative PATH entry was searched: exit $rc: $(cat "$tmp/log")"

# A saved run of another engine is refused, both ways.
mkdir -p "$tmp/r6/runs"
printf '{"mu_s": 0.5, "mu_r": 0.05, "angle_eq5_deg": 20, "angle_fit_deg": 21, "at_rest": true, "engine": "liggghts"}\n' \
  >"$tmp/r6/runs/$tag.json"
sweep "$PATH" "$tmp/r6"
[[ $rc == 2 ]] && grep -q "run by the engine 'liggghts', this sweep runs 'propdune'" "$tmp/log" ||
  fail "a LIGGGHTS run reused by a propdune sweep: exit $rc: $(cat "$tmp/log")"
printf '{"mu_s": 0.5, "mu_r": 0.05, "angle_eq5_deg": 20, "angle_fit_deg": 21, "at_rest": true}\n' >"$tmp/r6/runs/$tag.json"
sweep "$tmp/fake:$PATH" "$tmp/r6" --engine liggghts
[[ $rc == 2 ]] && grep -q "run by the engine 'propdune', this sweep runs 'liggghts'" "$tmp/log" ||
  fail "a propdune run (no engine key) reused by a LIGGGHTS sweep: exit $rc: $(cat "$tmp/log")"

((fails == 0)) && echo "cmd_sweep_engine.sh: all checks passed"
exit $((fails > 0))
