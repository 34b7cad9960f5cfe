"""The Python module against the mrid command on the same data.

Every comparison runs the same C++ code on the same doubles (the CLI's files
carry shortest round-trip digits: fit.json, tables.json, validation.json;
`mrid simulate` writes 17 significant digits), so results are expected to be
identical. Where a tolerance appears it is stated with its reason.
"""
import csv
import math

import numpy as np
import pytest

import mrid
from conftest import SOURCE, read_json, run_cli

BENCH = SOURCE / "fixtures" / "bench"
CSV_CAMPAIGN = SOURCE / "fixtures" / "csv"


def without_timings(value):
    """A record without its wall-clock timings ("seconds"), which differ between two runs of one fit."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def csv_campaign_runs():
    """fixtures/csv as arrays, calibrated as its campaign.toml says (2 mm/V, 500 N/V; time column).
    Parsed with float(), correctly rounded as mrid's CSV reader is."""
    runs = []
    for milliamps in range(0, 1200, 100):
        name = f"run_{milliamps}mA.csv"
        with open(CSV_CAMPAIGN / name) as f:
            rows = list(csv.reader(f))[1:]
        columns = np.array([[float(cell) for cell in row] for row in rows])
        runs.append({"name": name, "t": columns[:, 0], "x": columns[:, 1] * 2.0,
                     "F": columns[:, 2] * 500.0, "current": milliamps / 1000})
    return runs


def test_fit_arrays_equals_the_cli_fit_json(tmp_path):
    run_cli("fit", CSV_CAMPAIGN, "-o", tmp_path / "cli", "--no-report", "-q")
    cli = read_json(tmp_path / "cli" / "fit.json")
    fit = mrid.fit_arrays(csv_campaign_runs(), name="synthetic-csv", stroke=(4.0, 4.0))
    fit.save(tmp_path / "py.json")
    python = read_json(tmp_path / "py.json")
    # Where the runs came from differs (a manifest, arrays); nothing else may.
    cli["campaign"].pop("source")
    python["campaign"].pop("source")
    assert without_timings(python) == without_timings(cli)
    assert fit.converged and fit.family == "boucwen"


def test_fit_arrays_with_a_rate_equals_with_times():
    runs = csv_campaign_runs()[:4]
    by_rate = [{**{k: v for k, v in r.items() if k != "t"}, "rate": 1000.0} for r in runs]
    # The 1000 Hz time column gives its rate to ~1e-13 (mean step of printed
    # times), so the two fits agree to far below the fit's own error; 1e-6
    # relative is a hundred times below its standard errors.
    a = mrid.fit_arrays(runs, stroke=(4.0, 4.0)).parameters
    b = mrid.fit_arrays(by_rate, stroke=(4.0, 4.0)).parameters
    for name in a:
        np.testing.assert_allclose(a[name]["values"], b[name]["values"], rtol=1e-6, atol=1e-9)


def test_fit_options_map_onto_the_cli_flags(tmp_path):
    flags = ["--cutoff-hz", "30", "--skip-cycles", "2", "--exclude", "0.5A", "--start", "c0=0.5"]
    run_cli("fit", BENCH, "-o", tmp_path, "--no-report", "-q", *flags)
    fit = mrid.fit(BENCH, cutoff_hz=30.0, skip_cycles=2, exclude=["0.5A"], start={"c0": 0.5})
    assert without_timings(fit.record) == without_timings(read_json(tmp_path / "fit.json"))
    assert fit.record["conditioning"]["cutoff_hz"] == 30.0


def test_another_family_equals_the_cli(tmp_path):
    run_cli("fit", BENCH, "-o", tmp_path, "--no-report", "-q", "--model", "tanh", "--runs", "1-6")
    fit = mrid.fit(BENCH, model="tanh", runs=["1-6"])
    assert fit.family == "tanh"
    assert without_timings(fit.record) == without_timings(read_json(tmp_path / "fit.json"))


def test_saved_fit_loads_back(tmp_path, bench_cli_fit):
    fit = mrid.load_fit(bench_cli_fit)
    assert fit.path == str(bench_cli_fit / "fit.json")
    fit.save(tmp_path)
    assert read_json(tmp_path / "fit.json") == read_json(bench_cli_fit / "fit.json")
    assert mrid.load_fit(tmp_path / "fit.json").record == fit.record


def test_parameters_carry_units_and_follow_the_joint_model(bench_cli_fit):
    fit = mrid.load_fit(bench_cli_fit)
    damper = fit.damper()
    parameters = fit.parameters
    assert list(parameters) == damper.parameter_names
    assert [p["unit"] for p in parameters.values()] == damper.parameter_units
    currents = parameters["alpha"]["current_a"]
    np.testing.assert_array_equal(currents, [r["current_a"] for r in fit.record["runs"]])
    for k, current in enumerate(currents):
        at = fit.parameters_at(current)
        for name, p in parameters.items():
            assert p["values"][k] == at[name]
    # alpha(I) is fit.json's cubic in the current (ascending powers).
    coefficients = fit.model["alpha_poly"]
    expected = sum(c * 1.1 ** j for j, c in enumerate(coefficients))
    assert fit.parameters_at(1.1)["alpha"] == pytest.approx(expected, rel=1e-12)  # summation order only


def signal():
    """2 s at 1 kHz: two sines of displacement [mm] and a current stepping 0.2 → 0.8 A."""
    t = np.arange(2001) / 1000.0
    x = 3.0 * np.sin(2 * np.pi * 3.0 * t) + 0.5 * np.sin(2 * np.pi * 11.0 * t)
    current = np.where(t < 1.0, 0.2, 0.8)
    return t, x, current


def test_simulate_equals_the_cli(tmp_path, bench_cli_fit):
    t, x, current = signal()
    with open(tmp_path / "in.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "x_mm", "current_a"])
        w.writerows([repr(float(a)), repr(float(b)), repr(float(c))] for a, b, c in zip(t, x, current))
    run_cli("simulate", bench_cli_fit, tmp_path / "in.csv", "-o", tmp_path / "out.csv", "-q")
    with open(tmp_path / "out.csv") as f:
        rows = list(csv.DictReader(f))
    cli_force = np.array([float(r["force_n"]) for r in rows])
    cli_z = np.array([float(r["z"]) for r in rows])
    fit = mrid.load_fit(bench_cli_fit)
    force = fit.simulate(t, x, current)
    # 17 significant digits read back exactly: the same doubles.
    np.testing.assert_array_equal(force, cli_force)
    np.testing.assert_array_equal(fit.damper().simulate(t, x, current)["z"], cli_z)


def test_step_equals_simulate(bench_cli_fit):
    t, x, current = signal()
    v = 2 * np.pi * (9.0 * np.cos(2 * np.pi * 3.0 * t) + 5.5 * np.cos(2 * np.pi * 11.0 * t))
    damper = mrid.load_fit(bench_cli_fit).damper()
    whole = damper.simulate(t, x, current, v=v)["force_n"]
    damper.reset()
    stepped = [damper.step(x[0], v[0], current[0], 0.0)]
    stepped += [damper.step(x[k], v[k], current[k], t[k] - t[k - 1]) for k in range(1, len(t))]
    # The C++ API's stated agreement: one step per sample interval either
    # way, dt from the times' differences (rounding of t[k] - t[k-1]).
    np.testing.assert_allclose(stepped, whole, rtol=0, atol=1e-9 * np.abs(whole).max())
    assert damper.state.shape == (1,) and damper.state_names == ["z"]


def test_tables_equal_the_cli(tmp_path, bench_cli_fit):
    run_cli("tables", bench_cli_fit, "-o", tmp_path, "--v-step", "2")
    cli = read_json(tmp_path / "tables.json")
    tables = mrid.load_fit(bench_cli_fit).tables(v_step=2)
    for axis in ("velocity_mm_s", "current_a", "force_n"):
        np.testing.assert_array_equal(tables[axis], cli["axes"][axis])
    for branch, suffix in (("accelerating", "accel"), ("decelerating", "decel")):
        np.testing.assert_array_equal(tables[f"force_{suffix}_n"], cli["forward"][branch]["force_n"])
        np.testing.assert_array_equal(tables[f"force_{suffix}_flags"], cli["forward"][branch]["flags"])
        np.testing.assert_array_equal(tables[f"current_{suffix}_a"], cli["inverse"][branch]["current_a"])
        np.testing.assert_array_equal(tables[f"current_{suffix}_saturation"], cli["inverse"][branch]["saturation"])
    stroke = cli["provenance"]["stroke"]
    assert tables["stroke"] == (stroke["frequency_hz"], stroke["amplitude_mm"])
    assert tables["force_accel_n"].shape == (len(tables["current_a"]), len(tables["velocity_mm_s"]))


def test_validate_equals_the_cli(tmp_path, bench_cli_fit):
    run_cli("validate", bench_cli_fit, BENCH, "-o", tmp_path, "-q", "--runs", "2-5")
    cli = read_json(tmp_path / "validation.json")
    fit = mrid.load_fit(bench_cli_fit / "fit.json")
    result = fit.validate(BENCH, runs=["2-5"])
    assert len(result["runs"]) == 4
    assert without_timings(result) == without_timings(cli)


def test_damper_reset_to_a_state(bench_cli_fit):
    damper = mrid.load_fit(bench_cli_fit).damper()
    damper.reset([0.5])
    damper.step(0.0, 0.0, 0.3, 0.0)
    assert damper.state[0] == 0.5  # the first sample after reset only evaluates the force there
    with pytest.raises(mrid.Error, match="state has 2 values; the boucwen model has 1"):
        damper.reset([0.0, 0.0])


# Errors: mrid.Error carries mrid's message (the file, the run, the option).

def test_missing_campaign_is_an_error_naming_it(tmp_path):
    with pytest.raises(mrid.Error, match=f"{tmp_path / 'nowhere'}: no such file or folder"):
        mrid.fit(tmp_path / "nowhere")


def test_option_out_of_range_is_the_flag_error():
    with pytest.raises(mrid.Error, match=r"mrid.fit\(\): --cycles: Value 0 not in range"):
        mrid.fit(BENCH, cycles=0)


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected keyword argument 'colour'.*cutoff_hz"):
        mrid.fit(BENCH, colour="red")
    with pytest.raises(TypeError, match="'robust' is a switch"):
        mrid.fit(BENCH, robust="yes")


def test_unknown_model_names_the_families():
    with pytest.raises(mrid.Error, match="model 'sprenger'.*is not a model family"):
        mrid.fit(BENCH, model="sprenger")


def test_bad_arrays_name_the_run_and_sample():
    runs = csv_campaign_runs()[:3]
    runs[1]["x"] = runs[1]["x"].copy()
    runs[1]["x"][5] = math.nan
    with pytest.raises(mrid.Error, match=r"run_100mA.csv: x \(displacement\): sample 5 \(0-based\) is nan"):
        mrid.fit_arrays(runs)
    runs = csv_campaign_runs()[:3]
    runs[2]["t"] = runs[2]["t"].copy()
    runs[2]["t"][100:] += 0.0005
    with pytest.raises(mrid.Error, match=r"run_200mA.csv: t \(time\) sample 100 .*differs from the typical step"):
        mrid.fit_arrays(runs)
    with pytest.raises(mrid.Error, match=r"run 1 \('a'\): no sample times and no sample rate"):
        mrid.fit_arrays([{"name": "a", "x": np.zeros(10), "F": np.zeros(10), "current": 0.0}])
    with pytest.raises(TypeError, match=r"runs\[0\]: unknown key 'force'"):
        mrid.fit_arrays([{"force": []}])


def test_not_a_fit_record_names_the_file(tmp_path):
    (tmp_path / "fit.json").write_text('{"tool": {}}')
    with pytest.raises(mrid.Error, match=f"{tmp_path / 'fit.json'}"):
        mrid.load_fit(tmp_path)
    (tmp_path / "empty").mkdir()
    with pytest.raises(mrid.Error, match=f"{tmp_path / 'empty'}: a folder without fit.json"):
        mrid.load_fit(tmp_path / "empty")


def test_bad_step_and_stroke_raise(bench_cli_fit):
    fit = mrid.load_fit(bench_cli_fit)
    damper = fit.damper()
    damper.reset()
    damper.step(0.0, 0.0, 0.5, 0.0)
    with pytest.raises(mrid.Error):
        damper.step(0.1, 1.0, 0.5, 0.0)  # dt must be > 0 after the first sample
    with pytest.raises(mrid.Error, match="--stroke '0.0,4.0'"):
        fit.tables(stroke=(0.0, 4.0))


def test_save_into_a_missing_folder_leaves_nothing(tmp_path, bench_cli_fit):
    fit = mrid.load_fit(bench_cli_fit)
    with pytest.raises(mrid.Error, match=str(tmp_path / "missing")):
        fit.save(tmp_path / "missing" / "fit.json")
    assert not (tmp_path / "missing").exists()


def test_stubs_cover_the_api():
    """The shipped type stubs name every public function, class, method and property."""
    import ast
    from pathlib import Path
    stubs = ast.parse((Path(mrid.__file__).parent / "__init__.pyi").read_text())
    assert (Path(mrid.__file__).parent / "py.typed").exists()
    top = {n.name for n in stubs.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert set(mrid.__all__) - {"__version__"} <= top
    for cls in (mrid.Fit, mrid.Damper):
        stub = next(n for n in stubs.body if isinstance(n, ast.ClassDef) and n.name == cls.__name__)
        members = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
        public = {name for name in dir(cls) if not name.startswith("_")}
        assert public == members, cls.__name__


def test_example_fits_a_folder_and_reports_a_missing_matplotlib(tmp_path):
    import subprocess
    import sys
    done = subprocess.run([sys.executable, SOURCE / "examples" / "fit_folder.py", BENCH, "--plot", tmp_path / "loops.png"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "boucwen model of campaign bench: parameters at the fitted currents" in done.stdout
    try:
        import matplotlib  # noqa: F401
        assert (tmp_path / "loops.png").exists()
    except ImportError:
        assert "matplotlib is not installed: no plot" in done.stdout
