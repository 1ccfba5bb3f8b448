"""Reads an sp120 recording with the official Python client (rerun-sdk==0.36.3) and checks that
the expected entities are there, each per-cycle entity on both timelines with the same number
of cycles, and that the blueprint travels with the file. Usage: check_rrd.py FILE.rrd CYCLES"""

import sys
from collections import defaultdict

import pyarrow as pa
import rerun as rr
from rerun.experimental import RrdReader

PER_CYCLE = [
    "/world/cockpit",
    "/world/cockpit_planned",
    "/sliders/position/actual",
    "/sliders/position/planned",
    "/sliders/position/setpoint",
    "/loads/predicted",
    "/loads/measured",
    "/loads/limit",
    "/master",
    "/error/attitude",
    "/error/translation",
    "/time_index/lag",
    "/saturation/force",
    "/saturation/command",
] + [f"/world/sliders/{i}" for i in range(1, 7)] + [f"/world/links/{i}" for i in range(1, 7)]

STATIC = ["/world", "/world/base_frame", "/world/cockpit/shape", "/world/cockpit/joints", "/platform"] + [
    f"/world/guideways/{k}/shape" for k in range(1, 4)
] + [f"/world/sliders/{i}/shape" for i in range(1, 7)]


def main() -> int:
    path, cycles = sys.argv[1], int(sys.argv[2])
    assert rr.__version__ == "0.36.3", rr.__version__
    reader = RrdReader(path)
    assert reader.recordings(), "no recording store"
    assert reader.blueprints(), "no blueprint store"
    times: dict[str, dict[str, set]] = defaultdict(lambda: defaultdict(set))
    static = set()
    events = []
    for chunk in reader.stream().to_chunks():
        entity = chunk.entity_path
        if chunk.is_static:
            static.add(entity)
            continue
        batch = chunk.to_record_batch()
        for timeline in ("cycle", "sim_time"):
            if timeline in chunk.timeline_names:
                col = batch.column(batch.schema.get_field_index(timeline))
                times[entity][timeline].update(col.to_pylist())
        if entity.startswith("/events/switches"):
            for name in batch.schema.names:
                if name.endswith(":text"):
                    events.extend(str(v) for v in pa.array(batch.column(name)).flatten().to_pylist())
    problems = []
    for e in PER_CYCLE:
        for timeline in ("cycle", "sim_time"):
            n = len(times[e][timeline])
            if n != cycles:
                problems.append(f"{e}: {n} rows on {timeline}, expected {cycles}")
    for e in STATIC:
        if e not in static:
            problems.append(f"{e}: no static data")
    if not events or not all("master switch" in t for t in events):
        problems.append(f"master-switch events missing or malformed: {events[:3]}")
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    print(f"{path}: {len(times)} temporal entities, {cycles} cycles each, {len(events)} master switches: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
