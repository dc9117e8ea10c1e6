"""uqrail: random vibration of coupled railway vehicle-track systems with
uncertain parameters, by the pseudo-excitation method and polynomial chaos.

The core defines the interfaces (:mod:`uqrail.interfaces`), the value objects
(:class:`Problem`, :class:`ParameterSpace`, :class:`FrequencyGrid`), the
result schema (:mod:`uqrail.schema`) and plugin discovery
(:mod:`uqrail.registry`); models, excitations, UQ methods and
post-processors are plugins found through the entry-point group ``uqrail``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uqrail.errors import (
    DuplicatePluginError,
    PluginLoadError,
    PluginNotFoundError,
    StudyError,
    UqrailError,
    UqrailWarning,
    ValidationError,
)
from uqrail.hookspecs import hookimpl
from uqrail.lazy import attach

if TYPE_CHECKING:
    from uqrail.grid import FrequencyGrid
    from uqrail.io import load, save
    from uqrail.parameters import ParameterSpace, UncertainParameter
    from uqrail.plugin_ref import PluginRef
    from uqrail.problem import Problem
    from uqrail.registry import get_plugin, list_plugins
    from uqrail.runner import run_study
    from uqrail.study import Study, build_study

# The numerical stack (numpy, scipy, chaospy, xarray) is imported on first use of
# a name below, not by ``import uqrail``: the command line's --help, --version and
# plugin listing start without it.
__getattr__, __dir__, _ = attach(
    __name__,
    {
        "uqrail.grid": ["FrequencyGrid"],
        "uqrail.io": ["load", "save"],
        "uqrail.parameters": ["ParameterSpace", "UncertainParameter"],
        "uqrail.plugin_ref": ["PluginRef"],
        "uqrail.problem": ["Problem"],
        "uqrail.registry": ["get_plugin", "list_plugins"],
        "uqrail.runner": ["run_study"],
        "uqrail.study": ["Study", "build_study"],
    },
)

__all__ = [
    "DuplicatePluginError",
    "FrequencyGrid",
    "ParameterSpace",
    "PluginLoadError",
    "PluginNotFoundError",
    "PluginRef",
    "Problem",
    "Study",
    "StudyError",
    "UncertainParameter",
    "UqrailError",
    "UqrailWarning",
    "ValidationError",
    "build_study",
    "get_plugin",
    "hookimpl",
    "list_plugins",
    "load",
    "run_study",
    "save",
]
