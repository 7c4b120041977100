#!/usr/bin/env bash
# Validation of the segmentation on synthetic surveys of Appendix A:
# synth → ingest → sections → validate for the default seed, seeds 1–3 and the
# harder survey (0.25 pts/m², σ_z = 0.30 m, centerline noise 1.5 m), each in
# its own directory under ${VALIDATION_DIR:-target/validation}. Prints one
# markdown row per survey (the figures of docs/VALIDATION.md) and, for each,
# the best F1 a least-squares fit reaches when given the true structure
# (examples/segmentation_bound.rs), and the F1 the model selection settles
# on when started from that true structure (what the penalized cost allows),
# and the Cramér–Rao bound on the survey's digitized vertices (the median
# radius error and boundary recall of an unbiased estimator given the true
# structure, with the 5–95 % range over noise draws; src/track/bound.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin evroute --example segmentation_bound
bin=target/release/evroute
root=${VALIDATION_DIR:-target/validation}
mkdir -p "$root"
run() {
  local name=$1; shift
  local dir=$root/$name
  local sets=(--set "project.out_dir=\"$dir/out\"" --set "synth.out_dir=\"$dir/survey\""
              --set "survey.point_clouds=[\"$dir/survey/*.laz\"]"
              --set "centerline.path=\"$dir/survey/centerline.geojson\"")
  $bin synth "${sets[@]}" "$@" > /dev/null
  $bin ingest "${sets[@]}" "$@" > /dev/null
  $bin sections "${sets[@]}" "$@" > /dev/null
  local v; v=$($bin validate --json "${sets[@]}" "$@")
  local b; b=$(target/release/examples/segmentation_bound "$dir/out/profile.csv" data/appendix_a.csv "$dir/survey/centerline.geojson")
  local bound; bound=$(echo "$b" | grep -o 'F1 at best [0-9.]*' | awk '{print $4}')
  local selected; selected=$(echo "$b" | grep -o 'elements, F1 [0-9.]*' | awk '{print $3}')
  local crb; crb=$(echo "$b" | grep 'at the bound, structure known')
  python3 - "$name" "$bound" "$selected" "$v" "$crb" <<'PY'
import json, re, sys
name, bound, selected, v, crb = sys.argv[1], sys.argv[2], sys.argv[3], json.loads(sys.argv[4]), sys.argv[5]
r = re.search(r"median radius error ([0-9.]+) \(([0-9.]+)-([0-9.]+)\), boundary recall at 5 m ([0-9.]+) \(([0-9.]+)-([0-9.]+)\)", crb)
crb_r = f"{r.group(1)} ({r.group(2)}–{r.group(3)})" if r else "-"
crb_f = f"{r.group(4)} ({r.group(5)}–{r.group(6)})" if r else "-"
pct = lambda x: f"{100 * x:+.2f} %"
print(f"| {name} | {v['n_extracted']} | {v['boundary_f1']:.3f} | {v['boundary_precision']:.3f} | "
      f"{v['boundary_recall']:.3f} | {v['boundary_offset_median_m']:.2f} | {v['radius_rel_err_median']:.3f} | "
      f"{v['slope_err_median']:.4f} | {v['z_rmse_m']:.3f} | {pct(v['t_final_rel_diff'])} | {pct(v['e_c_rel_diff'])} | {bound} | {selected} | {crb_r} | {crb_f} |")
PY
}
echo "| survey | sections (ref 107) | boundary F1 | precision | recall | offset median (m) | radius rel. err. median | slope err. median | z RMSE (m) | t_final diff | e_c diff | F1 bound | F1 selected from truth | CRB radius err. (5–95 %) | CRB recall (5–95 %) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
run default
run seed1 --set synth.seed=1
run seed2 --set synth.seed=2
run seed3 --set synth.seed=3
run harder --set synth.density_pts_m2=0.25 --set synth.z_noise_m=0.30 --set synth.centerline_noise_m=1.5
