"""Uncertain parameters and the parameter space they span."""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uqrail.dependence import Correlation
from uqrail.errors import ValidationError
from uqrail.suggest import unknown_name_message

if TYPE_CHECKING:
    import chaospy

__all__ = ["ParameterSpace", "UncertainParameter", "distribution_key"]

#: Attributes of chaospy's distributions that hold the identities of their
#: random variables (unique per object), their repr or caches: not the law.
_NOT_THE_LAW = frozenset(
    {
        "_dependencies",
        "_exclusion",
        "_indices",
        "_all_dependencies",
        "_repr_args",
        "_mom_cache",
        "_ttr_cache",
    }
)

#: The attributes that define the law of one of chaospy's analytic families:
#: parameters, the standard distribution wrapped, and the order of the axes.
_THE_LAW = frozenset({"_parameters", "_dist", "_permute", "_rotation"})

#: Where chaospy keeps its analytic families (Normal, Beta, Uniform, ...) and
#: the shifted and scaled forms they are built from.
_FAMILIES = ("chaospy.distributions.collection.", "chaospy.distributions.baseclass.")


def distribution_key(distribution: chaospy.Distribution) -> Hashable | None:
    """A key that is equal for two chaospy distributions of the same law, or ``None``.

    chaospy compares distributions by identity, and their ``str`` can hide
    values (a ``GaussianKDE`` prints none of its samples, arrays print eight
    digits). Only chaospy's own analytic families (its
    ``chaospy.distributions.collection``, and the shifted or scaled forms in
    its ``baseclass`` that they wrap) have a key: the class itself, then
    their parameters (numbers as exact bytes; a parameter that is a
    distribution by its own key), the standard distribution they wrap and
    the order of their axes, all fixed when they are built. Anything else (a
    user's subclass, a KDE, an operator, a family holding an attribute not
    known here) has none and is equal only to itself.

    Parameters
    ----------
    distribution : chaospy.Distribution

    Returns
    -------
    hashable or None
    """
    cls = type(distribution)
    if not cls.__module__.startswith(_FAMILIES):
        return None
    state = vars(distribution)
    if not state.keys() <= _THE_LAW | _NOT_THE_LAW:
        return None
    parts: list[object] = [cls]
    for name in sorted(state.keys() & _THE_LAW):
        value = _state_key(state[name])
        if value is None:
            return None
        parts.append((name, value))
    return tuple(parts)


def _state_key(value: object) -> Hashable | None:
    import chaospy

    if isinstance(value, chaospy.Distribution):
        return distribution_key(value)
    if isinstance(value, dict):
        items = []
        for name in sorted(value, key=str):
            sub = _state_key(value[name])
            if sub is None or not isinstance(name, str):
                return None
            items.append((name, sub))
        return ("dict", tuple(items))
    if isinstance(value, list | tuple):
        subs = tuple(_state_key(v) for v in value)
        return None if any(sub is None for sub in subs) else ("seq", subs)
    if isinstance(value, bool | int | float | np.number | np.ndarray):
        array = np.asarray(value)
        if array.dtype.kind not in "biuf":
            return None
        return (array.dtype.str, array.shape, array.tobytes())
    return None


@dataclass(frozen=True, eq=False)
class UncertainParameter:
    """A model parameter with a probability distribution.

    Parameters
    ----------
    name : str
        Name of the random variable; by default also the model parameter it
        sets, e.g. ``"k_t[1]"``.
    distribution : chaospy.Distribution
        Univariate distribution of the parameter's value, SI units.
    targets : tuple of str, optional
        Model parameters that all take this one variable's value (a shared
        variable, e.g. ``("k_t[1]", ..., "k_t[4]")``); ``(name,)`` by default.
    """

    name: str
    distribution: chaospy.Distribution
    targets: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        import chaospy

        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("an uncertain parameter needs a non-empty name")
        object.__setattr__(self, "targets", tuple(self.targets) or (self.name,))
        if len(set(self.targets)) != len(self.targets):
            raise ValidationError(f"uncertain parameter {self.name}: targets repeat")
        if not isinstance(self.distribution, chaospy.Distribution):
            raise ValidationError(
                f"uncertain parameter {self.name}: distribution must be a chaospy "
                f"Distribution, got {type(self.distribution).__name__}"
            )
        if len(self.distribution) != 1:
            raise ValidationError(
                f"uncertain parameter {self.name}: distribution must be univariate"
            )
        mean, std = self.mean, self.std
        if not (math.isfinite(mean) and math.isfinite(std) and std > 0):
            raise ValidationError(
                f"uncertain parameter {self.name}: distribution must have a finite mean "
                f"and a finite, positive standard deviation (got mean {mean}, std {std})"
            )

    @property
    def mean(self) -> float:
        """Mean of the distribution, SI."""
        return _moments(self.distribution)[0]

    @property
    def std(self) -> float:
        """Standard deviation of the distribution, SI."""
        return _moments(self.distribution)[1]

    @property
    def lower(self) -> float:
        """Lower end of the support (chaospy's truncation for unbounded ones)."""
        return float(np.ravel(self.distribution.lower)[0])

    @property
    def bounded_below(self) -> bool:
        """Whether the support has a true lower bound (cdf exactly 0 there)."""
        return float(np.ravel(self.distribution.cdf(self.lower))[0]) == 0.0

    def _law(self) -> Hashable:
        """The distribution's :func:`distribution_key`, or the object itself."""
        key = distribution_key(self.distribution)
        return ("object", id(self.distribution)) if key is None else key

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, UncertainParameter):
            return NotImplemented
        return (self.name, self.targets, self._law()) == (other.name, other.targets, other._law())

    def __hash__(self) -> int:
        return hash((self.name, self.targets, self._law()))


#: Mean and standard deviation per law (:func:`distribution_key`): chaospy computes them
#: symbolically, a good part of a second each, and a random field has dozens of
#: variables of one law.
_MOMENTS: dict[Hashable, tuple[float, float]] = {}


def _moments(distribution: chaospy.Distribution) -> tuple[float, float]:
    """Mean and standard deviation of a distribution, once per law."""
    key = distribution_key(distribution)
    if key is not None and key in _MOMENTS:
        return _MOMENTS[key]
    import chaospy

    moments = (float(chaospy.E(distribution)), float(chaospy.Std(distribution)))
    if key is not None:
        if len(_MOMENTS) > 4096:
            _MOMENTS.clear()
        _MOMENTS[key] = moments
    return moments


@dataclass(frozen=True)
class ParameterSpace:
    """Uncertain parameters, in a fixed order, independent or joined by a copula.

    Sampling and polynomial chaos work on independent random variables, the
    "germs", one per parameter with the parameter's own law (:meth:`joint`).
    Without a ``correlation`` they are the parameters; with one, the
    parameters are the germs' image under the Nataf transform
    (:meth:`physical`, :mod:`uqrail.dependence`): the same marginals, joined
    by a Gaussian copula. :meth:`as_values` applies it, so a method that
    draws or integrates over :meth:`joint` and evaluates the model at
    ``as_values(samples)`` propagates the dependence, and moments of its
    result over the germs are those of the dependent parameters.

    Parameters
    ----------
    parameters : tuple of UncertainParameter
        One entry per random variable; names must be unique.
    correlation : Correlation, optional
        A Gaussian copula between some of the variables (each named once,
        none shared by several model parameters); independent without one.
    """

    parameters: tuple[UncertainParameter, ...] = ()
    correlation: Correlation | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", tuple(self.parameters))
        names = [p.name for p in self.parameters]
        for p in self.parameters:
            if not isinstance(p, UncertainParameter):
                raise ValidationError(f"expected UncertainParameter, got {type(p).__name__}")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValidationError(f"uncertain parameters listed twice: {duplicates}")
        targets = [t for p in self.parameters for t in p.targets]
        duplicates = sorted({t for t in targets if targets.count(t) > 1})
        if duplicates:
            raise ValidationError(f"model parameters made uncertain twice: {duplicates}")
        if self.correlation is not None:
            self._check_correlation(self.correlation)

    def _check_correlation(self, correlation: Correlation) -> None:
        if not isinstance(correlation, Correlation):
            raise ValidationError(
                f"correlation must be a uqrail.dependence.Correlation, got "
                f"{type(correlation).__name__}"
            )
        names = self.names
        shared = {t: p.name for p in self.parameters if len(p.targets) > 1 for t in p.targets}
        for name in correlation.parameters:
            if name in names and len(self[name].targets) > 1:
                raise ValidationError(
                    f"parameters names the shared variable {name!r}, one value for "
                    f"{', '.join(self[name].targets)} (fully correlated); a correlation joins "
                    "variables of one model parameter each: give the family with "
                    "shared = false to correlate its members"
                )
            if name in shared:
                raise ValidationError(
                    f"parameters names {name!r}, which the shared variable {shared[name]!r} "
                    "sets with its other members (fully correlated); give the family with "
                    "shared = false to correlate its members"
                )
            if name not in names:
                raise ValidationError(
                    f"parameters: {unknown_name_message('uncertain parameter', name, names)}"
                )

    def __len__(self) -> int:
        return len(self.parameters)

    def __iter__(self) -> Iterator[UncertainParameter]:
        return iter(self.parameters)

    def __getitem__(self, name: str) -> UncertainParameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names, in order."""
        return tuple(p.name for p in self.parameters)

    @property
    def dimension(self) -> int:
        """Number of random variables."""
        return len(self.parameters)

    def joint(self) -> chaospy.Distribution:
        """The joint distribution of the independent germs, in :attr:`names` order.

        The parameters' own joint law when they are independent; with a
        :attr:`correlation`, that of the variables the Nataf transform maps
        to the parameters (:meth:`physical`; :meth:`distribution` is the
        parameters' law).
        """
        import chaospy

        if not self.parameters:
            raise ValidationError("the parameter space is empty")
        return chaospy.J(*[p.distribution for p in self.parameters])

    @property
    def dependent(self) -> bool:
        """Whether a correlation joins some of the parameters."""
        return self.correlation is not None

    def correlation_matrix(self) -> np.ndarray:
        """The Gaussian copula's correlation over :attr:`names` (identity when independent)."""
        if self.correlation is None:
            return np.eye(self.dimension)
        return self.correlation.full(self.names)

    def physical(self, samples: np.ndarray) -> np.ndarray:
        """Parameter values ``(dimension, n)`` of germ samples ``(dimension, n)``.

        The identity for independent parameters. With a :attr:`correlation`,
        the Nataf transform ``x = F⁻¹(Φ(L Φ⁻¹(F(ξ))))`` (``L`` the Cholesky
        factor of the copula's correlation, in :attr:`names` order): the
        germs' cdf values, clipped away from 0 and 1 like
        :meth:`from_uniform`'s points, mapped by the inverse Rosenblatt
        transform of ``chaospy.Nataf`` (:meth:`distribution`) of the
        correlated parameters. A parameter that is not correlated keeps its
        germ's value exactly, the first of the correlated ones to round-off.
        """
        samples = np.atleast_2d(np.asarray(samples, dtype=float))
        if samples.shape[0] != self.dimension:
            raise ValidationError(
                f"samples must have {self.dimension} rows, got shape {samples.shape}"
            )
        if self.correlation is None:
            return samples
        import chaospy

        # only the correlated rows, in the space's order (the Cholesky order)
        rows = sorted(self.names.index(n) for n in self.correlation.parameters)
        joint = chaospy.J(*[self.parameters[i].distribution for i in rows])
        u = np.asarray(joint.fwd(samples[rows]), dtype=float).reshape(len(rows), -1)
        u = np.clip(u, np.finfo(float).tiny, 1.0 - np.finfo(float).epsneg)
        copula = chaospy.Nataf(joint, self.correlation_matrix()[np.ix_(rows, rows)])
        values = samples.copy()
        values[rows] = np.asarray(copula.inv(u), dtype=float).reshape(len(rows), -1)
        return values

    @property
    def targets(self) -> tuple[str, ...]:
        """Every model parameter set by some variable, in order."""
        return tuple(t for p in self.parameters for t in p.targets)

    def as_values(self, samples: np.ndarray, *, germs: bool = True) -> dict[str, np.ndarray]:
        """Map germ samples of shape ``(dimension, n)`` to model parameter values.

        Parameters
        ----------
        samples : ndarray, shape (dimension, n)
            Samples of :meth:`joint` (:meth:`from_uniform`, a quadrature
            rule, a design); with a :attr:`correlation` they are first mapped
            to the dependent parameters by :meth:`physical`.
        germs : bool
            ``False``: ``samples`` are parameter values already (the output
            of :meth:`physical`), used as they are.

        Returns
        -------
        dict of str to ndarray
            ``{model parameter: (n,)}``; a shared variable sets all its targets.
        """
        if germs:
            values = self.physical(samples)
        else:
            values = np.atleast_2d(np.asarray(samples, dtype=float))
            if values.shape[0] != self.dimension:
                raise ValidationError(
                    f"samples must have {self.dimension} rows, got shape {values.shape}"
                )
        return {t: row for p, row in zip(self.parameters, values, strict=True) for t in p.targets}

    def from_uniform(self, u: np.ndarray) -> np.ndarray:
        """Germ samples ``(dimension, n)`` from points ``u`` of shape ``(n, dimension)``
        in the unit cube, by each variable's inverse cdf (chaospy's ``inv``): the
        parameters themselves when independent, else :meth:`physical` gives them.

        ``u`` is clipped away from 0 and 1, where ``inv`` gives chaospy's
        truncation of an unbounded distribution rather than a sample.
        """
        u = np.clip(np.asarray(u, dtype=float), np.finfo(float).tiny, 1.0 - np.finfo(float).epsneg)
        if u.ndim != 2 or u.shape[1] != self.dimension:
            raise ValidationError(f"points must be (n, {self.dimension}), got {u.shape}")
        values = np.asarray(self.joint().inv(u.T), dtype=float)
        return np.atleast_2d(values).reshape(self.dimension, -1)

    @classmethod
    def of(
        cls, parameters: Sequence[UncertainParameter], correlation: Correlation | None = None
    ) -> ParameterSpace:
        """Build from any sequence of uncertain parameters (and a correlation)."""
        return cls(tuple(parameters), correlation)
