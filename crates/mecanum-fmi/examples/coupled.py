"""A controller unit and a plant unit of mecanum coupled in FMPy: the loop a
robot runs, one sample period at a time.

    python coupled.py CONTROLLER.fmu PLANT.fmu TRACE.csv

Both units come from the same scenario (`mecanum fmu SCENARIO --controller
NAME` and `mecanum fmu SCENARIO --plant`). At every sample t_j = j Ts:

  1. the plant's measured pose and velocity (its scenario's sensor) go to
     the controller's inputs,
  2. the controller's torques (computed at once from them: direct
     feedthrough) go to the plant's inputs,
  3. both units step over Ts (the plant in Ts / dt RK4 steps with the
     torques held).

TRACE.csv gets one row per sample with the column names of `mecanum run`'s
trace (t, x, y, theta, xdot, ..., tau1..4, taubar1..3, dhat1..3, ...); at
every time of that trace the two agree bit for bit
(python/tests/test_fmi.py checks it).
"""

from __future__ import annotations

import csv
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

MEASURED = ["pose.x", "pose.y", "pose.theta", "velocity.x", "velocity.y", "velocity.theta"]
TORQUES = [f"torque[{i}]" for i in range(1, 5)]
# The controller's outputs written, with the names `mecanum run` gives them.
LOGGED = {
    **{f"tau{i}": f"torque[{i}]" for i in range(1, 5)},
    **{f"tau_cmd{i}": f"torque_command[{i}]" for i in range(1, 5)},
    **{f"taubar{i + 1}": f"command.{a}" for i, a in enumerate("xy")},
    "taubar3": "command.theta",
    **{f"dhat{i + 1}": f"disturbance_estimate.{a}" for i, a in enumerate(["x", "y", "theta"])},
    **{f"e{i + 1}": f"error.{a}" for i, a in enumerate(["x", "y", "theta"])},
    **{f"eta{i + 1}": f"funnel_prescribed.{a}" for i, a in enumerate(["x", "y", "theta"])},
    **{f"rho{i + 1}": f"funnel_actual.{a}" for i, a in enumerate(["x", "y", "theta"])},
}
# The plant's true state, with the names `mecanum run` gives it.
PLANT_LOGGED = {
    "x": "true_pose.x", "y": "true_pose.y", "theta": "true_pose.theta",
    "xdot": "true_velocity.x", "ydot": "true_velocity.y", "thetadot": "true_velocity.theta",
    **{f"w{i}": f"wheel_speed[{i}]" for i in range(1, 5)},
}


def open_unit(path: str, name: str):
    """The unit at `path`, instantiated and initialised, with its
    description and its value references by name."""
    description = read_model_description(path)
    unit = FMU2Slave(
        guid=description.guid,
        unzipDirectory=extract(path),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName=name,
    )
    references = {v.name: v.valueReference for v in description.modelVariables}
    unit.instantiate()
    unit.setupExperiment(startTime=0.0)
    unit.enterInitializationMode()
    unit.exitInitializationMode()
    return description, unit, references


def couple(controller_path: str, plant_path: str) -> list[dict[str, float]]:
    """The coupled run over the scenario's horizon: one row per sample."""
    c_description, controller, c_vr = open_unit(controller_path, "controller")
    p_description, plant, p_vr = open_unit(plant_path, "plant")
    period = float(c_description.defaultExperiment.stepSize)  # Ts
    dt = float(p_description.defaultExperiment.stepSize)  # the plant's RK4 step
    stop = float(p_description.defaultExperiment.stopTime)
    substeps = round(period / dt)
    rows = []
    j = 0
    while True:
        # t_j as `mecanum run` forms it: plant step k = j Ts/dt, at k dt.
        t = (j * substeps) * dt
        # What the plant's sensor measures (the scenario's [sensor]) ...
        measured = plant.getReal([p_vr[n] for n in MEASURED])
        state = plant.getReal([p_vr[n] for n in PLANT_LOGGED.values()])
        # ... is what the controller is given.
        controller.setReal([c_vr[n] for n in MEASURED], measured)
        outputs = controller.getReal([c_vr[n] for n in LOGGED.values()])
        row = {"t": t, **dict(zip(PLANT_LOGGED, state)), **dict(zip(LOGGED, outputs))}
        rows.append(row)
        if t >= stop - 0.5 * dt:
            break
        plant.setReal([p_vr[n] for n in TORQUES], [row[f"tau{i}"] for i in range(1, 5)])
        controller.doStep(currentCommunicationPoint=t, communicationStepSize=period)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=period)
        j += 1
    for unit in (controller, plant):
        unit.terminate()
        unit.freeInstance()
    return rows


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    rows = couple(argv[1], argv[2])
    with open(argv[3], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) for k, v in row.items()})
    print(f"{len(rows)} samples to t = {rows[-1]['t']} s; final error {rows[-1]['e1']:.3e} m, {rows[-1]['e2']:.3e} m")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
