"""CI test: the exported MJCF of the 3x3 composition and of a 2x4 formation loads in
MuJoCo, steps 2000 steps without an instability warning, keeps its welded loops closed
and tracks the gait with its actuated joints.

Usage: python test_export.py PATH_TO_WORMESH_BINARY
"""

import math
import os
import subprocess
import sys
import tempfile

import mujoco
import numpy as np

import wm_mujoco

TRACKING_RMS_DEG = 2.0
TRACKING_MAX_DEG = 6.0
WELD_GAP_MM = 2.0


def export(binary, work, name, formation_text, gait):
    ftoml = os.path.join(work, name + ".toml")
    with open(ftoml, "w") as f:
        f.write(formation_text)
    xml = os.path.join(work, name + ".xml")
    subprocess.run([binary, "export", "mjcf", "--formation", ftoml, "--gait", gait, "-o", xml], check=True, capture_output=True)
    return xml, xml[:-4] + ".targets.csv"


def check(xml, targets):
    model, period, table, act = wm_mujoco.load(xml, targets)
    data = mujoco.MjData(model)
    # Tracking is judged on the servo-driven joints: every active JM's pitch and yaw and
    # the inactive JMs' pitch hold (the inactive yaw holds are soft by design).
    driven = [i for i, a in enumerate(act) if model.actuator_gainprm[a][0] > 1.0]
    errors, gaps = [], []
    for k in range(2000):
        data.ctrl[act] = wm_mujoco.targets_at(table, period, data.time)
        mujoco.mj_step(model, data)
        if k >= 500:
            j = [model.actuator_trnid[a][0] for a in act]
            err = data.qpos[[model.jnt_qposadr[i] for i in j]] - data.ctrl[act]
            errors.append(err[driven])
            for e in range(model.neq):
                b1, b2 = model.eq_obj1id[e], model.eq_obj2id[e]
                rel = model.eq_data[e][3:6]
                r1 = data.xmat[b1].reshape(3, 3)
                gaps.append(np.linalg.norm(data.xpos[b1] + r1 @ rel - data.xpos[b2]))
    warnings = [mujoco.mjtWarning(i).name for i in range(len(data.warning)) if data.warning[i].number]
    err = np.degrees(np.abs(np.array(errors)))
    return warnings, math.sqrt(float(np.mean(err ** 2))), float(err.max()), 1e3 * max(gaps, default=0.0), bool(np.all(np.isfinite(data.qpos)))


def main():
    binary = sys.argv[1]
    passed = failed = 0
    with tempfile.TemporaryDirectory() as work:
        for name, text, gait in [("imc", "rows = 3\ncolumns = 3\n", "fig9a"), ("f2x4", "rows = 2\ncolumns = 4\n", "table3")]:
            xml, targets = export(binary, work, name, text, gait)
            warnings, rms, mx, gap, finite = check(xml, targets)
            ok = not warnings and finite and rms < TRACKING_RMS_DEG and mx < TRACKING_MAX_DEG and gap < WELD_GAP_MM
            print(
                f"{name} ({gait}): warnings {warnings or 'none'}, tracking RMS {rms:.3f} deg (< {TRACKING_RMS_DEG}), "
                f"max {mx:.3f} deg (< {TRACKING_MAX_DEG}), weld gap {gap:.3f} mm (< {WELD_GAP_MM}): {'ok' if ok else 'FAILED'}"
            )
            passed += ok
            failed += not ok
    print(f"mujoco: {passed} passed, {failed} failed")
    sys.exit(0 if failed == 0 else 1)


if __name__ == "__main__":
    main()
