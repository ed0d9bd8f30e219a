"""Side-by-side benchmark: MuJoCo (the exported MJCF) against the wormesh engines on the
same formation and gait, from one run. Prints v_x, v_y (gait frame, mm/s), heading
(deg per cycle) and the wall-clock real-time factor of each, one thread each.

Usage: python bench.py PATH_TO_WORMESH_BINARY [gait ...]   (default gaits: fig9a table3)
"""

import json
import math
import os
import subprocess
import sys
import tempfile

import wm_mujoco

CYCLES = {"fig9a": 3, "table3": 2}
GAIT_ANGLE = {"fig9a": 0.0, "table3": -math.pi / 2}


def wormesh(binary, args):
    out = subprocess.run([binary] + args, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main():
    binary = sys.argv[1]
    gaits = sys.argv[2:] or ["fig9a", "table3"]
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for gait in gaits:
            cycles = CYCLES.get(gait, 3)
            xml = os.path.join(work, gait + ".xml")
            subprocess.run([binary, "export", "mjcf", "--gait", gait, "-o", xml], check=True, capture_output=True)
            summary, errors, wall, sim, warnings = wm_mujoco.run(xml, xml[:-4] + ".targets.csv", cycles, GAIT_ANGLE.get(gait, 0.0))
            rows.append((gait, "MuJoCo (1 ms, implicitfast)", summary, sim / wall, warnings))
            for engine in ["shape", "shape-inertial"]:
                out = os.path.join(work, gait + "-" + engine)
                j = wormesh(binary, ["simulate", "--gait", gait, "--engine", engine, "--cycles", str(cycles), "--json", "--out", out])
                rows.append((gait, f"wormesh {engine}", j, j["sim_s"] / j["wall_s"], {}))
    print(f"{'gait':8} {'engine':30} {'v_x':>8} {'v_y':>8} {'deg/cyc':>9} {'RTF':>9} {'vs MuJoCo':>10}")
    base = {}
    for gait, engine, s, rtf, warn in rows:
        if engine.startswith("MuJoCo"):
            base[gait] = rtf
        ratio = rtf / base[gait]
        print(f"{gait:8} {engine:30} {s['v_x_mm_s']:8.3f} {s['v_y_mm_s']:8.3f} {s['heading_deg_per_cycle']:9.4f} {rtf:9.1f} {ratio:9.1f}x {'warnings: ' + str(warn) if warn else ''}")


if __name__ == "__main__":
    main()
