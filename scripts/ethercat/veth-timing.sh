#!/usr/bin/env bash
# The EtherCAT cycle's timing over a veth pair: the six emulated drives (examples/ecat_sim.rs)
# in a network namespace on one end, `sp120 run --backend ethercat` on the other, with the
# shipped drive description and with SCHED_FIFO priority 80 pinned to CPU 1. Needs root.
# Usage: scripts/ethercat/veth-timing.sh [SECONDS] (default 20); prints one line per run.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-20}"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --quiet --bin sp120 --example ecat_sim
ns="sp120-timing-$$"
work="$(mktemp -d)"
cleanup() {
  [ -n "${sim:-}" ] && kill -INT "$sim" 2>/dev/null && wait "$sim" 2>/dev/null || true
  ip link del ectm0 2>/dev/null || true
  ip netns del "$ns" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
ip netns add "$ns"
ip link add ectm0 type veth peer name ects0 netns "$ns"
ip link set ectm0 up
ip netns exec "$ns" ip link set ects0 up
"$target/release/examples/ecat_sim" ects0 "/run/netns/$ns" 2>"$work/sim.log" &
sim=$!
sleep 0.5
sed -e 's/^realtime_priority = 0/realtime_priority = 80/' -e 's/^cpus = \[\]/cpus = [1]/' \
  assets/drives/sp120-drives.toml >"$work/rt.toml"
for setup in default rt default rt; do
  drives=assets/drives/sp120-drives.toml
  [ "$setup" = rt ] && drives="$work/rt.toml"
  "$target/release/sp120" run --backend ethercat --interface ectm0 --drives "$drives" \
    --scenario assets/scenarios/sinusoid.toml --duration "$seconds" --no-record \
    --summary "$work/s.json" >/dev/null
  python3 - "$setup" "$work/s.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[2]))["supervisor"]["timing"]
us = lambda k: t[k] / 1e3
print(f"{sys.argv[1]:8s} cycles {t['cycles']} missed {t['missed_deadlines']} wkc errors {t['working_counter_errors']} "
      f"| jitter median {us('jitter_median_ns'):.1f} us, p99 {us('jitter_p99_ns'):.1f} us, max {us('jitter_max_ns'):.1f} us "
      f"| round trip median {us('round_trip_median_ns'):.1f} us, p99 {us('round_trip_p99_ns'):.1f} us, max {us('round_trip_max_ns'):.1f} us")
PY
done
