"""``pelican-pin identify --from RUN.npz``: estimate the base parameters θ from a recorded run.

The library (:mod:`pelican_pin.identification`) is imported when the command runs, not when
the parser is built. The options are the library's keywords: ``--g`` and ``--l2`` are
``identify(g=..., l2=...)``, the two numbers of the arm that identification is told rather
than finds (other commands' ``--params`` describes a whole arm, which this one estimates).
"""

from __future__ import annotations

import argparse
import inspect
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._io import output_path
from .._validate import count, positive_time
from ..errors import PelicanError
from ..params import STANDARD_GRAVITY, PelicanParams
from .output import run_index

__all__ = ["identify_report"]


def _period(period: float | str | None, recorded: Any) -> float | None:
    """``period`` as seconds or None: ``"auto"`` is the record's own (``recorded``)."""
    if not isinstance(period, str):
        return None if period is None else positive_time("period", period)
    word = period.strip().lower()
    if word == "auto":
        return None if recorded is None else float(recorded)
    if word == "none":
        return None
    try:
        value = float(word)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise PelicanError(
            f"period must be a number of seconds > 0, 'auto' or 'none', got {period!r}"
        )
    return value


def _used(
    form: str, seconds: float | None, harmonics: int, smoothing: float, interval: float
) -> None:
    """Refuse an option given (not its default) that the chosen path does not read."""
    defaults = {k: v.default for k, v in inspect.signature(identify_report).parameters.items()}
    periodic = seconds is not None
    if not periodic and harmonics != defaults["harmonics"]:
        raise PelicanError(
            "--harmonics applies to a periodic record (Fourier differentiation: --period, or "
            "a record of its own period); this one is differentiated locally (--smoothing)"
        )
    if periodic and smoothing != defaults["smoothing"]:
        raise PelicanError(
            "--smoothing applies to local differentiation (--period none, or a record without "
            "a period); this record is periodic (Fourier differentiation, --harmonics)"
        )
    if form != "energy" and interval != defaults["interval"]:
        raise PelicanError("--interval applies to the energy form (--form energy)")


def identify_report(
    path: str | Path | None,
    *,
    excite: bool = False,
    periods: int = 8,
    sigma: Sequence[float] = (0.5, 0.05),
    quantum: float = 2 * math.pi / 2**14,
    seed: int = 0,
    form: str = "direct",
    period: float | str | None = "auto",
    harmonics: int = 20,
    smoothing: float = 0.1,
    use_dq: bool = False,
    g: float | None = None,
    run: int | None = None,
    interval: float = 0.1,
    max_condition: float = 1e4,
    l2: float | None = None,
) -> str:
    """What ``pelican-pin identify --from RUN.npz`` (or ``--excite [--out RUN.npz]``) prints.

    With ``excite``, first simulate :data:`~pelican_pin.identification.EXCITATION`
    (:func:`~pelican_pin.identification.simulate_excitation`) and write the record to ``path``
    (None: keep it in memory); without, read the record from ``path``.
    ``period``: seconds, ``"auto"`` (the record's own period, from its ``meta``, if it has
    one, else local differentiation) or ``"none"``/None (local). The arm in the record's
    ``meta`` (``params``), if any, is the reference of the error column. ``g`` (m/s²) None:
    the record's arm's (its ``meta``), else 9.81. ``run``: which run of a file holding a batch.
    ``interval``, ``max_condition``, ``l2``: as :func:`~pelican_pin.identification.identify`.
    """
    from .. import identification as ident
    from ..identification import records
    from ..identification.options import check_length, check_options
    from ..identification.theta import as_gravity

    lines = []
    _period(period, None)  # a malformed period is refused before any simulation
    settings: dict[str, Any] = {"interval": interval, "max_condition": max_condition, "l2": l2}
    harmonics, smoothing, interval, *_ = check_options(form, harmonics, smoothing, **settings)
    if g is not None:  # (and so is any other option)
        g = as_gravity(g)
    if excite and run is not None:
        raise PelicanError("--run picks a run of a recorded file (--from): --excite makes one")
    if excite:  # the options the simulated record will meet, checked before simulating it
        if use_dq:
            raise PelicanError(
                "--use-dq reads a recorded dq: the simulated record has none (q is measured)"
            )
        if g is not None:
            raise PelicanError(
                "--g is the gravity to assume for a recorded run (--from); the simulated "
                "record is made, and identified, at Table 5.1's g = 9.81 m/s^2"
            )
        seconds = _period(period, ident.EXCITATION.period)
        _used(form, seconds, harmonics, smoothing, interval)
        dt = inspect.signature(records.simulate_excitation).parameters["dt"].default  # its step
        periods, seed = count("periods", periods, 1), count("seed", seed, 0)
        length = periods * round(ident.EXCITATION.period / dt)  # the samples it will hold
        check_length(length, dt, form=form, period=seconds, harmonics=harmonics,
                     smoothing=smoothing, interval=interval)  # fmt: skip
        if path is not None:
            output_path(path, "identification record", (".npz",))  # before the simulation
        rec = ident.simulate_excitation(periods=periods, sigma=sigma, quantum=quantum, seed=seed)
        plural = "period" if periods == 1 else "periods"
        lines.append(
            f"simulated {periods} {plural} of the excitation ({ident.EXCITATION.period:g} s, "
            f"condition number {ident.EXCITATION.condition():.3g}): torque noise sigma = "
            f"{list(rec.meta['sigma'])} N m, q quantised to {quantum:.3g} rad"
        )
    else:
        given = {"periods": (periods, 8), "sigma": (tuple(sigma), (0.5, 0.05)),
                 "quantum": (quantum, 2 * math.pi / 2**14), "seed": (seed, 0)}  # fmt: skip
        unused = [name for name, (value, default) in given.items() if value != default]
        if unused:
            raise PelicanError(
                f"{', '.join(unused)} {'describes' if len(unused) == 1 else 'describe'} the "
                f"simulated experiment: give {'it' if len(unused) == 1 else 'them'} with "
                "excite (--excite), or leave them out to identify a recorded run"
            )
        if path is None:
            raise PelicanError(
                "identify needs a record: --from RUN.npz, or --excite to simulate one"
            )
        rec = ident.Record.load_npz(path)
    index = run_index(path, rec.q.shape[1:-1], run) if rec.q.ndim > 1 else None
    if index is not None:  # one run of a batch (its arrays are (T, *batch, 2), one shape)

        def one(a: Any) -> Any:
            return None if a is None else a.reshape(len(a), -1, 2)[:, index]

        rec = records.Record(rec.t, one(rec.q), one(rec.tau), one(rec.dq), rec.meta)
    seconds = _period(period, rec.meta.get("period"))
    _used(form, seconds, harmonics, smoothing, interval)
    reference = PelicanParams(**rec.meta["params"]) if "params" in rec.meta else None
    if g is None:
        g = reference.g if reference is not None else STANDARD_GRAVITY
        if g <= 0.0:
            raise PelicanError(
                f"{path} was recorded with g = {g:g} m/s^2 (its meta params): without gravity "
                "θ4 and θ5 do not act and cannot be identified; give the g to assume (--g)"
            )
    if use_dq and rec.dq is None:
        raise PelicanError(f"{path} has no dq array (use it without --use-dq)")
    est = ident.identify(
        rec.t,
        rec.q,
        rec.tau,
        rec.dq if use_dq else None,
        form=form,
        period=seconds,
        harmonics=harmonics,
        smoothing=smoothing,
        g=g,
        **settings,
    )
    lines.append(est.summary(reference))
    if excite and path is not None:  # written once the identification succeeded
        lines[0] += f"; wrote {rec.save_npz(path)}"
    return "\n".join(lines)


def _record_path(args: argparse.Namespace) -> str | None:
    """The one record file of ``RUN.npz``, ``--from`` and ``--out``, refused when they clash."""
    given = [(n, v) for n, v in (("RUN.npz", args.run), ("--from", args.source),
                                 ("--out", args.out)) if v is not None]  # fmt: skip
    if len(given) > 1:
        raise PelicanError(f"{' and '.join(n for n, _ in given)} both name the record: give one")
    name, path = given[0] if given else (None, None)
    if args.excite and name == "--from":
        raise PelicanError("--excite simulates the record and --from reads one: give one of them")
    if not args.excite and name == "--out":
        raise PelicanError("--out writes the simulated record: give it with --excite")
    # a record to read is never replaced by a slip of --excite; --out says "write here"
    if args.excite and name == "RUN.npz" and path is not None and Path(path).exists():
        raise PelicanError(
            f"{path} exists, and with --excite RUN.npz names the record to write: the "
            "simulation would replace it. To identify it, leave out --excite; to replace it "
            "with a simulated record, name it with --out"
        )
    return path


def _identify_command(args: argparse.Namespace) -> int:
    try:
        text = _report(args)
    except PelicanError as exc:  # the library's argument names, as the options are spelt
        message = str(exc)
        for name, option in (("max_condition", "--max-condition"), ("l2", "--l2")):
            if message.startswith(f"{name} must"):
                message = option + message[len(name) :]
        raise PelicanError(message.replace("math.inf accepts any", "inf accepts any")) from None
    print(text)
    return 0


def _report(args: argparse.Namespace) -> str:
    return identify_report(
        _record_path(args),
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
        g=args.g,
        run=args.which,
        interval=args.interval,
        max_condition=args.max_condition,
        l2=args.l2,
    )


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin identify (--from RUN.npz | --excite [--out RUN.npz]) [--form ...] ...``."""
    p = subparsers.add_parser(
        "identify",
        help="estimate the base parameters θ from a recorded run (t, q, tau)",
        description="Least-squares identification of θ = [a, b, d, m1 lc1 + m2 l1, m2 lc2] from "
        "a run file (.npz with t, q, tau and optionally dq; `pelican-pin simulate --out` files "
        "work). Prints the estimate, its standard errors, the regressor's condition number and "
        "whether positive masses and inertias produce it; with --excite, first simulates the "
        "excitation experiment with sensor noise (and writes it to --out).",
    )
    p.add_argument(
        "run", nargs="?", metavar="RUN.npz",
        help="the same as --from RUN.npz (or, with --excite, --out RUN.npz for a new file; "
        "--out replaces an existing one)",
    )  # fmt: skip
    p.add_argument(
        "--from", dest="source", metavar="RUN.npz",
        help="the run to identify: a `pelican-pin simulate --out` or `identify --out` file",
    )  # fmt: skip
    p.add_argument("--excite", action="store_true", help="simulate the excitation experiment first")
    p.add_argument("--out", metavar="RUN.npz", help="--excite: write the simulated record here")
    p.add_argument("--periods", type=int, default=8, metavar="P", help="--excite: periods (8)")
    p.add_argument(
        "--sigma", nargs=2, type=float, default=(0.5, 0.05), metavar=("S1", "S2"),
        help="--excite: torque noise, N m (0.5 0.05)",
    )  # fmt: skip
    p.add_argument(
        "--quantum", type=float, default=2 * math.pi / 2**14, metavar="RAD",
        help="--excite: position resolution, rad (2π/2¹⁴ = 3.83e-4)",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="--excite: noise seed (0)")
    p.add_argument(
        "--form", choices=("direct", "energy"), default="direct",
        help="τ = Y θ, or the energy form (no q̈)",
    )  # fmt: skip
    p.add_argument(
        "--period", default="auto", metavar="T|auto|none",
        help="period of a periodic record, s (auto: the file's own; none, or a file without "
        "one: local differentiation)",
    )  # fmt: skip
    p.add_argument("--harmonics", type=int, default=20, help="Fourier harmonics kept (20)")
    p.add_argument(
        "--smoothing", type=float, default=0.1, metavar="S",
        help="local differentiation window, s (0.1)",
    )  # fmt: skip
    p.add_argument(
        "--interval", type=float, default=0.1, metavar="S",
        help="energy form: the integration windows, s (0.1)",
    )  # fmt: skip
    p.add_argument(
        "--max-condition", type=float, default=1e4, metavar="K",
        help="refuse a regressor whose condition number is larger (1e4; inf accepts any)",
    )  # fmt: skip
    p.add_argument(
        "--l2", type=float, default=None, metavar="M",
        help="the length of link 2, m: adds lc2 <= l2 to the consistency check",
    )  # fmt: skip
    p.add_argument("--use-dq", action="store_true", help="use the file's dq, not differentiated q")
    p.add_argument(
        "--run", dest="which", type=int, default=None, metavar="K",
        help="which run of a file holding a batch of runs (0 <= K < the batch's size)",
    )  # fmt: skip
    p.add_argument(
        "--g", type=float, default=None, metavar="G",
        help="gravity, m/s^2 (default: the record's arm's, from its meta; else 9.81)",
    )  # fmt: skip
    p.set_defaults(func=_identify_command)
