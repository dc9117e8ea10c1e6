"""Entry point of the built-in track models (group ``uqrail``).

The tracks are listed by reference: their module (and scipy with it) is
imported when a study uses one.
"""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_track_models() -> list[PluginRef]:
    """Infinite periodic (symplectic), finite FE and rigid tracks."""
    return [
        PluginRef(
            "uqrail_track.models:PeriodicSymplecticTrack",
            "periodic-symplectic",
            "Infinite periodic ballasted track, symplectic transfer-matrix method",
        ),
        PluginRef(
            "uqrail_track.models:FiniteFETrack",
            "finite-fe",
            "Finite FE track of N bays with the periodic track's cell (scipy.sparse)",
        ),
        PluginRef("uqrail_track.models:RigidTrack", "rigid", "Rigid track (zero receptance)"),
    ]
