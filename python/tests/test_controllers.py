"""Controllers stepped from Python, and Python controllers in the Rust loop."""

from __future__ import annotations

import numpy as np
import pytest

import mecanum
from conftest import SCENARIOS


def pd(t, measurement, reference, kp=100.0, kd=20.0):
    """A PD law on the design model: taubar = qddot_d - kp e - kd edot."""
    e = measurement[0] - reference[0]
    e[2] = (e[2] + np.pi) % (2 * np.pi) - np.pi
    edot = measurement[1] - reference[1]
    return reference[2] - kp * e - kd * edot


def test_a_python_pd_controller_tracks_the_lemniscate(nominal_fast):
    r = mecanum.run(nominal_fast, controller=pd)
    assert r.controller == "python"
    m = r.metrics
    # No integral action and no friction model: a steady error of about 1 cm.
    assert m["overall"]["ss_rmse"] < 0.02, m["overall"]
    assert m["overall"]["settle_time"] is not None and m["overall"]["settle_time"] < 10.0
    assert np.abs(r.torque).max() <= 12.0
    assert r.funnel is None


def test_a_python_controller_may_command_wheel_torques(nominal_fast):
    c = mecanum.Controller("stsmc", nominal_fast)

    def torques(t, measurement, reference):
        return c.wheel_torques(pd(t, measurement, reference), measurement[0][2])

    a = mecanum.run(nominal_fast, controller=pd).metrics["overall"]["ss_rmse"]
    b = mecanum.run(nominal_fast, controller=torques).metrics["overall"]["ss_rmse"]
    # Through (17) and back: the same law, to rounding.
    assert abs(a - b) <= 1e-9 + 1e-6 * a


def test_an_exception_in_the_callback_propagates_with_its_traceback(nominal_fast):
    def broken(t, measurement, reference):
        if t > 0.5:
            return 1.0 / 0.0
        return np.zeros(3)

    with pytest.raises(ZeroDivisionError) as e:
        mecanum.run(nominal_fast, controller=broken)
    assert any(frame.name == "broken" for frame in e.traceback)
    with pytest.raises(ValueError, match="returned 2 values"):
        mecanum.run(nominal_fast, controller=lambda t, m, r: [0.0, 0.0])
    with pytest.raises(mecanum.RunFailed, match="not finite"):
        mecanum.run(nominal_fast, controller=lambda t, m, r: [np.nan, 0.0, 0.0])


def test_a_controller_steps_from_python_as_in_the_rust_loop(nominal_fast):
    c = mecanum.Controller("fxafc-g", nominal_fast)
    assert c.name == "fxafc-g" and c.state_dimension == 9 + 3 * 81
    reference = c.reference(0.0)
    assert reference.shape == (3, 3)
    measurement = np.zeros((2, 3))
    state = c.initialize(0.0, reference, measurement)
    assert state.shape == (c.state_dimension,)
    command = c.evaluate(0.0, state, reference, measurement)
    assert command.shape == (3,)
    clipped = c.applied_input(np.clip(c.wheel_torques(command, 0.0), -12.0, 12.0), 0.0)
    dstate = c.state_derivative(0.0, state, clipped)
    # step() is evaluate + state_derivative + Euler, in place.
    expected = state + 1e-3 * dstate
    again = c.step(1e-3, 0.0, state, reference, measurement, clipped)
    np.testing.assert_array_equal(again, command)
    np.testing.assert_array_equal(state, expected)
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        c.evaluate(0.0, state, np.zeros(3), measurement)
    with pytest.raises(ValueError, match="state has 5 entries"):
        c.evaluate(0.0, np.zeros(5), reference, measurement)
    with pytest.raises(RuntimeError, match="left its prescribed bound"):
        far = np.array([[500.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        c.initialize(0.0, reference, far)


def test_the_python_loop_reproduces_the_sampled_runner(nominal_fast):
    """A 1 kHz hardware-style loop in Python around mecanum.Controller gives
    the command the sampled-data runner gives at its first samples."""
    sc = nominal_fast.with_overrides(
        {
            "sampling.rate": 1000.0,
            "simulation.t_end": 0.05,
            "simulation.steady_state_from": 0.0,
            "simulation.detail_window": [0.0, 0.01],
        }
    )
    r = mecanum.run(sc, controller="stsmc")
    c = mecanum.Controller("stsmc", sc)
    measurement = np.stack([r.pose[0], r.velocity[0]])
    state = c.initialize(0.0, c.reference(0.0), measurement)
    command = c.evaluate(0.0, state, c.reference(0.0), measurement)
    np.testing.assert_allclose(c.wheel_torques(command, r.pose[0][2]), r.torque_command[0], rtol=1e-12)


def test_controller_arguments_out_of_range_raise_value_error(nominal_fast):
    """Reliability round 3, case 19: t = nan, dt = -1 or 1e300 were taken."""
    c = mecanum.Controller("fxafc-g", nominal_fast)
    ref = c.reference(0.0)
    meas = np.array([ref[0], ref[1]])
    state = c.initialize(0.0, ref, meas)
    before = state.copy()
    for bad_t in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="t must be a finite number"):
            c.reference(bad_t)
        with pytest.raises(ValueError, match="t must be a finite number"):
            c.step(1e-3, bad_t, state, ref, meas)
    for bad_dt in (-1.0, 0.0, 1e300, float("nan")):
        with pytest.raises(ValueError, match="dt must be > 0"):
            c.step(bad_dt, 0.0, state, ref, meas)
    bad_ref = ref.copy()
    bad_ref[0, 1] = float("nan")
    with pytest.raises(ValueError, match="must be finite"):
        c.step(1e-3, 0.0, state, bad_ref, meas)
    np.testing.assert_array_equal(state, before)
    c.step(1e-3, 0.0, state, ref, meas)
    assert np.all(np.isfinite(state))


def test_a_callback_may_return_a_strided_view(nominal_fast):
    """Reliability round 3, case 25: np.zeros(6)[::2] raised TypeError."""

    def strided(t, measurement, reference):
        out = np.zeros(6)
        out[::2] = pd(t, measurement, reference)
        return out[::2]

    a = mecanum.run(nominal_fast, controller=strided)
    b = mecanum.run(nominal_fast, controller=pd)
    np.testing.assert_array_equal(a.error, b.error)
