"""The ``pelican-pin`` command: verify | view | animate | picture | plot | simulate | identify |
urdf | latex.

Every argparse parser, every print, table and plot of the package lives in this package, one
module per command (``cli/verify.py``, ``cli/sim.py``, ...); the library below it returns
values and never prints. :func:`main` is the entry point.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import logging
import os
import re
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from .. import __version__
from ..errors import PelicanError

__all__ = ["main"]

# Modules that add sub-commands: each defines ``register_cli(subparsers)``, which adds its
# parsers with ``set_defaults(func=...)``; ``func(args)`` returns the exit code. Heavy imports
# (meshcat, matplotlib, scipy) happen inside ``func``, so ``pelican-pin verify`` stays quick.
_CLI_MODULES = ("verify", "viz", "trajectory", "sim", "identify", "urdf", "latex")


class _Parser(argparse.ArgumentParser):
    """argparse, with ``-1e-3``, ``-2.5E+1`` and ``-inf`` read as values, as ``-1`` already is.

    Python 3.11's argparse takes a negative number written with an exponent for an option
    (``--dt -1e-3``: "expected one argument"); no option of ours starts with a digit, so a
    word that reads as a negative number is always a value. Sub-parsers inherit the class.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    #: The words being parsed (set by :func:`_parse`), for :meth:`error`'s hint.
    words: tuple[str, ...] = ()

    def error(self, message: str) -> NoReturn:
        """argparse's message, and for numbers written with commas (``--kp 30,30``, refused as
        an invalid float or as too few numbers) how several numbers are given (``30 30``)."""
        value = _INVALID.search(message)  # the word refused, else any of the words
        seen = (value[1],) if value else _Parser.words if "expected" in message else ()
        listed = next((w for w in seen if _LISTED.fullmatch(w)), None)
        if listed is not None and message.startswith("argument "):
            numbers = " ".join(w for w in listed.split(",") if w)
            message += f" (write numbers without commas, separated by spaces: {numbers})"
        super().error(message)


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)
_NUMBER = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
_LISTED = re.compile(rf"{_NUMBER}(,({_NUMBER})?)+")  # 30,30 and 7, (a comma and a space)
_INVALID = re.compile(r"invalid \w+ value: '(.*)'$")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pelican-pin",
        description="The CICESE Pelican arm (Kelly, Santibanez and Loria, ch. 5) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"pelican-pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    parser.commands = sub.choices  # type: ignore[attr-defined]  # (for main's messages)
    for name in _CLI_MODULES:
        try:
            module = importlib.import_module(f"{__package__}.{name}")
        except ModuleNotFoundError as exc:  # a command whose module is not part of this build
            if exc.name != f"{__package__}.{name}":
                raise
            continue
        module.register_cli(sub)
    return parser


class _Stderr(logging.Handler):
    """The library's INFO messages (``pelican_pin.*`` loggers), one line each on stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        print(self.format(record), file=sys.stderr, flush=True)


def _plain_streams() -> None:
    """On a terminal or pipe that cannot encode the model's symbols (λ, θ, q̇: an ASCII or
    Latin-1 locale), print them as ``?`` rather than fail mid-report with UnicodeEncodeError
    (which ``verify`` would have reported as exit 1, "a check failed")."""
    for stream in (sys.stdout, sys.stderr):
        try:
            "λθq̇²".encode(stream.encoding or "ascii")
        except (UnicodeEncodeError, LookupError):
            reconfigure = getattr(stream, "reconfigure", None)
            if reconfigure is not None:
                reconfigure(errors="replace")


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace:
    """``parser.parse_args``, with an unknown command or option said by its command's parser,
    with the closest name (argparse gave the top level's usage, and no hint)."""
    words = list(sys.argv[1:] if argv is None else argv)
    _Parser.words = tuple(words)
    try:
        return _parse_words(parser, words)
    finally:
        _Parser.words = ()


def _parse_words(parser: argparse.ArgumentParser, words: list[str]) -> argparse.Namespace:
    from .._names import did_you_mean

    commands: dict[str, argparse.ArgumentParser] = parser.commands  # type: ignore[attr-defined]
    first = next((w for w in words if not w.startswith("-")), None)
    if (
        first is not None
        and first not in commands
        and not {"-h", "--help", "--version"} & set(words[: words.index(first)])
    ):
        parser.error(
            f"unknown command {first!r}{did_you_mean(first, commands)}; the commands: "
            f"{', '.join(commands)}"
        )
    args, extra = parser.parse_known_args(words)
    if extra:
        command = commands[args.command]
        options = [o for a in command._actions for o in a.option_strings]
        hint = did_you_mean(extra[0].split("=")[0], options) if extra[0].startswith("-") else ""
        command.error(f"unrecognized arguments: {' '.join(extra)}{hint}")
    return args


def _warning(command: str, message: Warning | str, *args: Any, **kwargs: Any) -> None:
    print(f"pelican-pin {command}: warning: {message}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    _plain_streams()
    parser = build_parser()
    args = _parse(parser, argv)
    log, handler = logging.getLogger("pelican_pin"), _Stderr()
    level = log.level
    log.addHandler(handler)  # for this command only: the library is left as it was found
    log.setLevel(logging.INFO)
    try:
        with warnings.catch_warnings():  # the library's warnings, one line each, as errors are
            warnings.showwarning = functools.partial(_warning, args.command)
            code = int(args.func(args) or 0)
        sys.stdout.flush()  # (a closed pipe is found here, not at the interpreter's exit)
        return code
    except PelicanError as exc:
        text = str(exc).removeprefix(f"{args.command}: ")  # (latex's own, said once)
        print(f"pelican-pin {args.command}: error: {text}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader left (``pelican-pin verify | head -1``): no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # what is still buffered goes nowhere
        return 141  # as a shell reports a command ended by SIGPIPE
    except KeyboardInterrupt:
        return 130
    finally:
        log.removeHandler(handler)
        log.setLevel(level)
