"""Post-processors of uqrail results: the GB5599-85 ride stability index
(``gb5599``), the ISO 2631-1 and EN 12299 comfort indices (``iso2631``,
``en12299``), differential sensitivities of the PSD (``sensitivity``) and
Sobol indices of the PSD from a PCE surrogate (``sobol``), the dynamic wheel load
against the static one (``wheel-unloading``) and spectral fatigue damage
(``fatigue``)."""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "en12299": ["EN12299"],
        "fatigue": ["Fatigue"],
        "gb5599": ["GB5599"],
        "iso2631": ["ISO2631"],
        "safety": ["WheelUnloading"],
        "sensitivity": ["Sensitivity"],
        "sobol": ["Sobol"],
    },
)
