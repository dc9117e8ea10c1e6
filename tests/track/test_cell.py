"""Cell matrices, support condensation and the fast condensed dynamic stiffness."""

import numpy as np
import pytest
from uqrail_track import (
    TrackParameters,
    bay_dynamic_stiffness,
    bay_matrices,
    beam_element,
    condense,
    interface_blocks,
    support_stiffness,
)
from uqrail_track.cell import dynamic_stiffness, rail_matrices

FREQS = np.geomspace(0.5, 80.0, 40)  # the grid of the brief, Hz


def test_beam_element_rigid_modes_and_mass():
    EI, m, h = 3.0, 2.0, 0.7
    K, M = beam_element(EI, m, h)
    assert np.allclose(K, K.T) and np.allclose(M, M.T)
    translation = np.array([1.0, 0.0, 1.0, 0.0])
    rotation = np.array([0.0, 1.0, h, 1.0])  # w = x, theta = 1
    assert np.allclose(K @ translation, 0.0, atol=1e-12 * np.abs(K).max())
    assert np.allclose(K @ rotation, 0.0, atol=1e-12 * np.abs(K).max())
    assert translation @ M @ translation == pytest.approx(m * h)  # total mass
    # rotary kinetic energy of w = x - h/2: integral of m (x - h/2)^2 = m h^3 / 12
    rot = np.array([-h / 2, 1.0, h / 2, 1.0])
    assert rot @ M @ rot == pytest.approx(m * h**3 / 12)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_static_condensation_of_a_rail_chain_is_one_element():
    # Hermite cubics are exact for the static unloaded beam: a bay of n elements,
    # condensed onto its ends, is the single-element stiffness.
    p = TrackParameters()
    K1, _ = beam_element(p.EI, p.m_r, p.L)
    nodes = np.array([0.0, 0.13, 0.4, 0.55, 1.0])
    K, _ = rail_matrices(p, nodes)
    G = condense(K[None], [0, 1, 8, 9])[0]
    assert np.allclose(G, K1, rtol=1e-10, atol=1e-10 * np.abs(K1).max())


def test_support_stiffness_static_and_full_condensation():
    p = TrackParameters()
    k0 = support_stiffness(np.array([0.0]), p)[0]
    series = 1.0 / (1.0 / p.k_p + 1.0 / p.k_b + 1.0 / p.k_f)
    assert k0 == pytest.approx(series, rel=1e-13)
    # against the general condensation of the 3-DOF pad/sleeper/ballast chain
    w = 2 * np.pi * FREQS
    mats = bay_matrices(p, [0.0, 1.0])
    D = dynamic_stiffness(w, mats, p)
    # remove the beam element, keep rail w0 + sleeper + ballast
    Kb, Mb = beam_element(p.EI, p.m_r, p.L)
    D[:, :4, :4] -= Kb[None] - (w * w)[:, None, None] * Mb[None]
    sub = condense(D[:, [0, 4, 5]][:, :, [0, 4, 5]], [0])[:, 0, 0]
    assert np.allclose(support_stiffness(w, p), sub, rtol=1e-12)


@pytest.mark.parametrize("nondimensional", [False, True])
def test_fast_bay_condensation_equals_general_condensation(nondimensional):
    p = TrackParameters(c_p=1.1e5)
    w = 2 * np.pi * FREQS
    nodes = np.array([0.0, 0.25, 0.43, 0.75, 1.0])
    extra = [4, 5]  # w and theta of the node at 0.43
    fast = bay_dynamic_stiffness(w, p, nodes, extra, nondimensional=nondimensional)
    mats = bay_matrices(p, nodes)
    D = dynamic_stiffness(w, mats, p, nondimensional=nondimensional)
    slow = condense(D, [0, 1, 8, 9, 4, 5])
    assert np.allclose(fast, slow, rtol=1e-10, atol=1e-10 * np.abs(slow).max())


def test_interface_blocks_symmetric_and_units():
    p = TrackParameters()
    phys = interface_blocks(FREQS, p)
    nd = interface_blocks(FREQS, p, nondimensional=True)
    full = phys.full()
    assert full.shape == (FREQS.size, 4, 4)
    scale = np.abs(full).max(axis=(1, 2))[:, None, None]
    assert np.allclose(full, np.swapaxes(full, 1, 2), atol=1e-12 * scale)
    # undo the congruence T = diag(L, 1, L, 1), factor L/EI
    t = np.array([p.L, 1.0, p.L, 1.0])
    back = nd.full() / np.outer(t, t) * (p.EI / p.L)
    assert np.allclose(back, full, rtol=1e-12, atol=1e-12 * scale)
    # static: rigid translation of the cell is resisted by the support only
    G0 = interface_blocks([0.0], p).full()[0].real
    u = np.array([1.0, 0.0, 1.0, 0.0])
    series = 1.0 / (1.0 / p.k_p + 1.0 / p.k_b + 1.0 / p.k_f)
    assert u @ G0 @ u == pytest.approx(series, rel=1e-8)


def test_bad_nodes_rejected():
    with pytest.raises(ValueError):
        bay_matrices(TrackParameters(), [0.0, 0.6, 0.5, 1.0])
    with pytest.raises(ValueError):
        bay_matrices(TrackParameters(), [0.1, 1.0])


def test_clamped_modes_solve_the_generalised_problem_as_scipy_does():
    # the batched Cholesky reduction against scipy's generalised eigensolver (dsygvd)
    import scipy.linalg
    from uqrail_track.cell import _clamped_modes

    rng = np.random.default_rng(4)
    n_b, n_c = 5, 6
    a = rng.standard_normal((n_b, n_c, n_c))
    b = rng.standard_normal((n_b, n_c, n_c))
    mass = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(n_c)
    stiffness = 1e6 * (b @ np.swapaxes(b, 1, 2) + n_c * np.eye(n_c))
    sigma, psi_t = _clamped_modes(mass, stiffness)
    for k in range(n_b):
        expected, vectors = scipy.linalg.eigh(mass[k], stiffness[k])
        np.testing.assert_allclose(sigma[k], expected, rtol=1e-12)
        psi = psi_t[k].T
        np.testing.assert_allclose(psi.T @ stiffness[k] @ psi, np.eye(n_c), atol=1e-12)
        np.testing.assert_allclose(mass[k] @ psi, stiffness[k] @ psi * sigma[k], rtol=1e-9)
        # the same modes up to sign (the eigenvalues are distinct)
        np.testing.assert_allclose(np.abs(psi.T @ stiffness[k] @ vectors), np.eye(n_c), atol=1e-9)
    empty_sigma, empty_psi = _clamped_modes(np.empty((3, 0, 0)), np.empty((3, 0, 0)))
    assert empty_sigma.shape == (3, 0) and empty_psi.shape == (3, 0, 0)
