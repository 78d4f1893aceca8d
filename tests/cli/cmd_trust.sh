#!/usr/bin/env bash
# The hostile-input and fault checks of the output path (issue "Trust", items 1-5, 10):
# a case name cannot run commands through the plot, a planted link is replaced not followed,
# control characters never reach the terminal raw, an output folder is locked and checked before
# any work, usage errors exit 2, the plot holds a bounded number of curves.
# Usage: cmd_trust.sh PROPDUNE_BINARY SOURCE_DIR
set -u
bin=${1:?usage: cmd_trust.sh PROPDUNE_BINARY SOURCE_DIR}
src=${2:?usage: cmd_trust.sh PROPDUNE_BINARY SOURCE_DIR}
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/propdune-cli-trust.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
base="$src/examples/paper-slot-vertical.toml"
# A case from the paper slot with another name line (and optionally other replacements).
make_case() { # make_case OUT NAME_LINE [SED_EXPR]
  sed -e "s|^name = \"paper-slot-vertical\"|$2|" ${3:+-e "$3"} "$base" >"$1"
}

# 1. Backquotes, quotes and gnuplot's system() in the case name run nothing.
make_case evil.toml 'name = "x`touch owned1` \\" ; system(\\"touch owned2\\") @ARG1 $0"'
"$bin" simulate evil.toml --out out-evil --quiet >/dev/null 2>err.txt || fail "simulate of the evil name exited $?: $(cat err.txt)"
for f in owned1 owned2 out-evil/owned1 out-evil/owned2; do [[ -e $f ]] && fail "the case name ran a command: $f exists"; done
if command -v gnuplot >/dev/null; then
  [[ -s out-evil/dune.svg ]] || fail "no dune.svg for the evil name"
  grep -qF 'touch owned1' out-evil/dune.svg || fail "dune.svg does not show the case name as text"
  python3 -c 'import sys, xml.dom.minidom as m; m.parse(sys.argv[1])' out-evil/dune.svg || fail "dune.svg is not XML"
fi

# 2. A planted link in --out is replaced, its target untouched.
mkdir -p out-link && echo "victim" >victim.txt
for f in dune.svg profiles.csv summary.json dune.gp dune_profiles.dat; do ln -s ../victim.txt "out-link/$f"; done
"$bin" simulate "$base" --out out-link --quiet >/dev/null 2>err.txt || fail "simulate with planted links exited $?: $(cat err.txt)"
[[ "$(cat victim.txt)" == victim ]] || fail "a planted link was followed: victim.txt changed"
for f in profiles.csv summary.json dune.gp dune_profiles.dat; do
  [[ -L out-link/$f ]] && fail "out-link/$f is still a link"
  [[ -f out-link/$f ]] || fail "out-link/$f was not written"
done

# 3. Control characters in a name are refused, and the message shows them escaped.
make_case esc.toml 'name = "red\\u001b[31mtext"' # sed writes \u001b: TOML's escape of ESC
"$bin" check esc.toml >out.txt 2>err.txt
rc=$?
[[ $rc -eq 2 ]] || fail "a name with ESC: exit $rc, expected 2"
grep -q 'case.name' err.txt || fail "the ESC refusal does not name case.name: $(cat err.txt)"
LC_ALL=C grep -q $'\x1b' out.txt err.txt && fail "a raw ESC reached the terminal"

# 4. A locked folder is refused at once; an unwritable --out is found before any work.
mkdir -p out-locked
if command -v flock >/dev/null; then
  flock out-locked/.propdune.lock sleep 20 &
  holder=$!
  sleep 0.5
  "$bin" simulate "$base" --out out-locked --quiet >/dev/null 2>err.txt
  rc=$?
  kill "$holder" 2>/dev/null
  [[ $rc -eq 5 ]] || fail "a second run on a locked folder: exit $rc, expected 5"
  grep -q 'another propdune run' err.txt || fail "the lock refusal does not say why: $(cat err.txt)"
  [[ -e out-locked/summary.json ]] && fail "the refused run wrote summary.json"
fi
echo "not a folder" >plainfile
"$bin" simulate "$base" --out plainfile/sub --quiet >/dev/null 2>err.txt
rc=$?
[[ $rc -eq 5 ]] || fail "--out under a regular file: exit $rc, expected 5"
grep -q 'plainfile/sub' err.txt || fail "the --out error does not name the folder: $(cat err.txt)"

# 5. The result set: summary.json is the commit marker (written last, after every other file).
for f in profiles.csv dune_profiles.dat dune.gp; do
  [[ out-link/summary.json -ot out-link/$f ]] && fail "summary.json was written before $f"
done
ls -a out-link | grep -q '^\.propdune-tmp\.' && fail "a temporary is left in the folder"

# 5b. A full disk (here: a file-size limit, EFBIG) fails the run by name and leaves the old
# files whole; the set reads as unfinished (no summary.json).
"$bin" simulate "$base" --out out-full --quiet >/dev/null 2>err.txt || fail "simulate into out-full exited $?"
before=$(md5sum <out-full/profiles.csv)
(
  trap '' XFSZ
  ulimit -f 40 # 40 KiB: profiles.csv (about 90 KB) cannot be written
  "$bin" simulate "$base" --out out-full --quiet >/dev/null 2>err.txt
)
rc=$?
[[ $rc -eq 5 ]] || fail "a write past the file-size limit: exit $rc, expected 5: $(cat err.txt)"
grep -q 'profiles.csv' err.txt || fail "the write error does not name profiles.csv: $(cat err.txt)"
[[ "$(md5sum <out-full/profiles.csv)" == "$before" ]] || fail "the old profiles.csv was damaged by the failed run"
[[ -e out-full/summary.json ]] && fail "a failed run left summary.json (the set looks complete)"
ls -a out-full | grep -q '^\.propdune-tmp\.' && fail "the failed run left a temporary"

# 6. Usage errors exit 2.
"$bin" simulate >/dev/null 2>&1
rc=$?
[[ $rc -eq 2 ]] || fail "a usage error (no case file): exit $rc, expected 2"
"$bin" --help >/dev/null 2>&1 || fail "--help exited $?"
# The command line quoted in a usage error is escaped too.
"$bin" check "$base" --bogus $'\e[31m' >/dev/null 2>err.txt
rc=$?
[[ $rc -eq 2 ]] || fail "an unknown option: exit $rc, expected 2"
LC_ALL=C grep -q $'\x1b' err.txt && fail "a raw ESC from the command line reached the terminal"
grep -qF '\x1b' err.txt || fail "the usage error does not show the ESC escaped: $(cat err.txt)"

# 2b. A link planted in place of a subfolder (vtk/ of a DEM experiment) is removed, not followed.
mkdir -p victimdir out-sub && echo PRECIOUS >victimdir/bounce_00000.vtu && ln -s ../victimdir out-sub/vtk
timeout 120 "$bin" dem bounce "$src/examples/dem/calibration-plexiglass.toml" --out out-sub --quiet >/dev/null 2>err.txt ||
  fail "dem bounce with a planted vtk link exited $?: $(cat err.txt)"
[[ "$(cat victimdir/bounce_00000.vtu)" == PRECIOUS ]] || fail "a planted subfolder link was followed"
[[ $(ls victimdir | wc -l) -eq 1 ]] || fail "files were written into the planted link's target"

# 7. However many profiles a run writes, the plot holds at most 12 curves.
make_case many.toml 'name = "many"' 's|^output_interval = "0.25 s"|output_interval = "0.01 s"|'
"$bin" simulate many.toml --out out-many --quiet >/dev/null 2>err.txt || fail "simulate of 200 profiles exited $?: $(cat err.txt)"
n=$(grep -c '^# t = ' out-many/dune_profiles.dat)
[[ $n -le 12 && $n -ge 2 ]] || fail "the plot data holds $n curves, expected 2..12"
rows=$(grep -c '^[0-9]' out-many/profiles.csv)
[[ $rows -ge $((200 * 250)) ]] || fail "profiles.csv holds $rows rows, expected every profile (>= 50000)"

((fails == 0)) && echo "cmd_trust.sh: all checks passed"
exit $((fails > 0))
