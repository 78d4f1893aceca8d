#!/usr/bin/env bash
# propdune's DEM against LIGGGHTS on the identical collapse test (issue 15's DEM target; issue
# 14's README figure): the seed's Table 5 collapse case (validation/dem/repose-table5.toml, 5159
# polydisperse grains, E = 5e6 Pa, side walls) in both engines from the same grains (`propdune
# export liggghts`), on 1 and 2 cores (propdune's OpenMP threads, LIGGGHTS' MPI ranks). The deck
# runs to 1.05 s (settle 0.12 s + max_time 0.93 s); propdune stops once its pile is at rest (with
# rest_speed at 1e-6 m/s, at about 0.9 s), so the rates are per step and average over slightly
# different phases. propdune's wall time is its own (the run's wall_seconds), LIGGGHTS' is its
# process's (start-up included). Prints per engine and core count: grains, steps, wall time,
# particle-steps per second, the peak resident memory per grain (the whole process:
# /usr/bin/time; not for mpirun), the surface-fit angle (`import liggghts` for LIGGGHTS), and
# the ratio propdune / LIGGGHTS against the target 1.5. The CASE must not set repose.max_time,
# repose.rest_speed or dem.threads (the script sets them).
# A benchmark, not a test: a whole run takes about 10 minutes on 2 cores. Without liggghts on
# the PATH only propdune runs.
# Last, the settled-bed figure of propdune_bench on 2 threads against its target.
# Usage: bench/dem_vs_liggghts.sh [PROPDUNE_BINARY] [CASE.toml] [CORES...]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/build/bin/propdune}
case_in=${2:-$here/validation/dem/repose-table5.toml}
shift $(($# > 2 ? 2 : $#)) || true
cores=("$@")
((${#cores[@]})) || cores=(1 2)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e '/^\[repose\]/a max_time = "0.93 s"\nrest_speed = "1e-6 m/s"' "$case_in" >"$tmp/case.toml"
have_liggghts=0
command -v liggghts >/dev/null && have_liggghts=1
echo "machine: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores; $(date -u +%Y-%m-%dT%H:%MZ)"
echo "case: $case_in (max_time 0.93 s, rest_speed 1e-6 m/s)"
if ((have_liggghts)); then
  "$bin" export liggghts "$tmp/case.toml" --out "$tmp/deck" >"$tmp/export.txt"
fi
printf '%-9s %5s %7s %8s %9s %16s %13s %10s\n' engine cores grains steps "wall s" "particle-steps/s" "RSS B/grain" "angle deg"
declare -A rate
for n in "${cores[@]}"; do
  sed "/^\[dem\]/a threads = $n" "$tmp/case.toml" >"$tmp/case-$n.toml"
  /usr/bin/time -f '%M' -o "$tmp/rss-p$n" "$bin" dem repose "$tmp/case-$n.toml" --out "$tmp/p$n" --quiet >/dev/null
  read -r grains steps wall angle < <(python3 -c "
import json; r = json.load(open('$tmp/p$n/repose_summary.json'))['result']
print(r['grains'], r['steps'], r['wall_seconds'], r['angle_fit_deg'])")
  rss=$(cat "$tmp/rss-p$n")
  rate[p$n]=$(python3 -c "print($grains * $steps / $wall)")
  printf '%-9s %5s %7s %8s %9.1f %16.3g %13.0f %10.2f\n' propdune "$n" "$grains" "$steps" "$wall" "${rate[p$n]}" \
    "$(python3 -c "print($rss * 1024 / $grains)")" "$angle"
  if ((have_liggghts)); then
    rm -rf "$tmp/l$n" && cp -r "$tmp/deck" "$tmp/l$n"
    launcher=()
    ((n > 1)) && launcher=(mpirun --allow-run-as-root --oversubscribe -np "$n")
    start=$(date +%s.%N)
    (cd "$tmp/l$n" && /usr/bin/time -f '%M' -o rss ${launcher[@]+"${launcher[@]}"} liggghts -in in.liggghts >log.txt 2>&1) ||
      { tail -20 "$tmp/l$n/log.txt"; exit 1; }
    end=$(date +%s.%N)
    "$bin" import liggghts "$tmp/l$n" --case "$tmp/case.toml" >"$tmp/import-$n.txt"
    read -r lgrains lsteps langle < <(python3 -c "
import json; r = json.load(open('$tmp/l$n/import_summary.json'))['result']
print(r['grains'], r['deck_steps'], r['angle_fit_deg'])")
    lwall=$(python3 -c "print($end - $start)")
    rate[l$n]=$(python3 -c "print($lgrains * $lsteps / $lwall)")
    # With mpirun, /usr/bin/time measures the launcher, not the ranks: no figure then.
    lrss=$( ((n == 1)) && python3 -c "print(f'{$(cat "$tmp/l$n/rss") * 1024 / $lgrains:.0f}')" || echo "-")
    printf '%-9s %5s %7s %8s %9.1f %16.3g %13s %10.2f\n' LIGGGHTS "$n" "$lgrains" "$lsteps" "$lwall" "${rate[l$n]}" \
      "$lrss" "$langle"
  fi
done
echo "(steps: propdune stops once 99 % of the grains are slower than rest_speed, LIGGGHTS runs the deck to its"
echo " end; the rates are per step. The deck puts LIGGGHTS' ranks along the cell's aperture, which the grains"
echo " fill throughout: equal shares, at the price of ghost grains on the cut.)"
if ((have_liggghts)); then
  for n in "${cores[@]}"; do
    python3 -c "
r = ${rate[p$n]} / ${rate[l$n]}
print(f'ratio propdune / LIGGGHTS on $n core(s): {r:.2f} (target >= 1.5: {\"met\" if r >= 1.5 else \"not met\"})')"
  done
fi
# The settled bed of 6000 grains on 2 threads (propdune_bench BM_dem_settled_bed/2; issue 15's
# target >= 1.7e7 particle-steps/s), when the benchmark binary is beside propdune.
bench_bin=$(cd "$(dirname "$bin")" && pwd)/propdune_bench
if [[ -x "$bench_bin" ]]; then
  (cd "$here" && "$bench_bin" --benchmark_filter='BM_dem_settled_bed/2/' --benchmark_format=json </dev/null) >"$tmp/settled.json"
  python3 - "$tmp/settled.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["benchmarks"][0]
r = b["items_per_second"]
print(f"settled bed, {b['particles']:.0f} grains, 2 threads: {r:.3g} particle-steps/s, "
      f"{b['bytes_per_particle']:.0f} B/grain (target >= 1.7e7: {'met' if r >= 1.7e7 else 'not met'})")
PY
fi
