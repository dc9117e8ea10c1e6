"""Constructor-keyword settings, the scikit-learn way."""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any

__all__ = ["Configurable"]


class Configurable:
    """Mixin giving :meth:`get_params` from the constructor's keywords.

    Subclasses store each constructor keyword unchanged as an attribute of the
    same name (learned state ends in ``_``), so that the settings of a run can
    be recorded and a plugin re-created from them. The keyword
    ``parameters`` of models (nominal overrides) is reported separately by
    :class:`~uqrail.interfaces.parametrised.Parametrised`.
    """

    _unreported_settings: tuple[str, ...] = ()

    @classmethod
    def setting_names(cls) -> tuple[str, ...]:
        """Names of the constructor's settings (keyword arguments)."""
        return _setting_names(cls.__init__, tuple(cls._unreported_settings))

    def get_params(self) -> dict[str, Any]:
        """The settings this object was constructed with."""
        return {name: getattr(self, name) for name in self.setting_names()}

    def __repr__(self) -> str:
        settings = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({settings})"


@functools.lru_cache(maxsize=512)
def _setting_names(init: Callable[..., None], unreported: tuple[str, ...]) -> tuple[str, ...]:
    """The keyword names of a constructor (``inspect.signature`` is slow: asked
    once per constructor function; a ``__signature__`` set on it afterwards is
    not seen)."""
    signature = inspect.signature(init)
    return tuple(
        name
        for name, p in signature.parameters.items()
        if name not in ("self", *unreported) and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    )
