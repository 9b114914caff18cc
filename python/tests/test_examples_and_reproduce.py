"""The example, the Python blocks of the README and the guide, `Response.plot` and `reproduce`."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import mecanum
from conftest import ROOT, SCENARIOS


def test_the_example_prints_the_table_and_saves_its_figure(tmp_path):
    figure = tmp_path / "compare.png"
    done = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "compare_controllers.py"), "--out", str(figure)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("| nominal |") == 3 and done.stdout.count("| disturbed |") == 3
    assert figure.stat().st_size > 20_000
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_python_block_of_the_readme_and_the_guide_runs_as_written(tmp_path, monkeypatch):
    # From a scratch directory where `scenarios/` is the repository's, so
    # whatever a block writes stays out of the repository.
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    monkeypatch.chdir(tmp_path)
    ran = []
    for document in ["README.md", "docs/guide.md"]:
        text = (ROOT / document).read_text()
        for block in re.findall(r"```python\n(.*?)```", text, re.S):
            assert len(block.strip().splitlines()) <= 14, f"{document}: a quickstart block stays short"
            namespace: dict = {}
            exec(compile(block, document, "exec"), namespace)
            ran.append((document, namespace))
    assert [d for d, _ in ran] == ["README.md", "docs/guide.md", "docs/guide.md"], [d for d, _ in ran]
    readme, dask_sweep, guide = ran[0][1], ran[1][1], ran[2][1]
    assert isinstance(readme["fxafc_g"], mecanum.Response) and (tmp_path / "fxafc-g.png").stat().st_size > 10_000
    assert isinstance(guide["r"], mecanum.Response)
    # The shipped sweep on a LocalCluster: 200 samples x 3 controllers, the CLI's files.
    assert len(dask_sweep["result"]["rows"]) == 600 and (tmp_path / "dask-sweep" / "sweep-ecdf.png").exists()


def test_a_response_plots_with_matplotlib(tmp_path):
    sc = mecanum.load_scenario(SCENARIOS / "beyond" / "rigid-body-nominal.toml").with_overrides(
        {"simulation.dt": 1e-3, "simulation.t_end": 10.0, "simulation.steady_state_from": 8.0, "simulation.detail_window": [8.0, 8.5]}
    )
    r = mecanum.run(sc, controller="fxafc-gs")
    path = tmp_path / "run.png"
    fig = r.plot(path)
    assert path.stat().st_size > 20_000
    labels = [line.get_label() for line in fig.axes[1].get_lines()]
    assert "its own funnel rho" in labels, labels
    # The module-level function is the same figure, over the whole run.
    whole = mecanum.plot(r, path=tmp_path / "whole.png", window=None)
    assert whole.axes[3].get_xlim()[1] >= 9.9


def test_reproduce_writes_the_cli_files(tmp_path):
    out = tmp_path / "results"
    assert mecanum.reproduce(out=str(out), dt=1e-3) == str(out)
    runs = json.loads((out / "metrics.json").read_text())["runs"]
    assert len(runs) == 6
    assert (out / "claims.md").exists() and (out / "fig5-errors.png").exists()
    # A second call into the same directory is refused, as by the CLI.
    try:
        mecanum.reproduce(out=str(out), dt=1e-3)
    except mecanum.ScenarioError as e:
        assert "not empty" in str(e)
    else:
        raise AssertionError("reproduce into a non-empty directory must be refused")
