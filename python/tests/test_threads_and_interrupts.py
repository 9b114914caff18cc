"""The GIL is released during runs; Ctrl-C stops a long run."""

from __future__ import annotations

import _thread
import concurrent.futures
import threading
import time

import pytest

import mecanum
from conftest import SCENARIOS


def _scenario():
    return mecanum.load_scenario(SCENARIOS / "paper-disturbed.toml").with_overrides({"simulation.dt": 1e-3})


def _one_run(_: int = 0) -> float:
    sc = _scenario()
    start = time.perf_counter()
    mecanum.run(sc, controller="fxafc-g")
    return time.perf_counter() - start


def test_python_runs_while_a_simulation_runs():
    """The GIL is released: the main thread counts while a run goes on."""
    sc = _scenario()
    worker = threading.Thread(target=mecanum.run, args=(sc, "fxafc-g"))
    count = 0
    worker.start()
    while worker.is_alive():
        count += 1
    # Held, the GIL would let this loop run only at the run's 0.1 s checks.
    assert count > 100_000, count


def test_two_threads_run_two_simulations_in_parallel():
    sc = _scenario()
    mecanum.run(sc, controller="fxafc-g")  # warm up

    def two_threads() -> float:
        threads = [threading.Thread(target=mecanum.run, args=(sc, "fxafc-g")) for _ in range(2)]
        start = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return time.perf_counter() - start

    def two_processes(pool) -> float:
        start = time.perf_counter()
        list(pool.map(_one_run, range(2)))
        return time.perf_counter() - start

    # Best of five, threads and processes interleaved: the load of this
    # 2-core machine varies by tens of percent from one second to the next.
    single, threads, processes = [], [], []
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        list(pool.map(_one_run, range(2)))  # start the workers
        for _ in range(5):
            single.append(_one_run())
            threads.append(two_threads())
            processes.append(two_processes(pool))
    single, threads, processes = min(single), min(threads), min(processes)
    print(
        f"one run {single:.3f} s; two in two threads {threads:.3f} s ({threads / single:.2f}x); "
        f"two in two processes {processes:.3f} s ({processes / single:.2f}x)"
    )
    # The target is 1.6x. Two independent processes are this machine's own
    # limit (1.4-1.8x measured here); threads holding the GIL would take 2x.
    assert threads < 1.6 * single or threads < 1.25 * processes


def test_ctrl_c_interrupts_a_long_run_within_a_second():
    sc = mecanum.load_scenario(SCENARIOS / "paper-disturbed.toml")  # 100 s at 1e-4: several seconds
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        mecanum.run(sc, controller="fxafc-g")
    assert time.perf_counter() - start < 1.5


def test_ctrl_c_stops_reproduce_and_leaves_no_summary_of_unfinished_runs(tmp_path):
    out = tmp_path / "results"
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        mecanum.reproduce(out=str(out))  # dt = 1e-4: about 10 s
    assert time.perf_counter() - start < 2.0
    names = sorted(p.name for p in out.iterdir())
    assert not any(n.endswith(".tmp") for n in names), names
    assert "metrics.json" not in names and "claims.md" not in names, names
    assert any(n.endswith(".partial.csv") for n in names), names
    # Later runs are not cancelled.
    sc = _scenario().with_overrides({"simulation.t_end": 5.0, "simulation.steady_state_from": 4.0, "simulation.detail_window": [4.0, 4.5]})
    assert len(mecanum.run(sc, controller="stsmc")) == 501
