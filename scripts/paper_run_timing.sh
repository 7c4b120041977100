#!/usr/bin/env bash
# Wall time of the paper's optimization (population 30, up to 400 generations,
# mu = 1.891), N runs (default 9): min / median / max wall and the median CPU
# (user) time, which shows how much of the two cores the host gave. Also one
# host calibration: microseconds per Appendix A simulation on one thread
# (examples/sim_loop), whose instruction count is fixed (scripts/sim_instructions.sh),
# so a slow figure there means a slow host, not slow code.
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-9}
cargo build --release --quiet --bin evroute --example sim_loop
calib=$(target/release/examples/sim_loop 3000 2>&1 | grep -o '[0-9.]* µs each')
walls=(); users=()
for _ in $(seq 1 "$n"); do
  t=$( { /usr/bin/time -f "%e %U" target/release/evroute optimize -q \
      --set track.mu_x=1.891 --set track.mu_y=1.891 > /dev/null; } 2>&1 | tail -1)
  walls+=("${t% *}"); users+=("${t#* }")
done
python3 - "$calib" "${walls[*]}" "${users[*]}" <<'PY'
import statistics as st, sys
calib, walls, users = sys.argv[1], [float(x) for x in sys.argv[2].split()], [float(x) for x in sys.argv[3].split()]
print(f"host: {calib} per simulation on one thread")
print(f"paper optimization, {len(walls)} runs: wall min {min(walls):.2f} s, median {st.median(walls):.2f} s, "
      f"max {max(walls):.2f} s; CPU (user) median {st.median(users):.2f} s "
      f"({st.median(users) / st.median(walls):.2f} cores busy on average)")
PY
