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

from typing import Any, Dict, Optional

from ._mecanum import (
    CONTROLLERS,
    Controller,
    Response,
    RunFailed,
    Scenario,
    ScenarioError,
    __version__,
    load_scenario,
    reproduce,
    run,
    sweep,
)

__all__ = [
    "CONTROLLERS",
    "Controller",
    "Response",
    "RunFailed",
    "Scenario",
    "ScenarioError",
    "__version__",
    "load_scenario",
    "plot",
    "reproduce",
    "run",
    "sweep",
]


def plot(response: Response, path: Optional[str] = None, window: Optional[float] = 10.0) -> Any:
    """Plots a response with matplotlib (the ``plot`` extra): the tracking
    errors with the funnel (and the prescribed one, if it was widened), and
    the wheel torques with the limit. ``window`` limits the time axis to the
    first seconds (None: the whole run). Saves to ``path`` if given; returns
    the figure."""
    from ._plot import plot_response

    return plot_response(response, path=path, window=window)


def _metrics_table(responses: "list[Response]") -> str:
    """A Markdown table of the main metrics of several responses."""
    lines = [
        "| scenario | controller | ss_rmse | settle (s) | max abs tau_cmd (N m) | TV rate (N m/s) |",
        "|---|---|---|---|---|---|",
    ]
    for r in responses:
        m: Dict[str, Any] = r.metrics
        settle = m["overall"]["settle_time"]
        lines.append(
            "| {} | {} | {:.3e} | {} | {:.1f} | {:.3f} |".format(
                r.scenario,
                r.controller,
                m["overall"]["ss_rmse"],
                "never" if settle is None else "{:.3f}".format(settle),
                m["torque"]["max_abs_tau_cmd"],
                m["torque"]["chattering_tv_rate"],
            )
        )
    return "\n".join(lines)


metrics_table = _metrics_table
__all__.append("metrics_table")
