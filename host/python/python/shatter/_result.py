"""The result of an impact as numpy structured arrays (and pandas frames)."""

from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np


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


class ImpactResult:
    """What ``Impact.result()`` returns.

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
        particle_fragment: each particle's row in ``fragments`` (uint32).
    """

    def __init__(self, parts: Dict[str, Any]) -> None:
        self.summary: Dict[str, Any] = parts["summary"]
        self.fragments: np.ndarray = _structured(parts["fragments"])
        self.broken_beams: np.ndarray = _structured(parts["broken_beams"])
        self.energy: np.ndarray = _structured(parts["energy"])
        self.particle_fragment: np.ndarray = parts["particle_fragment"]

    @property
    def largest_fragment_mass_fraction(self) -> float:
        """Largest fragment mass over the specimen mass [-]."""
        return float(self.summary["largest_fragment_mass_fraction"])

    def to_pandas(self, table: Optional[str] = None) -> Any:
        """The tables as pandas DataFrames: a dict ``{"fragments",
        "broken_beams", "energy"}``, or the one named by ``table``. Needs
        pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the venv
            raise ImportError("to_pandas needs pandas: pip install pandas") from e
        frames = {name: pd.DataFrame.from_records(getattr(self, name)) for name in ("fragments", "broken_beams", "energy")}
        if table is None:
            return frames
        if table not in frames:
            raise ValueError(f"no table {table!r}; the tables are {', '.join(frames)}")
        return frames[table]

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"ImpactResult({s['velocity_m_s']} m/s, {s['fragments']} fragments, largest "
            f"{s['largest_fragment_mass_fraction']:.3f} of the mass, {s['broken_beams']} broken beams, "
            f"stop {s['stop_reason']})"
        )
