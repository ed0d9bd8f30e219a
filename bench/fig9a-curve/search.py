#!/usr/bin/env python3
"""The direction of Fig. 9a's curve: a combined search (docs/simulation.md, "The direction
of Fig. 9a's curve: a combined search").

Runs fig9a on the 3x3 composition, 5 cycles, the first left out, over combinations of the
passive yaw joints Y_Pi (stiffness, damping), the CM/JM mass split, the roll stiffness, the
contact damping, the friction, the gait frequency w, and (rapier only, through the
`joint_level` example's environment) the servo stiffness and damping. One CSV row per run:
the heading change per cycle, the first and last chain ends' travel per cycle (Fig. 7's
P1, P3, P5 and P2, P4, P6: the CMs M1j and M3j), M12's and M32's (Fig. 9b's chain) and
their relative differences, last minus first over the mean, in percent: positive is the
paper's direction (M32 24.8 against M12 22.2 mm a cycle, +11.1 %).

Usage:
    bench/fig9a-curve/search.py DESIGN [--bin target/release/wormesh]
        [--example target/release/examples/joint_level] [--csv target/fig9a-curve/DESIGN.csv]
        [--jobs 2]

DESIGN: `factorial` (rapier: Y_Pi stiffness x damping x mass split x friction x w, and the
same without Y_Pi), `random` (rapier: 120 combinations of every knob drawn with seed 16),
`mechanism` (rapier without Y_Pi: w down to 0.125 pi, roll and yaw-hold stiffness,
contact damping, friction, sigma = 1.5 pi), `servo` (rapier, servo stiffness and damping
through the example), `push` (towards the paper's direction: yaw hold, roll, friction,
mass split together), `neighbours` (push's best and its neighbours, mirrored), `push2` (around the best
neighbours), `final` (the last checks of the best), `converge`, `converge2` (finer substeps), `inertial` (the shape engine's inertial mode), or `check:NAME=VALUE,...` (one run; NAME
from the CSV's parameter columns). Rows already in the CSV are not run again, so an
interrupted search resumes. Python standard library only.
"""
import argparse
import csv
import itertools
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

# Parameters and defaults (docs/specs.md; RapierConfig::default; TerrainSpec defaults).
DEFAULTS = {
    "engine": "rapier",
    "gait": "fig9a",
    "ypi_k": "off",  # Y_Pi stiffness, N m/rad, or off
    "ypi_c": 0.15,  # Y_Pi damping, N m s/rad
    "cm_kg": 0.45,
    "jm_kg": 0.20,
    "roll_k": 2.0,  # N m/rad
    "hold_k": 0.5,  # the inactive JMs' yaw hold, N m/rad
    "contact_c": 40.0,  # N s/m per contact point
    "mu": 0.5,
    "w_pi": 0.5,  # w / pi, rad/s
    "sigma_pi": 0.5,
    "substep": "",  # rapier's longest substep, s ("" = default 1/240)
    "iters": "",  # rapier's Gauss-Seidel iterations per substep ("" = default 8)
    "servo_k": 300.0,  # N m/rad
    "servo_c": 3.0,  # N m s/rad
}
KEYS = list(DEFAULTS)
OUT = [
    "heading_deg_cycle",
    "first_mm",
    "last_mm",
    "ends_pct",
    "m12_mm",
    "m32_mm",
    "m_pct",
    "v_x_mm_s",
    "v_y_mm_s",
    "rtf",
    "via",
    "error",
]
# Same total mass (6.45 kg on 9 CMs and 12 JMs): the default, light CMs, heavy CMs.
MASS = {"default": (0.45, 0.20), "cm-light": (0.25, 0.35), "cm-heavy": (0.65, 0.05)}


def pct(first, last):
    return 100.0 * (last - first) / (0.5 * (last + first))


def design(name):
    runs = []
    if name == "factorial":
        for k, c, m, mu, w in itertools.product(
            ["off", 50, 10, 2], [0.015, 0.15, 1.5], MASS, [0.3, 0.8], [0.25, 0.5, 1.0]
        ):
            if k == "off" and c != 0.15:
                continue
            runs.append(dict(ypi_k=k, ypi_c=c, cm_kg=MASS[m][0], jm_kg=MASS[m][1], mu=mu, w_pi=w))
    elif name == "random":
        rng = random.Random(16)
        for _ in range(120):
            cm = rng.choice([0.25, 0.35, 0.45, 0.55, 0.65])
            runs.append(
                dict(
                    ypi_k=rng.choice(["off", 50, 20, 10, 5, 2]),
                    ypi_c=rng.choice([0.015, 0.05, 0.15, 0.5, 1.5]),
                    cm_kg=cm,
                    jm_kg=round((6.45 - 9 * cm) / 12, 4),
                    roll_k=rng.choice([0.5, 2.0, 8.0]),
                    hold_k=rng.choice([0.1, 0.5, 2.0]),
                    contact_c=rng.choice([10.0, 40.0, 160.0]),
                    mu=rng.choice([0.3, 0.5, 0.8]),
                    w_pi=rng.choice([0.25, 0.5, 1.0]),
                    servo_k=rng.choice([30.0, 100.0, 300.0, 1000.0]),
                    servo_c=rng.choice([0.3, 3.0, 10.0]),
                )
            )
    elif name == "mechanism":
        # Rapier without Y_Pi: is the curve rate-independent (slow w), and which
        # compliances and which friction set its sign?
        for mu, w in itertools.product([0.3, 0.5, 0.8], [0.125, 0.25, 0.5, 1.0, 2.0]):
            runs.append(dict(mu=mu, w_pi=w))
        for mu, roll, hold in itertools.product([0.3, 0.5, 0.8], [0.5, 2.0, 8.0], [0.1, 0.5, 2.0]):
            runs.append(dict(mu=mu, roll_k=roll, hold_k=hold))
        for mu, cd in itertools.product([0.3, 0.5, 0.8], [10.0, 160.0]):
            runs.append(dict(mu=mu, contact_c=cd))
        for mu in [0.3, 0.4, 0.5, 0.6, 0.7, 0.8]:
            runs.append(dict(mu=mu))
            runs.append(dict(mu=mu, sigma_pi=1.5))
            runs.append(dict(mu=mu, ypi_k=10))
    elif name == "push":
        # Towards the paper's direction (a search, not a prediction): the knobs that moved
        # the curve that way in `factorial` and `mechanism` (a stiffer yaw hold, low
        # friction, light CMs), together.
        # Each at sigma = 0.5 pi and its mirror image 1.5 pi (the solver's own asymmetry
        # is the difference).
        for k, hold, roll, mu, m, sig in itertools.product(
            ["off", 50], [2.0, 5.0, 20.0], [0.5, 2.0, 8.0], [0.3, 0.4], ["default", "cm-light"],
            [0.5, 1.5],
        ):
            runs.append(
                dict(ypi_k=k, hold_k=hold, roll_k=roll, mu=mu, cm_kg=MASS[m][0], jm_kg=MASS[m][1],
                     sigma_pi=sig)
            )
    elif name == "neighbours":
        # The best of `push` (light CMs, roll 8, yaw hold 2 N m/rad, mu = 0.4) and its
        # neighbours, each mirrored; the solver's substep halved and doubled iterations
        # are `check:` runs (see the doc).
        best = dict(cm_kg=0.25, jm_kg=0.35, roll_k=8.0, hold_k=2.0, mu=0.4)
        for sig in [0.5, 1.5]:
            for key, values in [
                ("hold_k", [1.0, 1.5, 2.0, 3.0]),
                ("mu", [0.35, 0.4, 0.45, 0.5, 0.6]),
                ("roll_k", [4.0, 16.0]),
                ("w_pi", [0.25, 1.0]),
                ("contact_c", [10.0, 160.0]),
                ("ypi_k", [50, 20]),
                ("cm_kg", [0.35]),
                ("gait", ["fig9d"]),
            ]:
                for v in values:
                    r = dict(best, sigma_pi=sig)
                    r[key] = v
                    if key == "cm_kg":
                        r["jm_kg"] = round((6.45 - 9 * v) / 12, 4)
                    runs.append(r)
            runs.append(dict(best, sigma_pi=sig, substep=1 / 480.0 + 1e-9))
            runs.append(dict(best, sigma_pi=sig, iters=16))
    elif name == "push2":
        # Around the best neighbours (yaw hold 1.5, mu 0.45-0.5), mirrored.
        for hold, mu, roll, sig in itertools.product(
            [1.25, 1.5, 1.75], [0.5, 0.6], [8.0, 16.0], [0.5, 1.5]
        ):
            runs.append(dict(cm_kg=0.25, jm_kg=0.35, roll_k=roll, hold_k=hold, mu=mu, sigma_pi=sig))
    elif name == "final":
        # The best with the yaw hold back at its default, with the neighbouring best hold
        # at half the substep, and once through the example (servo 300 N m/rad all but
        # exactly: the example's path, to compare with the CLI's).
        best = dict(cm_kg=0.25, jm_kg=0.35, roll_k=8.0, hold_k=2.0, mu=0.4)
        for sig in [0.5, 1.5]:
            runs.append(dict(best, hold_k=0.5, sigma_pi=sig))
            runs.append(dict(best, hold_k=1.5, sigma_pi=sig, substep=1 / 480.0 + 1e-9))
        runs.append(dict(best, servo_k=300.000001))
    elif name == "converge":
        # The solver's substep: the candidate and the defaults at finer substeps, mirrored.
        best = dict(cm_kg=0.25, jm_kg=0.35, roll_k=8.0, hold_k=2.0, mu=0.4)
        for sig in [0.5, 1.5]:
            runs.append(dict(best, sigma_pi=sig, substep=1 / 960.0 + 1e-10))
            runs.append(dict(best, hold_k=1.5, sigma_pi=sig, substep=1 / 960.0 + 1e-10))
            runs.append(dict(sigma_pi=sig, substep=1 / 480.0 + 1e-9))
            runs.append(dict(mu=0.8, sigma_pi=sig, substep=1 / 480.0 + 1e-9))
            runs.append(dict(ypi_k=10, sigma_pi=sig, substep=1 / 480.0 + 1e-9))
    elif name == "converge2":
        # The main settings at the default substep, half and a quarter of it (and an
        # eighth for the defaults and the candidate), mirrored.
        best = dict(cm_kg=0.25, jm_kg=0.35, roll_k=8.0, hold_k=2.0, mu=0.4)
        cases = [{}, dict(mu=0.3), dict(mu=0.8), dict(hold_k=0.1), dict(hold_k=2.0),
                 dict(ypi_k=10), dict(ypi_k=50), dict(ypi_k=2)]
        for sig in [0.5, 1.5]:
            for sub in ["", 1 / 480.0 + 1e-9, 1 / 960.0 + 1e-10]:
                for c in cases:
                    runs.append(dict(c, sigma_pi=sig, substep=sub))
            for c in [{}, best, dict(mu=0.3), dict(hold_k=2.0)]:
                runs.append(dict(c, sigma_pi=sig, substep=1 / 1920.0 + 1e-11))
    elif name == "servo":
        # Rapier, the servo's stiffness and damping (the joint_level example) with friction
        # and Y_Pi.
        for sk, sc, mu, k in itertools.product(
            [30.0, 100.0, 1000.0], [0.3, 10.0], [0.3, 0.8], ["off", 10]
        ):
            runs.append(dict(servo_k=sk, servo_c=sc, mu=mu, ypi_k=k))
    elif name == "inertial":
        # The shape engine's inertial mode: its shape takes no ground torque, so Y_Pi
        # enters only the closure; inertia, contact damping and friction act on the body.
        for k, m, mu, cd in itertools.product(["off", 10], MASS, [0.3, 0.8], [10.0, 160.0]):
            runs.append(dict(ypi_k=k, cm_kg=MASS[m][0], jm_kg=MASS[m][1], mu=mu, contact_c=cd))
        for k, mu, w in itertools.product(["off", 10], [0.3, 0.8], [0.25, 1.0]):
            runs.append(dict(ypi_k=k, mu=mu, w_pi=w))
        runs = [dict(r, engine="shape-inertial") for r in runs]
    elif name.startswith("check:"):
        run = {}
        for item in name[len("check:"):].split(","):
            key, value = item.split("=")
            if key not in DEFAULTS:
                sys.exit(f"unknown parameter {key}: one of {', '.join(KEYS)}")
            run[key] = value
        runs.append(run)
    else:
        sys.exit(f"unknown design {name}")
    return [normal({**DEFAULTS, **r}) for r in runs]


def normal(run):
    """Every value as the CSV writes it, so rows compare as text."""
    out = {}
    for k in KEYS:
        v = run[k]
        if isinstance(v, str):
            try:
                v = float(v)
            except ValueError:
                pass
        out[k] = ("%.10g" % v) if isinstance(v, (int, float)) else str(v)
    return out


def files(run, work):
    form = os.path.join(work, "formation.toml")
    with open(form, "w") as f:
        f.write(
            'name = "IMC 3x3"\nrows = 3\ncolumns = 3\n'
            f"cm_mass_kg = {run['cm_kg']}\njm_mass_kg = {run['jm_kg']}\n"
            f"roll_stiffness_nm_per_rad = {run['roll_k']}\n"
            f"yaw_hold_stiffness_nm_per_rad = {run['hold_k']}\n"
        )
        if run["ypi_k"] != "off":
            f.write(
                f"[passive_yaw]\nstiffness_nm_per_rad = {run['ypi_k']}\n"
                f"damping_nms_per_rad = {run['ypi_c']}\n"
            )
    terr = os.path.join(work, "terrain.toml")
    with open(terr, "w") as f:
        f.write(f"friction = {run['mu']}\ndamping_n_s_per_m = {run['contact_c']}\n")
    return form, terr


def simulate(run, args):
    res = {k: "" for k in OUT}
    sets = [f"w={run['w_pi']}pi", f"sigma={run['sigma_pi']}pi"]
    servo = (float(run["servo_k"]), float(run["servo_c"])) != (300.0, 3.0)
    with tempfile.TemporaryDirectory() as work:
        form, terr = files(run, work)
        try:
            if servo:
                if run["engine"] != "rapier":
                    raise RuntimeError("servo settings apply to rapier only")
                env = dict(
                    os.environ,
                    WM_FORMATION=form,
                    WM_TERRAIN=terr,
                    WM_CYCLES="5",
                    WM_SERVO_STIFFNESS=run["servo_k"],
                    WM_SERVO_DAMPING=run["servo_c"],
                )
                if run["substep"]:
                    env["WM_SUBSTEP"] = run["substep"]
                if run["iters"]:
                    env["WM_ITERATIONS"] = run["iters"]
                p = subprocess.run(
                    [args.example, run["gait"], "servo"] + sets,
                    env=env, capture_output=True, text=True, timeout=3600,
                )
                if p.returncode:
                    raise RuntimeError(p.stderr.strip().splitlines()[-1])
                num = r"(-?[0-9.]+|NaN)"
                m = re.search(
                    rf"v_x {num} mm/s, v_y {num} mm/s, heading {num} deg/cycle; chain ends "
                    rf"{num} / {num} mm per cycle \(M12 {num}, M32 {num}\).*; {num}x real time",
                    p.stdout,
                )
                vx, vy, h, first, last, m12, m32, rtf = map(float, m.groups())
                res["via"] = "example"
            else:
                cmd = [
                    args.bin, "simulate", "--gait", run["gait"], "--engine", run["engine"],
                    "--formation", form, "--terrain", terr, "--cycles", "5", "--json",
                    "--out", os.path.join(work, "run"), "--force",
                ]
                for s in sets:
                    cmd += ["--set", s]
                if run["substep"]:
                    cmd += ["--substep", run["substep"]]
                if run["iters"]:
                    cmd += ["--iterations", run["iters"]]
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
                if p.returncode:
                    raise RuntimeError(p.stderr.strip().splitlines()[-1])
                j = json.loads(p.stdout)
                vx, vy, h = j["v_x_mm_s"], j["v_y_mm_s"], j["heading_deg_per_cycle"]
                first, last = j["first_ends_mm_per_cycle"], j["last_ends_mm_per_cycle"]
                d = j["per_cycle_displacement_mm"]
                m12, m32, rtf = d["M12"], d["M32"], j["real_time_factor"]
                res["via"] = "cli"
            res.update(
                heading_deg_cycle="%.4f" % h,
                first_mm="%.3f" % first,
                last_mm="%.3f" % last,
                ends_pct="%.2f" % pct(first, last),
                m12_mm="%.3f" % m12,
                m32_mm="%.3f" % m32,
                m_pct="%.2f" % pct(m12, m32),
                v_x_mm_s="%.3f" % vx,
                v_y_mm_s="%.3f" % vy,
                rtf="%.1f" % rtf,
            )
        except Exception as e:  # a failed run is a row too, with its message
            res["error"] = str(e).replace("\n", " ")[:300]
    return {**run, **res}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design")
    ap.add_argument("--bin", default="target/release/wormesh")
    ap.add_argument("--example", default="target/release/examples/joint_level")
    ap.add_argument("--csv")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    args.bin, args.example = os.path.realpath(args.bin), os.path.realpath(args.example)
    name = re.sub(r"[^A-Za-z0-9_.=-]+", "_", args.design)[:80]
    path = args.csv or os.path.join("target", "fig9a-curve", name + ".csv")
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    done = set()
    if os.path.exists(path):
        with open(path) as f:
            for row in csv.DictReader(f):
                if not row.get("error"):
                    done.add(tuple(row.get(k, normal(DEFAULTS)[k]) for k in KEYS))
    todo = [r for r in design(args.design) if tuple(r[k] for k in KEYS) not in done]
    print(f"{len(todo)} runs to do ({len(done)} done) -> {path}", file=sys.stderr)
    new = not os.path.exists(path)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=KEYS + OUT)
        if new:
            w.writeheader()
        start = time.time()
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for n, row in enumerate(pool.map(lambda r: simulate(r, args), todo), 1):
                w.writerow(row)
                f.flush()
                print(
                    f"[{n}/{len(todo)} {time.time() - start:.0f}s] "
                    + " ".join(f"{k}={row[k]}" for k in KEYS if row[k] != normal(DEFAULTS)[k])
                    + f" -> heading {row['heading_deg_cycle']}, ends {row['first_mm']} / "
                    f"{row['last_mm']} ({row['ends_pct']} %), M12/M32 {row['m12_mm']} / "
                    f"{row['m32_mm']} ({row['m_pct']} %) {row['error']}",
                    file=sys.stderr,
                )


if __name__ == "__main__":
    main()
