"""Shared fixtures: the repository root, the shipped scenarios and the CLI binary."""

from __future__ import annotations

import os
import pathlib
import signal

import pytest


def pytest_configure(config):
    """Python's Ctrl-C handler, where the test command inherited SIGINT ignored
    (a shell without job control starts background commands so): Python then
    installs none, and `_thread.interrupt_main()`, which the Ctrl-C tests
    use, does nothing."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def nominal_fast():
    """Scenario A at dt = 1e-3 over 30 s (10 s of steady state)."""
    import mecanum

    return mecanum.load_scenario(SCENARIOS / "paper-nominal.toml").with_overrides(
        {
            "simulation.dt": 1e-3,
            "simulation.t_end": 30.0,
            "simulation.detail_window": [20.0, 20.5],
        }
    )


@pytest.fixture
def cli() -> pathlib.Path:
    """The `mecanum` binary of this checkout (built by `cargo build --release`)."""
    path = pathlib.Path(os.environ.get("MECANUM_BIN", ROOT / "target" / "release" / "mecanum"))
    if not path.exists():
        pytest.fail(f"the CLI binary {path} is missing: run `cargo build --release` first (or set MECANUM_BIN)")
    return path
