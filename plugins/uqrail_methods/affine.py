"""Fast pseudo responses of a system affine in its uncertain parameters.

For parameters in a model's ``affine_parameters``,
:meth:`~uqrail.interfaces.StructuralModel.affine_terms` gives

    X(α) = X0 + Σ_i δ_i X_i,    δ = α − ᾱ,   X ∈ {D, B, C, E},

at every frequency. :class:`AffineSolver` evaluates the pseudo outputs
``y(α) = C(α) D(α)⁻¹ B(α) Φ + E(α) Φ`` for many parameter values from these
terms alone, without re-assembling the model:

* **Low rank.** Each ``D_i`` is factored once per frequency by an SVD,
  ``D_i = Σ_r u_r v_rᵀ`` (a spring or damper is rank one, a mass a diagonal of
  rank ≤ its DOFs); singular values below :data:`RANK_RTOL` of the largest are
  dropped (they are the round-off of the difference quotients of
  ``affine_terms``). With the total rank ``R`` below the number of DOFs, the
  reduced matrix

      Z0 = [v; C0; C_i] D0⁻¹ [u, B0 Φ, B_i Φ]       (one factorisation of D0 per frequency)

  is updated by one Sherman–Morrison step per rank-one term,
  ``Z ← Z − s Z[:, r] Z[r, :] / (1 + s Z[r, r])`` with ``s = δ`` of its
  parameter (the Woodbury identity applied one rank at a time), which leaves
  ``C D(α)⁻¹ B Φ``: a few multiply-adds on arrays of shape
  ``(rows, columns, sample, frequency)`` instead of one ``n × n`` solve per
  sample and frequency. On a tensor grid (:meth:`AffineSolver.tensor_outputs`)
  the updates of each parameter are shared by every grid node with the same
  leading coordinates, so the work per node shrinks further.
* **Guard.** A step whose denominator ``1 + s Z[r, r]`` loses more than
  :data:`GUARD` of its size to cancellation (an ill-conditioned intermediate
  system) is redone for that sample and frequency by a dense solve.
* **Dense.** Otherwise (``R ≥ n``, or :meth:`AffineSolver.outputs` with
  ``method="dense"``) ``D(α) = D0 + Σ δ_i D_i`` is formed by one contraction
  per batch and solved by one batched LAPACK call for the single load vector
  ``B Φ``.

Batches are cut to :data:`CHAIN_BUDGET` complex numbers (updates) or
:data:`PAIR_BUDGET` (sample, frequency) pairs (dense solves), so memory stays
bounded whatever the number of samples.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

from uqrail.interfaces import FrequencySystem
from uqrail.problem import Problem

__all__ = ["CHAIN_BUDGET", "GUARD", "PAIR_BUDGET", "RANK_RTOL", "AffineSolver"]

#: Singular values of ``∂D/∂α_i`` below this fraction of the largest (at the
#: same frequency) are dropped from its low-rank factors.
RANK_RTOL = 1e-9
#: A Sherman–Morrison step with ``|1 + s z| < GUARD (1 + |s z|)`` is redone densely.
GUARD = 1e-6
#: (sample, frequency) pairs per batched dense solve.
PAIR_BUDGET = 1 << 13
#: Complex numbers in the reduced matrices of one batch of Sherman–Morrison
#: updates (about 4 MiB: the batch stays in cache).
CHAIN_BUDGET = 1 << 18
#: Systems of at most this many DOFs form ``D0⁻¹`` to reduce (one batched
#: inverse costs about one batched solve there); larger ones solve.
SMALL_DOF = 32
#: Complex numbers held at once by the tensor-grid update (about 2 MiB): the
#: node responses of a block of frequencies and their projection stay in
#: cache (k_t, 81 nodes: 5.5 ms against 10.4 ms with all 400 frequencies in
#: one 16 MiB block).
TENSOR_BUDGET = 1 << 17


def _nonzero(terms: Sequence[tuple[int, np.ndarray | None]]) -> list[tuple[int, np.ndarray]]:
    return [(i, np.asarray(x)) for i, x in terms if x is not None and _any_nonzero(x)]


def _any_nonzero(x: np.ndarray) -> bool:
    """``np.any(x != 0)``, reading a broadcast (zero-stride) axis once."""
    x = np.asarray(x)
    unique = x[tuple(slice(0, 1) if st == 0 else slice(None) for st in x.strides)]
    return bool(np.any(unique != 0))


def _times_pseudo_input(matrix: np.ndarray | None, phi: np.ndarray) -> np.ndarray | None:
    """``matrix @ Φ``, and ``None`` for a missing or all-zero matrix (the derivatives
    of ``B`` and ``E`` are usually zero views broadcast over the frequencies)."""
    if matrix is None or not _any_nonzero(matrix):
        return None
    return matrix @ phi


def low_rank_factors(d: np.ndarray, rtol: float = RANK_RTOL) -> tuple[np.ndarray, np.ndarray]:
    """``u (nf, n, r)`` and ``v (nf, r, n)`` with ``d ≈ u v`` at every frequency.

    ``r`` is the largest number of singular values above ``rtol`` times the
    largest one, over the frequencies. Only the rows and columns where ``d``
    has a nonzero entry at some frequency are decomposed (a spring touches a
    few DOFs), the factors are zero elsewhere. Where ``d`` is one matrix times
    a number per frequency (a stiffness, damping or mass derivative: ``∂K``,
    ``iω ∂C``, ``−ω² ∂M``), that matrix is decomposed once and the factors
    scaled, instead of one SVD per frequency; where ``d`` is one matrix
    broadcast over the frequencies (zero stride), the factors are too
    (read-only broadcast views).
    """
    nf, n, _ = d.shape
    if nf > 1 and d.strides[0] == 0:
        # one matrix broadcast over the frequencies: decompose it once
        u, v = low_rank_factors(d[:1], rtol)
        return np.broadcast_to(u, (nf, *u.shape[1:])), np.broadcast_to(v, (nf, *v.shape[1:]))
    nonzero = d != 0
    rows = np.nonzero(nonzero.any(axis=(0, 2)))[0]
    cols = np.nonzero(nonzero.any(axis=(0, 1)))[0]
    if rows.size == 0:
        return np.zeros((nf, n, 0), dtype=d.dtype), np.zeros((nf, 0, n), dtype=d.dtype)
    block = d[:, rows][:, :, cols]
    pattern = _pattern_scale(block)
    scale = None
    if pattern is not None:
        # one matrix times a number per frequency (∂K, iω ∂C or −ω² ∂M of one
        # parameter): one SVD of that matrix, scaled
        scale, ref = pattern
        u, s, vh = np.linalg.svd(block[ref])
    else:
        u, s, vh = np.linalg.svd(block)
    top = s[..., :1]
    keep = s > rtol * np.where(top > 0, top, np.inf)
    r = int(keep.sum(axis=-1).max())
    left = np.zeros((nf, n, r), dtype=complex)
    right = np.zeros((nf, r, n), dtype=complex)
    if scale is not None:
        left[:, rows] = scale[:, None, None] * (u[:, :r] * s[:r])[None]
        right[:, :, cols] = vh[None, :r, :]
    else:
        left[:, rows] = u[:, :, :r] * s[:, None, :r]
        right[:, :, cols] = vh[:, :r, :]
    return left, right


def _pattern_scale(block: np.ndarray) -> tuple[np.ndarray, int] | None:
    """``(c, f0)`` with ``block[f] = c_f block[f0]`` at every frequency ``f`` (to
    1e-13 of the largest entry at ``f``), ``f0`` the frequency of the largest
    entry; ``None`` where no such ``c`` exists. One frequency (a derivative
    broadcast over them) is its own pattern, ``c = 1``."""
    if block.shape[0] == 1:
        return np.ones(1), 0
    flat = block.reshape(block.shape[0], -1)
    size = np.abs(flat).max(axis=1)
    ref = int(np.argmax(size))
    if size[ref] == 0:
        return None
    j = int(np.argmax(np.abs(flat[ref])))
    scale = flat[:, j] / flat[ref, j]
    misfit = np.abs(flat - scale[:, None] * flat[ref][None, :]).max(axis=1)
    if np.all(misfit <= 1e-13 * np.maximum(size, 1e-300)):
        return scale, ref
    return None


class AffineSolver:
    """Pseudo outputs ``(…, n_freq, p, q)`` of an affine system at parameter shifts.

    Parameters
    ----------
    base : FrequencySystem
        The system at the nominal values, ``(n_freq, …)``.
    derivatives : list of FrequencySystem
        ``∂/∂α_i`` of every matrix (:meth:`StructuralModel.affine_terms`).
    pseudo_input : ndarray, shape (n_freq, m, q)
        Pseudo excitation ``Φ``.
    nominal : ndarray, shape (n_par,)
        ``ᾱ``, about which shifts are taken (SI).
    low_rank : bool
        Use the Sherman–Morrison path when the total rank is below ``n``.
    """

    def __init__(
        self,
        base: FrequencySystem,
        derivatives: Sequence[FrequencySystem],
        pseudo_input: np.ndarray,
        nominal: np.ndarray,
        low_rank: bool = True,
    ) -> None:
        phi = np.asarray(pseudo_input)
        self.nominal = np.asarray(nominal, dtype=float)
        self.n_par = len(derivatives)
        self.d0 = np.asarray(base.stiffness, dtype=complex)
        nf, n = self.d0.shape[0], self.d0.shape[-1]
        self.n_freq, self.n_dof = nf, n
        self.loads0 = np.asarray(base.input_matrix @ phi, dtype=complex)  # (nf, n, q)
        self.c0 = np.asarray(
            np.broadcast_to(base.output_matrix, (nf, *base.output_matrix.shape[-2:]))
        )
        self.p, self.q = self.c0.shape[1], phi.shape[2]
        self.e0 = (
            np.zeros((nf, self.p, self.q), dtype=complex)
            if base.feedthrough is None
            else np.asarray(base.feedthrough @ phi, dtype=complex)
        )
        self.dd = _nonzero([(i, x.stiffness) for i, x in enumerate(derivatives)])
        self.dl = _nonzero(
            [(i, _times_pseudo_input(x.input_matrix, phi)) for i, x in enumerate(derivatives)]
        )
        self.dc = _nonzero([(i, x.output_matrix) for i, x in enumerate(derivatives)])
        self.de = _nonzero(
            [(i, _times_pseudo_input(x.feedthrough, phi)) for i, x in enumerate(derivatives)]
        )
        self.dd = [(i, np.broadcast_to(x, self.d0.shape)) for i, x in self.dd]
        # low-rank factors of every ∂D/∂α_i, one rank-one term per column
        us, vs, group = [], [], []
        for i, x in self.dd:
            u, v = low_rank_factors(x)
            us.append(u)
            vs.append(v)
            group += [i] * u.shape[-1]
        self.rank = len(group)
        self.group = np.array(group, dtype=np.int64)
        self.rank_of = (
            np.bincount(self.group, minlength=self.n_par)
            if group
            else np.zeros(self.n_par, dtype=np.int64)
        )
        self.low_rank = bool(low_rank and self.rank < n)
        self.u = np.concatenate(us, axis=2) if us else np.zeros((nf, n, 0), dtype=complex)
        self.v = np.concatenate(vs, axis=1) if vs else np.zeros((nf, 0, n), dtype=complex)
        self._inverse0: np.ndarray | None = None
        self._tensor_setup: tuple[list[int], dict[int, np.ndarray], np.ndarray] | None = None
        self._feedthrough_nonzero: bool | None = None
        #: ``D0⁻¹ U (n_freq, n, rank)`` on the low-rank path, ``None`` otherwise
        self.inverse_u: np.ndarray | None = None
        if self.low_rank:
            rows = np.concatenate([self.v, self.c0, *[c for _, c in self.dc]], axis=1)
            cols = np.concatenate([self.u, self.loads0, *[b for _, b in self.dl]], axis=2)
            if n <= SMALL_DOF:
                # a batched inverse costs what a batched solve does for so few DOFs
                # (LAPACK's per-matrix overhead dominates) and serves the
                # conditioning checks as well
                solved = self.inverse0 @ cols
            else:
                solved = np.linalg.solve(self.d0, cols)
            self.inverse_u = np.ascontiguousarray(solved[:, :, : self.rank])
            z0 = rows @ solved  # (nf, rows, cols)
            self.z0 = np.ascontiguousarray(z0.transpose(1, 2, 0))  # (rows, cols, nf)

    @property
    def inverse0(self) -> np.ndarray | None:
        """``D0⁻¹ (n_freq, n, n)`` on the low-rank path (read-only, formed on first
        use: the conditioning checks of the methods read it), ``None`` otherwise.

        Raises
        ------
        numpy.linalg.LinAlgError
            Where ``D0`` is singular at some frequency.
        """
        if not self.low_rank:
            return None
        if self._inverse0 is None:
            inverse = np.linalg.inv(self.d0)
            inverse.setflags(write=False)
            self._inverse0 = inverse
        return self._inverse0

    # -- construction from a problem ---------------------------------------------
    @classmethod
    def from_problem(cls, problem: Problem, low_rank: bool = True) -> AffineSolver | None:
        """The solver of ``problem``, or ``None`` where it does not apply.

        It applies when every model parameter set by an uncertain variable is
        one of the model's ``affine_parameters`` and the targets of a shared
        variable have one nominal value (the variable's ``ᾱ``). The terms come
        from :meth:`uqrail.problem.Problem.affine_terms`.
        """
        nominal = cls.variable_nominals(problem)
        if nominal is None:
            return None
        base, derivatives = problem.affine_terms()
        return cls(base, derivatives, problem.pseudo_inputs(), nominal, low_rank=low_rank)

    @staticmethod
    def variable_nominals(problem: Problem) -> np.ndarray | None:
        """``ᾱ`` per random variable, or ``None`` when the affine path does not apply."""
        model = problem.model
        table = model.nominal_values()
        affine = model.affine_parameters
        out = []
        for par in problem.parameters:
            if any(t not in affine for t in par.targets):
                return None
            values = {table[t] for t in par.targets}
            if len(values) != 1:
                return None
            out.append(values.pop())
        return np.array(out, dtype=float) if out else None

    # -- samples -----------------------------------------------------------------
    def outputs(
        self,
        shift: np.ndarray,
        method: Literal["auto", "dense"] = "auto",
    ) -> np.ndarray:
        """Pseudo outputs at ``α = ᾱ + shift``.

        Parameters
        ----------
        shift : ndarray, shape (c, n_par)
            Parameter shifts from the nominal values, SI.
        method : {"auto", "dense"}
            ``"auto"``: Sherman–Morrison updates when the system is of low
            rank, dense solves otherwise; ``"dense"``: dense solves.

        Returns
        -------
        ndarray, shape (c, n_freq, p, q)
        """
        shift = np.asarray(shift, dtype=float).reshape(-1, self.n_par)
        c, nf = shift.shape[0], self.n_freq
        out = np.empty((c, nf, self.p, self.q), dtype=complex)
        per = max(1, PAIR_BUDGET // nf)
        if method == "dense" or not self.low_rank:
            for start in range(0, c, per):
                sl = slice(start, min(start + per, c))
                k = sl.stop - sl.start
                samples = np.repeat(np.arange(sl.start, sl.stop), nf)
                freqs = np.tile(np.arange(nf), k)
                y = self._dense_pairs(shift[samples], freqs)
                out[sl] = y.reshape(k, nf, self.p, self.q)
            return out
        rows, cols = self.z0.shape[:2]
        per = max(1, CHAIN_BUDGET // (rows * cols * nf))
        for start in range(0, c, per):
            sl = slice(start, min(start + per, c))
            out[sl] = self._chain_samples(shift[sl])
        return out

    def _chain_samples(self, shift: np.ndarray) -> np.ndarray:
        """Sherman–Morrison updates for a batch of samples, ``(c, nf, p, q)``."""
        c = shift.shape[0]
        z = self.z0[:, :, None, :]  # (rows, cols, 1, nf)
        bad = np.zeros((c, self.n_freq), dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for r in range(self.rank):
                s = shift[:, self.group[r], None]  # (c, 1)
                z, bad = _rank_one_step(z, s, bad)
        weights_r = [shift[:, i, None] for i, _ in self.dc]
        weights_c = [shift[:, i, None] for i, _ in self.dl]
        y = self._combine(z, weights_r, weights_c)  # (p, q, c, nf)
        y = y.transpose(2, 3, 0, 1) + self._feedthrough(shift[:, None, :])  # (c, nf, p, q)
        if bad.any():
            rows, freqs = np.nonzero(bad)
            y[rows, freqs] = self._dense_pairs(shift[rows], freqs)
        return y

    def _combine(self, z: np.ndarray, weights_r: list, weights_c: list) -> np.ndarray:
        """``Σ_ab w_a w_b Z[a-block, b-block]`` over the C- and B-blocks, ``(p, q, …)``."""
        p, q = self.p, self.q
        if not weights_r and not weights_c:
            return z
        rows = [1.0, *weights_r]
        cols = [1.0, *weights_c]
        out = 0.0
        for a, wa in enumerate(rows):
            for b, wb in enumerate(cols):
                block = z[a * p : (a + 1) * p, b * q : (b + 1) * q]
                w = wa * wb
                out = out + (block if isinstance(w, float) else block * w)
        return out

    def _feedthrough(self, shift: np.ndarray) -> np.ndarray:
        """``E(α) Φ`` for shifts broadcastable to ``(…, nf, n_par)``, ``(…, nf, p, q)``."""
        e = self.e0
        for i, x in self.de:
            e = e + shift[..., i, None, None] * x
        return e

    def _dense_pairs(self, shift: np.ndarray, freqs: np.ndarray) -> np.ndarray:
        """Dense solves at (shift row, frequency) pairs: ``(k, p, q)``."""
        out = np.empty((shift.shape[0], self.p, self.q), dtype=complex)
        for start in range(0, shift.shape[0], PAIR_BUDGET):
            sl = slice(start, start + PAIR_BUDGET)
            s, f = shift[sl], freqs[sl]
            d = self.d0[f]
            for i, x in self.dd:
                d = d + s[:, i, None, None] * x[f]
            load = self.loads0[f]
            for i, x in self.dl:
                load = load + s[:, i, None, None] * x[f]
            cm = self.c0[f]
            for i, x in self.dc:
                cm = cm + s[:, i, None, None] * x[f]
            y = cm @ np.linalg.solve(d, load)
            e = self.e0[f]
            for i, x in self.de:
                e = e + s[:, i, None, None] * x[f]
            out[sl] = y + e
        return out

    # -- tensor grids ------------------------------------------------------------
    def tensor_outputs(self, node_shifts: Sequence[np.ndarray], freq: slice) -> np.ndarray:
        """Pseudo outputs on the tensor grid of per-parameter shifts.

        Parameters
        ----------
        node_shifts : sequence of ndarray
            ``n_par`` arrays of shifts, parameter ``i``'s of length ``m_i``.
        freq : slice
            Frequencies to solve.

        Returns
        -------
        ndarray, shape (m_1, …, m_n, nf_sel, p, q)
            A view of :meth:`tensor_outputs_grid`'s array.
        """
        y = self.tensor_outputs_grid(node_shifts, freq)
        position = {i: 2 + a for a, i in enumerate(self.tensor_axes)}
        return y.transpose(*(position[i] for i in range(self.n_par)), y.ndim - 1, 0, 1)

    @property
    def tensor_axes(self) -> tuple[int, ...]:
        """The parameter of each node axis of :meth:`tensor_outputs_grid`: the one
        processed last first on the low-rank path, in parameter order otherwise."""
        if not self.low_rank:
            return tuple(range(self.n_par))
        return tuple(reversed(self._tensor_order()[0]))

    def tensor_outputs_grid(self, node_shifts: Sequence[np.ndarray], freq: slice) -> np.ndarray:
        """:meth:`tensor_outputs` in the layout the updates leave them: C-contiguous
        ``(p, q, *nodes, nf_sel)``, the node axes those of :attr:`tensor_axes`.

        Returns
        -------
        ndarray, shape (p, q, m_(a_0), …, m_(a_n-1), nf_sel)
            ``a = tensor_axes``.
        """
        shifts = [np.asarray(x, dtype=float).ravel() for x in node_shifts]
        sizes = tuple(x.size for x in shifts)
        nfs = len(range(*freq.indices(self.n_freq)))
        if not self.low_rank:
            grid = np.stack(
                [g.ravel() for g in np.meshgrid(*shifts, indexing="ij")], axis=1
            ).reshape(-1, self.n_par)
            sub = _FrequencySubset(self, freq)
            y = sub.outputs(grid).reshape(*sizes, nfs, self.p, self.q)
            y = y.transpose(self.n_par + 1, self.n_par + 2, *range(self.n_par), self.n_par)
            return np.ascontiguousarray(y)
        order, columns, z0 = self._tensor_order()
        z = z0[:, :, freq]  # (rows, cols, nfs), a view: the steps write new arrays
        bad = np.zeros((nfs,), dtype=bool)
        # each new node axis goes in front of the others, so that the broadcasting
        # of every update runs over long contiguous inner loops
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for i in order:
                s = shifts[i].reshape(shifts[i].size, *([1] * (bad.ndim)))
                z = z[:, :, None]
                bad = bad[None]
                if columns[i].size == 0:
                    z = np.broadcast_to(z, (*z.shape[:2], s.shape[0], *z.shape[3:]))
                    bad = np.broadcast_to(bad, (s.shape[0], *bad.shape[1:]))
                for _ in columns[i]:
                    z, bad = _rank_one_step(z, s, bad)
        axes = self.tensor_axes  # the node axes, the last processed first
        bad = np.broadcast_to(bad, z.shape[2:])  # axes where every guard test was skipped

        def along(i: int, values: np.ndarray) -> np.ndarray:
            """``values`` of parameter ``i`` along its node axis, ``(*nodes, 1)``."""
            shape = [1] * (self.n_par + 1)
            shape[axes.index(i)] = sizes[i]
            return values.reshape(shape)

        y = self._combine(
            z,
            [along(i, shifts[i]) for i, _ in self.dc],
            [along(i, shifts[i]) for i, _ in self.dl],
        )  # (p, q, *nodes, nfs)
        if self._has_feedthrough:
            e = np.moveaxis(self.e0[freq], 0, -1)  # (p, q, nfs)
            unit = (self.p, self.q, *([1] * self.n_par), nfs)  # no node axis yet
            e = e.reshape(unit)
            for i, x in self.de:
                change = np.moveaxis(x[freq], 0, -1).reshape(unit)
                e = e + along(i, shifts[i]) * change
            y = y + e
        y = np.ascontiguousarray(y)
        if not y.flags.writeable:  # a broadcast view (no update changed it): own copy
            y = y.copy()
        if bad.any():
            where = np.nonzero(bad)
            node_shift = np.empty((where[0].size, self.n_par))
            for a, i in enumerate(axes):
                node_shift[:, i] = shifts[i][where[a]]
            freqs = np.arange(self.n_freq)[freq][where[-1]]
            y[(slice(None), slice(None), *where)] = np.moveaxis(
                self._dense_pairs(node_shift, freqs), 0, -1
            )
        return y

    def _tensor_order(self) -> tuple[list[int], dict[int, np.ndarray], np.ndarray]:
        """The processing order of the variables, their rank-one columns, and ``z0``
        with its rank-one rows and columns in that order (formed once per solver)."""
        if self._tensor_setup is None:
            # process parameters of high rank first: the reduced matrix shrinks
            # before it branches; each step eliminates the leading rank-one row
            # and column of z, so the rank-one terms go in processing order (z0
            # has them in parameter order)
            order = sorted(range(self.n_par), key=lambda i: -int(self.rank_of[i]))
            columns = {i: np.nonzero(self.group == i)[0] for i in range(self.n_par)}
            lead = np.concatenate([columns[i] for i in order]).astype(np.int64)
            rows, cols = self.z0.shape[:2]
            take_rows = np.concatenate([lead, np.arange(self.rank, rows)])
            take_cols = np.concatenate([lead, np.arange(self.rank, cols)])
            z0 = self.z0[take_rows][:, take_cols]
            z0.setflags(write=False)
            self._tensor_setup = (order, columns, z0)
        return self._tensor_setup

    @property
    def _has_feedthrough(self) -> bool:
        """Whether ``E`` or one of its derivatives is nonzero."""
        if self._feedthrough_nonzero is None:
            self._feedthrough_nonzero = bool(self.de) or _any_nonzero(self.e0)
        return self._feedthrough_nonzero

    def tensor_chunk(self, sizes: Sequence[int]) -> int:
        """Frequencies per :meth:`tensor_outputs` call within :data:`TENSOR_BUDGET`."""
        if not self.low_rank:
            return max(1, PAIR_BUDGET // max(1, math.prod(sizes)))
        rows, cols = self.z0.shape[:2]
        order = sorted(range(self.n_par), key=lambda i: -int(self.rank_of[i]))
        nodes, peak = 1, rows * cols
        for i in order:
            nodes *= sizes[i]
            r = int(self.rank_of[i])
            rows, cols = rows - r, cols - r
            peak = max(peak, nodes * (rows + r) * (cols + r), nodes * self.p * self.q * 4)
        return max(1, TENSOR_BUDGET // peak)


class _FrequencySubset:
    """Dense evaluation restricted to a slice of frequencies."""

    def __init__(self, solver: AffineSolver, freq: slice) -> None:
        self.solver = solver
        self.freqs = np.arange(solver.n_freq)[freq]

    def outputs(self, shift: np.ndarray) -> np.ndarray:
        c, nf = shift.shape[0], self.freqs.size
        samples = np.repeat(np.arange(c), nf)
        freqs = np.tile(self.freqs, c)
        y = self.solver._dense_pairs(shift[samples], freqs)
        return y.reshape(c, nf, self.solver.p, self.solver.q)


def _rank_one_step(z: np.ndarray, s: np.ndarray, bad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Sherman–Morrison update on the leading row and column of ``z``.

    ``z`` is ``(rows, cols, *batch)``, ``s`` broadcasts against ``batch``;
    returns ``Z[1:, 1:] − s Z[1:, 0] Z[0, 1:] / (1 + s Z[0, 0])`` and the
    flags of pairs whose denominator lost more than :data:`GUARD` of its size.
    """
    sz = s * z[0, 0]
    den = 1.0 + sz
    size = np.abs(sz)
    # |1 + sz| ≥ 1 − |sz|: no pair can fail the guard while every |sz| is below
    # (1 − GUARD) / (1 + GUARD), which spares the test in most steps
    # (written so that a NaN, left by an exactly singular step, keeps the test on)
    if size.size and not (size < (1.0 - GUARD) / (1.0 + GUARD)).all():
        bad = bad | (np.abs(den) < GUARD * (1.0 + size))
    f = s / den
    # scale the shorter of the column Z[1:, 0] and the row Z[0, 1:] by f
    if z.shape[0] <= z.shape[1]:
        update = (z[1:, 0] * f)[:, None] * z[0, 1:][None]
    else:
        update = z[1:, 0][:, None] * (z[0, 1:] * f)[None]
    return np.subtract(z[1:, 1:], update, out=update), bad
