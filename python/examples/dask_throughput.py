"""How fast a sweep runs on a Dask LocalCluster against the CLI on the same
cores: the shipped 1 kHz sweep (30 s runs at dt = 1e-3, three controllers)
with fewer samples, ``mecanum sweep --threads N`` against
``mecanum.sweep(..., client=...)`` on N single-threaded worker processes, for
several chunk sizes (runs per task). Each is timed ``--repeat`` times,
alternating, and the fastest counts (a shared machine's runs vary by 20 %).
Prints runs per minute and the ratio.

    python python/examples/dask_throughput.py --samples 100 --workers 2 --repeat 3
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time

import distributed

import mecanum

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--samples", type=int, default=40)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--chunks", default="1,4,default,16", help="chunk sizes to measure, comma-separated")
    p.add_argument("--repeat", type=int, default=3, help="timings of each, the fastest counts")
    p.add_argument("--cli", default=os.environ.get("MECANUM_BIN", str(ROOT / "target" / "release" / "mecanum")))
    args = p.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="mecanum-dask-"))
    text = (ROOT / "scenarios" / "sweep-disturbed-1khz.toml").read_text()
    base = ROOT / "scenarios" / "paper-disturbed-1khz.toml"
    text = text.replace('scenario = "paper-disturbed-1khz.toml"', f"scenario = {json.dumps(str(base))}")
    text = text.replace("samples = 200", f"samples = {args.samples}")
    sweep = tmp / "sweep.toml"
    sweep.write_text(text)
    runs = args.samples * 3

    chunks = args.chunks.split(",")
    best = {name: 0.0 for name in ["cli", *chunks]}
    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
    with distributed.Client(cluster) as client:
        # Each worker imports the package once before the timing.
        client.run(lambda: __import__("mecanum"))
        for n in range(args.repeat):
            out = tmp / f"cli-{n}"
            started = time.perf_counter()
            subprocess.run([args.cli, "sweep", str(sweep), "--threads", str(args.workers), "--out", str(out)], check=True, capture_output=True)
            best["cli"] = max(best["cli"], runs / (time.perf_counter() - started) * 60)
            for chunk in chunks:
                size = None if chunk == "default" else int(chunk)
                out = tmp / f"dask-{chunk}-{n}"
                started = time.perf_counter()
                mecanum.sweep(sweep, client=client, out=out, chunk_size=size, progress=False)
                best[chunk] = max(best[chunk], runs / (time.perf_counter() - started) * 60)
                same = (out / "runs.jsonl").read_bytes() == (tmp / "cli-0" / "runs.jsonl").read_bytes()
                assert same, f"chunk {chunk}: rows differ from the CLI's"
    cluster.close()
    print(f"CLI, {args.workers} threads: {best['cli']:.0f} runs/min ({runs} runs; the fastest of {args.repeat}; the time includes the figures)")
    for chunk in chunks:
        shown = chunk if chunk != "default" else f"default ({mecanum._distributed.default_chunk_size(runs, args.workers)})"
        print(f"Dask, {args.workers} workers, chunk {shown}: {best[chunk]:.0f} runs/min, {best[chunk] / best['cli']:.2f}x the CLI; rows equal the CLI's")


if __name__ == "__main__":
    main()
