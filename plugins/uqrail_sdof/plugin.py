"""Entry point of the ``sdof`` plugin (group ``uqrail``), listed by reference."""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_structural_models() -> list[PluginRef]:
    """The SDOF verification oscillator."""
    return [
        PluginRef(
            "uqrail_sdof.model:SDOFOscillator",
            "sdof",
            "Single-degree-of-freedom oscillator under a random force (verification model)",
        )
    ]


@uqrail.hookimpl
def uqrail_excitations() -> list[PluginRef]:
    """White and band-limited white force."""
    return [
        PluginRef(
            "uqrail_sdof.excitation:WhiteNoiseForce",
            "white-noise",
            "White or band-limited white random force (one-sided, N^2/Hz)",
        )
    ]
