#!/usr/bin/env python3
"""The scatter of one slot CFD-DEM run: the same case run with several random seeds.

A slot run's grains enter at random positions and sizes (`[dem] seed`). Its bank is the outcome
of a granular flow, so a change of seed, or of rounding, moves its metrics: the build angle of
the horizontal well went from 38.1 to 30.2 deg for a change in the last bits of the contact
arithmetic (docs/results.md section 5.7). This script runs each case once per seed and reports
the final dune metrics' (and the late crest's: its mean over the last 20 % of the run, as
`propdune validate` takes it) mean, standard deviation and standard error over the seeds, and, for
two or more cases, each case's difference from the first with its standard error (independent
ensembles: se = sqrt(se_1^2 + se_k^2)). (`propdune compare CASE --seeds N` runs one case's ensemble
beside the ROM and differences the ROM from its mean; this script compares cases with each other.)

    python3 validation/consistency/seed_ensemble.py build/bin/propdune OUT CASE [CASE ...] \
        --seeds N [--first S] [--threads T]

Each member runs `propdune dem slot` on a copy of its case with `seed = S + k` (and `threads`)
written into its [dem] table (OUT/<case>/cases/seed-<s>.toml), its output in OUT/<case>/seed-<s>/.
A member whose folder holds a finished run (slot_summary.json, the run's commit marker) is read,
not rerun, so a killed ensemble resumes; the member that was running is rerun from its start.
The binary is called with an argument list, never through a shell. Limits: a case that sets
[dem] seed is refused (its seed would be overwritten); a case that names other files by relative
path would not find them from the copy. Standard library only (Python 3.11: tomllib).
"""
import argparse
import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

METRICS = ["crest_height_m", "build_angle_deg", "drawdown_angle_deg", "unfilled_area_m2",
           "dune_length_m", "placed_mass_kg", "flowed_out_mass_kg"]
# Also per run: the crest's mean over the samples of the last 20 % of the run, the quantity of
# `propdune validate`'s seed-slot-cfd-dem trends (src/validate/suites_cfd_dem.cpp).
LATE = "crest_late_m"
# The [dem] seed key's largest value (DemSettings::max_seed, include/propdune/core/case.hpp).
LARGEST_SEED = 2_000_000_000


def member_case(text, seed, threads):
    """The case text with seed (and threads) in its [dem] table."""
    keys = f"seed = {seed}\n" + (f"threads = {threads}\n" if threads else "")
    header = re.compile(r"^[ \t]*\[dem\][ \t]*(#.*)?$", re.MULTILINE)
    m = header.search(text)
    if m:
        out = text[:m.end()] + "\n" + keys + text[m.end() + 1:]
    else:
        out = text.rstrip("\n") + "\n\n[dem]\n" + keys
    if tomllib.loads(out)["dem"].get("seed") != seed:  # the copy must still be one valid case
        sys.exit(f"seed_ensemble: could not write seed {seed} into the case's [dem] table")
    return out


def check_case(case_path, threads):
    """Refuses, before anything runs, a case the ensemble would misread."""
    try:
        dem = tomllib.loads(case_path.read_text()).get("dem", {})
    except (OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"seed_ensemble: {case_path}: {e}")
    if "seed" in dem:
        sys.exit(f"seed_ensemble: {case_path} sets [dem] seed = {dem['seed']}; remove it to run an ensemble")
    if threads and "threads" in dem:
        sys.exit(f"seed_ensemble: {case_path} sets [dem] threads; drop --threads or the key")


def run_member(propdune, case_path, seed, threads, root):
    text = member_case(case_path.read_text(), seed, threads)
    out = root / f"seed-{seed}"
    summary = out / "slot_summary.json"
    copy = root / "cases" / f"seed-{seed}.toml"
    # A finished member is kept only if it ran this very case text (the case or --threads may
    # have changed since); a killed one continues from its checkpoint (dem slot --resume).
    if not (summary.exists() and copy.exists() and copy.read_text() == text):
        summary.unlink(missing_ok=True)
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(text)
        print(f"  seed {seed}: running", flush=True)
        rc = subprocess.run([propdune, "dem", "slot", str(copy), "--out", str(out), "--quiet", "--resume"]).returncode
        if rc != 0:
            sys.exit(f"seed_ensemble: {case_path.name}, seed {seed}: propdune dem slot exited {rc} (its output is in {out})")
    summary_json = json.loads(summary.read_text())
    final, samples = summary_json["final"], summary_json["samples"]
    row = {k: final.get(k) for k in METRICS}
    late = [q["crest_height_m"] for q in samples if q["t_s"] >= 0.8 * final["t_s"] - 1e-9]
    row[LATE] = sum(late) / len(late)
    return row


def stats(values):
    v = [x for x in values if x is not None]
    n = len(v)
    if n == 0:
        return None
    mean = sum(v) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else None
    return {"n": n, "mean": mean, "sd": sd, "se": None if sd is None else sd / math.sqrt(n), "min": min(v), "max": max(v)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("propdune", help="the propdune binary")
    ap.add_argument("out", type=Path, help="output folder")
    ap.add_argument("cases", nargs="+", type=Path, help="slot case files (the first is the reference)")
    ap.add_argument("--seeds", type=int, required=True, help="members per case (at least 2)")
    ap.add_argument("--first", type=int, default=1, help="the first seed (default 1, the key's default)")
    ap.add_argument("--threads", type=int, default=0, help="[dem] threads of each member (default: the case's)")
    a = ap.parse_args()
    if a.seeds < 2 or a.first < 0 or a.first + a.seeds - 1 > LARGEST_SEED or a.threads < 0:
        sys.exit("seed_ensemble: --seeds must be at least 2, the seeds within 0 .. 2e9, --threads >= 0")
    if len({c.stem for c in a.cases}) != len(a.cases):
        sys.exit("seed_ensemble: two cases with the same file name (each gets OUT/<name>/)")
    for case in a.cases:
        check_case(case, a.threads)
    results = {}
    for case in a.cases:
        name = case.stem
        print(f"{name}: seeds {a.first} .. {a.first + a.seeds - 1}", flush=True)
        rows = [run_member(a.propdune, case, s, a.threads, a.out / name) for s in range(a.first, a.first + a.seeds)]
        results[name] = {"members": rows, "stats": {k: stats([r[k] for r in rows]) for k in METRICS + [LATE]}}
    nan = float("nan")
    print()
    for name, r in results.items():
        print(f"{name} ({a.seeds} seeds from {a.first}): final metrics, and the late crest ({LATE})")
        print(f"  {'metric':22s} {'mean':>12s} {'sd':>11s} {'se':>11s} {'min':>12s} {'max':>12s}  runs")
        for k in METRICS + [LATE]:
            s = r["stats"][k]
            if s is None:
                print(f"  {k:22s} {'(undefined in every run)':>40s}")
                continue
            sd, se = ("", "") if s["sd"] is None else (f"{s['sd']:.4g}", f"{s['se']:.4g}")
            print(f"  {k:22s} {s['mean']:12.6g} {sd:>11s} {se:>11s} {s['min']:12.6g} {s['max']:12.6g}  {s['n']}")
        print("  per seed: " + "; ".join(
            f"{a.first + i}: crest {nan if m['crest_height_m'] is None else m['crest_height_m']:.5g} m, build "
            f"{nan if m['build_angle_deg'] is None else m['build_angle_deg']:.1f}, drawdown "
            f"{nan if m['drawdown_angle_deg'] is None else m['drawdown_angle_deg']:.1f} deg" for i, m in enumerate(r["members"])))
    names = list(results)
    for other in names[1:]:
        print(f"\n{other} - {names[0]}:")
        for k in METRICS + [LATE]:
            s0, s1 = results[names[0]]["stats"][k], results[other]["stats"][k]
            if s0 is None or s1 is None or s0["n"] < 2 or s1["n"] < 2:
                print(f"  {k:22s} (not defined in two runs of each)")
                continue
            d, se = s1["mean"] - s0["mean"], math.sqrt(s0["se"] ** 2 + s1["se"] ** 2)
            rel = f"{100 * d / abs(s0['mean']):+.2f} %" if s0["mean"] else ""
            print(f"  {k:22s} {d:+12.5g} +- {se:.3g} (se)  {rel}  ({d / se:+.1f} se)" if se > 0 else f"  {k:22s} {d:+12.5g}")
    (a.out / "ensemble.json").write_text(json.dumps(
        {"first_seed": a.first, "seeds": a.seeds, "cases": {n: {"file": str(c), **results[n]}
                                                            for n, c in zip(names, a.cases)}}, indent=1) + "\n")
    print(f"\nwrote {a.out / 'ensemble.json'}")


if __name__ == "__main__":
    main()
