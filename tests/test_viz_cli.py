"""pelican_pin.cli.viz: ``pelican-pin view``, ``animate`` and ``picture``.

Pages are decoded into meshcat's drawing commands; pictures use a stand-in for Chromium that
keeps the page it was given (the real browser is test_browser.py's).
"""

from __future__ import annotations

import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import urllib.request

import numpy as np
import psutil
import pytest

import book
import viz_support as support
from pelican_pin.cli import build_parser, main
from pelican_pin.cli import viz as cli_viz
from pelican_pin.viz import export, framing, screenshots
from viz_support import (
    book_point,
    camera_of,
    commands,
    last_transform,
    listening_ports,
    our_servers,
    port_of,
    tip_keys,
    wait_gone,
)

# Fixtures of viz_support, active in this module (no_server_left: autouse)
no_server_left = support.no_server_left


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "kill"])
def test_cli_view_prints_the_url_and_stops_its_server(stop):
    proc = subprocess.Popen(
        [sys.executable, "-m", "pelican_pin", "view", "--q", "0.5", "-0.5", "--frames"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    try:
        url = None
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            try:
                line = lines.get(timeout=1)
            except queue.Empty:
                assert proc.poll() is None, proc.stderr.read()
                continue
            if line.startswith("meshcat viewer: "):
                url = line.split(": ", 1)[1].strip()
        assert url and url.startswith("http://127.0.0.1:")
        servers = [
            p
            for p in psutil.Process(proc.pid).children()
            if "_serve_loopback" in " ".join(p.cmdline())
        ]
        assert len(servers) == 1
        with urllib.request.urlopen(url, timeout=10) as reply:
            assert reply.status == 200
        proc.send_signal(stop)
        assert proc.wait(timeout=20) == 0
        assert wait_gone(servers[0].pid, within=5)
        assert port_of(url) not in listening_ports()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _cmdline(process: psutil.Process) -> list[str]:
    try:
        return process.cmdline()
    except psutil.Error:  # gone, or a zombie
        return []


def test_cli_picture_stopped_by_sigterm_stops_chromium_and_cleans_up(tmp_path):
    """`timeout 15 pelican-pin picture ...` left Chromium running (its own session, which the
    signal does not reach) and the temporary page and profile folders behind."""
    fake = tmp_path / "bin"
    fake.mkdir()
    chromium = fake / "chromium"
    chromium.write_text("#!/bin/sh\nexec sleep 300\n")
    chromium.chmod(0o755)
    temp = tmp_path / "tmp"
    temp.mkdir()
    env = {**os.environ, "PATH": f"{fake}{os.pathsep}{os.environ['PATH']}", "TMPDIR": str(temp)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "pelican_pin", "picture", "--q", "0.3", "0.3", "--out",
         str(tmp_path / "p.png")],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        sleeper = None
        deadline = time.monotonic() + 60
        while sleeper is None and time.monotonic() < deadline:  # Chromium started: the page built
            assert proc.poll() is None, proc.stderr.read()
            found = [c for c in psutil.Process(proc.pid).children(recursive=True)
                     if "sleep" in " ".join(_cmdline(c))]  # fmt: skip
            sleeper = found[0] if found else None
            time.sleep(0.1)
        assert sleeper is not None
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 130
        assert wait_gone(sleeper.pid, within=5)
        assert list(temp.iterdir()) == []
        assert not (tmp_path / "p.png").exists()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_cli_view_rejects_nan():
    assert main(["view", "--q", "nan", "0"]) == 2


def test_cli_animate_writes_the_reference_trajectory(tmp_path, capsys):
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    out = tmp_path / "pelican.html"
    assert main(["animate", "--out", str(out), "--t-final", "2", "--fps", "10"]) == 0
    printed = capsys.readouterr()
    assert "wrote" in printed.out
    # the library's steps are logged; the command line shows them on stderr, one line each
    assert "starting a meshcat server on 127.0.0.1 ...\n" in printed.err
    assert "meshcat server stopped\n" in printed.err
    cmds = commands(out.read_text(encoding="utf-8"))
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/pelican/visuals/tip_0"]
    keys = {tr["name"]: tr for tr in clip["tracks"]}[".position"]["keys"]
    t = np.linspace(0.0, 2.0, 21)
    qd = trajectory.reference(t)[0]
    # the 21 samples are keyframes (at 30 clip frames a second), with keyframes added between
    # them, linearly in joint space, so that no joint moves more than 0.05 rad from one to the
    # next (meshcat interpolates each link's placement on its own)
    times = np.array([k["time"] for k in keys]) / 30.0
    tips = np.array([k["value"] for k in keys])
    at = np.searchsorted(times, t - 1e-9)
    np.testing.assert_allclose(times[at], t, rtol=0, atol=1e-12)
    assert np.allclose(tips[at], book_point(qd, book.L1, book.L2), atol=1e-12)
    from pelican_pin.viz.inputs import pose_at

    between = np.array([pose_at(t, qd, x) for x in times])
    assert np.allclose(tips, book_point(between, book.L1, book.L2), atol=1e-12)
    assert np.abs(np.diff(between, axis=0)).max() <= 0.05 + 1e-12 and len(keys) > 21
    # --reference, as picture takes it, names the default: the same page
    again = tmp_path / "again.html"
    assert (
        main(["animate", "--reference", "--out", str(again), "--t-final", "2", "--fps", "10"]) == 0
    )
    (same,) = [
        c for c in commands(again.read_text(encoding="utf-8")) if c["type"] == "set_animation"
    ]
    assert same == anim


@pytest.mark.parametrize(
    "argv",
    [
        ["animate", "--out", "x.html", "--fps", "0"],
        ["animate", "--out", "x.html", "--t-final", "-1"],
        ["animate", "--out", "x.html", "--t-final", "1e6"],
        ["animate", "--out", os.path.join("no-such-folder", "x.html")],
        ["animate", "--out", "x.html", "--reference", "--from", "run.npz"],
    ],
)
def test_cli_animate_rejects_bad_options(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pytest.importorskip("pelican_pin.trajectory")
    assert main(argv) == 2
    assert not (tmp_path / "x.html").exists()


@pytest.fixture(scope="module")
def saved_runs(tmp_path_factory) -> dict:
    """A single and a batched closed-loop run (0.5 s), saved as by `simulate --out`."""
    sim = pytest.importorskip("pelican_pin.sim")
    from pelican_pin.control import PDGravity

    folder = tmp_path_factory.mktemp("runs")
    pd = PDGravity(kp=30.0, kv=[7.0, 3.0], qd=[0.5, 0.3])
    one = sim.simulate(pd, q0=[0.0, 0.0], dq0=[0.0, 0.0], t_final=0.5)
    two = sim.simulate(pd, q0=[[0.0, 0.0], [1.0, -0.5]], dq0=[0.0, 0.0], t_final=0.5)
    one.save_npz(folder / "one.npz")
    two.save_npz(folder / "two.npz")
    return {"one": (folder / "one.npz", one), "two": (folder / "two.npz", two)}


def test_cli_animate_plays_a_saved_simulation(saved_runs, tmp_path, capsys):
    path, run = saved_runs["one"]
    out = tmp_path / "run.html"
    assert main(["animate", "--from", str(path), "--out", str(out), "--fps", "20"]) == 0
    assert "wrote" in capsys.readouterr().out
    cmds = commands(out.read_text(encoding="utf-8"))
    times, tips = tip_keys(cmds)
    t, q = np.asarray(run.t), np.asarray(run.q)
    on_the_resampled_path(times, tips, t, q, np.linspace(0.0, 0.5, 11))  # at 20 fps
    (line,) = [
        c for c in cmds if c["type"] == "set_object" and c["path"] == "/meshcat/pelican/path"
    ]
    buf = line["object"]["geometries"][0]["data"]["attributes"]["position"]
    points = np.frombuffer(buf["array"].data, dtype=np.float32).reshape(-1, 3)
    assert np.allclose(points, book_point(q, book.L1, book.L2), atol=1e-6)  # the path: every step


def test_cli_animate_picks_one_run_of_a_batch(saved_runs, tmp_path, capsys):
    path, run = saved_runs["two"]
    out = tmp_path / "second.html"
    assert main(["animate", "--from", str(path), "--out", str(out)]) == 2
    assert "--run" in capsys.readouterr().err and not out.exists()
    assert main(["animate", "--from", str(path), "--out", str(out), "--run", "2"]) == 2
    assert main(["animate", "--from", str(path), "--out", str(out), "--run", "1"]) == 0
    times, tips = tip_keys(commands(out.read_text(encoding="utf-8")))
    t, q = np.asarray(run.t), np.asarray(run.q)[:, 1]
    on_the_resampled_path(times, tips, t, q, np.append(np.arange(15) / 30.0, 0.5))  # 30 fps


def on_the_resampled_path(times, tips, t, q, samples):
    """The keyframes hold the run resampled at ``samples`` (linearly), and between them more
    keyframes on the straight joint-space segments, no joint moving more than 0.05 rad."""
    at = np.stack([np.interp(samples, t, q[:, k]) for k in range(2)], -1)
    assert np.isin(np.round(samples, 9), np.round(times, 9)).all()
    between = np.stack([np.interp(times, samples, at[:, k]) for k in range(2)], -1)
    assert np.allclose(tips, book_point(between, book.L1, book.L2), atol=1e-12)
    assert np.abs(np.diff(between, axis=0)).max() <= 0.05 + 1e-12


def _no_work(*args, **kwargs):
    raise AssertionError("the work started before the output path was checked")


@pytest.mark.parametrize(
    "argv",
    [
        ["animate", "--from", "run.npz"],
        ["animate", "--t-final", "2"],
        ["picture", "--q", "0.5", "1.0"],
        ["picture", "--reference", "--time", "1.2"],
    ],
    ids=["animate-from", "animate", "picture", "picture-time"],
)
def test_cli_output_into_a_missing_folder_fails_first(argv, tmp_path, monkeypatch, capsys):
    for module, name in [
        (export, "build_page"),
        (export, "Viewer"),
        (cli_viz, "_recording"),
        (screenshots, "chromium_path"),
        (screenshots, "render"),
    ]:
        monkeypatch.setattr(module, name, _no_work)
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", os.path.join("missing", "out.file")]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "missing" in err, err
    assert not our_servers()


def _fake_chromium(monkeypatch) -> dict:
    """Photograph nothing: record the page and the size Chromium would have been given."""
    seen: dict = {}

    def render(exe, page, size, budget_ms, timeout):
        seen.update(page=page.read_text(encoding="utf-8"), size=size)
        return b"\x89PNG not really"

    found = shutil.which("true")  # an executable stands for Chromium: render never runs it
    monkeypatch.setattr(screenshots, "find_chromium", lambda: found)
    monkeypatch.setattr(screenshots, "render", render)
    return seen


def test_cli_picture_of_a_pose(tmp_path, monkeypatch, capsys):
    seen = _fake_chromium(monkeypatch)
    out = tmp_path / "arm.png"
    argv = ["picture", "--q", "0.5", "1.0", "--out", str(out), "--size", "640", "480"]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    assert out.read_bytes() == b"\x89PNG not really" and seen["size"] == (640, 480)
    cmds = commands(seen["page"])
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(np.array([0.5, 1.0]), book.L1, book.L2), atol=1e-12)
    assert ".dg { display: none" in seen["page"]  # no control panel in a picture
    assert camera_of(cmds)[2] == framing.FIT_FIELD_OF_VIEW  # the arm fills it
    assert not our_servers()


def test_cli_picture_at_a_time(saved_runs, tmp_path, monkeypatch):
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    seen = _fake_chromium(monkeypatch)
    out = tmp_path / "at.png"
    assert main(["picture", "--reference", "--time", "1.2", "--out", str(out)]) == 0
    tip = last_transform(commands(seen["page"]), "/meshcat/pelican/visuals/tip_0")
    qd = trajectory.reference(np.array([1.2]))[0][0]
    assert np.allclose(tip[:3, 3], book_point(qd, book.L1, book.L2), atol=1e-12)
    # (5.7) holds for every t >= 0: a time past the default 10 s extends the path drawn
    assert main(["picture", "--reference", "--time", "12.5", "--out", str(out)]) == 0
    tip = last_transform(commands(seen["page"]), "/meshcat/pelican/visuals/tip_0")
    qd = trajectory.reference(np.array([12.5]))[0][0]
    assert np.allclose(tip[:3, 3], book_point(qd, book.L1, book.L2), atol=1e-12)
    path, run = saved_runs["two"]
    argv = ["picture", "--from", str(path), "--run", "1", "--time", "0.25", "--out", str(out)]
    assert main([*argv, "--framing", "workspace"]) == 0
    cmds = commands(seen["page"])
    t, q = np.asarray(run.t), np.asarray(run.q)[:, 1]
    at = np.array([np.interp(0.25, t, q[:, k]) for k in range(2)])
    tip = last_transform(cmds, "/meshcat/pelican/visuals/tip_0")
    assert np.allclose(tip[:3, 3], book_point(at, book.L1, book.L2), atol=1e-12)
    assert camera_of(cmds)[1:] == (framing.DEFAULT_DISTANCE, 75.0)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--q", "0", "0", "--time", "1"], "need a trajectory"),
        (["--reference", "--time", "11", "--t-final", "5"], "--time 11 s is after --t-final 5 s"),
        (["--reference", "--time", "-1"], "outside the trajectory, which runs from 0 to 10 s"),
        # inf said "after --t-final 10 s ... raise --t-final", which no --t-final reaches
        (["--reference", "--time", "inf"], r"--time must be a finite number of seconds, got inf$"),
        (["--reference", "--time", "nan"], r"--time must be a finite number of seconds, got nan$"),
        (["--reference", "--run", "1"], "--from"),
        (["--q", "nan", "0"], "NaN"),
        (["--size", "0", "600"], "size"),
        (["--from", "no-such-run.npz"], "no-such-run.npz"),
        (
            ["--q", "1", "1", "--from", "run.npz"],
            r"^pelican-pin picture: error: --q and --from both",
        ),
        (["--reference", "--from", "run.npz"], r"--reference and --from both say what to draw"),
    ],
)
def test_cli_picture_rejects_bad_options(argv, match, tmp_path, monkeypatch, capsys):
    _fake_chromium(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["picture", *argv, "--out", "x.png"]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert not (tmp_path / "x.png").exists()
    assert not our_servers()


def test_cli_picture_is_a_png(tmp_path, monkeypatch, capsys):
    _fake_chromium(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["picture", "--out", "x.jpg"]) == 2  # Chromium would write PNG bytes in it
    assert "'x.jpg': a picture is a PNG; give a name ending in .png" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [] and not our_servers()


@pytest.mark.parametrize(
    ("command", "option", "shown"),
    [
        ("animate", None, True),
        ("animate", "--no-controls", False),
        ("animate", "--controls", True),
        ("picture", None, False),
        ("picture", "--controls", True),
        ("picture", "--no-controls", False),
    ],
)
def test_cli_controls_are_one_switch_in_both_commands(
    command, option, shown, tmp_path, monkeypatch
):
    """``--controls`` / ``--no-controls`` in both: a page shows meshcat's panel by default, a
    picture hides it (the panel would cover the arm)."""
    seen = _fake_chromium(monkeypatch)
    out = tmp_path / ("a.html" if command == "animate" else "a.png")
    argv = [command, "--out", str(out), *([option] if option else [])]
    if command == "animate":
        argv += ["--t-final", "0.5", "--fps", "4"]
    assert main(argv) == 0
    page = out.read_text("utf-8") if command == "animate" else seen["page"]
    assert (".dg { display: none" not in page) is shown


def test_cli_animate_samples_the_reference_every_1_over_fps_and_draws_its_whole_path(tmp_path):
    """--fps 2.5 over 1 s gave 3 frames (linspace of round(T fps) + 1), 2 a second, while a saved
    run is sampled every 1/fps s and its end; and the path was the polygon through the frames."""
    trajectory = pytest.importorskip("pelican_pin.trajectory")
    out = tmp_path / "slow.html"
    assert main(["animate", "--out", str(out), "--t-final", "1", "--fps", "2.5"]) == 0
    cmds = commands(out.read_text(encoding="utf-8"))
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/pelican/visuals/tip_0"]
    keys = {tr["name"]: tr for tr in clip["tracks"]}[".position"]["keys"]
    times = np.array([k["time"] for k in keys]) / 30.0  # (30 clip frames a second)
    frames = np.array([0.0, 0.4, 0.8, 1.0])  # every 1/2.5 s, and the end
    np.testing.assert_allclose(times[np.searchsorted(times, frames - 1e-9)], frames, atol=1e-12)
    (path,) = [c for c in cmds if c["path"] == "/meshcat/pelican/path"]
    data = path["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    points = np.frombuffer(data.data, np.float32).reshape(-1, 3)
    t = np.linspace(0.0, 1.0, 101)  # (5.7) at 100 samples a second, as picture draws it
    want = book_point(trajectory.reference(t).q, book.L1, book.L2)
    np.testing.assert_allclose(points, want, atol=1e-6)  # (float32 in the page)


def test_cli_no_trail_draws_no_path(tmp_path):
    pytest.importorskip("pelican_pin.trajectory")
    out = tmp_path / "bare.html"
    argv = ["animate", "--out", str(out), "--t-final", "1", "--fps", "5", "--no-trail"]
    assert main(argv) == 0
    assert "/meshcat/pelican/path" not in {c["path"] for c in commands(out.read_text("utf-8"))}
    # --no-path, its former name, still works
    assert build_parser().parse_args(["animate", "--out", "x", "--no-path"]).no_trail


@pytest.mark.parametrize("command", ["animate", "picture"])
def test_cli_t_final_past_a_saved_run_s_end_is_refused(command, saved_runs, tmp_path, capsys):
    # It was clamped to the run's end, while --time past the end was an error.
    path, _ = saved_runs["one"]
    out = tmp_path / ("x.html" if command == "animate" else "x.png")
    assert main([command, "--from", str(path), "--out", str(out), "--t-final", "0.6"]) == 2
    err = capsys.readouterr().err
    assert "--t-final 0.6 s is past the recording's end: it lasts 0.5 s" in err
    assert not out.exists()
