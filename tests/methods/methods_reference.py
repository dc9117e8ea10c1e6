"""Reference problems and exact references for the UQ-method tests.

The reference problem is the SDOF oscillator (m = 1 kg, k = 1e4 N/m,
c = 20 N s/m; 15.9 Hz, ζ = 0.1) under a white force of 1 N²/Hz, with the
stiffness uncertain. The exact mean and variance of its displacement PSD at
each frequency come from adaptive quadrature (``scipy.integrate.quad_vec``)
of the closed form ``uqrail_sdof.response_psd`` against the parameter's
density written out here by hand, independent of chaospy and of the methods
under test.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import chaospy
import numpy as np
from numpy.polynomial import hermite_e, legendre
from scipy import integrate
from uqrail_sdof import SDOFOscillator, WhiteNoiseForce, response_psd

import uqrail
from uqrail.interfaces import (
    Excitation,
    FrequencySystem,
    InputSpec,
    ModelParameter,
    OutputSpec,
    StructuralModel,
)

K_MEAN = 1.0e4  # N/m
K_STD = 250.0  # N/m (2.5 %)
M, C = 1.0, 20.0  # kg, N s/m
LEVEL = 1.0  # N^2/Hz
N_FREQ = 60


@dataclass(frozen=True)
class Law:
    """A distribution of k: chaospy object, hand-written pdf and support, N/m."""

    distribution: chaospy.Distribution
    pdf: object
    lower: float
    upper: float


def _laws() -> dict[str, Law]:
    half = math.sqrt(3.0) * K_STD  # uniform half-width with SD 500
    kappa = 2.0 * K_STD  # semicircle radius with SD 500
    # a three-parameter lognormal: k = shift + exp(N(mu, sigma²)) (chaospy's
    # two-parameter one starts at k = 0, which the core refuses for a stiffness)
    shift = K_MEAN / 2
    s2 = math.log1p((K_STD / (K_MEAN - shift)) ** 2)
    mu, sigma = math.log(K_MEAN - shift) - s2 / 2, math.sqrt(s2)
    return {
        "uniform": Law(
            chaospy.Uniform(K_MEAN - half, K_MEAN + half),
            lambda k: np.full_like(k, 1.0 / (2 * half)),
            K_MEAN - half,
            K_MEAN + half,
        ),
        "normal": Law(
            chaospy.Normal(K_MEAN, K_STD),
            lambda k: np.exp(-0.5 * ((k - K_MEAN) / K_STD) ** 2) / (K_STD * math.sqrt(2 * math.pi)),
            K_MEAN - 12 * K_STD,
            K_MEAN + 12 * K_STD,
        ),
        "semicircle": Law(
            chaospy.Beta(1.5, 1.5, lower=K_MEAN - kappa, upper=K_MEAN + kappa),
            lambda k: (
                2.0 / (math.pi * kappa**2) * np.sqrt(np.maximum(kappa**2 - (k - K_MEAN) ** 2, 0))
            ),
            K_MEAN - kappa,
            K_MEAN + kappa,
        ),
        "lognormal": Law(
            chaospy.LogNormal(mu, sigma, shift=shift),
            lambda k: (
                np.exp(-0.5 * ((np.log(k - shift) - mu) / sigma) ** 2)
                / ((k - shift) * sigma * math.sqrt(2 * math.pi))
            ),
            shift + math.exp(mu - 12 * sigma),
            shift + math.exp(mu + 12 * sigma),
        ),
    }


LAWS = _laws()


def frequency_grid(points: int = N_FREQ) -> uqrail.FrequencyGrid:
    """The test grid: log-spaced 1-40 Hz."""
    return uqrail.FrequencyGrid.logspace(1.0, 40.0, points)


def sdof_problem(
    parameters: dict[str, chaospy.Distribution], points: int = N_FREQ, outputs=None
) -> uqrail.Problem:
    """The SDOF reference problem with the given uncertain parameters."""
    return uqrail.Problem(
        model=SDOFOscillator(),
        excitation=WhiteNoiseForce(level=LEVEL),
        frequency=frequency_grid(points),
        parameters=uqrail.ParameterSpace(
            tuple(uqrail.UncertainParameter(n, d) for n, d in parameters.items())
        ),
        outputs=outputs,
    )


@functools.cache
def exact_k_moments(law: str, points: int = N_FREQ) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and SD of the displacement PSD (m²/Hz) with k distributed by ``law``.

    Each frequency's integrand is scaled by the nominal PSD so that the
    components of the vector integral are of order one; the interval is split
    at the stiffnesses in resonance with the grid's frequencies inside the
    support (``k = m ω²``).
    """
    spec = LAWS[law]
    f = frequency_grid(points).values
    scale = response_psd(f, M, K_MEAN, C, LEVEL)
    resonant = (M * (2 * np.pi * f) ** 2).tolist()
    cuts = [k for k in resonant if spec.lower < k < spec.upper]
    edges = sorted({spec.lower, spec.upper, *cuts[:: max(1, len(cuts) // 6)]})

    def moment(g) -> np.ndarray:
        total = np.zeros(f.size)
        for a, b in itertools.pairwise(edges):
            val, _ = integrate.quad_vec(g, a, b, epsabs=0.0, epsrel=1e-13, norm="max", limit=2000)
            total += val
        return total

    def s(k: float) -> np.ndarray:
        return response_psd(f, M, k, C, LEVEL) / scale

    mean = moment(lambda k: s(k) * spec.pdf(np.array(k)))
    var = moment(lambda k: (s(k) - mean) ** 2 * spec.pdf(np.array(k)))
    return mean * scale, np.sqrt(var) * scale


# -- a model whose pseudo response is a polynomial in its parameters ----------
class GainModel(StructuralModel):
    """Two DOFs, two force inputs, two outputs; ``D`` free of the parameters,
    ``B`` affine in ``a``, ``C`` in ``b`` and ``E`` in both, so the pseudo
    response ``C D⁻¹ B u + E u`` is bilinear in ``(a, b)``."""

    name = "test-gain"
    affine_parameters = frozenset({"a", "b"})

    def parameter_table(self):
        return (
            ModelParameter("a", 2.0, "N N-1", "input gain"),
            ModelParameter("b", 1.5, "1", "output gain"),
        )

    def output_table(self):
        return (
            OutputSpec("x1", "displacement", "m", "displacement of DOF 1"),
            OutputSpec("v2", "velocity", "m s-1", "velocity of DOF 2"),
        )

    def input_spec(self):
        return InputSpec(names=("f1", "f2"), quantity="force", units="N")

    def _system(self, omega, values, outputs):
        a, b = values["a"][..., None], values["b"][..., None]  # (..., 1)
        batch = np.broadcast_shapes(a.shape, omega.shape)
        one, zero = np.ones(batch), np.zeros(batch)
        w = np.broadcast_to(omega, batch)
        d = np.stack(
            [
                np.stack([3.0e3 + 40j * w - w**2, -1.0e3 * one], -1),
                np.stack([-1.0e3 * one, 2.0e3 - 0.5 * w**2 + 10j * w], -1),
            ],
            -2,
        )
        bm = np.stack([np.stack([a * one, one], -1), np.stack([zero, a * one], -1)], -2)
        rows = {
            "x1": np.stack([b * one, zero], -1),
            "v2": 1j * w[..., None] * np.stack([one, b * one], -1),
        }
        cm = np.stack([rows[o.name] for o in outputs], -2)
        e_rows = {
            "x1": np.stack([2e-5 * a * one, 1e-4 * b * one], -1),
            "v2": np.stack([zero, zero], -1),
        }
        em = np.stack([e_rows[o.name] for o in outputs], -2)
        return FrequencySystem(stiffness=d, input_matrix=bm, output_matrix=cm, feedthrough=em)


class CorrelatedForce(Excitation):
    """Two partially coherent forces (a full-rank PSD matrix: two load cases)."""

    name = "test-correlated"
    quantity = "force"

    def _psd(self, frequency, speed):
        return np.ones_like(frequency)

    def psd_matrix(self, frequency, inputs, speed):
        phase = np.exp(1j * 0.1 * frequency)
        s = np.empty((frequency.size, 2, 2), dtype=complex)
        s[:, 0, 0], s[:, 1, 1] = 1.0, 2.0
        s[:, 0, 1], s[:, 1, 0] = 0.6 * phase, 0.6 * np.conj(phase)
        return s


GAIN_LAWS = {"a": chaospy.Normal(2.0, 0.3), "b": chaospy.Uniform(1.0, 2.0)}


def gain_problem() -> uqrail.Problem:
    """The polynomial-response problem, 12 frequencies."""
    return uqrail.Problem(
        model=GainModel(),
        excitation=CorrelatedForce(),
        frequency=uqrail.FrequencyGrid.logspace(1.0, 20.0, 12),
        parameters=uqrail.ParameterSpace(
            tuple(uqrail.UncertainParameter(n, d) for n, d in GAIN_LAWS.items())
        ),
    )


def gain_exact_moments(problem: uqrail.Problem) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and SD of the PSDs ``(p, nf)`` of :func:`gain_problem`.

    ``S`` is of degree 2 in ``a`` and in ``b`` and ``S²`` of degree 4, so
    numpy's 6-point Gauss-Hermite (``a``) × Gauss-Legendre (``b``) rule is exact.
    """
    x, wa = hermite_e.hermegauss(6)
    a = 2.0 + 0.3 * x
    y, wb = legendre.leggauss(6)
    b = 1.5 + 0.5 * y
    grid_a, grid_b = (g.ravel() for g in np.meshgrid(a, b, indexing="ij"))
    w = np.outer(wa / wa.sum(), wb / wb.sum()).ravel()
    out = problem.system({"a": grid_a, "b": grid_b}).pseudo_response(problem.pseudo_inputs())
    s = np.sum(np.abs(out) ** 2, axis=-1).transpose(0, 2, 1)  # (nodes, p, nf)
    mean = np.einsum("n,npf->pf", w, s)
    std = np.sqrt(np.einsum("n,npf->pf", w, (s - mean) ** 2))
    return mean, std


KC_LAWS = {"k": chaospy.Normal(K_MEAN, K_STD), "c": chaospy.Uniform(18.0, 22.0)}


@functools.cache
def exact_kc_moments(points: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Exact mean and SD of the displacement PSD with ``k`` and ``c`` of :data:`KC_LAWS`.

    numpy's Gauss-Hermite (k) × Gauss-Legendre (c) rule of ``points`` per
    variable on the closed form: the integrand is analytic with its nearest
    singularity over 8 SDs of k away, so 48 points are exact to round-off
    (checked against 40 in ``test_methods_collocation``).
    """
    f = frequency_grid().values
    x, wk = hermite_e.hermegauss(points)
    y, wc = legendre.leggauss(points)
    k = (K_MEAN + K_STD * x)[:, None, None]
    c = (20.0 + 2.0 * y)[None, :, None]
    s = response_psd(f[None, None, :], M, k, c, LEVEL)  # (k, c, nf)
    w = np.outer(wk / wk.sum(), wc / wc.sum())[..., None]
    mean = np.sum(w * s, axis=(0, 1))
    var = np.sum(w * (s - mean) ** 2, axis=(0, 1))
    return mean, np.sqrt(var)
