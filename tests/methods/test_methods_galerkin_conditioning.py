"""galerkin-pce reports a near-singular system instead of returning silently."""

import warnings

import chaospy
import numpy as np
import pytest
from uqrail_methods.galerkin import ConvergenceWarning, GalerkinPCE
from uqrail_sdof.excitation import WhiteNoiseForce

from uqrail import FrequencyGrid, ParameterSpace, Problem, UncertainParameter
from uqrail.interfaces import FrequencySystem, InputSpec, ModelParameter, OutputSpec
from uqrail.interfaces.structural import StructuralModel


class TwoSprings(StructuralModel):
    """Two masses-free nodes joined by a stiff spring ``k``, one grounded by ``g``.

    ``D = [[k + g, −k], [−k, k]]``: its scaled condition grows like k/g.
    """

    name = "two-springs"
    description = "test model"
    affine_parameters = frozenset({"k", "g"})

    def parameter_table(self):
        return (
            ModelParameter("k", 1.0, "N m-1", "coupling stiffness"),
            ModelParameter("g", 1.0, "N m-1", "ground stiffness"),
        )

    def output_table(self):
        return (OutputSpec("x2", "displacement", "m", "free node"),)

    def input_spec(self):
        return InputSpec(("f",), "force", "N")

    def _system(self, omega, values, outputs):
        k, g = values["k"][..., None], values["g"][..., None]
        shape = np.broadcast_shapes(k.shape, omega.shape)
        d = np.zeros((*shape, 2, 2), dtype=complex)
        d[..., 0, 0] = k + g
        d[..., 0, 1] = d[..., 1, 0] = -k
        d[..., 1, 1] = k
        b = np.zeros((*shape, 2, 1))
        b[..., 1, 0] = 1.0
        c = np.zeros((*shape, 1, 2))
        c[..., 0, 1] = 1.0
        return FrequencySystem(d, b, c)


def _problem(g):
    model = TwoSprings(parameters={"g": g})
    space = ParameterSpace((UncertainParameter("k", chaospy.Uniform(0.9, 1.1)),))
    return Problem(model, WhiteNoiseForce(), FrequencyGrid.logspace(1, 2, 3), space)


def test_near_singular_system_is_reported():
    with pytest.warns(ConvergenceWarning, match="ill-conditioned"):
        GalerkinPCE(order=2).run(_problem(1e-12))


def test_well_conditioned_system_is_quiet():
    GalerkinPCE(order=2).run(_problem(1.0))  # warnings are errors in this suite


class SpringsAndMass(TwoSprings):
    """``TwoSprings`` with a mass ``m`` on the grounded node: ``det D = k (g − ω² m)``
    vanishes where ``ω² = g / m``."""

    affine_parameters = frozenset({"k", "g", "m"})

    def parameter_table(self):
        return (*super().parameter_table(), ModelParameter("m", 1.0, "kg", "node mass"))

    def _system(self, omega, values, outputs):
        system = super()._system(omega, values, outputs)
        d = system.stiffness.copy()
        d[..., 0, 0] -= omega**2 * values["m"][..., None]
        return FrequencySystem(d, system.input_matrix, system.output_matrix)


def test_near_singular_end_of_the_range_is_reported_with_its_frequency():
    # the 99.9 % quantile of m puts the resonance g/m on the middle grid point
    # (√2 Hz, off the stride of the dense checks); the nominal point and every
    # Gauss node stay clear of it
    grid = FrequencyGrid.logspace(1, 2, 3)
    resonant = 1.0 / (2 * np.pi * grid.values[1]) ** 2
    low = resonant / 2
    high = low + (resonant - low) / 0.999
    model = SpringsAndMass(parameters={"m": (low + high) / 2})
    space = ParameterSpace((UncertainParameter("m", chaospy.Uniform(low, high)),))
    problem = Problem(model, WhiteNoiseForce(), grid, space)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        GalerkinPCE(order=2).run(problem)
    messages = [str(w.message) for w in caught if issubclass(w.category, ConvergenceWarning)]
    assert len(messages) == 1
    assert "ill-conditioned" in messages[0] and "at 1.414 Hz" in messages[0]
