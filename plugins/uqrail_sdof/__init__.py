"""Verification plugin: a single-degree-of-freedom oscillator under a white or
band-limited random force, with its closed-form response PSD and variance.

It is the reference problem every UQ method is tested on.
"""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "closed_form": ["displacement_variance", "response_psd"],
        "excitation": ["WhiteNoiseForce"],
        "model": ["SDOFOscillator"],
    },
)
