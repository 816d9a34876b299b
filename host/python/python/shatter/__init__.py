"""shatter from Python: the bonded-sphere DEM of impact fragmentation
(Wittel et al. 2008) over the same drivers as the ``shatter`` CLI.

The objects are named as in the CLI and docs (docs/python.md):

* :class:`Specimen`: ``Specimen.generate(preset=..., diameter=..., seed=...)``
  (the paper's recipe, cached like the CLI), ``Specimen.load(path)``,
  ``save``, ``to_vtk``; positions, radii and beams as numpy arrays.
* :class:`Material`: ``Material.default()``, ``Material.load(path)``,
  ``save``, ``fit(...)`` (``shatter calibrate --fit``).
* :class:`Impact`: one drop onto the plate, ``run()`` to its stop rule or
  ``step(n)``; ``result()`` (:class:`ImpactResult`) and ``save(dir)`` (the
  files of ``shatter impact``).
* :func:`sweep`: velocities x realizations into one resumable folder
  (``shatter sweep``); :func:`analyze`: ``shatter analyze DIR``.

Every quantity is in SI units (m, s, kg, Pa, J); a run and the CLI's run of
the same input give bit-identical states (the same ``state_hash``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Optional, Union

from ._result import ImpactResult
from ._shatter import Impact, Material, Specimen, __version__
from . import _shatter

__all__ = ["Specimen", "Material", "Impact", "ImpactResult", "sweep", "analyze", "__version__"]

PathLike = Union[str, "os.PathLike[str]"]


def _velocities(velocities: Union[str, float, Iterable[float]]) -> Union[str, List[float]]:
    # The CLI's text goes as text; numbers go as numbers (no round trip
    # through text).
    if isinstance(velocities, str):
        return velocities
    if isinstance(velocities, (int, float)):
        return [float(velocities)]
    return [float(v) for v in velocities]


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
    stop_rule: str = "settled",
    max_time: Optional[float] = None,
    quiet_time: Optional[float] = None,
    settle_tolerance: Optional[float] = None,
    resolution: Optional[int] = None,
    gap: Optional[float] = None,
    energy_every: Optional[int] = None,
    damping: Optional[str] = None,
    hertz_prefactor: Optional[str] = None,
    friction: Optional[str] = None,
    pictures: bool = False,
    analyze: bool = True,
    plots: bool = True,
    progress: bool = True,
) -> Dict[str, Any]:
    """``shatter sweep``: an impact at every (velocity, realization) pair,
    in parallel, into the folder ``out`` (one subfolder per run, the same
    layout as the CLI's, so either resumes the other's folder).

    ``velocities`` [m/s]: a list, one number, or the CLI's text
    (``"100:140:10"``, ``"100,120"``). Realization r uses seed ``seed + r``
    for its specimen (``preset``, a sphere of ``diameter`` [m], or the file
    ``specimen`` with its thresholds redrawn), the same at every velocity.
    The run settings are :class:`Impact`'s keywords (SI units). A
    ``material`` applies to every run, as the CLI's ``--material`` file
    does (the folder is bound to its content, in ``sweep.json``).

    A finished run is never redone: calling again with the same or more
    velocities or realizations resumes. Runs go in batches of velocities;
    Ctrl-C lets the batch in flight finish, then raises KeyboardInterrupt
    (the folder stays a resumable sweep).

    Returns the report (``total``, ``skipped``, ``finished``, ``failed``,
    ``specimens_generated``, ``wall_seconds``) with ``analysis``, the
    content of analysis.json (None with ``analyze=False``).
    """
    report = _shatter._sweep(
        _velocities(velocities),
        realizations,
        seed,
        os.fspath(out),
        None if specimen is None else os.fspath(specimen),
        preset,
        diameter,
        material,
        threads,
        stop_rule,
        max_time,
        quiet_time,
        settle_tolerance,
        resolution,
        gap,
        energy_every,
        damping,
        hertz_prefactor,
        friction,
        pictures,
        progress,
    )
    report["analysis"] = None
    done = report["skipped"] + len(report["finished"])
    if analyze and done > 0:
        report["analysis"] = globals()["analyze"](out, plots=plots)
    return report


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
