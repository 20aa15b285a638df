"""The options every batched function of :mod:`pelican_pin.analytic` takes, and ``params``."""

from __future__ import annotations

from typing import Literal, TypedDict

import numpy as np

from ..params import PELICAN, PelicanParams

__all__ = ["Backend", "Options", "arm"]

#: How a quantity is evaluated: see :mod:`pelican_pin.analytic`.
Backend = Literal["auto", "numba", "numpy"]


class Options(TypedDict, total=False):
    """The options every batched function takes (see :mod:`pelican_pin.analytic`)."""

    out: np.ndarray | None
    workers: int
    backend: Backend


def arm(params: PelicanParams | None) -> PelicanParams:
    """None means the book's arm (Table 5.1); the engine checks any other value."""
    return PELICAN if params is None else params
