"""Checking a plugin's settings from a study file against its constructor."""

from __future__ import annotations

import inspect
import math
import re
import types
import typing
from collections import abc
from pathlib import Path
from typing import Any

from uqrail.errors import StudyError, UqrailError
from uqrail.study.loader import type_name, value_matches
from uqrail.suggest import did_you_mean

__all__ = ["construct", "keyed_setting", "plugin_settings", "setting_key"]

_BASIC = {float: (float,), int: (int,), str: (str,), bool: (bool,)}


def _is_path(annotation: Any) -> bool:
    """Whether a setting is a file path (annotated ``Path``, alone or in a union)."""
    if annotation is Path:
        return True
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        return any(a is Path for a in typing.get_args(annotation))
    return False


def _allowed_types(annotation: Any) -> tuple[tuple[type, ...], tuple[Any, ...] | None]:
    """TOML types admitted by an annotation, and the Literal choices if any."""
    if annotation is Path:
        return (str,), None
    origin = typing.get_origin(annotation)
    if annotation is inspect.Parameter.empty or annotation is Any:
        return (), None
    if origin is typing.Literal:
        choices = typing.get_args(annotation)
        return tuple({type(c) for c in choices}), choices
    if origin in (types.UnionType, typing.Union):
        allowed: list[type] = []
        choices: list[Any] | None = None
        for arg in typing.get_args(annotation):
            if arg is type(None):
                continue
            a, c = _allowed_types(arg)
            allowed.extend(a)
            if c is not None:
                choices = [*(choices or []), *c]
        return tuple(dict.fromkeys(allowed)), tuple(choices) if choices else None
    if origin in (list, tuple, typing.Sequence, abc.Sequence) or annotation in (list, tuple):
        return (list,), None
    if origin in (dict, typing.Mapping, abc.Mapping) or annotation in (dict, abc.Mapping):
        return (dict,), None
    return _BASIC.get(annotation, ()), None


def _element_types(annotation: Any) -> tuple[type, ...]:
    """TOML types of the elements of a ``list[X]``, ``tuple[X, ...]`` or
    ``dict[str, X]`` annotation (``X`` a number, string or boolean), else ``()``."""
    origin = typing.get_origin(annotation)
    if origin in (types.UnionType, typing.Union):
        found = [_element_types(a) for a in typing.get_args(annotation) if a is not type(None)]
        return next((t for t in found if t), ())
    args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
    if origin in (list, tuple, dict) and args and len(set(args[-1:])) == 1:
        return _BASIC.get(args[-1], ())
    return ()


def plugin_settings(cls: type) -> dict[str, inspect.Parameter]:
    """Constructor keywords of a plugin class, annotations resolved."""
    signature = inspect.signature(cls.__init__, eval_str=True)
    return {
        name: p
        for name, p in signature.parameters.items()
        if name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }


def setting_key(where: str, message: str, settings: abc.Sequence[str]) -> str:
    """``where.setting`` when ``message`` starts with one of ``settings``, else ``where``.

    A setting followed by an entry's index and keys (``fields[0]:``,
    ``zones[1].factors.k_b:``) gives ``where.fields[0]``, ``where.zones[1].factors.k_b``.
    """
    for k in settings:
        found = re.match(rf"{re.escape(k)}(?:\[\d+\](?:\.\w+|\[\d+\])*)?(?=[ :=])", message)
        if found:
            return f"{where}.{found.group(0)}"
    return where


def keyed_setting(where: str, settings: abc.Sequence[str], fn: Any, *args: Any) -> Any:
    """Call ``fn(*args)``; report a validation error against ``where.setting`` when its
    message starts with one of ``settings`` (:func:`setting_key`), else against
    ``where``. A :class:`~uqrail.errors.StudyError`, already keyed, passes through."""
    try:
        return fn(*args)
    except StudyError:
        raise
    except UqrailError as exc:
        message = str(exc)
        raise StudyError(setting_key(where, message, settings), message) from None


def construct(
    cls: type,
    settings: dict[str, Any],
    where: str,
    reserved: tuple[str, ...],
    base: Path | None = None,
) -> Any:
    """Instantiate a plugin from study-file settings, with clear errors.

    A setting annotated :class:`pathlib.Path` is a file path: given relative
    in a study file, it is taken relative to ``base``, the study's folder.

    Parameters
    ----------
    cls : type
        The plugin class.
    settings : dict
        The table's keys other than ``reserved``.
    where : str
        Table path for messages, e.g. ``"method"``.
    reserved : tuple of str
        Keys the table defines itself (``name``, ...), excluded from settings.
    base : pathlib.Path, optional
        The study file's folder; relative paths are relative to the working
        folder without one.

    Raises
    ------
    StudyError
        For an unknown or missing setting, a wrong type, or a value the
        plugin rejects.
    """
    accepted = plugin_settings(cls)
    plugin = getattr(cls, "name", cls.__name__)
    for key, value in settings.items():
        if key not in accepted:
            allowed = [*reserved, *accepted]
            raise StudyError(
                f"{where}.{key}",
                f"unknown key for {plugin!r}.{did_you_mean(key, allowed)} "
                f"Allowed keys: {', '.join(allowed) or 'none'}",
            )
        allowed_types, choices = _allowed_types(accepted[key].annotation)
        if choices is not None and value not in choices:
            raise StudyError(
                f"{where}.{key}", f"must be one of {', '.join(map(repr, choices))}, got {value!r}"
            )
        if isinstance(value, float) and not math.isfinite(value):
            raise StudyError(f"{where}.{key}", f"must be finite, got {value}")
        if allowed_types and not value_matches(value, allowed_types):
            raise StudyError(f"{where}.{key}", f"must be {type_name(allowed_types)}, got {value!r}")
        elements = _element_types(accepted[key].annotation)
        items = value.values() if isinstance(value, dict) else value
        if elements and isinstance(value, list | dict):
            for item in items:
                if not value_matches(item, elements):
                    raise StudyError(
                        f"{where}.{key}",
                        f"every element must be {type_name(elements)}, got {item!r} in {value!r}",
                    )
    for key, p in accepted.items():
        if p.default is inspect.Parameter.empty and key not in settings:
            raise StudyError(f"{where}.{key}", f"is required by {plugin!r}")
    settings = dict(settings)
    for key, value in settings.items():
        if isinstance(value, str) and _is_path(accepted[key].annotation):
            path = Path(value)
            settings[key] = path if base is None or path.is_absolute() else base / path
    try:
        return cls(**settings)
    except (UqrailError, ValueError, TypeError) as exc:
        message = str(exc)
        key = setting_key(where, message, tuple(settings))
        raise StudyError(key, f"{plugin!r} rejected its settings: {message}") from exc
