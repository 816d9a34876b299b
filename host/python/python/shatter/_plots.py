"""The figures ``shatter analyze`` draws, with matplotlib, from an
:class:`~shatter.Analysis` (or anything :func:`shatter.analysis` takes):
each ``plot_*`` draws into ``ax`` (a new figure if None) and returns it."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ._result import Analysis, ImpactResult, SweepResult, analysis


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the venv
        raise ImportError("the plot helpers need matplotlib: pip install matplotlib") from e
    return plt


def _analysis(a: Any) -> Analysis:
    if isinstance(a, Analysis):
        return a
    if isinstance(a, SweepResult):
        return a._analysis()
    if isinstance(a, (ImpactResult, list, tuple)):
        return analysis(a)
    raise ValueError(f"an Analysis, a SweepResult or results, got {type(a).__name__}")


def _axes(ax: Any) -> Any:
    return _pyplot().subplots()[1] if ax is None else ax


def _bars(rows: list, key: str) -> Optional[np.ndarray]:
    """The clipped mean +- std bars of `key` (as the CLI clips them: to the
    realizations' range), as matplotlib's asymmetric yerr."""
    if all(r[key]["std_dev"] is None for r in rows):
        return None
    lo, hi = [], []
    for r in rows:
        m, sd = r[key]["mean"], r[key]["std_dev"] or 0.0
        a, b = r[key].get("range") or (-np.inf, np.inf)
        lo.append(m - max(m - sd, a, 0.0))
        hi.append(min(m + sd, b) - m)
    return np.array([lo, hi])


def plot_largest_masses(a: Any, ax: Any = None) -> Any:
    """Largest, second-largest and mean fragment mass (M2/M1) against impact
    velocity, with the transition velocity (``largest_masses.png``)."""
    an, ax = _analysis(a), _axes(ax)
    rows = an.data["largest_masses"]
    v = [r["velocity_m_s"] for r in rows]
    for key, label in (
        ("largest_mass_fraction", "M_max / M_tot"),
        ("second_largest_mass_fraction", "M_2nd / M_tot"),
        ("mean_fragment_mass_m2_m1", "M2 / M1"),
    ):
        ax.errorbar(v, [r[key]["mean"] for r in rows], yerr=_bars(rows, key), marker="o", capsize=3, label=label)
    vt = an.data["transition"].get("transition_velocity_m_s")
    if vt is not None:
        ax.axvline(vt, color="k", lw=1, label=f"v_th = {vt:.1f} m/s")
    ax.set_yscale("log")
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("mass fraction")
    ax.set_title("Largest fragment masses against impact velocity")
    ax.legend()
    return ax


def plot_fragment_classes(a: Any, ax: Any = None) -> Any:
    """Mass in single particles and in the power-law range against velocity
    (``fragment_classes.png``)."""
    an, ax = _analysis(a), _axes(ax)
    rows = an.data["largest_masses"]
    v = [r["velocity_m_s"] for r in rows]
    for key, label in (
        ("single_particle_mass_fraction", "single particles"),
        ("intermediate_mass_fraction", "power-law range"),
    ):
        ax.errorbar(v, [r[key]["mean"] for r in rows], yerr=_bars(rows, key), marker="o", capsize=3, label=label)
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("mass fraction")
    ax.set_title("Fragment classes against impact velocity")
    ax.legend()
    return ax


def plot_mass_distribution(a: Any, velocity: Optional[float] = None, ax: Any = None) -> Any:
    """F(m) on logarithmic bins, at ``velocity`` [m/s] with its
    least-squares power law, or at every velocity when None
    (``mass_distribution_<v>.png``, ``mass_distributions.png``)."""
    an, ax = _analysis(a), _axes(ax)
    velocities = an.velocities if velocity is None else [velocity]
    for v in velocities:
        f = an.mass_distribution(v)
        keep = f["density"] > 0
        ax.loglog(f["m"][keep], f["density"][keep], "o", label=f"{v:.1f} m/s")
        pl = an._at(v)["power_law"]
        if len(velocities) == 1 and pl["tau_least_squares"] is not None:
            m = np.geomspace(pl["min_mass_fraction"], pl["max_mass_fraction"], 20)
            ax.loglog(m, pl["least_squares_amplitude"] * m ** -pl["tau_least_squares"], "k-",
                      label=f"tau = {pl['tau_least_squares']:.2f} (least squares)")  # fmt: skip
    ax.set_xlabel("m = m_f / M_tot")
    ax.set_ylabel("F(m)")
    ax.set_title("Fragment mass distribution")
    ax.legend()
    return ax


def plot_size_distribution(a: Any, velocity: Optional[float] = None, ax: Any = None) -> Any:
    """Q3(s), the mass fraction in fragments up to size s
    (``size_distribution_<v>.png``)."""
    an, ax = _analysis(a), _axes(ax)
    q = an.q3(velocity)
    ax.semilogx(q["s"], q["q3"], drawstyle="steps-post", label="Q3(s)")
    ax.set_xlabel("s = d_f / D")
    ax.set_ylabel("Q3(s)")
    ax.set_title(f"Fragment size distribution, {an._at(velocity)['velocity_m_s']:.1f} m/s")
    ax.legend()
    return ax


def plot_angular(a: Any, velocity: Optional[float] = None, ax: Any = None) -> Any:
    """g(theta) of the broken beams' azimuths, all and by each configured
    time (``angular_<v>.png``)."""
    an, ax = _analysis(a), _axes(ax)
    for d in an._at(velocity)["angular"]:
        t = d["broken_before_s"]
        label = "all broken beams" if t is None else f"broken before {t * 1e6:g} us"
        ax.plot(d["theta_deg"], d["g"], marker=".", label=label)
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("g(theta)")
    ax.set_title(f"Azimuths of the broken beams, {an._at(velocity)['velocity_m_s']:.1f} m/s")
    ax.legend()
    return ax
