"""A plugin class named by its import path, imported when it is first used.

A hook of :mod:`uqrail.hookspecs` returns classes; it may return
:class:`PluginRef` objects instead, which name the class and carry its
``name`` and one-line ``description``. The registry then lists the plugin
(``uqrail plugins``, a misspelt name's suggestions) without importing the
module that defines it, and imports that module only when a study uses the
class. A plugin whose classes pull in scipy, chaospy or a compiled extension
keeps the start-up of every command that does not need them short::

    @uqrail.hookimpl
    def uqrail_vehicle_models():
        return [PluginRef("my_package.wagon:TwoAxleWagon", "two-axle",
                          "A two-axle freight wagon")]

When the class is imported, the registry checks that it is a subclass of its
kind's interface and that its ``name`` is the one the reference declared; a
mismatch is an error naming both. (This is the static-manifest idea of napari's
npe2 and of entry points themselves, at the level of one class.)
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from uqrail.errors import PluginLoadError

__all__ = ["PluginRef"]


@dataclass(frozen=True)
class PluginRef:
    """A plugin class by import path, with the name and description it declares.

    Parameters
    ----------
    target : str
        ``"package.module:ClassName"`` (the form of an entry point's value).
    name : str
        The class's ``name`` (the one used in study files).
    description : str
        The class's one-line description, as ``uqrail plugins`` prints it.
    """

    target: str
    name: str
    description: str

    def __post_init__(self) -> None:
        module, sep, attribute = self.target.partition(":")
        if not (module and sep and attribute):
            raise ValueError(
                f"PluginRef target {self.target!r} is not of the form 'package.module:ClassName'"
            )
        if not self.name:
            raise ValueError(f"PluginRef {self.target!r} has an empty name")

    def load(self) -> type:
        """Import the module and return the class.

        Raises
        ------
        PluginLoadError
            When the module cannot be imported or has no such attribute.
        """
        module_name, _, attribute = self.target.partition(":")
        try:
            module = importlib.import_module(module_name)
        except Exception as exc:
            raise PluginLoadError(
                f"plugin {self.name!r}: importing {module_name!r} failed: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        value: object = module
        for part in attribute.split("."):
            try:
                value = getattr(value, part)
            except AttributeError:
                raise PluginLoadError(
                    f"plugin {self.name!r}: {module_name!r} has no attribute {attribute!r}"
                ) from None
        if not isinstance(value, type):
            raise PluginLoadError(f"plugin {self.name!r}: {self.target!r} is not a class")
        return value
