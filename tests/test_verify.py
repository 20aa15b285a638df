"""``pelican-pin verify``: passes on the shipped URDF, fails on a URDF that is not the book's."""

import json
import subprocess
import sys

import numpy as np
import pytest

import book
import pelican_pin._io
import pelican_pin.cli.verify as verify_cli
import states
from pelican_pin import (
    PELICAN,
    JointLimits,
    PelicanError,
    PelicanParams,
    urdf_path,
    urdf_string,
    verify,
)
from pelican_pin.cli import main
from pelican_pin.quantities import FACE_QUANTITIES
from pelican_pin.report import Check
from pelican_pin.urdf import write_urdf
from pelican_pin.verify.book import book_section
from pelican_pin.verify.faces import faces_section
from pelican_pin.verify.states import sampled_states

SHARED = {
    "fk",
    "jacobian",
    "jacobian_dot",
    "det_jacobian",
    "is_singular",
    "ik",
    "inertia",
    "inertia_dot",
    "coriolis",
    "coriolis_exercise",
    "gravity",
    "nonlinear_effects",
    "torque",
    "forward_dynamics",
    "state_derivative",
    "kinetic_energy",
    "potential_energy",
    "total_energy",
    "lagrangian",
}


def test_the_shared_quantities_are_the_registrys():
    # the faces section compares every quantity of the registry outside the derivatives
    assert {n for n, q in FACE_QUANTITIES.items() if q.group != "derivatives"} == SHARED


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def flip_axis(text, joint):
    """The URDF with the axis of ``joint`` reversed (0 0 1 -> 0 0 -1)."""
    start = text.index(f'<joint name="{joint}"')
    at = text.index('<axis xyz="0 0 1"/>', start)
    return text[:at] + '<axis xyz="0 0 -1"/>' + text[at + len('<axis xyz="0 0 1"/>') :]


def test_run_on_the_shipped_urdf_agrees():
    report = verify.run(samples=1000, seed=0)
    assert report.ok
    sections = {"faces", "book", "derivatives", "properties", "trajectory", "derived"}
    assert {c.section for c in report.checks} == sections
    faces = {c.name for c in report.checks if c.section == "faces"}
    assert faces == SHARED
    book_checks = [c for c in report.checks if c.section == "book"]
    assert len(book_checks) >= 12
    for c in report.checks:
        assert 0 <= c.max_error <= c.tolerance
        assert c.detail  # every tolerance has its reason
    assert report.extra["faces"]["random_states"] == 1000
    assert report.extra["faces"]["hand_picked_states"] > 0


def test_every_section_has_the_shared_signature(model):
    assert faces_section in verify.SECTIONS and book_section in verify.SECTIONS
    for section in verify.SECTIONS:
        checks, extras = section(model, 20, 1)
        assert checks and all(isinstance(c, Check) for c in checks)
        assert isinstance(extras, dict)


def test_the_table_and_the_exit_code(capsys):
    assert main(["verify", "--samples", "200"]) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if line.startswith("section"))
    for column in ("quantity", "max error", "tolerance", "verdict"):
        assert column in header
    for name in SHARED:
        assert f" {name} " in out
    assert "checks:" in out and "0 failed" in out and "the model agrees" in out
    assert "FAIL" not in out


def test_json_to_stdout_is_only_json(capsys):
    assert main(["verify", "--json", "--samples", "50", "--seed", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is True and data["samples"] == 50 and data["seed"] == 3
    assert {c["name"] for c in data["checks"] if c["section"] == "faces"} == SHARED
    for c in data["checks"]:
        assert {"name", "max_error", "tolerance", "ok"} <= set(c)
        assert c["ok"] is True and c["max_error"] <= c["tolerance"]


def test_json_to_a_file_and_the_table_to_stdout(tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["verify", "--samples", "50", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "the model agrees" in printed and f"wrote {out}" in printed
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["ok"] is True and len(data["checks"]) == len(verify.run(samples=50).checks)


def test_the_same_seed_gives_the_same_report():
    a = verify.run(samples=100, seed=7).to_dict()
    b = verify.run(samples=100, seed=7).to_dict()
    assert a["checks"] == b["checks"]


def verify_file(path, tmp_path, *extra):
    """Run ``pelican-pin verify --urdf path``: (exit code, printed text, failed checks)."""
    report = tmp_path / "report.json"
    code = main(["verify", "--urdf", str(path), "--samples", "100", "--json", str(report), *extra])
    data = json.loads(report.read_text(encoding="utf-8"))
    return code, data, {(c["section"], c["name"]) for c in data["checks"] if not c["ok"]}


@pytest.mark.parametrize(
    ("field", "book_value", "book_check"),
    [
        ("m1", book.M1, "m1 (link 1 mass)"),
        ("m2", book.M2, "m2 (link 2 mass)"),
        ("lc1", book.LC1, "lc1 (centre of mass 1)"),
        ("lc2", book.LC2, "lc2 (centre of mass 2)"),
        ("I1", book.I1, "I1 (izz of link 1)"),
        ("I2", book.I2, "I2 (izz of link 2)"),
        ("l1", book.L1, "l1 (elbow placement)"),
        ("l2", book.L2, "l2 (tip offset)"),
    ],
)
def test_a_urdf_with_one_number_1_percent_off_fails(
    tmp_path, capsys, field, book_value, book_check
):
    wrong = PELICAN.replace(**{field: book_value * 1.01})
    path = write(tmp_path, f"{field}.urdf", urdf_string(wrong))
    code, data, bad = verify_file(path, tmp_path)
    assert code == 1 and data["ok"] is False
    out = capsys.readouterr().out
    assert "MISMATCH" in out and f"FAIL book: {book_check}" in out
    assert ("book", book_check) in bad
    faces = {name for section, name in bad if section == "faces"}
    assert faces, "the faces must disagree too, not only the book check"
    if field.startswith(("m", "I")) or field == "lc2":
        assert {"inertia", "torque", "kinetic_energy"} <= faces
    if field == "l2":
        assert {"fk", "jacobian"} <= faces


@pytest.mark.parametrize("joint", ["shoulder", "elbow"])
def test_a_urdf_with_a_reversed_joint_axis_fails(tmp_path, capsys, joint):
    path = write(tmp_path, "axis.urdf", flip_axis(urdf_string(), joint))
    code, _, bad = verify_file(path, tmp_path)
    assert code == 1
    assert "FAIL book: joint axes = +z" in capsys.readouterr().out
    # the Pinocchio face refuses the model (q would turn the other way): one failing check
    # per section that compares with it, saying why; the book section still checks the file
    face = "Pinocchio face of the URDF"
    assert {(s, face) for s in ("faces", "derivatives", "properties", "trajectory")} <= bad
    assert ("book", "joint axes = +z") in bad


def test_a_much_shorter_arm_fails_rather_than_erroring(tmp_path, capsys):
    # Some IK targets of the book's arm are out of this arm's reach: a FAIL, exit code 1.
    path = write(tmp_path, "short.urdf", urdf_string(PELICAN.replace(l2=0.1)))
    code, data, bad = verify_file(path, tmp_path)
    assert code == 1 and ("faces", "ik") in bad
    (ik,) = [c for c in data["checks"] if c["name"] == "ik"]
    assert "targets unreachable" in ik["detail"]


def test_a_urdf_rotated_the_wrong_way_fails(tmp_path):
    # Gravity along +y of the book frame: the face refuses it, saying so; the book's check too.
    text = urdf_string().replace('rpy="1.5707963267948966 0 0"', 'rpy="-1.5707963267948966 0 0"', 1)
    code, data, bad = verify_file(write(tmp_path, "flipped.urdf", text), tmp_path)
    assert code == 1
    assert {("faces", "Pinocchio face of the URDF"), ("book", "gravity = -g y")} <= bad
    (face,) = [c for c in data["checks"] if c["section"] == "faces"]
    assert "gravity is [0.0, 9.81" in face["detail"] and "along -y" in face["detail"]


def test_inertias_outside_the_planar_dynamics_are_not_checked(tmp_path):
    # ixx and iyy do not enter the planar dynamics: changing them is not an error.
    text = urdf_string().replace('ixx="0.1213"', 'ixx="0.2"', 1)
    assert verify.run(urdf=write(tmp_path, "ixx.urdf", text), samples=50).ok


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "URDF file not found"),
        ("<robot><link", "malformed URDF"),
        ('<robot name="x"><link name="a"/></robot>', "not a Pelican arm"),
    ],
)
def test_bad_files_exit_2_with_a_clear_message(tmp_path, capsys, content, message):
    path = tmp_path / "bad.urdf"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    assert main(["verify", "--urdf", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin verify: error:") and message in err


def test_bad_numbers_exit_2(capsys):
    assert main(["verify", "--samples", "0"]) == 2
    assert "samples must be an integer >= 1" in capsys.readouterr().err
    assert main(["verify", "--seed", "-1"]) == 2
    assert "seed must be an integer >= 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["verify", "--samples", "many"])
    assert exc.value.code == 2


def test_unwritable_json_file_exits_2(tmp_path, capsys):
    assert main(["verify", "--samples", "10", "--json", str(tmp_path / "no" / "dir.json")]) == 2
    assert "cannot write the JSON report" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"samples": 2.5}, r"samples must be an integer >= 1, got 2\.5"),
        ({"samples": True}, r"samples must be an integer >= 1, got True"),
        ({"samples": -3}, r"samples must be an integer >= 1, got \-3"),
        ({"seed": "0"}, r"seed must be an integer >= 0, got '0'"),
        ({"urdf": 3}, r"urdf must be a path \(str or Path\) or None, got int"),
        # "no" and 1 ran the slow proofs (any truthy value), before any check said so
        ({"all_proofs": "no"}, r"all_proofs must be True or False, got 'no'"),
        ({"all_proofs": 1}, r"all_proofs must be True or False, got 1"),
    ],
    ids=repr,
)
def test_run_rejects_bad_arguments(kwargs, match):
    with pytest.raises(PelicanError, match=match):
        verify.run(**kwargs)


def test_the_installed_command_runs():
    run = subprocess.run(
        [sys.executable, "-m", "pelican_pin", "verify", "--samples", "100"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "the model agrees" in run.stdout


# --- any arm: --params / params= ------------------------------------------------------------------


def test_a_variant_urdf_verifies_against_its_params(tmp_path, capsys):
    path = tmp_path / "m2.urdf"
    write_urdf(path, PELICAN.replace(m2=3.0))
    # as the book's arm it fails (the URDF is not Table 5.1) ...
    code, _, bad = verify_file(path, tmp_path)
    assert code == 1 and ("book", "m2 (link 2 mass)") in bad
    # ... as the arm it was generated from, everything agrees
    code, data, bad = verify_file(path, tmp_path, "--params", "m2=3.0")
    assert code == 0 and data["ok"] is True and not bad, bad
    out = capsys.readouterr().out
    assert "against the given params (m2 = 3 (Table 5.1: 2.0458))" in out
    # a change in the 8th digit was printed as the book's own number
    assert PELICAN.replace(m2=2.0458001).changes() == "m2 = 2.0458001 (Table 5.1: 2.0458)"
    assert "the model agrees" in out
    assert data["params"]["m2"] == 3.0 and data["params_are_table_5_1"] is False
    sections = {c["section"] for c in data["checks"]}
    assert sections == {
        "faces",
        "params",
        "derivatives",
        "properties",
        "trajectory",
        "derived",
    }  # "params" replaces "book"
    # the book's printed numbers are not compared with this arm, and the report says why
    # (the file is the URDF generated from m2 = 3: its limits are the Pelican's, as in memory;
    # the derived section's proofs of the printed table are said, not silently dropped)
    assert set(data["skipped"]) == {
        "book", "Table 5.2 printed values", "(5.7)'s peaks against the joint limits",
        "derived: the printed Table 5.2",
    }  # fmt: skip
    shown = sum(c["section"] == "derived" for c in data["checks"])
    # ("45 of 45" beside 40 rows, unexplained); one row more: the coverage check
    assert data["derived"]["proofs"] == shown - 1 + 5
    assert data["derived"]["statement"].endswith("; 5 of them, of the printed Table 5.2, not shown")
    assert "not Table 5.1 (m2 = 3" in data["skipped"]["book"]
    assert not [c for c in data["checks"] if c["name"].startswith("Table 5.2")]
    assert all(e["book"] is None for e in data["bounds"].values())
    assert "skipped: book:" in out and "skipped: Table 5.2 printed values:" in out
    # the bounds of Table 5.2's formulas are recomputed for m2 = 3 (kC1 = n² m2 l1 lc2)
    assert data["bounds"]["kC1"]["recomputed"] == pytest.approx(4 * 3.0 * book.L1 * book.LC2)


def test_a_variant_urdf_fails_clearly_against_other_params(tmp_path, capsys):
    path = tmp_path / "m2.urdf"
    write_urdf(path, PELICAN.replace(m2=3.0))
    code, data, bad = verify_file(path, tmp_path, "--params", "m2=2.5")
    assert code == 1 and data["ok"] is False
    out = capsys.readouterr().out
    assert "FAIL params: m2 (link 2 mass)" in out and "vs the given params: 2.5 kg" in out
    assert {("faces", "inertia"), ("faces", "torque"), ("params", "m2 (link 2 mass)")} <= bad
    # the other parameters still agree: only m2 is named
    assert {name for section, name in bad if section == "params"} == {"m2 (link 2 mass)"}


def test_run_with_params_in_python(tmp_path):
    variant = PelicanParams(**states.VARIANT)  # every parameter changed, g = 7.5 included
    generated = verify.run(samples=100, params=variant)  # the URDF generated from it
    assert generated.ok and generated.meta["urdf"] == "generated"
    path = tmp_path / "variant.urdf"
    write_urdf(path, variant)
    # a URDF has no gravity: the model gets params.g, so the dynamics agree with g = 7.5;
    # params= takes what --params takes (a mapping, NAME=VALUE pairs, a file)
    assert verify.run(urdf=path, samples=100, params=states.VARIANT).ok
    pairs = " ".join(f"{k}={v}" for k, v in states.VARIANT.items())
    assert verify.run(urdf=path, samples=100, params=pairs).ok
    assert not verify.run(urdf=path, samples=100).ok  # not the book's arm
    # the IK targets follow the arm: inside its annulus |l1 - l2| < r < l1 + l2
    p = sampled_states(100, 0, variant)["p"]
    r = np.hypot(p[:, 0], p[:, 1])
    assert (r > 0.08).all() and (r < 0.54).all()
    with pytest.raises(PelicanError, match="unknown parameter 'M2'"):
        verify.run(params={"M2": 3.0})


def test_a_heavier_arm_verifies_its_generated_urdf_whose_limits_are_the_pelican_s(tmp_path):
    # (5.7) needs ~218 N m at the shoulder of an m2 = 100 kg arm: the Pelican's motors' 150 N m
    # are not this arm's, so the peaks are reported, not checked, for the generated URDF
    report = verify.run(samples=30, params={"m2": 100.0})
    assert report.ok
    assert not [c for c in report.checks if c.name.startswith("peak |")]
    assert (
        "Pelican's motor limits"
        in report.extra["skipped"]["(5.7)'s peaks against the joint limits"]
    )
    assert report.extra["trajectory"]["peak_torque"][0] > 150.0
    # the same URDF from a file (as `pelican-pin urdf --params m2=100 --out` writes it): the
    # same verdict (it failed the peaks from the file and passed them in memory)
    path = tmp_path / "heavy.urdf"
    write_urdf(path, PELICAN.replace(m2=100.0))
    from_file = verify.run(urdf=path, samples=30, params={"m2": 100.0})
    assert from_file.ok and "(5.7)'s peaks against the joint limits" in from_file.extra["skipped"]
    # a URDF with limits of its own is checked against them: too low fails, enough passes
    for effort, ok in (((150.0, 15.0 + 1e-9), False), ((300.0, 60.0), True)):
        write_urdf(path, PELICAN.replace(m2=100.0), limits=JointLimits(effort=effort))
        own = verify.run(urdf=path, samples=30, params={"m2": 100.0})
        failed = {c.name for c in own.checks if not c.ok}
        assert own.ok is ok and "(5.7)'s peaks against the joint limits" not in own.extra["skipped"]
        assert failed == (set() if ok else {"peak |τ1| along (5.7) <= effort limit (shoulder)",
                                            "peak |τ2| along (5.7) <= effort limit (elbow)"})  # fmt: skip


def test_samples_beyond_what_a_run_can_hold_are_refused_before_any_work():
    assert verify.MAX_SAMPLES == 10_000_000
    with pytest.raises(PelicanError, match=r"samples must be an integer <= 10,000,000"):
        verify.run(samples=10**12)


def test_an_arm_without_gravity_verifies():
    report = verify.run(samples=20, params={"g": 0.0})  # PelicanParams allows it: no gravity
    assert report.ok
    checks = {c.name: c for c in report.checks}
    assert checks["gravity = -g y"].max_error == 0.0
    attained = checks["kg tight constant attained: 1 - worst LHS/RHS"]
    assert attained.max_error == 0.0 and "the constant is 0" in attained.detail


def test_params_from_a_file(tmp_path):
    arm = tmp_path / "arm.json"
    arm.write_text(json.dumps({"m2": 3.0, "I2": 0.02}), encoding="utf-8")
    report = tmp_path / "report.json"
    assert main(["verify", "--samples", "50", "--params", str(arm), "--json", str(report)]) == 0
    data = json.loads(report.read_text(encoding="utf-8"))
    assert data["urdf"] == "generated" and data["params"]["I2"] == 0.02


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ("mass=3", "unknown parameter 'mass'"),
        ("m2=heavy", "'heavy' is not a number"),
        ("lc2=0.5", "beyond the end of its link"),
        ("arm.toml", "parameter file not found"),
    ],
)
def test_bad_params_exit_2_listing_the_names(capsys, monkeypatch, params, message):
    monkeypatch.setattr(verify_cli, "run", no_work)
    assert main(["verify", "--params", params]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pelican-pin verify: error:") and message in err
    if "file" not in message:
        assert "accepted names: l1, l2, lc1, lc2, m1, m2, I1, I2, g" in err


def test_the_book_run_still_checks_the_printed_tables():
    report = verify.run(samples=50, params=PELICAN)
    names = {c.name for c in report.checks}
    assert "PELICAN = Table 5.1" in names and "Table 5.2 kg: printed 23.94 vs formula" in names
    assert "skipped" not in report.extra and report.meta["params_are_table_5_1"] is True


# --- the JSON report: its path is checked first, the file written atomically ---------------------


def no_work(*args, **kwargs):
    raise AssertionError("the verification ran before its inputs were checked")


def test_json_into_a_missing_folder_fails_before_the_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(verify_cli, "run", no_work)
    assert main(["verify", "--json", str(tmp_path / "missing" / "r.json")]) == 2
    err = capsys.readouterr().err
    assert "cannot write the JSON report" in err and "does not exist" in err


def test_json_report_is_written_atomically(tmp_path, monkeypatch):
    out = tmp_path / "report.json"
    out.write_text('{"previous": true}', encoding="utf-8")

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(pelican_pin._io.os, "fsync", interrupted)
    assert main(["verify", "--samples", "10", "--json", str(out)]) == 130
    assert json.loads(out.read_text(encoding="utf-8")) == {"previous": True}
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]


def test_the_derived_section_says_the_formulas_are_proven(capsys):
    pytest.importorskip("sympy", reason="the optional extra 'symbolic' is not installed")
    assert main(["verify", "--samples", "50"]) == 0
    out = capsys.readouterr().out
    assert "derived: " in out and "proven equal to the Euler-Lagrange derivation" in out
    report = verify.run(samples=20)
    derived = [c for c in report.checks if c.section == "derived"]
    assert len(derived) >= 30 and all(c.ok and c.max_error == 0 for c in derived)


def test_without_sympy_the_derived_section_is_skipped_saying_why(monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "sympy", None)
    assert main(["verify", "--samples", "50"]) == 0
    out = capsys.readouterr().out
    assert "skipped: derived:" in out and "pelican-pin[symbolic]" in out


def test_the_slow_proofs_run_with_all_proofs_and_are_named_otherwise(monkeypatch):
    pytest.importorskip("sympy", reason="the optional extra 'symbolic' is not installed")
    from pelican_pin import symbolic

    report = verify.run(samples=20)
    assert report.extra["derived"]["left"] == list(symbolic.SLOW_PROOFS)
    assert "by the test suite or --all-proofs" in report.extra["derived"]["statement"]
    monkeypatch.setattr(symbolic, "SLOW_PROOFS", ("torque_dq",))  # a quick one stands in
    report = verify.run(samples=20, all_proofs=True)
    assert report.extra["derived"]["left"] == []
    names = {c.name for c in report.checks if c.section == "derived"}
    assert any(n.startswith("formulas.torque_dq") for n in names)


def test_a_negative_mass_fails_and_its_centre_of_mass_is_undefined_not_a_number(tmp_path):
    # The centre of mass of a link with mass -2.0458 kg was reported 7.2e63 m off.
    text = urdf_path().read_text(encoding="utf-8")
    path = tmp_path / "negative.urdf"
    path.write_text(
        text.replace(f'mass value="{book.M2}"', f'mass value="-{book.M2}"'), encoding="utf-8"
    )
    assert f'mass value="-{book.M2}"' in path.read_text(encoding="utf-8")
    code, data, bad = verify_file(path, tmp_path)
    assert code == 1 and {("book", "m2 (link 2 mass)"), ("book", "lc2 (centre of mass 2)")} <= bad
    (lc2,) = [c for c in data["checks"] if c["name"] == "lc2 (centre of mass 2)"]
    assert lc2["max_error"] is None  # inf in the report, null in JSON: no number
    (lc1,) = [c for c in data["checks"] if c["name"] == "lc1 (centre of mass 1)"]
    assert lc1["ok"] and lc1["max_error"] == 0.0


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('<origin xyz="0 -0.26 0" rpy="0 0 0"/>\n    <axis', '<origin xyz="0 -0.26 0.05" rpy="0 0 0"/>\n    <axis'),
        ('xyz="0 -0.0983 0"', 'xyz="0 -0.0983 0.03"'),
    ],
    ids=["elbow-layered", "com1-layered"],
)  # fmt: skip
def test_links_in_layers_along_the_axes_pass_the_book_check(old, new, tmp_path):
    # The book check measured lengths and centres of mass in 3-D: the elbow 5 cm along the
    # axis failed "l1 (elbow placement)" by 0.19, though the planar dynamics are the book's
    # and the Pinocchio face takes the model (README: links may sit in layers).
    text = urdf_path().read_text(encoding="utf-8")
    assert text.count(old) == 1
    path = tmp_path / "layered.urdf"
    path.write_text(text.replace(old, new), encoding="utf-8")
    code, _, bad = verify_file(path, tmp_path)
    assert (code, bad) == (0, set())
    moved = tmp_path / "moved.urdf"  # in the plane, the same 5 cm is a longer link 1
    moved.write_text(text.replace(old, new.replace("0 -0.26 0.05", "0 -0.31 0")), encoding="utf-8")
    if "-0.31" in moved.read_text(encoding="utf-8"):
        code, _, bad = verify_file(moved, tmp_path)
        assert code == 1 and ("book", "l1 (elbow placement)") in bad


def test_the_book_section_fails_a_model_of_three_joints():
    """The loaders refuse a third joint (``verify`` exits 2 on such a file, above); the book
    section says so of a model built without them, the rest of its checks unchanged."""
    import pinocchio as pin

    third = (
        '  <link name="wrist"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" '
        'ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>\n'
        '  <joint name="wrist" type="revolute"><parent link="link2"/><child link="wrist"/>'
        '<axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>\n'
        "</robot>"
    )
    model = pin.buildModelFromXML(urdf_string().replace("</robot>", third))
    assert (model.nq, model.nv) == (3, 3)
    checks, skipped = book_section(model, 0, 0)
    failed = [c.name for c in checks if not c.ok]
    assert failed == ["nq = nv = 2"] and skipped == {}
    (nq,) = [c for c in checks if c.name == "nq = nv = 2"]
    assert nq.max_error == 2.0
    good = book_section(pin.buildModelFromXML(urdf_string()), 0, 0)[0]
    assert all(c.ok for c in good) and good[0].name == "nq = nv = 2"
