"""Checks made when a study is built, before anything is solved.

Every check that can be made from the settings and the problem is made here,
so that a study that cannot work fails in a second, not after its run: the
model and excitation evaluated at the ends of the grid (finite matrices,
phases floating point can resolve), the UQ method's own checks of its settings
and sizes (:meth:`~uqrail.interfaces.UQMethod.check_problem`) and the chain of
post-processors against what the method and the earlier post-processors will
produce (:meth:`~uqrail.interfaces.PostProcessor.check_plan`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from uqrail import schema
from uqrail.errors import StudyError, UqrailError
from uqrail.interfaces import PostProcessor, UQMethod
from uqrail.interfaces.postprocessor import ResultContents
from uqrail.problem import Problem
from uqrail.study.options import keyed_setting

__all__ = [
    "AFFINE_TOLERANCE",
    "check_affine_declaration",
    "check_method",
    "check_postprocessors",
    "check_uncertain_used",
    "method_contents",
    "probe_problem",
]

#: Largest phase ``ω · lag`` (rad) at the highest frequency: its rounding
#: error, ``2^-52`` of it, is then below a microradian.
MAX_PHASE = 2.0**32


def check_method(method: UQMethod, problem: Problem, where: str = "method") -> None:
    """The method's own checks of its settings against ``problem`` (sizes included).

    Raises
    ------
    StudyError
        Against ``where.setting`` when the message starts with the setting.
    """
    keyed_setting(where, method.setting_names(), method.check_problem, problem)


def method_contents(method: UQMethod, where: str = "method") -> ResultContents:
    """What the result of ``method`` will hold, from its declarations."""
    declared = method.produces()
    hints = {v: f"[{where}] {h}" for v, h in method.optional_variables.items()}
    source = f"method {method.name!r}"
    if declared is None:
        required = method.required_variables()
        return ResultContents(required, complete=False, source=source, hints=hints)
    return ResultContents(frozenset(declared), complete=True, source=source, hints=hints)


def check_postprocessors(
    method: UQMethod,
    postprocessors: Sequence[PostProcessor],
    problem: Problem,
    where: str = "method",
) -> ResultContents:
    """Check each post-processor against what the result will hold when it runs.

    The contents start from the method's :meth:`~uqrail.interfaces.UQMethod.produces`
    and grow by each post-processor's
    :meth:`~uqrail.interfaces.PostProcessor.produces`, in order, so a
    post-processor that needs another's output must come after it.

    Returns
    -------
    ResultContents
        What the final result will hold.

    Raises
    ------
    StudyError
        Against ``postprocess[i]`` (and its setting where the message names one).
    """
    contents = method_contents(method, where)
    if problem.level is not None and contents.has(schema.VAR_PSD_SAMPLES):
        # kept samples under an uncertain level carry their draws of it (uqrail.level)
        contents = ResultContents(
            contents.variables | {schema.VAR_LEVEL_SAMPLES},
            contents.complete,
            contents.source,
            contents.hints,
        )
    origin = dict.fromkeys(contents.variables, contents.source)
    for i, post in enumerate(postprocessors):
        key = f"postprocess[{i}]"
        who = f"post-processor {post.name!r}"
        added = post.produces(contents)
        clash = sorted(set(added or ()) & contents.variables)
        if clash:
            raise StudyError(
                key,
                f"{who} adds {', '.join(clash)}, which {origin[clash[0]]} already gives; "
                "list each post-processor once",
            )
        keyed_setting(key, post.setting_names(), post.check_plan, problem, contents)
        origin.update(dict.fromkeys(added or (), f"{who} ({key})"))
        contents = contents.with_added(added, who)
    return contents


def check_uncertain_used(
    method: UQMethod,
    postprocessors: Sequence[PostProcessor],
    n_uncertain: int,
    uncertain: Callable[[], str],
) -> None:
    """Refuse ``[[uncertain]]`` parameters that nothing would use.

    Parameters
    ----------
    method : UQMethod
        The study's method.
    postprocessors : sequence of PostProcessor
        The study's post-processors.
    n_uncertain : int
        Number of uncertain variables.
    uncertain : callable
        Returns the methods that propagate uncertainty, for the message (called
        only when there is one to give: listing them imports every method).
    """
    if method.propagates_uncertainty or not n_uncertain:
        return
    if any(p.uses_uncertain_parameters() for p in postprocessors):
        return
    raise StudyError(
        "uncertain",
        f"method {method.name!r} ignores uncertainty, so the [[uncertain]] parameters would "
        f"have no effect; remove them, or choose a method that propagates them ({uncertain()})",
    )


#: Largest defect (:meth:`StructuralModel.affine_defects`) of a parameter declared
#: affine: round-off gives about 1e-13, a parameter that enters quadratically 0.05.
AFFINE_TOLERANCE = 1e-7


def check_affine_declaration(problem: Problem, where: str = "uncertain") -> None:
    """Check numerically that the uncertain parameters a model declares affine are.

    Intrusive methods (galerkin-pce) and the fast paths of collocation and
    Monte Carlo trust the model's ``affine_parameters``: a plugin that
    declares a parameter affine while its matrices go as its square would get
    wrong answers with no warning. The second difference of ``D``, ``B``,
    ``C`` and ``E`` along each such parameter, at the nominal values and three
    frequencies of the grid, must vanish relative to the first.

    Raises
    ------
    StudyError
        Naming the parameter, its defect and the model.
    """
    model = problem.model
    declared = set(getattr(model, "affine_parameters", ()))
    names = [t for t in problem.parameters.targets if t in declared]
    if not names:
        return
    grid = problem.frequency.values
    f = np.unique(grid[[0, len(grid) // 2, -1]])
    defects = model.affine_defects(names, f)
    for name, defect in defects.items():
        if not defect <= AFFINE_TOLERANCE:
            raise StudyError(
                where,
                f"model {model.label!r} declares {name} affine, but its matrices are not "
                f"affine in it (second difference {defect:.2g} of the first at ±10 %, "
                f"limit {AFFINE_TOLERANCE:g}); the plugin's affine_parameters is wrong, and "
                "galerkin-pce and the affine fast paths would give wrong results",
            )


def _finite(*arrays: np.ndarray | None, index: int) -> bool:
    return all(a is None or bool(np.all(np.isfinite(a[index]))) for a in arrays)


def _system_arrays(problem: Problem, f: np.ndarray, values: dict | None) -> tuple:
    system = problem.model.system(f, values, problem.outputs)
    return system.stiffness, system.input_matrix, system.output_matrix, system.feedthrough


def _culprit(problem: Problem, f: np.ndarray, where: str) -> tuple[str, str]:
    """The key and message for a system that is not finite at the lowest frequency."""
    model = problem.model
    table = model.parameters()
    nominal = model.nominal_values()
    changed = {k: v for k, v in nominal.items() if v != table[k].nominal}
    for name, value in changed.items():
        try:
            arrays = _system_arrays(problem, f, {name: table[name].nominal})
        except UqrailError:
            continue
        if _finite(*arrays, index=0):
            return (
                f"{where}.parameters.{name}",
                f"{name} = {value:g} {table[name].units} makes the model's matrices overflow "
                f"(not finite at {f[0]:g} Hz); give a {table[name].long_name} in "
                f"{table[name].units} of a realistic size",
            )
    return where, f"the model's matrices are not finite at {f[0]:g} Hz at its nominal values"


def probe_problem(problem: Problem, where: str, speed_kmh: float | None) -> None:
    """Evaluate the nominal system and the excitation at the ends of the grid.

    Refuses values that make non-finite matrices or pseudo excitations (a
    mass of 1e308 kg, a highest frequency of 1e308 Hz) and time lags whose
    phases at the highest frequency floating point cannot resolve (a speed
    of 1e-300 km/h).

    Parameters
    ----------
    problem : Problem
        One problem of the study.
    where : str
        The model's table, ``"model"`` or ``"vehicle"``, for messages.
    speed_kmh : float or None
        The problem's speed as the study gives it, km/h.

    Raises
    ------
    StudyError
        Naming the key at fault.
    """
    values = problem.frequency.values
    f = np.unique([values[0], values[-1]])
    speed_key = "operating.speed"
    if speed_kmh is not None:
        lags = np.abs(problem.excitation.time_lags(problem.model.input_spec(), problem.speed))
        lag = float(np.max(lags, initial=0.0))
        phase = 2.0 * math.pi * f[-1] * lag
        if not phase <= MAX_PHASE:
            raise StudyError(
                speed_key,
                f"at {speed_kmh:g} km/h the excitation's time lags (up to {lag:.3g} s) make "
                f"phases of {phase:.3g} rad at {f[-1]:g} Hz, beyond what floating point "
                "resolves; give the speed in km/h",
            )
    with np.errstate(all="ignore"):
        try:
            arrays = _system_arrays(problem, f, None)
        except UqrailError as exc:
            raise StudyError(where, str(exc)) from None
        if not _finite(*arrays, index=0):
            raise StudyError(*_culprit(problem, f, where))
        if not _finite(*arrays, index=-1):
            raise StudyError(
                "frequency.max",
                f"the model's matrices are not finite at {f[-1]:g} Hz (overflow); "
                "give the highest frequency in Hz",
            )
        key = speed_key if speed_kmh is not None else "excitation"
        try:
            phi = problem.excitation.pseudo_inputs(f, problem.model.input_spec(), problem.speed)
        except UqrailError as exc:
            speed = f" at {speed_kmh:g} km/h" if speed_kmh is not None else ""
            raise StudyError(key, f"{exc}{speed}") from None
        if not np.all(np.isfinite(phi)):
            speed = f" at {speed_kmh:g} km/h" if speed_kmh is not None else ""
            raise StudyError(key, f"the excitation is not finite{speed}")
