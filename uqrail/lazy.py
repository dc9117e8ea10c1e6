"""Names of a package imported from its submodules on first use (PEP 562).

A package's ``__init__`` that imports every submodule makes ``import package``
pay for all of them: for a plugin, every ``uqrail`` command would then import
numpy, scipy and the plugin's numerics just to list it. With :func:`attach`
the package keeps its public names, imported when first touched::

    # my_package/__init__.py
    from uqrail.lazy import attach

    __getattr__, __dir__, __all__ = attach(
        __name__, {"wagon": ["TwoAxleWagon"], "spectra": ["wagon_psd"]}
    )

This is the interface of scientific-python's ``lazy_loader.attach`` (SPEC 1),
written here in a few lines rather than adding a dependency for it; static type
checkers see the names through an ``if TYPE_CHECKING:`` block of ordinary
imports.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = ["attach"]


def attach(
    package: str, submodule_names: Mapping[str, Sequence[str]]
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """Module-level ``__getattr__``, ``__dir__`` and ``__all__`` of a lazy package.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    submodule_names : mapping of str to sequence of str
        For each submodule (relative to the package, ``"wagon"``, or absolute), the
        names it provides to the package.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)`` to assign in the package's
        ``__init__``.
    """
    source: dict[str, str] = {}
    for submodule, names in submodule_names.items():
        absolute = submodule if "." in submodule else f"{package}.{submodule}"
        for name in names:
            if name in source:
                raise ValueError(f"{package}: {name!r} is listed under two submodules")
            source[name] = absolute

    def __getattr__(name: str) -> Any:
        module = source.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(source))

    return __getattr__, __dir__, sorted(source)
