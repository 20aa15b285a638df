"""Pinocchio loaders: the shipped URDF, another file, or a parameter variant built in memory."""

from __future__ import annotations

import logging
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING
from xml.parsers import expat

import numpy as np

from .errors import PelicanError
from .params import STANDARD_GRAVITY, PelicanParams
from .urdf import urdf_path, urdf_string

if TYPE_CHECKING:  # pinocchio is imported lazily: `import pelican_pin` stays light
    import pinocchio as pin

__all__ = ["FRAMES", "JOINTS", "default_model", "load", "load_model"]

_LOG = logging.getLogger(__name__)

#: Joint names, in ``q`` order.
JOINTS = ("shoulder", "elbow")
#: Frames every Pelican model must have: the book frame and the end effector.
FRAMES = ("base_link", "tip")


def _source(params: PelicanParams | None, urdf: str | Path | None) -> tuple[str, str | None]:
    """(URDF text, path or None) for the arguments of the loaders."""
    if params is not None and urdf is not None:
        raise PelicanError(
            "give either params= (a variant built in memory) or urdf= (a file), not both"
        )
    if params is not None:
        given = params
        if isinstance(given, (str, os.PathLike)):  # load_model("my.urdf"): a path in params
            text = os.fspath(given)
            hint = (
                f"to load a URDF file pass urdf={text!r}"
                if str(text).lower().endswith((".urdf", ".xml"))
                else f"read NAME=VALUE pairs or a .json/.toml file with "
                f"pelican_pin.params.parse_params({text!r})"
            )
            raise PelicanError(
                f"params must be a PelicanParams, got {type(given).__name__}; {hint}"
            )
        if isinstance(given, dict):
            raise PelicanError(
                "params must be a PelicanParams, got dict; build one from it with "
                "pelican_pin.params.parse_params(d) or PELICAN.replace(**d)"
            )
        if not isinstance(given, PelicanParams):
            raise PelicanError(f"params must be a PelicanParams, got {type(given).__name__}")
        return urdf_string(params), None
    if urdf is not None and (isinstance(urdf, bool) or not isinstance(urdf, (str, os.PathLike))):
        raise PelicanError(
            f"urdf must be the path of a URDF file (a str or an os.PathLike) or None (the shipped "
            f"file), got {type(urdf).__name__} {urdf!r}"
        )
    if urdf is not None and os.fspath(urdf) == "":
        raise PelicanError("the URDF path is empty; give the path of a .urdf file")
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):  # the text, not a path
        raise PelicanError(
            "urdf must be the path of a URDF file, got XML text; write it to a file first "
            "(pathlib.Path('arm.urdf').write_text(text)), or build a model from the text with "
            "pinocchio.buildModelFromXML(text)"
        )
    path = Path(urdf).expanduser() if urdf is not None else urdf_path()
    try:
        folder, found = path.is_dir(), path.is_file()
    except OSError as exc:  # a name too long for the file system (Python 3.11 lets it through)
        raise PelicanError(
            f"cannot read the URDF path {str(path)[:80]!r}...: {exc.strerror}"
        ) from None
    if folder:
        raise PelicanError(f"URDF path {str(path)!r} is a folder; give the path of a .urdf file")
    if not found:
        raise PelicanError(f"URDF file not found: {path} (give the path of an existing .urdf file)")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise PelicanError(f"cannot read URDF file {path}: {exc}") from exc


_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}

#: The smallest link mass Pinocchio's inertia algebra holds: below about 1e-15 kg it adds
#: machine epsilon to masses it divides by, and a link's centre of mass moves (m = 1e-16 kg:
#: lc1 read as 0.0199 m instead of 0.0983 m).
MIN_MASS = 1e-14


def _check_structure(model: pin.Model, where: str, physical: bool = True) -> None:
    """Raise unless ``model`` is a chain of the book's two revolute joints with its frames,
    and (``physical``) every link's mass and rotational inertia are those of a body: finite, the
    mass >= 0 and the inertia positive semi-definite."""
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind.startswith("JointModelRUB"):  # revolute, unbounded
            raise PelicanError(
                f"{where} is not a Pelican arm: joint '{model.names[j]}' is continuous "
                f"(Pinocchio's {kind} takes cos and sin: nq = 2); the "
                'book\'s joints are type="revolute", with a <limit>'
            )
        if kind not in _REVOLUTE:  # prismatic, helical, ...
            raise PelicanError(
                f"{where} is not a Pelican arm of the book's form: joint '{model.names[j]}' is "
                f"a {kind}; the book's two joints are revolute"
            )
        mass = float(model.inertias[j].mass)
        inertia = np.asarray(model.inertias[j].inertia)
        link = f"the link of joint '{model.names[j]}'"
        if physical and not (np.isfinite(mass) and mass >= 0.0):
            raise PelicanError(
                f"{where}: {link} has mass {mass:g} kg; a body's mass is a number >= 0 (the "
                "Pinocchio model's dynamics would be meaningless)"
            )
        if physical and not (
            np.isfinite(inertia).all()
            and np.linalg.eigvalsh(inertia).min() >= -1e-12 * np.abs(inertia).max()
        ):
            raise PelicanError(
                f"{where}: {link} has the rotational inertia {np.round(inertia, 9).tolist()} "
                "kg m², which is not positive semi-definite, as a body's is (its <inertia> "
                "ixx ... izz)"
            )
        if 0.0 < mass < MIN_MASS:
            raise PelicanError(
                f"{where}: {link} has mass {mass:g} kg, below "
                f"{MIN_MASS:g} kg, which Pinocchio's inertia algebra does not hold (its centre "
                "of mass would move); use units in which the masses are larger"
            )
    if model.nq != 2 or model.nv != 2:
        raise PelicanError(
            f"{where} is not a Pelican arm: it has nq={model.nq}, nv={model.nv}; "
            f"expected two revolute joints {JOINTS} (nq = nv = 2)"
        )
    names = tuple(model.names[1:])
    if names != JOINTS:
        raise PelicanError(f"{where} is not a Pelican arm: joints {names}, expected {JOINTS}")
    for frame in FRAMES:
        if not model.existFrame(frame):
            raise PelicanError(f"{where} is not a Pelican arm: it has no frame '{frame}'")


def _check_xml(text: str, where: str) -> None:
    """Raise unless ``text`` is well-formed XML with a named ``<robot>`` root.

    Checked before Pinocchio, whose C++ parser prints its own errors on stderr. Plain expat
    (ElementTree's parser) without namespace processing: like Pinocchio, it accepts a prefix
    with no ``xmlns`` (``<gazebo><sensor:camera/>``), which ElementTree rejects.
    """
    parser = expat.ParserCreate()
    roots: list[tuple[str, dict[str, str]]] = []
    mimics: list[str] = []
    joint = [""]

    def start(tag: str, attributes: dict[str, str]) -> None:
        if not roots:
            roots.append((tag, attributes))
        if tag == "joint":
            joint[0] = attributes.get("name", "")
        elif tag == "mimic":
            mimics.append(joint[0])

    parser.StartElementHandler = start
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        raise PelicanError(
            f"malformed URDF ({where}): not well-formed XML at line {exc.lineno}, column "
            f"{exc.offset + 1} ({expat.errors.messages[exc.code]}); {_URDF_IS}"
        ) from None
    tag, attributes = roots[0]  # a parse that succeeds has seen the root element
    if tag != "robot" or not attributes.get("name"):
        found = f"<{tag}>" if tag != "robot" else "<robot> without a name"
        raise PelicanError(f"malformed URDF ({where}): the root element is {found}; {_URDF_IS}")
    if mimics:  # Pinocchio would load the joint as an independent one
        raise PelicanError(
            f"{where} is not a Pelican arm: joint '{mimics[0]}' mimics another; the book's two "
            "joints move independently"
        )


@contextmanager
def _parser_output() -> Iterator[list[str]]:
    """Collects what the C++ URDF parser writes on the process's stderr (file descriptor 2)
    while the block runs, instead of letting it reach the terminal; empty where fd 2 cannot
    be redirected."""
    out: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            for line in tmp.read().decode(errors="replace").splitlines():
                line = line.strip()
                if line and not line.startswith("at line "):  # the parser's own source file
                    out.append(line)


_URDF_IS = "a URDF file is an XML document <robot name=...>...</robot>"


def _build(
    text: str, where: str, geometry: bool, physical: bool = True, folder_of_file: bool = False
):
    import pinocchio as pin

    _check_xml(text, where)
    failure = None
    with _parser_output() as said:
        try:
            model = pin.buildModelFromXML(text)
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with parser text
            failure = exc
    errors = [line.split(":", 1)[1].strip() for line in said if line.lower().startswith("error:")]
    if failure is not None or errors:
        why = str(failure).strip() if failure is not None else ""
        detail = "; ".join(errors) or why or type(failure).__name__
        if why and errors:
            detail = f"{why} ({'; '.join(errors)})"
        raise PelicanError(f"malformed URDF ({where}): {detail}") from failure
    for line in said:  # warnings of the parser
        _LOG.warning("%s: %s", where, line)
    _check_structure(model, where, physical)
    if not geometry:
        return model, None, None
    # a relative mesh path is the URDF's folder's (as URDF readers resolve it), not the cwd's
    folder = [str(Path(where).resolve().parent)] if folder_of_file else None
    try:
        collision, visual = (
            pin.buildGeomFromUrdfString(model, text, kind, package_dirs=folder)
            for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
        )
    except Exception as exc:
        raise PelicanError(
            f"cannot read the geometry of {where}: {exc} (meshes of package:// URIs need "
            "their package folders: pinocchio.RobotWrapper.BuildFromURDF(path, package_dirs); "
            "load_model reads no geometry)"
        ) from exc
    return model, collision, visual


def _set_gravity(model: pin.Model, params: PelicanParams | None) -> None:
    # The URDF carries no gravity; consumers use -9.81 z. Only a variant with another g needs this.
    if params is not None and params.g != STANDARD_GRAVITY:
        model.gravity.linear = np.array([0.0, 0.0, -params.g])


def load_model(params: PelicanParams | None = None, urdf: str | Path | None = None) -> pin.Model:
    """A ``pinocchio.Model`` of the Pelican.

    Args:
        params: build a variant arm in memory from :func:`urdf_string` (Table 5.1 when None).
        urdf: load this URDF file instead of the shipped one.

    A file is checked for the structure of a Pelican, not for the book's form (the links'
    directions at ``q = 0``, gravity along ``-y`` of ``base_link``, ...): a file whose
    ``world_to_base`` joint lost its rotation loads, with gravity along the joint axes (no
    gravity torque). :class:`~pelican_pin.PinocchioFace` and ``pelican-pin verify`` check the
    form and say what differs.

    Raises:
        PelicanError: both arguments given, the file is missing, malformed, or not a Pelican
            (not two revolute joints, or a link whose mass is < 0 or whose rotational inertia is
            not positive semi-definite).
    """
    return _load_model(params, urdf, physical=True)


def _load_model(params: PelicanParams | None, urdf: str | Path | None, physical: bool) -> pin.Model:
    """:func:`load_model`; ``physical=False`` also loads links no body has (``verify`` reports
    their numbers as failed checks)."""
    text, path = _source(params, urdf)
    model, _, _ = _build(text, path or "generated URDF", geometry=False, physical=physical)
    _set_gravity(model, params)
    return model


def load(params: PelicanParams | None = None, urdf: str | Path | None = None) -> pin.RobotWrapper:
    """A ``pinocchio.RobotWrapper`` (model, collision and visual models) of the Pelican.

    Same arguments and errors as :func:`load_model`. The shipped and generated URDFs' geometry
    is primitives only, so no ``package_dirs`` are needed; in a file of your own, a mesh of a
    relative path is read from the file's folder, and one of a ``package://`` URI is refused
    with the parser's reason: load it with ``pinocchio.RobotWrapper.BuildFromURDF(path,
    package_dirs)``, or use :func:`load_model`, which reads no geometry.
    """
    import pinocchio as pin

    text, path = _source(params, urdf)
    model, collision, visual = _build(
        text, path or "generated URDF", geometry=True, folder_of_file=path is not None
    )
    _set_gravity(model, params)
    return pin.RobotWrapper(model, collision, visual)


def default_model(params: PelicanParams | None = None) -> pin.Model:
    """A cached model: the shipped file when ``params`` is None, else the in-memory variant.

    Shared between callers: do not modify it (copy it with ``pinocchio.Model(model)``).
    """
    if params is not None and not isinstance(params, PelicanParams):  # (before the cache's hash)
        raise PelicanError(f"params must be a PelicanParams, got {type(params).__name__}")
    return _cached_model(params)


@lru_cache(maxsize=32)
def _cached_model(params: PelicanParams | None) -> pin.Model:
    return load_model(params=params)
