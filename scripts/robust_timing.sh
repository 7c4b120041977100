#!/usr/bin/env bash
# Wall and CPU time of the robust optimization (issue 18 items 3 and 5): the
# constrained problem on Table A1 (data/appendix_a.csv) over N scenarios
# (default 64) of grip, head wind, payload and driver margin, with the
# nominal optimization it is priced against. Prints `uptime` first (the
# machine is shared), then wall / user seconds, simulations spent and the
# price of robustness from out/optimize.json.
#
#   scripts/robust_timing.sh [N] [profile] [t_ref_s]   # profile: fast (default) or release; t_ref 175 s
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-64}
profile=${2:-fast}
t_ref=${3:-175.0}
cargo build --profile "$profile" --quiet --bin evroute
bin=target/$profile/evroute
out=$(mktemp -d)
cfg="$out/robust.toml"
{
  cat pipeline.toml
  cat <<TOML
[uncertainty]
enabled = true
scenarios = $n
seed = 7
probability = 0.95
grip = { normal = { mean_rel = 1.0, sd_rel = 0.03 } }
wind = { normal = { mean = 0.0, sd = 1.5 } }
payload = { uniform = { lo = 0.0, hi = 80.0 } }
driver = { uniform = { lo = 0.95, hi = 1.0 } }
TOML
} > "$cfg"
# The config's relative paths resolve against its directory.
sed -i "s#\"data/#\"$PWD/data/#g" "$cfg"
echo "uptime: $(uptime)"
t=$( { /usr/bin/time -f "%e %U" "$bin" optimize -q --config "$cfg" \
    --set optimization.formulation=\"constrained\" \
    --set driving.reference_time_s=$t_ref \
    --set project.out_dir=\"$out\" > /dev/null; } 2>&1 | tail -1)
python3 - "$t" "$out/optimize.json" "$n" <<'PY'
import json, sys
wall, user = (float(x) for x in sys.argv[1].split())
d = json.load(open(sys.argv[2])); r = d["robust"]; n = int(sys.argv[3])
sims = (d["evaluations"] + d["refine_evaluations"]) * n
print(f"robust optimization, {n} scenarios: wall {wall:.2f} s, CPU (user) {user:.2f} s "
      f"({user / wall:.2f} cores busy); robust search {d['evaluations']} NSGA-II + "
      f"{d['refine_evaluations']} refinement designs = {sims} simulations "
      f"({1e6 * user / sims:.0f} µs CPU each, nominal run included in the CPU)")
for name in ("robust", "nominal"):
    s = r[name]
    t, e = s["t_final_s"], s["e_c_kwh"]
    print(f"{name:8s} m_b {s['battery_mass_kg']:.3f} kg, design {s['design']}; "
          f"t_final mean {t['mean']:.3f} sd {t['sd']:.3f} p5/50/95 {t['p5']:.3f}/{t['p50']:.3f}/{t['p95']:.3f} s; "
          f"e_c mean {e['mean']:.4f} sd {e['sd']:.4f} p5/50/95 {e['p5']:.4f}/{e['p50']:.4f}/{e['p95']:.4f} kWh; "
          f"k-th t {s['quantile_t_final_s']:.3f} s; share meeting t_ref {s['share_meeting_t_ref']:.3f}, "
          f"t_ref and energy {s['share_meeting_target']:.3f}")
print(f"price of robustness: {r['price_battery_kg']:+.3f} kg of battery, "
      f"{r['price_mean_e_c_kwh']:+.4f} kWh mean e_c, {r['price_nominal_e_c_kwh']:+.4f} kWh e_c in the nominal scenario")
print(f"headline: {d['headline']}")
PY
