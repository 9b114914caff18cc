"""Applies ARCHITECTURE.md's two recipes to a scratch copy of the project:
a throw-away controller (`pd`, the template pd.rs beside this file) and a
throw-away metric (`peak_wheel_speed`), by inserting text at anchors. An
anchor that is no longer there means the recipe drifted from the code: the
script says which and fails.

    python3 apply.py ROOT controller|scenario-table|metric
"""

import pathlib
import shutil
import sys

HERE = pathlib.Path(__file__).resolve().parent


def insert(path: pathlib.Path, anchor: str, text: str, after: bool = True) -> None:
    source = path.read_text()
    if source.count(anchor) != 1:
        sys.exit(f"recipe drifted: {path} has {source.count(anchor)} copies of the anchor {anchor!r}")
    at = source.index(anchor) + (len(anchor) if after else 0)
    path.write_text(source[:at] + text + source[at:])


def controller(root: pathlib.Path) -> None:
    """Step 1: the core file. Step 2: the registry line (and its module)."""
    core = root / "crates/mecanum-control/src"
    shutil.copy(HERE / "pd.rs", core / "pd.rs")
    lib = core / "lib.rs"
    insert(lib, "pub mod params;\n", "pub mod pd;\n")
    insert(lib, "            FxafcGs = \"fxafc-gs\": $crate::FxafcGs,\n",
           "            /// PD: a computed-torque PD law (the recipe's template).\n"
           "            Pd = \"pd\": $crate::pd::Pd,\n")


def scenario_table(root: pathlib.Path) -> None:
    """Step 3: the controller's table in the scenario of the fixtures."""
    path = root / "scenarios/beyond/wheel-space-disturbed.toml"
    path.write_text(path.read_text() + "\n[controllers.pd]\nk_p = 25.0\nk_d = 10.0\n")


def metric(root: pathlib.Path) -> None:
    """A metric: its definition and computation, and its column entry."""
    metrics = root / "crates/mecanum-sim/src/simulation/metrics.rs"
    insert(metrics, "pub struct TorqueMetrics {\n",
           "    /// Largest wheel speed `max |w_i|`, rad/s.\n"
           "    #[serde(default)]\n"
           "    pub peak_wheel_speed: f64,\n")
    insert(metrics, "pub struct MetricsAccumulator {\n", "    peak_wheel_speed: f64,\n")
    insert(metrics, "        MetricsAccumulator {\n", "            peak_wheel_speed: 0.0,\n")
    insert(metrics, "    pub fn push(&mut self, step: &StepSample<'_>) {\n",
           "        for w in step.wheel_speeds() {\n"
           "            self.peak_wheel_speed = self.peak_wheel_speed.max(w.abs());\n"
           "        }\n")
    insert(metrics, "            torque: TorqueMetrics {\n",
           "                peak_wheel_speed: self.peak_wheel_speed,\n")
    columns = root / "crates/mecanum-sim/src/simulation/metric_columns.rs"
    insert(columns, "        |s| s.stopped_at;\n",
           "    /// Largest wheel speed.\n"
           "    PeakWheelSpeed = \"peak_wheel_speed\", \"peak wheel speed\", Unit::AngularSpeed, Style::Fixed(2),\n"
           "        headline: false, steady: false, summary: Summary::None,\n"
           "        |s| Some(s.metrics.torque.peak_wheel_speed);\n")


if __name__ == "__main__":
    root = pathlib.Path(sys.argv[1])
    {"controller": controller, "scenario-table": scenario_table, "metric": metric}[sys.argv[2]](root)
