"""Progress in a notebook: the host draws its own bar on a terminal; under
Jupyter (stderr is not a terminal there) a run's bar is tqdm's, if tqdm is
installed."""

from __future__ import annotations

import sys
from typing import Any, Optional


def notebook_bar(total: int, start: int = 0) -> Optional[Any]:
    """A tqdm bar of ``total`` steps starting at ``start`` when running in
    a Jupyter kernel with tqdm installed, else None (no bar)."""
    if "IPython" not in sys.modules:
        return None
    from IPython import get_ipython

    if type(get_ipython()).__name__ != "ZMQInteractiveShell":
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=start, desc="impact", unit="step")
