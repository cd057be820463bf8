"""The Python package against the program: same bits, round trips, interrupts, errors.

Run by `.ci/run` after `pip install ./python`. With RHEODISK_BIN (the
`rheodisk` program) set, the time series is compared with the program's as
well; otherwise with `rheodisk.run_file`, which calls the same run function.
"""

import os
import signal
import subprocess
import threading

import numpy as np
import pytest

import rheodisk

# The default state point, short: 2500 steps at N = 1000.
SHORT = {"run": {"strain": 0.5, "transient": 0.1, "checkpoint_every": 0.25}}


@pytest.fixture
def sigint_raises():
    """Ctrl-C raises KeyboardInterrupt during the test, also when the test
    process inherited SIGINT ignored (a job started in the background),
    where Python leaves its handler out."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def short_config(**keywords):
    return rheodisk.make_config(SHORT, **keywords)


def test_default_point_gives_the_bits_of_rheodisk_run(tmp_path):
    cfg = short_config()
    sim = rheodisk.Simulation(cfg, progress=False)
    sim.relax()
    sim.run(strain=cfg["run"]["strain"])
    ours = sim.timeseries_csv()
    summary = rheodisk.run_file(cfg, tmp_path / "lib")
    assert summary["n"] == 1000
    assert (tmp_path / "lib" / "timeseries.csv").read_text() == ours
    program = os.environ.get("RHEODISK_BIN")
    if program:
        ron = tmp_path / "short.ron"
        ron.write_text(rheodisk.to_ron(cfg))
        subprocess.run(
            [program, "run", str(ron), "--out", str(tmp_path / "cli"), "--quiet"],
            check=True,
            capture_output=True,
        )
        assert (tmp_path / "cli" / "timeseries.csv").read_text() == ours
    df = sim.timeseries()
    assert len(df["strain"]) == ours.count("\n") - 1
    assert np.all(np.diff(np.asarray(df["strain"])) > 0)


def test_a_run_file_goes_to_ron_and_back():
    cfg = short_config(phi=0.85, potential=rheodisk.HarmonicAttractive(u=2e-3), seed=7)
    text = rheodisk.to_ron(cfg)
    assert "HarmonicAttractive" in text and "0.85" in text
    # to_ron stamps the program's version, as config.ron has it.
    back = rheodisk.from_ron(text)
    assert back.pop("program_version") == rheodisk.__version__
    assert cfg.pop("program_version") is None
    assert back == cfg
    assert rheodisk.from_ron(rheodisk.to_ron(back)) == dict(back, program_version=rheodisk.__version__)


def test_a_state_continues_bit_for_bit_in_a_new_simulation():
    cfg = short_config(n=256)
    a = rheodisk.Simulation(cfg, progress=False)
    a.run(steps=400)
    state = a.state()
    assert any(isinstance(v, np.ndarray) for v in state.values())
    b = rheodisk.Simulation(cfg, state=state, progress=False)
    a.run(steps=600)
    b.run(steps=600)
    assert a.steps == b.steps == 1000
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities)
    # b's samples are a's after the state.
    ta, tb = a.timeseries(), b.timeseries()
    k = len(tb["strain"])
    for col in ("sigma", "pressure", "z", "energy_potential"):
        assert np.array_equal(np.asarray(ta[col])[-k:], np.asarray(tb[col])), col


def test_ctrl_c_stops_between_chunks_and_the_run_resumes_to_the_same_bits(sigint_raises):
    cfg = short_config()
    total = 40_000
    ref = rheodisk.Simulation(cfg, progress=False)
    ref.run(steps=total)
    sim = rheodisk.Simulation(cfg, progress=False)
    sim.relax()
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run(steps=total)
    timer.cancel()
    done = sim.steps
    assert 0 < done < total
    sim.run(steps=total - done)
    assert sim.timeseries_csv() == ref.timeseries_csv()
    assert np.array_equal(sim.positions, ref.positions)


def test_ctrl_c_stops_run_file_at_a_checkpoint_and_resume_gives_the_same_bits(tmp_path, sigint_raises):
    # 25 000 steps at N = 1000 (5000 samples), a checkpoint every 1250 steps.
    cfg = rheodisk.make_config(
        {"run": {"strain": 5.0, "transient": 1.0, "checkpoint_every": 0.25}}
    )
    rheodisk.run_file(cfg, tmp_path / "whole")
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt, match="interrupted at step"):
        rheodisk.run_file(cfg, tmp_path / "part")
    timer.cancel()
    part = tmp_path / "part"
    assert not (part / "summary.json").exists()
    done = len((part / "timeseries.csv").read_text().splitlines()) - 1
    assert 0 < done < 5000
    summary = rheodisk.resume(part)
    assert summary["steps"] == 25_000
    whole = tmp_path / "whole"
    assert (part / "timeseries.csv").read_text() == (whole / "timeseries.csv").read_text()


def test_arrays_are_the_disks_in_their_initial_order():
    sim = rheodisk.Simulation(short_config(n=400), progress=False)
    sim.run(steps=200)
    a = sim.arrays()
    lx, ly, offset = a["box"]
    assert a["pos"].shape == (400, 2) and a["velocity"].shape == (400, 2)
    assert np.all((a["pos"] >= 0) & (a["pos"] < [lx, ly]))
    # Bidisperse 50:50, size ratio 1.4.
    assert sorted(set(np.round(a["diameter"], 12))) == [1.0, 1.4]
    assert abs(offset) <= lx
    # Lab velocity = peculiar + gammadot y x.
    rate = sim.config["shear_rate"]
    stream = a["velocity_lab"][:, 0] - a["velocity"][:, 0]
    assert np.allclose(stream, rate * a["pos"][:, 1], rtol=1e-12, atol=1e-15)
    assert np.array_equal(a["velocity_lab"][:, 1], a["velocity"][:, 1])
    # Reading twice gives the same copy.
    b = sim.arrays()
    assert np.array_equal(a["pos"], b["pos"])
    assert np.array_equal(sim.positions, a["pos"])


def test_bad_values_name_the_field_the_value_and_what_is_allowed(tmp_path):
    with pytest.raises(rheodisk.ConfigError) as e:
        rheodisk.Simulation(phi=1.5)
    assert "phi" in str(e.value) and "1.5" in str(e.value)
    with pytest.raises(rheodisk.ConfigError) as e:
        rheodisk.Simulation(potential=rheodisk.HarmonicAttractive(u=-1.0))
    assert "-1" in str(e.value)
    with pytest.raises(rheodisk.ConfigError) as e:
        rheodisk.Simulation(temperature=1.0)
    assert "temperature" in str(e.value) and "allowed" in str(e.value)
    sim = rheodisk.Simulation(short_config(n=64), progress=False)
    with pytest.raises(rheodisk.ConfigError):
        sim.run(strain=-1.0)
    with pytest.raises(rheodisk.ConfigError):
        sim.run(strain=1.0, steps=5)
    program = os.environ.get("RHEODISK_BIN")
    if program:
        # The program says the same.
        bad = tmp_path / "bad.ron"
        bad.write_text(_ron_with_phi(1.5))
        out = subprocess.run(
            [program, "run", str(bad), "--out", str(tmp_path / "bad")],
            capture_output=True,
            text=True,
        )
        assert out.returncode != 0
        with pytest.raises(rheodisk.ConfigError) as e:
            rheodisk.Simulation(str(bad))
        assert str(e.value) in out.stderr, (str(e.value), out.stderr)


def test_wrong_array_shapes_and_dtypes_raise_naming_the_array():
    # fit: one value a point, real numbers, equal lengths.
    rates, stresses = np.array([1e-4, 1e-3, 1e-2]), np.array([1e-3, 2e-3, 5e-3])
    with pytest.raises(ValueError) as e:
        rheodisk.fit(rates.reshape(3, 1), stresses)
    assert "gammadot" in str(e.value) and "(3, 1)" in str(e.value)
    with pytest.raises(TypeError) as e:
        rheodisk.fit(rates, np.array(["a", "b", "c"]))
    assert "sigma" in str(e.value) and "dtype" in str(e.value)
    with pytest.raises(TypeError) as e:
        rheodisk.fit(rates, np.array(["1e-3", "2e-3", "5e-3"]))
    assert "sigma" in str(e.value) and "dtype" in str(e.value)
    with pytest.raises(TypeError) as e:
        rheodisk.fit(rates, np.array([1e-3, "2e-3", 5e-3], dtype=object))
    assert "sigma" in str(e.value)
    # An object column of numbers (pandas' nullable floats) is the same data.
    as_objects = rheodisk.fit(rates, stresses.astype(object), model="bingham")
    assert as_objects["params"] == rheodisk.fit(rates, stresses, model="bingham")["params"]
    with pytest.raises(TypeError) as e:
        rheodisk.fit(rates, stresses, np.array([True, False, True]))
    assert "err" in str(e.value)
    with pytest.raises(ValueError) as e:
        rheodisk.fit(rates, stresses[:2])
    assert "2 stresses" in str(e.value)
    # A state: one row a disk, of the engine's shapes and dtypes.
    sim = rheodisk.Simulation(short_config(n=64), progress=False)
    good = sim.state()
    n = len(good["particles"]["pos"])
    bad_cases = [
        ("pos", np.zeros((n, 3)), ValueError, f"({n}, 3)"),
        ("vel", np.zeros((n - 1, 2)), ValueError, f"({n - 1}, 2)"),
        ("diameter", np.ones((n, 1)), ValueError, f"({n}, 1)"),
        ("mass", np.array(["1"] * n), TypeError, "dtype"),
        ("id", np.arange(n, dtype=float), TypeError, "integers"),
    ]
    for key, value, kind, shown in bad_cases:
        state = sim.state()
        state["particles"][key] = value
        with pytest.raises(kind) as e:
            rheodisk.Simulation(short_config(n=64), state=state, progress=False)
        assert f"['{key}']" in str(e.value) and shown in str(e.value), str(e.value)
    with pytest.raises(TypeError):
        rheodisk.Simulation(short_config(n=64), state=[1, 2], progress=False)
    # The good state still goes in.
    again = rheodisk.Simulation(short_config(n=64), state=good, progress=False)
    np.testing.assert_array_equal(again.positions, sim.positions)


def _ron_with_phi(phi):
    """The default run file's RON with another phi (to_ron would refuse a bad one)."""
    good = rheodisk.default_config()
    text = rheodisk.to_ron(good)
    old = f"phi: {good['system']['phi']}"
    assert old in text
    return text.replace(old, f"phi: {phi}")


def test_fit_gives_the_parameters_of_a_known_herschel_bulkley_curve():
    rate = np.logspace(-5, -1, 12)
    sigma = 1e-3 + 0.2 * rate**0.5
    err = 0.01 * sigma
    out = rheodisk.fit(rate, sigma, err, model="herschel-bulkley")
    p = out["params"]
    assert abs(p["sigma_y"] / 1e-3 - 1) < 1e-6
    assert abs(p["n"] - 0.5) < 1e-6
    assert out["flags"] == []
    table = {"gammadot": rate, "sigma": sigma, "sigma_err": err}
    assert rheodisk.fit(table, model="hb")["params"] == p
    with pytest.raises(rheodisk.ConfigError):
        rheodisk.fit(rate, sigma[:-1])
    with pytest.raises(rheodisk.ConfigError):
        rheodisk.fit(rate, sigma, model="no-such-model")


def test_the_quickstart_notebook_runs(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "..", "examples", "quickstart.ipynb")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    assert (tmp_path / "quickstart.png").stat().st_size > 10_000
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors


TINY_CAMPAIGN = """(
    name: "pytiny",
    description: "two chains of two rates, N = 100",
    base: (
        relax: Some((force_tolerance: 1e-4, max_steps: 5000, dt: 0.05)),
        run: (sample_every: 0.02, blocks: 8, checkpoint_every: 0.1),
    ),
    grids: [(phi: [0.82], u: [0.0, 2e-3], gammadot: [1e-2, 5e-3], n: [100], seeds: [1])],
    strain: [(min_rate: 0.0, strain: 1.0, transient: 0.5, chained_transient: 0.25)],
    jobs: 1,
)"""


def test_a_campaign_from_python_gives_the_table_of_rheodisk_sweep(tmp_path):
    table = rheodisk.sweep(TINY_CAMPAIGN, tmp_path / "py", jobs=2, progress=False)
    assert len(table["phi"]) == 4
    assert sorted(set(np.asarray(table["u"]))) == [0.0, 2e-3]
    # Again: every point is finished, nothing runs, the same table.
    again = rheodisk.sweep(tmp_path / "py", progress=False)
    for col in ("sigma", "z", "pressure"):
        assert np.array_equal(np.asarray(table[col]), np.asarray(again[col])), col
    program = os.environ.get("RHEODISK_BIN")
    if program:
        ron = tmp_path / "tiny.ron"
        ron.write_text(TINY_CAMPAIGN)
        subprocess.run(
            [program, "sweep", str(ron), "--out", str(tmp_path / "cli"), "--quiet"],
            check=True,
            capture_output=True,
        )
        cli = rheodisk.read_table(tmp_path / "cli" / "table.csv")
        for col in ("sigma", "z", "pressure", "steps"):
            assert np.array_equal(np.asarray(table[col]), np.asarray(cli[col])), col
    # The figure data of the table: flow-curve fits of both curves.
    a = rheodisk.analyse(tmp_path / "py")
    curves = a["fits"]["fig1a_flow_curves_fixed_phi"]
    assert a["fits"]["table"]["rows"] == 4
    assert "skipped" in curves or len(curves["curves"]) == 2
    assert any(r["key"] == "phi_J" for r in a["validation"]["rows"])
    files = rheodisk.figures(tmp_path / "py", tmp_path / "fig")
    assert any(f.endswith("fits.json") for f in files)
    with pytest.raises(rheodisk.ConfigError):
        rheodisk.sweep("no-such-preset", tmp_path / "x", progress=False)
    with pytest.raises(rheodisk.ConfigError):
        rheodisk.sweep(TINY_CAMPAIGN, tmp_path / "y", jobs=0, progress=False)


def test_observers_get_every_sample_once_and_builder_values_reach_the_run_file():
    sim = rheodisk.Simulation(
        short_config(n=128),
        damping=rheodisk.OverlapDamping(b=1.0),
        boundary=rheodisk.LeesEdwards(),
        progress=False,
    )
    assert sim.config["damping"] == {"Overlap": {"b": 1.0}}
    seen = []
    sim.CHUNK_ATOM_STEPS = 128 * 50  # several chunks
    sim.run(steps=1000, on_samples=lambda s, rows: seen.append(np.asarray(rows["strain"])))
    assert len(seen) > 1
    got = np.concatenate(seen)
    assert np.array_equal(got, np.asarray(sim.timeseries()["strain"]))
    walls = rheodisk.make_config(boundary=rheodisk.Walls(thickness=3.0),
                                 stages=[{"drive": {"Rate": 1e-3}, "strain": 1.0}])
    assert walls["boundary"] == {"Walls": {"thickness": 3.0, "mass": None}}
    with pytest.raises(rheodisk.ConfigError):
        rheodisk.make_config(boundary=rheodisk.Walls(thickness=3.0))  # walls need stages


def test_a_langevin_thermostat_from_python_holds_the_temperature():
    temperature = 1e-3
    sim = rheodisk.Simulation(
        n=400,
        phi=0.3,
        potential=rheodisk.HarmonicAttractive(u=0.0),
        damping=rheodisk.NoDamping(),
        shear_rate=1e-3,
        relax=None,
        thermostat=rheodisk.Langevin(temperature=temperature, friction=1.0),
        progress=False,
    )
    # Ten friction times to equilibrate, then the mean over forty states a
    # friction time apart (each an independent draw of the peculiar
    # velocities: kinetic temperature's relative error about 0.07 / sqrt(40)).
    sim.run(steps=50)
    kinetic = []
    for _ in range(40):
        sim.run(steps=5)
        kinetic.append(sim.temperatures()[0])
    ratio = np.mean(kinetic) / temperature
    assert abs(ratio - 1.0) < 0.05, ratio
    with pytest.raises(rheodisk.ConfigError, match="thermostat"):
        rheodisk.make_config(thermostat=rheodisk.Langevin(temperature=-1.0, friction=1.0))
    with pytest.raises(rheodisk.ConfigError, match="friction"):
        rheodisk.make_config(thermostat=rheodisk.Dpd(temperature=1e-3, friction=0.0))


def test_the_energy_ledger_gives_columns_that_close_the_balance():
    sim = rheodisk.Simulation(
        n=300,
        shear_rate=1e-2,
        dt=0.1,
        sample_every=0.05,
        energy_ledger=True,
        progress=False,
    )
    sim.run(strain=1.5)
    df = sim.timeseries()
    for column in ("work_in", "dissipated", "heat_in"):
        assert column in df, list(df)
    # Running totals: the dissipated energy only grows.
    assert np.all(np.diff(np.asarray(df["dissipated"])) > 0)
    # Over the last strain unit: (work - [E]) / dissipated, the scheme's
    # gap of about 0.2 % at dt 0.1 away from 1.
    late = df[df["strain"] >= 0.5]
    first, last = late.iloc[0], late.iloc[-1]
    stored = lambda r: r["energy_potential"] + r["energy_kinetic"]
    closed = ((last["work_in"] - first["work_in"]) - (stored(last) - stored(first))) / (
        last["dissipated"] - first["dissipated"]
    )
    assert abs(closed - 1.0) < 0.01, closed
    plain = rheodisk.Simulation(n=300, shear_rate=1e-2, progress=False)
    plain.run(steps=10)
    assert "work_in" not in plain.timeseries()


def staged_config(**keywords):
    """200 disks: steady shear, then one cycle of oscillatory shear; local
    profiles and a trajectory."""
    return rheodisk.make_config(
        {
            "system": {"n": 200},
            "shear_rate": 1e-2,
            "stages": [
                {"drive": {"Rate": 1e-2}, "strain": 0.4},
                {"drive": {"Oscillatory": {"amplitude": 0.02, "omega": 2 * np.pi / 100}}, "time": 100.0},
            ],
            "run": {
                "sample_every": 0.01,
                "blocks": 4,
                "checkpoint_every": 0.2,
                "profile_slabs": 5,
                "trajectory": {"every": 0.1, "format": "Gsd", "contacts": False},
            },
        },
        **keywords,
    )


def test_a_simulation_with_stages_and_a_trajectory_writes_the_files_of_run_file(tmp_path):
    cfg = staged_config()
    sim = rheodisk.Simulation(cfg, out=tmp_path / "sim", progress=False)
    sim.run(steps=123)
    sim.run()  # the rest of the schedule
    assert sim.steps == sim.total_steps == 200 + 500
    ours = sim.finish()
    theirs = rheodisk.run_file(cfg, tmp_path / "file")
    for name in ["timeseries.csv", "profiles.csv", "profile.csv", "trajectory.gsd", "oscillation.csv"]:
        a = (tmp_path / "sim" / name).read_bytes()
        b = (tmp_path / "file" / name).read_bytes()
        assert a == b, name
    assert ours["sigma"] == theirs["sigma"]
    assert [s["kind"] for s in ours["stages"]] == [s["kind"] for s in theirs["stages"]] == ["rate", "oscillatory"]
    df = sim.timeseries()
    assert list(np.unique(np.asarray(df["stage"]))) == [0, 1]
    with pytest.raises(rheodisk.ConfigError, match="stages"):
        sim.run(steps=10)


def test_a_trajectory_without_a_folder_is_refused_naming_the_field():
    sim = rheodisk.Simulation(staged_config(), progress=False)
    with pytest.raises(rheodisk.ConfigError, match="run.trajectory"):
        sim.run(steps=10)


def test_a_simulation_starts_from_a_trajectory_frame_as_rheodisk_run_does(tmp_path):
    prep = rheodisk.make_config(
        {
            "system": {"n": 120},
            "run": {"strain": 0.3, "transient": 0.1, "blocks": 4,
                    "trajectory": {"every": 0.1, "format": "Gsd", "contacts": False}},
        }
    )
    rheodisk.run_file(prep, tmp_path / "prep")
    start = {"start": str(tmp_path / "prep" / "trajectory.gsd"), "start_frame": 1}
    cfg = rheodisk.make_config(dict(SHORT, **start))
    sim = rheodisk.Simulation(cfg, out=tmp_path / "sim", progress=False)
    sim.run()
    assert len(sim.positions) == 120, "the disks of the file, not a fresh packing of the run file's n"
    sim.finish()
    rheodisk.run_file(cfg, tmp_path / "file")
    for name in ["timeseries.csv", "summary.json"]:
        a = (tmp_path / "sim" / name).read_text()
        b = (tmp_path / "file" / name).read_text()
        if name == "summary.json":
            a, b = json_without_times(a), json_without_times(b)
        assert a == b, name


def json_without_times(text):
    import json

    d = json.loads(text)
    d.pop("wall_seconds", None)
    return d
