"""Run a model exported by `wormesh export mjcf --gait G` in MuJoCo.

The targets file holds every actuator's target over one cycle (rad); they are
interpolated periodically. The motion is analysed as wormesh does: the centre of mass of
the whole robot, the heading of the root CM (plus the gait frame's angle), velocities in
the gait frame averaged over whole cycles after the first.
"""

import csv
import math
import time

import mujoco
import numpy as np


def load(xml_path, targets_path):
    model = mujoco.MjModel.from_xml_path(xml_path)
    with open(targets_path, newline="") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    t = values[:, 0]
    period = t[1] * len(t)
    act_index = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in header[1:]]
    if min(act_index) < 0:
        raise ValueError("targets file names an actuator the model lacks")
    return model, period, values[:, 1:], act_index


def targets_at(table, period, time_s):
    n = table.shape[0]
    x = (time_s % period) / period * n
    i = int(math.floor(x)) % n
    a = x - math.floor(x)
    return (1 - a) * table[i] + a * table[(i + 1) % n]


def run(xml_path, targets_path, cycles, gait_angle=0.0, record_every=20, ramp_cycles=0.5):
    """Simulates `cycles` cycles; returns the summary and the tracking errors.

    The targets ramp up from the flat pose over the first `ramp_cycles` cycles (a step to
    large joint angles at t = 0 launches the mesh); the first cycle is left out of the
    averages."""
    model, period, table, act_index = load(xml_path, targets_path)
    data = mujoco.MjData(model)
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, model.body(1).name)
    steps = int(round(cycles * period / model.opt.timestep))
    samples = []
    errors = []
    joint_of = [model.actuator_trnid[a][0] for a in act_index]
    qadr = [model.jnt_qposadr[j] for j in joint_of]
    start = time.perf_counter()
    for k in range(steps):
        t = data.time
        ramp = min(1.0, t / (ramp_cycles * period)) if ramp_cycles > 0 else 1.0
        data.ctrl[act_index] = ramp * targets_at(table, period, t)
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)) or np.abs(data.qvel).max() > 1e3:
            raise RuntimeError(f"MuJoCo became unstable at t = {data.time:.3f} s")
        if k % record_every == 0:
            com = data.subtree_com[root][:2].copy()
            quat = data.xquat[root]
            yaw = math.atan2(2 * (quat[0] * quat[3] + quat[1] * quat[2]), 1 - 2 * (quat[2] ** 2 + quat[3] ** 2))
            samples.append((data.time, com, yaw + gait_angle))
            if data.time > period:
                err = data.qpos[qadr] - data.ctrl[act_index]
                errors.append(err)
    wall = time.perf_counter() - start
    quat = data.xquat[root]
    yaw = math.atan2(2 * (quat[0] * quat[3] + quat[1] * quat[2]), 1 - 2 * (quat[2] ** 2 + quat[3] ** 2))
    samples.append((data.time, data.subtree_com[root][:2].copy(), yaw + gait_angle))
    warnings = {mujoco.mjtWarning(i).name: int(data.warning[i].number) for i in range(len(data.warning)) if data.warning[i].number}
    return summarize(samples, period), np.array(errors), wall, steps * model.opt.timestep, warnings


def summarize(samples, period):
    t0 = samples[0][0] + period
    t_end = samples[0][0] + math.floor((samples[-1][0] - samples[0][0]) / period + 0.01) * period
    dx = dy = 0.0
    h_start = h_end = None
    for (ta, a, ha), (tb, b, hb) in zip(samples, samples[1:]):
        if tb <= t0 or ta >= t_end:
            continue
        h = 0.5 * (ha + hb + (2 * math.pi if abs(hb - ha) > math.pi else 0))
        ex, ey = b - a
        dx += math.cos(h) * ex + math.sin(h) * ey
        dy += -math.sin(h) * ex + math.cos(h) * ey
        h_start = ha if h_start is None else h_start
        h_end = hb
    duration = max(t_end - t0, 1e-9)
    turn = np.unwrap([s[2] for s in samples if t0 <= s[0] <= t_end])
    heading = (turn[-1] - turn[0]) / duration if len(turn) > 1 else 0.0
    return {
        "v_x_mm_s": 1e3 * dx / duration,
        "v_y_mm_s": 1e3 * dy / duration,
        "heading_deg_per_cycle": math.degrees(heading * period),
    }
