"""The fourth reliability round (issue 34) in Python: a cancellation
belongs to the call that asked for it (case 17), and bad arguments name
themselves and their range (case 27). The Dask cases (16) are in
test_dask.py."""

from __future__ import annotations

import threading

import pytest

import mecanum
from conftest import SCENARIOS

TUNING = SCENARIOS / "deploy" / "tune-stsmc.toml"


class FailingClient:
    """A Dask client whose every task fails at once."""

    def nthreads(self):
        return {"w": 1}

    def submit(self, *args, **kwargs):
        raise RuntimeError("the cluster is gone")


def test_a_failing_tuning_cancels_no_other_threads_run(tmp_path):
    """Case 17: thread A's tuning, whose client raises, stops itself only;
    thread B's run and in-memory sweep, going on meanwhile, finish."""
    long = mecanum.load_scenario(SCENARIOS / "paper-disturbed.toml").with_overrides({"simulation.dt": 1e-3, "simulation.t_end": 300.0})
    started = threading.Event()
    results = {}

    def other_thread() -> None:
        started.set()
        try:
            results["run"] = mecanum.run(long, controller="fxafc-g")
        except Exception as e:  # noqa: BLE001 - the test looks at it
            results["run"] = e

    b = threading.Thread(target=other_thread)
    b.start()
    started.wait()
    for _ in range(3):
        with pytest.raises(RuntimeError, match="the cluster is gone"):
            mecanum.tune(TUNING, out=str(tmp_path / "failing"), max_evaluations=11, t_end=3.0, client=FailingClient(), force=True)
    still_running = b.is_alive()
    b.join(timeout=300)
    assert still_running, "the other run ended before the tuning failed: the test proves nothing"
    assert isinstance(results["run"], mecanum.Response), results["run"]
    # And a sweep in memory right after is whole.
    sweep = SCENARIOS / "sweep-disturbed-1khz.toml"
    text = sweep.read_text().replace("samples = 200", "samples = 2").replace('"simulation.t_end" = 30.0', '"simulation.t_end" = 2.0')
    text = text.replace('"simulation.detail_window" = [20.0, 20.5]', '"simulation.detail_window" = [1.0, 1.5]')
    text = text.replace('scenario = "paper-disturbed-1khz.toml"', f'scenario = "{SCENARIOS / "paper-disturbed-1khz.toml"}"')
    (tmp_path / "s.toml").write_text(text)
    rows = mecanum.sweep(tmp_path / "s.toml")["rows"]
    assert all("cancelled" not in (r.get("reason") or "") for r in rows), rows


def test_bad_arguments_name_themselves_and_their_range(tmp_path):
    """Case 27: no bare OverflowError; the argument and its range are named."""
    sweep = SCENARIOS / "sweep-disturbed-1khz.toml"
    for threads in [-1, 0, 2**64, 10**30]:
        with pytest.raises(ValueError, match=r"threads must be a whole number from 1 to 256"):
            mecanum.sweep(sweep, threads=threads)
    with pytest.raises(TypeError, match="threads must be a whole number"):
        mecanum.sweep(sweep, threads=1.5)
    for budget in [2**64, -3, 0]:
        with pytest.raises(ValueError, match="max_evaluations must be a whole number from 1"):
            mecanum.tune(TUNING, out=str(tmp_path / "t"), max_evaluations=budget)
    with pytest.raises(ValueError, match="threads must be a whole number"):
        mecanum.tune(TUNING, out=str(tmp_path / "t"), threads=-1)
    with pytest.raises(ValueError, match="chunk_size must be a whole number"):
        mecanum.tune(TUNING, out=str(tmp_path / "t"), chunk_size=2**70, client=FailingClient())
    with pytest.raises(ValueError, match="out must name the output directory"):
        mecanum.tune(TUNING, out="")
    with pytest.raises(ValueError, match="out must name the output directory"):
        mecanum.reproduce(out="  ")
    scenario = mecanum.load_scenario(SCENARIOS / "paper-nominal-1khz.toml")
    with pytest.raises(mecanum.ScenarioError, match=r"sensor\.seed.*outside the whole numbers"):
        scenario.with_overrides({"sensor.seed": 2**70})
    assert not (tmp_path / "t").exists()
