"""A sweep on a Dask cluster (``mecanum.sweep(path, client=...)``): a
LocalCluster of two worker processes gives the CLI's rows and files bit for
bit; a worker killed mid-sweep loses and duplicates nothing; a killed driver
resumes, and the CLI finishes a directory the driver started; a bad sweep
file raises ScenarioError before any task is submitted."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest

from conftest import SCENARIOS

distributed = pytest.importorskip("distributed")

import mecanum  # noqa: E402


def small_sweep(tmp: pathlib.Path, samples: int, t_end: float = 4.0) -> pathlib.Path:
    """The shipped 1 kHz sweep with fewer, shorter samples, written to ``tmp``."""
    text = (SCENARIOS / "sweep-disturbed-1khz.toml").read_text()
    base = SCENARIOS / "paper-disturbed-1khz.toml"
    text = text.replace('scenario = "paper-disturbed-1khz.toml"', f"scenario = {json.dumps(str(base))}")
    text = text.replace("samples = 200", f"samples = {samples}")
    text = text.replace('"simulation.t_end" = 30.0', f'"simulation.t_end" = {t_end}')
    text = text.replace('"simulation.detail_window" = [20.0, 20.5]', f'"simulation.detail_window" = [{t_end - 1}, {t_end - 0.5}]')
    assert f"samples = {samples}" in text and f"= {t_end}" in text
    path = tmp / "sweep.toml"
    path.write_text(text)
    return path


def cli_sweep(cli, path: pathlib.Path, out: pathlib.Path) -> None:
    subprocess.run([str(cli), "sweep", str(path), "--out", str(out)], check=True, capture_output=True)


RESULT_FILES = ["runs.jsonl", "runs.csv", "summary.json", "summary.md"]


def assert_same_results(a: pathlib.Path, b: pathlib.Path) -> None:
    for name in RESULT_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    for figure in ["sweep-ecdf.png", "sweep-parameters.png"]:
        assert (b / figure).stat().st_size > 0, figure


def journal_keys(out: pathlib.Path) -> list:
    lines = (out / "journal.jsonl").read_text().splitlines()
    return [(json.loads(line)["sample"], json.loads(line)["controller"]) for line in lines]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_a_two_worker_cluster_gives_the_clis_rows_and_files(client, cli, tmp_path):
    path = small_sweep(tmp_path, samples=6)
    cli_sweep(cli, path, tmp_path / "cli")
    result = mecanum.sweep(path, client=client, out=tmp_path / "dask", chunk_size=2, progress=False)
    assert_same_results(tmp_path / "cli", tmp_path / "dask")
    rows = [json.loads(line) for line in (tmp_path / "cli" / "runs.jsonl").read_text().splitlines()]
    assert result["rows"] == rows and len(rows) == 18
    assert [s["controller"] for s in result["summary"]] == ["fxafc-g", "fxafc", "stsmc"]
    # The same rows as the in-memory sweep here.
    assert mecanum.sweep(path)["rows"] == rows


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(client, cli, tmp_path):
    path = small_sweep(tmp_path, samples=16, t_end=20.0)
    cli_sweep(cli, path, tmp_path / "cli")
    out = tmp_path / "dask"
    done = {}
    thread = threading.Thread(
        target=lambda: done.setdefault("result", mecanum.sweep(path, client=client, out=out, chunk_size=2, progress=False))
    )
    thread.start()
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 6):
        time.sleep(0.05)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    os.kill(victim, signal.SIGKILL)
    at_kill = len(journal.read_text().splitlines())
    assert 6 <= at_kill < 40, f"the worker died mid-sweep ({at_kill} of 48 runs journaled)"
    thread.join(timeout=300)
    assert not thread.is_alive() and "result" in done
    keys = journal_keys(out)
    assert len(keys) == len(set(keys)) == 48, "every run journaled once"
    assert_same_results(tmp_path / "cli", out)
    client.wait_for_workers(2, timeout=60)
    assert victim not in client.run(os.getpid).values(), "the killed worker was replaced"


def test_a_killed_driver_resumes_and_the_cli_finishes_its_directory(client, cli, tmp_path):
    path = small_sweep(tmp_path, samples=12, t_end=6.0)
    cli_sweep(cli, path, tmp_path / "cli")
    driver = (
        "import sys, distributed, mecanum\n"
        "client = distributed.Client(sys.argv[1])\n"
        "mecanum.sweep(sys.argv[2], client=client, out=sys.argv[3], chunk_size=1, progress=False)\n"
    )
    for out, finish in [(tmp_path / "python", "python"), (tmp_path / "by-cli", "cli")]:
        p = subprocess.Popen([sys.executable, "-c", driver, client.scheduler.address, str(path), str(out)])
        journal = out / "journal.jsonl"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 5):
            time.sleep(0.02)
        p.kill()
        p.wait()
        written = len(journal.read_text().splitlines())
        assert 5 <= written < 36, written
        assert not (out / "runs.jsonl").exists()
        if finish == "python":
            mecanum.sweep(path, client=client, out=out, progress=False)
        else:
            cli_sweep(cli, path, out)
        keys = journal_keys(out)
        assert len(keys) == len(set(keys)) == 36
        assert_same_results(tmp_path / "cli", out)


def test_python_resumes_a_directory_the_cli_started(client, cli, tmp_path):
    path = small_sweep(tmp_path, samples=4)
    cli_sweep(cli, path, tmp_path / "cli")
    out = tmp_path / "started"
    stopped = subprocess.run([str(cli), "sweep", str(path), "--out", str(out), "--stop-after", "5"], capture_output=True)
    assert stopped.returncode == 1 and len(journal_keys(out)) == 5
    mecanum.sweep(path, client=client, out=out, progress=False)
    assert_same_results(tmp_path / "cli", out)


class NoTasks:
    """A client that fails the test if anything is submitted."""

    def nthreads(self):
        return {"w": 1}

    def submit(self, *args, **kwargs):
        raise AssertionError("a task was submitted")


def test_a_bad_sweep_file_raises_before_any_task(tmp_path):
    path = small_sweep(tmp_path, samples=3)
    path.write_text(path.read_text().replace('key = "mismatch.mass"', 'key = "mismatch.mas"'))
    with pytest.raises(mecanum.ScenarioError, match="mismatch.mas"):
        mecanum.sweep(path, client=NoTasks(), out=tmp_path / "out")
    assert not (tmp_path / "out" / "journal.jsonl").exists()
    with pytest.raises(ValueError, match="chunk_size"):
        mecanum.sweep(small_sweep(tmp_path, samples=3), client=NoTasks(), out=tmp_path / "o2", chunk_size=0)
    with pytest.raises(ValueError, match="client"):
        mecanum.sweep(path, out=tmp_path / "o3")


def test_a_tuning_on_the_cluster_equals_the_local_one_and_resumes(client, tmp_path):
    tuning = SCENARIOS / "deploy" / "tune-stsmc.toml"
    local = mecanum.tune(tuning, out=str(tmp_path / "local"), max_evaluations=15, t_end=3.0)
    remote = mecanum.tune(tuning, out=str(tmp_path / "dask"), max_evaluations=15, t_end=3.0, client=client)
    assert remote["evaluations"] == local["evaluations"]
    assert remote["best"] == local["best"]
    for name in ["best.toml", "tune.md"]:
        assert (tmp_path / "local" / name).read_text() == (tmp_path / "dask" / name).read_text(), name
    # A larger budget on the same directory goes on from its journal, as the local one does.
    more = mecanum.tune(tuning, out=str(tmp_path / "dask"), max_evaluations=25, t_end=3.0, client=client)
    whole = mecanum.tune(tuning, out=str(tmp_path / "whole"), max_evaluations=25, t_end=3.0)
    assert more["evaluations"] == whole["evaluations"]
    # A client that fails raises its error, and journals nothing for it.
    class Failing(NoTasks):
        def submit(self, *args, **kwargs):
            raise RuntimeError("the cluster is gone")

    with pytest.raises(RuntimeError, match="the cluster is gone"):
        mecanum.tune(tuning, out=str(tmp_path / "failing"), max_evaluations=11, t_end=3.0, client=Failing())
    assert (tmp_path / "failing" / "tune-journal.jsonl").read_text() == ""


def test_a_sweep_file_edited_mid_sweep_stops_it_and_journals_no_row_of_another(client, cli, tmp_path):
    """Issue 34, case 16: a worker runs only the sweep the driver read; an
    edit in between raises, no row of the other sweep is journaled, and the
    restored file resumes to the CLI's results."""
    path = small_sweep(tmp_path, samples=16, t_end=10.0)
    cli_sweep(cli, path, tmp_path / "cli")
    expected = {
        (row["sample"], row["controller"]): row
        for row in (json.loads(line) for line in (tmp_path / "cli" / "runs.jsonl").read_text().splitlines())
    }
    original = path.read_text()
    out = tmp_path / "dask"
    raised = {}

    def run() -> None:
        try:
            mecanum.sweep(path, client=client, out=out, chunk_size=1, progress=False)
        except Exception as e:  # noqa: BLE001 - the test looks at it
            raised["error"] = e

    thread = threading.Thread(target=run)
    thread.start()
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 3):
        time.sleep(0.02)
    # Another sweep: the masses drawn from another range.
    path.write_text(original.replace("low = 0.7\nhigh = 1.3", "low = 1.7\nhigh = 2.3", 1))
    assert path.read_text() != original
    thread.join(timeout=300)
    path.write_text(original)
    assert not thread.is_alive()
    assert "changed since the driver read it" in str(raised.get("error")), raised
    lines = journal.read_text().splitlines()
    assert len(lines) < 48, "the sweep went on after the edit"
    for line in lines:
        row = json.loads(line)
        row.pop("check", None)  # the journal line's checksum
        assert row == expected[(row["sample"], row["controller"])], "a row of another sweep was journaled"
    mecanum.sweep(path, client=client, out=out, progress=False)
    assert_same_results(tmp_path / "cli", out)


def test_a_task_refuses_inputs_other_than_the_drivers(tmp_path):
    """Case 16 at the task: a fingerprint other than the file's raises."""
    path = small_sweep(tmp_path, samples=3)
    with pytest.raises(RuntimeError, match="changed since the driver read it"):
        mecanum._mecanum.sweep_chunk(str(path), [(0, "stsmc")], "0000000000000000")
    tuning = SCENARIOS / "deploy" / "tune-stsmc.toml"
    with pytest.raises(RuntimeError, match="changed since the driver read it"):
        mecanum._mecanum.tune_chunk(str(tuning), [1.0] * 6, [0], 2.0, None, "0000000000000000")
