"""Entry point of the built-in UQ methods (group ``uqrail``).

The methods are listed by reference: their modules (and scipy, chaospy and
scikit-learn with them) are imported when a study uses one.
"""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_uq_methods() -> list[PluginRef]:
    """The built-in UQ methods."""
    return [
        PluginRef(
            "uqrail_methods.deterministic:Deterministic",
            "deterministic",
            "Nominal system by the pseudo-excitation method, no uncertainty",
        ),
        PluginRef(
            "uqrail_methods.collocation:Collocation",
            "collocation",
            "Non-intrusive polynomial chaos: pseudo-spectral projection on Gauss or sparse grids",
        ),
        PluginRef(
            "uqrail_methods.galerkin:GalerkinPCE",
            "galerkin-pce",
            "Intrusive polynomial chaos: stochastic Galerkin projection (affine parameters)",
        ),
        PluginRef(
            "uqrail_methods.monte_carlo:MonteCarlo",
            "monte-carlo",
            "Plain or quasi-Monte Carlo sampling of the uncertain parameters",
        ),
        PluginRef(
            "uqrail_methods.regression:RegressionPCE",
            "regression-pce",
            "Non-intrusive polynomial chaos by least squares (OLS, LARS or OMP) "
            "on an experimental design",
        ),
    ]
