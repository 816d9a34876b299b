"""Checks of the package's arguments, before anything reaches the native
module: each bad value raises ValueError naming the argument and its unit
(a whole number out of range is a ValueError here, not the OverflowError
of the conversion to a Rust integer). Ranges that the host checks are left
to it: its messages name the flag as the CLI's do."""

from __future__ import annotations

import math
import numbers
import os
import warnings
from typing import Any, Optional

#: The largest whole number the native module takes (a Rust ``u64`` that
#: is also an ``i64``).
_MAX_WHOLE = 2**63 - 1


def whole(name: str, value: Any, unit: str = "", minimum: int = 0) -> int:
    """``value`` as an int in [minimum, 2**63), else ValueError naming
    ``name`` (a bool or a float is refused: 2.5 steps is no count)."""
    what = f" [{unit}]" if unit else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}{what} must be a whole number, got {value!r}")
    v = int(value)
    if not minimum <= v <= _MAX_WHOLE:
        raise ValueError(f"{name}{what} must be a whole number from {minimum} to 2**63 - 1, got {v}")
    return v


def optional_whole(name: str, value: Any, unit: str = "", minimum: int = 0) -> Optional[int]:
    """:func:`whole`, None kept."""
    return None if value is None else whole(name, value, unit, minimum)


def number(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, else ValueError naming ``name`` and ``unit``.
    Its range is the host's to check (its message names the flag as the
    CLI's does, and the tests compare the two)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} [{unit}] must be a number, got {value!r}")
    return float(value)


def optional_number(name: str, value: Any, unit: str) -> Optional[float]:
    """:func:`number`, None kept."""
    return None if value is None else number(name, value, unit)


def fraction(name: str, value: Any) -> Optional[float]:
    """A fraction in [0, 1) (a relative tolerance: 0.005 is 0.5 %), None
    kept."""
    if value is None:
        return None
    v = number(name, value, "-")
    if not (math.isfinite(v) and 0.0 <= v < 1.0):
        raise ValueError(f"{name} [-] is a fraction in [0, 1) (0.005 is 0.5 %), got {v}")
    return v


def threads(name: str, value: Any) -> int:
    """A thread count: 0 (one per core) or a count, capped at the cores
    with a warning (more threads than cores only slow the run down)."""
    n = whole(name, value, "threads")
    cores = os.cpu_count() or 1
    if n > cores:
        warnings.warn(f"{name}={n} is more than the {cores} cores of this machine; using {cores}", stacklevel=3)
        return cores
    return n


def text(name: str, value: Any) -> Optional[str]:
    """A name (a rule, a preset): a str or None."""
    if value is not None and not isinstance(value, str):
        raise ValueError(f"{name} must be a name (str), got {value!r}")
    return value
