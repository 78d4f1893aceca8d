#!/usr/bin/env bash
# CLI test of `export liggghts` and `import liggghts` (no LIGGGHTS needed: tests/peer/ runs it):
# the deck and the data file of a small collapse test hold the case's grains, materials and
# walls; a Young's modulus LIGGGHTS refuses is refused naming the key (exit 2, nothing written);
# import reads a dump the deck's format and refuses a folder without dumps and a malformed dump,
# naming the file and the line.
# Usage: cmd_export.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_export.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_export.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }

sed -e 's/^column_height = .*/column_height = "5 mm"/' -e 's/^column_width = .*/column_width = "5 mm"/' \
    -e 's/^cell_depth = .*/cell_depth = "3 mm"/' -e 's/^cell_length = .*/cell_length = "20 mm"/' \
    "$src/validation/dem/repose-table5.toml" >"$tmp/small.toml"
"$bin" export liggghts "$tmp/small.toml" --out "$tmp/deck" >"$tmp/out.txt" 2>&1 || fail "export exited $?: $(cat "$tmp/out.txt")"
deck=$tmp/deck/in.liggghts
for want in "read_data grains.data" "pair_style gran model hertz tangential history rolling_friction cdt" \
            "youngsModulus peratomtype 5000000" "coefficientFriction peratomtypepair 2 0.6 0.1944" \
            "coefficientRollingFriction peratomtypepair 2 0.1 0.00065" "primitive type 2 zplane 0" \
            "primitive type 2 xplane 0.005" "unfix wall_gate" "check/timestep/gran" "dump grains all custom"; do
  grep -qF -- "$want" "$deck" || fail "in.liggghts has no '$want'"
done
# The ranks go along the narrowest axis of the box (the cell's depth y here: 3 mm against 20 mm and the
# column's height), before the box is read.
grep -n -- "^processors 1 \* 1$" "$deck" | cut -d: -f1 | { read -r p; r=$(grep -n "^read_data" "$deck" | cut -d: -f1)
  [[ -n "$p" && -n "$r" && "$p" -lt "$r" ]]; } || fail "in.liggghts: no 'processors 1 * 1' before read_data"
n=$(grep -oE '^[0-9]+ atoms' "$tmp/deck/grains.data" | cut -d' ' -f1)
rows=$(awk '/^Atoms/{a=1; next} a && NF == 7' "$tmp/deck/grains.data" | wc -l)
[[ -n "$n" && "$n" -gt 100 && "$n" == "$rows" ]] || fail "grains.data: $n atoms announced, $rows rows"
grep -q "$n grains" "$tmp/out.txt" || fail "export does not print the grain count"

sed 's/^young_modulus = .*/young_modulus = "1e6 Pa"/' "$tmp/small.toml" >"$tmp/soft.toml"
rc=0
err=$("$bin" export liggghts "$tmp/soft.toml" --out "$tmp/soft" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "dem.young_modulus" <<<"$err" && grep -q "5e+06" <<<"$err" || fail "soft E: exit $rc: $err"
[[ -e "$tmp/soft/in.liggghts" ]] && fail "soft E: a deck was written"

mkdir -p "$tmp/empty"
rc=0
err=$("$bin" import liggghts "$tmp/empty" --case "$tmp/small.toml" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "no dump" <<<"$err" || fail "import of an empty folder: exit $rc: $err"

sed 's/^rolling_model = .*/rolling_model = "epsd"/' "$tmp/small.toml" >"$tmp/epsd.toml"
rc=0
err=$("$bin" export liggghts "$tmp/epsd.toml" --out "$tmp/epsd" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "dem.rolling_model" <<<"$err" || fail "epsd: exit $rc: $err"

# A dump in the deck's format at the deck's last step: the export's grains, at rest where placed.
steps=$(awk '/^run /{s += $2} END {print s}' "$deck")
mkdir -p "$tmp/run"
awk -v n="$n" -v step="$steps" 'BEGIN {print "ITEM: TIMESTEP"; print step; print "ITEM: NUMBER OF ATOMS"; print n;
  print "ITEM: BOX BOUNDS ff ff ff"; print "0 1"; print "0 1"; print "0 1";
  print "ITEM: ATOMS id type radius x y z vx vy vz"}
  /^Atoms/ {a = 1; next} a && NF == 7 {print $1, $2, $3 / 2, $5, $6, $7, 0, 0, 0}' "$tmp/deck/grains.data" \
  >"$tmp/run/dump.$steps.liggghts"
"$bin" import liggghts "$tmp/run" --case "$tmp/small.toml" >"$tmp/imp.txt" 2>&1 || fail "import exited $?: $(cat "$tmp/imp.txt")"
grep -q "step $steps" "$tmp/imp.txt" && grep -q "at rest" "$tmp/imp.txt" || fail "import: $(cat "$tmp/imp.txt")"
[[ -s "$tmp/run/import_summary.json" ]] || fail "import wrote no import_summary.json"
! grep -q "stopped before the end" "$tmp/imp.txt" || fail "a complete run warned: $(cat "$tmp/imp.txt")"
# A run that stopped half-way after the gate: measured, and warned of.
read -r settle run < <(awk '/^run /{r[n++] = $2} END {print r[0], r[1]}' "$deck")
half=$((settle + run / 2))
mkdir -p "$tmp/half"
sed "2s/.*/$half/" "$tmp/run/dump.$steps.liggghts" >"$tmp/half/dump.$half.liggghts"
"$bin" import liggghts "$tmp/half" --case "$tmp/small.toml" >"$tmp/half.txt" 2>&1 || fail "half run: exit $?: $(cat "$tmp/half.txt")"
grep -q "step $half of the deck's $steps: LIGGGHTS stopped before the end" "$tmp/half.txt" || fail "half run: $(cat "$tmp/half.txt")"
grep -q '"complete": false' "$tmp/half/import_summary.json" || fail "half run: summary $(cat "$tmp/half/import_summary.json")"
# Before the gate is lifted (step 100) a pile is not measured.
mkdir -p "$tmp/early"
sed '2s/.*/100/' "$tmp/run/dump.$steps.liggghts" >"$tmp/early/dump.100.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/early" --case "$tmp/small.toml" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "after the gate" <<<"$err" || fail "early dump: exit $rc: $err"
sed -i '12s/.*/1 1 x 0 0 0 0 0 0/' "$tmp/run/dump.$steps.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/run" --case "$tmp/small.toml" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "dump.$steps.liggghts:12:" <<<"$err" || fail "malformed dump: exit $rc: $err"
sed -i '12s/.*/1 1 -1e-4 0 0 0 0 0 0/' "$tmp/run/dump.$steps.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/run" --case "$tmp/small.toml" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "radius" <<<"$err" || fail "negative radius: exit $rc: $err"
rm "$tmp/run/dump.$steps.liggghts"
mkfifo "$tmp/run/dump.$((steps + 1)).liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/run" --case "$tmp/small.toml" 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "not a regular file" <<<"$err" || fail "a FIFO dump: exit $rc: $err"

# The bounce test: the deck (one grain, the plate as a mesh), and an import of a trajectory made
# here with a known restitution: a ballistic fall, an impact of no duration at the touch that
# keeps the tangential velocity and reverses the normal one times E, the ballistic flight after.
# Eqs 2-4 and the normal-speed ratio must give E back to round-off, from dumps at the deck's
# interval (the flights between dumps are solved exactly, not interpolated).
bcase=$src/examples/dem/calibration-plexiglass.toml
"$bin" export liggghts "$bcase" --out "$tmp/bounce" --experiment bounce >"$tmp/bexp.txt" 2>&1 || fail "bounce export: $(cat "$tmp/bexp.txt")"
for want in "fix plate all mesh/surface file plate.stl type 2" "mesh n_meshes 1 meshes plate" "trajectory.liggghts"; do
  grep -qF -- "$want" "$tmp/bounce/in.liggghts" || fail "bounce in.liggghts has no '$want'"
done
[[ $(grep -c "facet normal 0.7071" "$tmp/bounce/plate.stl") == 2 ]] || fail "plate.stl: $(cat "$tmp/bounce/plate.stl")"
python3 - "$tmp/bounce" 0.37 <<'PY' || fail "could not write the synthetic trajectory"
import math, re, sys
d, e = sys.argv[1], float(sys.argv[2])
deck = open(f"{d}/in.liggghts").read()
dt = float(re.search(r"^timestep (\S+)", deck, re.M).group(1))
every = int(re.search(r"^dump path all custom (\d+)", deck, re.M).group(1))
atom = [l.split() for l in open(f"{d}/grains.data") if re.match(r"^1 1 ", l)][0]
r, x0, z0 = float(atom[2]) / 2, float(atom[4]), float(atom[6])
g, s = 9.81, math.sqrt(0.5)
nx, nz = s, s
t_touch = math.sqrt(2 * (z0 - r / s) / g)          # falls to z = r / cos 45 on the line x = 0
v_touch = -g * t_touch
vn, vt = v_touch * nz, v_touch * (-s)              # normal (into the plate < 0) and along u = (cos, 0, -sin)
vn2 = -e * vn
vx1, vz1 = vn2 * nx + vt * s, vn2 * nz + vt * (-s)
xc, zc = 0.0, r / s
with open(f"{d}/trajectory.liggghts", "w") as f:
    step = 0
    while True:
        t = step * dt
        if t < t_touch:
            x, z, vx, vz = x0, z0 - 0.5 * g * t * t, 0.0, -g * t
        else:
            tau = t - t_touch
            x, z, vx, vz = xc + vx1 * tau, zc + vz1 * tau - 0.5 * g * tau * tau, vx1, vz1 - g * tau
        if z < -0.2:
            break
        f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
                f"ITEM: ATOMS id type radius x y z vx vy vz\n1 1 {r!r} {x!r} 0 {z!r} {vx!r} 0 {vz!r}\n")
        step += every
PY
"$bin" import liggghts "$tmp/bounce" --case "$bcase" --experiment bounce >"$tmp/bimp.txt" 2>&1 || fail "bounce import: $(cat "$tmp/bimp.txt")"
python3 - "$tmp/bounce/import_summary.json" 0.37 <<'PY' || fail "bounce import: $(cat "$tmp/bimp.txt")"
import json, sys
r = json.load(open(sys.argv[1]))["result"]
e = float(sys.argv[2])
ok = abs(r["e_measured_eqs_2_4"] - e) < 1e-12 and abs(r["e_direct"] - e) < 1e-12
print(f"synthetic bounce, e = {e}: Eqs 2-4 {r['e_measured_eqs_2_4']!r}, direct {r['e_direct']!r}")
sys.exit(0 if ok else 1)
PY
# A trajectory that never meets the plate: refused, naming the file.
sed -i 's/^1 1 \(\S*\) \(\S*\) 0 \(\S*\) .*/1 1 \1 0.5 0 \3 0 0 -1/' "$tmp/bounce/trajectory.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/bounce" --case "$bcase" --experiment bounce 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "trajectory.liggghts: no impact" <<<"$err" || fail "bounce without an impact: exit $rc: $err"

# The tilt test: the deck (the block one translating body of four grains, each a quarter of the
# plate's mass; gravity turned by a variable), and an import of a track made here: the block at
# rest until t0, then down the plane as (t - t0)^3 (the growth just past the onset). propdune's
# rule (t0 = 2 t1 - t2 from the looks past slide_distance / 8 and slide_distance) must give the
# tilt at t0 back to within the looks' spacing.
"$bin" export liggghts "$bcase" --out "$tmp/tilt" --experiment tilt >"$tmp/texp.txt" 2>&1 || fail "tilt export: $(cat "$tmp/texp.txt")"
for want in "fix integrate all nve" "fix block all aveforce 0 0 0" "fix gravity all gravity 9.81 vector v_gx 0 v_gz" \
            "primitive type 2 zplane 0" "c_block[1] c_block[3] v_tilt file track.liggghts"; do
  grep -qF -- "$want" "$tmp/tilt/in.liggghts" || fail "tilt in.liggghts has no '$want'"
done
python3 - "$tmp/tilt" <<'PY' || fail "tilt: the synthetic track or the block's density"
import math, re, sys
d = sys.argv[1]
deck = open(f"{d}/in.liggghts").read()
dt = float(re.search(r"^timestep (\S+)", deck, re.M).group(1))
steps = int(re.findall(r"^run (\d+)", deck, re.M)[-1])
every = int(re.search(r"^fix track all ave/time (\d+)", deck, re.M).group(1))
rows = [l.split() for l in open(f"{d}/grains.data") if re.match(r"^\d+ 1 ", l)]
assert len(rows) == 4, rows
r, rho = float(rows[0][2]) / 2, float(rows[0][3])
m_grain = 3223 * 4 / 3 * math.pi * r ** 3            # the case's proppant density
plate = 2e-4                                         # tilt.plate_mass's default
want = 3223 * (1 + plate / (4 * m_grain))
assert abs(rho / want - 1) < 1e-12, (rho, want)      # each grain a quarter of the plate
settle, rate = 0.02, (math.pi / 4) / 30              # the deck's settling and the default ramp
t0 = settle + 0.3 / rate                             # onset at 0.3 rad
slide = 0.1 * 2 * r                                  # tilt.slide_distance = 0.1 d
A = slide / 0.05 ** 3                                # slid `slide` 0.05 s after the onset
with open(f"{d}/track.liggghts", "w") as f:
    f.write("# Time-averaged data for fix track\n# TimeStep c_block[1] c_block[3] v_tilt\n")
    for step in range(0, steps + 1, every):
        t = step * dt
        creep = 5e-6 * min(t / settle, 1.0)           # settling, below slide / 8: the reference
        x = creep + (A * (t - t0) ** 3 if t > t0 else 0.0)
        f.write(f"{step} {x!r} {r!r} 0\n")
open(f"{d}/expected", "w").write(repr(0.3))
PY
"$bin" import liggghts "$tmp/tilt" --case "$bcase" --experiment tilt >"$tmp/timp.txt" 2>&1 || fail "tilt import: $(cat "$tmp/timp.txt")"
python3 - "$tmp/tilt/import_summary.json" <<'PY' || fail "tilt import: $(cat "$tmp/timp.txt")"
import json, math, sys
r = json.load(open(sys.argv[1]))["result"]
onset = math.radians(r["onset_angle_deg"])
print(f"synthetic tilt, onset 0.3 rad: measured {onset!r} rad, mu_s {r['mu_s_measured']!r}")
ok = r["slid"] and abs(onset - 0.3) < 5e-5 and abs(r["mu_s_measured"] - math.tan(onset)) < 1e-12 and r["complete"]
sys.exit(0 if ok else 1)
PY
# A malformed row and a step that does not rise: refused, naming the file and the line.
cp "$tmp/tilt/track.liggghts" "$tmp/track.good"
sed -i '5s/.*/40 nan 0 0/' "$tmp/tilt/track.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/tilt" --case "$bcase" --experiment tilt 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "track.liggghts:5: not a row" <<<"$err" || fail "tilt, a NaN row: exit $rc: $err"
cp "$tmp/track.good" "$tmp/tilt/track.liggghts"
sed -i '6s/^[0-9]* /0 /' "$tmp/tilt/track.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/tilt" --case "$bcase" --experiment tilt 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "track.liggghts:6: step 0 after step 40" <<<"$err" || fail "tilt, a step that falls: exit $rc: $err"

# The rolling test: the deck (three grains between meshed plates, the lower moved after the
# settling, the upper's force recorded), and an import of a record made here: a large drag
# before the pull's second half, then F_s = 1.5e-5 N under the plate's weight. Only the second half
# counts: mu_r = F_s / F_n. A record whose load is not the plate's weight, or with a gap, is
# refused. With a fast plate the plates and the box reach as far as the grains and the plate go.
"$bin" export liggghts "$bcase" --out "$tmp/roll" --experiment roll >"$tmp/rexp.txt" 2>&1 || fail "roll export: $(cat "$tmp/rexp.txt")"
for want in "fix upper all mesh/surface/stress file upper.stl type 2" "mesh n_meshes 2 meshes lower upper" \
            "fix pull all move/mesh mesh lower linear 0.01 0 0" "v_sensor_x f_upper[3] file sensor.liggghts" \
            "variable sensor_x equal abs(f_upper[1])"; do
  grep -qF -- "$want" "$tmp/roll/in.liggghts" || fail "roll in.liggghts has no '$want'"
done
python3 - "$tmp/roll" <<'PY' || fail "roll: the synthetic record or the box"
import re, sys
d = sys.argv[1]
deck = open(f"{d}/in.liggghts").read()
dt = float(re.search(r"^timestep (\S+)", deck, re.M).group(1))
settle, pull = map(int, re.findall(r"^run (\d+)", deck, re.M))
every = int(re.search(r"^fix sensor all ave/time 1 (\d+)", deck, re.M).group(1))
half = (settle + 0.5 * pull) * dt                       # the pull's second half starts here
with open(f"{d}/sensor.liggghts", "w") as f:
    f.write("# Time-averaged data for fix sensor\n# TimeStep f_upper[1] f_upper[3]\n")
    for step in range(every, settle + pull + 1, every):
        window_start = (step - every + 1) * dt
        fx = 1.5e-5 if window_start >= half else 1.0
        f.write(f"{step} {fx!r} {1e-3 * 9.81!r}\n")      # roll.plate_mass's default 1 g, its weight
PY
"$bin" import liggghts "$tmp/roll" --case "$bcase" --experiment roll >"$tmp/rimp.txt" 2>&1 || fail "roll import: $(cat "$tmp/rimp.txt")"
python3 - "$tmp/roll/import_summary.json" <<'PY' || fail "roll import: $(cat "$tmp/rimp.txt")"
import json, sys
r = json.load(open(sys.argv[1]))["result"]
print(f"synthetic roll: mu_r {r['mu_r_torque_balance']!r} (Eq. 1 {r['mu_r_seed_eq1']!r}), load {r['normal_load_N']!r} N")
want = 1.5e-5 / (1e-3 * 9.81)
ok = abs(r["mu_r_torque_balance"] / want - 1) < 1e-12 and abs(r["mu_r_seed_eq1"] / want - 0.5) < 1e-12 and r["complete"]
sys.exit(0 if ok else 1)
PY
cp "$tmp/roll/sensor.liggghts" "$tmp/sensor.good"
sed -i '7s/.*/96 1e-5/' "$tmp/roll/sensor.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/roll" --case "$bcase" --experiment roll 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "sensor.liggghts:7: not a row" <<<"$err" || fail "roll, a short row: exit $rc: $err"
sed 's/ 0.00981[0-9]*$/ 0.0073/' "$tmp/sensor.good" >"$tmp/roll/sensor.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/roll" --case "$bcase" --experiment roll 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "the upper plate carried 0.0073 N" <<<"$err" || fail "roll, a plate off its load: exit $rc: $err"
sed '10d' "$tmp/sensor.good" >"$tmp/roll/sensor.liggghts"
rc=0
err=$("$bin" import liggghts "$tmp/roll" --case "$bcase" --experiment roll 2>&1) || rc=$?
[[ $rc == 2 ]] && grep -q "with gaps" <<<"$err" || fail "roll, a record with a gap: exit $rc: $err"
printf '\n[roll]\nplate_speed = "0.3 m/s"\nduration = "0.3 s"\n' | cat "$bcase" - >"$tmp/fast-roll.toml"
"$bin" export liggghts "$tmp/fast-roll.toml" --out "$tmp/fast-roll" --experiment roll >/dev/null 2>&1 || fail "fast roll export"
python3 - "$tmp/fast-roll" <<'PY' || fail "fast roll: the plates or the box do not reach as far as the run goes"
import re, sys
d = sys.argv[1]
deck = open(f"{d}/in.liggghts").read()
dt = float(re.search(r"^timestep (\S+)", deck, re.M).group(1))
pull = int(re.findall(r"^run (\d+)", deck, re.M)[-1])
travel = 0.3 * pull * dt                                # 0.09 m
data = open(f"{d}/grains.data").read()
xlo, xhi = map(float, re.search(r"^(\S+) (\S+) xlo xhi", data, re.M).groups())
d_grain = float([l.split() for l in data.splitlines() if re.match(r"^1 1 ", l)][0][2])
xs = [float(v) for v in re.findall(r"vertex (\S+) \S+ \S+", open(f"{d}/upper.stl").read())]
half = max(xs)
reach = 3 ** 0.5 * d_grain + d_grain / 2 + travel / 2   # the grains' farthest x
print(f"fast roll: travel {travel:.4g} m, plate half {half:.4g} m, grains reach {reach:.4g} m, box {xlo:.4g} .. {xhi:.4g} m")
sys.exit(0 if half > reach and xhi >= half + travel and xlo <= -half else 1)
PY

((fails == 0)) && echo "cmd_export.sh: all checks passed"
exit $((fails > 0))
