#!/usr/bin/env bash
# CLI test on every bad case file (tests/data/bad/*.toml): `simulate` must exit 2, print one
# "propdune: error:" line on stderr naming the fragments of the file's "# expect:" or
# "# expect-cli:" header, and leave the --out folder absent (no partial result).
# Usage: bad_cases.sh PROPDUNE_BINARY BAD_CASE_DIR
set -u
bin=${1:?usage: bad_cases.sh PROPDUNE_BINARY BAD_CASE_DIR}
dir=${2:?usage: bad_cases.sh PROPDUNE_BINARY BAD_CASE_DIR}
fails=0 count=0
fail() { echo "FAIL [$(basename "$f")]: $*" >&2; fails=$((fails + 1)); }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/propdune-cli-bad.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT

shopt -s nullglob
for f in "$dir"/*.toml; do
  count=$((count + 1))
  out="$tmp/out-$count"
  "$bin" simulate "$f" --out "$out" --quiet >"$tmp/stdout" 2>"$tmp/stderr"
  rc=$?
  [[ $rc -eq 2 ]] || fail "simulate exited $rc, expected 2; stderr: $(cat "$tmp/stderr")"
  first=$(head -n 1 "$tmp/stderr")
  [[ "$first" == "propdune: error: "* ]] || fail "stderr does not start with 'propdune: error:': $first"
  [[ -s "$tmp/stdout" ]] && fail "stdout is not empty: $(cat "$tmp/stdout")"
  if [[ -e "$out" ]] && [[ -n "$(ls -A "$out")" ]]; then
    fail "left files in the out folder: $(ls -A "$out" | tr '\n' ' ')"
  fi
  header=$(grep -m 1 -E '^# expect(-cli)?:' "$f") || { fail "no '# expect:' header"; continue; }
  fragments=${header#*:}
  while [[ -n "$fragments" ]]; do
    frag=${fragments%% | *}
    [[ "$frag" == "$fragments" ]] && fragments="" || fragments=${fragments#* | }
    frag=$(sed -e 's/^ *//' -e 's/ *$//' <<<"$frag")
    [[ -z "$frag" ]] && continue
    grep -qF -- "$frag" "$tmp/stderr" || fail "stderr lacks '$frag': $first"
  done
  # `check` and `equilibrium` reject it the same way.
  for sub in check equilibrium; do
    "$bin" "$sub" "$f" >/dev/null 2>&1
    rc=$?
    [[ $rc -eq 2 ]] || fail "$sub exited $rc, expected 2"
  done
done

# Item 11: a device or a FIFO is not a case file: exit 2 at once (never read forever, never block).
f=/dev/zero
timeout 10 "$bin" check /dev/zero >/dev/null 2>"$tmp/stderr"
rc=$?
[[ $rc -eq 2 ]] || fail "check /dev/zero exited $rc, expected 2"
grep -qF "not a regular file" "$tmp/stderr" || fail "check /dev/zero: $(cat "$tmp/stderr")"
f="$tmp/fifo.toml"
mkfifo "$f"
timeout 10 "$bin" check "$f" >/dev/null 2>"$tmp/stderr"
rc=$?
[[ $rc -eq 2 ]] || fail "check FIFO exited $rc, expected 2 (124: it blocked)"

((count >= 24)) || { echo "FAIL: only $count bad case files in $dir (expected >= 24)" >&2; fails=$((fails + 1)); }
((fails == 0)) && echo "bad_cases.sh: $count bad case files, all checks passed"
exit $((fails > 0))
