"""A sweep on a Dask cluster: ``mecanum.sweep(path, client=client, out=...)``.

The driver (this process) opens the output directory as the CLI does (its
``manifest.json`` and ``journal.jsonl``), submits the runs the journal does not
hold as Dask tasks, a chunk of (sample, controller) runs each, and journals
each row as its task completes. Every worker runs the Rust core with the GIL
released and reads the sweep file at the same path (on a cluster: a shared
file system, or the same checkout on every machine); each task checks that
what it read has the fingerprint the driver read, and raises if a file was
edited in between, so no row of another sweep is journaled. When every run is
journaled, the CLI's ``sweep`` writes the result files from the journal.

So the rows equal ``mecanum sweep``'s bit for bit (a sample's draws depend on
its index only); a killed driver resumes from the journal, and the CLI's
``mecanum sweep FILE --out DIR`` can finish a directory this started, and the
other way round; a task whose worker dies is run again by Dask elsewhere, and
its rows are journaled once.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import Any, Dict, List, Optional

from . import _mecanum


def default_chunk_size(pending: int, threads: int) -> int:
    """Runs per task: about eight tasks per worker thread, at most 16 runs,
    so that the scheduler's cost per task (a few ms) stays well under 1 %
    of a task's (a run of the shipped sweep takes 50-150 ms) and a dead
    worker loses little."""
    return max(1, min(16, math.ceil(pending / max(1, 8 * threads))))


def sweep_on(
    client: Any,
    path: "os.PathLike[str] | str",
    out: "os.PathLike[str] | str" = "sweep",
    chunk_size: Optional[int] = None,
    force: bool = False,
    progress: bool = True,
) -> Dict[str, List[Dict[str, Any]]]:
    """Runs the sweep file at ``path`` on the Dask ``client``'s workers into
    ``out``; returns ``{"rows": [...], "summary": [...]}`` as the in-memory
    ``mecanum.sweep`` does."""
    from distributed import as_completed

    path = os.path.abspath(os.fspath(path))
    out = os.fspath(out)
    if not out.strip():
        raise ValueError(f"out must name the output directory, got {out!r}")
    if chunk_size is not None and (not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size={chunk_size!r}: give a whole number of runs >= 1")
    # A bad sweep file raises ScenarioError here, before any task is submitted.
    journal = _mecanum.SweepJournal(path, out, force)
    try:
        pending = [tuple(job) for job in journal.pending()]
        total = journal.total()
        threads = sum(client.nthreads().values()) or 1
        size = chunk_size or default_chunk_size(len(pending), threads)
        chunks = [pending[i : i + size] for i in range(0, len(pending), size)]
        # Every task checks that the files it reads are the ones read here.
        fingerprint = journal.fingerprint()
        futures = [client.submit(_mecanum.sweep_chunk, path, chunk, fingerprint, pure=False) for chunk in chunks]
        started = time.monotonic()
        for future in as_completed(futures):
            journal.record(future.result())
            if progress:
                done = journal.done()
                rate = (done - (total - len(pending))) / max(1e-9, time.monotonic() - started) * 60
                print(f"\rsweep: {done}/{total} runs, {rate:.0f} runs/min, {size} per task", end="", file=sys.stderr)
        if progress and futures:
            print(file=sys.stderr)
    finally:
        journal.close()
        # Dropped here, on its own thread, even when an error's traceback
        # keeps this frame alive (the journal is bound to one thread).
        del journal
    _mecanum.sweep_finish(path, out)
    return read_results(out)


def read_results(out: "os.PathLike[str] | str") -> Dict[str, List[Dict[str, Any]]]:
    """The rows (``runs.jsonl``) and the per-controller summary
    (``summary.json``) of a finished sweep directory."""
    import json

    with open(os.path.join(out, "runs.jsonl"), encoding="utf-8") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)["controllers"]
    return {"rows": rows, "summary": summary}


def tune_rows(
    client: Any,
    path: "os.PathLike[str] | str",
    values: List[float],
    samples: int,
    t_end: Optional[float],
    dt: Optional[float],
    chunk_size: Optional[int],
    fingerprint: Optional[str] = None,
) -> List[str]:
    """One candidate's rows of ``mecanum.tune(..., client=...)``: its samples
    in tasks of ``chunk_size`` (default 2) on the client's workers, gathered
    in sample order. Each task checks the tuning's ``fingerprint`` (the
    driver's) before it runs."""
    size = chunk_size or 2
    futures = [
        client.submit(_mecanum.tune_chunk, os.fspath(path), values, list(range(a, min(a + size, samples))), t_end, dt, fingerprint, pure=False)
        for a in range(0, samples, size)
    ]
    return [line for part in client.gather(futures) for line in part]
