"""mecanum: simulate and compare robust trajectory-tracking controllers for
four-Mecanum-wheel robots, from Python.

The core is the project's Rust code (the same simulator, controllers and
scenario files as the ``mecanum`` command-line tool), so a run gives the same
numbers as the CLI, bit for bit. Runs and sweeps release the GIL.

>>> import mecanum
>>> sc = mecanum.load_scenario("scenarios/paper-nominal.toml")     # doctest: +SKIP
>>> r = mecanum.run(sc.with_overrides({"simulation.dt": 1e-3}), controller="fxafc-g")  # doctest: +SKIP
>>> r.metrics["overall"]["ss_rmse"]                                # doctest: +SKIP
"""

# The typing names are imported under private names, so that `dir(mecanum)`
# lists the package's own names only.
from typing import Any as _Any
from typing import Dict as _Dict
from typing import List as _List
from typing import Optional as _Optional

from ._mecanum import (
    CONTROLLER_COLORS,
    CONTROLLERS,
    METRICS,
    WHEEL_COLORS,
    Controller,
    Response,
    RunFailed,
    Scenario,
    ScenarioError,
    SteadyStateWarning,
    __version__,
    identify,
    load_scenario,
    metrics_table,
    reproduce,
    run,
    tune,
)
from ._mecanum import sweep as _sweep_here

__all__ = [
    "CONTROLLER_COLORS",
    "CONTROLLERS",
    "METRICS",
    "WHEEL_COLORS",
    "Controller",
    "Response",
    "RunFailed",
    "Scenario",
    "ScenarioError",
    "SteadyStateWarning",
    "__version__",
    "identify",
    "load_scenario",
    "metrics_table",
    "plot",
    "reproduce",
    "run",
    "sweep",
    "tune",
]


def sweep(
    path: _Any,
    threads: "_Optional[int]" = None,
    client: _Any = None,
    out: _Any = None,
    chunk_size: "_Optional[int]" = None,
    force: bool = False,
    progress: bool = True,
) -> "_Dict[str, _List[_Dict[str, _Any]]]":
    """Runs the Monte Carlo sweep file at ``path`` and returns
    ``{"rows": [...], "summary": [...]}``: one dict per (sample, controller),
    as a line of the CLI's ``runs.jsonl``, and one per controller, as
    ``summary.json``'s. The rows equal ``mecanum sweep``'s bit for bit.

    Without ``client``, it runs here on ``threads`` threads (default: one per
    core) and writes nothing. With a ``dask.distributed.Client``, the runs go
    to its workers in tasks of ``chunk_size`` runs (default: about eight
    tasks per worker thread, at most 16 runs each) and the results to the
    directory ``out`` (default ``sweep``), the CLI's files: each row is
    journaled as it arrives, so a call interrupted or killed resumes on the
    same ``out`` (and the CLI's ``mecanum sweep FILE --out OUT`` resumes it
    too); a task whose worker dies is run again elsewhere and written once.
    ``force`` starts over in a directory that holds another sweep. Every
    worker must read ``path`` (and its base scenario) at the same absolute
    path: on a cluster, a shared file system.
    """
    if client is None:
        if out is not None or chunk_size is not None or force:
            raise ValueError(
                "out, chunk_size and force go with client=...: without a Dask client the sweep runs "
                "in memory here (`mecanum sweep FILE --out DIR` writes a directory)"
            )
        return _sweep_here(path, threads)
    if threads is not None:
        raise ValueError("threads is for a sweep here; on a Dask cluster the workers' threads run it")
    from ._distributed import sweep_on

    return sweep_on(client, path, out="sweep" if out is None else out, chunk_size=chunk_size, force=force, progress=progress)


def plot(response: Response, path: "_Optional[str]" = None, window: "_Optional[float]" = 10.0) -> _Any:
    """Plots a response with matplotlib (the ``plot`` extra): the tracking
    errors with the funnel (and the prescribed one, if it was widened), and
    the wheel torques with the limit. ``window`` limits the time axis to the
    first seconds (None: the whole run). Saves to ``path`` if given; returns
    the figure."""
    from ._plot import plot_response

    return plot_response(response, path=path, window=window)

