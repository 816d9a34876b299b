"""Progress in a notebook: the host draws its own bar on a terminal; under
Jupyter (stderr is not a terminal there) a run's or a sweep's bar is
tqdm's, if tqdm is installed: the notebook widget when ipywidgets is there
too, else tqdm's text bar (not ``tqdm.auto``'s, which warns "IProgress not
found" without ipywidgets)."""

from __future__ import annotations

import importlib.util
import sys
from typing import Any, Optional


def notebook_bar(total: int, start: int = 0, unit: str = "step") -> Optional[Any]:
    """A tqdm bar of ``total`` ``unit``s (the expected count: a run's steps
    to its maximum time; the caller sets the total reached at the real
    end) starting at ``start`` when running in a Jupyter kernel with tqdm
    installed, else None (no bar)."""
    if "IPython" not in sys.modules:
        return None
    from IPython import get_ipython

    if type(get_ipython()).__name__ != "ZMQInteractiveShell":
        return None
    try:
        if importlib.util.find_spec("ipywidgets") is not None:
            from tqdm.notebook import tqdm
        else:
            from tqdm import tqdm
    except ImportError:
        return None
    desc = "impact" if unit == "step" else "sweep"
    return tqdm(total=total, initial=start, desc=desc, unit=unit)
