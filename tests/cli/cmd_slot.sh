#!/usr/bin/env bash
# CLI test of the CFD-DEM slot commands: `dem slot` on a short run of the example (files written,
# mass balance printed), `compare` (both models, metrics side by side), a resumed folder, and bad
# input (exit 2, the key named).
# Usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_slot.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

"$bin" dem --help 2>&1 | grep -q "slot" || fail "dem --help does not list slot"
"$bin" compare --help >/dev/null 2>&1 || fail "compare --help failed"

# A short run of the example: 0.1 s of injection.
sed -e 's/^\[cfd\]/[cfd]\nend_time = "0.1 s"/' -e 's/^output_interval = .*/output_interval = "0.05 s"/' \
  "$src/examples/cfd-dem/vertical.toml" > "$tmp/short.toml"
out=$("$bin" dem slot "$tmp/short.toml" --out "$tmp/slot" 2>"$tmp/err") || fail "dem slot exited $?: $out $(cat "$tmp/err")"
grep -q "inserted [0-9]* (.* kg) = in slot" <<<"$out" || fail "dem slot does not print the mass balance: $out"
grep -q "particle-steps/s" <<<"$out" || fail "dem slot does not print its speed: $out"
grep -q "ETA" "$tmp/err" || fail "dem slot shows no progress with ETA"
for f in bed_profiles.csv slot_series.csv grain_flux.csv slot_summary.json slot_grains.pvd slot_fluid.pvd; do
  [[ -s "$tmp/slot/$f" ]] || fail "dem slot did not write $f"
done
ls "$tmp/slot/vtk/"*_fluid.vti >/dev/null 2>&1 || fail "dem slot wrote no fluid VTK"
[[ -e "$tmp/slot/checkpoint.bin" ]] && fail "a finished run left its checkpoint"
[[ $(wc -l < "$tmp/slot/slot_series.csv") -eq 4 ]] || fail "slot_series.csv should hold t = 0, 0.05, 0.1 s"
grep -q '"resolved_inputs"' "$tmp/slot/slot_summary.json" || fail "the summary does not echo the inputs"

# Resume on a finished folder: nothing to resume, the run starts over and ends the same.
"$bin" dem slot "$tmp/short.toml" --out "$tmp/slot" --resume --quiet > "$tmp/out2" || fail "dem slot --resume exited $?"
diff <(grep "^grains:" <<<"$out") <(grep "^grains:" "$tmp/out2") >/dev/null || fail "a rerun differs: $(cat "$tmp/out2")"

# compare: ROM and CFD-DEM side by side.
out=$("$bin" compare --also-closures dem "$tmp/short.toml" --out "$tmp/cmp" --quiet 2>&1) || fail "compare exited $?: $out"
grep -q "ROM with closure set 'dem'" <<<"$out" || fail "compare does not print the other set's metrics: $out"
grep -q "crest_height_m" <<<"$out" || fail "compare does not print the metrics: $out"
grep -q "CFD-DEM / ROM" <<<"$out" || fail "compare does not print the time ratio: $out"
for f in compare.csv compare.json compare.gp compare_profiles.dat rom/summary.json cfd-dem/slot_summary.json; do
  [[ -s "$tmp/cmp/$f" ]] || fail "compare did not write $f"
done
# compare's values: each row holds the ROM's and the CFD-DEM run's metric at one time, and their
# difference. Checked against the two runs' own outputs: the crest height is recomputed here from
# the profiles each run wrote (rom/profiles.csv, cfd-dem/bed_profiles.csv) at the row's time,
# every value is the one its run reported at that time; abs_diff = rom - cfd_dem and
# rel_diff = abs_diff / |cfd_dem|; compare.csv holds the same rows as compare.json to 6 digits.
cmp_check=$(python3 - "$tmp/cmp" <<'PY' 2>&1
import csv, json, math, sys
d = sys.argv[1]
bad = []
rows = json.load(open(f"{d}/compare.json"))["metrics"]
if not rows:
    bad.append("compare.json has no metric rows")
def close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)
def profiles(path, hcol):
    out = {}
    for r in csv.DictReader(l for l in open(path) if not l.startswith("#")):
        out.setdefault(round(float(r["t_s"]), 9), []).append((float(r["x_m"]), float(r[hcol])))
    return out
rom = profiles(f"{d}/rom/profiles.csv", "h_m")
dem_hdr = [l for l in open(f"{d}/cfd-dem/bed_profiles.csv") if not l.startswith("#")][0].strip().split(",")
dem = profiles(f"{d}/cfd-dem/bed_profiles.csv", "h_m" if "h_m" in dem_hdr else dem_hdr[2])
case = json.load(open(f"{d}/compare.json"))["resolved_inputs"]
crest_rows = 0
for r in rows:
    t, name, a, b, dd, rel = r["t_s"], r["metric"], r["rom"], r["cfd_dem"], r["abs_diff"], r["rel_diff"]
    if a is not None and b is not None:
        if dd is None or not close(dd, a - b, 1e-12) and abs(dd - (a - b)) > 1e-15:
            bad.append(f"t={t} {name}: abs_diff {dd} != rom - cfd_dem = {a - b}")
        if b != 0 and (rel is None or not close(rel, (a - b) / abs(b), 1e-12)):
            bad.append(f"t={t} {name}: rel_diff {rel} != (rom - cfd_dem) / |cfd_dem| = {(a - b) / abs(b)}")
    elif dd is not None or rel is not None:
        bad.append(f"t={t} {name}: a difference without both values")
    if name == "crest_height_m":
        k = round(t, 9)
        if k not in rom or k not in dem:
            bad.append(f"t={t}: no ROM or CFD-DEM profile at the row's time")
            continue
        crest_rows += 1
        hr = max(h for _, h in rom[k]); hd = max(h for _, h in dem[k])
        if not close(a, hr, 1e-5):
            bad.append(f"t={t}: ROM crest {a} but rom/profiles.csv has max h {hr}")
        if not close(b, hd, 1e-5):
            bad.append(f"t={t}: CFD-DEM crest {b} but cfd-dem/bed_profiles.csv has max h {hd}")
if crest_rows == 0:
    bad.append("no crest_height_m row")
# Every value is the metric each run reported at that time (rom/summary.json output_times,
# cfd-dem/slot_summary.json samples), at full precision.
rom_t = {round(o["t_s"], 9): o["metrics"] for o in json.load(open(f"{d}/rom/summary.json"))["output_times"]}
dem_t = {round(o["t_s"], 9): o for o in json.load(open(f"{d}/cfd-dem/slot_summary.json"))["samples"]}
for r in rows:
    k = round(r["t_s"], 9)
    for side, table in (("rom", rom_t), ("cfd_dem", dem_t)):
        ref = table.get(k, {}).get(r["metric"], "missing")
        if ref == "missing":
            bad.append(f"t={r['t_s']} {r['metric']}: no {side} output at that time")
        elif (ref is None) != (r[side] is None) or (ref is not None and not close(ref, r[side], 1e-12)):
            bad.append(f"t={r['t_s']} {r['metric']}: compare's {side} value {r[side]} != the run's {ref}")
# compare.csv = compare.json to 6 significant digits
csv_rows = list(csv.DictReader(open(f"{d}/compare.csv")))
if len(csv_rows) != len(rows):
    bad.append(f"compare.csv has {len(csv_rows)} rows, compare.json {len(rows)}")
for c, j in zip(csv_rows, rows):
    for key in ("rom", "cfd_dem", "abs_diff", "rel_diff"):
        v = j[key]
        if (c[key] == "") != (v is None) or (v is not None and not close(float(c[key]), v, 1e-5) and abs(v) > 1e-300):
            bad.append(f"compare.csv {c['t_s']} {c['metric']} {key} = {c[key]!r}, compare.json {v}")
print("\n".join(bad[:10]) if bad else f"ok: {len(rows)} rows, {crest_rows} crest rows checked")
sys.exit(1 if bad else 0)
PY
) || fail "compare's values: $cmp_check"

# --also-closures: compare_closures.csv holds compare.csv's rows under the case's set and as many
# rows for 'dem' against the same CFD-DEM values, with the ROM's own values (the crest differs);
# compare.json's "beside" has them at full precision.
also_check=$(python3 - "$tmp/cmp" <<'PY'
import csv, json, sys
d = sys.argv[1]
base = list(csv.DictReader(open(f"{d}/compare.csv")))
rows = list(csv.DictReader(open(f"{d}/compare_closures.csv")))
j = json.load(open(f"{d}/compare.json"))
bad = []
own = [r for r in rows if r["closure_set"] == j["closure_set"]]
dem = [r for r in rows if r["closure_set"] == "dem"]
if len(own) != len(base) or len(dem) != len(base) or len(rows) != 2 * len(base):
    bad.append(f"compare_closures.csv: {len(own)} own and {len(dem)} dem rows of {len(rows)}; compare.csv {len(base)}")
for a, b in zip(own, base):
    if any(a[k] != b[k] for k in b):
        bad.append(f"own row {a} != compare.csv {b}")
for a, b in zip(dem, base):
    if (a["t_s"], a["metric"], a["cfd_dem"]) != (b["t_s"], b["metric"], b["cfd_dem"]):
        bad.append(f"dem row {a} not against compare.csv's CFD-DEM {b}")
if not any(a["rom"] != b["rom"] for a, b in zip(dem, base) if a["metric"] == "crest_height_m"):
    bad.append("the dem set's ROM crest equals the default's at every time")
bs = j.get("beside", [])
if len(bs) != 1 or bs[0]["label"] != "dem" or len(bs[0]["metrics"]) != len(dem):
    bad.append(f"compare.json beside: {[(b['label'], len(b['metrics'])) for b in bs]}")
else:
    for a, m in zip(dem, bs[0]["metrics"]):
        v = m["rom"]
        if (a["rom"] == "") != (v is None) or (v is not None and abs(float(a["rom"]) - v) > 1e-5 * max(abs(v), 1e-300)):
            bad.append(f"compare_closures.csv dem {a['t_s']} {a['metric']} rom {a['rom']!r}, compare.json {v}")
print("\n".join(bad[:10]) if bad else f"ok: {len(dem)} rows beside")
sys.exit(1 if bad else 0)
PY
) || fail "compare --also-closures: $also_check"
# A bad set fails before any folder is touched: exit 2, the option and the value named, the
# complete comparison already in the folder left as it was (marker, rom/, files).
before=$(cd "$tmp/cmp" && find . -type f -newer compare.json | sort; md5sum compare.json rom/summary.json)
for arg in no-such-set "" default dem,dem; do
  args=(--also-closures "$arg")
  [[ $arg == dem,dem ]] && args=(--also-closures dem --also-closures dem)
  err=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet "${args[@]}" 2>&1 >/dev/null)
  rc=$?
  [[ $rc -eq 2 ]] || fail "--also-closures '$arg': exit $rc, expected 2: $err"
  grep -q -- "--also-closures '${arg%%,*}'" <<<"$err" || fail "--also-closures '$arg': the message does not name it: $err"
done
after=$(cd "$tmp/cmp" && find . -type f -newer compare.json | sort; md5sum compare.json rom/summary.json)
[[ "$before" == "$after" ]] || fail "a bad --also-closures touched the finished comparison: $before // $after"
# The other set's [range]: at pp mu_s = 0.8, beyond the dem set's collapse runs (0.3-0.6), the
# warning is printed and kept in compare.json's beside.
sed 's/^pp_static_friction = .*/pp_static_friction = 0.8/' "$tmp/short.toml" > "$tmp/short-mu08.toml"
grep -q "^pp_static_friction = 0.8" "$tmp/short-mu08.toml" || fail "the test case has no pp_static_friction line to change"
out=$("$bin" compare "$tmp/short-mu08.toml" --out "$tmp/cmp-mu08" --quiet --also-closures dem 2>&1) || fail "compare (mu_s 0.8) exited $?: $out"
grep -q "warning: closure set 'dem': contacts.pp_static_friction" <<<"$out" || fail "no range warning for the dem set: $out"
python3 -c "
import json, sys
b = json.load(open(sys.argv[1]))['beside'][0]
sys.exit(0 if any('pp_static_friction' in w for w in b['warnings']) else 1)" "$tmp/cmp-mu08/compare.json" ||
  fail "compare.json's beside does not keep the dem set's range warning"
# A rerun without --also-closures leaves no compare_closures.csv of the former run behind.
"$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet > /dev/null 2>&1 || fail "compare rerun exited $?"
[[ -e "$tmp/cmp/compare_closures.csv" ]] && fail "a rerun without --also-closures kept compare_closures.csv"
grep -q '"beside": \[\]' "$tmp/cmp/compare.json" || fail "a rerun without --also-closures: compare.json's beside is not empty"

# compare --seeds 2: a second CFD-DEM run with [dem] seed 2 in cfd-dem-seed-2/. Each row's
# CFD-DEM value is the mean of the two runs' own samples (their slot_summary.json), cfd_dem_sd
# |a - b| / sqrt 2 where both define it, cfd_dem_runs their count; the first run is the single
# run's (same seed) bit for bit.
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp-seeds" --quiet --seeds 2 --also-closures dem 2>&1) ||
  fail "compare --seeds 2 exited $?: $out"
grep -q "an ensemble of 2 runs, \[dem\] seed 1 .. 2" <<<"$out" || fail "compare --seeds does not name the ensemble: $out"
[[ -s "$tmp/cmp-seeds/cfd-dem-seed-2/slot_summary.json" ]] || fail "compare --seeds 2 did not write cfd-dem-seed-2/"
seeds_check=$(python3 - "$tmp/cmp-seeds" "$tmp/cmp" <<'PY'
import json, math, sys
d, single = sys.argv[1], sys.argv[2]
j = json.load(open(f"{d}/compare.json"))
bad = []
if j.get("cfd_dem_seeds") != [1, 2]:
    bad.append(f"cfd_dem_seeds {j.get('cfd_dem_seeds')}")
runs = [{round(o["t_s"], 9): o for o in json.load(open(f"{d}/{sub}/slot_summary.json"))["samples"]}
        for sub in ("cfd-dem", "cfd-dem-seed-2")]
one = {(round(r["t_s"], 9), r["metric"]): r["cfd_dem"] for r in json.load(open(f"{single}/compare.json"))["metrics"]}
differ = 0
for r in j["metrics"]:
    k = round(r["t_s"], 9)
    v = [run[k][r["metric"]] for run in runs if run[k][r["metric"]] is not None]
    if r["cfd_dem_runs"] != len(v):
        bad.append(f"{k} {r['metric']}: cfd_dem_runs {r['cfd_dem_runs']}, {len(v)} runs define it")
        continue
    if v and abs(r["cfd_dem"] - sum(v) / len(v)) > 1e-12 * max(abs(r["cfd_dem"]), 1e-300):
        bad.append(f"{k} {r['metric']}: cfd_dem {r['cfd_dem']} is not the mean of {v}")
    if len(v) == 2:
        sd = abs(v[0] - v[1]) / math.sqrt(2)
        if abs(r["cfd_dem_sd"] - sd) > 1e-9 * max(sd, 1e-300):
            bad.append(f"{k} {r['metric']}: cfd_dem_sd {r['cfd_dem_sd']}, expected {sd}")
        differ += v[0] != v[1]
    if runs[0][k][r["metric"]] != one.get((k, r["metric"])):
        bad.append(f"{k} {r['metric']}: the first run {runs[0][k][r['metric']]} != the single run's {one.get((k, r['metric']))}")
if differ == 0:
    bad.append("the two seeds gave the same metrics everywhere: the seed did not reach the second run")
# the second run's summary names its seed
seed_rows = [p for p in json.load(open(f"{d}/cfd-dem-seed-2/slot_summary.json"))["resolved_inputs"] if p["key"] == "dem.seed"]
if len(seed_rows) != 1 or seed_rows[0]["value"] != "2" or seed_rows[0]["source"] != "derived":
    bad.append(f"cfd-dem-seed-2/slot_summary.json names its seed as {seed_rows}")
# --also-closures beside an ensemble: the other set's rows against the same means and counts
import csv
own = {(r["t_s"], r["metric"]): r for r in csv.DictReader(open(f"{d}/compare.csv"))}
for r in csv.DictReader(open(f"{d}/compare_closures.csv")):
    o = own.get((r["t_s"], r["metric"]))
    if o is None or (r["cfd_dem"], r["cfd_dem_sd"], r["cfd_dem_runs"]) != (o["cfd_dem"], o["cfd_dem_sd"], o["cfd_dem_runs"]):
        bad.append(f"compare_closures.csv {r['closure_set']} {r['t_s']} {r['metric']} not against compare.csv's ensemble {o}")
print("\n".join(bad[:10]) if bad else f"ok: {len(j['metrics'])} rows, {differ} differ between the seeds")
sys.exit(1 if bad else 0)
PY
) || fail "compare --seeds: $seeds_check"
# --resume on the finished ensemble: both runs are read back from their summaries (the first with
# its bank profiles, for the plot), none reruns; the rows and the plot's data come out the same.
cp "$tmp/cmp-seeds/compare.csv" "$tmp/seeds-first.csv"
cp "$tmp/cmp-seeds/compare_profiles.dat" "$tmp/seeds-first.dat"
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp-seeds" --quiet --seeds 2 --resume 2>&1) ||
  fail "compare --seeds 2 --resume exited $?: $out"
grep -q "seed 1: the finished run in cfd-dem/ (read back, not rerun)" <<<"$out" ||
  fail "compare --seeds --resume reran the finished first run: $out"
grep -q "seed 2: the finished run in cfd-dem-seed-2/ (read back, not rerun)" <<<"$out" ||
  fail "compare --seeds --resume reran the finished member: $out"
cmp -s "$tmp/cmp-seeds/compare.csv" "$tmp/seeds-first.csv" || fail "compare --seeds --resume changed the rows"
cmp -s "$tmp/cmp-seeds/compare_profiles.dat" "$tmp/seeds-first.dat" || fail "compare --seeds --resume changed the profiles"
# A first run whose bank profiles are damaged is made again, not read with a hole in its plot.
sed -i '3d' "$tmp/cmp-seeds/cfd-dem/bed_profiles.csv"
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp-seeds" --quiet --seeds 2 --resume 2>&1) ||
  fail "compare --seeds 2 --resume (damaged profiles) exited $?: $out"
grep -q "seed 1: the finished run in cfd-dem/" <<<"$out" && fail "compare --resume read a damaged bed_profiles.csv: $out"
grep -q "seed 1: t = " <<<"$out" || fail "compare --resume did not rerun the first run with damaged profiles: $out"
grep -q "seed 2: the finished run in cfd-dem-seed-2/ (read back, not rerun)" <<<"$out" ||
  fail "compare --resume reran the finished member beside a damaged first run: $out"
cmp -s "$tmp/cmp-seeds/compare.csv" "$tmp/seeds-first.csv" || fail "compare --resume's rerun changed the rows"
cmp -s "$tmp/cmp-seeds/compare_profiles.dat" "$tmp/seeds-first.dat" || fail "compare --resume's rerun changed the profiles"
# One run alone: read back whole, its time marked as read back; a linked bed_profiles.csv is not read.
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet --resume 2>&1) || fail "compare --resume exited $?: $out"
grep -q "CFD-DEM: the finished run in cfd-dem/ (read back, not rerun)" <<<"$out" || fail "compare --resume reran a finished run: $out"
grep -q "(as it ran, read back)" <<<"$out" || fail "compare --resume does not mark the read-back wall time: $out"
python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["cfd_dem_read_back"] is True else 1)' \
  "$tmp/cmp/compare.json" || fail "compare.json does not mark the CFD-DEM run (and its wall time) as read back"
# A finished run of another build (its git commit) is made again: the physics may have changed.
python3 - "$tmp/cmp/cfd-dem/slot_summary.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); j["git_commit"] = "0" * 40
open(sys.argv[1], "w").write(json.dumps(j, indent=2) + "\n")
PY
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet --resume 2>&1) || fail "compare --resume (other build) exited $?: $out"
grep -q "the finished run in cfd-dem/" <<<"$out" && fail "compare --resume read back another build's run: $out"
mv "$tmp/cmp/cfd-dem/bed_profiles.csv" "$tmp/profiles-elsewhere.csv"
ln -s "$tmp/profiles-elsewhere.csv" "$tmp/cmp/cfd-dem/bed_profiles.csv"
out=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp" --quiet --resume 2>&1) || fail "compare --resume (linked profiles) exited $?: $out"
grep -q "the finished run in cfd-dem/" <<<"$out" && fail "compare --resume read a linked bed_profiles.csv: $out"
# A smaller ensemble in the same folder removes the former member's folder (not of this set).
"$bin" compare "$tmp/short.toml" --out "$tmp/cmp-seeds" --quiet > /dev/null 2>&1 || fail "compare (one run) exited $?"
[[ -e "$tmp/cmp-seeds/cfd-dem-seed-2" ]] && fail "a one-run comparison kept the former ensemble's cfd-dem-seed-2/"
# A bad --seeds: exit 2, the option, the value and the range named, before any folder is made.
for n in 0 51 abc 2.5; do
  err=$("$bin" compare "$tmp/short.toml" --out "$tmp/cmp-bad-seeds" --quiet --seeds "$n" 2>&1 >/dev/null)
  rc=$?
  [[ $rc -eq 2 ]] || fail "--seeds $n: exit $rc, expected 2: $err"
  grep -q -- "--seeds: $n is not" <<<"$err" && grep -q "1 \.\. 50" <<<"$err" || fail "--seeds $n: the message does not name it and the range: $err"
  [[ -e "$tmp/cmp-bad-seeds" ]] && fail "--seeds $n: the output folder was made"
done

# Bad input: exit 2, key and allowed values named.
sed 's/^time_step = .*/time_step = "5e-4 s"\nturbulence = "rans"/' "$tmp/short.toml" > "$tmp/bad.toml"
err=$("$bin" dem slot "$tmp/bad.toml" --out "$tmp/bad" 2>&1 >/dev/null)
rc=$?
[[ $rc -eq 2 ]] || fail "bad cfd.turbulence: exit $rc, expected 2"
grep -q "turbulence" <<<"$err" && grep -q "laminar" <<<"$err" || fail "bad cfd.turbulence: message does not name the key and the choices: $err"
[[ -e "$tmp/bad/slot_summary.json" ]] && fail "a bad case wrote a summary"

if [[ $fails -gt 0 ]]; then echo "$fails failure(s)" >&2; exit 1; fi
echo "cmd_slot: all passed"
