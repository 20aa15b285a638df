"""pelican-pin: the CICESE Pelican arm (Kelly, Santibáñez and Loría, chapter 5) on Pinocchio.

Two faces of one model (:class:`Face`) share the quantities of
:mod:`pelican_pin.quantities`: :mod:`pelican_pin.analytic` (the book's closed form,
:mod:`pelican_pin.formulas`, batched and compiled) and :mod:`pelican_pin.pin_face` (the same
quantities from Pinocchio on the URDF, in the book frame). ``pelican-pin verify`` proves they
agree and match Table 5.1.

Layers, each using only those before it: ``params`` → ``urdf``, ``model`` (loaders) →
``formulas`` → the faces (``analytic``, ``pin_face``, ``symbolic``) → ``properties``,
``trajectory``, ``control``, ``sim``, ``identification``, ``viz`` → ``verify`` → ``cli`` (the
command line: every argparse, print and plot). Sub-modules are imported on first attribute
access, so ``import pelican_pin`` stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import analytic as analytic
from .analytic import AnalyticFace
from .errors import PelicanError
from .face import Face, as_face
from .model import default_model, load, load_model
from .params import PELICAN, PELICAN_LIMITS, JointLimits, PelicanParams
from .params import STANDARD_GRAVITY as STANDARD_GRAVITY
from .urdf import urdf_path, urdf_string, write_urdf

__version__ = "0.1.0"

_LAZY = (
    "pin_face",
    "quantities",
    "identification",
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
    "PELICAN",
    "PELICAN_LIMITS",
    "AnalyticFace",
    "Face",
    "JointLimits",
    "PelicanError",
    "PelicanParams",
    "PinocchioFace",
    "__version__",
    "as_face",
    "default_model",
    "load",
    "load_model",
    "urdf_path",
    "urdf_string",
    "write_urdf",
]


def __getattr__(name: str) -> Any:
    if name == "PinocchioFace":  # imports pin_face (Pinocchio itself loads with a model)
        from .pin_face import PinocchioFace

        return PinocchioFace
    if name in _LAZY:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_LAZY))
