#!/usr/bin/env bash
# Stops the cluster tests/slurm/up.sh started (slurmd, slurmctld; munged stays).
set -uo pipefail
dir="${SP120_SLURM_DIR:-/tmp/sp120-slurm}"
for d in slurmd slurmctld; do
  if [ -f "$dir/$d.pid" ]; then
    kill "$(cat "$dir/$d.pid")" 2>/dev/null || true
  fi
done
for _ in $(seq 20); do
  pgrep -f "$dir/slurm.conf" >/dev/null || exit 0
  sleep 0.5
done
pkill -9 -f "$dir/slurm.conf" || true
