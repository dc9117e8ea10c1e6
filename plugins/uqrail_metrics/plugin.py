"""Entry point of the built-in post-processors (group ``uqrail``).

The post-processors are listed by reference: their modules are imported when
a study names one.
"""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_postprocessors() -> list[PluginRef]:
    """The GB5599-85 stability index, the ISO 2631-1 and EN 12299 comfort indices,
    differential sensitivities, Sobol indices, wheel unloading and fatigue damage."""
    return [
        PluginRef(
            "uqrail_metrics.gb5599:GB5599",
            "gb5599",
            "GB5599-85 ride stability index (eq 5.3), deterministic or its distribution",
        ),
        PluginRef(
            "uqrail_metrics.iso2631:ISO2631",
            "iso2631",
            "ISO 2631-1 seated comfort (Wk-weighted RMS, eVDV, comfort reaction)",
        ),
        PluginRef(
            "uqrail_metrics.en12299:EN12299",
            "en12299",
            "EN 12299 continuous comfort C_Cz = 2 a_ZP95 (Wb, 5-s RMS windows)",
        ),
        PluginRef(
            "uqrail_metrics.sensitivity:Sensitivity",
            "sensitivity",
            "Differential sensitivity (alpha/S) dS/dalpha of the PSD to each parameter",
        ),
        PluginRef(
            "uqrail_metrics.sobol:Sobol",
            "sobol",
            "First-order and total Sobol indices of the PSD (exact on a PCE surrogate), "
            "their intervals, and indices aggregated over a band",
        ),
        PluginRef(
            "uqrail_metrics.safety:WheelUnloading",
            "wheel-unloading",
            "dynamic contact force over the static wheel load, Rice unloading rate",
        ),
        PluginRef(
            "uqrail_metrics.fatigue:Fatigue",
            "fatigue",
            "spectral fatigue damage rate (narrow band, Dirlik, Tovo-Benasciutti)",
        ),
    ]
