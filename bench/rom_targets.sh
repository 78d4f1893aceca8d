#!/usr/bin/env bash
# The ROM's speed figures of issue 15, each beside its target, on this machine and one thread:
#   - the paper slot, 2 s of injection (examples/paper-slot-vertical.toml): in process
#     (propdune_bench BM_PaperSlot2s) under 20 ms;
#   - the field job, 60 min, N = 3000 (examples/field-design.toml): in process under 1 s, the
#     whole `propdune simulate` process under 1.5 s;
#   - the cost's exponent in N over N = 500 ... 8000 (propdune_bench BM_FieldScaling: the field
#     job's first 20 min) at most 1.15, and the steps' exponent beside it;
#   - the step count within +-15 % of the default's over rel_tol = 0.8 ... 1.2e-4 and over output
#     intervals (paper slot, whole-process runs);
#   - with --compare, the CFD-DEM / ROM wall-time ratio of `propdune compare
#     validation/cfd-dem/vertical.toml` at least 1e4 (a CFD-DEM run of about 2 min on 2 threads).
# Prints the machine, the commit and a table; exits 0 whether or not the targets are met (a
# benchmark reports, it does not gate). Run on a quiet machine: the figures are wall times.
# Usage: bench/rom_targets.sh [--compare] [--quick] [build folder (default build)]
#   --quick: the scaling at N = 500, 1000, 2000 only and three tolerances (a few minutes less).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
compare=0 quick=0 build="$root/build"
for a in "$@"; do
  case "$a" in
    --compare) compare=1 ;;
    --quick) quick=1 ;;
    -*) echo "rom_targets.sh: unknown option '$a' (allowed: --compare, --quick)" >&2; exit 2 ;;
    *) build=$(cd "$a" && pwd) || { echo "rom_targets.sh: no folder '$a'" >&2; exit 2; } ;;
  esac
done
for exe in propdune propdune_bench; do
  [[ -x "$build/bin/$exe" ]] || { echo "rom_targets.sh: no $build/bin/$exe (build the release preset first)" >&2; exit 2; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$root" # propdune_bench reads examples/ relative to the source root
OMP_NUM_THREADS=1 python3 - "$build/bin/propdune" "$build/bin/propdune_bench" "$work" "$compare" "$quick" <<'PY'
import json, math, os, platform, re, statistics, subprocess, sys, time

propdune, bench, work, with_compare, quick = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4] == "1", sys.argv[5] == "1"

def machine():
    model = platform.processor() or "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return f"{model}, {os.cpu_count()} cores; commit {commit}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"

def google_bench(filter_):
    r = subprocess.run([bench, f"--benchmark_filter={filter_}", "--benchmark_format=json"],
                       capture_output=True, text=True, check=True, stdin=subprocess.DEVNULL)
    return json.loads(r.stdout)["benchmarks"]

def case_with(src, name, numerics):
    """A copy of the case file src with [numerics] keys set (values are TOML literals)."""
    text = open(src).read()
    for key, value in numerics.items():
        pattern = re.compile(rf"(?m)^{key}\s*=.*$")
        line = f"{key} = {value}"
        text = pattern.sub(line, text) if pattern.search(text) else text.replace("[numerics]", f"[numerics]\n{line}", 1)
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(text)
    return path

def simulate(case, tag):
    out = os.path.join(work, tag)
    t0 = time.perf_counter()
    subprocess.run([propdune, "simulate", case, "--out", out], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    summary = json.load(open(os.path.join(out, "summary.json")))
    return wall, summary["cvode"]["steps"]

rows = []  # (figure, measured, target, met)
def row(figure, measured, target, met):
    """met: True, False, or None for a figure without a target."""
    rows.append((figure, measured, target, "-" if met is None else "yes" if met else "no"))

print(f"machine: {machine()}")

# Paper slot and field job, in process.
paper = google_bench("BM_PaperSlot2s$")[0]
row("paper slot 2 s, in process", f"{paper['real_time']:.0f} ms, {paper['cvode_steps']:.0f} steps", "< 20 ms",
    paper["real_time"] < 20)
field = google_bench("BM_FieldCase60min")[0]
row("field job 60 min N = 3000, in process", f"{field['real_time'] / 1e3:.2f} s, {field['cvode_steps']:.0f} steps",
    "< 1 s", field["real_time"] < 1e3)
wall, steps = simulate("examples/field-design.toml", "field")
row("field job, whole `propdune simulate`", f"{wall:.2f} s, {steps} steps", "< 1.5 s", wall < 1.5)

# Scaling in N: least-squares slope of log(cost) and log(steps) on log N.
scaling = google_bench("BM_FieldScaling/(500|1000|2000)/" if quick else "BM_FieldScaling")
def slope(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = statistics.fmean(lx), statistics.fmean(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
Ns = [b["cells"] for b in scaling]
cost_exp = slope(Ns, [b["real_time"] for b in scaling])
steps_exp = slope(Ns, [b["cvode_steps"] for b in scaling])
detail = ", ".join(f"N {int(b['cells'])}: {b['real_time']:.0f} ms / {b['cvode_steps']:.0f} steps" for b in scaling)
row("cost exponent in N (field, first 20 min)", f"{cost_exp:.2f} (steps {steps_exp:.2f}; {detail})", "<= 1.15",
    cost_exp <= 1.15)

# Step-count stability on the paper slot: tolerances and output intervals.
base_wall, base_steps = simulate("examples/paper-slot-vertical.toml", "paper")
row("paper slot, whole `propdune simulate`", f"{base_wall:.2f} s, {base_steps} steps", "-", None)
tols = ["0.8e-4", "1.0e-4", "1.2e-4"] if quick else ["0.8e-4", "0.9e-4", "1.0e-4", "1.1e-4", "1.2e-4"]
tol_steps = [simulate(case_with("examples/paper-slot-vertical.toml", f"tol{t}.toml", {"rel_tol": t}), f"tol{t}")[1]
             for t in tols]
def worst(steps):
    """The signed deviation from the default run's steps of largest magnitude."""
    return max((s / base_steps - 1 for s in steps), key=abs)
spread = worst(tol_steps)
row("paper slot steps over rel_tol " + " ".join(tols), " ".join(map(str, tol_steps)) + f" (worst {100 * spread:+.0f} %)",
    "within 15 %", abs(spread) <= 0.15)
intervals = ['"0.1 s"', '"0.5 s"', '"2 s"']
int_steps = [simulate(case_with("examples/paper-slot-vertical.toml", f"out{k}.toml", {"output_interval": v}), f"out{k}")[1]
             for k, v in enumerate(intervals)]
spread = worst(int_steps)
row("paper slot steps over output_interval " + " ".join(v.strip('"') for v in intervals),
    " ".join(map(str, int_steps)) + f" (worst {100 * spread:+.0f} %)", "within 15 %", abs(spread) <= 0.15)

if with_compare:
    out = os.path.join(work, "compare")
    subprocess.run([propdune, "compare", "validation/cfd-dem/vertical.toml", "--out", out, "--quiet"],
                   capture_output=True, text=True, check=True)
    c = json.load(open(os.path.join(out, "compare.json")))
    ratio = c["cfd_dem_wall_seconds"] / c["rom_wall_seconds"]
    row("CFD-DEM / ROM wall time, compare vertical.toml",
        f"{ratio:.3g} ({c['cfd_dem_wall_seconds']:.0f} s / {c['rom_wall_seconds']:.3g} s)", ">= 1e4", ratio >= 1e4)

width = max(len(r[0]) for r in rows)
print(f"{'figure':<{width}}  {'met':<3}  target       measured")
for figure, measured, target, met in rows:
    print(f"{figure:<{width}}  {met:<3}  {target:<11}  {measured}")
PY
