from os import PathLike
from typing import Any, Dict, List, Optional, Union

from ._mecanum import (
    CONTROLLERS as CONTROLLERS,
    METRICS as METRICS,
    WHEEL_COLORS as WHEEL_COLORS,
    Controller as Controller,
    Response as Response,
    RunFailed as RunFailed,
    Scenario as Scenario,
    ScenarioError as ScenarioError,
    SteadyStateWarning as SteadyStateWarning,
    __version__ as __version__,
    identify as identify,
    load_scenario as load_scenario,
    metrics_table as metrics_table,
    reproduce as reproduce,
    run as run,
    tune as tune,
)

def sweep(
    path: Union[str, PathLike[str]],
    threads: Optional[int] = None,
    client: Any = None,
    out: Union[str, PathLike[str], None] = None,
    chunk_size: Optional[int] = None,
    force: bool = False,
    progress: bool = True,
) -> Dict[str, List[Dict[str, Any]]]: ...
def plot(response: Response, path: Optional[str] = None, window: Optional[float] = 10.0) -> Any: ...
