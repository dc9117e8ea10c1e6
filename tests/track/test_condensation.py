"""Bay condensation with loads, and the chain sweep of the receptance, against plain algebra."""

from fractions import Fraction
from itertools import pairwise

import numpy as np
import pytest
from uqrail_track import (
    TrackParameters,
    bay_dynamic_stiffness,
    beam_element,
    interface_stiffness,
    receptance,
    segment_stiffness,
    support_stiffness,
    wave_basis_from_blocks,
)
from uqrail_track.cell import bay_condensation, interface_blocks
from uqrail_track.mesh import hermite_weights, layout_positions, position_dofs

FREQS = np.geomspace(0.5, 80.0, 40)  # the grid of the brief, Hz
P = TrackParameters()
L = P.L


def _exact_rail(p, s):
    """Nondimensional rail matrices of a bay in rational arithmetic, element by element."""
    s = [Fraction(float(v)) for v in s]
    mu = Fraction(p.m_r) * Fraction(p.L) ** 4 / Fraction(p.EI)
    n = 2 * len(s)
    K = [[Fraction(0)] * n for _ in range(n)]
    M = [[Fraction(0)] * n for _ in range(n)]
    for e, (a, b) in enumerate(pairwise(s)):
        h = b - a
        ke = [
            [12, 6 * h, -12, 6 * h],
            [6 * h, 4 * h * h, -6 * h, 2 * h * h],
            [-12, -6 * h, 12, -6 * h],
            [6 * h, 2 * h * h, -6 * h, 4 * h * h],
        ]
        me = [
            [156, 22 * h, 54, -13 * h],
            [22 * h, 4 * h * h, 13 * h, -3 * h * h],
            [54, 13 * h, 156, -22 * h],
            [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
        ]
        for i in range(4):
            for j in range(4):
                K[2 * e + i][2 * e + j] += ke[i][j] / h**3
                M[2 * e + i][2 * e + j] += me[i][j] * mu * h / 420
    return K, M


def _exact_solve(A, B):
    """``A^-1 B`` by Gaussian elimination on lists of Fractions."""
    n = len(A)
    A = [row[:] for row in A]
    B = [row[:] for row in B]
    for k in range(n):
        piv = next(i for i in range(k, n) if A[i][k] != 0)
        A[k], A[piv], B[k], B[piv] = A[piv], A[k], B[piv], B[k]
        for i in range(k + 1, n):
            lik = A[i][k] / A[k][k]
            if lik:
                A[i] = [x - lik * y for x, y in zip(A[i], A[k], strict=True)]
                B[i] = [x - lik * y for x, y in zip(B[i], B[k], strict=True)]
    X = [None] * n
    for k in range(n - 1, -1, -1):
        X[k] = [
            (B[k][m] - sum(A[k][j] * X[j][m] for j in range(k + 1, n))) / A[k][k]
            for m in range(len(B[k]))
        ]
    return X


def _reference(p, nodes, E, omega):
    """G, F, R of one bay, exact (rational arithmetic) but for rounding the result."""
    K, M = _exact_rail(p, nodes)
    n = len(K)
    r = [0, 1, n - 2, n - 1]
    c = list(range(2, n - 2))
    n_l = E.shape[1]
    E = [[Fraction(float(v)) for v in row] for row in E]
    out = []
    for w in omega:
        w2 = Fraction(float(w)) ** 2
        D = [[K[i][j] - w2 * M[i][j] for j in range(n)] for i in range(n)]
        X = _exact_solve(
            [[D[i][j] for j in c] for i in c], [[D[i][j] for j in r] + E[i] for i in c]
        )

        def through(a, col, D=D, X=X):
            return sum(D[a][ck] * X[k][col] for k, ck in enumerate(c))

        G = [[D[a][b] - through(a, j) for j, b in enumerate(r)] for a in r]
        F = [[E[a][q] - through(a, 4 + q) for q in range(n_l)] for a in r]
        R = [
            [sum(E[ck][q1] * X[k][4 + q2] for k, ck in enumerate(c)) for q2 in range(n_l)]
            for q1 in range(n_l)
        ]
        out.append([np.array(A, dtype=float) for A in (G, F, R)])
    G, F, R = (np.array(x) for x in zip(*out, strict=True))
    G = G.astype(complex)
    G[:, 0, 0] += support_stiffness(omega, p) * (p.L**3 / p.EI)
    return G, F, R


LAYOUTS = {
    "standard": (None, [(0, 0.0), (0, 0.5)]),
    "node-loads": ([0.0, 0.25, 0.43, 0.75, 1.0], [(2, 0.0), (0, 0.0)]),
    "in-element": ([0.0, 0.25, 0.5, 0.75, 1.0], [(1, 0.3), (3, 0.9), (0, 0.4)]),
    "short-element": ([0.0, 0.0021, 0.25, 0.5, 0.75, 0.9979, 1.0], [(1, 0.0), (5, 0.0)]),
}


@pytest.mark.parametrize("name", list(LAYOUTS))
@pytest.mark.parametrize("elements", [1, 4])
def test_bay_condensation_equals_exact_condensation(name, elements):
    p = TrackParameters(elements_per_bay=elements, c_p=1.1e5)
    nodes, points = LAYOUTS[name]
    s = np.linspace(0.0, 1.0, elements + 1) if nodes is None else np.asarray(nodes)
    E = np.zeros((2 * s.size, len(points)))
    for col, (node, zeta) in enumerate(points):
        if zeta == 0.0:
            E[2 * node, col] = 1.0
        else:
            h = s[node + 1] - s[node]
            E[2 * node : 2 * node + 4, col] = hermite_weights(np.array(zeta), np.array(h))
    omega = 2 * np.pi * np.array([0.0, 1.0, 80.0, 400.0, 1500.0])
    G, F, R = bay_condensation(omega, p, s, E)
    G_ref, F_ref, R_ref = _reference(p, s, E, omega)
    assert G.shape == (omega.size, 4, 4) and F.shape == (omega.size, 4, len(points))
    # no loss to the cancellation of the large stiffness of short elements
    for a, b in ((G, G_ref), (F, F_ref), (R, R_ref)):
        scale = np.abs(b).max(axis=(1, 2), keepdims=True) + 1e-300
        assert np.all(np.abs(a - b) <= 1e-13 * scale)


def test_static_condensation_is_one_element_for_any_mesh():
    # Hermite cubics are exact for the static beam: at omega = 0 the rail of any bay is one
    # element of length L, and a load at s is carried by that element's shape functions.
    nodes = np.array([0.0, 0.0021, 0.13, 0.4, 0.55, 0.9979, 1.0])
    E = np.zeros((2 * nodes.size, 2))
    E[2, 0] = 1.0  # w at s = 0.0021
    E[8, 1] = 1.0  # w at s = 0.55
    G, F, R = bay_condensation(np.array([0.0]), P, nodes, E)
    K1, _ = beam_element(P.EI, P.m_r, P.L)
    t = np.array([L, 1.0, L, 1.0])
    K1 = K1 * np.outer(t, t) * (L / P.EI)
    G0 = G[0].copy()
    G0[0, 0] -= support_stiffness(np.array([0.0]), P)[0] * (L**3 / P.EI)
    assert np.allclose(G0, K1, rtol=0.0, atol=1e-14 * np.abs(K1).max())
    expected = hermite_weights(nodes[[1, 4]], np.ones(2)).T
    assert np.allclose(F[0], expected, rtol=0.0, atol=1e-15)

    # clamped-clamped beam: deflection at a under a unit load at b (a <= b), in w/L per F L²/EI
    def clamped(a, b):
        return a**2 * (1 - b) ** 2 * (3 * b - a - 2 * a * b) / 6.0

    s1, s2 = nodes[1], nodes[4]
    exact = np.array([[clamped(s1, s1), clamped(s1, s2)], [clamped(s1, s2), clamped(s2, s2)]])
    assert np.allclose(R[0], exact, rtol=1e-9, atol=0.0)


def test_bay_dynamic_stiffness_physical_units_and_checks():
    w = 2 * np.pi * FREQS
    nd = bay_dynamic_stiffness(w, P, None)
    phys = bay_dynamic_stiffness(w, P, None, nondimensional=False)
    t = np.array([L, 1.0, L, 1.0])
    assert np.allclose(
        phys * np.outer(t, t) * (L / P.EI), nd, rtol=1e-14, atol=1e-14 * np.abs(nd).max()
    )
    assert np.allclose(interface_blocks(FREQS, P).full(), phys, rtol=1e-14, atol=0.0)
    with pytest.raises(ValueError, match="loads"):
        bay_condensation(w, P, None, np.zeros((3, 1)))


def _global_assembly(f, x, p):
    """Receptance by one dense solve of all interface and point DOFs (no chain sweep)."""
    omega = 2 * np.pi * f
    lay = layout_positions(x, p.L, p.elements_per_bay)
    waves = wave_basis_from_blocks(interface_blocks(f, p, nondimensional=True))
    P_alpha, P_beta = interface_stiffness(waves)
    interfaces = np.unique(np.concatenate((lay.bays, lay.bays + 1)))
    slot = {int(k): 2 * i for i, k in enumerate(interfaces)}
    n_dof = 2 * interfaces.size
    pieces, weights = [], []
    for b, k in enumerate(lay.bays):
        last = 2 * (lay.nodes[b].size - 1)
        local = {
            0: slot[int(k)],
            1: slot[int(k)] + 1,
            last: slot[int(k) + 1],
            last + 1: slot[int(k) + 1] + 1,
        }
        used = {
            int(i): position_dofs(lay, int(i)) for i in np.flatnonzero(lay.bay_of_position == b)
        }
        extra = sorted({int(d) for dofs, _ in used.values() for d in dofs} - set(local))
        for j, d in enumerate(extra):
            local[d] = n_dof + j
        n_dof += len(extra)
        dofs = np.array([local[d] for d in (0, 1, last, last + 1, *extra)])
        pieces.append((dofs, bay_dynamic_stiffness(omega, p, lay.nodes[b], extra)))
        for i, (ld, wt) in used.items():
            weights.append((i, np.array([local[int(d)] for d in ld]), wt))
    for k1, k2 in pairwise(interfaces):
        if k1 not in lay.bays:
            dofs = np.array([slot[int(k1)], slot[int(k1)] + 1, slot[int(k2)], slot[int(k2)] + 1])
            pieces.append((dofs, segment_stiffness(waves, int(k2 - k1))))
    first, last_if = slot[int(interfaces[0])], slot[int(interfaces[-1])]
    pieces += [(np.array([first, first + 1]), P_beta), (np.array([last_if, last_if + 1]), P_alpha)]
    A = np.zeros((f.size, n_dof, n_dof), dtype=complex)
    for dofs, block in pieces:
        A[:, dofs[:, None], dofs[None, :]] += block
    E = np.zeros((n_dof, x.size))
    for i, gd, wt in weights:
        E[gd, i] += wt
    return (p.L**3 / p.EI) * (E.T @ np.linalg.solve(A, np.broadcast_to(E, (f.size, *E.shape))))


@pytest.mark.parametrize(
    "positions",
    [
        pytest.param([0.0, -2.4, -18.0, -20.4], id="vehicle10"),
        pytest.param([0.0, 2.5, 17.5, 20.0], id="four-wheels"),
        pytest.param([0.3], id="single"),
        pytest.param([0.0], id="on-sleeper"),
        pytest.param([0.3, 0.3, 1.0, 0.3], id="repeats"),
        pytest.param([5.0, -1.2, 0.7, 3.3, 0.2], id="unsorted"),
        pytest.param([0.1, 0.6, 1.2, 1.7], id="adjacent-bays"),
        pytest.param([0.1, 0.2, 0.35, 0.5], id="same-bay"),
    ],
)
@pytest.mark.parametrize("damping", [1.0, 0.0])
def test_chain_sweep_equals_global_assembly(positions, damping):
    p = P.with_damping_scaled(damping)
    x = np.asarray(positions)
    a = receptance(FREQS, x, p)
    b = _global_assembly(FREQS, x, p)
    # the dense route carries the bays' cancellation round-off, up to a few 1e-10 here
    scale = np.abs(b).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(a - b) <= 3e-9 * scale)
    assert np.allclose(a, np.swapaxes(a, 1, 2), rtol=0.0, atol=1e-12 * np.abs(a).max())


def _clamped_bay_eigenfrequency_hz(p):
    """Lowest eigenfrequency of the standard bay's rail clamped at both sleepers, by
    scipy's generalised eigensolver on the assembled interior matrices (Hz)."""
    import scipy.linalg
    from uqrail_track.cell import _assemble_rail, _beam_elements
    from uqrail_track.mesh import standard_nodes

    s = standard_nodes(p.elements_per_bay)
    mass = p.m_r * p.L**4 / p.EI
    K, M = _assemble_rail(*_beam_elements(1.0, mass, np.diff(s)))
    lam = scipy.linalg.eigh(K[2:-2, 2:-2], M[2:-2, 2:-2], eigvals_only=True)
    return float(np.sqrt(lam.min()) / (2.0 * np.pi))


def test_a_clamped_bay_eigenfrequency_is_refused_and_its_neighbours_are_finite():
    from uqrail_track.models import PeriodicSymplecticTrack

    import uqrail

    f0 = _clamped_bay_eigenfrequency_hz(P)
    assert f0 > 1000.0  # far above any vehicle-track grid
    track = PeriodicSymplecticTrack()
    for f in (f0, f0 * (1 + 1e-6), f0 * (1 - 5e-6)):
        with pytest.raises(uqrail.ValidationError, match="clamped"):
            track.receptance(np.array([10.0, f]), np.array([0.0]))
    # just outside the refused band the receptance is still accurate: it is smooth in
    # f there, so a polynomial through points far from f0 predicts it
    x = np.array([0.0, -2.4, -18.0, -20.4])  # on a sleeper and inside bays
    far = np.concatenate([-np.geomspace(2e-4, 2e-3, 6), np.geomspace(2e-4, 2e-3, 6)])
    near = np.array([-3e-5, 3e-5])
    a_far = track.receptance(f0 * (1 + far), x)
    a_near = track.receptance(f0 * (1 + near), x)
    for i in range(x.size):
        fit = [np.polyfit(far, part(a_far[:, i, i]), 5) for part in (np.real, np.imag)]
        predicted = np.polyval(fit[0], near) + 1j * np.polyval(fit[1], near)
        assert np.max(np.abs(a_near[:, i, i] - predicted) / np.abs(predicted)) < 1e-7
