"""The ``sensitivity`` post-processor: differential sensitivity of the response
PSD to the model parameters (Xiang et al. 2016, section 5.1, eq 5.2).

For each parameter ``α_i``, output ``k`` and frequency ``f``:

    ε_i = ∂S_k/∂α_i (raw, PSD unit per parameter unit),
    ε̂_i = (α_i / S_k) ∂S_k/∂α_i (normalised, dimensionless),

at the nominal point. The paper takes a difference with a step of 0.001 times
the mean value; ``method = "forward"`` (the default) does that, ``"central"``
is second-order accurate, and ``"analytic"`` differentiates the pseudo
response exactly for parameters in which the model is affine. With
``x = D⁻¹ B Φ`` and ``ỹ = C x + E Φ`` (one column per load case ``d``),

    ∂ỹ/∂α = C D⁻¹ (∂B/∂α Φ − ∂D/∂α x) + ∂C/∂α x + ∂E/∂α Φ,
    ∂S/∂α = 2 Re Σ_d conj(ỹ_d) ∂ỹ_d/∂α,

the matrix derivatives coming from the model's exact affine decomposition
(:meth:`uqrail.interfaces.StructuralModel.affine_terms`). (A complex step does
not apply: ``S = |ỹ|²`` is not holomorphic in ``α``, and the models take
real parameters.)
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Literal

import numpy as np

from uqrail import pem, schema
from uqrail.coupling import CoupledVehicleTrack
from uqrail.errors import ValidationError
from uqrail.interfaces import PostProcessor
from uqrail.interfaces.postprocessor import ResultContents
from uqrail.interfaces.system import FrequencySystem
from uqrail.problem import Problem
from uqrail.suggest import unknown_name_message
from uqrail_metrics._common import BUDGET, check_names, check_result_grid, labelled

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "Sensitivity",
    "analytic_psd_derivatives",
    "contact_geometry_parameters",
    "difference_psd_derivatives",
]

Method = Literal["forward", "central", "analytic"]


def _psd(system: FrequencySystem, phi: np.ndarray) -> np.ndarray:
    """``(..., n_freq, p)`` PSD of every output."""
    return pem.auto_psd(system.pseudo_response(phi))


def difference_psd_derivatives(
    problem: Problem,
    point: dict[str, float],
    names: list[str],
    steps: np.ndarray,
    central: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """PSD and its derivatives by forward or central differences.

    Parameters
    ----------
    problem : Problem
        Gives the model, excitation, outputs and frequencies.
    point : dict of str to float
        Parameter values (SI) where the derivatives are taken; it must list
        every parameter in ``names`` (the others are at their nominal values).
    names : list of str
        Parameters to differentiate.
    steps : ndarray, shape (len(names),)
        Absolute steps, SI units of each parameter.
    central : bool
        Central (``(S(α+h) − S(α−h)) / 2h``) or forward (``(S(α+h) − S(α)) / h``).

    Returns
    -------
    psd : ndarray, shape (n_freq, p)
        At ``point``.
    derivative : ndarray, shape (len(names), n_freq, p)
        PSD unit per parameter unit.
    """
    phi = problem.pseudo_inputs()
    system = problem.system(dict(point))
    s0 = _psd(system, phi)
    n = len(names)
    nf, p = s0.shape
    per_item = nf * system.n_dof**2
    chunk = max(1, BUDGET // (2 * per_item))
    out = np.empty((n, nf, p))
    for start in range(0, n, chunk):
        part = list(range(start, min(start + chunk, n)))
        signs = (1.0, -1.0) if central else (1.0,)
        batch = len(part) * len(signs)
        values = {key: np.full(batch, float(v)) for key, v in point.items()}
        # the steps actually taken, in floating point: (α ± h) − α
        taken = np.empty((len(signs), len(part)))
        row = 0
        for j, sign in enumerate(signs):
            for k, i in enumerate(part):
                alpha = float(point[names[i]])
                values[names[i]][row] = alpha + sign * steps[i]
                taken[j, k] = abs(values[names[i]][row] - alpha)
                row += 1
        s = _psd(problem.system(values), phi).reshape(len(signs), len(part), nf, p)
        if central:
            out[part] = (s[0] - s[1]) / (taken[0] + taken[1])[:, None, None]
        else:
            out[part] = (s[0] - s0) / taken[0][:, None, None]
    return s0, out


def analytic_psd_derivatives(
    problem: Problem, point: dict[str, float], names: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """PSD and its exact derivatives with respect to affine parameters.

    Parameters and returns as :func:`difference_psd_derivatives` (no steps).

    Raises
    ------
    ValidationError
        For a parameter in which the model is not affine.
    """
    model = problem.model
    f = problem.frequency.values
    _, derivatives = model.affine_terms(f, names, problem.outputs)
    system = problem.system(dict(point))
    phi = problem.pseudo_inputs()
    x = np.linalg.solve(system.stiffness, system.input_matrix @ phi)
    y = system.output_matrix @ x
    if system.feedthrough is not None:
        y = y + system.feedthrough @ phi
    s0 = np.sum(y.real**2 + y.imag**2, axis=-1)
    out = np.empty((len(names), *s0.shape))
    for i, d in enumerate(derivatives):
        rhs = -(d.stiffness @ x)
        if np.any(d.input_matrix):
            rhs = rhs + d.input_matrix @ phi
        dy = system.output_matrix @ np.linalg.solve(system.stiffness, rhs)
        if np.any(d.output_matrix):
            dy = dy + d.output_matrix @ x
        if d.feedthrough is not None and np.any(d.feedthrough):
            dy = dy + d.feedthrough @ phi
        out[i] = 2.0 * np.sum((np.conj(y) * dy).real, axis=-1)
    return s0, out


def contact_geometry_parameters(problem: Problem, step: float = 1e-3) -> list[str]:
    """Parameters the model refuses to vary: on a vehicle-track model, those
    that move the contacts.

    The core keeps the contact geometry (and so the excitation's time lags)
    fixed and refuses values of such parameters (``l_t``, ``l_c`` of
    ``vehicle10``). A parameter is listed when the model's
    ``check_uncertain`` refuses it (where the model has that check) or, on a
    :class:`~uqrail.coupling.CoupledVehicleTrack`, when a change of ``step``
    of its nominal value moves the vehicle's contact positions.
    """
    model = problem.model
    fixed = []
    check = getattr(model, "check_uncertain", None)
    vehicle = model.vehicle if isinstance(model, CoupledVehicleTrack) else None
    if vehicle is not None:
        base = np.asarray(vehicle.contact_positions(vehicle.merged_values({})), dtype=float)
    for name, value in model.nominal_values().items():
        if check is not None:
            try:
                check(name)
            except ValidationError:
                fixed.append(name)
                continue
        if vehicle is not None and name in vehicle.parameters():
            shifted = value * (1.0 + step) if value != 0 else step
            x = np.asarray(vehicle.contact_positions(vehicle.merged_values({name: shifted})))
            if not np.allclose(x, base, rtol=1e-12, atol=0.0):
                fixed.append(name)
    return fixed


def _raw_units(problem: Problem, names: list[str]) -> str:
    """``units`` of ``∂S/∂α``: ``"<PSD unit>/(<parameter unit>)"``, one string
    if all agree, else one per parameter if the outputs share a PSD unit, else
    one per (parameter, output) pair, parameter-major; joined by ``"; "``."""
    table = problem.model.parameters()
    psd = [schema.psd_units(s.units) for s in problem.output_specs]

    def ratio(a: str, b: str) -> str:
        return a if b in ("", "1") else f"{a}/({b})"

    pairs = [ratio(u, table[n].units) for n in names for u in psd]
    if len(set(pairs)) == 1:
        return pairs[0]
    if len(set(psd)) == 1:
        return "; ".join(ratio(psd[0], table[n].units) for n in names)
    return "; ".join(pairs)


class Sensitivity(PostProcessor):
    """Differential sensitivity of the PSD to each parameter (eq 5.2).

    Parameters
    ----------
    parameters : list of str, optional
        Parameters to differentiate; by default every parameter of the model
        except, on a vehicle-track model, those that move the contacts
        (:func:`contact_geometry_parameters`), which the core keeps fixed.
    method : {"forward", "central", "analytic"}
        Forward difference (the paper's), central difference, or the exact
        derivative of the pseudo response (affine parameters only).
    step : float
        Relative step of the differences: ``h = step · |α|`` (``step`` in SI
        where ``α = 0``); 0.001 as in the paper.
    at : {"nominal", "mean"}
        The point: the model's nominal values, or the means of the problem's
        uncertain parameters (others nominal; a shared variable's mean for
        each of its targets; an uncertain excitation level at its mean, which
        scales ``sensitivity_raw`` and leaves ``sensitivity`` as it is).

    Notes
    -----
    Adds ``sensitivity`` ``(α/S) ∂S/∂α`` (dimensionless; 0 where ``S = 0``)
    and ``sensitivity_raw`` ``∂S/∂α``, both ``(parameter, output,
    frequency)``. The units of the raw sensitivity are ``"<PSD unit>/(<parameter
    unit>)"``: one string where all agree, else one per parameter (outputs of
    one unit) or per (parameter, output) pair, parameter-major, joined by
    ``"; "``. Its ``parameter`` coordinate must agree with
    one already in the result (the uncertain parameters of a PCE or Monte
    Carlo result): list ``parameters`` explicitly there.
    """

    name = "sensitivity"
    description = "Differential sensitivity (alpha/S) dS/dalpha of the PSD to each parameter"

    def __init__(
        self,
        parameters: list[str] | None = None,
        method: Method = "forward",
        step: float = 1e-3,
        at: Literal["nominal", "mean"] = "nominal",
    ) -> None:
        self.parameters = parameters
        self.method = method
        self.step = step
        self.at = at
        check_names("parameters", parameters)
        if method not in ("forward", "central", "analytic"):
            raise ValidationError(
                f"method must be 'forward', 'central' or 'analytic', got {method!r}"
            )
        if isinstance(step, bool) or not isinstance(step, int | float) or not 0 < step < 1:
            raise ValidationError(f"step must be a number in (0, 1), got {step!r}")
        if at not in ("nominal", "mean"):
            raise ValidationError(f"at must be 'nominal' or 'mean', got {at!r}")

    def produces(self, contents: ResultContents) -> frozenset[str]:
        """``sensitivity`` and ``sensitivity_raw``."""
        return frozenset({schema.VAR_SENSITIVITY, schema.VAR_SENSITIVITY_RAW})

    def uses_uncertain_parameters(self) -> bool:
        """With ``at = "mean"`` the point is the uncertain parameters' means."""
        return self.at == "mean"

    def check_plan(self, problem: Problem, contents: ResultContents) -> None:
        """The parameters against the model, and against the ``parameter``
        coordinate the result will have (an uncertain result's variables over
        its uncertain parameters)."""
        super().check_plan(problem, contents)
        names = self.names(problem)
        if schema.DIM_PARAMETER in contents.dimensions:
            self._check_coordinate(list(problem.parameters.names), names)

    @staticmethod
    def _check_coordinate(existing: list[str], names: list[str]) -> None:
        if existing != names:
            raise ValidationError(
                f"post-processor 'sensitivity': the result already has the parameter "
                f"coordinate {existing}; set parameters = {existing} to add sensitivities "
                "to it, or apply the sensitivity to a deterministic result"
            )

    def point(self, problem: Problem) -> dict[str, float]:
        """Parameter values where the derivatives are taken (SI)."""
        point = problem.model.nominal_values()
        if self.at == "mean":
            # a shared variable sets every one of its target parameters
            point.update({t: p.mean for p in problem.parameters for t in p.targets})
        return point

    def level_factor(self, problem: Problem) -> float:
        """The input PSD's factor at the point: 1 at the nominal point; with an
        uncertain excitation level and ``at = "mean"``, ``E[X] / X_nom`` (the PSD is
        proportional to the level, so this is the PSD at the level's mean)."""
        if self.at != "mean" or problem.level is None:
            return 1.0
        from uqrail.level import level_factor_moments

        return float(level_factor_moments(problem)[0])

    def names(self, problem: Problem) -> list[str]:
        """The parameters differentiated (by default all but the contact geometry)."""
        table = problem.model.parameters()
        fixed = contact_geometry_parameters(problem)
        if self.parameters is None:
            return [name for name in table if name not in fixed]
        for name in self.parameters:
            if name not in table:
                raise ValidationError(
                    "post-processor 'sensitivity': "
                    + unknown_name_message("model parameter", name, table)
                )
            if name in fixed:
                raise ValidationError(
                    f"post-processor 'sensitivity': parameter {name} moves the contacts, whose "
                    "geometry (and so the excitation's time lags) the coupled model keeps fixed"
                )
        return list(self.parameters)

    def derivatives(self, problem: Problem) -> tuple[list[str], np.ndarray, np.ndarray]:
        """Names, PSD ``(n_freq, p)`` and raw derivatives ``(n, n_freq, p)``."""
        names = self.names(problem)
        point = self.point(problem)
        if self.method == "analytic":
            s0, ds = analytic_psd_derivatives(problem, point, names)
        else:
            alpha = np.array([point[n] for n in names])
            steps = np.where(alpha != 0, self.step * np.abs(alpha), self.step)
            s0, ds = difference_psd_derivatives(
                problem, point, names, steps, central=self.method == "central"
            )
        return names, s0, ds

    def _apply(self, result: xr.Dataset, problem: Problem) -> xr.Dataset:
        import xarray as xr

        check_result_grid(result, problem, "post-processor 'sensitivity'")
        names = self.names(problem)
        if schema.DIM_PARAMETER in result.coords:
            existing = [str(v) for v in np.atleast_1d(result[schema.DIM_PARAMETER].values)]
            self._check_coordinate(existing, names)
        names, s0, ds = self.derivatives(problem)
        point = self.point(problem)
        alpha = np.array([point[n] for n in names])
        level = self.level_factor(problem)
        s0 = level * s0.T  # (p, nf)
        raw = level * ds.transpose(0, 2, 1)  # (n, p, nf)
        normalised = np.zeros_like(raw)
        np.divide(alpha[:, None, None] * raw, s0[None], out=normalised, where=s0[None] > 0)
        raw_units = _raw_units(problem, names)
        coords = {
            schema.DIM_PARAMETER: names,
            schema.DIM_OUTPUT: list(problem.outputs),
            schema.DIM_FREQUENCY: problem.frequency.values,
        }
        attrs = {
            "method": self.method,
            "relative_step": float(self.step) if self.method != "analytic" else "none",
            "parameter_values": json.dumps(dict(zip(names, alpha.tolist(), strict=True))),
            "point": self.at,
            "excitation_level_factor": level,
            "fixed_contact_geometry": json.dumps(contact_geometry_parameters(problem)),
        }
        if problem.parameters.correlation is not None:
            attrs["dependent_inputs"] = (
                "partial derivatives, the other parameters held fixed: the correlation of the "
                "uncertain parameters does not enter them"
            )
        return xr.Dataset(
            {
                schema.VAR_SENSITIVITY: labelled(
                    schema.VAR_SENSITIVITY, normalised, coords, **attrs
                ),
                schema.VAR_SENSITIVITY_RAW: labelled(
                    schema.VAR_SENSITIVITY_RAW,
                    raw,
                    coords,
                    units=raw_units,
                    psd_convention=schema.PSD_CONVENTION,
                    **attrs,
                ),
            }
        )
