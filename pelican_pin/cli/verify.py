"""``pelican-pin verify``: run :func:`pelican_pin.verify.run` and print its report."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .._io import distinct, output_path, write_text
from ..errors import PelicanError
from ..params import PELICAN, parse_params
from ..verify import run
from .output import params_files

__all__ = ["register_cli"]


def _command(args: argparse.Namespace) -> int:
    # Checked before the work: the JSON file's folder and the parameters.
    json_path = (
        output_path(args.json, "the JSON report", (".json",))
        if args.json not in (None, "-")
        else None
    )
    distinct(**{"--urdf": args.urdf, **params_files(args.params), "--json": json_path})
    params = parse_params(args.params)
    report = run(
        urdf=args.urdf,
        samples=args.samples,
        seed=args.seed,
        params=params,
        all_proofs=args.all_proofs,
    )
    if args.json == "-":
        sys.stdout.write(report.to_json() + "\n")
        return 0 if report.ok else 1
    if json_path is not None:  # before the table: a reader leaving early (| head) keeps it
        try:
            write_text(json_path, report.to_json() + "\n", "the JSON report")
        except OSError as exc:
            raise PelicanError(f"cannot write the JSON report to {args.json}: {exc}") from exc
    is_book = params == PELICAN
    where = args.urdf or (
        "the shipped urdf/pelican.urdf" if is_book else "the URDF generated from the given params"
    )
    against = "the book (Table 5.1)" if is_book else f"the given params ({params.changes()})"
    print(
        f"pelican-pin verify: {where} against {against}, "
        f"{args.samples} random states (seed {args.seed}) plus hand-picked ones"
    )
    print()
    if "bounds" in report.extra:
        from .properties import bounds_table

        if is_book:
            print("Table 5.2 (book) beside the recomputed and the tight constants:")
        else:
            print("Table 5.2's formulas (Table 4.1) and the tight constants for the given params:")
        print(bounds_table(report.extra["bounds"]))
        print()
    for name, why in report.extra.get("skipped", {}).items():
        print(f"skipped: {name}: {why}")
    if "skipped" in report.extra:
        print()
    print(report.table())
    statement = report.extra.get("derived", {}).get("statement")
    if statement:
        print(f"\nderived: {statement}")
    failed = [c for c in report.checks if not c.ok]
    for c in failed:
        print(
            f"  FAIL {c.section}: {c.name}: error {c.max_error:.3e} > {c.tolerance:.1e} {c.detail}"
        )
    if json_path is not None:
        print(f"wrote {args.json}")
    return 0 if report.ok else 1


def register_cli(subparsers: Any) -> None:
    """Add ``pelican-pin verify`` to the command line."""
    p = subparsers.add_parser(
        "verify",
        help="check the analytic model against Pinocchio on the URDF, and the URDF against Table 5.1",
        description=(
            "Evaluate every model quantity with the book's closed form and with Pinocchio on the "
            "URDF at seeded random and hand-picked states, check the URDF's numbers against "
            "Table 5.1, then the model's properties (skew-symmetry, Table 5.2) and the reference "
            "trajectory (5.7); print a table. With --params, the same for another arm: the "
            "closed form of those parameters against the URDF, and the URDF's numbers against "
            "them (the book's printed tables are then skipped, with the reason). Exit code 0 "
            "when everything agrees, 1 when a check fails, 2 for bad input (missing or "
            "malformed URDF, bad numbers or parameters, an output folder that does not exist)."
        ),
    )
    p.add_argument("--urdf", metavar="PATH", default=None, help="URDF file (default: shipped)")
    p.add_argument(
        "--samples", metavar="N", type=int, default=1000,
        help="random states of the faces' and the properties' checks (1000; the run grows by "
        "about 0.3 s per 1000 more); Table 5.2's inequalities always take 100,000 pairs",
    )  # fmt: skip
    p.add_argument("--seed", metavar="S", type=int, default=0, help="random seed (0)")
    p.add_argument(
        "--all-proofs",
        action="store_true",
        help="also run the slow exact proofs of the derived section (seconds each)",
    )
    p.add_argument(
        "--params",
        nargs="+",
        action="extend",
        default=None,
        metavar="NAME=VALUE|FILE",
        help="the arm the URDF should describe: Table 5.1 with these changes (e.g. m2=3.0 "
        "l1=0.3) or a .json/.toml file of them; without --urdf, the URDF generated from them",
    )
    p.add_argument(
        "--json",
        metavar="FILE",
        nargs="?",
        const="-",
        default=None,
        help="write the report as JSON to FILE (to standard output, without the table, if no FILE)",
    )
    p.set_defaults(func=_command)
