"""The Python API: scenarios, runs, responses, errors."""

from __future__ import annotations

import numpy as np
import pytest

import mecanum
from conftest import SCENARIOS


def test_a_scenario_loads_and_overrides_by_key_path(nominal_fast):
    sc = mecanum.load_scenario(SCENARIOS / "paper-nominal.toml")
    assert sc.name == "nominal"
    assert sc.controllers == ["fxafc-g", "fxafc", "stsmc"]
    assert sc.dt == 1e-4 and sc.t_end == 100.0 and sc.torque_limit == 12.0
    assert sc.plant == "wheel-space"
    heavy = sc.with_overrides({"robot.mass": 9.0, "plant.model": "rigid-body", "friction.base[1]": 0.5})
    assert heavy.plant == "rigid-body"
    assert "mass = 9.0" in heavy.to_toml()
    # The text form reads back to the same scenario.
    again = mecanum.Scenario.from_toml(heavy.to_toml(), "again.toml")
    assert again.to_toml() == heavy.to_toml()
    assert nominal_fast.dt == 1e-3


def test_bad_scenarios_raise_scenario_error_with_file_line_column_and_key(tmp_path):
    text = (SCENARIOS / "paper-nominal.toml").read_text().replace("mass = 8.0", "mass = -8.0")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(mecanum.ScenarioError) as e:
        mecanum.load_scenario(path)
    assert isinstance(e.value, ValueError)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("mass = -8.0"))
    assert f"bad.toml:{line}:" in str(e.value)
    assert "`robot.mass`" in str(e.value)
    with pytest.raises(mecanum.ScenarioError, match="masss"):
        mecanum.Scenario.from_toml(text.replace("mass = -8.0", "masss = 8.0"))
    sc = mecanum.load_scenario(SCENARIOS / "paper-nominal.toml")
    with pytest.raises(mecanum.ScenarioError, match="`robot.mass`"):
        sc.with_overrides({"robot.mass": -1.0})
    with pytest.raises(mecanum.ScenarioError, match="not a key path"):
        sc.with_overrides({"robot..mass": 1.0})


def test_a_run_gives_arrays_of_the_documented_shapes(nominal_fast):
    r = mecanum.run(nominal_fast, controller="fxafc-g")
    n = len(r)
    assert n == 3001 and r.t.shape == (n,)
    for name in ["pose", "velocity", "reference", "error", "prescribed_funnel", "command", "disturbance_estimate"]:
        a = getattr(r, name)
        assert a.shape == (n, 3) and a.dtype == np.float64, name
    for name in ["torque", "torque_command", "wheel_speeds"]:
        assert getattr(r, name).shape == (n, 4), name
    assert r.funnel.shape == (n, 3)
    np.testing.assert_array_equal(r.error, r.pose - r.reference)
    assert np.abs(r.torque).max() <= 12.0
    assert r.metrics["overall"]["ss_rmse"] < 1e-6
    assert set(r.metrics) == {"controller", "scenario", "dt", "t_end", "axes", "overall", "torque", "grip", "wall_time_s", "steps_per_s"}
    columns = r.to_dict()
    assert list(columns)[:4] == ["t", "x", "y", "theta"] and list(columns)[-1] == "rho3"
    np.testing.assert_array_equal(columns["y"], r.pose[:, 1])
    # Controllers without a funnel of their own have none, in the arrays
    # and in the columns (as in the CLI's trace CSV).
    stsmc = mecanum.run(nominal_fast, controller="stsmc")
    assert stsmc.funnel is None
    assert list(stsmc.to_dict())[-1] == "traction4" and "rho1" not in stsmc.to_dict()


def test_controller_names_and_tables_are_checked(nominal_fast):
    with pytest.raises(ValueError, match="unknown controller") as refused:
        mecanum.run(nominal_fast, controller="pid")
    for name in mecanum.CONTROLLERS:
        assert name in str(refused.value)
    # A controller the scenario has no table for runs with its defaults.
    assert mecanum.run(nominal_fast, controller="fxafc-gs").controller == "fxafc-gs"
    with pytest.raises(mecanum.ScenarioError, match="give a mecanum.Scenario"):
        mecanum.run(42)


def test_a_stopped_run_raises_run_failed_with_the_partial_response():
    sc = mecanum.load_scenario(SCENARIOS / "beyond" / "rigid-body-nominal.toml").with_overrides(
        {"simulation.dt": 1e-3, "simulation.t_end": 8.0, "simulation.steady_state_from": 6.0, "simulation.detail_window": [6.0, 6.5]}
    )
    with pytest.raises(mecanum.RunFailed) as e:
        mecanum.run(sc, controller="fxafc-g")
    assert isinstance(e.value, RuntimeError)
    assert "axis y" in e.value.reason
    partial = e.value.response
    assert isinstance(partial, mecanum.Response)
    assert 4.0 < partial.t[-1] < 4.5
    assert partial.metrics["overall"]["prescribed_funnel_kept"] is False
    # FXAFC-GS finishes the same scenario, reporting how it widened its funnel.
    r = mecanum.run(sc, controller="fxafc-gs")
    assert (r.funnel >= r.prescribed_funnel).all()
    assert r.metrics["axes"]["y"]["widening"]["max_ratio"] > 1.0


def test_a_file_path_works_in_place_of_a_scenario():
    r = mecanum.run(str(SCENARIOS / "custom-path.toml"), controller="stsmc")
    assert r.scenario == mecanum.load_scenario(SCENARIOS / "custom-path.toml").name


def test_bad_sweep_files_and_controller_tables_raise_scenario_error(tmp_path):
    with pytest.raises(mecanum.ScenarioError, match="missing.toml"):
        mecanum.sweep(tmp_path / "missing.toml")
    (tmp_path / "s.toml").write_text('scenario = "nowhere.toml"\ncontrollers = ["fxafc-g"]\nsamples = 1\nseed = 1\n')
    with pytest.raises(mecanum.ScenarioError, match="nowhere.toml"):
        mecanum.sweep(tmp_path / "s.toml")
    # ... and so does a Controller stepped from Python.
    assert mecanum.Controller("fxafc-gs", SCENARIOS / "paper-nominal.toml") is not None
    with pytest.raises(ValueError, match="a controller name or a callable"):
        mecanum.run(SCENARIOS / "paper-nominal.toml", controller=3)


def test_the_metric_columns_are_the_figures_and_the_tables(nominal_fast):
    r = mecanum.run(nominal_fast, controller="stsmc")
    names = [name for name, _, _, _ in mecanum.METRICS]
    figures = r.figures()
    assert list(figures) == names
    assert figures["ss_rmse"] == r.metrics["overall"]["ss_rmse"]
    assert figures["chattering_tv_rate"] == r.metrics["torque"]["chattering_tv_rate"]
    full = mecanum.metrics_table([r], full=True).splitlines()[0]
    short = mecanum.metrics_table([r]).splitlines()[0]
    for name, header, unit, meaning in mecanum.METRICS:
        assert meaning, name
        assert header in full, header
    assert len(short) < len(full)
    assert "TV rate (N m/s)" in short


def test_override_values_nested_too_deep_or_in_themselves_are_refused(nominal_fast):
    """Reliability round 3, case 5: these segfaulted the interpreter."""
    looped = [1.0]
    looped.append(looped)
    selfish = {}
    selfish["a"] = selfish
    deep = 1.0
    for _ in range(100_000):
        deep = [deep]
    for value in (looped, selfish, deep):
        with pytest.raises(mecanum.ScenarioError, match="nested more than"):
            nominal_fast.with_overrides({"robot.mass": value})


def test_nested_runs_raise_recursion_error(nominal_fast):
    """Reliability round 3, case 5: a callback calling mecanum.run recursively segfaulted."""
    short = nominal_fast.with_overrides(
        {"simulation.t_end": 0.01, "simulation.steady_state_from": 0.0, "simulation.detail_window": [0.0, 0.001]}
    )

    def recurse(t, measurement, reference):
        mecanum.run(short, controller=recurse)
        return [0.0, 0.0, 0.0]

    with pytest.raises(RecursionError, match="nested more than"):
        mecanum.run(short, controller=recurse)
    # The nesting count is back to zero afterwards.
    assert mecanum.run(short, controller="stsmc").controller == "stsmc"


def test_python_arguments_go_through_the_cli_checks(nominal_fast, tmp_path):
    """Reliability round 3, cases 6 and 23."""
    with pytest.raises(ValueError, match="from 1 to 256"):
        mecanum.sweep(SCENARIOS / "sweep-disturbed-1khz.toml", threads=10**6)
    with pytest.raises(ValueError, match="allow_long=True"):
        mecanum.run(nominal_fast.with_overrides({"simulation.t_end": 1e300, "simulation.dt": 1e-3}), controller="stsmc")
    # Case 7: 1e7 rows kept in memory are refused up front, in run and reproduce.
    big = {"simulation.t_end": 1000.0, "simulation.dt": 1e-4, "simulation.record_interval": 1e-4}
    with pytest.raises(ValueError, match=r"1.000e7 rows, about 3.\d GB of memory.*allow_large=True"):
        mecanum.run(nominal_fast.with_overrides(big), controller="stsmc")
    with pytest.raises(ValueError, match="GB of trace files.*allow_large=True"):
        mecanum.reproduce(out=str(tmp_path / "r"), t_end=10000.0, dt=1e-3)
    with pytest.raises(ValueError, match="dt must be a finite number > 0"):
        mecanum.reproduce(out=str(tmp_path / "r"), dt=-1e-3)
    with pytest.raises(ValueError, match="step_study multipliers"):
        mecanum.reproduce(out=str(tmp_path / "r"), step_study=[2.0, -1.0])
    assert not (tmp_path / "r").exists()


def test_a_serialised_scenario_reads_the_same_from_any_directory(tmp_path, monkeypatch):
    """Reliability round 3, case 14: to_toml wrote the table's path as typed."""
    sc = mecanum.load_scenario(SCENARIOS / "custom-path.toml")
    text = sc.to_toml()
    # Another custom-path.csv, in the directory the text is read from.
    (tmp_path / "custom-path.csv").write_text("t,x,y,theta\n0,5,5,0\n50,5,5,0\n100,5,5,0\n200,5,5,0\n")
    monkeypatch.chdir(tmp_path)
    back = mecanum.Scenario.from_toml(text)
    expected = mecanum.Controller("stsmc", sc).reference(10.0)
    np.testing.assert_array_equal(mecanum.Controller("stsmc", back).reference(10.0), expected)
    assert expected[0, 0] != 5.0


def test_a_shorter_horizon_takes_its_windows_along():
    """Issue 22, item 1: with_overrides follows the CLI's rule for --t-end."""
    import tomllib

    paper = mecanum.load_scenario(SCENARIOS / "paper-nominal.toml")
    simulation = tomllib.loads(paper.with_overrides({"simulation.t_end": 20.0}).to_toml())["simulation"]
    assert simulation["steady_state_from"] == 4.0
    assert simulation["detail_window"] == [12.0, 12.4]
    # Windows that still fit stay where they are.
    simulation = tomllib.loads(paper.with_overrides({"simulation.t_end": 70.0}).to_toml())["simulation"]
    assert simulation["steady_state_from"] == 20.0 and simulation["detail_window"] == [60.0, 62.0]
    # Windows the user sets are kept, and one error names every one that does not fit.
    with pytest.raises(mecanum.ScenarioError, match="steady_state_from = 25 and detail_window = \\[30, 31\\] do not fit"):
        paper.with_overrides(
            {"simulation.t_end": 20.0, "simulation.steady_state_from": 25.0, "simulation.detail_window": [30.0, 31.0]}
        )


def test_each_controller_has_the_colour_of_the_rust_figures():
    """Issue 22, item 3: the Python example coloured FXAFC-G blue, the Rust figures red."""
    assert set(mecanum.CONTROLLER_COLORS) == set(mecanum.CONTROLLERS)
    assert mecanum.CONTROLLER_COLORS["fxafc-g"] == "#d62728"
    assert len(set(mecanum.CONTROLLER_COLORS.values())) == len(mecanum.CONTROLLERS)


def test_a_file_is_read_with_its_overrides_applied_before_it_is_checked(tmp_path):
    """Issue 35, item 1: a path of one's own shorter than the parent's horizon."""
    import tomllib

    wp = tmp_path / "wp.toml"
    wp.write_text(
        f'extends = "{(SCENARIOS / "paper-nominal.toml").as_posix()}"\n'
        "[reference.waypoints]\nt = [0.0, 10.0, 20.0, 30.0, 40.0]\nx = [0.0, 1.0, 2.0, 1.0, 0.0]\n"
        "y = [0.0, 0.5, 1.0, 0.5, 0.0]\ntheta = [0.0, 0.2, 0.4, 0.2, 0.0]\n"
    )
    with pytest.raises(mecanum.ScenarioError, match="--t-end 40"):
        mecanum.load_scenario(wp)
    sc = mecanum.load_scenario(wp, overrides={"simulation.t_end": 40.0})
    simulation = tomllib.loads(sc.to_toml())["simulation"]
    assert simulation["t_end"] == 40.0 and simulation["detail_window"] == [24.0, 24.8]


def test_a_steady_state_window_in_the_transient_warns():
    """Issue 35, item 2: a 20 s run's steady state opens at 4 s, before the settle."""
    import warnings

    short = mecanum.load_scenario(
        SCENARIOS / "paper-nominal.toml", overrides={"simulation.dt": 1e-3, "simulation.t_end": 20.0}
    )
    with pytest.warns(mecanum.SteadyStateWarning, match="opens at 4.00 s, before the run settled"):
        r = mecanum.run(short, controller="stsmc")
    assert r.metrics["overall"]["steady_state_in_transient"] is True
    long = mecanum.load_scenario(
        SCENARIOS / "paper-nominal.toml", overrides={"simulation.dt": 1e-3, "simulation.t_end": 30.0}
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", mecanum.SteadyStateWarning)
        r = mecanum.run(long, controller="stsmc")
    assert r.metrics["overall"]["steady_state_in_transient"] is False


def test_the_package_lists_its_own_names_and_the_wheels_have_their_own_colours():
    """Issue 35, items 6 and 11."""
    for name in ["Any", "Dict", "List", "Optional", "annotations"]:
        assert name not in dir(mecanum), name
    assert len(mecanum.WHEEL_COLORS) == 4 and len(set(mecanum.WHEEL_COLORS)) == 4
    assert not set(mecanum.WHEEL_COLORS) & set(mecanum.CONTROLLER_COLORS.values())
    assert "Response" in (mecanum.run.__doc__ or "")
