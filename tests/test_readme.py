"""README.md, read as a CommonMark parser reads it: closed fences, and every Python block runs.

The README is parsed with markdown-it-py (the CommonMark reference rules): a closing fence
followed by text is not a closing fence, so the block runs on and swallows what follows. The
Python blocks then run in order, as a reader pasting them into one session would: one fresh
namespace shared by the blocks, a temporary working directory (blocks may write files). A
block that needs an optional extra is skipped, with the reason, only when that extra is
missing. Figures that change with the code (mutation scores) are not typed in the README.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
from dataclasses import dataclass
from pathlib import Path

import psutil
import pytest

markdown_it = pytest.importorskip(
    "markdown_it", reason="the README test needs markdown-it-py (a CommonMark parser)"
)

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: Text in a block -> (module it needs, the extra that installs it).
NEEDS_EXTRA = {'backend="numba"': ("numba", "fast")}
_FENCE_LINE = re.compile(r"^ {0,3}(`{3,}|~{3,})(.*)$")


@dataclass(frozen=True)
class Fence:
    info: str
    markup: str
    content: str
    first: int  # 1-based line of the opening fence
    last: int  # 1-based line of the closing fence (or of the last line when unclosed)


def fences(text: str) -> list[Fence]:
    """The fenced code blocks of ``text``, as CommonMark parses them."""
    parser = markdown_it.MarkdownIt("commonmark")
    return [
        Fence(tok.info.strip(), tok.markup, tok.content, tok.map[0] + 1, tok.map[1])
        for tok in parser.parse(text)
        if tok.type == "fence"
    ]


def fence_problems(text: str) -> list[str]:
    """Why the fences of ``text`` are not what their author meant (empty when they are)."""
    lines = text.splitlines()
    problems = []
    edges = set()
    for f in fences(text):
        edges.update((f.first, f.last))
        closing = _FENCE_LINE.match(lines[f.last - 1]) if f.last > f.first else None
        if not (
            closing
            and closing.group(1)[0] == f.markup[0]
            and len(closing.group(1)) >= len(f.markup)
            and not closing.group(2).strip()
        ):
            problems.append(f"line {f.first}: the ```{f.info} block is never closed")
        for k, line in enumerate(f.content.splitlines(), start=f.first + 1):
            m = _FENCE_LINE.match(line)
            if m and m.group(1)[0] == f.markup[0] and len(m.group(1)) >= len(f.markup):
                edges.add(k)
                problems.append(
                    f"line {k}: {line.strip()[:40]!r} is inside the block opened on line "
                    f"{f.first} (a fence followed by text closes nothing)"
                )
    for k, line in enumerate(lines, start=1):
        if k not in edges and line.lstrip().startswith(("```", "~~~")):
            problems.append(f"line {k}: a fence line that opens or closes no block")
    return problems


def test_fence_check_catches_text_after_a_closing_fence():
    good = "a\n\n```python\nx = 1\n```\n\nb\n\n```sh\nls\n```\n"
    assert fence_problems(good) == []
    assert [f.info for f in fences(good)] == ["python", "sh"]
    bad = "```python\nx = 1\n``` and then prose\n\n### Next\n\n```python\ny = 2\n```\n"
    found = fence_problems(bad)
    assert any("line 3" in p and "closes nothing" in p for p in found), found
    assert any("line 7" in p for p in found), found  # the swallowed opening fence
    assert fence_problems("```python\nx = 1\n")  # never closed


def test_every_fence_is_closed_with_nothing_after_it():
    problems = fence_problems(README.read_text(encoding="utf-8"))
    assert not problems, "README.md:\n" + "\n".join(problems)


def test_no_changing_figures_typed_in_the_readme():
    text = README.read_text(encoding="utf-8")
    typed = re.findall(r"\d[\d,]* of \d[\d,]* [\w -]*mutants", text)
    assert not typed, f"mutation scores belong in benchmarks/README.md, not the README: {typed}"
    assert "benchmarks/README.md" in text
    assert (ROOT / "benchmarks" / "README.md").is_file()


# --- the Python blocks, run in order in one namespace ---------------------------------------

BLOCKS = [f for f in fences(README.read_text(encoding="utf-8")) if f.info == "python"]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """The shared namespace and working directory of the README's Python blocks."""
    state = {"namespace": {"__name__": "__readme__"}, "cwd": tmp_path_factory.mktemp("readme")}
    state["failed"] = None
    yield state
    from pelican_pin import viz

    viz.shutdown()


def _our_servers() -> list[psutil.Process]:
    found = []
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.NoSuchProcess):
            if any("_serve_loopback" in part for part in child.cmdline()):
                found.append(child)
    return found


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 4, [b.first for b in BLOCKS]


@pytest.mark.parametrize("block", BLOCKS, ids=[f"line-{b.first}" for b in BLOCKS])
def test_python_block_runs(block, session, monkeypatch):
    if session["failed"] is not None:
        pytest.skip(f"the block on line {session['failed']} failed; this one shares its names")
    for marker, (module, extra) in NEEDS_EXTRA.items():
        if marker in block.content and importlib.util.find_spec(module) is None:
            pytest.skip(f"needs the optional extra {extra!r} ({module} is not installed)")
    monkeypatch.chdir(session["cwd"])
    session["failed"] = block.first
    # Blank lines first: a traceback's line numbers are the README's own.
    code = compile("\n" * block.first + block.content, str(README), "exec")
    with contextlib.redirect_stdout(io.StringIO()):
        exec(code, session["namespace"])
    session["failed"] = None
    left = _our_servers()
    assert not left, f"the block on line {block.first} left meshcat servers running: {left}"


# --- the shell blocks: every pelican-pin command parses as written ------------------------


def _commands() -> list[tuple[int, list[str]]]:
    import shlex

    found = []
    for f in fences(README.read_text(encoding="utf-8")):
        if f.info not in ("sh", "bash", "console", "shell"):
            continue
        for k, line in enumerate(f.content.splitlines(), start=f.first + 1):
            words = shlex.split(line, comments=True)
            if words[:1] == ["pelican-pin"]:
                found.append((k, words[1:]))
    return found


def test_the_readme_shows_pelican_pin_commands():
    assert len(_commands()) >= 15


@pytest.mark.parametrize("line, argv", _commands(), ids=[f"line-{k}" for k, _ in _commands()])
def test_every_command_of_the_readme_parses(line, argv, capsys):
    """Parsed only (the commands that run are tested in test_cli and the like): an option
    renamed or dropped fails here, with the README's line."""
    from pelican_pin.cli import build_parser

    try:
        args = build_parser().parse_args(argv)
    except SystemExit:
        pytest.fail(f"README.md line {line}: {' '.join(argv)}: {capsys.readouterr().err}")
    assert callable(args.func)
