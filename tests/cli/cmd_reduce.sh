#!/usr/bin/env bash
# CLI test of `propdune reduce` (lab data reduction of the seed's calibration tests): the text and
# JSON outputs of every subcommand on hand-checked inputs, unit strings, and bad measurements,
# which must exit 2 with one "propdune: error:" line naming the input and nothing on stdout.
# Usage: cmd_reduce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR
set -u
bin=${1:?usage: cmd_reduce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
src=${2:?usage: cmd_reduce.sh PROPDUNE_BINARY PROJECT_SOURCE_DIR}
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/propdune-cli-reduce.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT

# run NAME SUBCOMMAND ARGS...: runs `propdune reduce SUBCOMMAND ARGS`, expects exit 0; output in
# $tmp/NAME.out
run() {
  local name=$1
  shift
  "$bin" reduce "$@" >"$tmp/$name.out" 2>"$tmp/$name.err" || fail "$name: reduce $* exited $?: $(cat "$tmp/$name.err")"
}
# has NAME PATTERN: the output of NAME has a line matching the extended regex PATTERN
has() { grep -qE -- "$2" "$tmp/$1.out" || fail "$1: no line matches '$2'; output:"$'\n'"$(cat "$tmp/$1.out")"; }
# json_is NAME EXPR VALUE TOL: python expression EXPR over the JSON `j` is VALUE within TOL
json_is() {
  python3 - "$tmp/$1.out" "$2" "$3" "$4" >"$tmp/py.err" 2>&1 <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
v = eval(sys.argv[2], {"j": j})
if abs(v - float(sys.argv[3])) > float(sys.argv[4]):
    sys.exit(f"got {v}")
EOF
  (($? == 0)) || fail "$1: JSON $2 is not $3 (tol $4): $(tail -n 1 "$tmp/py.err")"
}
# bad NAME FRAGMENT ARGS...: `propdune reduce ARGS` exits 2, stderr "propdune: error: ..." names FRAGMENT
bad() {
  local name=$1 frag=$2
  shift 2
  "$bin" reduce "$@" >"$tmp/$name.out" 2>"$tmp/$name.err"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "$name: reduce $* exited $rc, expected 2; stderr: $(cat "$tmp/$name.err")"
  [[ "$(head -n 1 "$tmp/$name.err")" == "propdune: error: "* ]] || fail "$name: stderr: $(cat "$tmp/$name.err")"
  grep -qF -- "$frag" "$tmp/$name.err" || fail "$name: stderr lacks '$frag': $(cat "$tmp/$name.err")"
  [[ -s "$tmp/$name.out" ]] && fail "$name: stdout is not empty: $(cat "$tmp/$name.out")"
}

# ---- help ----
out=$("$bin" reduce --help 2>&1) || fail "reduce --help exited $?"
for sub in bounce tilt roll repose sieve; do
  grep -q -- "$sub" <<<"$out" || fail "reduce --help does not list '$sub'"
  "$bin" reduce "$sub" --help 2>&1 | grep -q -- "--json" || fail "reduce $sub --help does not document --json"
done
"$bin" reduce >/dev/null 2>&1 && fail "reduce without a subcommand exited 0"

# ---- bounce: the hand example of test_lab_reduction.cpp (g = 10 m/s^2) ----
# H = 0.2 m -> V0 = 2 m/s; marks (0.1 m, 0.1 m), (0.3 m, 0.2 m) -> Vx = 1, Vy = 0.5 m/s; e = 0.25.
run bounce bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2 --g 10
has bounce 'V0 = sqrt\(2 g H\) .*\(Eq. 2\) +2 m/s'
has bounce 'rebound Vx.* 1 m/s'
has bounce 'rebound Vy, positive downward.* 0\.5 m/s'
has bounce 'e \(air\) = normal out / normal in +\(Eq. 4\) +0\.25$'
has bounce 'Eq. 4 as printed \(45 deg\) +0\.25$'
has bounce 'e \(slickwater\) = 0\.4 x e \(air\).* 0\.1$'
has bounce '^result: e \(air\) = 0\.25 \(dimensionless\)'
# Unit strings give the same numbers; --medium slickwater reports 0.4 x 0.25.
run bounce_units bounce --H "20 cm" --H1 "100 mm" --S1 "10 cm" --H2 0.3 --S2 "200 mm" --g "10 m/s2" --medium slickwater
has bounce_units '^result: e \(slickwater\) = 0\.1 \(dimensionless\)'
run bounce_json bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2 --g 10 --json
json_is bounce_json 'j["e_air"]' 0.25 1e-12
json_is bounce_json 'j["e"]' 0.25 1e-12
json_is bounce_json 'j["e_slickwater"]' 0.1 1e-12
json_is bounce_json 'j["Vx_m_per_s"]' 1 1e-12
json_is bounce_json 'j["Vy_down_m_per_s"]' 0.5 1e-12
json_is bounce_json 'j["tangential_velocity_ratio"]' 0.75 1e-12
# A 30 deg plate: e = (Vx sin 30 - Vy cos 30) / (V0 cos 30) = 0.0669873 / 1.7320508 = 0.0386751
run bounce_30 bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2 --g 10 --angle "30 deg" --json
json_is bounce_30 'j["e_air"]' 0.0386751346 1e-9
json_is bounce_30 'j["inputs"]["plate_angle_deg"]' 30 1e-12

# ---- tilt: mu_s = tan(alpha); atan(0.1944) = 11.00109 deg, atan(0.84) = 40.03026 deg ----
run tilt tilt --angle 11.00109
has tilt '^result: mu_s = tan\(11\.0011 deg\) = 0\.1944 \(dimensionless\)'
run tilt_shale tilt --angle "40.03026 deg" --json
json_is tilt_shale 'j["mu_s"]' 0.84 1e-6
# Three trials 10, 11, 12 deg: mean 11 deg -> tan(11 deg) = 0.194380
run tilt_trials tilt --angle 10 --angle "11°" --angle 12 --json
json_is tilt_trials 'j["mean_alpha_deg"]' 11 1e-12
json_is tilt_trials 'j["mu_s"]' 0.1943803091 1e-9
json_is tilt_trials 'len(j["trials"])' 3 0

# ---- roll: sensor 0.03 N, plate 0.6 N on 3 grains -> F_s = 0.01 N, F_n = 0.2 N ----
run roll roll --sensor-force 0.03 --plate-weight 0.6
has roll 'tangential force per contact F_s +0\.01 N'
has roll 'normal force per contact F_n +0\.2 N'
has roll 'seed Eq. 1 as printed, F_s / \(2 F_n\) +0\.025 '
has roll 'torque balance, F_s / F_n +0\.05 '
has roll '2 F_s R = 2 mu_r F_n R'
# Plate mass 61.18297 g: weight 0.06118297 kg * 9.80665 m/s^2 = 0.6 N; --Fs/--Fn directly in mN
run roll_mass roll --sensor-force "30 mN" --plate-mass "61.18297 g" --particles 3 --json
json_is roll_mass 'j["F_n_per_contact_N"]' 0.2 1e-6
json_is roll_mass 'j["mu_r_eq1_as_printed"]' 0.025 1e-6
json_is roll_mass 'j["mu_r_torque_balance"]' 0.05 1e-6
run roll_direct roll --Fs "10 mN" --Fn 0.2 --json
json_is roll_direct 'j["mu_r_torque_balance"]' 0.05 1e-12

# ---- repose: atan(0.02 / 0.04) = 26.5651 deg; the seed's 0.02 m pile at 24.22 deg: L = 0.02 / tan(24.22 deg) = 0.044460504134 m ----
run repose repose --height "2 cm" --length "4 cm"
has repose '^result: alpha = atan\(H / L\) = 26\.5651 deg'
run repose_seed repose --height 0.02 --length 0.044460504134416 --json
json_is repose_seed 'j["repose_angle_deg"]' 24.22 1e-9

# ---- sieve: the seed's Tables 2-3 -> d32 = 0.710616 mm (as tests/test_proppant_size.cpp) ----
csv="$src/validation/seed/table2_3_sieve_groups.csv"
run sieve sieve --csv "$csv"
has sieve 'd32 \(Sauter mean.* 0\.710616 mm'
has sieve 'd50 \(mass median\) +0\.717755 mm'
has sieve 'mass mean .* 0\.72266 mm'
has sieve '^ +1 +425-500 +0\.4625 +0\.565831 +0\.1000 +0\.1883$'
run sieve_json sieve --csv "$csv" --json
json_is sieve_json 'j["d32_mm"]' 0.710616 1e-6
json_is sieve_json 'sum(g["number_fraction"] for g in j["groups"])' 1 1e-12
json_is sieve_json 'j["groups"][3]["actual_diameter_mm"]' 0.86825 1e-12
run sieve_groups sieve --group 425,500,0.10 --group "500,600,32 %" --group 600,710,0.38 --group "0.71 mm,0.85 mm,0.2" --json
json_is sieve_groups 'j["d32_mm"]' 0.710616 1e-6
run sieve_none sieve --csv "$csv" --correction none --json
json_is sieve_none 'j["groups"][0]["actual_diameter_mm"]' 0.4625 1e-12

# ---- bad measurements: exit 2, the message names the input ----
ok="--H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2 --g 10"
# shellcheck disable=SC2086
{
  bad b_order "no real solution of Eq. 3" bounce --H 0.2 --H1 0.1 --S1 0.2 --H2 0.3 --S2 0.1
  bad b_line "H1 S2 - H2 S1 = 0" bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.3
  bad b_same_h "H1 = H2" bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.1 --S2 0.2
  bad b_e_gt_1 "coefficient of restitution e = 1.118" bounce --H 0.01 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2 --g 10
  bad b_neg "S2 = -0.2 m" bounce --H 0.2 --H1 0.1 --S1 0.1 --H2 0.3 --S2 -0.2
  bad b_zero "drop height H = 0 m" bounce --H 0 --H1 0.1 --S1 0.1 --H2 0.3 --S2 0.2
  bad b_nan "--S1" bounce --H 0.2 --H1 0.1 --S1 nan --H2 0.3 --S2 0.2
  bad b_unit "--H1: unknown unit 'kg'" bounce --H 0.2 --H1 "0.1 kg" --S1 0.1 --H2 0.3 --S2 0.2
  bad b_angle "plate angle = 95 deg" bounce $ok --angle 95
  bad b_medium "--medium: 'water'" bounce $ok --medium water
  bad t_90 "sliding angle alpha = 90 deg" tilt --angle 90
  bad t_neg "sliding angle alpha = -2 deg" tilt --angle 11 --angle -2
  bad r_zero "tangential force per contact F_s = 0 N" roll --Fs 0 --Fn 0.2
  bad r_unit "--Fn: unknown unit 'psi' for a force" roll --Fs 0.01 --Fn "2 psi"
  bad r_mix "give either --Fs and --Fn" roll --Fs 0.01 --sensor-force 0.03 --plate-weight 0.6
  bad r_both_w "give either --Fs and --Fn" roll --sensor-force 0.03 --plate-weight 0.6 --plate-mass 0.06
  bad r_particles "number of particles = 0" roll --sensor-force 0.03 --plate-weight 0.6 --particles 0
  bad p_zero "run-out length L = 0 m" repose --height 0.02 --length 0
  bad s_missing "/nonexistent/groups.csv" sieve --csv /nonexistent/groups.csv
  bad s_device "/dev/zero: the sieve CSV is not a regular file" sieve --csv /dev/zero
  bad s_sum "sum to 0.9" sieve --group 425,500,0.1 --group 500,600,0.8
  bad s_fields "expected LOWER,UPPER,FRACTION" sieve --group 425,500
  bad s_order "below the upper" sieve --group 500,425,1
  bad s_corr "--correction: 'eq7'" sieve --csv "$csv" --correction eq7
}
printf 'lower_um,upper_um,mass_fraction\n425,500,0.1\n500,six hundred,0.9\n' >"$tmp/bad.csv"
bad s_csv "bad.csv:3: column 'upper_um': 'six hundred'" sieve --csv "$tmp/bad.csv"

((fails == 0)) && echo "cmd_reduce.sh: all checks passed"
exit $((fails > 0))
