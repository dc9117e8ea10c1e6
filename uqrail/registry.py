"""Plugin discovery through entry points, and lookup by kind and name.

Discovery has one path: every entry point of group ``uqrail`` is imported and
registered with a :class:`pluggy.PluginManager`; the built-in plugins are
declared in uqrail's own ``pyproject.toml`` exactly as a third party declares
its own. Nothing is registered by import side effect and the core imports no
plugin. (pluggy's ``load_setuptools_entrypoints`` stops at the first entry
point that fails to import; this loader warns, names it, and goes on.)

A hook returns classes, or :class:`~uqrail.plugin_ref.PluginRef` objects that
name a class with its ``name`` and description: those are listed without
importing their module, and imported (and checked) on first use through
:attr:`PluginEntry.cls`.

Set the environment variable ``UQRAIL_DISABLE_PLUGIN_AUTOLOAD=1`` to skip
entry points (tests then register plugins by hand with
:meth:`PluginRegistry.register`).
"""

from __future__ import annotations

import importlib.metadata
import os
import warnings
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import pluggy

from uqrail import hookspecs
from uqrail.errors import (
    DuplicatePluginError,
    PluginLoadError,
    PluginLoadWarning,
    PluginNotFoundError,
)
from uqrail.plugin_ref import PluginRef
from uqrail.suggest import did_you_mean

__all__ = [
    "AUTOLOAD_ENV",
    "ENTRY_POINT_GROUP",
    "KINDS",
    "PluginEntry",
    "PluginRegistry",
    "get_plugin",
    "get_registry",
    "list_plugins",
    "refresh",
]

ENTRY_POINT_GROUP = "uqrail"
AUTOLOAD_ENV = "UQRAIL_DISABLE_PLUGIN_AUTOLOAD"

#: kind → (hook name, name of its base class in :mod:`uqrail.interfaces`). The
#: interfaces (and numpy with them) are imported when a class is checked, not when
#: the plugins are listed.
KINDS: dict[str, tuple[str, str]] = {
    "model": ("uqrail_structural_models", "StructuralModel"),
    "vehicle": ("uqrail_vehicle_models", "VehicleModel"),
    "track": ("uqrail_track_models", "TrackModel"),
    "excitation": ("uqrail_excitations", "Excitation"),
    "uq_method": ("uqrail_uq_methods", "UQMethod"),
    "postprocessor": ("uqrail_postprocessors", "PostProcessor"),
}


def base_class(kind: str) -> type:
    """The interface every plugin class of ``kind`` subclasses."""
    import uqrail.interfaces

    return getattr(uqrail.interfaces, KINDS[kind][1])


@dataclass(frozen=True)
class PluginEntry:
    """One class provided by a plugin.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    name : str
        The class's ``name``, used in study files.
    source : type or PluginRef
        The class, or the reference its plugin gave for it (imported on first
        use of :attr:`cls`).
    plugin : str
        Name of the registered plugin (the entry point's name).
    distribution : str
        Distribution that declared the entry point (``"<registered>"`` for a
        plugin registered by hand).
    version : str
        That distribution's version.
    description : str
        The class's one-line description.
    """

    kind: str
    name: str
    source: type | PluginRef = field(repr=False)
    plugin: str
    distribution: str
    version: str
    description: str
    _loaded: list[type] = field(default_factory=list, init=False, compare=False, repr=False)

    @property
    def cls(self) -> type:
        """The class itself, imported now if its plugin gave a :class:`PluginRef`.

        Raises
        ------
        PluginLoadError
            The referenced module does not import, or the class is not a subclass
            of the kind's interface, or its ``name`` is not the declared one.
        """
        if not self._loaded:
            self._loaded.append(self._resolve())
        return self._loaded[0]

    def _resolve(self) -> type:
        if not isinstance(self.source, PluginRef):
            return self.source
        try:
            cls = self.source.load()
        except PluginLoadError as exc:
            raise PluginLoadError(
                f"{exc} (listed by plugin {self.plugin!r} of {self.distribution} "
                f"{self.version}".rstrip() + ")"
            ) from exc
        base = base_class(self.kind)
        if not issubclass(cls, base):
            raise PluginLoadError(
                f"plugin {self.plugin!r} lists {self.source.target!r} as the {self.kind} "
                f"{self.name!r}, but it is not a {base.__name__} subclass"
            )
        if getattr(cls, "name", None) != self.name:
            raise PluginLoadError(
                f"plugin {self.plugin!r} lists {self.source.target!r} as the {self.kind} "
                f"{self.name!r}, but the class's name is {getattr(cls, 'name', None)!r}"
            )
        return cls


class PluginRegistry:
    """A pluggy plugin manager and the classes its plugins provide.

    Parameters
    ----------
    autoload : bool, optional
        Load the ``uqrail`` entry points; by default unless
        ``UQRAIL_DISABLE_PLUGIN_AUTOLOAD`` is set.
    """

    def __init__(self, autoload: bool | None = None) -> None:
        if autoload is None:
            autoload = not os.environ.get(AUTOLOAD_ENV)
        self.manager = pluggy.PluginManager(hookspecs.PROJECT)
        self.manager.add_hookspecs(hookspecs)
        self._origin: dict[str, tuple[str, str]] = {}
        self._entries: dict[str, dict[str, PluginEntry]] | None = None
        if autoload:
            self._load_entry_points()
        self.manager.check_pending()

    def _load_entry_points(self) -> None:
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            if self.manager.has_plugin(ep.name):
                continue
            try:
                plugin = ep.load()
            except Exception as exc:  # a broken third-party plugin must not stop uqrail
                warnings.warn(
                    f"uqrail plugin entry point {ep.name!r} = {ep.value!r} failed to import "
                    f"and was skipped: {type(exc).__name__}: {exc}",
                    PluginLoadWarning,
                    stacklevel=3,
                )
                continue
            dist = ep.dist
            self.register(
                plugin,
                name=ep.name,
                distribution=dist.name if dist is not None else "<unknown>",
                version=dist.version if dist is not None else "",
            )

    def register(
        self,
        plugin: ModuleType | object,
        name: str | None = None,
        distribution: str = "<registered>",
        version: str = "",
    ) -> str:
        """Register a plugin object by hand (tests, notebooks).

        Returns
        -------
        str
            The name it was registered under.
        """
        if name is not None and self.manager.has_plugin(name):
            raise DuplicatePluginError(f"a plugin named {name!r} is already registered")
        registered = self.manager.register(plugin, name=name)
        if registered is None:
            raise DuplicatePluginError(f"the plugin {name!r} is blocked")
        self._origin[registered] = (distribution, version)
        self._entries = None
        return registered

    def _collect(self) -> dict[str, dict[str, PluginEntry]]:
        if self._entries is not None:
            return self._entries
        entries: dict[str, dict[str, PluginEntry]] = {kind: {} for kind in KINDS}
        for kind, (hook_name, _) in KINDS.items():
            hook = getattr(self.manager.hook, hook_name)
            for impl in hook.get_hookimpls():
                dist, version = self._origin.get(impl.plugin_name, ("<registered>", ""))
                try:
                    provided = list(impl.function() or ())
                except Exception as exc:
                    warnings.warn(
                        f"uqrail plugin {impl.plugin_name!r} failed in {hook_name}: "
                        f"{type(exc).__name__}: {exc}",
                        PluginLoadWarning,
                        stacklevel=3,
                    )
                    continue
                for provided_item in provided:
                    entry = self._make_entry(kind, provided_item, impl.plugin_name, dist, version)
                    if entry is None:
                        continue
                    previous = entries[kind].get(entry.name)
                    if previous is not None and not _same_source(previous.source, entry.source):
                        raise DuplicatePluginError(
                            f"two plugins provide a {kind} named {entry.name!r}: "
                            f"{previous.plugin} ({previous.distribution}) and "
                            f"{entry.plugin} ({entry.distribution}); uninstall one"
                        )
                    entries[kind][entry.name] = entry
        self._entries = entries
        return entries

    @staticmethod
    def _make_entry(
        kind: str, provided: Any, plugin: str, dist: str, version: str
    ) -> PluginEntry | None:
        if isinstance(provided, PluginRef):
            description = provided.description.strip().splitlines()
            return PluginEntry(
                kind,
                provided.name,
                provided,
                plugin,
                dist,
                version,
                description[0] if description else "",
            )
        base = base_class(kind)
        name = getattr(provided, "name", "")
        if not (isinstance(provided, type) and issubclass(provided, base)) or not name:
            warnings.warn(
                f"uqrail plugin {plugin!r} returned {provided!r} as a {kind}, which is not a "
                f"named {base.__name__} subclass or a PluginRef; skipped",
                PluginLoadWarning,
                stacklevel=4,
            )
            return None
        description = str(getattr(provided, "description", "")).strip().splitlines()
        return PluginEntry(
            kind, name, provided, plugin, dist, version, description[0] if description else ""
        )

    def entries(self, kind: str | None = None) -> list[PluginEntry]:
        """Every provided class, optionally of one kind, sorted by kind and name."""
        collected = self._collect()
        kinds = [self._check_kind(kind)] if kind else list(KINDS)
        return [collected[k][n] for k in kinds for n in sorted(collected[k])]

    def names(self, kind: str) -> list[str]:
        """Names of the installed plugins of ``kind``."""
        return sorted(self._collect()[self._check_kind(kind)])

    def get(self, kind: str, name: str) -> type:
        """The class of ``kind`` called ``name`` (imported now if listed by reference).

        Raises
        ------
        PluginNotFoundError
            With a close-match suggestion and the list of what is installed.
        PluginLoadError
            The class was listed by a :class:`~uqrail.plugin_ref.PluginRef` that
            does not import, or is not what it declared.
        """
        return self.entry(kind, name).cls

    def entry(self, kind: str, name: str) -> PluginEntry:
        """The :class:`PluginEntry` of ``kind`` called ``name`` (its class not imported).

        Raises
        ------
        PluginNotFoundError
            With a close-match suggestion and the list of what is installed.
        """
        entry = self._collect()[self._check_kind(kind)].get(name)
        if entry is None:
            installed = self.names(kind)
            listing = ", ".join(repr(n) for n in installed) or "none"
            raise PluginNotFoundError(
                f"no {kind} plugin named {name!r} is installed."
                f"{did_you_mean(name, installed)} Installed {kind} plugins: {listing}"
            )
        return entry

    @staticmethod
    def _check_kind(kind: str) -> str:
        if kind not in KINDS:
            raise PluginNotFoundError(
                f"unknown plugin kind {kind!r}.{did_you_mean(kind, KINDS)} Kinds: {sorted(KINDS)}"
            )
        return kind


def _same_source(a: type | PluginRef, b: type | PluginRef) -> bool:
    """Whether two entries name the same class: references by their targets, else
    the classes themselves (imported only on such a clash; one that does not
    import is another class)."""
    if isinstance(a, PluginRef) and isinstance(b, PluginRef) and a.target == b.target:
        return True
    try:
        first, second = (s.load() if isinstance(s, PluginRef) else s for s in (a, b))
    except PluginLoadError:
        return False
    return first is second


_default: PluginRegistry | None = None


def get_registry() -> PluginRegistry:
    """The process-wide registry, created (and entry points loaded) on first use."""
    global _default
    if _default is None:
        _default = PluginRegistry()
    return _default


def refresh() -> PluginRegistry:
    """Forget the cached registry and discover the plugins again."""
    global _default
    _default = None
    return get_registry()


def get_plugin(kind: str, name: str) -> type:
    """The installed plugin class of ``kind`` called ``name``.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS` (``"model"``, ``"vehicle"``, ``"track"``,
        ``"excitation"``, ``"uq_method"``, ``"postprocessor"``).
    name : str
        The plugin's ``name`` as used in study files.

    Returns
    -------
    type

    Raises
    ------
    PluginNotFoundError
        Listing the installed plugins of that kind.
    """
    return get_registry().get(kind, name)


def list_plugins(kind: str | None = None) -> list[PluginEntry]:
    """Every installed plugin class, with its distribution and description.

    Parameters
    ----------
    kind : str, optional
        Only plugins of this kind (see :data:`KINDS`).

    Returns
    -------
    list of PluginEntry
    """
    return get_registry().entries(kind)
