"""`mecanum.run` and `mecanum.sweep` give exactly what the CLI writes."""

from __future__ import annotations

import csv
import json
import subprocess

import numpy as np

import mecanum
from conftest import SCENARIOS


def _without_wall_time(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k not in ("wall_time_s", "steps_per_s")}


def test_run_equals_the_cli_metrics_and_trace(tmp_path, cli):
    for controller in ["fxafc-g", "stsmc"]:
        sc = mecanum.load_scenario(SCENARIOS / "paper-disturbed.toml").with_overrides(
            {"simulation.dt": 1e-3, "simulation.t_end": 25.0, "simulation.detail_window": [20.0, 20.5]}
        )
        path = tmp_path / f"s-{controller}.toml"
        path.write_text(sc.to_toml())
        out = tmp_path / f"out-{controller}"
        done = subprocess.run(
            [str(cli), "run", str(path), "--controller", controller, "--out", str(out)],
            capture_output=True,
            text=True,
        )
        assert done.returncode == 0, done.stderr
        r = mecanum.run(sc, controller=controller)
        written = json.loads((out / "metrics.json").read_text())["runs"][0]
        assert _without_wall_time(r.metrics) == _without_wall_time(written)
        with open(out / f"{sc.name}-{controller}.csv") as f:
            rows = list(csv.reader(f))
        header, values = rows[0], np.array([[float(v) for v in row] for row in rows[1:]])
        columns = r.to_dict()
        assert list(columns) == header
        for k, name in enumerate(header):
            np.testing.assert_array_equal(columns[name], values[:, k], err_msg=name)


def test_sweep_rows_equal_the_cli_runs_jsonl(tmp_path, cli):
    (tmp_path / "base.toml").write_text((SCENARIOS / "paper-disturbed.toml").read_text())
    (tmp_path / "sweep.toml").write_text(
        """scenario = "base.toml"
controllers = ["fxafc-g", "stsmc"]
samples = 4
seed = 7
[overrides]
"simulation.t_end" = 6.0
"simulation.dt" = 1e-3
"simulation.steady_state_from" = 4.0
"simulation.detail_window" = [4.0, 4.5]
[[parameter]]
key = "mismatch.friction"
distribution = "log-uniform"
low = 0.5
high = 2.0
"""
    )
    out = tmp_path / "out"
    done = subprocess.run(
        [str(cli), "sweep", str(tmp_path / "sweep.toml"), "--out", str(out)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    result = mecanum.sweep(tmp_path / "sweep.toml", threads=2)
    cli_rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert result["rows"] == cli_rows
    summary = json.loads((out / "summary.json").read_text())
    assert result["summary"] == summary["controllers"]
    assert {row["status"] for row in result["rows"]} <= {"ok", "widened", "funnel-violated", "diverged", "invalid"}


def test_tune_equals_the_cli_and_resumes_after_ctrl_c(tmp_path, cli):
    import _thread
    import threading

    import pytest

    tuning = SCENARIOS / "deploy" / "tune-stsmc.toml"
    args = ["--max-evaluations", "21", "--t-end", "4"]
    done = subprocess.run(
        [str(cli), "tune", str(tuning), *args, "--out", str(tmp_path / "cli")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    expected = json.loads((tmp_path / "cli" / "tune.json").read_text())
    got = mecanum.tune(tuning, out=str(tmp_path / "py"), max_evaluations=21, t_end=4.0)
    # The same candidates, scores and best (the file names the paths it was given).
    assert got["evaluations"] == expected["evaluations"]
    assert got["best"] == expected["best"]
    # Ctrl-C stops a longer search; run again, it resumes from the journal
    # and ends where an uninterrupted one does.
    out = tmp_path / "interrupted"
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        mecanum.tune(tuning, out=str(out), max_evaluations=100, t_end=4.0)
    assert not (out / "tune.json").exists()
    resumed = mecanum.tune(tuning, out=str(out), max_evaluations=100, t_end=4.0)
    whole = mecanum.tune(tuning, out=str(tmp_path / "whole"), max_evaluations=100, t_end=4.0)
    assert resumed["evaluations"] == whole["evaluations"]
    with pytest.raises(ValueError, match="max_evaluations"):
        mecanum.tune(tuning, out=str(tmp_path / "bad"), max_evaluations=0)
