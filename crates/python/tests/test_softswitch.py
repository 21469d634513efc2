"""The Python package against the command line it wraps.

Run by crates/python/test.sh, which sets SOFTSWITCH_BIN to the `softswitch` binary built from
the same sources. Every comparison with the command line is exact: floats bit for bit.
"""

import json
import math
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import softswitch

ROOT = Path(__file__).resolve().parents[3]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
BIN = os.environ.get("SOFTSWITCH_BIN", str(TARGET / "debug" / "softswitch"))


@pytest.fixture(autouse=True)
def _at_root(monkeypatch):
    """Paths are given relative to the repository root, to Python and to the binary alike."""
    monkeypatch.chdir(ROOT)


def cli(*args):
    return subprocess.run([BIN, *args], cwd=ROOT, capture_output=True, text=True)


# Exit codes after which `simulate --json` has printed its report: 0, and 4 (a report that failed
# a validity check, from the validity change running in parallel to this one).
REPORT_PRINTED = (0, 4)


def cli_json(*args):
    o = cli(*args)
    assert o.returncode in REPORT_PRINTED, o.stderr
    return json.loads(o.stdout)


def cli_error_line(*args, code):
    o = cli(*args)
    assert o.returncode == code, o.stderr
    line = o.stderr.strip()
    assert line.startswith("error: "), line
    return line[len("error: "):]


def assert_identical(a, b, where="report"):
    """Equal structure and key order, floats equal to the last bit (0.0 and -0.0 differ)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys differ"
        for k in a:
            assert_identical(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_identical(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert a.hex() == b.hex(), f"{where}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


def without_wall_time(report):
    r = dict(report)
    assert isinstance(r.pop("wall_time_s"), float)
    return r


# (preset, overrides as keyword arguments, the same as --set texts, solver)
REPORT_CASES = [
    ("presets/baseline.toml", {}, [], None),
    ("presets/baseline.toml", {"duty": 0.55, "preload_n": 25}, ["duty=0.55", "preload_n=25"], "adaptive"),
    ("presets/control.toml", {"max_periods": 6}, ["max_periods=6"], "adaptive"),
    ("presets/unlock-low.toml", {"circuit": "none", "gap_um": 25.5}, ["circuit=none", "gap_um=25.5"], "adaptive"),
]


@pytest.mark.parametrize("preset,kwargs,sets,solver", REPORT_CASES)
def test_report_equals_the_cli_json_to_the_last_bit(preset, kwargs, sets, solver):
    args = ["simulate", preset, "--json"]
    for s in sets:
        args += ["--set", s]
    if solver:
        args += ["--solver", solver]
    expected = cli_json(*args)
    result = softswitch.load(preset, **kwargs).simulate(solver=solver)
    assert_identical(without_wall_time(result.report), without_wall_time(expected))
    assert result.trace is None


# The trace columns of components only some circuits have.
# columns a run has only with the component (a circuit's, or a rig option's: the load line)
COMPONENT_COLUMNS = {"x_passive_m", "v_passive_ms", "q_relief_m3s", "p_accumulator_pa", "q_accumulator_m3s"}
COMPONENT_COLUMNS |= {"p_load_line_pa", "q_load_relief_m3s"}
COMPONENT_COLUMNS |= {"x_piston2_m", "v_piston2_ms", "p_back2_pa", "q_lock2_m3s"}  # twin's second switch


def test_trace_columns_are_si_arrays_with_docs():
    case = softswitch.load("presets/baseline.toml", max_periods=3)
    result = case.simulate(solver="adaptive", trace=True, sample_interval=1e-4)
    trace = result.trace
    docs = softswitch.trace_columns()
    # the soft switch has neither a passive chamber nor a relief valve: not their columns
    assert list(trace) == [c for c in docs if c not in COMPONENT_COLUMNS]
    assert trace.docs == {c: docs[c] for c in trace}
    n = len(trace["t_s"])
    period = case["period_s"]
    assert n == pytest.approx(2 * period / 1e-4, abs=2)  # the last two periods
    assert all(isinstance(v, np.ndarray) and len(v) == n for v in trace.values())
    last = result.report["periods_simulated"] - 1
    assert last >= 1 and trace["period"].dtype.kind == "i" and set(trace["period"]) == {last - 1, last}
    assert np.all(np.diff(trace["t_s"]) > 0)
    # SI: pressures in Pa around the load pressure, displacement in m
    load_pa = case["load_pressure_mpa"] * 1e6
    assert 0.9 * load_pa < trace["p_switch_pa"].max() < 1.5 * load_pa
    assert 0 <= trace["x_piston_m"].max() < 0.02
    assert "Pa" in docs["p_switch_pa"] and "m^3/s" in docs["q_pump_m3s"]
    # the trace's last sample is the state the report ends on
    assert trace["t_s"][-1] == pytest.approx((last + 1) * period)


# The circuits added to the thesis' three: (preset, overrides, the same as --set texts, circuit,
# the component columns its trace has)
NEW_CIRCUIT_CASES = [
    ("presets/dual.toml", {}, [], "dual", {"x_passive_m", "v_passive_ms"}),
    ("presets/passive.toml", {}, [], "passive", {"x_passive_m", "v_passive_ms"}),
    ("presets/relief.toml", {}, [], "relief", {"q_relief_m3s"}),
    ("presets/check-valve.toml", {}, [], "check-valve", set()),
    ("presets/twin.toml", {}, [], "twin", {"x_piston2_m", "v_piston2_ms", "p_back2_pa", "q_lock2_m3s"}),
    ("presets/baseline.toml", {"circuit": "relief"}, ["circuit=relief"], "relief", {"q_relief_m3s"}),
    # (on the baseline the locking soft switch alone keeps the peak below where `dual`'s passive
    # chamber moves, presets/dual.toml: `passive` shows the override giving a moving chamber)
    ("presets/baseline.toml", {"circuit": "passive"}, ["circuit=passive"], "passive", {"x_passive_m", "v_passive_ms"}),
]


@pytest.mark.parametrize("preset,kwargs,sets,circuit,has", NEW_CIRCUIT_CASES)
def test_new_circuits_load_simulate_and_trace_their_components(preset, kwargs, sets, circuit, has):
    args = ["simulate", preset, "--json", "--solver", "adaptive"]
    for s in sets:
        args += ["--set", s]
    expected = cli_json(*args)
    case = softswitch.load(preset, **kwargs)
    assert case.circuit == circuit == expected["circuit"]
    result = case.simulate(solver="adaptive", trace=True, sample_interval=1e-4, periods=1)
    assert_identical(without_wall_time(result.report), without_wall_time(expected))
    trace = result.trace
    assert set(trace) & COMPONENT_COLUMNS == has
    assert list(trace) == [c for c in softswitch.trace_columns() if c in trace]
    if "x_passive_m" in has:
        assert trace["x_passive_m"].max() == pytest.approx(result.report["max_passive_displacement_m"], rel=0.05)
        assert trace["x_passive_m"].max() > 0
    if "q_relief_m3s" in has:
        # the relief valve opens at the switched volume's spike, and its loss is in the ledger
        assert trace["q_relief_m3s"].max() > 0 and result.report["ledger"]["relief_valve_j"] > 0
    else:
        assert result.report["ledger"]["relief_valve_j"] == 0


def test_a_new_circuits_trace_has_the_cli_trace_csv_columns(tmp_path):
    o = cli("simulate", "presets/baseline.toml", "--set", "circuit=relief", "--solver", "adaptive",
            "--out", str(tmp_path))
    assert o.returncode in REPORT_PRINTED, o.stderr
    header = (tmp_path / "trace.csv").read_text().split("\n", 1)[0].split(",")
    trace = softswitch.load("presets/baseline.toml", circuit="relief").simulate(solver="adaptive", trace=True).trace
    assert list(trace) == header and "q_relief_m3s" in header


def test_a_sweep_of_the_new_circuits_is_the_cli_sweep(tmp_path):
    """The same rows as `softswitch sweep`, or, while its circuit list lacks them, the same
    refusal: the Python package adds no circuit names of its own to the command line's."""
    circuits = ["dual", "relief", "check-valve", "passive"]
    preset = tmp_path / "new.toml"
    preset.write_text(
        f'extends = "{ROOT / "presets" / "baseline.toml"}"\n'
        "max_periods = 3\n"
        "[sweep]\n"
        f"circuits = {json.dumps(circuits)}\n"
        'axes = [{ key = "duty", values = [0.6] }]\n'
    )
    out = tmp_path / "out"
    o = cli("sweep", str(preset), "--out", str(out), "--quiet", "--threads", "1")
    case = softswitch.load("presets/baseline.toml", max_periods=3)
    if o.returncode == 0:
        expected = json.loads((out / "points.json").read_text())
        rows = softswitch.sweep(case, axes={"duty": [0.6]}, circuits=circuits, frame=False)
        assert_identical(rows, expected, "rows")
        assert sorted(r["circuit"] for r in rows) == sorted(circuits)
    else:
        assert o.returncode == 2, o.stderr
        cli_message = o.stderr.strip().splitlines()[-1]
        with pytest.raises(softswitch.InputError) as e:
            softswitch.sweep(case, axes={"duty": [0.6]}, circuits=circuits, frame=False)
        # the same reason, naming the same circuit (the file named differs: a table vs axes)
        reason = cli_message.split("unknown circuit", 1)
        assert len(reason) == 2 and str(e.value).endswith("unknown circuit" + reason[1]), (cli_message, str(e.value))


def test_keys_are_the_cli_key_table():
    keys = softswitch.keys()
    listed = [line.split()[0] for line in cli("keys").stdout.splitlines()]
    assert sorted(k["key"] for k in keys) == listed
    duty = next(k for k in keys if k["key"] == "duty")
    assert duty["unit"] and duty["min"] == 0 and duty["max"] <= 1 and duty["doc"]
    assert "duty" in duty["allowed"]


def test_case_reads_and_replaces_keys():
    case = softswitch.load("presets/baseline.toml", duty=0.55, solver="adaptive")
    assert (case["duty"], case.solver, case.circuit, case.name) == (0.55, "adaptive", "soft-switch", "baseline")
    assert case.overrides == ["duty=0.55", "solver=adaptive"]
    other = case.replace(duty=0.5, circuit="none")
    assert (other["duty"], other.circuit, case["duty"]) == (0.5, "none", 0.55)
    assert case.params()["preload_n"] == 27.3
    assert "duty = 0.55" in case.to_toml()
    with pytest.raises(KeyError):
        case["no_such_key"]
    # numpy scalars are numbers like any other (an np.float64's repr is not its value's text)
    np_case = softswitch.load("presets/baseline.toml", duty=np.float64(0.55), max_periods=np.int64(3),
                              lock_port_series=np.bool_(False))
    assert np_case.overrides == ["duty=0.55", "max_periods=3", "lock_port_series=false"]


def test_sweep_rows_equal_the_cli_points_json(tmp_path):
    o = cli("sweep", "tests/sweep-small.toml", "--out", str(tmp_path), "--quiet")
    assert o.returncode == 0, o.stderr
    expected = json.loads((tmp_path / "points.json").read_text())
    rows = softswitch.sweep("tests/sweep-small.toml", threads=2, frame=False)
    assert_identical(rows, expected, "rows")
    assert len(rows) == 13 and {r["status"] for r in rows} == {"ok"}


def test_sweep_axes_equal_a_sweep_table(tmp_path):
    """Axes given in Python make the same rows as the same one-sweep `[sweep]` table."""
    preset = tmp_path / "line.toml"
    preset.write_text(
        f'extends = "{ROOT / "presets" / "baseline.toml"}"\n'
        "max_periods = 2\n"
        "[sweep]\n"
        'circuits = ["soft-switch", "none", "throttling"]\n'
        'axes = [{ key = "duty", values = [0.45, 0.65] }, { key = "preload_n", values = [25.0, 29.0] }]\n'
    )
    out = tmp_path / "out"
    o = cli("sweep", str(preset), "--out", str(out), "--quiet", "--threads", "1")
    assert o.returncode == 0, o.stderr
    expected = json.loads((out / "points.json").read_text())
    case = softswitch.load("presets/baseline.toml", max_periods=2)
    rows = softswitch.sweep(
        case,
        axes={"duty": np.array([0.45, 0.65]), "preload_n": [25, 29]},
        circuits=["soft-switch", "none", "throttling"],
        frame=False,
    )
    assert_identical(rows, expected, "rows")


def test_sweep_target_flow_duty_matches_the_cli(tmp_path):
    o = cli(
        "sweep", "tests/sweep-small.toml", "--only", "map", "--target-flow-duty", "0.3",
        "--out", str(tmp_path), "--quiet",
    )
    assert o.returncode == 0, o.stderr
    expected = json.loads((tmp_path / "points.json").read_text())
    rows = softswitch.sweep("tests/sweep-small.toml", only=["map"], target_flow_duty=0.3, frame=False)
    assert_identical(rows, expected, "rows")
    assert all(abs(r["flow_duty"] - 0.3) <= 1e-3 for r in rows)


def test_sweep_returns_a_dataframe_when_pandas_is_there():
    try:
        import pandas  # noqa: F401
    except ImportError:
        rows = softswitch.sweep("tests/sweep-small.toml", only=["line"], circuits=["throttling"])
        assert isinstance(rows, list) and [r["circuit"] for r in rows] == ["throttling"] * 3
        with pytest.raises(ImportError):
            softswitch.sweep("tests/sweep-small.toml", only=["line"], circuits=["throttling"], frame=True)
    else:
        df = softswitch.sweep("tests/sweep-small.toml", only=["line"], circuits=["throttling"])
        assert list(df["circuit"]) == ["throttling"] * 3 and "efficiency" in df.columns


# --- errors: the right exception with the command line's message


@pytest.mark.parametrize(
    "preset,kwargs,sets",
    [
        ("presets/no-such-preset.toml", {}, []),
        ("presets/baseline.toml", {"duty": 1.5}, ["duty=1.5"]),
        ("presets/baseline.toml", {"no_such_key": 1}, ["no_such_key=1"]),
        ("presets/baseline.toml", {"circuit": "bypass"}, ["circuit=bypass"]),
        ("presets/baseline.toml", {"max_periods": 2.5}, ["max_periods=2.5"]),
        ("presets/baseline.toml", {"lock_port_series": 3}, ["lock_port_series=3"]),
    ],
)
def test_bad_input_raises_input_error_with_the_cli_message(preset, kwargs, sets):
    args = ["simulate", preset]
    for s in sets:
        args += ["--set", s]
    message = cli_error_line(*args, code=2)
    with pytest.raises(softswitch.InputError) as e:
        softswitch.load(preset, **kwargs)
    assert str(e.value) == message
    assert isinstance(e.value, ValueError)


def test_bad_arguments_raise_input_error():
    case = softswitch.load("presets/baseline.toml")
    with pytest.raises(softswitch.InputError, match="solver"):
        case.simulate(solver="rk4")
    with pytest.raises(softswitch.InputError, match="sample_interval"):
        case.simulate(trace=True, sample_interval=0)
    with pytest.raises(softswitch.InputError, match="cannot use a value of type list"):
        softswitch.load("presets/baseline.toml", duty=[0.5])
    with pytest.raises(softswitch.InputError, match="no_such_key"):
        softswitch.sweep(case, axes={"no_such_key": [1.0]})
    with pytest.raises(softswitch.InputError, match="out of range"):
        softswitch.sweep(case, axes={"duty": [0.5, 1.5]})
    with pytest.raises(softswitch.InputError, match="unknown circuit"):
        softswitch.sweep(case, axes={"duty": [0.5]}, circuits=["bypass"])
    with pytest.raises(softswitch.InputError, match="no sweep named"):
        softswitch.sweep("tests/sweep-small.toml", only=["nope"])
    with pytest.raises(softswitch.InputError, match="target-flow-duty"):
        softswitch.sweep("tests/sweep-small.toml", only=["map"], target_flow_duty=1.5)


def test_failed_run_raises_simulation_error_with_time_and_state():
    message = cli_error_line("simulate", "presets/baseline.toml", "--set", "pressure_limit_mpa=5.7", code=1)
    case = softswitch.load("presets/baseline.toml", pressure_limit_mpa=5.7)
    with pytest.raises(softswitch.SimulationError) as e:
        case.simulate()
    err = e.value
    assert str(err) == message
    assert 0 < err.t < case["period_s"]
    assert set(err.state) >= {"p_switch", "p_back", "x_piston"} and err.state["p_switch"] > 5.7e6
    assert isinstance(err, RuntimeError)


def test_failed_sweep_points_are_rows_not_exceptions():
    case = softswitch.load("presets/baseline.toml", max_periods=2, pressure_limit_mpa=5.7)
    rows = softswitch.sweep(case, axes={"duty": [0.6]}, circuits=["soft-switch", "throttling"], frame=False)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert "blow-up" in rows[0]["error"] and rows[0]["efficiency"] is None


# --- the GIL is released while Rust works


def test_another_thread_keeps_running_during_a_sweep():
    count = 0
    stop = threading.Event()

    def counter():
        nonlocal count
        while not stop.is_set():
            count += 1

    case = softswitch.load("presets/baseline.toml", max_periods=3)
    t = threading.Thread(target=counter)
    t.start()
    try:
        time.sleep(0.05)
        before = count
        start = time.perf_counter()
        rows = softswitch.sweep(case, axes={"duty": np.linspace(0.3, 0.8, 24)}, threads=1, frame=False)
        elapsed = time.perf_counter() - start
        during = count - before
    finally:
        stop.set()
        t.join()
    # every row ran (three periods may leave a row flagged invalid: not steady), none failed
    assert len(rows) == 24 and all(r["status"] in ("ok", "invalid") for r in rows)
    assert elapsed > 0.05, "the sweep should take long enough to tell"
    # Holding the GIL for the whole sweep would leave the counter at (almost) nothing; a
    # released GIL lets it count at its usual pace, far beyond this bar.
    assert during > 10_000, f"counter advanced {during} times in {elapsed:.3f} s"


def test_version_and_exports():
    assert softswitch.__version__ and isinstance(softswitch.__version__, str)
    for name in softswitch.__all__:
        assert hasattr(softswitch, name)
    assert math.isfinite(softswitch.DEFAULT_SAMPLE_INTERVAL)


# --- issue 20: reliability defects found by the probe pass ---------------------------------------

# A child process that runs `CODE` after printing "ready", then prints one JSON line saying how it
# ended; the parent sends SIGINT shortly after "ready" (the test of Ctrl-C in a computation).
_INTERRUPTED_CHILD = r"""
import json, sys, time
import numpy as np
import softswitch
print("ready", flush=True)
start = time.perf_counter()
try:
{code}
    print(json.dumps({{"ended": "returned", "elapsed": time.perf_counter() - start}}), flush=True)
except KeyboardInterrupt as e:
    rows = getattr(e, "rows", None)
    print(json.dumps({{
        "ended": "interrupted",
        "elapsed": time.perf_counter() - start,
        "rows": None if rows is None else [[r["point"], r["circuit"], r["status"]] for r in rows],
        "t": getattr(e, "t", None),
    }}), flush=True)
"""


def _interrupt_after(code, delay):
    """Run `code` (indented Python) in a child, SIGINT it `delay` s after it starts computing;
    (how it ended as a dict, seconds from the signal to the child's exit)."""
    import _interrupt

    return _interrupt.interrupt_after(_INTERRUPTED_CHILD, code, delay, ROOT, timeout=30)


def test_ctrl_c_stops_a_sweep_promptly_and_keeps_the_finished_rows():
    # 6000 points on one thread: 20 s or more uninterrupted
    ended, took = _interrupt_after(
        'rows = softswitch.sweep("presets/baseline.toml", axes={"duty": np.linspace(0.1, 0.9, 6000)},\n'
        '                        circuits=["soft-switch"], threads=1, frame=False)',
        delay=2.0,
    )
    assert ended["ended"] == "interrupted", ended
    assert took < 3.0, f"the sweep ended {took:.1f} s after SIGINT"
    rows = ended["rows"]
    assert rows is not None, "the finished rows are attached to the KeyboardInterrupt as .rows"
    assert 0 < len(rows) < 6000, len(rows)
    # the rows kept are whole finished points, each ok or invalid, never failed by the interruption
    assert all(status in ("ok", "invalid") for _, _, status in rows), rows


def test_ctrl_c_stops_a_long_simulation_promptly():
    # the thesis solver at a 10 ns step: 15 million steps a period
    ended, took = _interrupt_after(
        'softswitch.load("presets/baseline.toml", time_step_s=1e-8).simulate(solver="euler", trace=True)',
        delay=1.5,
    )
    assert ended["ended"] == "interrupted", ended
    assert took < 3.0, f"the simulation ended {took:.1f} s after SIGINT"
    assert ended["t"] is not None and ended["t"] > 0.0, ended


TINY = dict(axes={"duty": [0.5]}, circuits=["none"], frame=False)


@pytest.mark.parametrize("threads", [0, -1, 2.5, True, "2"])
def test_sweep_threads_must_be_a_whole_number_at_least_one(threads):
    with pytest.raises(softswitch.InputError, match=r"threads"):
        softswitch.sweep(softswitch.load("presets/baseline.toml", max_periods=2), threads=threads, **TINY)


def test_sweep_threads_above_the_cores_are_capped_with_a_warning():
    case = softswitch.load("presets/baseline.toml", max_periods=2)
    start = time.perf_counter()
    with pytest.warns(UserWarning, match=r"threads=18446744073709551615.*capped"):
        rows = softswitch.sweep(case, threads=2**64 - 1, **TINY)
    assert len(rows) == 1 and time.perf_counter() - start < 20
    assert rows == softswitch.sweep(case, threads=1, **TINY)


def test_simulate_periods_returns_what_exists_and_says_why():
    # the adaptive solver reaches cyclic steady state on the baseline in two periods
    case = softswitch.load("presets/baseline.toml", solver="adaptive")
    two = case.simulate(trace=True, periods=2)
    assert two.report["periods_simulated"] == 2
    with pytest.warns(UserWarning, match=r"periods=3: .*steady state after 2 periods"):
        r = case.simulate(trace=True, periods=3)
    assert sorted(set(r.trace["period"].tolist())) == [0, 1]
    assert_identical(without_wall_time(r.report), without_wall_time(two.report))


def test_simulate_many_periods_keeps_the_sample_interval_of_the_periods_returned():
    case = softswitch.load("presets/baseline.toml", solver="adaptive")
    n = case.simulate().report["periods_simulated"]
    import warnings as w

    with w.catch_warnings(record=True) as caught:
        w.simplefilter("always")
        r = case.simulate(trace=True, periods=1000)
    assert not any("widened" in str(c.message) for c in caught), [str(c.message) for c in caught]
    assert len(set(r.trace["period"].tolist())) == n
    assert np.allclose(np.diff(r.trace["t_s"]), softswitch.DEFAULT_SAMPLE_INTERVAL, rtol=1e-6)


def test_the_row_cap_counts_the_periods_the_run_has_not_those_asked():
    # three periods at 0.4 us would pass a million rows; the two the run has (750,000) do not
    case = softswitch.load("presets/baseline.toml", solver="adaptive")
    import warnings as w

    with w.catch_warnings(record=True) as caught:
        w.simplefilter("always")
        r = case.simulate(trace=True, periods=3, sample_interval=4e-7)
    messages = [str(c.message) for c in caught]
    assert not any("widened" in m for m in messages), messages
    assert any(m.startswith("periods=3: ") for m in messages), messages
    assert sorted(set(r.trace["period"].tolist())) == [0, 1]
    assert np.allclose(np.diff(r.trace["t_s"][:1000]), 4e-7, rtol=1e-6)


@pytest.mark.parametrize("periods", [-1, 0, 2.5, True, "2"])
def test_simulate_periods_must_be_a_whole_number_at_least_one(periods):
    with pytest.raises(softswitch.InputError, match=r"periods"):
        softswitch.load("presets/baseline.toml").simulate(trace=True, periods=periods)


def test_a_single_string_is_a_one_element_list():
    case = softswitch.load("presets/baseline.toml", max_periods=2)
    rows = softswitch.sweep(case, axes={"duty": [0.5]}, circuits="none", frame=False)
    assert [r["circuit"] for r in rows] == ["none"]
    # fig413: its `set` sizes no component that `none` lacks (breakdown's passive keys would be
    # refused on `none` alone: they would have no effect)
    listed = softswitch.sweep(case, only=["fig413"], circuits=["none"], frame=False)
    assert softswitch.sweep(case, only="fig413", circuits="none", frame=False) == listed
    assert {r["sweep"] for r in listed} == {"fig413"}


# Fixes made in the shared core and command line for issue 20.


def test_a_sweep_without_circuits_runs_the_cases_own_circuit():
    rows = softswitch.sweep(softswitch.load("presets/passive.toml"), axes={"duty": [0.5]}, frame=False)
    assert rows and {r["circuit"] for r in rows} == {"passive"}


def test_an_override_value_with_a_newline_is_refused():
    with pytest.raises(softswitch.InputError):
        softswitch.load("presets/baseline.toml", passive_diameter_mm="5\nduty=0.9")


def test_a_passive_key_on_a_circuit_without_a_passive_chamber_is_refused():
    assert softswitch.load("presets/baseline.toml").circuit == "soft-switch"
    with pytest.raises(softswitch.InputError):
        softswitch.load("presets/baseline.toml", passive_diameter_mm=40)


def test_a_sample_interval_longer_than_the_trace_is_refused():
    with pytest.raises(softswitch.InputError, match="sample_interval"):
        softswitch.load("presets/baseline.toml").simulate(trace=True, sample_interval=10.0)
