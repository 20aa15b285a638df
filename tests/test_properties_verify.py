"""The properties section of pelican-pin verify (pelican_pin.verify.properties)."""

import json

import pytest

import book
import pelican_pin
from pelican_pin import PELICAN, PelicanError
from pelican_pin.verify.properties import SectionResult, verify_section

# m2 l1 lc2, the factor of every Coriolis term, from the book's Table 5.1 (hand-computed here).
B = book.M2 * book.L1 * book.LC2
NAMES = ("lambda_max", "lambda_min", "kM", "kC1", "kC2", "kg")


def test_verify_section(model):
    checks, extra = verify_section(model, 1000, 0)
    failed = [c for c in checks if not c.ok]
    assert not failed, failed
    assert set(extra) == {"bounds", "skew", "exercise"}
    bounds = extra["bounds"]
    assert set(bounds) == set(NAMES)
    printed = {
        "lambda_max": book.LAMBDA_MAX_M,
        "kM": book.K_M,
        "kC1": book.K_C1,
        "kC2": book.K_C2,
        "kg": book.K_G,
    }
    for name, value in printed.items():
        entry = bounds[name]
        assert set(entry) >= {"book", "recomputed", "tight", "ratio", "worst_ratio_random"}
        assert entry["book"] == value
        assert entry["ratio"] == pytest.approx(entry["tight"] / entry["recomputed"])
        assert entry["worst_ratio_random"]["book"] <= 1
    assert bounds["lambda_min"]["book"] is None
    assert bounds["lambda_min"]["tight"] == pytest.approx(0.0109, abs=5e-5)
    assert extra["exercise"]["skew_symmetric"] is False
    assert extra["exercise"]["analytic"]["witness"]["symmetric_norm"] == pytest.approx(B)
    assert extra["exercise"]["pinocchio"]["quadratic_form_zero"] is True
    json.dumps(extra, allow_nan=False)  # plain JSON types only
    names = " ".join(c.name for c in checks)
    for needle in (
        "skew-symmetric (analytic)",
        "skew-symmetric (pinocchio)",
        "Ṁ = C + Cᵀ",
        "Table 5.2 kg",
    ):
        assert needle in names
    assert all(c.section == "properties" for c in checks)


def test_verify_section_result_and_call_convention(model):
    res = verify_section(model, 50, 1, PELICAN, pairs=500)  # fn(model, samples, seed, params)
    assert isinstance(res, SectionResult)
    assert res.extra["bounds"]["kM"]["pairs"] == 500
    assert res.extra["skew"]["states"] == 50
    again = verify_section(model, 50, 1, params=None, pairs=500)
    assert [c.max_error for c in again.checks] == [c.max_error for c in res.checks]
    with pytest.raises(TypeError):
        verify_section(model, 50, 1, PELICAN, 500)


def test_verify_section_fails_for_a_wrong_model():
    # An arm with twice the m2: the book's printed Table 5.2 no longer matches the recomputed
    # constants, so those checks fail; skew-symmetry holds for any arm, so those still pass.
    heavy = PELICAN.replace(m2=2 * PELICAN.m2)
    checks, _ = verify_section(pelican_pin.load_model(params=heavy), 200, 0, params=heavy)
    table = {c.name: c.ok for c in checks if c.name.startswith("Table 5.2")}
    assert table and not all(table.values())
    assert all(c.ok for c in checks if "skew" in c.name)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"samples": 0}, r"samples must be an integer >= 1, got 0"),
        ({"seed": -1}, r"seed must be an integer >= 0, got \-1"),
        ({"pairs": 0}, r"pairs must be an integer >= 1, got 0"),
        ({"samples": True}, r"samples must be an integer >= 1, got True"),
        ({"params": "PELICAN"}, r"params must be a PelicanParams, got str"),
    ],
)
def test_verify_section_bad_input(model, kwargs, match):
    with pytest.raises(PelicanError, match=match):
        verify_section(model, **kwargs)
