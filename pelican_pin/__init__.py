"""pelican-pin: the CICESE Pelican arm (Kelly, Santibáñez and Loría, chapter 5) on Pinocchio.

Two faces of one model share function names: :mod:`pelican_pin.analytic` (the book's closed
form, batched numpy) and :mod:`pelican_pin.pin_face` (the same quantities from Pinocchio on the
URDF, in the book frame). ``pelican-pin verify`` proves they agree and match Table 5.1.

Sub-modules with heavy dependencies (``viz``: meshcat; ``mujoco_sim``: MuJoCo; ``sim``,
``control``, ``properties``, ``trajectory``) are imported on first attribute access, so ``import pelican_pin`` stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import analytic
from .analytic import AnalyticFace
from .errors import PelicanError
from .model import default_model, load, load_model
from .params import PELICAN, PELICAN_LIMITS, STANDARD_GRAVITY, JointLimits, PelicanParams
from .urdf import urdf_path, urdf_string, write_urdf

__version__ = "0.1.0"

_LAZY = (
    "pin_face",
    "verify",
    "properties",
    "trajectory",
    "viz",
    "sim",
    "mujoco_sim",
    "control",
    "frames",
    "symbolic",
    "formulas",
)

__all__ = [
    "__version__",
    "PelicanError",
    "PelicanParams",
    "PELICAN",
    "JointLimits",
    "PELICAN_LIMITS",
    "STANDARD_GRAVITY",
    "urdf_string",
    "urdf_path",
    "write_urdf",
    "load_model",
    "load",
    "default_model",
    "analytic",
    "AnalyticFace",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
