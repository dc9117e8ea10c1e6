"""All hook specifications of uqrail, in one module (as pytest's ``hookspec``).

A plugin is a module (or object) declared under the entry-point group
``uqrail`` whose functions, marked with :data:`uqrail.hookimpl`, return the
classes it provides::

    # my_package/plugin.py
    import uqrail

    @uqrail.hookimpl
    def uqrail_vehicle_models():
        from my_package.wagon import TwoAxleWagon
        return [TwoAxleWagon]

or :class:`uqrail.plugin_ref.PluginRef` objects naming them, imported when a
study first uses them (``PluginRef("my_package.wagon:TwoAxleWagon",
"two-axle", "A two-axle freight wagon")``), and in its ``pyproject.toml``::

    [project.entry-points.uqrail]
    my-wagon = "my_package.plugin"
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from uqrail.plugin_ref import PluginRef

__all__ = ["PROJECT", "hookimpl", "hookspec"]

PROJECT = "uqrail"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def uqrail_structural_models() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.StructuralModel` subclasses.

    Kind ``model``: a structure that is not a vehicle on a track (or one
    coupled by its author), used through ``[model] name = ...``.
    """


@hookspec
def uqrail_vehicle_models() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.VehicleModel` subclasses (kind ``vehicle``)."""


@hookspec
def uqrail_track_models() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.TrackModel` subclasses (kind ``track``)."""


@hookspec
def uqrail_excitations() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.Excitation` subclasses (kind ``excitation``)."""


@hookspec
def uqrail_uq_methods() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.UQMethod` subclasses (kind ``uq_method``)."""


@hookspec
def uqrail_postprocessors() -> Sequence[type | PluginRef]:
    """Return :class:`~uqrail.interfaces.PostProcessor` subclasses (kind ``postprocessor``)."""
