"""The FMI units (`mecanum fmu`), checked by FMPy, a tool we did not write:
its validator finds no problem, `simulate_fmu` runs each unit, the
controller and plant units coupled by `crates/mecanum-fmi/examples/coupled.py`
give `mecanum run`'s trace bit for bit, and bad input through FMI is an
`fmi2Error` with a message through the logger, never a crash."""

from __future__ import annotations

import csv
import subprocess
import sys
from ctypes import byref

import numpy as np
import pytest

from conftest import ROOT

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

EXAMPLES = ROOT / "crates" / "mecanum-ffi" / "examples" / "c"
SCENARIO = EXAMPLES / "scenario-a-1khz.toml"
COUPLED = ROOT / "crates" / "mecanum-fmi" / "examples" / "coupled.py"
T_END = "3"


def write_fmu(cli, tmp_path, scenario, *unit) -> str:
    out = tmp_path / f"{scenario.stem}-{'-'.join(u.lstrip('-') for u in unit)}.fmu"
    done = subprocess.run(
        [str(cli), "fmu", str(scenario), *unit, "--t-end", T_END, "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return str(out)


def test_fmpy_validates_and_simulates_both_units(tmp_path, cli):
    controller = write_fmu(cli, tmp_path, SCENARIO, "--controller", "fxafc-g")
    plant = write_fmu(cli, tmp_path, SCENARIO, "--plant")
    for path in (controller, plant):
        assert validate_fmu(path) == [], path
        assert (tmp_path / path).stat().st_size < 5e6
    description = read_model_description(controller)
    names = {v.name: v for v in description.modelVariables}
    assert names["torque[1]"].causality == "output"
    assert names["pose.x"].causality == "input"
    assert names["gains.a_position[1]"].causality == "parameter"
    assert float(names["gains.a_position[1]"].start) == 2.0
    # The controller alone, its inputs at their start values (the initial pose).
    result = simulate_fmu(controller, stop_time=0.5, output_interval=1e-3)
    torques = np.array([result[f"torque[{i}]"] for i in range(1, 5)])
    assert torques.shape[1] == 501 and np.isfinite(torques).all() and np.abs(torques).max() > 0
    # The plant alone, pushed by a constant torque on every wheel.
    push = np.array([(0.0, 1.0, 1.0, 1.0, 1.0)], dtype=[("time", "f8")] + [(f"torque[{i}]", "f8") for i in range(1, 5)])
    result = simulate_fmu(plant, stop_time=0.5, output_interval=1e-3, input=push)
    assert result["velocity.x"][-1] != 0.0 or result["velocity.y"][-1] != 0.0
    assert np.isfinite(result["pose.x"]).all()


@pytest.mark.parametrize(
    "scenario,controller",
    [
        (SCENARIO, "fxafc-g"),
        (SCENARIO, "stsmc"),
        (EXAMPLES / "scenario-a-1khz-f32.toml", "fxafc-g"),
        # A noisy sensor at 1 kHz over a plant stepped at 1e-4 s.
        (ROOT / "scenarios" / "deploy" / "disturbed-1khz.toml", "fxafc-g"),
    ],
)
def test_coupled_units_equal_mecanum_run_bit_for_bit(tmp_path, cli, scenario, controller):
    c = write_fmu(cli, tmp_path, scenario, "--controller", controller)
    p = write_fmu(cli, tmp_path, scenario, "--plant")
    trace = tmp_path / "coupled.csv"
    done = subprocess.run([sys.executable, str(COUPLED), c, p, str(trace)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    run = tmp_path / "run"
    done = subprocess.run(
        [str(cli), "run", str(scenario), "--controller", controller, "--t-end", T_END, "--out", str(run)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    coupled = {float(r["t"]): r for r in csv.DictReader(open(trace))}
    columns = [k for k in next(iter(coupled.values())) if k != "t"]
    assert len(columns) == 33
    if controller == "stsmc":
        # STSMC has no funnel of its own: the unit's funnel outputs are 0,
        # where `mecanum run` scores it by the scenario's funnel.
        columns = [k for k in columns if not k.startswith(("eta", "rho"))]
    if "f32" in scenario.name or "deploy" in str(scenario):
        # The unit's error output is the error the controller sees (in f32,
        # or from the noisy measurement); `mecanum run`'s is the true one.
        columns = [k for k in columns if k not in ("e1", "e2", "e3")]
    (simulated,) = run.glob("*.csv")
    compared = 0
    for row in csv.DictReader(open(simulated)):
        mine = coupled[float(row["t"])]
        for k in columns:
            assert float(mine[k]) == float(row[k]), f"{controller} at t = {row['t']}: {k} {mine[k]} != {row[k]}"
        compared += 1
    assert compared == 301, compared


class Logged:
    """An FMU instance with a logger that keeps its messages."""

    def __init__(self, path, guid=None):
        self.messages: list[str] = []
        description = read_model_description(path)
        self.references = {v.name: v.valueReference for v in description.modelVariables}
        self.unit = FMU2Slave(
            guid=guid or description.guid,
            unzipDirectory=extract(path),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="checked",
        )
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(self.callbacks))

    def _log(self, environment, name, status, category, message):
        self.messages.append(message.decode())

    def start(self):
        self.unit.instantiate(callbacks=self.callbacks)
        self.unit.setupExperiment(startTime=0.0)
        self.unit.enterInitializationMode()


def test_bad_input_through_fmi_is_an_error_with_a_message(tmp_path, cli):
    controller = write_fmu(cli, tmp_path, SCENARIO, "--controller", "fxafc-g")
    # A gain the controller refuses: ExitInitializationMode fails, and says which.
    unit = Logged(controller)
    unit.start()
    unit.unit.setReal([unit.references["gains.a_position[1]"]], [-1.0])
    with pytest.raises(FMICallException):
        unit.unit.exitInitializationMode()
    assert any("a_position" in m for m in unit.messages), unit.messages
    unit.unit.freeInstance()
    # A parameter that is not a number.
    unit = Logged(controller)
    unit.start()
    with pytest.raises(FMICallException):
        unit.unit.setReal([unit.references["gains.a_position[2]"]], [float("nan")])
    assert any("not a finite number" in m for m in unit.messages), unit.messages
    # A value reference no variable has.
    with pytest.raises(FMICallException):
        unit.unit.getReal([123456])
    assert any("123456" in m for m in unit.messages)
    unit.unit.freeInstance()
    # Another unit's GUID: no instance, and the reason in the log.
    unit = Logged(controller, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        unit.unit.instantiate(callbacks=unit.callbacks)
    assert any("GUID" in m for m in unit.messages), unit.messages
    # The plant stepped by what is not a whole number of its steps.
    plant = write_fmu(cli, tmp_path, SCENARIO, "--plant")
    unit = Logged(plant)
    unit.start()
    unit.unit.exitInitializationMode()
    with pytest.raises(FMICallException):
        unit.unit.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.5e-3)
    assert any("whole number" in m for m in unit.messages), unit.messages
    unit.unit.terminate()
    unit.unit.freeInstance()


def test_fmu_refuses_what_it_cannot_carry(tmp_path, cli):
    done = subprocess.run(
        [str(cli), "fmu", str(SCENARIO), "--controller", "fxafc-gs", "--out", str(tmp_path / "x.fmu")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "not in the scenario's [controllers]" in done.stderr, done.stderr
    done = subprocess.run(
        [str(cli), "fmu", str(SCENARIO), "--plant", "--out", str(tmp_path / "x.zip")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "ends in .fmu" in done.stderr, done.stderr
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "x.zip").exists()
