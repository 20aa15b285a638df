"""The ``pelican-pin`` command: verify | view | animate | picture | plot | simulate | identify |
urdf | latex."""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from collections.abc import Sequence
from typing import Any

from .. import __version__
from ..errors import PelicanError

__all__ = ["main"]

# Modules that add sub-commands: each defines ``register_cli(subparsers)``, which adds its
# parsers with ``set_defaults(func=...)``; ``func(args)`` returns the exit code. Heavy imports
# (meshcat, matplotlib, scipy) happen inside ``func``, so ``pelican-pin verify`` stays quick.
_CLI_MODULES = ("verify", "trajectory", "viz", "sim")


def _urdf_command(args: argparse.Namespace) -> int:
    from .._io import output_path
    from ..params import STANDARD_GRAVITY, parse_params
    from ..urdf import urdf_string

    out = None if args.out == "-" else output_path(args.out, "URDF file (--out)")
    params = parse_params(args.params)
    if params.g != STANDARD_GRAVITY:
        print(
            f"pelican-pin urdf: note: g = {params.g:g} is not written: a URDF carries no gravity "
            "(every consumer applies its own, -9.81 z by default); give it to verify or simulate "
            "with --params",
            file=sys.stderr,
        )
    _emit(urdf_string(params), out, "URDF file (--out)")
    return 0


def _emit(text: str, out: Any, what: str) -> None:
    """``text`` to standard output (``out`` None) or atomically to the checked path ``out``."""
    from .._io import write_text

    if out is None:
        sys.stdout.write(text)
    else:
        write_text(out, text, what)
        print(f"wrote {out}")


def _latex_command(args: argparse.Namespace) -> int:
    from .._io import output_path
    from ..symbolic import latex

    out = None if args.out == "-" else output_path(args.out, "LaTeX file (--out)")
    _emit(latex(args.what) + "\n", out, "LaTeX file (--out)")
    return 0


def _identify_command(args: argparse.Namespace) -> int:
    from ..identification import command

    print(
        command(
            args.run,
            excite=args.excite,
            periods=args.periods,
            sigma=tuple(args.sigma),
            quantum=args.quantum,
            seed=args.seed,
            form=args.form,
            period=args.period,
            harmonics=args.harmonics,
            smoothing=args.smoothing,
            use_dq=args.use_dq,
        )
    )
    return 0


def _add_identify(sub: Any) -> None:
    p = sub.add_parser(
        "identify",
        help="estimate the base parameters θ from a recorded run (t, q, tau)",
        description="Least-squares identification of θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2] from "
        "a run file (.npz with t, q, tau and optionally dq; `pelican-pin simulate --out` files "
        "work). Prints the estimate, its standard errors, the regressor's condition number and "
        "whether positive masses and inertias produce it; with --excite, first simulates the "
        "excitation experiment with sensor noise and writes RUN.npz.",
    )
    p.add_argument("run", metavar="RUN.npz", help="run to identify (written first with --excite)")
    p.add_argument("--excite", action="store_true", help="simulate the excitation experiment first")
    p.add_argument("--periods", type=int, default=8, metavar="P", help="--excite: periods (8)")
    p.add_argument(
        "--sigma", nargs=2, type=float, default=(0.5, 0.05), metavar=("S1", "S2"),
        help="--excite: torque noise, N m",
    )  # fmt: skip
    p.add_argument(
        "--quantum", type=float, default=2 * math.pi / 2**14, metavar="RAD",
        help="--excite: position resolution, rad",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="--excite: noise seed (0)")
    p.add_argument(
        "--form", choices=("direct", "energy"), default="direct",
        help="τ = Y θ, or the energy form (no q̈)",
    )  # fmt: skip
    p.add_argument(
        "--period", default="auto", metavar="T|auto|none",
        help="period of a periodic record, s; auto: the file's own",
    )  # fmt: skip
    p.add_argument("--harmonics", type=int, default=20, help="Fourier harmonics kept (20)")
    p.add_argument(
        "--smoothing", type=float, default=0.1, metavar="S",
        help="local differentiation window, s (0.1)",
    )  # fmt: skip
    p.add_argument("--use-dq", action="store_true", help="use the file's dq, not differentiated q")
    p.set_defaults(func=_identify_command)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pelican-pin",
        description="The CICESE Pelican arm (Kelly, Santibanez and Loria, ch. 5) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"pelican-pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser(
        "urdf",
        help="print or write the generated URDF (Table 5.1, or another arm with --set)",
        description="Print or write the URDF generated from Table 5.1, or from Table 5.1 with "
        "some parameters changed (--set m2=3.0 l1=0.3, or a .json/.toml file of them). The "
        "file is written atomically; its folder must exist.",
    )
    p.add_argument("--out", default="-", help="file to write ('-' for standard output)")
    p.add_argument(
        "--set",
        "--params",
        dest="params",
        nargs="+",
        default=None,
        metavar="NAME=VALUE|FILE",
        help="change parameters of Table 5.1 (l1 l2 lc1 lc2 m1 m2 I1 I2 g, SI units), or read "
        "them from a .json/.toml file",
    )
    p.set_defaults(func=_urdf_command)
    p = sub.add_parser(
        "latex",
        help="LaTeX of M, C, g (and more) derived by Euler-Lagrange (the symbolic extra)",
        description="LaTeX of the model derived by Euler-Lagrange from Fig. 5.2's geometry "
        "(pelican_pin.symbolic), for a notebook or a paper.",
    )
    p.add_argument(
        "what",
        nargs="*",
        default=["M", "C", "g"],
        metavar="NAME",
        help="M C g tau K1 K2 U1 U2 K U L C1 C2 Mdot J Jdot com1 com2 tip dtau_dq dtau_dv Y "
        "theta (default: M C g)",
    )
    p.add_argument("--out", default="-", help="file to write ('-' for standard output)")
    p.set_defaults(func=_latex_command)
    _add_identify(sub)
    for name in _CLI_MODULES:
        try:
            module = importlib.import_module(f"{__package__}.{name}")
        except ModuleNotFoundError as exc:  # a command whose module is not part of this build
            if exc.name != f"{__package__}.{name}":
                raise
            continue
        module.register_cli(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PelicanError as exc:
        print(f"pelican-pin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
