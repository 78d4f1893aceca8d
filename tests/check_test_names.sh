#!/usr/bin/env bash
# Every unit test reaches ctest whole. catch_discover_tests registers each Catch test by its name
# in a CMake list, so a ';' in a name splits it into two ctest tests whose filters match nothing:
# both "pass" with "No tests ran" while the test itself never runs (four did, until this check).
# Fails naming each such test. Usage: check_test_names.sh PROPDUNE_TESTS_BINARY
set -euo pipefail
tests=${1:?usage: check_test_names.sh PROPDUNE_TESTS_BINARY}
names=$("$tests" --list-test-names-only) || true # Catch2 2 exits with the count of tests listed
[[ -n $names ]] || { echo "FAIL: $tests lists no tests"; exit 1; }
bad=$(grep -F ';' <<<"$names" || true)
if [[ -n $bad ]]; then
  echo "FAIL: these test names hold a ';', which splits them in ctest so that they never run:"
  echo "$bad"
  exit 1
fi
echo "check_test_names.sh: $(wc -l <<<"$names") test names, none split by ctest"
