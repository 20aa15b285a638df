"""Optional extras: import a heavy dependency, or say which extra of pelican-pin installs it.

Heavy imports happen inside the functions that need them; :func:`require` is called first,
before any work, so that a missing package is a :class:`PelicanError` naming the command that
installs it, not a traceback after a long computation.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import PelicanError

__all__ = ["EXTRAS", "require"]

#: Top-level module -> the extra of ``pyproject.toml`` that installs it.
EXTRAS = {
    "matplotlib": "plot",
    "scipy": "sim",
    "mujoco": "sim",
    "sympy": "symbolic",
    "dask": "dask",
    "distributed": "dask",
    "pybullet": "consumers",
    "pydrake": "consumers",
}


def require(module: str, feature: str) -> ModuleType:
    """Import ``module`` (e.g. ``"matplotlib"``) for ``feature``, or raise :class:`PelicanError`.

    The message names the extra to install, e.g. ``pip install 'pelican-pin[plot]'``.
    """
    top = module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        extra = EXTRAS.get(top)
        how = f"pip install 'pelican-pin[{extra}]'" if extra else f"pip install {top}"
        raise PelicanError(
            f"{feature} needs {top}, which cannot be imported ({exc}); install it with: {how}"
        ) from exc
