"""Results as objects: one impact's (:class:`ImpactResult`, from ``run()``
or :func:`load_run`), a sweep's (:class:`SweepResult`, from ``sweep()`` or
:func:`load_sweep`) and their analysis (:class:`Analysis`, the host's own,
computed on results in memory)."""

from __future__ import annotations

import csv
import json
import os
import warnings
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _shatter

PathLike = Union[str, "os.PathLike[str]"]


def _structured(columns: Dict[str, Any]) -> np.ndarray:
    """A structured array of named columns of one length, in order:
    float64 for floats, uint64 for counts and ids, str for names."""
    arrays = {}
    for name, col in columns.items():
        if isinstance(col, list):
            width = max((len(s) for s in col), default=1)
            arrays[name] = np.array(col, dtype=f"U{max(width, 1)}")
        else:
            arrays[name] = np.asarray(col)
    n = len(next(iter(arrays.values()))) if arrays else 0
    out = np.empty(n, dtype=[(k, v.dtype) for k, v in arrays.items()])
    for k, v in arrays.items():
        out[k] = v
    return out


def _column(values: List[str]) -> Any:
    """A CSV column as the in-memory table has it: counts and ids (plain
    digits) as uint64, numbers (the host writes them as `{:e}`, which reads
    back to the same bits) as float64, anything else as names."""
    if values and all(v.isdigit() for v in values):
        return np.array([int(v) for v in values], dtype=np.uint64)
    try:
        return np.array([float(v) for v in values], dtype=np.float64)
    except ValueError:
        return list(values)


def _read_csv(path: str) -> np.ndarray:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file (no header)")
    header, body = rows[0], rows[1:]
    for k, row in enumerate(body):
        if len(row) != len(header):
            raise ValueError(f"{path}: line {k + 2} has {len(row)} fields, the header {len(header)}")
    return _structured({name: _column([r[i] for r in body]) for i, name in enumerate(header)})


def _read_json(path: str) -> Any:
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON ({e})") from e


class ImpactResult:
    """What ``Impact.result()`` and :func:`shatter.load_run` return.

    Attributes:
        summary: summary.json's content (dict; SI units in the key names).
        fragments: one row per fragment by decreasing mass, the columns of
            fragments.csv (``id``, ``mass_kg``, ``particles``, ``com_x_m``...,
            ``vx_m_s``..., ``equivalent_diameter_m``).
        broken_beams: one row per broken beam in order of breaking, the
            columns of broken_beams.csv (``beam``, ``step``, ``time_s``,
            ``mid_x_m``..., ``initial_mid_x_m``..., ``mode``, ``energy_j``).
        energy: the energy series, the columns of energy.csv (``step``,
            ``time_s``, one ``NAME_j`` per energy term, ``total_j``,
            ``broken_beams``, ``plate_contacts``, ``plate_force_n``).
        realization: realization.json's content: the run as the analysis
            takes it (:meth:`analysis`).
        particle_fragment: each particle's row in ``fragments`` (uint32);
            None for a run loaded from its folder (the files do not keep it).
        dir: the folder it was loaded from, or None.
    """

    def __init__(self, parts: Dict[str, Any]) -> None:
        self.summary: Dict[str, Any] = parts["summary"]
        self.fragments: np.ndarray = _structured(parts["fragments"])
        self.broken_beams: np.ndarray = _structured(parts["broken_beams"])
        self.energy: np.ndarray = _structured(parts["energy"])
        self.realization: Dict[str, Any] = parts["realization"]
        self.particle_fragment: Optional[np.ndarray] = parts.get("particle_fragment")
        self.dir: Optional[str] = parts.get("dir")

    @classmethod
    def _load(cls, dir: PathLike) -> "ImpactResult":
        d = os.fspath(dir)
        if not os.path.isdir(d):
            raise FileNotFoundError(f"{d}: no such folder")
        need = ["summary.json", "fragments.csv", "broken_beams.csv", "energy.csv", "realization.json"]
        missing = [f for f in need if not os.path.isfile(os.path.join(d, f))]
        if missing:
            raise FileNotFoundError(f"{d}: not a finished run (no {', '.join(missing)})")
        r = cls.__new__(cls)
        r.summary = _read_json(os.path.join(d, "summary.json"))
        r.fragments = _read_csv(os.path.join(d, "fragments.csv"))
        r.broken_beams = _read_csv(os.path.join(d, "broken_beams.csv"))
        r.energy = _read_csv(os.path.join(d, "energy.csv"))
        r.realization = _read_json(os.path.join(d, "realization.json"))
        r.particle_fragment = None
        r.dir = d
        return r

    @property
    def velocity(self) -> float:
        """Impact speed [m/s]."""
        return float(self.summary["velocity_m_s"])

    @property
    def largest_fragment_mass_fraction(self) -> float:
        """Largest fragment mass over the specimen mass [-]."""
        return float(self.summary["largest_fragment_mass_fraction"])

    def analysis(self, config: Optional[Dict[str, Any]] = None) -> "Analysis":
        """The host's analysis of this run alone (:func:`shatter.analysis`)."""
        return analysis(self, config=config)

    def to_pandas(self, table: Optional[str] = None) -> Any:
        """The tables as pandas DataFrames: a dict ``{"fragments",
        "broken_beams", "energy"}``, or the one named by ``table``. Needs
        pandas (``pip install pandas``)."""
        pd = _pandas("to_pandas")
        frames = {name: pd.DataFrame.from_records(getattr(self, name)) for name in ("fragments", "broken_beams", "energy")}
        if table is None:
            return frames
        if table not in frames:
            raise ValueError(f"table: no table {table!r}; the tables are {', '.join(frames)}")
        return frames[table]

    def __eq__(self, other: object) -> bool:
        """Equal summaries, tables and realizations (``particle_fragment``
        is left out: a loaded run has none)."""
        if not isinstance(other, ImpactResult):
            return NotImplemented
        tables = all(
            getattr(self, t).dtype.names == getattr(other, t).dtype.names
            and all(np.array_equal(getattr(self, t)[c], getattr(other, t)[c]) for c in getattr(self, t).dtype.names)
            for t in ("fragments", "broken_beams", "energy")
        )
        return tables and self.summary == other.summary and self.realization == other.realization

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"ImpactResult({s['velocity_m_s']} m/s, {s['fragments']} fragments, largest "
            f"{s['largest_fragment_mass_fraction']:.3f} of the mass, {s['broken_beams']} broken beams, "
            f"stop {s['stop_reason']})"
        )


def _pandas(what: str) -> Any:
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the venv
        raise ImportError(f"{what} needs pandas: pip install pandas") from e
    return pd


class Analysis:
    """The host's analysis (``shatter analyze``'s, analysis.json's content
    in :attr:`data`) with its curves as arrays. Masses are fractions of the
    specimen mass, sizes equivalent diameters over the specimen diameter.
    """

    def __init__(self, data: Dict[str, Any]) -> None:
        self.data: Dict[str, Any] = data

    @property
    def velocities(self) -> List[float]:
        """The velocities analysed [m/s], increasing."""
        return [v["velocity_m_s"] for v in self.data["velocities"]]

    def _at(self, velocity: Optional[float]) -> Dict[str, Any]:
        vs = self.data["velocities"]
        if velocity is None:
            if len(vs) != 1:
                raise ValueError(f"velocity [m/s]: give one of {', '.join(f'{v:g}' for v in self.velocities)}")
            return vs[0]
        tol = max(self.data["config"]["velocity_tolerance_m_s"], 1e-9)
        for v in vs:
            if abs(v["velocity_m_s"] - velocity) <= tol:
                return v
        raise ValueError(f"velocity [m/s]: {velocity:g} is not analysed; the velocities are {self.velocities}")

    def largest_masses(self) -> Dict[str, np.ndarray]:
        """M_max(v) and its kin against velocity: ``velocity_m_s``,
        ``largest_mass_fraction`` (mean), ``largest_mass_fraction_std``
        (NaN for one realization), the same for ``second_largest_mass_fraction``,
        ``fragments`` (mean) and ``realizations``."""
        rows = self.data["largest_masses"]
        out: Dict[str, np.ndarray] = {"velocity_m_s": np.array([r["velocity_m_s"] for r in rows])}
        out["realizations"] = np.array([r["realizations"] for r in rows], dtype=np.uint64)
        for key in ("largest_mass_fraction", "second_largest_mass_fraction", "fragments"):
            out[key] = np.array([r[key]["mean"] for r in rows])
            out[f"{key}_std"] = np.array([np.nan if r[key]["std_dev"] is None else r[key]["std_dev"] for r in rows])
        return out

    def mass_distribution(self, velocity: Optional[float] = None) -> Dict[str, np.ndarray]:
        """F(m) at ``velocity`` [m/s] (the only one if None), realizations
        pooled: ``m`` (bin centres, mass fraction), ``density`` (F(m)),
        ``fragments_per_bin``, ``edges``."""
        f = self._at(velocity)["mass_distribution"]
        return {
            "m": np.array(f["bins"]["centres"]),
            "density": np.array(f["density"]),
            "fragments_per_bin": np.array(f["fragments_per_bin"], dtype=np.uint64),
            "edges": np.array(f["bins"]["edges"]),
        }

    def q3(self, velocity: Optional[float] = None) -> Dict[str, np.ndarray]:
        """Q3(s) at ``velocity`` [m/s]: the mass fraction in fragments up to
        size ``s`` (equivalent diameter over specimen diameter)."""
        q = self._at(velocity)["size_distribution"]
        return {"s": np.array(q["size"]), "q3": np.array(q["q3"])}

    def g_theta(self, velocity: Optional[float] = None, broken_before_s: Optional[float] = None) -> Dict[str, np.ndarray]:
        """g(theta) of the broken beams' azimuths at ``velocity`` [m/s]: all
        of them, or those broken before ``broken_before_s`` [s] (one of the
        configured times): ``theta_deg``, ``g``."""
        for a in self._at(velocity)["angular"]:
            if a["broken_before_s"] == broken_before_s:
                return {"theta_deg": np.array(a["theta_deg"]), "g": np.array(a["g"])}
        raise ValueError(f"broken_before_s [s]: {broken_before_s} is not among the analysis' angular times")

    def velocity_table(self) -> Any:
        """One row per velocity (pandas DataFrame, units in the column
        names): realizations, fragments, the largest masses, tau and the
        fragment classes."""
        pd = _pandas("velocity_table")
        rows = []
        for l, v in zip(self.data["largest_masses"], self.data["velocities"]):
            row: Dict[str, Any] = {"velocity_m_s": l["velocity_m_s"], "realizations": l["realizations"]}
            for key in (
                "fragments", "largest_mass_fraction", "second_largest_mass_fraction", "mean_fragment_mass_m2_m1",
                "single_particle_mass_fraction", "intermediate_mass_fraction", "large_fragments",
            ):  # fmt: skip
                row[f"{key}_mean"] = l[key]["mean"]
                row[f"{key}_std"] = l[key]["std_dev"]
            row["tau_least_squares"] = v["power_law"]["tau_least_squares"]
            row["tau_mle"] = v["power_law"]["tau_mle"]
            rows.append(row)
        return pd.DataFrame(rows)

    def __repr__(self) -> str:
        return f"Analysis({self.data['realizations']} realizations at {', '.join(f'{v:g}' for v in self.velocities)} m/s)"


def analysis(results: Any, config: Optional[Dict[str, Any]] = None) -> Analysis:
    """The host's analysis (that of ``shatter analyze``) of results in
    memory: an :class:`ImpactResult`, a :class:`SweepResult` or a list of
    either; ``config`` the analysis settings (the keys of analysis.json's
    ``config``; missing keys keep their defaults). Nothing is written."""
    realizations = [json.dumps(r.realization) for r in _flatten(results)]
    if not realizations:
        raise ValueError("results: no runs to analyse")
    text = _shatter._analyze_results(realizations, None if config is None else json.dumps(config))
    return Analysis(json.loads(text))


def _flatten(results: Any) -> Iterable[ImpactResult]:
    if isinstance(results, ImpactResult):
        yield results
    elif isinstance(results, SweepResult):
        yield from results.runs
    elif isinstance(results, (list, tuple)):
        for r in results:
            yield from _flatten(r)
    else:
        raise ValueError(f"results: an ImpactResult, a SweepResult or a list of them, got {type(results).__name__}")


class SweepResult:
    """What :func:`shatter.sweep` and :func:`shatter.load_sweep` return: the
    finished runs of a sweep folder and their analysis.

    Attributes:
        dir: the sweep's folder.
        runs: one :class:`ImpactResult` per finished run, by velocity and seed.
        report: what the sweep did (``total``, ``skipped``, ``finished``,
            ``failed``, ``specimens_generated``, ``specimens_from_cache``,
            ``wall_seconds``, ``interrupted``: whether Ctrl-C ended it
            between batches); None for a loaded sweep.
        analysis: the host's :class:`Analysis` of the runs (None with
            ``analyze=False`` or when no run finished).
        warnings: the runs left out and why (as ``shatter analyze`` says).
    """

    def __init__(self, dir: str, runs: List[ImpactResult], report: Optional[Dict[str, Any]], analysis: Optional[Analysis], notes: List[str]) -> None:
        self.dir = dir
        self.runs = runs
        self.report = report
        self.analysis = analysis
        self.warnings = notes

    def __getitem__(self, key: str) -> Any:
        """The report's entries (``result["finished"]``), and
        ``result["analysis"]``: analysis.json's content."""
        if key == "analysis":
            return None if self.analysis is None else self.analysis.data
        if self.report is None:
            raise KeyError(f"{key!r}: a loaded sweep has no report")
        return self.report[key]

    def run_table(self) -> Any:
        """One row per run (pandas DataFrame, units in the column names):
        velocity, seed, stop reason, steps, simulated time, broken beams,
        fragments, the largest masses, contact time, peak plate force,
        wall time, folder."""
        pd = _pandas("run_table")
        keys = (
            "velocity_m_s", "seed", "stop_reason", "steps", "simulated_time_s", "broken_beams", "fragments",
            "largest_fragment_mass_fraction", "second_largest_fragment_mass_fraction", "mean_fragment_mass_m2_m1",
            "contact_time_s", "peak_plate_force_n", "wall_seconds",
        )  # fmt: skip
        rows = [dict({k: r.summary.get(k) for k in keys}, dir=r.dir) for r in self.runs]
        return pd.DataFrame(rows, columns=list(keys) + ["dir"])

    def velocity_table(self) -> Any:
        """One row per velocity (:meth:`Analysis.velocity_table`)."""
        return self._analysis().velocity_table()

    def _analysis(self) -> Analysis:
        if self.analysis is None:
            self.analysis = analysis(self)
        return self.analysis

    def largest_masses(self) -> Dict[str, np.ndarray]:
        """M_max(v): :meth:`Analysis.largest_masses`."""
        return self._analysis().largest_masses()

    def mass_distribution(self, velocity: Optional[float] = None) -> Dict[str, np.ndarray]:
        """F(m): :meth:`Analysis.mass_distribution`."""
        return self._analysis().mass_distribution(velocity)

    def q3(self, velocity: Optional[float] = None) -> Dict[str, np.ndarray]:
        """Q3(s): :meth:`Analysis.q3`."""
        return self._analysis().q3(velocity)

    def g_theta(self, velocity: Optional[float] = None, broken_before_s: Optional[float] = None) -> Dict[str, np.ndarray]:
        """g(theta): :meth:`Analysis.g_theta`."""
        return self._analysis().g_theta(velocity, broken_before_s)

    def __len__(self) -> int:
        return len(self.runs)

    def __repr__(self) -> str:
        vs = sorted({r.velocity for r in self.runs})
        return f"SweepResult({self.dir!r}, {len(self.runs)} runs at {', '.join(f'{v:g}' for v in vs)} m/s)"


def load_run(dir: PathLike) -> ImpactResult:
    """The finished run in ``dir`` (``Impact.save``, ``shatter impact
    --out``, a sweep's run folder) as the :class:`ImpactResult` that
    ``Impact.result()`` gives, read from its files."""
    return ImpactResult._load(dir)


def load_sweep(dir: PathLike, *, config: Optional[Dict[str, Any]] = None, analyze: bool = True) -> SweepResult:
    """The sweep folder ``dir`` (``shatter.sweep``, ``shatter sweep``) as a
    :class:`SweepResult`: its finished runs, as ``shatter analyze`` finds
    them (failed and duplicated runs left out, with a warning), and with
    ``analyze`` their analysis, computed in memory with ``config``
    (nothing is written; without it, the first of the analysis methods
    computes it)."""
    d = os.fspath(dir)
    found, notes = _shatter._read_runs(d)
    for n in notes:
        warnings.warn(n, stacklevel=2)
    runs = [ImpactResult._load(folder) for folder, _ in found]
    return SweepResult(d, runs, None, analysis(runs, config) if runs and analyze else None, list(notes))
