#!/usr/bin/env bash
# The Slurm round trip: a small study run locally, then the same study as a 2-task job array
# with its dependent merge on the one-node cluster of tests/slurm/up.sh; the merged runs.csv
# must equal the local one, row by row, apart from the timing column (wall_s).
#   bash tests/slurm/roundtrip.sh [path/to/sp120]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="$(realpath "${1:-${CARGO_TARGET_DIR:-target}/release/sp120}")"
spec=assets/studies/smoke.toml
eval "$(bash tests/slurm/up.sh)"

work="$(mktemp -d /tmp/sp120-slurm-roundtrip.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$bin" study run "$spec" --out "$work/local" --jobs 2 >/dev/null
"$bin" study slurm "$spec" --out "$work/cluster" --array 2 --submit
merge="$(cat "$work/cluster/slurm/merge.jobid")"

state=""
for _ in $(seq 300); do
  state="$(scontrol show job "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 || true)"
  case "$state" in
    COMPLETED) break ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | "")
      echo "merge job $merge: ${state:-gone}" >&2
      tail -n 30 "$work"/cluster/slurm/*.log >&2 || true
      exit 1 ;;
  esac
  sleep 1
done
if [ "$state" != COMPLETED ]; then
  echo "merge job $merge still $state after 300 s" >&2
  squeue >&2 || true
  exit 1
fi
test -s "$work/cluster/report.md"

python3 - "$work/local/runs.csv" "$work/cluster/runs.csv" <<'PY'
import csv, sys
def rows(path):
    with open(path, newline="") as f:
        r = list(csv.DictReader(f))
    for row in r:
        row.pop("wall_s")
    return sorted(r, key=lambda row: int(row["point"]))
local, cluster = rows(sys.argv[1]), rows(sys.argv[2])
if local != cluster:
    for a, b in zip(local, cluster):
        if a != b:
            sys.exit(f"point {a['point']}: local {a} != cluster {b}")
    sys.exit(f"{len(local)} local rows, {len(cluster)} merged")
print(f"slurm round trip: {len(cluster)} points, merged == local")
PY
