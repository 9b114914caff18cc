"""`mecanum.identify` gives exactly what the CLI's `identify` writes, and
refuses what it refuses."""

from __future__ import annotations

import json
import subprocess

import pytest

import mecanum
from conftest import SCENARIOS


def _log(tmp_path, cli):
    """`excite`'s torques replayed on the stand-in robot: a log with wheel speeds."""
    for args in (
        ["excite", "--scenario", str(SCENARIOS / "deploy/nominal.toml"), "--out", str(tmp_path / "ex"), "--duration", "20"],
        [
            "replay",
            "--torques",
            str(tmp_path / "ex" / "excite.csv"),
            "--scenario",
            str(SCENARIOS / "identify/robot.toml"),
            "--every",
            "10",
            "--out",
            str(tmp_path / "log.csv"),
        ],
    ):
        done = subprocess.run([str(cli), *args], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    return tmp_path / "log.csv"


def _cli_fit(cli, log, base, out, *options):
    """The CLI's `identify` of `log` on `base` into `out`: its identify.json."""
    done = subprocess.run(
        [str(cli), "identify", str(log), "--scenario", str(base), "--out", str(out), *options],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return json.loads((out / "identify.json").read_text())


def test_identify_equals_the_cli(tmp_path, cli):
    log = _log(tmp_path, cli)
    base = SCENARIOS / "deploy/nominal.toml"
    written = _cli_fit(cli, log, base, tmp_path / "cli", "--fix", "yaw_inertia")
    fit = mecanum.identify([log], base, out=str(tmp_path / "py"), fix={"yaw_inertia": None})
    assert fit == written
    values = {e["parameter"]: e["value"] for e in fit["estimates"]}
    assert abs(values["mass"] - 10.0) < 0.1
    assert abs(values["wheel_inertia"] - 0.22) < 0.001
    assert (tmp_path / "py" / "identified.toml").is_file()
    # A prior, as the CLI's --prior NAME=MEAN+-HALF takes it.
    written = _cli_fit(cli, log, base, tmp_path / "cli-prior", "--prior", "yaw_inertia=0.08+-0.02")
    fit = mecanum.identify([log], base, out=str(tmp_path / "py-prior"), prior={"yaw_inertia": (0.08, 0.02)})
    assert fit == written
    yaw = next(e for e in fit["estimates"] if e["parameter"] == "yaw_inertia")
    assert yaw["prior"] == {"mean": 0.08, "half_width": 0.02}
    assert yaw["half_width"] <= 0.02


def test_identify_refuses_by_name(tmp_path, cli):
    log = _log(tmp_path, cli)
    base = SCENARIOS / "deploy/nominal.toml"
    with pytest.raises(ValueError, match="outside --bound"):
        mecanum.identify([log], base, out=str(tmp_path / "b"), bound={"mass": (None, 9.0)})
    assert not (tmp_path / "b").exists()
    with pytest.raises(ValueError, match='unknown parameter "masss"'):
        mecanum.identify([log], base, out=str(tmp_path / "c"), fix={"masss": 1.0})
    with pytest.raises(ValueError, match="the half-width must be > 0"):
        mecanum.identify([log], base, out=str(tmp_path / "e"), prior={"mass": (9.0, 0.0)})
    assert not (tmp_path / "e").exists()
    with pytest.raises(ValueError, match="window must be a finite number > 0"):
        mecanum.identify([log], base, out=str(tmp_path / "d"), window=-1.0)
