"""The text table of Table 5.2 (pelican_pin.cli.properties)."""

from pelican_pin.cli.properties import bounds_table
from pelican_pin.verify.properties import verify_section


def test_bounds_table(model):
    _, extra = verify_section(model, 100, 0, pairs=2000)
    text = bounds_table(extra["bounds"])
    lines = text.splitlines()
    assert lines[0].split()[:5] == ["constant", "unit", "book", "recomputed", "tight"]
    kg = next(line for line in lines if line.startswith("kg "))
    assert "23.94" in kg and "23.9348" in kg and "11.9857" in kg
    assert "2000 seeded pairs" in lines[-1]


def test_bounds_table_by_hand():
    table = {
        "lambda_min": {"book": None, "tight": 0.5, "unit": "kg m²"},
        "kM": {
            "book": 0.0974,
            "recomputed": 0.097446,
            "tight": 0.0294,
            "ratio": 0.3018,
            "worst_ratio_random": {"book": 0.30181, "tight": 0.9999999991},
            "unit": "kg m²",
        },
    }
    lines = bounds_table(table).splitlines()
    assert len(lines) == 4  # header, rule, two rows; no pairs: no footnote
    assert set(lines[1]) <= {"-", " "}
    # the ratio and the first worst column are of the recomputed (Table 4.1) constants, which
    # another arm has without a printed "book" value
    assert lines[0].split() == [
        "constant", "unit", "book", "recomputed", "tight", "tight/recomputed",
        "worst", "recomputed", "worst", "tight",
    ]  # fmt: skip
    assert lines[2].split() == ["λMin{M}", "kg", "m²", "-", "-", "0.5", "-", "-", "-"]
    assert lines[3].split() == [
        "kM", "kg", "m²", "0.0974", "0.097446", "0.0294", "0.302", "0.3018", "0.999999999",
    ]  # fmt: skip
