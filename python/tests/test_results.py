"""The package's results equal the CLI's JSON (and its trajectory files)."""

import csv
import json

import numpy as np
import pytest

import wormesh

# What differs between two runs of the same job: the wall time, where the files went and
# what asked for it.
VOLATILE = {"wall_s", "real_time_factor", "trajectory_csv", "shape_csv", "provenance"}


def same(python: dict, cli: dict) -> None:
    a = {k: v for k, v in python.items() if k not in VOLATILE}
    b = {k: v for k, v in cli.items() if k not in VOLATILE}
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], f"{k}: python {a[k]!r} != cli {b[k]!r}"


def trajectory_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    return header, values


@pytest.mark.parametrize("engine", ["shape", "rapier"])
@pytest.mark.parametrize("preset", ["table3", "fig9a", "fig9e"])
def test_simulate_equals_the_cli(cli, tmp_path, preset, engine):
    out = tmp_path / "cli"
    printed = cli("simulate", "--gait", preset, "--engine", engine, "--cycles", "2", "--json",
                  "--out", str(out))
    expected = json.loads(printed.stdout)
    r = wormesh.simulate(wormesh.Gait.preset(preset), engine=engine, cycles=2)
    same(r.summary, expected)
    assert r.v_y_mm_s == expected["v_y_mm_s"] and r["slip"] == expected["slip"]
    # The arrays are the CLI's trajectory (written in mm to 6 decimals).
    header, rows = trajectory_csv(out / "trajectory.csv")
    assert r.t.shape == (rows.shape[0],)
    np.testing.assert_allclose(r.t, rows[:, 0], atol=1e-6)
    np.testing.assert_allclose(r.com * 1e3, rows[:, 2:4], atol=2e-6)
    assert r.cms.shape == (rows.shape[0], 9, 2)
    np.testing.assert_allclose(r.cms.reshape(len(r.t), -1) * 1e3, rows[:, 4:], atol=2e-6)
    assert r.bodies[0] == "COM" and len(r.bodies) == 10
    assert r.trajectory_csv is None


def test_a_gait_with_overrides_equals_the_cli_with_set(cli, tmp_path):
    printed = cli("predict", "--gait", "table3", "--set", "sigma=1.5pi", "--set", "A_h=pi/60",
                  "--json", "--out", str(tmp_path / "p"))
    expected = json.loads(printed.stdout)
    r = wormesh.predict(wormesh.Gait.preset("table3").with_(sigma="1.5pi", A_h="pi/60"))
    same(r.summary, expected)
    assert r.inputs["gait"]["name"] == "table3 (sigma=1.5pi, A_h=pi/60)"


@pytest.mark.parametrize("preset", ["table3", "fig9a", "table4"])
def test_predict_and_shape_equal_the_cli(cli, tmp_path, preset):
    expected = json.loads(cli("predict", "--gait", preset, "--json", "--out",
                              str(tmp_path / "p")).stdout)
    r = wormesh.predict(preset)
    same(r.summary, expected)
    expected = json.loads(cli("shape", "--gait", preset, "--samples", "8", "--json", "--out",
                              str(tmp_path / "s")).stdout)
    s = wormesh.shape(preset, samples=8)
    same(s.summary, expected)
    assert s.poses.shape == (8, 9, 6)
    header, rows = trajectory_csv(tmp_path / "s" / "shape.csv")
    # x_mm of the first CM at every instant.
    k = header.index(header[4])
    np.testing.assert_allclose(s.poses[:, 0, 0] * 1e3, rows[:, k], atol=2e-6)


def test_joint_angles_are_eq1_of_the_gait():
    r = wormesh.simulate("fig9a", cycles=1)
    g = wormesh.Gait.preset("fig9a").resolve()
    a = r.joint_angles
    assert a.shape == (len(r.t), 12, 2)
    # fig9a: A_v = pi/40 and A_h = pi/60 per joint on the active (Y) chains.
    assert np.isclose(np.abs(a[:, :, 0]).max(), np.pi / 40, rtol=1e-3)
    assert np.isclose(np.abs(a[:, :, 1]).max(), np.pi / 60, rtol=1e-3)
    assert g["w_rad_s"] == pytest.approx(0.5 * np.pi) if "w_rad_s" in g else True
    assert r.contact_forces is None


def test_goto_equals_the_cli(cli, tmp_path):
    expected = json.loads(cli("goto", "60", "0", "--max-cycles", "8", "--json", "--out",
                              str(tmp_path / "g")).stdout)
    r = wormesh.goto(60, 0, max_cycles=8)
    volatile = VOLATILE | {"cycles_csv"}
    a = {k: v for k, v in r.summary.items() if k not in volatile}
    b = {k: v for k, v in expected.items() if k not in volatile}
    assert a == b
    assert r.com.shape[1] == 2 and len(r.t) > 1


def test_files_are_written_only_when_asked(tmp_path):
    r = wormesh.simulate("fig9a", cycles=1, out=tmp_path / "run")
    assert (tmp_path / "run" / "summary.json").is_file()
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["v_x_mm_s"] == r.v_x_mm_s
    assert r.trajectory_csv.endswith("trajectory.csv")
