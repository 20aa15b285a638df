"""Table 5.1: the physical parameters of the Pelican arm, and its actuator limits."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ._names import did_you_mean
from ._numbers import finite_float, is_real, shortest
from .errors import PelicanError

__all__ = [
    "PELICAN",
    "PELICAN_LIMITS",
    "STANDARD_GRAVITY",
    "JointLimits",
    "PelicanParams",
    "parse_params",
]

#: Gravity that every URDF consumer (Pinocchio, MuJoCo, ...) applies by default, m/s².
STANDARD_GRAVITY = 9.81


@dataclass(frozen=True)
class PelicanParams:
    """Physical parameters of the 2-DOF Pelican arm (Kelly et al., Table 5.1), SI units.

    Attributes:
        l1: length of link 1, m.
        l2: length of link 2, m.
        lc1: distance from the shoulder axis to the centre of mass of link 1, m.
        lc2: distance from the elbow axis to the centre of mass of link 2, m.
        m1: mass of link 1, kg.
        m2: mass of link 2, kg.
        I1: inertia of link 1 relative to its centre of mass (axis normal to the plane), kg m².
        I2: inertia of link 2 relative to its centre of mass (axis normal to the plane), kg m².
        g: gravity acceleration, m/s².

    Construction rejects non-finite numbers, non-positive lengths, masses and inertias,
    negative gravity, and a centre of mass that lies beyond the end of its link.
    Build a variant arm with :meth:`replace`, which names a misspelt parameter
    (:func:`dataclasses.replace` works too, with Python's ``TypeError`` for a wrong name).
    """

    l1: float = 0.26
    l2: float = 0.26
    lc1: float = 0.0983
    lc2: float = 0.0229
    m1: float = 6.5225
    m2: float = 2.0458
    I1: float = 0.1213
    I2: float = 0.0116
    g: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf":
                value = value[()]  # a 0-d real array, as the functions take for a scalar
            if not is_real(value):
                raise PelicanError(
                    f"PelicanParams.{f.name} must be a real number, got {value!r} "
                    f"of type {type(value).__name__}"
                )
            if finite_float(value) is None:
                raise PelicanError(f"PelicanParams.{f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        for name in ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2"):
            if getattr(self, name) <= 0.0:
                raise PelicanError(
                    f"PelicanParams.{name} must be > 0 (lengths, masses and inertias are "
                    f"positive), got {getattr(self, name)!r}"
                )
        if self.g < 0.0:
            raise PelicanError(
                f"PelicanParams.g must be >= 0 m/s² (0 means no gravity), got {self.g!r}"
            )
        for lc, link in (("lc1", "l1"), ("lc2", "l2")):
            if getattr(self, lc) > getattr(self, link):
                raise PelicanError(
                    f"PelicanParams.{lc} = {getattr(self, lc)!r} m puts the centre of mass "
                    f"beyond the end of its link ({link} = {getattr(self, link)!r} m); "
                    f"need 0 < {lc} <= {link}"
                )
        # Bounds of the model's coefficients, each a sum of positive terms: finite only when
        # every term is (M's entries, m l², and the gravity terms, m l g).
        m1, m2, l1, lc1, lc2 = self.m1, self.m2, self.l1, self.lc1, self.lc2
        bounds = {
            "inertia I1 + I2 + m1 lc1² + m2 (l1 + lc2)²": self.I1 + self.I2 + m1 * lc1 * lc1
            + m2 * (l1 + lc2) * (l1 + lc2),
            "gravity (m1 lc1 + m2 (l1 + lc2)) g": (m1 * lc1 + m2 * (l1 + lc2)) * self.g,
        }  # fmt: skip
        for what, value in bounds.items():
            if not math.isfinite(value):
                raise PelicanError(
                    f"PelicanParams: the {what} overflows float64 for {self!r}; the model's "
                    "coefficients must be finite (give the arm in units that keep them so)"
                )

    def changes(self) -> str:
        """``"m2 = 3 (Table 5.1: 2.0458)"`` for each parameter that differs from the book's,
        every digit that differs shown; ``"Table 5.1"`` for the book's arm."""
        book = PELICAN.as_dict()
        diff = [
            f"{k} = {shortest(v)} (Table 5.1: {shortest(book[k])})"
            for k, v in self.as_dict().items()
            if v != book[k]
        ]
        return ", ".join(diff) or "Table 5.1"

    def replace(self, **changes: float) -> PelicanParams:
        """A copy with some parameters changed (validated like a new instance)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            names = [f.name for f in fields(self)]
            hint = did_you_mean(min(unknown), names) if len(unknown) == 1 else ""
            raise PelicanError(
                f"unknown PelicanParams field(s) {sorted(unknown)}{hint}; known: {names}"
            )
        return PelicanParams(**{**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain ``{name: value}`` dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_mapping(
        cls, values: Mapping[str, Any], base: PelicanParams | None = None, *, source: str = ""
    ) -> PelicanParams:
        """``base`` (Table 5.1 when None) with the fields named in ``values`` changed.

        Values must be real numbers (``int``, ``float`` or numpy scalars; strings are not
        converted). Unknown names, non-numbers and invalid values raise :class:`PelicanError`
        naming ``source`` (e.g. the file they came from) and listing the accepted names.
        """
        where = f" in {source}" if source else ""
        _check_values(values, where)
        base = PELICAN if base is None else base
        if not isinstance(base, PelicanParams):
            raise PelicanError(f"base must be a PelicanParams, got {type(base).__name__}")
        try:
            return cls(**{**base.as_dict(), **values})
        except PelicanError as exc:
            raise PelicanError(f"{exc}{where}; {_ACCEPTED}") from None


#: The names of the fields of :class:`PelicanParams`, in order (Table 5.1).
_PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in fields(PelicanParams))
_ACCEPTED = (
    f"accepted names: {', '.join(_PARAM_NAMES)} (SI units: m, kg, kg m², m/s²); "
    "names not given keep their Table 5.1 values"
)
_FILE_SUFFIXES = (".json", ".toml")

#: The CICESE Pelican with the values of Table 5.1.
PELICAN = PelicanParams()


def _check_values(values: Any, where: str) -> None:
    """Names and types only (the values are checked together by :class:`PelicanParams`)."""
    if not isinstance(values, Mapping):
        raise PelicanError(
            f"parameters{where} must be a mapping of names to numbers, got "
            f"{type(values).__name__}; {_ACCEPTED}"
        )
    for name, value in values.items():
        if name not in _PARAM_NAMES:
            raise PelicanError(
                f"unknown parameter {name!r}{where}{did_you_mean(name, _PARAM_NAMES)}; {_ACCEPTED}"
            )
        if not is_real(value):
            raise PelicanError(
                f"parameter {name}{where} must be a number, got {value!r} "
                f"({type(value).__name__}); {_ACCEPTED}"
            )


def _once(path: Path, pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object of ``path`` as a dict, refused when it gives a name twice (``json``
    would keep the last silently)."""
    table: dict[str, Any] = {}
    for name, value in pairs:
        if name in table:
            raise PelicanError(f"parameter {name} is given twice (in {str(path)!r})")
        table[name] = value
    return table


def names_a_file(token: str) -> bool:
    """Whether the ``params`` entry ``token`` names a parameter file (an existing file, or a
    path ending in .json or .toml without ``=``) rather than ``NAME=VALUE`` pairs."""
    path = Path(token)
    return path.is_file() or (path.suffix.lower() in _FILE_SUFFIXES and "=" not in token)


def _read_file(path: Path) -> dict[str, Any]:
    """The top-level table of a JSON or TOML parameter file."""
    suffix = path.suffix.lower()
    if suffix not in _FILE_SUFFIXES:
        raise PelicanError(
            f"parameter file {str(path)!r} must end in .json or .toml (a table of "
            f"NAME = number); {_ACCEPTED}"
        )
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise PelicanError(f"cannot read parameter file {str(path)!r}: {exc}") from exc
    try:
        if suffix == ".json":
            data = json.loads(raw.decode("utf-8"), object_pairs_hook=partial(_once, path))
        else:
            import tomllib

            data = tomllib.loads(raw.decode("utf-8"))
    except PelicanError:  # (a ValueError too): a name given twice, from _once
        raise
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError and TOMLDecodeError
        raise PelicanError(f"malformed parameter file {str(path)!r}: {exc}") from exc
    if not isinstance(data, dict):
        raise PelicanError(
            f"parameter file {str(path)!r} must hold one table of NAME: number, got "
            f"{type(data).__name__}; {_ACCEPTED}"
        )
    return data


def _read_pairs(text: str) -> dict[str, Any]:
    """``"m2=3.0 l1=0.3"`` (or comma-separated) -> ``{"m2": 3.0, "l1": 0.3}``."""
    out: dict[str, Any] = {}
    for pair in text.replace(",", " ").split():
        name, sep, value = pair.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise PelicanError(
                f"{pair!r} is not NAME=VALUE (e.g. m2=3.0) nor an existing .json/.toml file; "
                f"{_ACCEPTED}"
            )
        if name in out:
            raise PelicanError(f"parameter {name} is given twice ({text!r})")
        try:
            out[name] = float(value)
        except ValueError:
            raise PelicanError(
                f"parameter {name}: {value!r} is not a number (in {pair!r}); {_ACCEPTED}"
            ) from None
    if not out:
        raise PelicanError(f"no parameters given ({text!r}); write NAME=VALUE, e.g. m2=3.0")
    return out


def parse_params(
    spec: str | os.PathLike[str] | Iterable[str] | Mapping[str, Any] | PelicanParams | None,
    base: PelicanParams | None = None,
) -> PelicanParams:
    """An arm from the command line's ``--params`` or from Python, based on ``base``.

    ``spec`` is None (``base``, Table 5.1 by default), a :class:`PelicanParams` (returned as
    is), a mapping ``{name: number}``, a path of a ``.json`` or ``.toml`` file holding one
    table of ``name = number``, a string ``"m2=3.0 l1=0.3"`` (pairs separated by spaces or
    commas), or a sequence of such file names and pair strings, applied in order. Names not
    given keep the values of ``base``; a name given twice is an error.

    Raises:
        PelicanError: an unknown name, a value that is not a number, a missing or malformed
            file, or values that :class:`PelicanParams` rejects; the message lists the names.
    """
    if spec is None:
        return PELICAN if base is None else base
    if isinstance(spec, PelicanParams):
        return spec
    if isinstance(spec, Mapping):
        return PelicanParams.from_mapping(spec, base)
    tokens = [spec] if isinstance(spec, (str, os.PathLike)) else spec
    try:
        tokens = list(tokens)
    except TypeError:
        raise PelicanError(
            f"params must be NAME=VALUE pairs, a .json/.toml file, a mapping or a PelicanParams, "
            f"got {type(spec).__name__}"
        ) from None
    values: dict[str, Any] = {}
    origin: dict[str, str] = {}
    for token in tokens:
        if not isinstance(token, (str, os.PathLike)):
            raise PelicanError(
                f"params entries must be strings (NAME=VALUE or a file), got {token!r}"
            )
        path = Path(token)
        text = os.fspath(token)
        if names_a_file(text):
            if not path.is_file():
                raise PelicanError(f"parameter file not found: {text!r}")
            found, where = _read_file(path), text
        else:
            found, where = _read_pairs(text), repr(text)
        for name in found:
            if name in values:
                raise PelicanError(f"parameter {name} is given twice ({origin[name]} and {where})")
            origin[name] = where
        _check_values(found, f" in {where}" if where != repr(text) else "")
        values.update(found)
    return PelicanParams.from_mapping(values, base)


@dataclass(frozen=True)
class JointLimits:
    """Joint limits written into the URDF, per joint ``(shoulder, elbow)``.

    The effort limits, 150 N m (shoulder) and 15 N m (elbow), are the Pelican actuators' values
    used in the book's later chapters (they are not in the chapter 5 text). The velocity limit
    is this project's choice (one turn per second, well above what eq. (5.7) demands, about
    2.1 rad/s at the elbow); the position limits ±π leave the whole workspace reachable.
    Each field takes a pair (tuple, list or 1-D array) of finite numbers, stored as floats.
    """

    effort: tuple[float, float] = (150.0, 15.0)
    velocity: tuple[float, float] = (2 * math.pi, 2 * math.pi)
    lower: tuple[float, float] = (-math.pi, -math.pi)
    upper: tuple[float, float] = (math.pi, math.pi)

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _pair(f.name, getattr(self, f.name), f.default))
        if min(self.effort) <= 0 or min(self.velocity) <= 0:
            raise PelicanError(
                f"JointLimits effort and velocity must be > 0, got {self.effort!r}, {self.velocity!r}"
            )
        if any(lo >= hi for lo, hi in zip(self.lower, self.upper)):
            raise PelicanError(
                f"JointLimits.lower must be < upper per joint, got {self.lower!r}, {self.upper!r}"
            )


def _pair(name: str, value: Any, example: Any) -> tuple[float, float]:
    """``value`` (a tuple, list or 1-D array of two finite real numbers) as two floats."""
    is_array = isinstance(value, np.ndarray) and value.ndim == 1
    if not is_array and (isinstance(value, (str, bytes)) or not isinstance(value, Sequence)):
        raise PelicanError(
            f"JointLimits.{name} takes a pair of numbers (joint 1 = shoulder, joint 2 = elbow), "
            f"e.g. {name}={example!r}; got {value!r} of type {type(value).__name__}"
        )
    if len(value) != 2 or not all(finite_float(v) is not None for v in value):
        raise PelicanError(
            f"JointLimits.{name} must be two finite numbers (shoulder, elbow), got {value!r}"
        )
    return float(value[0]), float(value[1])


#: The limits shipped in ``urdf/pelican.urdf``.
PELICAN_LIMITS = JointLimits()
