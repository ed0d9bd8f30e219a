"""Bad input raises the right exception with the CLI's message."""

import pytest

import wormesh
from wormesh import errors


def cli_error(cli, *args):
    done = cli(*args, check=False)
    assert done.returncode != 0
    line = done.stderr.rstrip("\n").splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def test_an_override_out_of_range(cli, tmp_path):
    message = cli_error(cli, "predict", "--gait", "fig9a", "--set", "A_v=pi", "--out",
                        str(tmp_path / "p"))
    with pytest.raises(errors.OutOfRangeError) as e:
        wormesh.predict(wormesh.Gait.preset("fig9a").with_(A_v="pi"))
    assert str(e.value) == message
    assert isinstance(e.value, ValueError)
    assert e.value.field == "A_v"


def test_an_unknown_parameter(cli, tmp_path):
    message = cli_error(cli, "predict", "--gait", "fig9a", "--set", "gamma=1", "--out",
                        str(tmp_path / "p"))
    with pytest.raises(errors.UnknownNameError) as e:
        wormesh.Gait.preset("fig9a").with_(gamma=1.0)
    assert str(e.value) == message.replace("gamma=1", "gamma=1.0")
    assert e.value.field == "--set"


def test_an_unknown_preset(cli, tmp_path):
    message = cli_error(cli, "simulate", "--gait", "tabel3", "--out", str(tmp_path / "s"))
    with pytest.raises(errors.InputError) as e:
        wormesh.Gait.preset("tabel3")
    assert str(e.value) == message
    assert e.value.field == "--gait"


def test_cycles_out_of_range(cli, tmp_path):
    message = cli_error(cli, "simulate", "--gait", "table3", "--cycles", "0", "--out",
                        str(tmp_path / "s"))
    with pytest.raises(errors.OutOfRangeError) as e:
        wormesh.simulate("table3", cycles=0)
    assert str(e.value) == message
    assert e.value.field == "cycles"


def test_an_unknown_engine(cli, tmp_path):
    message = cli_error(cli, "predict", "--gait", "table3", "--samples-per-cycle", "0", "--out",
                        str(tmp_path / "p"))
    with pytest.raises(errors.OutOfRangeError) as e:
        wormesh.predict("table3", samples_per_cycle=0)
    assert str(e.value) == message
    with pytest.raises(errors.InputError) as e:
        wormesh.simulate("table3", engine="bullet")
    assert "`--engine bullet` is unknown" in str(e.value) and e.value.field == "--engine"


def test_a_bad_terrain(cli, tmp_path):
    bad = tmp_path / "ground.toml"
    bad.write_text("friction = -1\n")
    message = cli_error(cli, "simulate", "--gait", "table3", "--terrain", str(bad), "--out",
                        str(tmp_path / "s"))
    with pytest.raises(errors.InputError) as e:
        wormesh.Terrain.from_toml(bad)
    assert str(e.value) == message
    with pytest.raises(errors.InputError) as e:
        wormesh.Terrain(friction=-1)
    assert "friction" in str(e.value)


def test_a_malformed_gait_file(cli, tmp_path):
    bad = tmp_path / "g.toml"
    bad.write_text('preset = "fig9a"\nsigmaa = 1\n')
    message = cli_error(cli, "predict", "--gait", str(bad), "--out", str(tmp_path / "p"))
    with pytest.raises(errors.SpecFileError) as e:
        wormesh.predict(wormesh.Gait.from_toml(bad))
    assert str(e.value) == message


def test_a_missing_file():
    with pytest.raises(errors.InputError):
        wormesh.Formation.from_toml("/nonexistent/formation.toml")
