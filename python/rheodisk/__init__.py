"""rheodisk from Python: shear attractive soft disks, measure and fit their rheology.

The same engine as the ``rheodisk`` program (the Rust crates, no second
engine, no subprocess)::

    import rheodisk
    sim = rheodisk.Simulation(n=1000, phi=0.82, potential=rheodisk.HarmonicAttractive(u=2e-4),
                              shear_rate=1e-3, seed=1)
    sim.relax()
    sim.run(strain=10.0)
    df = sim.timeseries()        # pandas DataFrame (a dict of numpy arrays without pandas)
    sim.positions                # numpy (N, 2) array, a copy

A run file is a dict here: the fields of the RON run file (``rheodisk run
--print-config``), enums as ``{"Variant": {...}}`` (``"LeesEdwards"`` for a
unit variant). ``from_ron`` / ``to_ron`` convert, ``read_config`` reads a
file. Bad values raise :class:`ConfigError` with the message of the command
line: the field, the value and what is allowed.

Pair potentials are Rust types (the pair loop stays compiled); a potential
written in Python is not supported. docs/python.md shows how to add a Rust
potential and expose it here.
"""

from __future__ import annotations

import json
import numbers
import os
import sys
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _rheodisk
from ._rheodisk import ConfigError, RunError

__version__ = _rheodisk.VERSION

__all__ = [
    "ConfigError",
    "RunError",
    "HarmonicAttractive",
    "Hertzian",
    "OverlapDamping",
    "FullRangeDamping",
    "NoDamping",
    "LeesEdwards",
    "Walls",
    "Langevin",
    "Dpd",
    "NoThermostat",
    "Simulation",
    "default_config",
    "from_ron",
    "to_ron",
    "read_config",
    "make_config",
    "run_file",
    "resume",
    "fit",
    "sweep",
    "read_table",
    "analyse",
    "figures",
]

Config = Dict[str, Any]


def HarmonicAttractive(u: float, eps: float = 1.0) -> Config:
    """Eq. 1 of the study: harmonic repulsion with an attractive shell of width ``2 u d_ij``."""
    return {"HarmonicAttractive": {"u": float(u), "eps": float(eps)}}


def Hertzian(eps: float = 1.0) -> Config:
    """Hertzian repulsion ``eps (1 - r/d)^(5/2)``, no attraction."""
    return {"Hertzian": {"eps": float(eps)}}


def OverlapDamping(b: float = 2.0) -> Config:
    """Normal damping ``b`` while disks overlap (the study's)."""
    return {"Overlap": {"b": float(b)}}


def FullRangeDamping(b: float = 2.0) -> Config:
    """Normal damping ``b`` over the whole interaction range."""
    return {"FullRange": {"b": float(b)}}


def NoDamping() -> str:
    """No pair damping."""
    return "None"


def LeesEdwards() -> str:
    """Lees-Edwards boundaries at the imposed rate (the default box)."""
    return "LeesEdwards"


def Walls(thickness: float, mass: Optional[float] = None) -> Config:
    """Rough walls cut from the packing, periodic in x; a run between walls
    needs ``stages`` (docs/shear-bands.md)."""
    return {"Walls": {"thickness": float(thickness), "mass": None if mass is None else float(mass)}}


def Langevin(temperature: float, friction: float) -> Config:
    """Langevin thermostat on the peculiar velocities (docs/thermostat.md)."""
    return {"Langevin": {"temperature": float(temperature), "friction": float(friction)}}


def Dpd(temperature: float, friction: float, cutoff: Optional[float] = None) -> Config:
    """The DPD thermostat: pairwise and momentum conserving, weight
    ``1 - r/r_c`` up to ``cutoff`` (default: each pair's interaction range)."""
    return {
        "Dpd": {
            "temperature": float(temperature),
            "friction": float(friction),
            "cutoff": None if cutoff is None else float(cutoff),
        }
    }


def NoThermostat() -> str:
    """No thermostat (the default: athermal)."""
    return "None"


def default_config() -> Config:
    """The built-in default run file (phi 0.82, u 2e-4, N 1000, gammadot 1e-3)."""
    return json.loads(_rheodisk.default_config_json())


def from_ron(text: str) -> Config:
    """A RON run file (the text) as a dict; validated."""
    return json.loads(_rheodisk.ron_to_json(text))


def to_ron(config: Config) -> str:
    """A run-file dict as RON text, as ``rheodisk run`` writes ``config.ron``
    (with this version in ``program_version``); validated."""
    return _rheodisk.json_to_ron(json.dumps(config))


def read_config(path: Union[str, os.PathLike]) -> Config:
    """Reads a RON run file."""
    with open(path, encoding="utf-8") as f:
        return from_ron(f.read())


# Keyword arguments of Simulation and make_config: where they go in the run file.
_KEYWORDS = {
    "n": ("system", "n"),
    "phi": ("system", "phi"),
    "aspect": ("system", "aspect"),
    "potential": ("potential",),
    "damping": ("damping",),
    "shear_rate": ("shear_rate",),
    "dt": ("integrator", "dt"),
    "scheme": ("integrator", "scheme"),
    "threads": ("integrator", "threads"),
    "solve_tolerance": ("integrator", "solve_tolerance"),
    "relax": ("relax",),
    "seed": ("seed",),
    "sample_every": ("run", "sample_every"),
    "boundary": ("boundary",),
    "stages": ("stages",),
    "box_inertia": ("box_inertia",),
    "thermostat": ("thermostat",),
    "energy_ledger": ("run", "energy_ledger"),
}


def _merge(base: Config, update: Config) -> Config:
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict) and key not in (
            "potential",
            "damping",
            "thermostat",
        ):
            _merge(base[key], value)
        else:
            base[key] = value
    return base


def make_config(config: Union[None, str, os.PathLike, Config] = None, **keywords: Any) -> Config:
    """A complete, validated run file: the default, updated by ``config``
    (a dict, RON text or the path of a RON file) and then by the keywords
    (``n``, ``phi``, ``aspect``, ``potential``, ``damping``, ``shear_rate``,
    ``dt``, ``scheme``, ``threads``, ``solve_tolerance``, ``relax``, ``seed``,
    ``sample_every``, ``boundary``, ``stages``, ``box_inertia``, ``thermostat``,
    ``energy_ledger``)."""
    cfg = default_config()
    if isinstance(config, os.PathLike) or (
        isinstance(config, str) and "\n" not in config and os.path.isfile(config)
    ):
        cfg = read_config(config)
    elif isinstance(config, str):
        cfg = from_ron(config)
    elif isinstance(config, dict):
        _merge(cfg, json.loads(json.dumps(config)))
    elif config is not None:
        raise ConfigError(
            f"config = {config!r}: a dict, RON text or the path of a RON file"
        )
    for key, value in keywords.items():
        if key not in _KEYWORDS:
            raise ConfigError(
                f"{key} = {value!r}: not a keyword of Simulation (allowed: {', '.join(_KEYWORDS)};"
                " other fields through config=dict)"
            )
        *parents, last = _KEYWORDS[key]
        node = cfg
        for p in parents:
            node = node[p]
        node[last] = value
    # Validates, and raises ConfigError with the field named.
    _rheodisk.json_to_ron(json.dumps(cfg))
    return cfg


def _to_arrays(value: Any) -> Any:
    """JSON values with lists of numbers as numpy arrays."""
    if isinstance(value, dict):
        return {k: _to_arrays(v) for k, v in value.items()}
    if isinstance(value, list) and value and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    ):
        return np.asarray(value)
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, list) and v and all(isinstance(x, (int, float)) for x in v) for v in value)
        and len({len(v) for v in value}) == 1
    ):
        return np.asarray(value)
    if isinstance(value, list):
        return [_to_arrays(v) for v in value]
    return value


def _to_json(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _vector(name: str, values: Any) -> np.ndarray:
    """``values`` as a 1-D float array; TypeError naming ``name`` for values
    that are not real numbers, ValueError for another shape."""
    a = np.asarray(values)
    # Object columns of real numbers (pandas' nullable floats without a
    # missing value) convert; text, even of digits, and booleans do not.
    numbers_in_objects = a.dtype.kind == "O" and all(
        isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in a.flat
    )
    if a.dtype.kind not in "iuf" and not numbers_in_objects:
        raise TypeError(f"{name}: dtype {a.dtype}; allowed: real numbers (int or float)")
    if a.ndim != 1:
        raise ValueError(f"{name}: shape {a.shape}; allowed: one value a point, shape (n,)")
    return a.astype(float)


# The disk arrays of a state: name, columns (0 for one value a disk).
_STATE_ARRAYS = (("pos", 2), ("vel", 2), ("correction", 2), ("diameter", 0), ("mass", 0), ("id", 0))


def _check_state(state: Any) -> None:
    """A state's disk arrays have one row a disk, of the shape and dtype the
    engine reads; TypeError or ValueError naming the array otherwise."""
    if not isinstance(state, dict) or not isinstance(state.get("particles"), dict):
        raise TypeError(
            f"state: {type(state).__name__}; allowed: a dict with 'particles' (Simulation.state())"
        )
    particles = state["particles"]
    pos = np.asarray(particles.get("pos", []))
    n = len(pos)
    for key, columns in _STATE_ARRAYS:
        if key not in particles:
            continue
        a = np.asarray(particles[key])
        name = f"state['particles']['{key}']"
        if a.size and a.dtype.kind not in "iuf":
            raise TypeError(f"{name}: dtype {a.dtype}; allowed: real numbers")
        if key == "correction" and a.size == 0:
            continue
        shape = (n, columns) if columns else (n,)
        if a.shape != shape:
            allowed = f"(N, {columns})" if columns else "(N,)"
            raise ValueError(
                f"{name}: shape {a.shape}; allowed: {allowed} with N = {n}, the disks of 'pos'"
            )
        if key == "id" and a.dtype.kind not in "iu":
            raise TypeError(f"{name}: dtype {a.dtype}; allowed: integers")
    force = np.asarray(state.get("force", []))
    if force.size and force.shape != (n, 2):
        raise ValueError(
            f"state['force']: shape {force.shape}; allowed: (N, 2) with N = {n}, or empty"
        )


def _frame(cols: Dict[str, np.ndarray]):
    """Columns as a pandas DataFrame, or the dict itself without pandas."""
    try:
        import pandas as pd
    except ImportError:
        return cols
    return pd.DataFrame(cols)


class _Progress:
    """tqdm if installed (tqdm.auto: notebooks too), else a line on stderr."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.bar = total, 0, None
        self.enabled = enabled
        if not enabled:
            return
        try:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, unit="step", unit_scale=True, desc="rheodisk")
        except ImportError:
            self.bar = None

    def update(self, steps: int) -> None:
        self.done += steps
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(steps)
        else:
            sys.stderr.write(f"\rrheodisk: {self.done}/{self.total} steps ({100 * self.done / self.total:.0f} %)")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            sys.stderr.write("\n")


class Simulation:
    """One state point: the run ``rheodisk run`` makes of the same run file.

    ``Simulation(config=None, *, state=None, out=None, progress=True, **keywords)``:
    ``config`` and the keywords as in :func:`make_config`; ``state`` a
    saved state (:meth:`state`, or a checkpoint's) that the simulation
    continues bit for bit. The packing is built (and relaxed by FIRE if the
    run file says so), or the run file's ``start`` read, by :meth:`relax`
    or on the first use.

    The run file's ``stages`` are run in order, with their drives; its
    outputs too: samples every ``run.sample_every`` strain (:meth:`timeseries`,
    the same numbers as ``timeseries.csv`` of ``rheodisk run``), local
    profiles with ``run.profile_slabs``. With ``out``, the simulation writes
    the run folder ``rheodisk run`` writes (``config.ron``, checkpoints,
    ``timeseries.csv``, ``profiles.csv``, the trajectory of
    ``run.trajectory``, and ``summary.json`` at :meth:`finish`), the same
    files and bits; ``run.trajectory`` needs ``out`` (a ``ConfigError``
    says so otherwise).
    """

    #: Work per call into the engine (atom-steps): a Ctrl-C takes effect
    #: after at most this much (about 0.2 s at 40 ns per atom-step).
    CHUNK_ATOM_STEPS = 5_000_000

    def __init__(
        self,
        config: Union[None, str, os.PathLike, Config] = None,
        *,
        state: Optional[Dict[str, Any]] = None,
        out: Union[None, str, os.PathLike] = None,
        progress: bool = True,
        **keywords: Any,
    ):
        self.config: Config = make_config(config, **keywords)
        if state is not None:
            _check_state(state)
        state_json = None if state is None else json.dumps(_to_json(state))
        self.out = None if out is None else os.fspath(out)
        self._engine = _rheodisk.Engine(json.dumps(self.config), state_json, self.out)
        self.progress = progress

    def relax(self) -> Optional[Dict[str, float]]:
        """Builds the packing and relaxes it (FIRE, ``relax`` of the run file);
        returns FIRE's steps and final max force (``None`` without FIRE)."""
        info = self._engine.build()
        return None if info is None else {"steps": info[0], "max_force": info[1]}

    def run(self, strain: Optional[float] = None, *, steps: Optional[int] = None,
            progress: Optional[bool] = None, on_samples=None) -> None:
        """Shears by ``strain`` (rounded to whole steps) or ``steps`` steps;
        with neither, runs the rest of the run file's schedule (its stages,
        or ``run.strain``). A run without stages may go past ``run.strain``
        (it is lengthened); one with stages ends with its last stage.

        The interpreter lock is released while the engine works. Ctrl-C
        raises ``KeyboardInterrupt`` after the current chunk of steps; the
        state is then intact, and ``run`` continues it to the same bits.

        ``on_samples(sim, rows)``, if given, is called after every chunk with
        the samples of that chunk (a DataFrame, or a dict of arrays without
        pandas): a Python observer that costs nothing per step."""
        if strain is not None and steps is not None:
            raise ConfigError(f"strain = {strain!r}, steps = {steps!r}: give one of them, or neither")
        if strain is None and steps is None:
            total = self._engine.total_steps() - self._engine.steps()
            if total <= 0:
                return
        elif steps is not None:
            if int(steps) != steps or steps <= 0:
                raise ConfigError(f"steps = {steps!r}: must be a whole number > 0")
            total = int(steps)
        else:
            total = self._engine.steps_for_strain(float(strain))
        self._engine.build()
        n = max(1, int(self.config["system"]["n"]))
        per = self._engine.steps_per_sample()
        chunk = max(1, self.CHUNK_ATOM_STEPS // n)
        chunk = max(per, chunk - chunk % per)
        bar = _Progress(total, self.progress if progress is None else progress)
        try:
            done = 0
            while done < total:
                k = min(chunk, total - done)
                new = self._engine.advance(k)
                done += k
                bar.update(k)
                if on_samples is not None and new > 0:
                    cols = {name: col[-new:] for name, col in self._engine.columns()}
                    on_samples(self, _frame(cols))
        finally:
            bar.close()

    def finish(self) -> Dict[str, Any]:
        """The summary of the samples so far (steady-state means with block
        errors over the window, as ``summary.json``); with ``out`` also
        written there. Ask it at the end of the schedule for the summary
        ``rheodisk run`` gives."""
        return json.loads(self._engine.finish())

    @property
    def steps(self) -> int:
        """Steps done (FIRE not counted)."""
        return self._engine.steps()

    @property
    def total_steps(self) -> int:
        """Steps of the run file's schedule (its stages, or ``run.strain``)."""
        return self._engine.total_steps()

    @property
    def strain(self) -> float:
        """The box strain."""
        return self._engine.strain()

    def timeseries(self):
        """The samples as a pandas DataFrame (columns of ``timeseries.csv``),
        or a dict of numpy arrays when pandas is not installed."""
        return _frame(dict(self._engine.columns()))

    def temperatures(self) -> Tuple[float, float]:
        """Kinetic and configurational temperature of the current state,
        ``(t_kin, t_conf)``: the peculiar velocities' ``sum m c^2 / (2 (N - 1))``
        and ``sum |F|^2 / sum lap U`` (docs/thermostat.md)."""
        return self._engine.temperatures()

    def timeseries_csv(self) -> str:
        """The samples as the text of ``timeseries.csv``."""
        return self._engine.timeseries_csv()

    def arrays(self) -> Dict[str, Any]:
        """The disks in their initial order, copies: ``pos`` (N, 2),
        ``velocity`` (N, 2, peculiar: lab minus the streaming velocity
        ``gammadot y`` along x), ``velocity_lab``, ``force`` (the last step's),
        ``diameter``, ``mass`` (N,) and ``box`` ``(L_x, L_y, offset)``."""
        return self._engine.arrays()

    @property
    def positions(self) -> np.ndarray:
        """Positions (N, 2) in the box, initial order; a copy."""
        return self._engine.positions()

    @property
    def velocities(self) -> np.ndarray:
        """Peculiar velocities (N, 2), initial order; a copy."""
        return self.arrays()["velocity"]

    @property
    def diameters(self) -> np.ndarray:
        """Diameters (N,), initial order; a copy."""
        return self.arrays()["diameter"]

    def state(self) -> Dict[str, Any]:
        """The full state (what a checkpoint holds), numeric lists as numpy
        arrays: ``Simulation(config, state=s)`` continues it bit for bit."""
        return _to_arrays(json.loads(self._engine.state_json()))

    def to_ron(self) -> str:
        """The run file as RON."""
        return to_ron(self.config)

    def __repr__(self) -> str:
        s = self.config["system"]
        return (
            f"Simulation(n={s['n']}, phi={s['phi']}, potential={self.config['potential']}, "
            f"shear_rate={self.config['shear_rate']}, seed={self.config['seed']})"
        )


def run_file(config: Union[str, os.PathLike, Config], out: Union[str, os.PathLike]) -> Dict[str, Any]:
    """Runs a run file (path, RON text or dict) into the folder ``out``, as
    ``rheodisk run FILE --out OUT`` (checkpoints, ``summary.json``,
    ``timeseries.csv``); returns the summary.

    Ctrl-C raises ``KeyboardInterrupt`` at the end of the current batch of
    steps (about 1e7 atom-steps), after the checkpoint is written:
    ``resume(out)`` then continues the run bit for bit."""
    cfg = make_config(config)
    return json.loads(_rheodisk.run_folder(json.dumps(cfg), os.fspath(out)))


def resume(folder: Union[str, os.PathLike]) -> Dict[str, Any]:
    """Continues the run in ``folder`` from its checkpoint, as ``rheodisk run
    --resume``; returns the summary. Ctrl-C stops it as it stops
    ``run_file``, and it can be resumed again."""
    return json.loads(_rheodisk.resume_folder(os.fspath(folder)))


def fit(data, sigma=None, err=None, *, model: str = "herschel-bulkley",
        residual: str = "log", seeds: str = "average") -> Dict[str, Any]:
    """Fits a flow-curve model as ``rheodisk fit`` does (log residuals of
    seed averages by default): ``fit(gammadot, sigma, err)`` with arrays,
    or ``fit(table)`` with a DataFrame or dict with columns ``gammadot``,
    ``sigma`` and optionally ``sigma_err`` (a campaign table).

    Returns ``params``, ``errors`` (``None`` at a bound), ``errors_scaled``
    (when chi2_r is above the flag), ``flags``, ``reduced_chi2`` and the
    whole ``report``."""
    if sigma is None:
        table = data
        gammadot = _vector("gammadot", table["gammadot"])
        sigma = _vector("sigma", table["sigma"])
        if err is None and "sigma_err" in table:
            err = table["sigma_err"]
    else:
        gammadot = _vector("gammadot", data)
        sigma = _vector("sigma", sigma)
    err_list = None if err is None else _vector("err", err).tolist()
    out = json.loads(
        _rheodisk.fit_flow(gammadot.tolist(), sigma.tolist(), err_list, model, residual, seeds)
    )
    report = out["report"]
    out["params"] = {p["name"]: p["value"] for p in report["params"]}
    out["errors"] = {p["name"]: p["stderr"] for p in report["params"]}
    out["errors_scaled"] = {p["name"]: p["stderr_scaled"] for p in report["params"]}
    out["flags"] = report["flags"]
    out["reduced_chi2"] = report["reduced_chi2"]
    return out


def read_table(path: Union[str, os.PathLike]):
    """A campaign table (``table.csv``) as a pandas DataFrame, or a dict of
    numpy arrays (numbers) and lists (text) without pandas."""
    try:
        import pandas as pd
    except ImportError:
        import csv

        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        out: Dict[str, Any] = {}
        for key in rows[0].keys() if rows else []:
            values = [r[key] for r in rows]
            try:
                out[key] = np.array([float(v) if v != "" else np.nan for v in values])
            except ValueError:
                out[key] = values
        return out
    return pd.read_csv(path)


def sweep(campaign: Union[str, os.PathLike], out: Union[str, os.PathLike, None] = None, *,
          jobs: int = 1, progress: bool = True):
    """Runs a campaign as ``rheodisk sweep``: ``campaign`` a preset name
    (``paper-quick``, ...), a campaign file, RON text, or a campaign folder
    (which runs in place). ``out`` defaults to ``campaigns/NAME``. Returns
    the campaign table (:func:`read_table`).

    The engine works with the interpreter lock released. Ctrl-C stops it
    between points and raises ``KeyboardInterrupt``; finished points are
    kept, and calling ``sweep`` again continues."""
    campaign = os.fspath(campaign)
    if out is None:
        if os.path.isdir(campaign):
            out = campaign
        else:
            name = campaign
            if os.path.isfile(campaign) or "(" in campaign:
                text = open(campaign, encoding="utf-8").read() if os.path.isfile(campaign) else campaign
                import re

                m = re.search(r"name\s*:\s*\"([^\"]+)\"", text)
                name = m.group(1) if m else "campaign"
            out = os.path.join("campaigns", name)
    table = _rheodisk.sweep(campaign, os.fspath(out), int(jobs), bool(progress))
    return read_table(table)


def analyse(table: Union[str, os.PathLike]) -> Dict[str, Any]:
    """The fits behind the study's figures and the validation table of a
    campaign table (``table.csv`` or its folder), as ``rheodisk figures``
    writes them (``fits``: ``fits.json``; ``validation``:
    ``validation.json``; ``validation_md``), without drawing."""
    fits, validation, md = _rheodisk.analyse_table(os.fspath(table))
    return {"fits": json.loads(fits), "validation": json.loads(validation), "validation_md": md}


def figures(table: Union[str, os.PathLike], out: Union[str, os.PathLike]) -> list:
    """Draws the study's figures 1-4 of a campaign table into ``out`` (PNG,
    SVG, the CSV of each and its matplotlib script, ``fits.json``,
    ``validation.md``), as ``rheodisk figures``; returns the files."""
    return _rheodisk.draw_figures(os.fspath(table), os.fspath(out))
