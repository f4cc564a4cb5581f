"""SciPy's stiff solvers (BDF, Radau, LSODA) behind the ``advance`` contract, for benchmarks.

These adapters exist to compare the in-house methods against well-known
implementations; they are registered in :data:`BENCH_METHODS` (built lazily by
:func:`bench_methods`), not in :data:`filsim.integrate.METHODS`, so scenes
cannot select them.

Each call drives the :class:`scipy.integrate.OdeSolver` class that
``scipy.integrate.solve_ivp(method=...)`` would use, step by step, with
``t_bound = t1``. Stepping by hand (rather than calling ``solve_ivp``) is what
lets the adapter enforce ``max_steps``, count accepted steps and return the
solver's proposed next step size; the steps themselves are identical. All
three solvers clip their last step to land on ``t_bound`` exactly.

The analytic banded Jacobian (:func:`filsim.model.jacobian.jacobian_band`)
is passed in the form each solver wants:

* BDF and Radau: a dense ``(n, n)`` array for ``n <= 200``, otherwise a
  :class:`scipy.sparse.csc_matrix` with the band as its pattern (the solvers
  then factor with SuperLU);
* LSODA: ``lband = uband = 3 dim - 1`` and the Jacobian in LAPACK packed band
  form ``P[uband + i - j, j] = J[i, j]`` (what scipy requires once
  ``lband``/``uband`` are set); LSODA then uses its banded LU.

Counters: ``n_steps`` (accepted steps), ``n_rhs`` (``nfev``), ``n_jac``
(``njev``), ``n_lu`` (``nlu``). SciPy does not report rejected steps or
linear solves, so ``n_rejected`` and ``n_solve`` are left unchanged.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.integrate import BDF, LSODA, Radau

from ..model.jacobian import band_to_dense, jacobian_band
from ..model.rhs import I_DIM, rhs
from ._common import (
    C_JAC,
    C_LU,
    C_RHS,
    C_STEPS,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_COLLAPSE,
    all_finite,
)

# Above this size BDF/Radau get a sparse Jacobian (dense LU is O(n^3)).
SPARSE_MIN_SIZE = 201

SOLVERS = {"BDF": BDF, "Radau": Radau, "LSODA": LSODA}

# LSODA's istate on failure (odepack) -> filsim status.
_LSODA_ISTATE = {
    -1: STATUS_MAX_STEPS,  # excess work
    -2: STATUS_STEP_COLLAPSE,  # excess accuracy requested
    -4: STATUS_STEP_COLLAPSE,  # repeated error test failures
    -5: STATUS_STEP_COLLAPSE,  # repeated convergence failures
    -6: STATUS_NOT_FINITE,  # an error weight became zero
}


@njit(cache=True, error_model="numpy")
def band_to_packed(band, half):
    """LAPACK packed band ``P[half + r - c, c] = J[r, c]`` from row-major band storage."""
    n = band.shape[0]
    packed = np.zeros((2 * half + 1, n))
    for r in range(n):
        lo = max(0, r - half)
        hi = min(n, r + half + 1)
        for c in range(lo, hi):
            packed[half + r - c, c] = band[r, half + c - r]
    return packed


def band_csc_pattern(n: int, half: int):
    """CSC ``(indices, indptr, take)`` of an ``n x n`` band of half-width ``half``.

    ``take`` indexes the flattened row-major band storage (width ``2 half + 1``)
    in CSC data order, so ``band.ravel()[take]`` is the matrix's ``data``.
    """
    width = 2 * half + 1
    rows = []
    cols = []
    for c in range(n):
        r = np.arange(max(0, c - half), min(n, c + half + 1))
        rows.append(r)
        cols.append(np.full(r.size, c))
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    counts = np.bincount(cols, minlength=n)
    indptr = np.concatenate(([0], np.cumsum(counts))).astype(np.int32)
    take = rows * width + half + cols - rows
    return rows.astype(np.int32), indptr, take


class _Model:
    """The packed model as the ``fun``/``jac`` callables SciPy's solvers call."""

    def __init__(self, fparams, iparams, n, solver_name):
        self.fparams = np.ascontiguousarray(fparams, dtype=np.float64)
        self.iparams = np.ascontiguousarray(iparams, dtype=np.int64)
        self.n = n
        self.half = 3 * int(self.iparams[I_DIM]) - 1
        self.band = np.zeros((n, 2 * self.half + 1))
        self.last_finite = True  # was the latest right-hand side finite?
        if solver_name == "LSODA":
            self.jac = self._jac_packed
        elif n >= SPARSE_MIN_SIZE:
            self.indices, self.indptr, self.take = band_csc_pattern(n, self.half)
            self.jac = self._jac_sparse
        else:
            self.jac = self._jac_dense

    def fun(self, t, y):
        out = np.empty(self.n)
        rhs(t, y, self.fparams, self.iparams, out)
        self.last_finite = bool(all_finite(out))
        return out

    def _fill(self, t, y):
        jacobian_band(t, np.ascontiguousarray(y), self.fparams, self.iparams, self.band)

    def _jac_dense(self, t, y):
        self._fill(t, y)
        return band_to_dense(self.band, self.n, self.half)

    def _jac_sparse(self, t, y):
        self._fill(t, y)
        data = self.band.ravel()[self.take]
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def _jac_packed(self, t, y):
        self._fill(t, y)
        return band_to_packed(self.band, self.half)


def _next_step(solver, solver_name, fallback):
    """Step size the solver would try next (its own estimate where it has one)."""
    if solver_name == "LSODA":
        # rwork(12) in odepack: HCUR, the step size to be attempted next.
        h = float(solver._lsoda_solver._integrator.rwork[11])
    else:
        h = float(getattr(solver, "h_abs", fallback))
    return h if np.isfinite(h) and h > 0.0 else fallback


def _failure_status(solver, solver_name, message, y, model):
    if not (model.last_finite and np.all(np.isfinite(y))):
        return STATUS_NOT_FINITE
    if solver is not None and solver_name == "LSODA":
        istate = int(solver._lsoda_solver._integrator.istate)
        return _LSODA_ISTATE.get(istate, STATUS_STEP_COLLAPSE)
    if message and "singular" in message.lower():
        return STATUS_SINGULAR
    return STATUS_STEP_COLLAPSE


def advance_scipy(solver_name, y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with SciPy's ``solver_name``.

    ``solver_name`` is ``'BDF'``, ``'Radau'`` or ``'LSODA'``; the other arguments
    and the return values follow :func:`filsim.integrate.cash_karp.advance`.
    ``h > 0`` becomes ``first_step`` (clipped to the interval); ``h <= 0`` lets
    SciPy choose. ``y`` is left at ``t_reached``.
    """
    t0 = float(t0)
    t1 = float(t1)
    if t1 <= t0:
        return STATUS_OK, h, t0
    if not np.all(np.isfinite(y)):
        return STATUS_NOT_FINITE, h, t0
    n = y.shape[0]
    model = _Model(fparams, iparams, n, solver_name)
    options = {"rtol": float(rtol), "atol": float(atol), "jac": model.jac}
    if h > 0.0:
        options["first_step"] = min(float(h), t1 - t0)
    if solver_name == "LSODA":
        options["lband"] = model.half
        options["uband"] = model.half
    status = STATUS_OK
    n_steps = 0
    t = t0
    h_next = h
    y_good = y.copy()
    solver = None
    with warnings.catch_warnings():
        # LSODA reports failures through warnings as well as istate.
        warnings.simplefilter("ignore")
        try:
            solver = SOLVERS[solver_name](model.fun, t0, y_good, t1, **options)
            while t < t1:
                if n_steps >= max_steps:
                    status = STATUS_MAX_STEPS
                    break
                message = solver.step()
                if solver.status == "failed":
                    status = _failure_status(solver, solver_name, message, solver.y, model)
                    break
                if not np.all(np.isfinite(solver.y)):
                    status = STATUS_NOT_FINITE
                    break
                n_steps += 1
                t = float(solver.t)
                y_good = solver.y
                h_next = _next_step(solver, solver_name, solver.step_size)
                if solver.status == "finished":
                    t = t1
        except ArithmeticError:
            # numba raises on a division by zero in the model (coincident beads).
            status = STATUS_NOT_FINITE
        except ValueError:
            # SciPy's LU refuses NaN/inf; anything else is a genuine error.
            if model.last_finite:
                raise
            status = STATUS_NOT_FINITE
        except (RuntimeError, np.linalg.LinAlgError) as exc:
            # SuperLU raises on an exactly singular iteration matrix.
            status = _failure_status(solver, solver_name, str(exc), y_good, model)
    y[:] = y_good
    counters[C_STEPS] += n_steps
    if solver is not None:
        counters[C_RHS] += solver.nfev
        counters[C_JAC] += solver.njev
        counters[C_LU] += solver.nlu
    return status, h_next, t


def advance_bdf(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """:func:`advance_scipy` with SciPy's variable-order BDF (NDF, orders 1-5)."""
    return advance_scipy("BDF", y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)


def advance_radau(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """:func:`advance_scipy` with SciPy's Radau IIA (order 5)."""
    return advance_scipy("Radau", y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)


def advance_lsoda(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """:func:`advance_scipy` with LSODA (Adams/BDF switching, banded Jacobian)."""
    return advance_scipy("LSODA", y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)


_BENCH: dict | None = None


def bench_methods() -> dict:
    """``{name: Method}`` for the SciPy benchmark methods (built on first use).

    Built lazily because :class:`filsim.integrate.Method` lives in the package
    ``__init__``, which may import this module's siblings.
    """
    global _BENCH
    if _BENCH is None:
        from . import Method

        _BENCH = {
            "scipy_bdf": Method(
                "scipy_bdf",
                5,
                True,
                "SciPy BDF (NDF, orders 1-5), analytic Jacobian (dense/sparse)",
                advance_bdf,
            ),
            "scipy_radau": Method(
                "scipy_radau",
                5,
                True,
                "SciPy Radau IIA, order 5, analytic Jacobian (dense/sparse)",
                advance_radau,
            ),
            "scipy_lsoda": Method(
                "scipy_lsoda",
                5,
                True,
                "SciPy LSODA (Adams 1-12 / BDF 1-5 switching), banded analytic Jacobian",
                advance_lsoda,
            ),
        }
    return _BENCH


def __getattr__(name):
    # BENCH_METHODS is a module attribute built on first access (PEP 562).
    if name == "BENCH_METHODS":
        return bench_methods()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
