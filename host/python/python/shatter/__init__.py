"""shatter from Python: the bonded-sphere DEM of impact fragmentation
(Wittel et al. 2008) over the same drivers as the ``shatter`` CLI.

The objects are named as in the CLI and docs (docs/python.md):

* :class:`Specimen`: ``Specimen.generate(preset=..., diameter=..., seed=...)``
  (the paper's recipe, from the specimen cache the CLI and :func:`sweep`
  share), ``Specimen.load(path)``, ``save``, ``to_vtk``; positions, radii
  and beams as numpy arrays.
* :class:`Material`: ``Material.default()``, ``Material.load(path)``,
  ``save``, ``fit(...)`` (``shatter calibrate --fit``).
* :class:`Impact`: one drop onto the plate, ``run()`` to its stop rule
  (``run(every=N, callback=f)`` to watch it) or ``step(n)``; ``result()``
  (:class:`ImpactResult`), ``save(dir)`` (the files of ``shatter impact``),
  ``to_vtk``.
* :func:`sweep`: velocities x realizations into one resumable folder
  (``shatter sweep``), a :class:`SweepResult`; :func:`load_run` and
  :func:`load_sweep` read finished folders back as the same types.
* :func:`analysis`: the host's analysis (F(m), Q3, g(theta), M_max(v)) of
  results in memory; :func:`analyze`: ``shatter analyze DIR``; the
  ``plot_*`` helpers draw its figures with matplotlib.

Every quantity is in SI units (m, s, kg, Pa, J); a run and the CLI's run of
the same input give bit-identical states (the same ``state_hash``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Optional, Union

from . import _shatter, _validate as check
from ._impact import DEFAULTS, READINGS, Impact, RunView, readings, run_settings
from ._plots import (
    plot_angular,
    plot_fragment_classes,
    plot_largest_masses,
    plot_mass_distribution,
    plot_size_distribution,
)
from ._result import Analysis, ImpactResult, SweepResult, analysis, load_run, load_sweep
from ._shatter import Material, Specimen, __version__

__all__ = [
    "Specimen", "Material", "Impact", "RunView", "ImpactResult", "SweepResult", "Analysis",
    "sweep", "analyze", "analysis", "load_run", "load_sweep", "DEFAULTS", "READINGS",
    "plot_largest_masses", "plot_fragment_classes", "plot_mass_distribution", "plot_size_distribution",
    "plot_angular", "__version__",
]  # fmt: skip

PathLike = Union[str, "os.PathLike[str]"]


def _velocities(velocities: Union[str, float, Iterable[float]]) -> Union[str, List[float]]:
    # The CLI's text goes as text; numbers go as numbers (no round trip
    # through text).
    if isinstance(velocities, str):
        return velocities
    if not isinstance(velocities, Iterable):
        velocities = [velocities]  # type: ignore[list-item]
    vs = [check.number("velocities", v, "m/s") for v in velocities]
    if not vs:
        raise ValueError("velocities [m/s]: a sweep needs at least one velocity")
    return vs


def sweep(
    velocities: Union[str, float, Iterable[float]],
    *,
    realizations: int = 1,
    seed: int = 1,
    out: PathLike = "sweep",
    specimen: Optional[PathLike] = None,
    preset: Optional[str] = None,
    diameter: Optional[float] = None,
    material: Optional[Material] = None,
    threads: int = 0,
    stop_rule: str = DEFAULTS["stop_rule"],
    max_time: Optional[float] = None,
    quiet_time: Optional[float] = None,
    settle_tolerance: Optional[float] = None,
    resolution: Optional[int] = None,
    gap: Optional[float] = None,
    energy_every: Optional[int] = None,
    breaking_rule: Optional[str] = None,
    angle_rule: Optional[str] = None,
    damping: Optional[str] = None,
    hertz_prefactor: Optional[str] = None,
    friction: Optional[str] = None,
    compression_rule: Optional[str] = None,
    bond_friction: Optional[float] = None,
    bonded_contact: Optional[str] = None,
    pictures: bool = False,
    analyze: bool = True,
    plots: bool = True,
    progress: bool = True,
) -> SweepResult:
    """``shatter sweep``: an impact at every (velocity, realization) pair,
    in parallel, into the folder ``out`` (one subfolder per run, the same
    layout as the CLI's, so either resumes the other's folder).

    ``velocities`` [m/s]: a list, one number, or the CLI's text
    (``"100:140:10"``, ``"100,120"``). ``realizations`` (default 1):
    realization r uses seed ``seed + r`` (default seed 1) for its specimen
    (``preset``, a sphere of ``diameter`` [m], or the file ``specimen`` with
    its thresholds redrawn), the same at every velocity. Generated
    specimens come from the specimen cache that ``Specimen.generate`` and
    the CLI use (``SHATTER_CACHE_DIR``), so none is generated twice. The
    run settings are :class:`Impact`'s keywords (SI units, the same
    defaults). A ``material`` applies to every run, as the CLI's
    ``--material`` file does (the folder is bound to its content, in
    ``sweep.json``). ``threads`` (default 0: one per core) are shared by
    the runs. ``pictures`` (default False): each run's pictures. The
    readings (``breaking_rule``, ..., ``bonded_contact``) are
    :class:`Impact`'s.

    A finished run is never redone: calling again with the same or more
    velocities or realizations resumes. Runs go in batches of velocities;
    Ctrl-C lets the batch in flight finish, then raises KeyboardInterrupt
    (the folder stays a resumable sweep). ``progress``: a bar of runs (the
    CLI's on a terminal, tqdm's in a notebook).

    Returns a :class:`SweepResult` (that of :func:`load_sweep`) with the
    report (``result.report``: ``total``, ``skipped``, ``finished``,
    ``failed``, ``specimens_generated``, ``specimens_from_cache``,
    ``wall_seconds``, ``interrupted``). With ``analyze`` (default) the
    folder's analysis.json (and with ``plots`` the CLI's plots) is written
    as ``shatter analyze`` writes it.
    """
    vs = _velocities(velocities)
    run = run_settings(
        stop_rule=stop_rule,
        max_time=max_time,
        quiet_time=quiet_time,
        settle_tolerance=settle_tolerance,
        resolution=resolution,
        gap=gap,
        energy_every=energy_every,
        velocity=None if isinstance(vs, str) else min(vs),
    )
    report = _shatter._sweep(
        vs,
        check.whole("realizations", realizations),
        check.whole("seed", seed),
        os.fspath(out),
        None if specimen is None else os.fspath(specimen),
        check.text("preset", preset),
        check.optional_number("diameter", diameter, "m"),
        material,
        check.threads("threads", threads),
        run["stop_rule"],
        run["max_time"],
        run["quiet_time"],
        run["settle_tolerance"],
        run["resolution"],
        run["gap"],
        run["energy_every"],
        readings(locals()),
        bool(pictures),
        bool(progress),
    )
    done = report["skipped"] + len(report["finished"])
    result = load_sweep(out, analyze=False) if done > 0 else SweepResult(os.fspath(out), [], None, None, [])
    if analyze and done > 0:
        result.analysis = Analysis(globals()["analyze"](out, plots=plots))
    result.report = report
    return result


def analyze(dir: PathLike, *, config: Optional[PathLike] = None, plots: bool = True) -> Dict[str, Any]:
    """``shatter analyze DIR``: the analysis of a run folder (``Impact.save``,
    ``shatter impact --out``) or a folder of runs (a sweep): fragment
    masses against velocity, F(m) with its fits, Q3(s), g(theta).

    Writes analysis.json (and with ``plots`` the PNG and SVG plots) into
    ``dir`` and returns analysis.json's content as a dict. ``config``: a
    JSON file of analysis settings, as ``--config``.
    """
    text = _shatter._analyze(os.fspath(dir), None if config is None else os.fspath(config), plots)
    return json.loads(text)
