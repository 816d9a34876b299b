"""Type stubs of the native module ``shatter._shatter`` (SI units throughout).

Defaults shown as ``...`` are the host's named defaults (the CLI's); their
values are in ``shatter.DEFAULTS`` and in ``help()``. The checked and
documented face of ``Impact`` is ``shatter.Impact`` (``_impact.py``)."""

import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt


_Path = Union[str, "os.PathLike[str]"]

__version__: str

class Specimen:
    """A specimen: particles in their reference state and beams with their
    reference states and thresholds (a ``.shs`` file)."""

    @staticmethod
    def generate(
        preset: Optional[str] = None,
        diameter: Optional[float] = None,
        seed: Optional[int] = None,
        material: Optional[Material] = None,
        cache: bool = True,
    ) -> Specimen:
        """The paper's recipe: ``preset`` "default" (8 mm sphere, the default)
        or "paper" (16 mm), or a sphere of ``diameter`` [m] (the lattice
        scaled from 30 sites per 16 mm); ``seed`` of packing and thresholds
        (a whole number >= 0; default 1, the recipe's); ``material`` for the
        beams and thresholds (default the built-in one); ``cache`` (default
        True): from the specimen cache that the CLI and ``sweep`` share
        (``SHATTER_CACHE_DIR``)."""
    @staticmethod
    def load(path: _Path) -> Specimen:
        """Reads a ``.shs`` file."""
    def save(self, path: _Path) -> None:
        """Writes a ``.shs`` file."""
    def to_vtk(self, path: _Path) -> None:
        """Writes ``.vtp`` (XML poly data) or ``.vtk`` (legacy) for ParaView."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Particle centres [m], shape (n, 3)."""
    @property
    def radii(self) -> npt.NDArray[np.float64]:
        """Particle radii [m], shape (n,)."""
    @property
    def masses(self) -> npt.NDArray[np.float64]:
        """Particle masses [kg], shape (n,)."""
    @property
    def beams(self) -> npt.NDArray[np.uint32]:
        """Beam particle pairs, shape (m, 2)."""
    @property
    def strain_thresholds(self) -> npt.NDArray[np.float64]:
        """Strain threshold of each beam [-], shape (m,)."""
    @property
    def angle_thresholds(self) -> npt.NDArray[np.float64]:
        """Bending-angle threshold of each beam [rad], shape (m,)."""
    @property
    def n_particles(self) -> int: ...
    @property
    def n_beams(self) -> int: ...
    @property
    def mass(self) -> float:
        """Total mass [kg]."""
    @property
    def seed(self) -> int: ...
    @property
    def preset(self) -> Optional[str]: ...
    @property
    def params(self) -> Dict[str, Any]:
        """The generation parameters (SI units)."""
    def __len__(self) -> int: ...

class Material:
    """Beam moduli and law, Weibull threshold distributions (a material file)."""

    def __init__(
        self,
        *,
        beam_modulus_pa: Optional[float] = None,
        beam_poisson: Optional[float] = None,
        beam_law: Optional[str] = None,
        eps_0: Optional[float] = None,
        theta_0_rad: Optional[float] = None,
        weibull_shape: Optional[float] = None,
        **keys: Union[float, str],
    ) -> None:
        """Each keyword a material file's key (the readings too): the
        built-in material with those set, checked as a loaded file is."""
    @staticmethod
    def default() -> Material:
        """The built-in calibrated material."""
    @staticmethod
    def load(path: _Path) -> Material:
        """Reads and checks a material file."""
    def save(self, path: _Path) -> None:
        """Writes the material file (JSON)."""
    def fit(
        self,
        *,
        youngs_modulus: float = 7.4e9,
        poisson_ratio: float = 0.2,
        compressive_strength: Optional[float] = None,
        tensile_strength: Optional[float] = None,
        tensile_strain: Optional[float] = None,
        poisson_tolerance: Optional[float] = None,
        seed: Optional[int] = None,
        particle_diameter: Optional[float] = None,
        specimen: Optional[_Path] = None,
        threads: Optional[int] = None,
        out: Optional[_Path] = None,
        progress: bool = True,
        strict: bool = False,
    ) -> Tuple[Material, Dict[str, Any]]:
        """``shatter calibrate --fit``: the fitted material and fit.json's content.

        ``youngs_modulus`` [Pa] and ``poisson_ratio`` [-]: the targets
        (default Table 1's, ``DEFAULTS["youngs_modulus_pa"]`` and
        ``DEFAULTS["poisson_ratio"]``); one or two strength targets:
        ``compressive_strength`` [Pa], ``tensile_strength`` [Pa],
        ``tensile_strain`` [-] (none: the built-in tensile failure);
        ``poisson_tolerance`` [-] (default the fit's); ``seed`` of the bar
        (default 1); ``particle_diameter`` D_max of the bar [m] (default
        the calibration's); ``specimen`` a bar file instead; ``threads``
        (default 0: one per core, capped at the cores with a warning);
        ``out`` the folder of the calibration files (default a temporary
        one, removed); ``progress`` (default True); ``strict`` (default
        False): a fit that misses its targets raises RuntimeError instead
        of a RuntimeWarning."""
    @property
    def beam_modulus_pa(self) -> float:
        """Beam Young's modulus E_b [Pa]."""
    @property
    def beam_poisson(self) -> float:
        """Beam Poisson ratio nu_b [-]."""
    @property
    def beam_law(self) -> str: ...
    @property
    def eps_0(self) -> float:
        """Weibull scale of the strain thresholds [-]."""
    @property
    def theta_0_rad(self) -> float:
        """Weibull scale of the angle thresholds [rad]."""
    @property
    def weibull_shape(self) -> float:
        """Weibull shape k [-]."""
    def __getattr__(self, name: str) -> Union[float, str]:
        """Every other key of the material file (the readings among them)."""
    def to_dict(self) -> Dict[str, Any]: ...

class Impact:
    """The native impact behind ``shatter.Impact`` (which checks and
    documents the arguments)."""

    def __init__(
        self,
        specimen: Specimen,
        velocity: Optional[float] = None,
        *,
        material: Optional[Material] = None,
        seed: Optional[int] = None,
        threads: int = 0,
        stop_rule: str = ...,
        max_time: Optional[float] = None,
        quiet_time: Optional[float] = None,
        settle_tolerance: Optional[float] = None,
        resolution: Optional[int] = None,
        gap: Optional[float] = None,
        energy_every: Optional[int] = None,
        dt: Optional[float] = None,
        readings: Optional[Dict[str, Union[str, float]]] = None,
        checkpoint_every: Optional[int] = None,
        out: Optional[_Path] = None,
        pictures: bool = True,
        progress: bool = True,
    ) -> None:
        """``velocity`` [m/s], ``max_time`` [s], ``quiet_time`` [s],
        ``settle_tolerance`` [-], ``resolution`` [particles], ``gap`` [m],
        ``energy_every`` [steps], ``dt`` [s], ``checkpoint_every`` [steps]:
        see ``help(shatter.Impact)`` for each default. ``readings``: the
        readings named, each under its key of ``shatter.READINGS``."""
    @staticmethod
    def resume(dir: _Path, threads: int = 0) -> Impact:
        """``shatter impact --resume DIR``."""
    def run(self, every: int = 0, callback: Optional[Callable[[Dict[str, Any]], Any]] = None, arrays: bool = False) -> Optional[str]:
        """Runs to the stop rule; returns why it stopped (None: the
        callback returned False). ``callback(view)`` every ``every`` [steps]."""
    def step(self, n: int = 1) -> int:
        """Up to ``n`` [steps]; returns the steps taken."""
    @property
    def finished(self) -> bool: ...
    @property
    def stop_reason(self) -> Optional[str]: ...
    @property
    def steps(self) -> int: ...
    @property
    def time(self) -> float:
        """Simulated time [s]."""
    @property
    def dt(self) -> float:
        """Time step [s]."""
    @property
    def velocity(self) -> float:
        """Impact speed [m/s]."""
    @property
    def threads(self) -> int: ...
    @property
    def config(self) -> Dict[str, Any]: ...
    @property
    def state_hash(self) -> int:
        """FNV-1a hash of the complete kernel state."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Particle centres [m], shape (n, 3)."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """Particle velocities [m/s], shape (n, 3)."""
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def broken(self) -> npt.NDArray[np.bool_]:
        """Broken flag of each beam by beam id, shape (m,)."""
    @property
    def beam_ends(self) -> npt.NDArray[np.uint32]:
        """Beam particle pairs by beam id, shape (m, 2)."""
    @property
    def energy(self) -> Dict[str, float]:
        """The energy ledger now [J]."""
    def _result_parts(self) -> Dict[str, Any]:
        """What ``shatter.ImpactResult`` is made of."""
    def save(self, dir: _Path, pictures: Optional[bool] = None) -> List[Path]:
        """Writes the files of ``shatter impact --out DIR``."""
    def to_vtk(self, path: _Path) -> None:
        """Writes the state now as ``.vtu``."""

def _sweep(*args: Any) -> Dict[str, Any]: ...
def _analyze(dir: str, config: Optional[str] = None, plots: bool = True) -> str: ...
def _analyze_results(realizations: List[str], config: Optional[str] = None) -> str: ...
def _read_runs(dir: str) -> Tuple[List[Tuple[Path, str]], List[str]]: ...
def _defaults() -> str: ...
