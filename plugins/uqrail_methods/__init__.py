"""Built-in UQ methods: ``deterministic`` (and, in their own modules, the
uncertainty-propagating methods)."""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "deterministic": ["Deterministic"],
    },
)
