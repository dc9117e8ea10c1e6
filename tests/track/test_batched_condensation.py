"""Several bays condensed in one batch: the same numbers as one bay at a time."""

import numpy as np
import pytest
from uqrail_track import TrackParameters
from uqrail_track.cell import ClampedBayResonance, _BayCondenser, bay_matrices
from uqrail_track.mesh import standard_nodes

P = TrackParameters()
OMEGA = 2.0 * np.pi * np.geomspace(0.5, 80.0, 40)


def _bays():
    """Bays of three sizes, some with loads, some of equal size (one batch)."""
    rng = np.random.default_rng(3)
    bays = [(standard_nodes(P.elements_per_bay), np.zeros((10, 0)))]
    for interior in ([0.3], [0.6], [0.1, 0.55], [0.9], [0.2, 0.4, 0.8]):
        s = np.array([0.0, *interior, 1.0])
        bays.append((s, rng.standard_normal((2 * s.size, len(interior)))))
    return bays


def test_many_is_bay_by_bay_bit_for_bit():
    condenser = _BayCondenser(OMEGA, P)
    bays = _bays()
    for (s, E), batched in zip(bays, condenser.many(bays), strict=True):
        for got, want in zip(batched, condenser(s, E), strict=True):
            assert got.shape == want.shape
            assert np.array_equal(got, want)
    assert condenser.many([]) == []


def _clamped_hz(s):
    """Eigenfrequencies of the rail of a bay with nodes ``s``, clamped at its ends, Hz."""
    import scipy.linalg

    m = bay_matrices(P, s)
    n = 2 * s.size
    lam = scipy.linalg.eigh(m.K[2 : n - 2, 2 : n - 2], m.M[2 : n - 2, 2 : n - 2], eigvals_only=True)
    return np.sqrt(lam) / (2.0 * np.pi)


def test_many_refuses_the_first_resonant_bay_in_order():
    a = (np.array([0.0, 0.3, 1.0]), np.ones((6, 1)))
    b = (np.array([0.0, 0.25, 0.5, 0.75, 0.9, 1.0]), np.ones((12, 1)))
    fa, fb = _clamped_hz(a[0])[0], _clamped_hz(b[0])[0]
    condenser = _BayCondenser(2.0 * np.pi * np.array([10.0, fa, fb]), P)
    for bays, hz in (([a, b], fa), ([b, a], fb)):
        with pytest.raises(ClampedBayResonance, match=f"{hz:.6g} Hz"):
            condenser.many(bays)
