#!/usr/bin/env bash
# Paired timing of two builds of examples/sim_loop on this noisy shared host:
# A and B run at the same time, one per core, swapping cores every round, so
# that the host's load falls on both alike. Prints µs per simulation for each
# round and the geometric mean of B/A (an A/A run gives 1.00 ± 0.02 here).
#   cp target/release/examples/sim_loop /tmp/sim_a   # build A, then change, rebuild
#   scripts/ab_sim.sh /tmp/sim_a target/release/examples/sim_loop [ROUNDS=6]
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1; b=$2; rounds=${3:-6}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for i in $(seq 1 "$rounds"); do
  if (( i % 2 )); then ca=0; cb=1; else ca=1; cb=0; fi
  taskset -c $ca "$a" 3000 2> "$tmp/a" & pa=$!
  taskset -c $cb "$b" 3000 2> "$tmp/b" & pb=$!
  wait $pa $pb
  echo "$(grep -oE '[0-9.]+ µs' "$tmp/a" | cut -d' ' -f1) $(grep -oE '[0-9.]+ µs' "$tmp/b" | cut -d' ' -f1)"
done | awk '{ printf "round %d: A %.1f µs, B %.1f µs\n", NR, $1, $2; sa += $1; sb += $2; lr += log($2 / $1); n++ }
  END { printf "mean A %.1f µs, B %.1f µs; B/A %.3f (geometric mean of the rounds)\n", sa / n, sb / n, exp(lr / n) }'
