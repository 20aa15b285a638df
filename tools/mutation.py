"""Mutation testing of the model: does the test suite notice a wrong sign, factor or number?

Each mutant is the repository with one small change:

- ``pelican_pin/formulas.py`` (the closed form, each formula once, and its sine and cosine),
  the analytic face ``pelican_pin/analytic/`` (inverse kinematics, singularity test, the batched
  functions and :class:`AnalyticFace`), ``pelican_pin/face.py`` (:func:`as_face`) and
  ``pelican_pin/_validate.py`` (the input checks every module shares), ``pelican_pin/_laws.py``
  (the controllers' laws, each written once), the controller classes
  (``pelican_pin/control/controllers.py``, and their protocol ``pelican_pin/control/base.py``)
  and the reference trajectory
  (``pelican_pin/trajectory.py``, eq. 5.7), by their syntax trees: every arithmetic operator flipped
  (``+ <-> -``, ``* <-> /``, ``** -> *``, ``% -> *``, ``// -> /``), every unary minus dropped,
  every numeric literal changed (``0 -> 1``, ``2.0 -> 3.0``, ``0.5 -> 1.0``: ``+1`` from 1 up,
  ``x2`` below), ``sin <-> cos``, and every index ``0 <-> 1`` in a subscript (``q[..., 0]``).
  Error messages (``raise`` statements, f-strings), annotations and decorators are left alone.
- ``pelican_pin/params.py``: each Table 5.1 default (and the standard gravity) times 1.01; and,
  by its syntax tree like the modules above, its input checks (target ``params-checks``).
- ``pelican_pin/pin_face/context.py`` (the Pinocchio face's model context: link lengths, the
  regressor's directions, the parameters measured on a model), its check of the book's form
  ``pelican_pin/pin_face/form.py``, verify's tolerances ``pelican_pin/verify/tolerances.py``,
  the inequality sampler of Table 5.2 ``pelican_pin/properties/sampling.py``, the check of the
  step before a run ``pelican_pin/sim/stability.py``, :func:`simulate` itself (its checks, the
  choice of the compiled passes, the result assembled) ``pelican_pin/sim/closed_loop.py``,
  ``pelican_pin/control/gains.py``, ``pelican_pin/_names.py`` and ``pelican_pin/_frozen.py``,
  by their syntax trees.
- ``urdf/pelican.urdf``: each number of an ``<inertial>`` (mass, origin, inertia) or of a
  joint's ``<origin>``/``<axis>``: times 1.01 and sign-flipped; zeros shifted by 0.01.

The script copies the source tree (git's tracked and untracked files, not ``.venv``) into one
temporary directory per worker; for each mutant it writes the mutated file into a copy and runs
the target's tests there (``pytest -x``; ``PYTHONPATH`` points at the copy, so its package is
the one imported; a preloaded interpreter forks per mutant, ``--no-fork`` starts a fresh one).
A mutant is *killed* when the tests fail. Survivors are printed with file, line and change,
then the kill rate over the mutants not known to be equivalent: :data:`EQUIVALENT` lists those
that cannot change any result (not run; ``--equivalent`` runs them to confirm), :data:`EXCUSED`
those run but excused when they survive. Each entry gives its reason. The repository itself is
never written to.

The tests of a mutant run the no-compile path (``PELICAN_PIN_NO_COMPILE=1``; the compiled loops
evaluate the same formula functions, and recompiling them for every mutant would take minutes),
so tests that force ``backend="numba"`` are deselected.

Usage: ``python tools/mutation.py [--jobs 2] [--only formulas,analytic-kinematics,params,urdf]
[--list]``
(``make mutation``). Exit code 0 when every non-equivalent mutant is killed.
"""

from __future__ import annotations

import argparse
import ast
import copy
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutant:
    """One changed copy of one file."""

    path: str  # relative to the repository root
    line: int
    change: str
    text: str  # the whole mutated file
    source_line: str = ""  # the original line, stripped: identifies the mutant across edits
    after: str = ""  # the mutated statement (unparsed): tells apart mutants of one line


@dataclass
class Result:
    mutant: Mutant
    killed: bool
    seconds: float
    why: str = ""  # the first failing test, or "timeout"


@dataclass(frozen=True)
class Target:
    """A file to mutate, how, and which tests must notice."""

    name: str
    path: str
    mutants: Callable[[str, str], list[Mutant]]
    tests: tuple[str, ...]
    select: str = ""  # a pytest -k expression, if only some tests apply


# --- Python: operators, literals, sin/cos, indices -------------------------------------------

_SWAP = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Div,
    ast.Div: ast.Mult,
    ast.Pow: ast.Mult,
    ast.Mod: ast.Mult,
    ast.FloorDiv: ast.Div,
}
_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.Mod: "%",
    ast.FloorDiv: "//",
}
_TRIG = {"sin": "cos", "cos": "sin"}


def _number(value: int | float) -> int | float:
    """The mutated literal: 0 -> 1, +1 from magnitude 1 up, doubled below."""
    if value == 0:
        return type(value)(1)
    if isinstance(value, int) or abs(value) >= 1:
        return value + 1
    return value * 2


def _is_number(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    )


def _sites(tree: ast.AST) -> Iterator[tuple[ast.AST, str]]:
    """Mutation sites in a fixed order: (node, kind). Skips messages, annotations, decorators."""
    index_nodes: set[int] = set()

    def walk(node: ast.AST) -> Iterator[tuple[ast.AST, str]]:
        if isinstance(node, (ast.Raise, ast.JoinedStr)):
            return
        if isinstance(node, ast.Subscript):
            parts = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            for part in parts:
                if _is_number(part) and part.value in (0, 1):
                    index_nodes.add(id(part))
        if isinstance(node, (ast.BinOp, ast.AugAssign)) and type(node.op) in _SWAP:
            yield node, "operator"
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            yield node, "unary"
        elif _is_number(node):
            yield node, "index" if id(node) in index_nodes else "number"
        elif isinstance(node, ast.Attribute) and node.attr in _TRIG:  # np.sin, math.cos
            yield node, "trig"
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in _TRIG  # sin(x) after `from math import sin`, not a variable
        ):
            yield node.func, "trig"
        for name, value in ast.iter_fields(node):
            if name in ("annotation", "returns", "decorator_list", "type_comment"):
                continue
            children = value if isinstance(value, list) else [value]
            for child in children:
                if isinstance(child, ast.AST):
                    yield from walk(child)

    yield from walk(tree)


def _apply(node: ast.AST, kind: str) -> tuple[ast.AST | None, str]:
    """Mutate ``node`` in place (or return a replacement); also describe the change."""
    if kind == "operator":
        old = type(node.op)
        node.op = _SWAP[old]()
        return None, f"{_SYMBOL[old]} -> {_SYMBOL[_SWAP[old]]}"
    if kind == "unary":
        return node.operand, "drop unary -"
    if kind == "index":
        new = 1 - node.value
        desc = f"index {node.value} -> {new}"
        node.value = new
        return None, desc
    if kind == "number":
        new = _number(node.value)
        desc = f"{node.value!r} -> {new!r}"
        node.value = new
        return None, desc
    if kind == "trig":
        attr = "attr" if isinstance(node, ast.Attribute) else "id"
        old = getattr(node, attr)
        setattr(node, attr, _TRIG[old])
        return None, f"{old} -> {_TRIG[old]}"
    raise ValueError(kind)


def _replace(tree: ast.AST, target: ast.AST, new: ast.AST) -> None:
    for parent in ast.walk(tree):
        for name, value in ast.iter_fields(parent):
            if value is target:
                setattr(parent, name, new)
                return
            if isinstance(value, list):
                for i, child in enumerate(value):
                    if child is target:
                        value[i] = new
                        return
    raise LookupError("node not found")


def _statement(tree: ast.AST, node: ast.AST) -> ast.stmt | None:
    """The innermost statement of ``tree`` that holds ``node``."""
    found = None
    for stmt in ast.walk(tree):
        if isinstance(stmt, ast.stmt) and any(n is node for n in ast.walk(stmt)):
            found = stmt if found is None or any(n is stmt for n in ast.walk(found)) else found
    return found


def _segment(source: str, node: ast.AST) -> str:
    text = ast.get_source_segment(source, node) or ""
    text = " ".join(text.split())
    return text if len(text) <= 50 else text[:47] + "..."


def python_mutants(path: str, source: str) -> list[Mutant]:
    """Operator, literal, sin/cos and index mutants of a Python file (via its syntax tree)."""
    tree = ast.parse(source)
    lines = source.splitlines()
    sites = list(_sites(tree))
    out = []
    for k, (node, kind) in enumerate(sites):
        mutated = copy.deepcopy(tree)
        twin, _ = list(_sites(mutated))[k]
        statement = _statement(mutated, twin)
        replacement, desc = _apply(twin, kind)
        if replacement is not None:
            _replace(mutated, twin, replacement)
        line = node.lineno
        after = " ".join(ast.unparse(statement).split()) if statement is not None else ""
        out.append(
            Mutant(
                path,
                line,
                f"`{_segment(source, node)}`: {desc}",
                ast.unparse(mutated) + "\n",
                lines[line - 1].strip(),
                after,
            )
        )
    return out


def params_mutants(path: str, source: str) -> list[Mutant]:
    """Each numeric default of ``PelicanParams`` and each module-level number, times 1.01."""
    tree = ast.parse(source)
    lines = source.splitlines()
    nodes = []
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign) and _is_number(stmt.value):
            nodes.append(stmt.value)
        if isinstance(stmt, ast.ClassDef) and stmt.name == "PelicanParams":
            nodes += [s.value for s in stmt.body if isinstance(s, ast.AnnAssign) and s.value]
    out = []
    for node in nodes:
        if not _is_number(node):
            continue
        new = node.value * 1.01
        text = _splice(source, node, repr(new))
        line = node.lineno
        out.append(
            Mutant(path, line, f"{node.value!r} -> {new!r} (x1.01)", text, lines[line - 1].strip())
        )
    return out


def _splice(source: str, node: ast.AST, new: str) -> str:
    lines = source.splitlines(keepends=True)
    start = sum(len(x) for x in lines[: node.lineno - 1]) + node.col_offset
    end = sum(len(x) for x in lines[: node.end_lineno - 1]) + node.end_col_offset
    return source[:start] + new + source[end:]


# --- URDF: the numbers of the dynamics and kinematics ----------------------------------------

_BLOCKS = re.compile(r"<(inertial|joint)\b.*?</\1>", re.S)
_TAGS = re.compile(r"<(origin|mass|inertia|axis)\b([^>]*)/>")
_ATTR = re.compile(r'(\w+)="([^"]*)"')
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _owner(text: str, pos: int) -> str:
    """The name of the link or joint that encloses ``pos``."""
    names = list(re.finditer(r'<(link|joint) name="([^"]+)"', text[:pos]))
    return f"{names[-1].group(1)} {names[-1].group(2)}" if names else "?"


def urdf_mutants(path: str, text: str) -> list[Mutant]:
    """x1.01 and sign flips of the inertial and joint numbers; zeros shifted by 0.01."""
    out = []
    for block in _BLOCKS.finditer(text):
        for tag in _TAGS.finditer(block.group(0)):
            tag_start = block.start() + tag.start(2)
            for attr in _ATTR.finditer(tag.group(2)):
                value_start = tag_start + attr.start(2)
                numbers = list(_NUMBER.finditer(attr.group(2)))
                for i, num in enumerate(numbers):
                    start, end = value_start + num.start(), value_start + num.end()
                    value = float(num.group(0))
                    changes = [(0.01, "+0.01")] if value == 0 else [(value * 1.01, "x1.01")]
                    if value != 0:
                        changes.append((-value, "sign flip"))
                    line = text.count("\n", 0, start) + 1
                    part = f"{attr.group(1)}[{i}]" if len(numbers) > 1 else attr.group(1)
                    where = f"{_owner(text, start)} <{tag.group(1)} {part}>"
                    for new, how in changes:
                        out.append(
                            Mutant(
                                path,
                                line,
                                f"{where}: {num.group(0)} -> {new!r} ({how})",
                                text[:start] + repr(new) + text[end:],
                                where,
                            )
                        )
    return out


# --- known equivalent mutants ------------------------------------------------------------------

#: (path, regular expression matched against "source line | change") -> why it cannot be killed.
EQUIVALENT: list[tuple[str, str, str]] = [
    # _names.py: how many close matches difflib returns; the message shows the first only.
    (
        "pelican_pin/_names.py",
        r"get_close_matches\(name, known, n=1, cutoff=0\.5\) \| `1`: 1 -> 2$",
        "only match[0], the closest, is shown: asking difflib for two changes nothing printed",
    ),
    # _validate.py: the size up to which finiteness is checked entry by entry, beyond which
    # by the sum first. Both checks are exact; only their speed differs.
    (
        "pelican_pin/_validate.py",
        r"^_SMALL = 4096 \| `4096`: 4096 -> 4097$",
        "an array of 4097 entries checked entry by entry instead of by its sum: the same "
        "verdict (tests/test_validate.py runs both checks on finite, huge and NaN entries)",
    ),
    # face.py: the Protocol's methods are declarations (bodies "..."); no code calls them.
    (
        "pelican_pin/face.py",
        r"^\s*(def is_singular|self, p: ArrayLike).*tol: float = 1e-9.* \| `1e-9`: 1e-09 -> 2e-09$",
        "a default in a Protocol declaration is documentation: the faces' own defaults run "
        "(tests/test_face.py checks them)",
    ),
    # _laws.py: K12 read in place of K21. Every controller's gains are symmetric (gain_matrix
    # refuses others), so the two entries are the same number.
    (
        "pelican_pin/_laws.py",
        r"^return gains\[b\] \* x\[0\] \+ gains\[b \+ 1\] \* x\[1\], .* \| `1`: 1 -> 2$",
        "the gain matrices are symmetric (control.gains.gain_matrix checks it): K12 == K21",
    ),
    # params.py: get_close_matches' n caps how many suggestions come back; only the first is read.
    (
        "pelican_pin/params.py",
        r"^close = difflib\.get_close_matches\(.*n=1, .*\| `1`: 1 -> 2$",
        "n caps the number of suggestions; _did_you_mean reads only the best one",
    ),
    # urdf: the arm lifted in the world. The book's quantities live in base_link's frame, and
    # the Pinocchio face measures the potential energy from the shoulder wherever it stands
    # (tests/test_pin_face.py::test_the_face_does_not_depend_on_the_model_s_frames).
    (
        "urdf/pelican.urdf",
        r"^joint world_to_base <origin xyz\[2\]> \| joint world_to_base <origin xyz\[2\]>: 0 -> 0\.01 \(\+0\.01\)$",
        "moving the whole arm in the world changes no quantity of the book frame",
    ),
    # urdf: a layer along the joint axes (z of base_link). The planar model does not see it,
    # and verify measures lengths and centres of mass in the arm's plane, as the README says
    # links may sit in layers (tests/test_verify.py::test_links_in_layers_along_the_axes_...);
    # tests/test_urdf.py's equality with the generator notices the edit itself.
    (
        "urdf/pelican.urdf",
        r"^(link link2|joint shoulder|joint tip_joint) <origin xyz\[2\]> \| .*: 0 -> 0\.01 \(\+0\.01\)$",
        "a layer along the joint axes: the planar dynamics and verify's in-plane checks do not "
        "see it (links may sit in layers)",
    ),
    # pin_face/context.py: sizes that change no number.
    (
        "pelican_pin/pin_face/context.py",
        r"^first, axial = np\.zeros\(\(2, 10\)\), np\.zeros\(\(2, 10\)\) \| `2`: 2 -> 3$",
        "a third row of zeros is never read: _to_theta reads the rows of the two bodies",
    ),
    (
        "pelican_pin/pin_face/context.py",
        r"^_CACHE_SIZE = 32 \| `32`: 32 -> 33$",
        "the cache's size bounds memory only: an evicted model's context is rebuilt the same",
    ),
    # formulas.py: constants whose exact value cannot change a number.
    (
        "pelican_pin/formulas.py",
        r"^_ROUND = 6755399441055744\.0 .*\| `6755399441055744\.0`: 6755399441055744\.0 -> 6755399441055745\.0$",
        "any number in [2^52, 2^53) whose ulp is 1 rounds to integers the same way",
    ),
    (
        "pelican_pin/formulas.py",
        r"^(sin|cos)_x = .* \| `\((s|c) \* even .*`: \* -> /$",
        "the quadrant's sign factor is exactly +1 or -1: dividing by it is multiplying by it",
    ),
    (
        "pelican_pin/formulas.py",
        r"^n2 = C21 \* dq1 \+ C22 \* dq2 \+ g2 \| `C21 \* dq1 \+ C22 \* dq2`: \+ -> -$",
        "C22 = 0 exactly (the Christoffel C of the Pelican): adding or subtracting 0 q̇2 is one",
    ),
    # formulas.py, the derivatives: terms that are exactly zero for the Pelican (M and C do not
    # depend on q1, C22 = 0, M22 is constant), so adding, subtracting or scaling them is one.
    (
        "pelican_pin/formulas.py",
        r"=> return \(2 \* C11, 2 \* C12, 2 \* C21, 3 \* C22\)$",
        "C22 = 0 (Christoffel C of the Pelican): 3 C22 is 2 C22",
    ),
    (
        "pelican_pin/formulas.py",
        r"^N11, N12, N21, N22 = inertia_dot\(k, t, \(0, 1\)\) \| `0`: 0 -> 1",
        "inertia_dot reads q̇2 only (M depends on q2 alone): (1, 1) gives ∂M/∂q2 as (0, 1) does",
    ),
    (
        "pelican_pin/formulas.py",
        r"^G(11|21) \+ D(11|21),? \| `G(11|21) \+ D(11|21)`: \+ -> -$",
        "D11 = D21 = ∂(C q̇)/∂q1 = 0 (C does not depend on q1): G - 0 is G + 0",
    ),
    (
        "pelican_pin/formulas.py",
        r"^G22 \+ D22 \+ N21 \* ddq1 \+ N22 \* ddq2,? \| .*: \+ -> - => .*N21 \* ddq1 - N22 \* ddq2\)$",
        "N22 = ∂M22/∂q2 = 0 (M22 = d is constant): subtracting N22 q̈2 is adding it",
    ),
    (
        "pelican_pin/formulas.py",
        r"^LIMIT = 1\.0e6 \| `1\.0e6`: 1000000\.0 -> 1000001\.0$",
        "sincos is accurate to 2e6 rad: the limit only picks which accurate sine serves "
        "angles between 1e6 and 1e6 + 1",
    ),
    # urdf/pelican.urdf: numbers the planar dynamics and the book's point tip cannot see.
    (
        "urdf/pelican.urdf",
        r"<inertia (ixx|iyy|ixy|ixz|iyz)>",
        "only izz enters the planar dynamics (rotation about z); tests/test_urdf.py still "
        "checks these numbers structurally",
    ),
    (
        "urdf/pelican.urdf",
        r"<axis xyz\[2\]>: 1 -> 1\.01 ",
        "URDF joint axes are normalised by the parser: (0, 0, 1.01) is the axis (0, 0, 1)",
    ),
    (
        "urdf/pelican.urdf",
        r"^link link\d <origin rpy\[2\]>",
        "turning a link's inertia frame about z leaves izz and the centre of mass unchanged",
    ),
    (
        "urdf/pelican.urdf",
        r"^link link\d <origin rpy\[1\]>",
        "ixx = izz in this URDF, so turning a link's inertia frame about y leaves izz unchanged",
    ),
    (
        "urdf/pelican.urdf",
        r"^joint world_to_base <origin (xyz\[0\]|xyz\[1\]|rpy\[2\])>",
        "moving the whole arm horizontally or turning it about the vertical changes nothing in "
        "the book frame (gravity stays -g y)",
    ),
    (
        "urdf/pelican.urdf",
        r"^link tip <origin ",
        "the tip is massless: where its zero mass sits changes nothing",
    ),
    (
        "urdf/pelican.urdf",
        r"^joint tip_joint <origin rpy",
        "the book's end effector is a point: the orientation of the tip frame is not modelled",
    ),
    # trajectory.py: where the envelope's time stops. e^{-2t³} is exactly 0 in float64 from
    # t = 7.2 s, so any stop past that gives the same bits (a stop before it is killed).
    (
        "pelican_pin/trajectory.py",
        r"^te = np\.minimum\(tt, 10\.0\) \| `10\.0`: 10\.0 -> 11\.0$",
        "the envelope is exactly 1 (its derivatives 0) from t = 7.2 s: stopping its time at 11 "
        "s instead of 10 s changes no bit",
    ),
    # control/gains.py: the fast path of a desired motion's check returns the tuple it was
    # given; the slow path (the validators) returns that same tuple for three float64 arrays
    # whose batches broadcast: skipping the fast path changes the cost, not the result.
    (
        "pelican_pin/control/gains.py",
        r"^and qd\.ndim > 0 \| `0`: 0 -> 1$",
        "a 1-D qd then takes the slow path, which returns the same tuple (a 0-D one is refused "
        "by both)",
    ),
    (
        "pelican_pin/control/gains.py",
        r"^if qd\.shape == \(2,\): \| `2`: 2 -> 3$",
        "one state then takes numpy's checks, which give the same verdict (at a higher cost)",
    ),
    (
        "pelican_pin/control/gains.py",
        r"^return math\.isfinite\(sum\(qd\.tolist\(\)\) \+ .* \| `.*`: \+ -> -$",
        "a NaN or inf among the terms makes any signed sum of them NaN or inf; finite terms "
        "are accepted either way (an overflow only sends them to the slow path, which accepts)",
    ),
    (
        "pelican_pin/control/gains.py",
        r"^if len\(_TILES\) > 64: \| `64`: 64 -> 65$",
        "the size of the tiles' cache bounds memory only: a cleared tile is rebuilt the same",
    ),
    (
        "pelican_pin/control/gains.py",
        r"^scale = max\(float\(np\.abs\(k\)\.max\(\)\), 1e-300\) \| `1e-300`: 1e-300 -> 2e-300$",
        "the floor only matters for K = 0, which is symmetric either way and then refused as "
        "not positive definite",
    ),
    # sim/stability.py: a stateless loop's x has 4 columns (2:5 is 2:4), and numpy's reshape
    # takes any negative size as its one unknown.
    (
        "pelican_pin/sim/stability.py",
        r"^return np\.concatenate\(\[x\[\.\.\., 2:4\], ddq\], axis=-1\) \| `4`: 4 -> 5$",
        "without a controller state x has 4 columns: x[..., 2:5] is x[..., 2:4]",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^return jac\.reshape\(-1, k, k\) \| `1`: 1 -> 2$",
        "numpy's reshape reads any negative size as the one unknown: -2 is -1",
    ),
    # sim/closed_loop.py: a default never read.
    (
        "pelican_pin/sim/closed_loop.py",
        r"^nz = int\(getattr\(ctrl, \"state_dim\", 0\)\) \| `0`: 0 -> 1$",
        "as_controller returns a Controller, whose class attribute state_dim = 0 getattr always "
        "finds: its default is never read",
    ),
    # properties/sampling.py: inequality_ratios' scaling of the vectors. A zero vector is
    # divided by its stand-in size (0 / 1 and 0 / 2 are both 0), and w enters every term
    # once, next to numbers of order 1, so only its overflow needs the scaling: an unscaled w
    # with entries up to 1 gives the same ratios (down to subnormal w, which is no number to
    # rely on at all).
    (
        "pelican_pin/properties/sampling.py",
        r"^zv, ww = np\.where\(zv > 0, zv, 1\.0\), np\.where\(ww > 0, ww, 1\.0\) \| "
        r"`1\.0`: 1\.0 -> 2\.0",
        "the stand-in size of a zero vector: its entries stay 0 whatever they are divided by",
    ),
    (
        "pelican_pin/properties/sampling.py",
        r"^zv, ww = np\.where\(zv > 0, zv, 1\.0\), .* \| `0`: 0 -> 1 => .*np\.where\(ww > 1,",
        "w is scaled against overflow only (its terms are products with numbers of order 1); "
        "left unscaled up to entries of 1 it gives the same ratios "
        "(tests/test_properties_sampling.py scales it from 1e-300 to 1e300)",
    ),
    # properties/sampling.py: the stand-in divisor of the floor's direction, for y = x only.
    (
        "pelican_pin/properties/sampling.py",
        r"\| `1\.0`: 1\.0 -> 2\.0 => away = np\.where\(norm > 0\.0, step / np\.where\(norm > 0\.0, "
        r"norm, 2\.0\), \[\[0\.0, 1\.0\]\]\)$",
        "the stand-in divisor is used only where norm == 0 (to avoid 0/0), and the outer "
        "np.where puts [0, 1] in exactly those entries: step / 2 there is never read",
    ),
    # control/tuning.py: the largest eigenvalue of a gain matrix, which is 2 x 2.
    (
        "pelican_pin/control/tuning.py",
        r"^return float\(np\.linalg\.eigvalsh\(k\)\[-1\]\) \| `-1`: drop unary -$",
        "gain_matrix makes every gain 2 x 2: eigvalsh's index 1 is its last, the largest",
    ),
    # identification/excitation.py: the shape check reads shapes[1] for shapes[0] only after
    # `shapes[0] != shapes[1]` was false, i.e. where the two are one shape.
    (
        "pelican_pin/identification/excitation.py",
        r"^if offset != \(2,\) or shapes\[0\] != shapes\[1\] or .* \| `0`: index 0 -> 1 => "
        r"if offset != \(2,\) or shapes\[0\] != shapes\[1\] or "
        r"(len\(shapes\[1\]\) != 2|len\(shapes\[0\]\) != 2 or \(shapes\[1\]\[0\] != 2\))",
        "`or` stops at shapes[0] != shapes[1]: the later tests run only when cos and sin have "
        "one shape, so shapes[1] there is shapes[0]",
    ),
    (
        "pelican_pin/identification/excitation.py",
        r"^w = 2 \* math\.pi / self\.period \* np\.arange\(1, len\(self\.cos\[0\]\) \+ 1\) "
        r"\| `(self\.cos`: cos -> sin|0`: index 0 -> 1)$",
        "__post_init__ makes cos and sin rows of one shape (2, L): len(sin[0]) and len(cos[1]) "
        "are len(cos[0]) = L",
    ),
    (
        "pelican_pin/identification/excitation.py",
        r"^return float\((np\.log\()?np\.linalg\.cond\(y\.reshape\(-1, 5\)\)+ \| `1`: 1 -> 2$",
        "numpy's reshape reads any negative size as the one unknown: -2 is -1",
    ),
]


#: Mutants that are run, but excused if they survive: equivalent for every number, though a
#: test may still notice them (e.g. by memory use). Same format as :data:`EQUIVALENT`.
EXCUSED: list[tuple[str, str, str]] = [
    # identification/excitation.py: a design's rounding margin at an active limit.
    (
        "pelican_pin/identification/excitation.py",
        r"^FEASIBLE_TOL = 1e-9 \| `1e-9`: 1e-09 -> 2e-09$",
        "a margin of rounding: SLSQP ends within a few ulps of an active limit, far inside "
        "1e-9 and 2e-9 alike (a test fails without the margin)",
    ),
    # trajectory.py: the guard against grids of more than 1e8 steps. Its boundary is not
    # tested: the first grid past it would be 0.8 GB.
    (
        "pelican_pin/trajectory.py",
        r"^if t_final / dt > 1e8: .*\| `1e8`: 100000000\.0 -> 100000001\.0$",
        "the exact limit of the 1e8-step guard: a grid at its boundary allocates 0.8 GB",
    ),
    (
        "pelican_pin/verify/tolerances.py",
        r"^MAX_CONDITION = 1e14 \| `1e14`: 100000000000000\.0 -> 100000000000001\.0$",
        "the exact limit of cond(M): no arm's conditioning is set to within 1 of 1e14",
    ),
    # sim/stability.py: the check's numerical settings. Each moves a verdict only for a mode
    # within a hair of a threshold; the tests' modes sit far from every one, on both sides.
    (
        "pelican_pin/sim/stability.py",
        r"^MAX_STATES = 256 \| `256`: 256 -> 257$",
        "how many states of a large batch are linearised (a bound on the check's cost); every "
        "batch of the tests is smaller",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^h = 1e-6 \* np\.maximum\(1\.0, np\.abs\(x\[\.\.\., i\]\)\) \| ",
        "the central differences' step (1e-6 or 2e-6, relative or not): the Jacobian moves by "
        "about 1e-9, far inside every verdict's margin",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^decaying = lam\[lam\.real \* dt < -1e-3\] \| `1e-3`: 0\.001 -> 0\.002$",
        "the threshold of a decaying mode (Re λ dt < -1e-3; -2e-3 mutated): the free swing's "
        "mode has Re λ dt = -1.3e-4, the modes that the tests' steps spoil below -2",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^(grows = decaying|if \(amplification).* \| `(1\.0 \+ 1e-9`: \+ -> -|1e-9`: 1e-09 -> 2e-09)$",
        "the margin of |R| = 1 against rounding (1e-9): the tests' modes have |R| at most 0.98 "
        "or at least 1.1, and the bisection's bound moves by 1e-9 relative, below its 4 digits",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^worst = complex\(.*\| `grows \* dt`: \* -> /$",
        "which growing mode is named: |R| rises with |λ dt| along the negative axis, so any "
        "positive scale names the same (real) mode of the tests' loops",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^mode = f\".* \| `(1e-9 \* abs\(worst\)`: \* -> /|1e-9`: 1e-09 -> 2e-09)$",
        "when a mode is printed as real: numpy gives real eigenvalues of the tests' loops an "
        "imaginary part of exactly 0, and their complex ones one above 0.1 |λ|",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^for _ in range\(60\): \| `60`: 60 -> 61$",
        "one more halving of the bisection, past the 52 that reach float64's resolution",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^decaying = lam\[lam\.real \* dt < -1e-3\] \| `lam\.real \* dt`: \* -> /$",
        "the decaying threshold's scale (Re λ / dt for Re λ dt): they differ only for a mode "
        "decaying by under 0.1 % a step that the step also makes grow, a lightly damped "
        "oscillation at RK4's limit |λ dt| ≈ 2.8, which none of the tests' loops has",
    ),
    (
        "pelican_pin/sim/stability.py",
        r"^return \(step > 1\.0 \+ 1e-6\)\.sum.* \| `(1\.0 \+ 1e-6`: \+ -> -|1e-6`: 1e-06 -> "
        r"2e-06|1e-3`: 0\.001 -> 0\.002)$",
        "the Euler check's margins (|μ| > 1 + 1e-6 a step, Re λ dt >= -1e-3): the tests' "
        "steps have |μ| at most 0.99 or at least 1.0005 for their modes, and Re λ dt of "
        "-1.3e-4 (a free swing) or below -0.01",
    ),
    # sim/closed_loop.py: the rounding margin of a control period's whole number of steps.
    (
        "pelican_pin/sim/closed_loop.py",
        r"^if n < 1 or abs\(n \* dt - period\) > 1e-9 \* period: \| `1e-9`: 1e-09 -> 2e-09$",
        "a margin of rounding: a period of whole steps is off n dt by a few ulps (1e-16 "
        "relative), far inside 1e-9 and 2e-9 alike; only a period 1e-9 to 2e-9 relative off a "
        "step tells them apart (tests/test_sim_closed_loop.py refuses 1e-4 off)",
    ),
    (
        "pelican_pin/analytic/",
        r"^workers: int = 1,? \| `1`: 1 -> 2$",
        "the default thread count: no number depends on it (documented, and "
        "test_fast.py::test_workers_give_identical_numbers checks it); only speed and memory do",
    ),
]


def _match(m: Mutant, table: list[tuple[str, str, str]]) -> str | None:
    """The reason of the first entry whose pattern matches "source line | change" or, to tell
    apart mutants of one line with the same change text, "... => the mutated line"."""
    key = f"{m.source_line} | {m.change}"
    for path, pattern, reason in table:
        if (m.path == path or (path.endswith("/") and m.path.startswith(path))) and (
            re.search(pattern, key) or re.search(pattern, f"{key} => {m.after}")
        ):
            return reason
    return None


def equivalent_reason(m: Mutant) -> str | None:
    return _match(m, EQUIVALENT)


# --- running -----------------------------------------------------------------------------------

_EXISTING = lambda *names: tuple(n for n in names if (ROOT / n).is_file())  # noqa: E731

# The analytic face's tests, on the no-compile path (see the module docstring).
_FACE_TESTS = _EXISTING(
    "tests/test_analytic.py", "tests/test_pin_face.py", "tests/test_fast.py",
    "tests/test_formulas.py", "tests/test_derivatives.py", "tests/test_face.py",
)  # fmt: skip
_NO_NUMBA = "not numba and not compiled and not precompile and not compiles"
TARGETS = [
    Target("formulas", "pelican_pin/formulas.py", python_mutants, _FACE_TESTS, _NO_NUMBA),
    *(
        Target(
            f"analytic-{part}",
            f"pelican_pin/analytic/{part}.py",
            python_mutants,
            _FACE_TESTS,
            _NO_NUMBA,
        )
        for part in ("kinematics", "dynamics", "derivatives", "analytic_face", "options")
    ),
    Target("face", "pelican_pin/face.py", python_mutants, _EXISTING("tests/test_face.py")),
    Target(
        "validate",
        "pelican_pin/_validate.py",
        python_mutants,
        _EXISTING("tests/test_validate.py", "tests/test_analytic.py"),
        _NO_NUMBA,
    ),
    Target(
        "laws",
        "pelican_pin/_laws.py",
        python_mutants,
        _EXISTING("tests/test_control.py"),
        _NO_NUMBA,
    ),
    Target(
        "controllers",
        "pelican_pin/control/controllers.py",
        python_mutants,
        _EXISTING(
            "tests/test_control.py",
            "tests/test_control_gains.py",
            "tests/test_control_tuning.py",
            "tests/test_control_registry.py",
        ),
        _NO_NUMBA,
    ),
    Target(
        "control-base",
        "pelican_pin/control/base.py",
        python_mutants,
        _EXISTING(
            "tests/test_control.py",
            "tests/test_control_registry.py",
            "tests/test_sim_rhs.py",
        ),
        _NO_NUMBA,
    ),
    Target(
        "control-gains",
        "pelican_pin/control/gains.py",
        python_mutants,
        _EXISTING("tests/test_control.py", "tests/test_control_gains.py"),
        _NO_NUMBA,
    ),
    Target(
        "control-tuning",
        "pelican_pin/control/tuning.py",
        python_mutants,
        _EXISTING("tests/test_control_tuning.py", "tests/test_control_registry.py"),
        _NO_NUMBA,
    ),
    Target(
        "trajectory",
        "pelican_pin/trajectory.py",
        python_mutants,
        _EXISTING("tests/test_trajectory.py"),
        _NO_NUMBA,
    ),
    Target("params", "pelican_pin/params.py", params_mutants, _EXISTING("tests/test_analytic.py")),
    Target(
        "params-checks",
        "pelican_pin/params.py",
        python_mutants,
        _EXISTING("tests/test_params.py"),
        _NO_NUMBA,
    ),
    Target(
        "pin-context",
        "pelican_pin/pin_face/context.py",
        python_mutants,
        _EXISTING(
            "tests/test_pin_face.py",
            "tests/test_pin_face_form.py",
            "tests/test_derivatives.py",
            "tests/test_validate.py",  # (a batch too large to allocate: the face's message)
        ),
    ),
    Target(
        "pin-form",
        "pelican_pin/pin_face/form.py",
        python_mutants,
        _EXISTING("tests/test_pin_face_form.py", "tests/test_pin_face.py"),
    ),
    Target(
        "verify-tolerances",
        "pelican_pin/verify/tolerances.py",
        python_mutants,
        _EXISTING("tests/test_verify_tolerances.py"),
    ),
    Target(
        "properties-sampling",
        "pelican_pin/properties/sampling.py",
        python_mutants,
        _EXISTING("tests/test_properties_sampling.py"),
        _NO_NUMBA,
    ),
    Target(
        "sim-stability",
        "pelican_pin/sim/stability.py",
        python_mutants,
        _EXISTING("tests/test_sim_stability.py"),
        _NO_NUMBA,
    ),
    Target(
        "sim-closed-loop",
        "pelican_pin/sim/closed_loop.py",
        python_mutants,
        _EXISTING("tests/test_sim_closed_loop.py"),
        _NO_NUMBA,
    ),
    Target(
        "names",
        "pelican_pin/_names.py",
        python_mutants,
        _EXISTING("tests/test_names.py", "tests/test_params.py"),
        _NO_NUMBA,
    ),
    Target(
        "frozen",
        "pelican_pin/_frozen.py",
        python_mutants,
        _EXISTING("tests/test_frozen.py", "tests/test_sim_result.py", "tests/test_control.py"),
        _NO_NUMBA,
    ),
    Target(
        "identification-options",
        "pelican_pin/identification/options.py",
        python_mutants,
        _EXISTING("tests/test_identification_options.py"),
        _NO_NUMBA,
    ),
    Target(
        "identification-excitation",
        "pelican_pin/identification/excitation.py",
        python_mutants,
        _EXISTING("tests/test_identification_excitation.py"),
        _NO_NUMBA,
    ),
    Target(
        "mujoco-form",
        "pelican_pin/mujoco_sim/form.py",
        python_mutants,
        _EXISTING("tests/test_mujoco_sim.py"),
        _NO_NUMBA,
    ),
    Target(
        "urdf",
        "urdf/pelican.urdf",
        urdf_mutants,
        _EXISTING("tests/test_pin_face.py", "tests/test_verify.py"),
    ),
]


def source_files() -> list[str]:
    """Tracked and untracked (not ignored) files, relative to the root; no .venv, no .git."""
    try:
        run = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        files = [f for f in run.stdout.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis"}
        files = []
        for dirpath, dirnames, filenames in os.walk(ROOT):
            dirnames[:] = [d for d in dirnames if d not in skip]
            files += [str(Path(dirpath, f).relative_to(ROOT)) for f in filenames]
    return [f for f in files if (ROOT / f).is_file()]


# A per-worker server: it imports the heavy third-party modules once, then forks one child per
# mutant; the child imports the (mutated) package from the copy and runs pytest. This saves the
# interpreter start and those imports on every mutant. The server itself never imports
# pelican_pin, so no child inherits a stale copy of it.
_SERVER = r"""
import json, os, signal, sys, time
for name in ("numpy", "pytest", "hypothesis", "pinocchio", "scipy"):
    try:
        __import__(name)
    except ImportError:
        pass
assert not any(m == "pelican_pin" or m.startswith("pelican_pin.") for m in sys.modules)
print("ready", flush=True)
for line in sys.stdin:
    job = json.loads(line)
    with open(job["log"], "wb") as log:
        pid = os.fork()
        if pid == 0:
            os.dup2(log.fileno(), 1)
            os.dup2(log.fileno(), 2)
            try:
                import pytest
                code = int(pytest.main(job["argv"]))
            except BaseException:
                code = 99
            os._exit(code)
    deadline = time.monotonic() + job["timeout"]
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            code = "timeout"
            break
        time.sleep(0.01)
    print(json.dumps({"code": code}), flush=True)
"""


@dataclass
class Worker:
    """A private copy of the source tree, reused for one mutant at a time."""

    root: Path
    fork: bool = True
    originals: dict[str, str] = field(default_factory=dict)
    server: subprocess.Popen | None = None

    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(self.root), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep
        )
        env["PYTHONDONTWRITEBYTECODE"] = "1"  # never reuse bytecode of another mutant
        env["PYTHONHASHSEED"] = "0"
        env["PELICAN_PIN_NO_COMPILE"] = "1"  # the numpy path: no recompilation per mutant
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env[var] = "1"
        return env

    @staticmethod
    def argv(target: Target) -> list[str]:
        # Plain asserts: no assertion rewriting (it would recompile the plugins' modules on
        # every run, PYTHONDONTWRITEBYTECODE being set); only pass or fail matters here.
        args = ["-x", "-q", "-p", "no:cacheprovider", "--assert=plain", *target.tests]
        return args + (["-k", target.select] if target.select else [])

    def _start_server(self) -> None:
        self.server = subprocess.Popen(
            [sys.executable, "-c", _SERVER],
            cwd=self.root,
            env=self.env(),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        if self.server.stdout.readline().strip() != "ready":
            raise SystemExit("mutation: the test server did not start")

    def close(self) -> None:
        if self.server is not None:
            self.server.stdin.close()
            try:
                self.server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.server.kill()
                self.server.wait()
            self.server = None

    def pytest(self, target: Target, timeout: float) -> tuple[bool, str]:
        """(passed, first failing test or reason)."""
        log = self.root / ".mutation-log"
        if self.fork:
            if self.server is None:
                self._start_server()
            job = {"argv": self.argv(target), "log": str(log), "timeout": timeout}
            self.server.stdin.write(json.dumps(job) + "\n")
            self.server.stdin.flush()
            code = json.loads(self.server.stdout.readline())["code"]
            out = log.read_text(encoding="utf-8", errors="replace")
        else:
            cmd = [sys.executable, "-m", "pytest", *self.argv(target)]
            try:
                run = subprocess.run(
                    cmd,
                    cwd=self.root,
                    env=self.env(),
                    capture_output=True,
                    text=True,
                    timeout=timeout,
                )
                code, out = run.returncode, run.stdout + run.stderr
            except subprocess.TimeoutExpired:
                code, out = "timeout", ""
        if code == 0:
            return True, ""
        if code == "timeout":
            return False, "timeout"
        failed = re.search(r"^(?:FAILED|ERROR) (\S+)", out, re.M)
        return False, failed.group(1) if failed else f"exit {code}"

    def run(self, mutant: Mutant, target: Target, timeout: float) -> Result:
        file = self.root / mutant.path
        start = time.perf_counter()
        file.write_text(mutant.text, encoding="utf-8")
        try:
            passed, why = self.pytest(target, timeout)
        finally:
            file.write_text(self.originals[mutant.path], encoding="utf-8")
        return Result(mutant, not passed, time.perf_counter() - start, why)


def make_workers(n: int, tmp: Path, files: list[str], fork: bool) -> list[Worker]:
    workers = []
    for i in range(n):
        root = tmp / f"copy{i}"
        for rel in files:
            dest = root / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, dest)
        workers.append(Worker(root, fork=fork))
    return workers


def check_isolation(worker: Worker) -> None:
    """The copy's package must be the one imported, or the results would mean nothing."""
    code = "import pelican_pin, sys; sys.stdout.write(pelican_pin.__file__)"
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=worker.root,
        env=worker.env(),
        capture_output=True,
        text=True,
        check=True,
    )
    if not Path(run.stdout).resolve().is_relative_to(worker.root.resolve()):
        raise SystemExit(f"mutation: the copy is not isolated: pelican_pin comes from {run.stdout}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=2, help="parallel pytest runs (default 2)")
    parser.add_argument(
        "--only", default="", help="comma-separated targets (analytic,kernels,params,urdf)"
    )
    parser.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    parser.add_argument("--verbose", action="store_true", help="print every mutant's outcome")
    parser.add_argument(
        "--equivalent",
        action="store_true",
        help="run only the mutants listed as equivalent, to confirm that none is killed",
    )
    parser.add_argument(
        "--no-fork",
        action="store_true",
        help="start a fresh interpreter per mutant (slower; the default forks a preloaded one)",
    )
    args = parser.parse_args(argv)
    chosen = {t.strip() for t in args.only.split(",") if t.strip()}
    unknown = chosen - {t.name for t in TARGETS}
    if unknown:
        parser.error(f"unknown target(s) {sorted(unknown)}; known: {[t.name for t in TARGETS]}")
    targets = [t for t in TARGETS if not chosen or t.name in chosen]

    plan: list[tuple[Target, Mutant]] = []
    equivalent: list[tuple[Mutant, str]] = []
    for target in targets:
        source = (ROOT / target.path).read_text(encoding="utf-8")
        for m in target.mutants(target.path, source):
            reason = equivalent_reason(m)
            if reason:
                equivalent.append((m, reason))
            elif not args.equivalent:
                plan.append((target, m))
            if reason and args.equivalent:
                plan.append((target, m))
    if args.equivalent:
        equivalent = []
    if args.list:
        for _, m in plan:
            print(f"{m.path}:{m.line}: {m.change}")
        for m, reason in equivalent:
            print(f"{m.path}:{m.line}: {m.change}  [equivalent: {reason}]")
        print(f"{len(plan)} mutants to run, {len(equivalent)} known equivalent")
        return 0
    for target in targets:
        if not target.tests:
            raise SystemExit(f"mutation: no tests found for {target.name}")

    jobs = max(1, args.jobs)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pelican-mutation-") as tmp:
        fork = hasattr(os, "fork") and not args.no_fork
        workers = make_workers(jobs, Path(tmp), source_files(), fork)
        for w in workers:
            w.originals = {t.path: (w.root / t.path).read_text(encoding="utf-8") for t in targets}
        try:
            check_isolation(workers[0])
            # Baseline: each target's tests pass on the unchanged copy (for Python files, on the
            # re-generated source the mutants are made from), and give the timeout.
            timeouts = {}
            for target in targets:
                source = workers[0].originals[target.path]
                text = (
                    ast.unparse(ast.parse(source)) + "\n" if target.path.endswith(".py") else source
                )
                base = workers[0].run(Mutant(target.path, 0, "baseline", text), target, 600)
                if base.killed:
                    raise SystemExit(
                        f"mutation: the tests fail on the unchanged {target.path} ({base.why}); "
                        "fix them first"
                    )
                timeouts[target.name] = 5 * base.seconds + 30
                print(
                    f"baseline {target.name}: {len(target.tests)} test files pass in {base.seconds:.1f} s"
                )
            print(f"running {len(plan)} mutants on {jobs} worker(s)...", flush=True)
            free = list(workers)
            lock = threading.Lock()

            def run_one(target: Target, m: Mutant) -> Result:
                with lock:
                    worker = free.pop()
                try:
                    return worker.run(m, target, timeouts[target.name])
                finally:
                    with lock:
                        free.append(worker)

            results: list[Result] = []
            with ThreadPoolExecutor(max_workers=jobs) as pool:
                futures = [pool.submit(run_one, t, m) for t, m in plan]
                progress = _progress(len(futures))
                for future in as_completed(futures):
                    r = future.result()
                    results.append(r)
                    progress(r, args.verbose)
        finally:
            for w in workers:
                w.close()
    elapsed = time.perf_counter() - started
    if args.equivalent:
        return report_equivalent(results, elapsed)
    return report(results, equivalent, targets, elapsed)


def report_equivalent(results: list[Result], elapsed: float) -> int:
    """For ``--equivalent``: every listed mutant must survive, or the list is wrong."""
    killed = [r for r in results if r.killed]
    for r in killed:
        print(f"  listed as equivalent but killed by {r.why}: {r.mutant.path}:{r.mutant.line}: ")
        print(f"      {r.mutant.change}")
    print(
        f"\n{len(results) - len(killed)}/{len(results)} listed equivalent mutants survive "
        f"({elapsed:.0f} s)" + ("" if not killed else ": fix EQUIVALENT")
    )
    return 1 if killed else 0


def _progress(total: int) -> Callable[[Result, bool], None]:
    try:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="mutant", file=sys.stderr, disable=not sys.stderr.isatty())
    except ImportError:
        bar = None
    done = [0]

    def step(r: Result, verbose: bool) -> None:
        done[0] += 1
        if bar is not None:
            bar.update(1)
            if done[0] == total:
                bar.close()
        if verbose or not r.killed:
            excuse = _match(r.mutant, EXCUSED)
            state = (
                f"killed by {r.why}" if r.killed else "survived (excused)" if excuse else "SURVIVED"
            )
            print(
                f"[{done[0]}/{total}] {r.mutant.path}:{r.mutant.line}: {r.mutant.change}: {state}"
            )

    return step


def report(
    results: list[Result],
    equivalent: list[tuple[Mutant, str]],
    targets: list[Target],
    elapsed: float,
) -> int:
    print()
    survivors = sorted(
        (r for r in results if not r.killed), key=lambda r: (r.mutant.path, r.mutant.line)
    )
    excused = [(r, _match(r.mutant, EXCUSED)) for r in survivors]
    excused = [(r, why) for r, why in excused if why]
    real = [r for r in survivors if not _match(r.mutant, EXCUSED)]
    for target in targets:
        mine = [r for r in results if r.mutant.path == target.path]
        killed = sum(r.killed for r in mine)
        eq = sum(m.path == target.path for m, _ in equivalent)
        ex = sum(r.mutant.path == target.path for r, _ in excused)
        counted = len(mine) - ex
        rate = 100.0 * killed / counted if counted else 100.0
        print(
            f"{target.name:9s} {target.path}: {len(mine)} mutants run, {killed} killed, "
            f"{counted - killed} survived ({rate:.1f} %), {ex} excused, {eq} known equivalent "
            f"(not run); tests: {' '.join(target.tests)}"
        )
    groups: dict[str, list[Mutant]] = {}
    for m, reason in equivalent:
        groups.setdefault(f"equivalent, not run: {reason}", []).append(m)
    for r, reason in excused:
        groups.setdefault(f"survived, excused: {reason}", []).append(r.mutant)
    if groups:
        print("\nequivalent mutants:")
        for reason, ms in groups.items():
            print(f"  {len(ms)} x {reason}")
            for m in ms:
                print(f"      {m.path}:{m.line}: {m.change}")
    if real:
        print("\nSURVIVORS:")
        for r in real:
            print(f"  {r.mutant.path}:{r.mutant.line}: {r.mutant.change}")
            print(f"      {r.mutant.source_line}")
    total = len(results) - len(excused)
    killed = total - len(real)
    rate = 100.0 * killed / total if total else 100.0
    print(
        f"\nkill rate: {killed}/{total} = {rate:.1f} % of the non-equivalent mutants "
        f"({elapsed:.0f} s)"
    )
    return 0 if not real else 1


if __name__ == "__main__":
    sys.exit(main())
