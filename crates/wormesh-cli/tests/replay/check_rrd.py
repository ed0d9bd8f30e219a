"""Reads a wormesh rerun recording back with rerun's Python SDK (docs/replay.md).

usage: check_rrd.py FILE.rrd FRAMES SPAN_S [ENTITY ...]

Prints every entity path with its number of frames on the `sim_time` timeline, then
checks that the mesh's CM boxes have FRAMES frames spanning SPAN_S seconds and that each
ENTITY is there. Exit 0 when all hold.
"""

import sys

import rerun as rr


def main() -> int:
    path, frames, span = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    wanted = sys.argv[4:]
    rec = rr.dataframe.load_recording(path)
    entities = sorted({c.entity_path for c in rec.schema().component_columns()})
    counts = {}
    for e in entities:
        table = rec.view(index="sim_time", contents=e).select().read_all()
        counts[e] = table.num_rows
        print(f"{e}: {table.num_rows} frames")
    table = rec.view(index="sim_time", contents="/world/mesh/cms").select().read_all()
    times = [t.total_seconds() for t in table.column("sim_time").to_pylist() if t is not None]
    ok = True
    if len(times) != frames:
        print(f"FAIL: /world/mesh/cms has {len(times)} frames, expected {frames}")
        ok = False
    got = max(times) - min(times) if times else 0.0
    if abs(got - span) > 1e-6:
        print(f"FAIL: the timeline spans {got} s, expected {span}")
        ok = False
    for e in wanted:
        if e not in entities:
            print(f"FAIL: no entity {e}")
            ok = False
    print("rrd check: ok" if ok else "rrd check: failed")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
