"""One impact, as ``shatter impact`` runs it, that can be watched while it
goes: :class:`Impact` (the checked and documented face of the native
``_shatter.Impact``) and :class:`RunView`, what a callback gets."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Union

import numpy as np

from . import _shatter, _validate as check
from ._result import ImpactResult

PathLike = Union[str, "os.PathLike[str]"]

#: The host's named defaults (SI units), as the CLI's help shows them.
DEFAULTS: Dict[str, Any] = json.loads(_shatter._defaults())

#: The readings of the paper's open points (docs/model.md, "Readings"):
#: each keyword is a material file's key and a CLI flag
#: (``compression_rule``: ``--compression-rule``), with its default.
READINGS: Dict[str, Any] = DEFAULTS["readings"]


def readings(arguments: Dict[str, Any]) -> Dict[str, Any]:
    """The readings among a call's ``arguments`` (its ``locals()``: every
    key of :data:`READINGS` is a keyword of :class:`Impact` and
    :func:`shatter.sweep`) that were given (None: the material's, else
    :data:`READINGS`'), checked here for their type (a name; the bond
    friction a number), by the host for their values (ValueError naming
    the keyword)."""
    out: Dict[str, Any] = {}
    for key in READINGS:
        value = arguments[key]
        if value is None:
            continue
        if isinstance(READINGS[key], float):
            out[key] = check.number(key, value, "-")
        else:
            out[key] = check.text(key, value)
    return out


def _readings_doc() -> str:
    r = READINGS
    return f"""breaking_rule, angle_rule: the breaking rule's strain term
        ("tension-only" or "squared") and angle ("end-bending",
        "bending-and-twist", "curvature" or "moment");
        compression_rule: "unaffected", "holds" or "friction" (Mohr-Coulomb,
        with ``bond_friction`` mu_b [-] >= 0); bonded_contact: "hertz",
        "undamped" or "excluded"; damping: "rate" or "ratio";
        hertz_prefactor: "standard" or "literal"; friction: "viscous",
        "spring" or "spring-particles". Each as the CLI's flag of that
        name (``--compression-rule``); default the material's, else
        ``shatter.READINGS`` (breaking_rule "{r['breaking_rule']}", angle_rule
        "{r['angle_rule']}", compression_rule "{r['compression_rule']}",
        bond_friction {r['bond_friction']:g}, bonded_contact
        "{r['bonded_contact']}", damping "{r['damping']}", hertz_prefactor
        "{r['hertz_prefactor']}", friction "{r['friction']}")."""


#: The stop rules, in the CLI's spelling (``--stop-rule``).
STOP_RULES = ("settled", "quiet", "max-time")


def reason_name(reason: Optional[str]) -> Optional[str]:
    """A stop reason in the spelling of the stop rules (``max-time``, as
    ``stop_rule`` takes it; summary.json writes ``max_time``)."""
    return None if reason is None else reason.replace("_", "-")


class RunView:
    """What ``run(every=N, callback=f)`` hands ``f`` every N steps.

    Attributes:
        step: steps taken.
        time: simulated time [s].
        broken_beams: beams broken so far.
        energy: the energy ledger [J], each term as ``NAME_j`` and ``total_j``.
        positions: particle centres [m], shape (n, 3), if ``arrays=True``.
        fragment: each particle's fragment (the clusters of intact beams
            now), shape (n,), uint32, if ``arrays=True``.
    """

    __slots__ = ("step", "time", "broken_beams", "energy", "positions", "fragment")

    def __init__(self, d: Dict[str, Any]) -> None:
        self.step: int = d["step"]
        self.time: float = d["time_s"]
        self.broken_beams: int = d["broken_beams"]
        self.energy: Dict[str, float] = d["energy"]
        self.positions: Optional[np.ndarray] = d.get("positions")
        self.fragment: Optional[np.ndarray] = d.get("fragment")

    def __repr__(self) -> str:
        return f"RunView(step {self.step}, t = {self.time * 1e6:.2f} us, {self.broken_beams} broken beams)"


def _impact_doc() -> str:
    d = DEFAULTS
    return f"""One impact: ``specimen`` dropped onto the rigid plate at z = 0, as
``shatter impact`` runs it. Every argument in SI units; defaults are the
CLI's.

Args:
    specimen: a :class:`Specimen`.
    velocity: impact speed [m/s]; default {d['default_preset_velocity_m_s']:g} m/s for the
        default preset, else {d['velocity_m_s']:g} m/s.
    material: a :class:`Material` applied to the beams and thresholds
        (``--material``); default the specimen's.
    seed: redraws the thresholds with this seed (whole number >= 0);
        default: the specimen's own.
    threads: worker threads, 0 = one per core (default 0); more than the
        cores is capped with a warning. Results do not depend on it.
    stop_rule: "settled", "quiet" or "max-time" (default "{d['stop_rule']}").
    max_time: latest end of the run [s] (default {d['max_time_s']:g} s).
    quiet_time: how long the outcome must stay settled [s] (default {d['quiet_time_s']:g} s).
    settle_tolerance: largest relative change of the two largest fragment
        masses that counts as settled, a fraction in [0, 1) (default
        {d['settle_tolerance']:g}, i.e. {d['settle_tolerance'] * 100:g} %).
    resolution: smallest fragment [particles] whose appearance unsettles
        the outcome (default {d['resolution_particles']}).
    gap: gap between plate and specimen at the start [m] (default {d['gap_m']:g} m);
        the specimen must reach the plate before ``max_time``.
    energy_every: one row of the energy series every this many steps
        (default {d['energy_every']}).
    dt: time step [s] (default {d['dt_s']:g} s).
    {_readings_doc()}
    checkpoint_every: a checkpoint every this many steps into
        ``out/checkpoint/`` (by ``run()`` and ``step(n)``); default none.
    out: the folder of the checkpoints (default the CLI's ``impact``).
    pictures: whether ``save`` draws the pictures (default True).
    progress: a progress bar (default True): the CLI's on a terminal,
        tqdm's in a notebook (when installed).

``run()`` runs to the stop rule, ``step(n)`` takes up to n steps; Ctrl-C
stops either after the current step and raises KeyboardInterrupt (the
impact stays usable, nothing is written). Properties can be read from any
thread while it runs (they are taken between two steps).
"""


class Impact:
    __doc__ = _impact_doc()

    _native: Any

    def __init__(
        self,
        specimen: Any,
        velocity: Optional[float] = None,
        *,
        material: Any = None,
        seed: Optional[int] = None,
        threads: int = 0,
        stop_rule: str = DEFAULTS["stop_rule"],
        max_time: Optional[float] = None,
        quiet_time: Optional[float] = None,
        settle_tolerance: Optional[float] = None,
        resolution: Optional[int] = None,
        gap: Optional[float] = None,
        energy_every: Optional[int] = None,
        dt: Optional[float] = None,
        breaking_rule: Optional[str] = None,
        angle_rule: Optional[str] = None,
        damping: Optional[str] = None,
        hertz_prefactor: Optional[str] = None,
        friction: Optional[str] = None,
        compression_rule: Optional[str] = None,
        bond_friction: Optional[float] = None,
        bonded_contact: Optional[str] = None,
        checkpoint_every: Optional[int] = None,
        out: Optional[PathLike] = None,
        pictures: bool = True,
        progress: bool = True,
    ) -> None:
        if not isinstance(specimen, _shatter.Specimen):
            raise TypeError(f"specimen must be a shatter.Specimen, got {type(specimen).__name__}")
        velocity = check.optional_number("velocity", velocity, "m/s")
        run = run_settings(
            stop_rule=stop_rule,
            max_time=max_time,
            quiet_time=quiet_time,
            settle_tolerance=settle_tolerance,
            resolution=resolution,
            gap=gap,
            energy_every=energy_every,
            velocity=velocity,
            specimen=specimen,
        )
        self._stop_rule = stop_rule
        self._native = _shatter.Impact(
            specimen,
            velocity,
            material=material,
            seed=check.optional_whole("seed", seed),
            threads=check.threads("threads", threads),
            dt=check.optional_number("dt", dt, "s"),
            readings=readings(locals()),
            checkpoint_every=check.optional_whole("checkpoint_every", checkpoint_every, "steps"),
            out=None if out is None else os.fspath(out),
            pictures=bool(pictures),
            progress=bool(progress),
            **run,
        )

    @classmethod
    def resume(cls, dir: PathLike, threads: int = 0) -> "Impact":
        """``shatter impact --resume DIR``: the run saved in
        ``DIR/checkpoint/`` (by ``checkpoint_every``), to go on with
        ``run()``; ``threads`` as for :class:`Impact`."""
        self = cls.__new__(cls)
        self._native = _shatter.Impact.resume(os.fspath(dir), check.threads("threads", threads))
        self._stop_rule = reason_name(self._native.config["stop"]["rule"])
        return self

    def run(
        self,
        every: Optional[int] = None,
        callback: Optional[Callable[[RunView], Any]] = None,
        *,
        arrays: bool = False,
    ) -> Optional[str]:
        """Runs to the stop rule; returns why it stopped ("settled",
        "quiet", "max-time"), or None when ``callback`` returned False.

        ``callback(view)`` is called every ``every`` steps (default 100
        with a callback) with a :class:`RunView` (time, steps, broken
        beams, energy; with ``arrays=True`` also the positions and each
        particle's fragment as numpy arrays, which costs a fragment search
        each time). Returning False stops the run after that step; an
        exception in it stops the run and is raised. Ctrl-C raises
        KeyboardInterrupt after the current step."""
        if callback is None:
            if every is not None:
                raise ValueError("every [steps] is given without a callback")
            return reason_name(self._native.run())
        if not callable(callback):
            raise ValueError(f"callback must be callable, got {callback!r}")
        n = check.whole("every", 100 if every is None else every, "steps", minimum=1)
        return reason_name(self._native.run(n, lambda d: callback(RunView(d)), bool(arrays)))

    def step(self, n: int = 1) -> int:
        """Takes up to ``n`` steps (fewer when the stop rule fires), writing
        the checkpoints of ``checkpoint_every``; returns the steps taken.
        Stepping to the end gives the state ``run()`` gives."""
        return int(self._native.step(check.whole("n", n, "steps")))

    @property
    def stop_rule(self) -> str:
        """The stop rule, as given."""
        return self._stop_rule

    @property
    def stop_reason(self) -> Optional[str]:
        """Why the run is over ("settled", "quiet", "max-time"), or None."""
        return reason_name(self._native.stop_reason)

    @property
    def finished(self) -> bool:
        """Whether the stop rule has fired."""
        return bool(self._native.finished)

    @property
    def steps(self) -> int:
        """Steps taken."""
        return int(self._native.steps)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self._native.time)

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return float(self._native.dt)

    @property
    def velocity(self) -> float:
        """Impact speed [m/s]."""
        return float(self._native.velocity)

    @property
    def threads(self) -> int:
        """Worker threads."""
        return int(self._native.threads)

    @property
    def config(self) -> Dict[str, Any]:
        """The configuration (the CLI's, SI units) as a dict."""
        return dict(self._native.config)

    @property
    def state_hash(self) -> int:
        """FNV-1a hash of the complete kernel state (as ``shatter bench``
        prints it): equal hashes mean bit-identical runs."""
        return int(self._native.state_hash)

    @property
    def positions(self) -> np.ndarray:
        """Particle centres now [m], shape (n, 3), float64."""
        return self._native.positions  # type: ignore[no-any-return]

    @property
    def velocities(self) -> np.ndarray:
        """Particle velocities now [m/s], shape (n, 3), float64."""
        return self._native.velocities  # type: ignore[no-any-return]

    @property
    def radii(self) -> np.ndarray:
        """Particle radii [m], shape (n,), float64."""
        return self._native.radii  # type: ignore[no-any-return]

    @property
    def masses(self) -> np.ndarray:
        """Particle masses [kg], shape (n,), float64."""
        return self._native.masses  # type: ignore[no-any-return]

    @property
    def broken(self) -> np.ndarray:
        """Whether each beam is broken, by beam id (the specimen's order),
        shape (m,), bool."""
        return self._native.broken  # type: ignore[no-any-return]

    @property
    def beam_ends(self) -> np.ndarray:
        """Beam particle pairs by beam id, shape (m, 2), uint32."""
        return self._native.beam_ends  # type: ignore[no-any-return]

    @property
    def energy(self) -> Dict[str, float]:
        """The energy ledger now [J]: each term as ``NAME_j`` and ``total_j``."""
        return dict(self._native.energy)

    def result(self) -> ImpactResult:
        """The result of the run so far (finished or not): the summary
        (summary.json's content) and the fragments, broken beams and energy
        series as numpy structured arrays; the run goes on unchanged."""
        return ImpactResult(self._native._result_parts())

    def save(self, dir: PathLike, pictures: Optional[bool] = None) -> List[Path]:
        """Writes the files of ``shatter impact --out DIR`` into ``dir``
        (summary.json, fragments.csv, broken_beams.csv, energy.csv,
        realization.json, the pictures unless ``pictures`` is False or the
        impact was made with pictures=False); returns the paths.
        :func:`shatter.load_run` reads it back."""
        return list(self._native.save(os.fspath(dir), pictures))

    def to_vtk(self, path: PathLike) -> None:
        """Writes the state now for ParaView as ``.vtu`` (particles with
        velocity, radius, fragment and broken beams; intact beams as
        lines), the frame ``shatter impact --frames-every`` writes."""
        self._native.to_vtk(os.fspath(path))

    def __repr__(self) -> str:
        return repr(self._native)


def run_settings(
    *,
    stop_rule: Any,
    max_time: Any,
    quiet_time: Any,
    settle_tolerance: Any,
    resolution: Any,
    gap: Any,
    energy_every: Any,
    velocity: Optional[float] = None,
    specimen: Any = None,
) -> Dict[str, Any]:
    """The run settings that :class:`Impact` and :func:`shatter.sweep`
    share, checked: the keyword arguments of the native calls."""
    stop_rule = check.text("stop_rule", stop_rule)
    max_time = check.optional_number("max_time", max_time, "s")
    gap = check.optional_number("gap", gap, "m")
    if velocity is None and specimen is not None:
        preset = specimen.preset
        velocity = DEFAULTS["default_preset_velocity_m_s"] if preset == "default" else DEFAULTS["velocity_m_s"]
    if gap is not None and velocity is not None and velocity > 0 and gap >= 0:
        # The specimen falls at `velocity`: past this gap it would not
        # reach the plate before the run's maximum time.
        t = DEFAULTS["max_time_s"] if max_time is None else max_time
        if t > 0 and gap >= velocity * t:
            raise ValueError(
                f"gap [m] = {gap:g} m: at {velocity:g} m/s the specimen would not reach the plate "
                f"within max_time = {t:g} s (the gap must be below {velocity * t:g} m)"
            )
    return dict(
        stop_rule=stop_rule,
        max_time=max_time,
        quiet_time=check.optional_number("quiet_time", quiet_time, "s"),
        settle_tolerance=check.fraction("settle_tolerance", settle_tolerance),
        resolution=check.optional_whole("resolution", resolution, "particles"),
        gap=gap,
        energy_every=check.optional_whole("energy_every", energy_every, "steps"),
    )
