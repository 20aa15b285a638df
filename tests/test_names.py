"""The one "did you mean" (pelican_pin._names) and the lookups that use it."""

import pytest

import pelican_pin as pp
from pelican_pin._names import did_you_mean


def test_the_same_name_in_another_case_comes_first_then_the_closest():
    assert did_you_mean("m", ["M", "C", "g"]) == " (did you mean 'M'?)"
    assert did_you_mean("mdot", ["M", "Mdot"]) == " (did you mean 'Mdot'?)"  # case, not 'M'
    assert did_you_mean("intertia", ["inertia", "gravity"]) == " (did you mean 'inertia'?)"
    assert did_you_mean("zzz", ["inertia", "gravity"]) == ""
    assert did_you_mean(3, ["3"]) == "" and did_you_mean("x", []) == ""


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: pp.PELICAN.replace(M2=1.0), r"\['M2'\] \(did you mean 'm2'\?\); known: \["),
        (lambda: pp.analytic.precompile("intertia"), r"\['intertia'\] \(did you mean 'inertia'"),
        (lambda: pp.control.make_controller("pdgravity"), r"\(did you mean 'pd-gravity'\?\)"),
        (
            lambda: pp.sim.simulate(pp.control.make_controller("pd"), [0, 0], [0, 0], 0.01,
                                    method="RK4"),
            r"unknown method 'RK4' \(did you mean 'rk4'\?\); known methods: rk4, euler, dop853",
        ),
    ],
)  # fmt: skip
def test_the_lookups_suggest_the_name_meant(call, message):
    with pytest.raises(pp.PelicanError, match=message):
        call()


def test_two_unknown_names_get_no_suggestion():
    with pytest.raises(pp.PelicanError, match=r"^unknown quantities \['a', 'b'\]; known: fk,"):
        pp.analytic.precompile("a", "b")
