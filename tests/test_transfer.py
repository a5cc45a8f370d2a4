"""swarm2d.transfer: the Mann-Whitney U test against reference values."""

from __future__ import annotations

import numpy as np
import pytest

from swarm2d.transfer import mann_whitney_u


def test_mann_whitney_matches_reference_values():
    # reference values from scipy.stats.mannwhitneyu(x, y, method="asymptotic", use_continuity=True)
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    y = np.array([4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0])
    u, p = mann_whitney_u(x, y)
    assert u == 4.5
    assert p == pytest.approx(0.0217221198, abs=1e-9)
    assert mann_whitney_u(np.ones(5), np.ones(5))[1] == 1.0
