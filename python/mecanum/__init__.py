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

from __future__ import annotations

from typing import Any, Optional

from ._mecanum import (
    CONTROLLER_COLORS,
    CONTROLLERS,
    METRICS,
    Controller,
    Response,
    RunFailed,
    Scenario,
    ScenarioError,
    __version__,
    load_scenario,
    metrics_table,
    reproduce,
    run,
    sweep,
    tune,
)

__all__ = [
    "CONTROLLER_COLORS",
    "CONTROLLERS",
    "METRICS",
    "Controller",
    "Response",
    "RunFailed",
    "Scenario",
    "ScenarioError",
    "__version__",
    "load_scenario",
    "metrics_table",
    "plot",
    "reproduce",
    "run",
    "sweep",
    "tune",
]


def plot(response: Response, path: Optional[str] = None, window: Optional[float] = 10.0) -> Any:
    """Plots a response with matplotlib (the ``plot`` extra): the tracking
    errors with the funnel (and the prescribed one, if it was widened), and
    the wheel torques with the limit. ``window`` limits the time axis to the
    first seconds (None: the whole run). Saves to ``path`` if given; returns
    the figure."""
    from ._plot import plot_response

    return plot_response(response, path=path, window=window)

