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


def test_identify_equals_the_cli(tmp_path, cli):
    log = _log(tmp_path, cli)
    base = SCENARIOS / "deploy/nominal.toml"
    done = subprocess.run(
        [str(cli), "identify", str(log), "--scenario", str(base), "--out", str(tmp_path / "cli"), "--fix", "yaw_inertia"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    written = json.loads((tmp_path / "cli" / "identify.json").read_text())
    fit = mecanum.identify([log], base, out=str(tmp_path / "py"), fix={"yaw_inertia": None})
    assert fit == written
    values = {e["parameter"]: e["value"] for e in fit["estimates"]}
    assert abs(values["mass"] - 10.0) < 0.1
    assert abs(values["wheel_inertia"] - 0.22) < 0.001
    assert (tmp_path / "py" / "identified.toml").is_file()


def test_identify_refuses_by_name(tmp_path, cli):
    log = _log(tmp_path, cli)
    base = SCENARIOS / "deploy/nominal.toml"
    with pytest.raises(ValueError, match="outside --bound"):
        mecanum.identify([log], base, out=str(tmp_path / "b"), bound={"mass": (None, 9.0)})
    assert not (tmp_path / "b").exists()
    with pytest.raises(ValueError, match='unknown parameter "masss"'):
        mecanum.identify([log], base, out=str(tmp_path / "c"), fix={"masss": 1.0})
    with pytest.raises(ValueError, match="window must be a finite number > 0"):
        mecanum.identify([log], base, out=str(tmp_path / "d"), window=-1.0)
