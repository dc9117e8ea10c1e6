"""10-DOF vertical railway vehicle of the seed paper (Xiang et al. 2016, section 3.1).

Pure numerics (numpy only): the parameter table (:mod:`.parameters`), the DOF
layout and sign conventions (:mod:`.dofs`), the suspension connectivity
(:mod:`.connectivity`), the batched mass / damping / stiffness matrices and
their low-rank parameter structure (:mod:`.matrices`), geometry and observation
rows (:mod:`.geometry`) and static wheel loads (:mod:`.loads`).

Sign conventions: ``x`` positive toward the front (wheelset 1, direction of
travel), vertical displacements positive upward, pitch positive nose-up (a
point at ``x`` moves by ``u + x θ``).
"""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "connectivity": ["SUSPENSION_ELEMENTS", "SuspensionElement", "Term", "kinematic_vectors"],
        "dofs": [
            "CARBODY_DOFS",
            "CONTACT_DOFS",
            "DOF_NAMES",
            "DOF_UNITS",
            "N_DOF",
            "THETA_C",
            "THETA_T",
            "U_C",
            "U_T",
            "U_W",
        ],
        "geometry": [
            "CARBODY_LOCATIONS",
            "OUTPUT_NAMES",
            "OUTPUTS",
            "OutputRows",
            "OutputSpec",
            "carbody_location_positions",
            "output_rows",
            "wheelset_positions",
        ],
        "loads": ["STANDARD_GRAVITY", "static_wheel_loads"],
        "matrices": [
            "MASS_DOFS",
            "SUSPENSION_MATRIX",
            "mass_dof_indices",
            "mass_matrix",
            "suspension_vectors",
            "vehicle_matrices",
        ],
        "parameters": [
            "PARAMETER_NAMES",
            "VEHICLE_PARAMETERS",
            "ParameterSpec",
            "ParameterValue",
            "broadcast_parameters",
            "nominal_values",
            "resolve_parameters",
            "validate_overrides",
        ],
    },
)
