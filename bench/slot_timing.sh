#!/usr/bin/env bash
# Whole-run timing of a CFD-DEM slot run (issue #4): runs `propdune dem slot CASE` and prints the
# wall time, its split between DEM, CFD, coupling and the rest, and the DEM's particle-steps per
# second, from the run's slot_summary.json.
# Usage: bench/slot_timing.sh CASE.toml [path/to/propdune] [output folder]
set -euo pipefail
case_file=${1:?usage: slot_timing.sh CASE.toml [propdune] [out]}
bin=${2:-$(dirname "$0")/../build/bin/propdune}
out=${3:-$(mktemp -d)}
"$bin" dem slot "$case_file" --out "$out" --quiet > "$out.log"
python3 - "$out/slot_summary.json" <<'PY'
import json, os, sys
j = json.load(open(sys.argv[1]))
p, n, f = j["performance"], j["numerics"], j["final"]
w = p["wall_seconds"]
print(f"case {j['case']}: {j['grains']['inserted']} grains inserted, {j['grains']['in_slot']} in the slot at t = {f['t_s']:.3g} s")
print(f"  DEM step {n['dem_time_step_s']:.3g} s ({100*n['dem_time_step_fraction_of_rayleigh']:.0f} % of T_R), "
      f"{n['dem_steps_per_cfd_step']} per CFD step of {n['cfd_time_step_s']:.3g} s, fluid grid {n['fluid_grid'][0]} x {n['fluid_grid'][1]}, "
      f"{n['threads']} threads, {os.cpu_count()} cores")
print(f"  wall {w:.1f} s = DEM {p['dem_seconds']:.1f} s ({100*p['dem_seconds']/w:.0f} %) + CFD {p['cfd_seconds']:.1f} s "
      f"({100*p['cfd_seconds']/w:.0f} %) + coupling {p['coupling_seconds']:.1f} s ({100*p['coupling_seconds']/w:.0f} %) "
      f"+ insertion/output {p['other_seconds']:.1f} s")
print(f"  {p['particle_steps']:.3g} particle-steps, {p['particle_steps_per_dem_second']:.3g} per second of DEM time")
print(f"  crest {1e3*f['crest_height_m']:.2f} mm, build {f['build_angle_deg']}, drawdown {f['drawdown_angle_deg']} deg")
PY
