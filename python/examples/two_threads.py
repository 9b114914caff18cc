"""How well two Python threads each running ``mecanum.run`` share the
machine, against two processes doing the same: scenario B (the paper's
disturbed scenario), FXAFC-G, ``--t-end`` seconds at dt = 1e-3. Each is timed
``--repeat`` times, alternating, and the fastest counts (a shared machine's
runs vary by tens of percent). Prints the times and the ratios to one run;
the runs release the GIL, so two threads should cost what two processes do.

    python python/examples/two_threads.py --t-end 300 --repeat 3
"""

from __future__ import annotations

import argparse
import concurrent.futures
import pathlib
import threading
import time

import mecanum

ROOT = pathlib.Path(__file__).resolve().parents[2]


def scenario(t_end: float) -> mecanum.Scenario:
    return mecanum.load_scenario(ROOT / "scenarios" / "paper-disturbed.toml").with_overrides(
        {"simulation.dt": 1e-3, "simulation.t_end": t_end}
    )


def one_run(t_end: float) -> float:
    sc = scenario(t_end)
    started = time.perf_counter()
    mecanum.run(sc, controller="fxafc-g")
    return time.perf_counter() - started


def two_threads(t_end: float) -> float:
    sc = scenario(t_end)
    threads = [threading.Thread(target=mecanum.run, args=(sc, "fxafc-g")) for _ in range(2)]
    started = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - started


def two_processes(pool: concurrent.futures.ProcessPoolExecutor, t_end: float) -> float:
    started = time.perf_counter()
    list(pool.map(one_run, [t_end, t_end]))
    return time.perf_counter() - started


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--t-end", type=float, default=300.0, help="simulated seconds of each run")
    p.add_argument("--repeat", type=int, default=3, help="timings of each, the fastest counts")
    args = p.parse_args()
    single, threads, processes = [], [], []
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        list(pool.map(one_run, [1.0, 1.0]))  # start the workers
        one_run(1.0)
        for _ in range(args.repeat):
            single.append(one_run(args.t_end))
            threads.append(two_threads(args.t_end))
            processes.append(two_processes(pool, args.t_end))
    one, t, pr = min(single), min(threads), min(processes)
    print(f"scenario B, FXAFC-G, {args.t_end:g} s at dt = 1e-3, fastest of {args.repeat}:")
    print(f"  one run                {one:.3f} s")
    print(f"  two in two threads     {t:.3f} s  ({t / one:.2f}x one run)")
    print(f"  two in two processes   {pr:.3f} s  ({pr / one:.2f}x one run)")
    print(f"  threads / processes    {t / pr:.2f}")


if __name__ == "__main__":
    main()
