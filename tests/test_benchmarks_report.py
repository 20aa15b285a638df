"""benchmarks/report.py: the page it writes from the scripts' output (the scripts not run)."""

import importlib.util
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture
def report(monkeypatch):
    spec = importlib.util.spec_from_file_location("bench_report", HERE / "report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ran = []

    def run(script):
        ran.append(script)
        return f"output of {script}", 1.0, 0

    monkeypatch.setattr(module, "run", run)
    module.ran = ran
    return module


def page(report, tmp_path, *args):
    out = tmp_path / "README.md"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sys, "argv", ["report.py", *args, "--out", str(out)])
        assert report.main() == 0
    return out.read_text(encoding="utf-8")


def test_only_replaces_its_own_section_and_keeps_the_others(report, tmp_path):
    """Before: ``--only bench_batch.py`` wrote a page holding that section alone."""
    every = sorted(p.name for p in HERE.glob("bench_*.py"))
    assert len(every) >= 3
    first = page(report, tmp_path)
    assert report.ran == every
    for script in every:
        assert f"## `{script}`" in first and f"output of {script}" in first
    report.ran.clear()
    (tmp_path / "README.md").write_text(first.replace("output of", "old output of"), "utf-8")
    second = page(report, tmp_path, "--only", every[1])
    assert report.ran == [every[1]]
    for script in every:
        want = "output of" if script == every[1] else "old output of"
        section = second.split(f"## `{script}`")[1].split("\n## ")[0]
        assert f"\n{want} {script}\n" in section
    assert [line for line in second.splitlines() if line.startswith("## `")] == [
        f"## `{s}`" for s in every
    ]


def test_only_on_a_new_page_writes_the_scripts_run(report, tmp_path):
    text = page(report, tmp_path, "--only", "bench_fuse.py")
    assert report.ran == ["bench_fuse.py"]
    assert [line for line in text.splitlines() if line.startswith("## `")] == ["## `bench_fuse.py`"]


def test_only_refuses_a_script_that_does_not_exist_before_writing(report, tmp_path, capsys):
    """Before: ``--only bench_fuse`` (no ``.py``) ran nothing, wrote the error into the page as
    that script's section, and returned success."""
    out = tmp_path / "README.md"
    out.write_text("the page as it was", "utf-8")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sys, "argv", ["report.py", "--only", "bench_nothing", "--out", str(out)])
        with pytest.raises(SystemExit) as exc:
            report.main()
    assert exc.value.code == 2
    assert "no benchmark named bench_nothing.py: the scripts are bench_batch.py" in (
        capsys.readouterr().err
    )
    assert out.read_text("utf-8") == "the page as it was" and report.ran == []


def test_only_takes_a_script_s_name_without_py(report, tmp_path):
    every = sorted(p.name for p in HERE.glob("bench_*.py"))
    page(report, tmp_path, "--only", every[0].removesuffix(".py"))
    assert report.ran == [every[0]]
