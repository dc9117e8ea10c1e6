"""uqrail_track: rail receptance of an infinite periodic ballasted track.

Pure numerics on numpy/scipy: the cell (:mod:`.cell`), the symplectic transfer matrix and
the infinite-chain receptance (:mod:`.symplectic`), a finite FE reference
(:mod:`.finite_fe`), the rigid track (:mod:`.rigid`), non-uniform zones (:mod:`.zones`,
:mod:`.zone_chain`) and random fields along the track (:mod:`.fields`). Conventions: SI
units, vertical displacement and force both upward positive, time factor
``exp(i omega t)``, ``x = 0`` on a sleeper.
"""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "cell": [
            "InterfaceBlocks",
            "bay_dynamic_stiffness",
            "bay_matrices",
            "beam_element",
            "condense",
            "interface_blocks",
            "support_stiffness",
            "support_stiffness_of",
        ],
        "fields": ["Field", "parse_fields"],
        "finite_fe": ["finite_span", "receptance_finite"],
        "mesh": ["layout_positions"],
        "parameters": ["CELL_PARAMETERS", "TrackParameters"],
        "rigid": ["receptance_rigid"],
        "symplectic": [
            "WaveBasis",
            "interface_stiffness",
            "receptance",
            "receptance_sets",
            "segment_stiffness",
            "symplectic_unit",
            "transfer_matrix",
            "wave_basis",
            "wave_basis_from_blocks",
        ],
        "zone_chain": ["receptance_zoned"],
        "zones": ["SUPPORT_PARAMETERS", "Zone", "ZoneSupports", "parse_zones", "resolve_supports"],
    },
)
