"""The packaged FMU with FMPy, against `softswitch simulate` (run by crates/fmu/test.sh).

The baseline preset (the FMU's start values) is driven for 0.6 s (four periods) by its own PWM
command, pump flow and load pressure given as an input table. Each period's pump and load
energies and pressure peaks must be those of `softswitch simulate --solver adaptive` within
0.5 % (periods 2 to 4: the command line's shortest run is two periods), and so must the mean
pressures of the last two periods; pointwise, at every communication point, the pressures agree
to 0.5 % of the peak in RMS and 1.5 % at worst (0.7 % measured, at the unlock's steep pressure
drop, where the command line's 1 ms trace is interpolated inside a solver step).
"""

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[3]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
BIN = os.environ.get("SOFTSWITCH_BIN", str(TARGET / "debug" / "softswitch"))
FMU = os.environ.get("SOFTSWITCH_FMU", str(ROOT / "crates" / "fmu" / "dist" / "softswitch.fmu"))
PRESET = "presets/baseline.toml"
PERIOD, DUTY, PERIODS = 0.15, 0.60, 4
PUMP_FLOW_LPM, LOAD_PRESSURE_MPA = 3.79, 5.62
STOP = PERIODS * PERIOD
TOL = 5e-3
OUTPUTS = ["p_switch_pa", "p_back_pa", "energy_pump_j", "energy_load_j", "p_switch_peak_pa", "p_back_peak_pa",
           "x_piston_m", "q_valve_load_m3s", "q_valve_tank_m3s"]


def cli(*args):
    """Run `softswitch`; exit code 4 (a report that failed a validity check, from the validity
    change running in parallel to this one) still prints and writes the report."""
    o = subprocess.run([BIN, *args], cwd=ROOT, capture_output=True, text=True)
    assert o.returncode in (0, 4), o.stderr
    return o.stdout


def rel(a, b):
    return abs(a - b) / abs(b)


def pwm_table():
    """The baseline's inputs as an FMPy input table: the command on at k T and off at
    k T + duty T (repeated times are steps), the pump flow and load pressure constant."""
    rows = []
    for k in range(PERIODS):
        t0, t_off = k * PERIOD, (k + DUTY) * PERIOD
        rows += [(t0, True), (t_off, True), (t_off, False), ((k + 1) * PERIOD, False)]
    rows.append((STOP, True))
    rows = [(t, c, PUMP_FLOW_LPM, LOAD_PRESSURE_MPA) for t, c in rows]
    dtype = [("time", np.float64), ("valve_command", np.bool_), ("pump_flow_lpm", np.float64),
             ("load_pressure_mpa", np.float64)]
    return np.array(rows, dtype=dtype)


_runs = {}


def simulate(step):
    if step not in _runs:
        _runs[step] = fmpy.simulate_fmu(
            FMU, start_time=0.0, stop_time=STOP, output_interval=step, input=pwm_table(), output=OUTPUTS
        )
    return _runs[step]


def at(result, t):
    """Index of the communication point at time t."""
    i = int(np.argmin(np.abs(result["time"] - t)))
    assert abs(result["time"][i] - t) < 1e-9, (result["time"][i], t)
    return i


def per_period(result):
    """(pump energy, load energy, peak P_switch, peak P_back) of each period."""
    out = []
    for k in range(PERIODS):
        a, b = at(result, k * PERIOD), at(result, (k + 1) * PERIOD)
        e = lambda name: result[name][b] - result[name][a]  # noqa: E731
        out.append((e("energy_pump_j"), e("energy_load_j"),
                    result["p_switch_peak_pa"][a + 1:b + 1].max(), result["p_back_peak_pa"][a + 1:b + 1].max()))
    return out


# exactly k periods: the steady-state test at its tightest never stops a run this short
EXACTLY = ["--solver", "adaptive", "--set", "steady_tolerance=1e-9", "--set"]


@pytest.fixture(scope="module")
def reference():
    """The report of each period k = 2..4 (the last period of a run of k periods)."""
    reports = {}
    for k in range(2, PERIODS + 1):
        r = json.loads(cli("simulate", PRESET, *EXACTLY, f"max_periods={k}", "--json"))
        assert r["periods_simulated"] == k
        reports[k] = r
    return reports


@pytest.fixture(scope="module")
def reference_trace(tmp_path_factory):
    """The trace of the last two of four periods, sampled at the 1 ms communication points."""
    out = tmp_path_factory.mktemp("cli")
    cli("simulate", PRESET, *EXACTLY, f"max_periods={PERIODS}", "--sample-interval-us", "1000", "--out", str(out))
    with open(out / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_fmu_validates():
    assert validate_fmu(FMU) == []
    md = fmpy.read_model_description(FMU)
    names = {v.name: v for v in md.modelVariables}
    assert names["valve_command"].causality == "input" and names["valve_command"].type == "Boolean"
    assert names["pump_flow_lpm"].causality == "input" and names["load_pressure_mpa"].causality == "input"
    duty = names["duty"]
    assert (duty.causality, float(duty.start), duty.description.startswith("Command duty")) == ("parameter", DUTY, True)
    assert names["preload_n"].unit == "N" and float(names["preload_n"].start) == 27.3
    assert {o.variable.name for o in md.outputs} >= {"p_switch_pa", "p_back_pa", "energy_pump_j", "energy_load_j",
                                                     "q_valve_load_m3s", "q_valve_tank_m3s", "x_piston_m"}


@pytest.mark.parametrize("step", [1e-3, 1e-4])
def test_periods_match_the_cli(reference, step):
    periods = per_period(simulate(step))
    for k, r in reference.items():
        got = periods[k - 1]
        want = (r["energy_pump_j"], r["energy_load_j"], r["peak_switch_pressure_pa"], r["peak_back_pressure_pa"])
        for name, g, w in zip(("pump energy", "load energy", "peak P_switch", "peak P_back"), got, want):
            assert rel(g, w) < TOL, f"step {step}, period {k}: {name} {g} vs {w} ({rel(g, w):.2e})"


def test_pressures_match_the_cli_trace(reference_trace):
    res = simulate(1e-3)
    tr = reference_trace
    for name in ("p_switch_pa", "p_back_pa"):
        idx = [at(res, t) for t in tr["t_s"]]
        got, want = res[name][idx], tr[name]
        peak = np.max(np.abs(want))
        rms = np.sqrt(np.mean((got - want) ** 2)) / peak
        worst = np.max(np.abs(got - want)) / peak
        assert rel(got.mean(), want.mean()) < TOL, f"{name}: mean {got.mean()} vs {want.mean()}"
        assert rms < TOL, f"{name}: RMS difference {rms:.2e} of the peak"
        assert worst < 3 * TOL, f"{name}: largest difference {worst:.2e} of the peak"


def test_communication_steps_agree():
    coarse, fine = simulate(1e-3), simulate(1e-4)
    idx = [at(fine, t) for t in coarse["time"]]
    for name in ("p_switch_pa", "p_back_pa", "x_piston_m"):
        a, b = coarse[name], fine[name][idx]
        err = np.max(np.abs(a - b)) / np.max(np.abs(b))
        assert err < TOL, f"{name}: 1 ms and 0.1 ms steps differ by {err:.2e} of the peak"
    for k, (a, b) in enumerate(zip(per_period(coarse), per_period(fine)), start=1):
        for x, y in zip(a, b):
            assert rel(x, y) < 1e-3, f"period {k}: {x} vs {y}"


def test_inputs_drive_the_circuit():
    """Less pump flow from the outer model: less pump energy; internal PWM = the input table."""
    flow = np.array([(0.0, 3.0), (STOP, 3.0)], dtype=[("time", np.float64), ("pump_flow_lpm", np.float64)])
    low = fmpy.simulate_fmu(FMU, stop_time=2 * PERIOD, output_interval=1e-3, output=["energy_pump_j"],
                            input=flow, start_values={"internal_pwm": True})
    own = fmpy.simulate_fmu(FMU, stop_time=2 * PERIOD, output_interval=1e-3, output=["energy_pump_j"],
                            start_values={"internal_pwm": True})
    table = simulate(1e-3)
    e_table = table["energy_pump_j"][at(table, 2 * PERIOD)]
    assert rel(own["energy_pump_j"][-1], e_table) < 1e-3
    assert low["energy_pump_j"][-1] < 0.9 * own["energy_pump_j"][-1]


def test_bad_parameters_fail_initialisation():
    with pytest.raises(Exception):
        fmpy.simulate_fmu(FMU, stop_time=0.01, start_values={"tank_pressure_kpa": 9000.0})


def run_isolated(code, timeout=60):
    """Run `code` (with the FMU's path as sys.argv[1]) in a fresh Python; a run that does not end
    within `timeout` s fails the test instead of hanging the suite (the child is killed)."""
    try:
        return subprocess.run([sys.executable, "-c", code, FMU], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"did not finish within {timeout} s (a loop without progress in the FMU?)")


def test_internal_pwm_runs_past_the_period_boundary_that_hung():
    """Issue 20: with internal_pwm this call spun for ever in doStep(4.649, 0.001), where
    31 * 0.15 rounds to the FMU's time and the schedule took zero-length sub-steps."""
    o = run_isolated("import fmpy, sys\n"
                     "r = fmpy.simulate_fmu(sys.argv[1], stop_time=4.7, output_interval=1e-3,\n"
                     "                      start_values={'internal_pwm': True})\n"
                     "print(len(r), float(r['time'][-1]))")
    assert o.returncode == 0, o.stderr
    n, t_end = o.stdout.split()
    assert int(n) == 4701 and abs(float(t_end) - 4.7) < 1e-9, o.stdout


@pytest.fixture
def slave():
    """A function making an FMPy FMU2Slave of the packaged FMU (the model description's GUID
    unless another is given); the instances are freed and the unzipped folder removed after."""
    md = fmpy.read_model_description(FMU)
    unzipdir = fmpy.extract(FMU)
    made = []

    def make(guid=None):
        fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
        made.append(fmu)
        return fmu

    make.vr = {v.name: v.valueReference for v in md.modelVariables}
    yield make
    for fmu in made:
        if fmu.component is not None:
            fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)


def errors_logged(capsys):
    """The FMU's error lines FMPy's default logger printed since the last call."""
    return [line for line in capsys.readouterr().out.splitlines() if line.startswith("[ERROR]")]


def test_misuse_is_an_error_with_a_log_line(slave, capsys):
    """Issue 20: a wrong GUID, a second fmi2EnterInitializationMode, a doStep past the stop
    time and locked_displacement_mm on circuit 3 (passive) were accepted silently; each is now
    refused with a line through the importer's logger."""
    wrong = slave("{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="instantiate"):
        wrong.instantiate()
    wrong.component = None
    assert any("GUID" in e for e in errors_logged(capsys))

    fmu = slave()
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=0.01)
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.enterInitializationMode()
    assert any("fmi2EnterInitializationMode" in e for e in errors_logged(capsys))
    fmu.exitInitializationMode()
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.001)
    assert any("stop time" in e for e in errors_logged(capsys))

    fmu = slave()
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.setInteger([slave.vr["circuit"]], [3])
    fmu.setReal([slave.vr["locked_displacement_mm"]], [1.0])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert any("locked_displacement_mm" in e and "passive" in e for e in errors_logged(capsys))


def test_every_declared_min_and_max_is_accepted(slave):
    """Issue 20: modelDescription.xml said min="0.0" for keys the FMU refuses at 0 (pump_flow_lpm,
    period_s, ...); every declared bound, as FMPy reads it, is now accepted by fmi2SetReal /
    fmi2SetInteger."""
    md = fmpy.read_model_description(FMU)
    fmu = slave()
    fmu.instantiate()
    fmu.enterInitializationMode()
    checked = 0
    for v in md.modelVariables:
        if v.causality not in ("parameter", "input") or v.type not in ("Real", "Integer"):
            continue
        for bound in (v.min, v.max):
            if bound is None:
                continue
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(bound)])
            else:
                fmu.setInteger([v.valueReference], [int(bound)])
            checked += 1
    assert checked > 60
    assert float(next(v.min for v in md.modelVariables if v.name == "pump_flow_lpm")) > 0.0
