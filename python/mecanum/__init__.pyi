from typing import Any, Optional

from ._mecanum import (
    CONTROLLERS as CONTROLLERS,
    METRICS as METRICS,
    Controller as Controller,
    Response as Response,
    RunFailed as RunFailed,
    Scenario as Scenario,
    ScenarioError as ScenarioError,
    __version__ as __version__,
    load_scenario as load_scenario,
    metrics_table as metrics_table,
    reproduce as reproduce,
    run as run,
    sweep as sweep,
    tune as tune,
)

def plot(response: Response, path: Optional[str] = None, window: Optional[float] = 10.0) -> Any: ...
