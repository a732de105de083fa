"""The report's time windows take a sample on a bound whatever the float sum of the bound."""

from ampsphere_bag.errors import BagError
from ampsphere_bringup.paper.series import window_mean
import numpy as np
import pytest


def test_a_sample_on_a_bound_counts_however_the_bound_was_summed():
    """If t_on = 14.84 s, (t_on + 20) - 4 is 30.840000000000003: the 30.84 s sample is in."""
    t_on, hold = 14.84, 20.0
    assert t_on + hold - 4.0 != t_on + 16.0  # the case a demo run met (CI's fresh clone)
    t = np.round(np.arange(0.0, 40.0, 0.01), 2)  # stamps on the 10 ms grid
    y = np.where(np.isclose(t, 30.84), 100.0, 1.0)  # only the bound's sample differs
    inside = (t >= 30.84) & (t <= 34.34)
    expected = float(np.mean(y[inside]))
    for t0, t1 in ((t_on + hold - 4.0, t_on + hold - 0.5), (t_on + 16.0, t_on + 19.5)):
        assert window_mean(t, y, t0, t1) == pytest.approx(expected, rel=1e-12)
    # Samples between grid points are not pulled in: 1 ms outside a bound stays outside.
    assert window_mean(t, y, 30.841, 34.34) == pytest.approx(1.0)
    with pytest.raises(BagError):
        window_mean(t, y, 40.5, 41.0)
