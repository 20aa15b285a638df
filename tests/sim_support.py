"""Helpers shared by the tests of pelican_pin.sim (test_sim*.py); no tests here."""

import pytest

#: For the tests that take steps too long on purpose (to see divergence reported): the warning
#: that says so before the run is tested in test_sim_stability.py.
LONG_STEPS = pytest.mark.filterwarnings("ignore:dt = .* is too long for method:RuntimeWarning")
