"""Turning a checked :class:`~uqrail.study.loader.Study` into plugins and problems."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uqrail.compute import ComputeSettings, check_study_compute_table
from uqrail.contact import LinearHertzContact
from uqrail.coupling import CoupledVehicleTrack
from uqrail.dependence import Correlation
from uqrail.errors import PluginLoadError, StudyError, UqrailError
from uqrail.grid import FrequencyGrid
from uqrail.interfaces import PostProcessor, UQMethod
from uqrail.interfaces.method import FLOAT_BYTES, format_bytes
from uqrail.interfaces.parametrised import check_parameter_values
from uqrail.level import is_level_name
from uqrail.parameters import ParameterSpace, UncertainParameter
from uqrail.problem import Problem, check_uncertain_parameter
from uqrail.registry import PluginRegistry, get_registry
from uqrail.study.distributions import build_distribution
from uqrail.study.levels import level_parameter
from uqrail.study.loader import Study
from uqrail.study.options import construct, keyed_setting
from uqrail.study.preflight import (
    check_affine_declaration,
    check_method,
    check_postprocessors,
    check_uncertain_used,
    probe_problem,
)
from uqrail.suggest import unknown_name_message

__all__ = ["BuiltStudy", "build_study"]

KMH = 1.0 / 3.6  # m/s per km/h
#: Most frequencies a grid may hold.
MAX_FREQUENCIES = 10**7


@dataclass(frozen=True)
class BuiltStudy:
    """A study ready to run.

    Parameters
    ----------
    study : Study
        The study it was built from.
    problems : tuple of Problem
        One problem per speed (one in all for a study without speeds).
    speeds_kmh : tuple of float or None
        The speeds, km/h, or ``None`` for a study without a speed.
    method : UQMethod
        The configured UQ method.
    postprocessors : tuple of PostProcessor
        Applied in order.
    seed : int or None
        Seed of the run.
    plugins : dict
        ``{kind/name: "distribution version"}`` of every plugin used.
    compute : ComputeSettings
        Where the study runs (``[compute]``).
    keep_variables : tuple of str or None
        The result variables written (``[output] variables``); ``None``: all.
    drop_variables : tuple of str
        Variables not written (``[output] keep_coefficients = false``).
    """

    study: Study
    problems: tuple[Problem, ...]
    speeds_kmh: tuple[float, ...] | None
    method: UQMethod
    postprocessors: tuple[PostProcessor, ...]
    seed: int | None
    plugins: dict[str, str]
    compute: ComputeSettings = field(default_factory=ComputeSettings)
    keep_variables: tuple[str, ...] | None = None
    drop_variables: tuple[str, ...] = ()


def _folder(study: Study) -> Path | None:
    """The study file's folder, against which relative file settings are taken."""
    return None if study.path is None else study.path.parent


def _lookup(registry: PluginRegistry, kind: str, where: str, name: str) -> type:
    try:
        return registry.get(kind, name)
    except UqrailError as exc:
        raise StudyError(f"{where}.name", str(exc)) from None


def _plugin(
    registry: PluginRegistry, kind: str, where: str, table: dict, reserved: tuple, used: dict
) -> Any:
    cls = _lookup(registry, kind, where, table["name"])
    entry = registry.entry(kind, table["name"])
    used[f"{kind}/{entry.name}"] = f"{entry.distribution} {entry.version}".strip()
    settings = {k: v for k, v in table.items() if k not in reserved}
    return cls, settings


def _frequency(table: dict) -> FrequencyGrid:
    if "values" in table:
        others = sorted(set(table) - {"values"})
        if others:
            raise StudyError(f"frequency.{others[0]}", "give either 'values' or min/max/points")
        for v in table["values"]:
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise StudyError("frequency.values", f"must be numbers of Hz, got {v!r}")
        try:
            return FrequencyGrid(table["values"])
        except UqrailError as exc:
            raise StudyError("frequency.values", str(exc)) from None
    for key in ("min", "max", "points"):
        if key not in table:
            raise StudyError(f"frequency.{key}", "is required (or give 'values')")
    points = table["points"]
    if points > MAX_FREQUENCIES:
        raise StudyError(
            "frequency.points",
            f"{points} frequencies would need {format_bytes(FLOAT_BYTES * points)} for the "
            f"grid alone; give at most {MAX_FREQUENCIES}",
        )
    omega = 2.0 * math.pi * float(table["max"])
    if not math.isfinite(omega * omega):
        raise StudyError(
            "frequency.max",
            f"{table['max']:g} Hz overflows the circular frequency squared; give the "
            "highest frequency in Hz",
        )
    spacing = table.get("spacing", "log")
    if spacing not in ("log", "linear"):
        raise StudyError("frequency.spacing", f"must be 'log' or 'linear', got {spacing!r}")
    make = FrequencyGrid.logspace if spacing == "log" else FrequencyGrid.linspace
    try:
        return make(float(table["min"]), float(table["max"]), table["points"])
    except UqrailError as exc:
        key = "points" if "points" in str(exc) else ("max" if "below" in str(exc) else "min")
        raise StudyError(f"frequency.{key}", str(exc)) from None


def _speeds(table: dict) -> tuple[float, ...] | None:
    if "speed" not in table:
        return None
    raw = table["speed"]
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise StudyError("operating.speed", "give at least one speed, km/h")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0 or v != v:
            raise StudyError("operating.speed", f"speeds must be numbers > 0 km/h, got {v!r}")
        if not math.isfinite(v):
            raise StudyError("operating.speed", f"speeds must be finite numbers of km/h, got {v}")
    if len(set(values)) != len(values):
        raise StudyError("operating.speed", "speeds must not repeat")
    return tuple(float(v) for v in values)


def _keyed(key: str, fn: Any, *args: Any) -> Any:
    """Call ``fn``; report a validation error against study key ``key``."""
    return keyed_setting(key, (), fn, *args)


def _parametrised(registry: PluginRegistry, study: Study, kind: str, where: str, used: dict) -> Any:
    """A model or vehicle plugin with its nominal ``parameters`` checked key by key."""
    table = study.table(where)
    cls, settings = _plugin(registry, kind, where, table, ("name", "parameters"), used)
    instance = construct(cls, settings, where, ("name", "parameters"), base=_folder(study))
    overrides = table.get("parameters", {})
    known = instance.parameters()
    for key, value in overrides.items():
        _keyed(f"{where}.parameters.{key}", check_parameter_values, known, {key: value})
        if isinstance(value, bool) or not isinstance(value, int | float):
            spec = known[key]
            raise StudyError(
                f"{where}.parameters.{key}",
                f"must be a number, the {spec.long_name} in {spec.units}, got {value!r}",
            )
    return construct(
        cls, {**settings, "parameters": overrides}, where, ("name",), base=_folder(study)
    )


def _model(registry: PluginRegistry, study: Study, used: dict) -> Any:
    has_model, has_vehicle = "model" in study.data, "vehicle" in study.data
    if has_model and (has_vehicle or "track" in study.data):
        raise StudyError("model", "give either [model] or [vehicle] and [track], not both")
    if has_model:
        return _parametrised(registry, study, "model", "model", used)
    if not has_vehicle:
        raise StudyError("model", "a study needs [model], or [vehicle] and [track]")
    if "track" not in study.data:
        raise StudyError("track", "table [track] is required with [vehicle]")
    vehicle = _parametrised(registry, study, "vehicle", "vehicle", used)
    cls, settings = _plugin(registry, "track", "track", study.table("track"), ("name",), used)
    track = construct(cls, settings, "track", ("name",), base=_folder(study))
    contact_table = dict(study.table("contact"))
    position = contact_table.pop("first_contact_position", 0.0)
    contact = construct(LinearHertzContact, contact_table, "contact", ())
    coupled = keyed_setting(
        "contact",
        ("first_contact_position",),
        CoupledVehicleTrack,
        vehicle,
        track,
        contact,
        float(position),
    )
    keyed_setting("track", tuple(settings), track.check_positions, coupled.track_positions())
    return coupled


def _expand(name: str, nominal: dict[str, float], where: str) -> list[str]:
    """Model parameters a name stands for: itself, or every ``prefix[i]`` for ``prefix[*]``."""
    if not name.endswith("[*]"):
        if name not in nominal:
            raise StudyError(
                f"{where}.parameter", unknown_name_message("model parameter", name, nominal)
            )
        return [name]
    pattern = re.compile(re.escape(name[:-3]) + r"\[\d+\]")
    matches = [n for n in nominal if pattern.fullmatch(n)]
    if not matches:
        indexed = sorted({n.split("[")[0] + "[*]" for n in nominal if "[" in n})
        raise StudyError(
            f"{where}.parameter", unknown_name_message("parameter family", name, indexed)
        )
    return matches


def _uncertain(model: Any, entry: dict, where: str) -> list[UncertainParameter]:
    """The random variables of one ``[[uncertain]]`` entry."""
    nominal = model.nominal_values()
    name = entry["parameter"]
    if name not in nominal:
        # a name the model knows but does not list (a track's geometry, say): its reason
        _keyed(f"{where}.parameter", model.check_uncertain, name)
    targets = _expand(name, nominal, where)
    if entry.get("shared", False) and len(targets) > 1:
        values = {nominal[t] for t in targets}
        if len(values) > 1 and "mean" not in entry and entry["distribution"] != "uniform":
            raise StudyError(
                f"{where}.mean",
                f"the parameters of {name} have different nominal values; give the shared "
                "variable's mean",
            )
        distribution = build_distribution(entry, where, nominal[targets[0]])
        groups = [(name, tuple(targets), distribution)]
    else:
        if "shared" in entry and len(targets) == 1:
            raise StudyError(f"{where}.shared", "applies only to a family 'name[*]'")
        groups = [(t, (t,), build_distribution(entry, where, nominal[t])) for t in targets]
    parameters = []
    for variable, group, distribution in groups:
        parameter = _keyed(where, UncertainParameter, variable, distribution, group)
        _keyed(where, check_uncertain_parameter, model, parameter)
        parameters.append(parameter)
    return parameters


def _correlation(table: dict) -> Correlation | None:
    """The ``[correlation]`` table as a :class:`~uqrail.dependence.Correlation`."""
    if not table:
        return None
    names = table["parameters"]
    if not all(isinstance(n, str) for n in names):
        raise StudyError("correlation.parameters", f"must be names of parameters, got {names!r}")
    rows = table["matrix"]
    for row in rows:
        entries = row if isinstance(row, list) else [row]
        if not isinstance(row, list) or any(
            isinstance(v, bool) or not isinstance(v, int | float) for v in entries
        ):
            raise StudyError(
                "correlation.matrix",
                f"must be a list of rows of numbers, one row per parameter, got {rows!r}",
            )
    kind = table.get("kind", "gaussian")
    keys = ("parameters", "matrix", "kind")
    return keyed_setting("correlation", keys, Correlation, names, rows, kind)


def dependent_methods(registry: PluginRegistry) -> str:
    """The installed methods that take dependent parameters, for messages."""
    names = [
        e.name
        for e in registry.entries("uq_method")
        if getattr(_loaded(registry, e.name), "accepts_dependent_inputs", False)
    ]
    return ", ".join(names) or "none is installed"


def _loaded(registry: PluginRegistry, name: str) -> type | None:
    """The method class ``name``, or ``None`` where it does not import (a broken
    plugin the study does not use must not stop it; it is named when used)."""
    try:
        return registry.get("uq_method", name)
    except PluginLoadError:
        return None


def _standard_normal_names(model: Any) -> list[str]:
    """The model's standard normal parameters (a random field's KL variables)."""
    return [n for n, p in model.parameters().items() if p.standard_normal]


def _check_not_standard_normal(
    model: Any, parameters: list[UncertainParameter], key: str
) -> None:
    """Refuse a KL variable named in ``[[uncertain]]``."""
    germs = set(_standard_normal_names(model))
    for u in parameters:
        given = sorted(set(u.targets) & germs)
        if given:
            raise StudyError(
                key,
                f"{given[0]} is a KL variable of a random field: standard normal by "
                f"construction and uncertain by itself; remove its [[uncertain]] entry "
                f"({u.name})",
            )


def _standard_normal(model: Any, propagates: bool) -> list[UncertainParameter]:
    """The model's standard normal parameters (a random field's KL variables), each an
    uncertain N(0, 1) variable where the method propagates uncertainty (else they stay at
    their nominal 0); :func:`_check_not_standard_normal` refuses them in ``[[uncertain]]``,
    since their law is fixed."""
    if not propagates:
        return []
    import chaospy

    return [UncertainParameter(g, chaospy.Normal(0.0, 1.0)) for g in _standard_normal_names(model)]


def _uncertain_methods(registry: PluginRegistry) -> str:
    """The installed methods that propagate uncertainty, for messages."""
    names = [
        e.name
        for e in registry.entries("uq_method")
        if getattr(_loaded(registry, e.name), "propagates_uncertainty", False)
    ]
    return ", ".join(names) or "none is installed"


_COEFFICIENTS = ("pce_coef", "pce_multi_index")


def _kept_variables(table: dict, contents: Any) -> tuple[tuple[str, ...] | None, tuple[str, ...]]:
    """The variables written: those ``[output] variables`` keeps (``None``: all), less
    those ``keep_coefficients = false`` drops; checked against what the result holds."""
    names = table.get("variables")
    drop = () if table.get("keep_coefficients", True) else _COEFFICIENTS
    if names is None:
        return None, drop
    if not names or not all(isinstance(n, str) for n in names):
        raise StudyError("output.variables", "give a non-empty list of variable names")
    if len(set(names)) != len(names):
        raise StudyError("output.variables", "lists a variable twice")
    if contents.complete:
        unknown = [n for n in names if n not in contents.variables]
        if unknown:
            raise StudyError(
                "output.variables",
                unknown_name_message("result variable", unknown[0], contents.variables),
            )
    if set(names) & set(drop):
        raise StudyError(
            "output.keep_coefficients",
            "is false, but output.variables lists pce_coef or pce_multi_index",
        )
    return tuple(names), drop


def build_study(study: Study, registry: PluginRegistry | None = None) -> BuiltStudy:
    """Look up the plugins of ``study`` and build its problems.

    Parameters
    ----------
    study : Study
        A checked study.
    registry : PluginRegistry, optional
        Where plugins are looked up; the process-wide one by default.

    Raises
    ------
    StudyError
        For anything the plugins reject, naming the key; every check that
        can be made before solving is made here (:mod:`uqrail.study.preflight`):
        finite matrices, the method's settings and sizes, and what each
        post-processor needs from the method and the earlier post-processors.
    """
    registry = registry or get_registry()
    used: dict[str, str] = {}
    model = _model(registry, study, used)
    cls, settings = _plugin(
        registry, "excitation", "excitation", study.table("excitation"), ("name",), used
    )
    excitation = construct(cls, settings, "excitation", ("name",), base=_folder(study))
    _keyed("excitation.name", excitation.check_inputs, model.input_spec())
    cls, settings = _plugin(registry, "uq_method", "method", study.table("method"), ("name",), used)
    method = construct(cls, settings, "method", ("name",), base=_folder(study))
    postprocessors = []
    for i, table in enumerate(study.table("postprocess")):
        where = f"postprocess[{i}]"
        cls, settings = _plugin(registry, "postprocessor", where, table, ("name",), used)
        postprocessors.append(construct(cls, settings, where, ("name",), base=_folder(study)))

    uncertain, levels = [], []
    for i, entry in enumerate(study.table("uncertain")):
        if is_level_name(entry["parameter"]):  # the input PSD's level (uqrail.level)
            levels.append(level_parameter(excitation, entry, f"uncertain[{i}]"))
            if len(levels) > 1:
                raise StudyError(
                    f"uncertain[{i}].parameter", "only one excitation level may be uncertain"
                )
        else:
            given = _uncertain(model, entry, f"uncertain[{i}]")
            _check_not_standard_normal(model, given, f"uncertain[{i}].parameter")
            uncertain.extend(given)
    correlation = _correlation(study.table("correlation"))
    if correlation is not None:
        fields = sorted(set(correlation.parameters) & set(_standard_normal_names(model)))
        if fields:
            raise StudyError(
                "correlation.parameters",
                f"{fields[0]} is a KL variable of a random field: an independent standard "
                "normal variable by construction, whose correlation along the track the "
                "field already gives; remove it from [correlation]",
            )
    uncertain.extend(_standard_normal(model, method.propagates_uncertainty))
    space = _keyed("uncertain", ParameterSpace, tuple(uncertain))
    if correlation is not None:
        space = keyed_setting(
            "correlation", ("parameters",), ParameterSpace, tuple(uncertain), correlation
        )
    if method.propagates_uncertainty and not uncertain:
        besides = " model parameter besides the excitation level" if levels else " parameter"
        raise StudyError(
            "uncertain",
            f"method {method.name!r} needs at least one [[uncertain]]{besides}; "
            "use 'deterministic' for the nominal system",
        )
    n_uncertain = len(uncertain) + len(levels)
    check_uncertain_used(
        method, postprocessors, n_uncertain, lambda: _uncertain_methods(registry)
    )

    frequency = _frequency(study.table("frequency"))
    speeds = _speeds(study.table("operating"))
    if excitation.needs_speed and speeds is None:
        raise StudyError("operating.speed", f"excitation {excitation.name!r} needs a speed, km/h")
    responses = study.table("output").get("responses")
    if responses is not None:
        _keyed("output.responses", model.select_outputs, responses)
        repeated = sorted({r for r in responses if responses.count(r) > 1})
        if repeated:
            raise StudyError(
                "output.responses", f"{repeated[0]!r} is listed twice; list each output once"
            )
    problems = tuple(
        _keyed(
            "operating.speed" if speed is not None else "study",
            Problem,
            model,
            excitation,
            frequency,
            space,
            tuple(responses) if responses is not None else None,
            None if speed is None else speed * KMH,
            levels[0] if levels else None,
        )
        for speed in speeds or (None,)
    )
    # a correlation the method cannot take, before the model is evaluated
    # (the installed methods are listed, and so imported, only for the message)
    if problems[0].parameters.correlation is not None and not method.accepts_dependent_inputs:
        _keyed("correlation", method.check_dependence, problems[0], dependent_methods(registry))
    where = "model" if "model" in study.data else "vehicle"
    for problem, speed in zip(problems, speeds or (None,), strict=True):
        probe_problem(problem, where, speed)
    # the problems differ in speed alone: the method's and post-processors' checks
    # (settings, sizes, what each needs) are those of the first
    check_affine_declaration(problems[0])
    check_method(method, problems[0])
    contents = check_postprocessors(method, postprocessors, problems[0])
    keep, drop = _kept_variables(study.table("output"), contents)
    seed = study.table("study").get("seed")
    if seed is not None and seed < 0:
        raise StudyError("study.seed", f"must be >= 0, got {seed}")
    if seed is None:
        # one fresh seed for every speed, chunk and task of the run, recorded in the result
        seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(1))
    check_study_compute_table(study.table("compute"))  # no remote scheduler from a file
    compute = construct(ComputeSettings, dict(study.table("compute")), "compute", ())
    return BuiltStudy(
        study, problems, speeds, method, tuple(postprocessors), seed, used, compute, keep, drop
    )
