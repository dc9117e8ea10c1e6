"""Entry point of the 10-DOF vehicle (group ``uqrail``), listed by reference."""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_vehicle_models() -> list[PluginRef]:
    """The 10-DOF vertical vehicle of Xiang et al. (2016)."""
    return [
        PluginRef(
            "uqrail_vehicle10.model:Vehicle10",
            "vehicle10",
            "10-DOF vertical vehicle: carbody, two bogies, four wheelsets (Table 1)",
        )
    ]
