#!/usr/bin/env bash
# The hybrid finish's cost in simulations against NSGA-II's, issue 16's parameters,
# seeds 1-10, both formulations (docs/PERFORMANCE.md, "The hybrid finish").
# Usage: [FORMS=paper] scripts/refine_cost.sh [path/to/evroute]   (default target/release/evroute;
#        FORMS: the formulations, default "constrained paper")
set -euo pipefail
BIN=${1:-target/release/evroute}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
P=(--set track.mu_x=1.889 --set track.mu_y=1.889 --set vehicle.cg_height_m=0.30
   --set powertrain.motor_efficiency=0.90 --set battery.discharge_efficiency=0.95
   --set driving.braking_efficiency=0.9 --set battery.usable_fraction=1.0
   --set vehicle.air_density_kg_m3=1.2 --set track.finish_m=5274.028 --set track.finish_z_m=359.0
   --set "project.out_dir=\"$OUT\"")
echo "formulation seed nsga2_sims finish_sims share m_b_kg i_t e_c_kwh t_final_s"
for f in ${FORMS:-constrained paper}; do
  for s in 1 2 3 4 5 6 7 8 9 10; do
    "$BIN" optimize --json "${P[@]}" --set "optimization.formulation=\"$f\"" --set "optimization.seed=$s" 2>/dev/null |
      python3 -c "import json,sys; d=json.load(sys.stdin); print('$f', $s, d['evaluations'], d['refine_evaluations'], '%.1f%%' % (100*d['refine_evaluations']/d['evaluations']), '%.4f' % d['battery_mass_kg'], '%.5f' % d['gear_ratio'], '%.6f' % d['e_c_kwh'], '%.4f' % d['t_final_s'])"
  done
done
