#!/usr/bin/env bash
# Reading speed, side by side: whole-process `evroute ingest` of the big
# survey (read, corridor, ground, road, drape, write) against laspy's full
# read of the same file (`laspy.read`; for LAZ with lazrs, parallel and not).
# Runs alternate, RUNS of each; prints every run (wall s, CPU s = user +
# system, peak RSS KB, the 1-minute load) and the medians. On a shared host
# the CPU seconds say more than the wall: note the load with every figure. laspy is a measuring tool here, not a
# dependency:
#
#   python3 -m venv /tmp/venv && /tmp/venv/bin/pip install laspy lazrs
#   cargo run --profile fast --example big_survey -- --points 26400000 --out /tmp/big --format laz
#   cargo run --profile fast --example big_survey -- --points 26400000 --out /tmp/bigl --format las
#   cargo build --profile fast && scripts/read_speed.sh
#
# Environment: EVROUTE (default target/fast/evroute), PY (/tmp/venv/bin/python),
# LAZ, LAS, CL (the strips and the centerline), RUNS (5), ONLY (las or laz),
# EVROUTE_BASE (an older build to compare with, optional).
set -euo pipefail
cd "$(dirname "$0")/.."
EVROUTE=${EVROUTE:-target/fast/evroute}
PY=${PY:-/tmp/venv/bin/python}
LAZ=${LAZ:-/tmp/big/strip.laz}
LAS=${LAS:-/tmp/bigl/strip.las}
CL=${CL:-/tmp/big/centerline.csv}
RUNS=${RUNS:-5}
ONLY=${ONLY:-}
for f in "$EVROUTE" "$PY" "$CL"; do
    [ -e "$f" ] || { echo "missing $f (see the comment at the top of $0)" >&2; exit 1; }
done
"$PY" -c 'import laspy, lazrs' || { echo "$PY lacks laspy or lazrs" >&2; exit 1; }

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

ingest() {
    "${BIN:-$EVROUTE}" ingest -q --set "survey.point_clouds=[\"$1\"]" --set "centerline.path=\"$CL\"" \
        --set 'centerline.crs="EPSG:25830"' --set "project.out_dir=\"$out/ingest\""
}
laspy_read() {
    "$PY" -c 'import sys, laspy
b = {"las": None, "lazrs": laspy.LazBackend.Lazrs, "lazrs-parallel": laspy.LazBackend.LazrsParallel}[sys.argv[2]]
las = laspy.read(sys.argv[1]) if b is None else laspy.read(sys.argv[1], laz_backend=b)
assert len(las.points) > 0' "$1" "$2"
}

# name|command: each one a whole process.
cases=()
if [ "$ONLY" != laz ]; then
    cases+=("evroute-las|ingest $LAS" "laspy-las|laspy_read $LAS las")
    [ -n "${EVROUTE_BASE:-}" ] && cases+=("evroute-base-las|BIN=$EVROUTE_BASE ingest $LAS")
fi
if [ "$ONLY" != las ]; then
    cases+=("evroute-laz|ingest $LAZ" "laspy-lazrs-parallel|laspy_read $LAZ lazrs-parallel"
        "laspy-lazrs|laspy_read $LAZ lazrs")
    [ -n "${EVROUTE_BASE:-}" ] && cases+=("evroute-base-laz|BIN=$EVROUTE_BASE ingest $LAZ")
fi

# Warm the page cache: every reader then reads from memory alike.
cat "$LAS" "$LAZ" > /dev/null 2>&1 || true
for run in $(seq 1 "$RUNS"); do
    for c in "${cases[@]}"; do
        name=${c%%|*}
        cmd=${c#*|}
        load=$(cut -d' ' -f1 /proc/loadavg)
        /usr/bin/time -f "%e %U %S %M" -o "$out/t" bash -c "$(declare -f ingest laspy_read); EVROUTE='$EVROUTE' PY='$PY' CL='$CL' out='$out' $cmd" > /dev/null
        read -r wall user sys kb < "$out/t"
        cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
        echo "$name run $run: $wall s, cpu $cpu s, $kb KB, load $load" | tee -a "$out/all"
    done
done
echo "medians of $RUNS runs (wall s, CPU s, peak RSS MB):"
median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
for c in "${cases[@]}"; do
    name=${c%%|*}
    wall=$(grep "^$name run" "$out/all" | awk '{ print $4 }' | median)
    cpu=$(grep "^$name run" "$out/all" | awk '{ print $7 }' | median)
    kb=$(grep "^$name run" "$out/all" | awk '{ print $9 }' | median)
    printf "  %-22s %6.2f s wall %6.2f s cpu %5d MB\n" "$name" "$wall" "$cpu" "$((kb / 1024))"
done
