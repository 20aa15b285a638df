"""The wheel: built, installed into a fresh virtual environment outside the repo, and used there."""

import os
import subprocess
import sys
import sysconfig
import textwrap
import venv
import zipfile
from pathlib import Path

import pytest

import book

REPO = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "build",
            "--wheel",
            "--no-isolation",
            "--outdir",
            str(out),
            str(REPO),
        ],
        check=True,
        capture_output=True,
        cwd=REPO,
    )
    (whl,) = out.glob("pelican_pin-*.whl")
    return whl


def test_wheel_ships_the_urdf_as_package_data(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        assert "pelican_pin/data/pelican.urdf" in names
        shipped = zf.read("pelican_pin/data/pelican.urdf").decode()
        entry_points = zf.read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert shipped == (REPO / "urdf" / "pelican.urdf").read_text(encoding="utf-8")
    assert "pelican-pin = pelican_pin.cli:main" in entry_points
    assert not any(n.startswith(("tests/", "notebooks/", "benchmarks/")) for n in names)
    assert "pelican_pin/py.typed" in names  # type checkers read the package's hints
    # every sub-package of the layout ships
    for package in ("cli", "verify", "properties"):
        assert f"pelican_pin/{package}/__init__.py" in names


def test_installed_wheel_loads_the_model_from_another_directory(wheel, tmp_path):
    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    purelib = Path(
        subprocess.check_output(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            text=True,
        ).strip()
    )
    # Reuse the dependencies installed here (pin, numpy, ...) behind the new environment's own
    # site-packages, so the wheel installed there is what gets imported, not this checkout.
    deps = sysconfig.get_paths()["purelib"]
    (purelib / "zz_reuse_deps.pth").write_text(f"import site; site.addsitedir({deps!r})\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
         "--target", str(purelib), str(wheel)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    script = textwrap.dedent(
        f"""
        import pathlib, pinocchio as pin, numpy as np, pelican_pin
        here = pathlib.Path(pelican_pin.__file__).resolve()
        assert here.is_relative_to(pathlib.Path({str(env_dir)!r}).resolve()), here
        path = pelican_pin.urdf_path()
        assert path.is_relative_to(here.parent), path
        model = pelican_pin.load_model()
        data = model.createData()
        m = pin.crba(model, data, np.zeros(2))
        assert abs(m[1, 1] - ({book.M2} * {book.LC2} ** 2 + {book.I2})) < 1e-12, m
        print("ok", model.nq, path.name)
        """
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    run = subprocess.run(
        [str(python), "-c", script], cwd=work, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["ok", "2", "pelican.urdf"]
