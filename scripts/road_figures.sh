#!/bin/sh
# Issue 15's item 4, end to end: synth -> ingest (relocation) -> sections ->
# validate, on the default seed and three others, for the digitized, GPS and
# OSM centerlines, without intensity, and the vertices alone; one line each:
# axis RMSE and width error against the truth (examples/road_figures), the
# relocation's own figures, and validate's against Table A1.
# Usage: scripts/road_figures.sh [BIN_DIR] (default target/release)
set -e
BIN=${1:-target/release}
W=$(mktemp -d)
for seed in 20260612 1 2 3; do
  for case in digitized gps osm no_intensity vertices; do
    D=$W/$seed-$case
    set -- --set "project.out_dir=\"$D/out\"" --set "synth.out_dir=\"$D/survey\"" \
      --set "survey.point_clouds=[\"$D/survey/*.laz\"]" \
      --set "centerline.path=\"$D/survey/centerline.geojson\"" --set "synth.seed=$seed"
    case $case in
      gps) set -- "$@" --set 'synth.centerline_model="gps"' --set road.centerline_sd_m=1.5 ;;
      osm) set -- "$@" --set 'synth.centerline_model="osm"' --set road.centerline_sd_m=3.0 ;;
      no_intensity) set -- "$@" --set synth.intensity=false ;;
      vertices) set -- "$@" --set 'road.plan_source="vertices"' ;;
    esac
    "$BIN/evroute" synth "$@" > /dev/null
    "$BIN/evroute" ingest "$@" --json > "$W/ingest.json"
    "$BIN/evroute" sections "$@" --json > "$W/sections.json"
    "$BIN/evroute" validate "$@" --json > "$W/validate.json"
    AXIS=""
    if [ -f "$D/out/road.csv" ]; then
      AXIS=$("$BIN/examples/road_figures" "$D/out/road.csv" "$D/survey/truth_road.csv")
    fi
    python3 - "$W" "$seed" "$case" "$AXIS" <<'PY'
import json, sys
w, seed, case, axis = sys.argv[1:]
i = json.load(open(f"{w}/ingest.json")); s = json.load(open(f"{w}/sections.json")); v = json.load(open(f"{w}/validate.json"))
r = i.get("road") or {}
rel = s.get("radius_rel_sd_median")
print(f"{seed:>8} {case:<12} F1 {v['boundary_f1']:.3f} radius {100*v['radius_rel_err_median']:.1f} % "
      f"t {100*v['t_final_rel_diff']:+.2f} % e_c {100*v['e_c_rel_diff']:+.2f} % | CR radius sd {100*rel if rel else float('nan'):.1f} % "
      f"| seen {100*r.get('seen_fraction', float('nan')):.1f} % sd {r.get('axis_sd_median_m', float('nan')):.3f} m | {axis}")
PY
  done
done
rm -rf "$W"
