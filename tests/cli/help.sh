#!/usr/bin/env bash
# CLI smoke test: --help, --version and the help of every subcommand.
# Usage: help.sh PROPDUNE_BINARY PROJECT_VERSION
set -u
bin=${1:?usage: help.sh PROPDUNE_BINARY PROJECT_VERSION}
version=${2:?usage: help.sh PROPDUNE_BINARY PROJECT_VERSION}
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

out=$("$bin" --help 2>&1) || fail "--help exited $?"
for word in Usage check equilibrium simulate reference closures; do
  grep -q -- "$word" <<<"$out" || fail "--help does not mention '$word'"
done

out=$("$bin" --version 2>&1) || fail "--version exited $?"
[[ "$out" == "propdune $version" ]] || fail "--version printed '$out', expected 'propdune $version'"

for sub in check equilibrium simulate reference closures; do
  out=$("$bin" "$sub" --help 2>&1) || fail "$sub --help exited $?"
  grep -q "Usage:.* $sub" <<<"$out" || fail "$sub --help has no 'Usage: ... $sub' line: $out"
done
for opt in "equilibrium --json" "equilibrium --stage" "simulate --out" "simulate --quiet"; do
  read -r sub flag <<<"$opt"
  "$bin" "$sub" --help 2>&1 | grep -q -- "$flag" || fail "$sub --help does not document $flag"
done

# No subcommand, an unknown subcommand, a missing case file: usage errors, non-zero exit.
"$bin" >/dev/null 2>&1 && fail "no subcommand exited 0"
"$bin" frobnicate >/dev/null 2>&1 && fail "unknown subcommand exited 0"
"$bin" check /nonexistent/case.toml >/dev/null 2>&1 && fail "check of a missing file exited 0"

"$bin" closures >/dev/null 2>&1 || fail "closures exited $?"
"$bin" closures 2>/dev/null | grep -q '^default ' || fail "closures does not list 'default'"
# A PROPDUNE_CLOSURES folder without sets is an error that names it, not an empty list and exit 0.
out=$(PROPDUNE_CLOSURES=/nonexistent "$bin" closures 2>&1); rc=$?
((rc == 2)) && grep -q "no closure sets" <<<"$out" && grep -q "PROPDUNE_CLOSURES" <<<"$out" ||
  fail "closures with PROPDUNE_CLOSURES=/nonexistent: exit $rc, '$out'"
"$bin" reference 2>/dev/null | grep -q '^# Case-file reference' || fail "reference has no title"

((fails == 0)) && echo "help.sh: all checks passed"
exit $((fails > 0))
