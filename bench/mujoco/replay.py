"""Play a wormesh trajectory kinematically in MuJoCo: in its viewer, or rendered offscreen
to PNG frames.

The mesh is placed, at each instant of the trajectory, where the run put its CMs: the
model's CM layout at rest is fitted (rotation and translation in the ground plane, least
squares) to the trajectory's CM positions, and the joints take the gait's targets at that
instant (`wormesh export mjcf --gait G` writes them beside the model); the passive
joints then settle so that the welded loops close (a few steps of the model's own
dynamics without gravity, the root held, each pose from the last). The height and tilt
of the body are not in the trajectory: the root CM stays at its resting height. MuJoCo
closes the loops with its own passive joints and its servos' compliance, not with
wormesh's shape solver, so the CMs land near, not on, the run's: within 50 mm on table3
(20-50 mm; the driven joints up to 25 degrees off their targets where the closure pulls
them). It is a picture of the run, not a measurement.

Usage:
    wormesh simulate --gait table3 --out run
    wormesh export mjcf --gait table3 -o table3.xml
    python replay.py table3.xml table3.targets.csv run/trajectory.csv            # viewer
    python replay.py table3.xml table3.targets.csv run/trajectory.csv --png frames --every 10

Offscreen rendering needs an OpenGL context (MUJOCO_GL=egl or osmesa on a machine
without a display).
"""

import argparse
import csv
import math
import os
import struct
import zlib

import mujoco
import numpy as np

import wm_mujoco


def read_trajectory(path):
    """Times (s), and per sample the CMs' (x, y) in m, by CM name."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    names = [h[:-5] for h in header if h.endswith("_x_mm") and h != "COM_x_mm"]
    col = {h: i for i, h in enumerate(header)}
    t = np.array([float(r[0]) for r in rows[1:]])
    xy = {n: np.array([[float(r[col[n + "_x_mm"]]), float(r[col[n + "_y_mm"]])] for r in rows[1:]]) * 1e-3 for n in names}
    return t, xy


def fit(rest, now):
    """Rotation angle and translation taking the points `rest` onto `now` (2D, least squares)."""
    a, b = rest - rest.mean(axis=0), now - now.mean(axis=0)
    angle = math.atan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    return angle, rest.mean(axis=0), now.mean(axis=0)


class Replay:
    """A model posed at the instants of a trajectory."""

    def __init__(self, xml, targets, trajectory):
        self.model, self.period, self.table, self.act = wm_mujoco.load(xml, targets)
        self.data = mujoco.MjData(self.model)
        self.t, self.xy = read_trajectory(trajectory)
        self.cms = [n for n in self.xy if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n) >= 0]
        if len(self.cms) < 2:
            raise ValueError("the trajectory's CMs are not the model's bodies (another formation?)")
        self.joints = [self.model.jnt_qposadr[self.model.actuator_trnid[a][0]] for a in self.act]
        mujoco.mj_forward(self.model, self.data)
        self.rest = np.array([self.data.body(n).xpos[:2] for n in self.cms])
        self.root_rest = self.data.qpos[:3].copy()
        # The joints the gait leaves at zero (the inactive JMs') are passive while the
        # pose settles, as in wormesh's closed mesh shape.
        self.idle = [a for i, a in enumerate(self.act) if not np.any(self.table[:, i])]
        # The last settled joint angles (the next pose starts from them, so the closure
        # follows the gait continuously, as wormesh's shape solver does through a cycle).
        self.last = None

    def weld_gap(self):
        """The largest gap of the welded loops, m."""
        m, d = self.model, self.data
        gaps = [0.0]
        for e in range(m.neq):
            b1, b2 = m.eq_obj1id[e], m.eq_obj2id[e]
            gaps.append(np.linalg.norm(d.xpos[b1] + d.xmat[b1].reshape(3, 3) @ m.eq_data[e][3:6] - d.xpos[b2]))
        return max(gaps)

    def pose(self, k, settle=60):
        """Poses the model at sample `k` of the trajectory (poses taken in order settle
        from the previous one; the first from the flat pose, the targets ramped in)."""
        m, d = self.model, self.data
        targets = wm_mujoco.targets_at(self.table, self.period, self.t[k])
        d.qpos[:] = m.qpos0 if self.last is None else self.last
        d.qvel[:] = 0.0
        steps = settle if self.last is not None else 10 * settle
        # The passive joints settle until the loops close: the servos hold the driven
        # joints at the targets, the root is held where it is, no gravity.
        gravity = m.opt.gravity.copy()
        m.opt.gravity[:] = 0.0
        gains = (m.actuator_gainprm[self.idle, 0].copy(), m.actuator_biasprm[self.idle, 1].copy())
        m.actuator_gainprm[self.idle, 0] = 0.0
        m.actuator_biasprm[self.idle, 1] = 0.0
        root = d.qpos[:7].copy()
        start = d.qpos[self.joints].copy()
        for i in range(steps):
            w = min(1.0, (i + 1) / (0.5 * steps))
            d.ctrl[self.act] = (1 - w) * start + w * targets
            mujoco.mj_step(m, d)
            d.qpos[:7] = root
            d.qvel[:6] = 0.0
        m.opt.gravity[:] = gravity
        m.actuator_gainprm[self.idle, 0], m.actuator_biasprm[self.idle, 1] = gains
        d.qvel[:] = 0.0
        self.last = d.qpos.copy()
        mujoco.mj_kinematics(m, d)
        posed = np.array([d.body(n).xpos[:2] for n in self.cms])
        now = np.array([self.xy[n][k] for n in self.cms])
        angle, c_rest, c_now = fit(posed, now)
        c, s = math.cos(angle), math.sin(angle)
        r = np.array([[c, -s], [s, c]])
        root = r @ (d.qpos[:2] - c_rest) + c_now
        d.qpos[0:3] = [root[0], root[1], self.root_rest[2]]
        q0 = d.qpos[3:7].copy()
        turn = np.array([math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle)])
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, turn, q0)
        d.qpos[3:7] = out
        mujoco.mj_forward(self.model, d)


def write_png(path, rgb):
    """Writes an RGB uint8 image as PNG (zlib, no other dependency)."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def render_frames(replay, folder, every, width=640, height=480):
    """Renders every `every`-th sample with the model's camera `iso` into `folder`."""
    os.makedirs(folder, exist_ok=True)
    renderer = mujoco.Renderer(replay.model, height, width)
    paths = []
    for k in range(0, len(replay.t), every):
        replay.pose(k)
        renderer.update_scene(replay.data, camera="iso")
        path = os.path.join(folder, f"frame{k:06d}.png")
        write_png(path, renderer.render())
        paths.append(path)
    return paths


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model")
    p.add_argument("targets")
    p.add_argument("trajectory")
    p.add_argument("--png", help="render to PNG frames in this folder instead of the viewer")
    p.add_argument("--every", type=int, default=10, help="every N-th sample (default 10)")
    a = p.parse_args()
    if a.every < 1:
        p.error(f"--every = {a.every}: allowed 1 or more")
    replay = Replay(a.model, a.targets, a.trajectory)
    if a.png:
        paths = render_frames(replay, a.png, a.every)
        print(f"wrote {len(paths)} frames to {a.png}")
        return
    import mujoco.viewer
    import time

    with mujoco.viewer.launch_passive(replay.model, replay.data) as viewer:
        start = time.perf_counter()
        for k in range(0, len(replay.t), a.every):
            replay.pose(k)
            viewer.sync()
            time.sleep(max(0.0, replay.t[k] - (time.perf_counter() - start)))
            if not viewer.is_running():
                break


if __name__ == "__main__":
    main()
