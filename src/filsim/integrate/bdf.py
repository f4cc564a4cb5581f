"""Variable-order numerical differentiation formulas (NDF, orders 1-5) with the banded Jacobian.

Why a multistep method next to the Rosenbrock ones: a Rosenbrock stage
satisfies the free-end boundary conditions only to low order, so on the
filament its local error gathers in the last few beads and grows with the
stiffness, i.e. with N (at N = 1024 the 64 end beads hold over 90 % of the
rodas4 error estimate). A BDF-type formula has stage order equal to its
order and no such layer; its step count rises more slowly with N. A step
costs one Jacobian and LU and, mostly, two right-hand sides and banded
solves of the Newton iteration, against six of each for rodas4.

The formulas are Klopfenstein's NDFs in Shampine and Reichelt's form (The
MATLAB ODE Suite, SIAM J. Sci. Comput. 18, 1997): with backward differences
``D[j] = nabla^j y_n`` at a constant step ``h``, the predictor
``y0 = sum_{j<=k} D[j]`` and ``d = y_{n+1} - y0``, order ``k`` solves

    (1 - kappa_k) gamma_k d + sum_{j=1..k} gamma_j D[j] = h f(t_{n+1}, y0 + d),

``gamma_j = sum_{i<=j} 1/i``, by simplified Newton with ``I - h/alpha_k J``.
``kappa = 0`` gives the BDFs; the NDF values below are more accurate at
orders 1-4 with a small loss of stability angle. The error estimate is
``(kappa_k gamma_k + 1/(k+1)) d``: the formula's residual for the exact
solution. The local error of ``y_{n+1}`` is that residual divided by
``alpha_k = (1 - kappa_k) gamma_k``, and ``d`` is the predictor's error plus
it, so the estimate is ``alpha_k + C_k`` = 1.5-2.5 times the local error, on
the safe side (both are tested). The control is per step, without local
extrapolation, so the global error grows like ``tol^(k/(k+1))``, and the
work-precision study judges the methods by the error they reach, not by the
tolerance they were given.

Step and order control (after Shampine & Reichelt): the step changes by
re-sampling the interpolating polynomial of the differences (:func:`rescale_matrix`);
the order may change by one after ``k + 1`` steps of equal size, to the
neighbour whose error estimate allows the largest step.

Why a Jacobian every step: the stiff stretching springs are geometrically
nonlinear, so a Jacobian from an earlier step lets the Newton iteration
stall on most steps. Kept across steps and refreshed on a stall (scipy's BDF
strategy), it was re-evaluated on 87 % of the steps anyway, and the period
cost 1.35x more (N = 256, mubar 3.35e4, tolerance 1e-6). Where it is taken:

* the first Jacobian of an attempt has the predictor's bond directions but
  the springs' tension of the last accepted state
  (:func:`filsim.model.jacobian.jacobian_band_tension_from`). The predictor's
  bond lengths carry its truncation error, which at stiff springs is larger
  than the physical extension: its own tension is wrong by a large factor,
  often in sign, and the iteration diverged from it on most of the stalls
  at large N. The accepted state's directions lag by a step, which is worse
  (1.6 Jacobians per step instead of 1.0 at N = 64);
* if the iteration stalls, one more Jacobian, entirely at its last iterate
  (whose bond lengths Newton has corrected), and the iteration goes on from
  there; a second stall halves the step;
* after any rejection the next attempt starts with a fresh Jacobian: the
  one left behind may come from the iterate of a diverging iteration, and
  reusing it had the retries stall down to an eighth of the step.

Together these keep Newton's cost per step flat in N: at mubar 3.35e4,
tolerance 1e-6, two calls per period, N = 64 and 1024 take 100 and 108
steps, 2.5 and 2.4 right-hand sides and 1.1 Jacobians per step (before:
100 and 140 steps, 2.4 and 3.4 right-hand sides, 1.0 and 1.4 Jacobians).

Each call starts afresh at order 1 (the ``advance`` contract carries only
the state), with a step estimated from the first two right-hand sides.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import W_LOCAL, approximate_jacobian, jacobian_band_tension_from
from ..model.rhs import I_DIM, rhs
from ._common import (
    C_JAC,
    C_LU,
    C_REJECTED,
    C_RHS,
    C_SOLVE,
    C_STEPS,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_COLLAPSE,
    all_finite,
    error_norm,
    min_step,
)
from .banded import PIVOT_THRESHOLD, any_interchange, band_lu, band_solve_known, iteration_matrix

MAX_ORDER = 5
ORDER = MAX_ORDER  # the order the registry reports: the highest used
NEWTON_MAXITER = 4
# Klopfenstein's NDF coefficients, kappa_k for k = 1..5 (index 0 unused; the
# order-5 formula is the BDF, as in Shampine & Reichelt).
KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
GAMMA = np.array([0.0] + [sum(1.0 / i for i in range(1, k + 1)) for k in range(1, MAX_ORDER + 1)])
ALPHA = (1.0 - KAPPA) * GAMMA
ERROR_CONST = KAPPA * GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


@njit(cache=True, error_model="numpy")
def rescale_matrix(order, factor, out):
    """Write into ``out[1:k+1, 1:k+1]`` the map of differences at step h to step ``factor h``.

    The differences ``D[0..k]`` define the polynomial ``P(t_n + s h) =
    sum_m binom(s + m - 1, m) D[m]``; it is sampled at ``t_n - j factor h``
    (``j = 0..k``) and differenced again: ``D_new[q] = sum_m out[q, m] D[m]``
    for ``q, m >= 1`` (``D[0] = y_n`` is unchanged).
    """
    k = order
    samples = np.empty((k + 1, k + 1))  # samples[j, m] = binom(-j factor + m - 1, m)
    for j in range(k + 1):
        s = -j * factor
        term = 1.0
        samples[j, 0] = 1.0
        for m in range(1, k + 1):
            term *= (s + m - 1) / m
            samples[j, m] = term
    for q in range(1, k + 1):
        for m in range(1, k + 1):
            acc = 0.0
            binom = 1.0
            for j in range(q + 1):
                # (-1)^j binom(q, j)
                acc += (binom if j % 2 == 0 else -binom) * samples[j, m]
                binom = binom * (q - j) / (j + 1)
            out[q, m] = acc


@njit(cache=True, error_model="numpy")
def rescale_differences(diffs, order, factor, work, scratch):
    """Re-sample ``diffs[1:k+1]`` (backward differences) to step ``factor h``."""
    k = order
    rescale_matrix(k, factor, work)
    n = diffs.shape[1]
    for q in range(1, k + 1):
        row = scratch[q]
        for i in range(n):
            row[i] = 0.0
        for m in range(1, k + 1):
            coef = work[q, m]
            src = diffs[m]
            for i in range(n):
                row[i] += coef * src[i]
    for q in range(1, k + 1):
        diffs[q, :] = scratch[q]


@njit(cache=True, error_model="numpy")
def _newton(
    t,
    y_pred,
    psi,
    inv_c,
    rtol,
    atol,
    newton_tol,
    corr,
    y_iter,
    f_eval,
    delta,
    lu,
    pivots,
    row_end,
    swapped,
    half,
    fparams,
    iparams,
    counters,
):
    """Simplified Newton on ``G(d) = d + psi - c f(t, y_pred + d)`` from ``d = corr``.

    ``corr`` is updated in place; returns whether the iteration converged, judged
    by its contraction rate (the norm is :func:`error_norm` scaled by ``y_pred``).
    """
    n = corr.shape[0]
    norm_old = 0.0
    rate = -1.0
    for it in range(NEWTON_MAXITER):
        for i in range(n):
            y_iter[i] = y_pred[i] + corr[i]
        rhs(t, y_iter, fparams, iparams, f_eval)
        counters[C_RHS] += 1
        if not all_finite(f_eval):
            return False
        for i in range(n):
            delta[i] = f_eval[i] - (psi[i] + corr[i]) * inv_c
        band_solve_known(lu, n, half, pivots, row_end, delta, swapped)
        counters[C_SOLVE] += 1
        norm = error_norm(delta, y_pred, y_pred, rtol, atol)
        if it > 0:
            rate = norm / norm_old
            # diverging, or too slow to meet the tolerance in the iterations left
            remaining = NEWTON_MAXITER - it
            if rate >= 1.0 or rate**remaining / (1.0 - rate) * norm > newton_tol:
                return False
        for i in range(n):
            corr[i] += delta[i]
        if norm == 0.0 or (rate > 0.0 and rate / (1.0 - rate) * norm < newton_tol):
            return True
        norm_old = norm
    return False


@njit(cache=True, error_model="numpy")
def initial_step(t, y, f0, t1, rtol, atol, fparams, iparams, y_tmp, f_tmp, counters):
    """First step for order 1 (Hairer, Norsett & Wanner I, II.4): from ``|f|`` and ``|f'|``."""
    d0 = error_norm(y, y, y, rtol, atol)
    d1 = error_norm(f0, y, y, rtol, atol)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t1 - t)
    for i in range(y.shape[0]):
        y_tmp[i] = y[i] + h0 * f0[i]
    rhs(t + h0, y_tmp, fparams, iparams, f_tmp)
    counters[C_RHS] += 1
    for i in range(y.shape[0]):
        f_tmp[i] = (f_tmp[i] - f0[i]) / h0
    d2 = error_norm(f_tmp, y, y, rtol, atol)
    if not np.isfinite(d2):
        return 100.0 * min_step(t)
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, 1e-3 * h0)
    else:
        h1 = np.sqrt(0.01 / max(d1, d2))  # error ~ h^2 |f'| / 2 at order 1
    return max(min(100.0 * h0, h1, t1 - t), 100.0 * min_step(t))


@njit(cache=True, error_model="numpy")
def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, w_kind):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with the variable-order NDF.

    Arguments and return values as :func:`filsim.integrate.cash_karp.advance`
    (the incoming ``h`` is not used: each call restarts at order 1), then
    ``w_kind``, the Newton matrix (:func:`filsim.model.jacobian.approximate_jacobian`).
    """
    n = y.shape[0]
    dim = iparams[I_DIM]
    half = 3 * dim - 1
    jac = np.empty((n, 2 * half + 1))
    row_sums = np.zeros((n // dim, dim, dim))
    lu = np.zeros((n, 3 * half + 1))
    pivots = np.empty(n, dtype=np.int64)
    row_end = np.empty(n, dtype=np.int64)
    diffs = np.zeros((MAX_ORDER + 3, n))
    scratch = np.empty((MAX_ORDER + 1, n))
    work = np.zeros((MAX_ORDER + 1, MAX_ORDER + 1))
    y_pred = np.empty(n)
    y_new = np.empty(n)
    psi = np.empty(n)
    corr = np.empty(n)
    delta = np.empty(n)
    f_eval = np.empty(n)
    t = t0
    if not t1 > t0:
        return STATUS_OK, h, t
    rhs(t, y, fparams, iparams, f_eval)
    counters[C_RHS] += 1
    if not all_finite(f_eval):
        return STATUS_NOT_FINITE, 0.0, t
    h = initial_step(t, y, f_eval, t1, rtol, atol, fparams, iparams, y_new, psi, counters)
    newton_tol = max(10.0 * np.finfo(np.float64).eps / rtol, min(0.03, np.sqrt(rtol)))
    order = 1
    diffs[0, :] = y
    for i in range(n):
        diffs[1, i] = h * f_eval[i]
    n_equal = 0
    swapped = False
    attempts = 0
    while t < t1:
        if attempts >= max_steps:
            return STATUS_MAX_STEPS, h, t
        attempts += 1
        # land on t1; a remainder of less than a tenth of the step is taken
        # with it (stretching it a little) rather than left as a sliver
        last = t + 1.1 * h >= t1 - min_step(t1)
        if last and h != t1 - t:
            h_end = t1 - t
            rescale_differences(diffs, order, h_end / h, work, scratch)
            h = h_end
            n_equal = 0
        if h < min_step(t):
            return STATUS_STEP_COLLAPSE, h, t
        t_new = t1 if last else t + h
        # predictor and the history term, row by row over the differences
        a_k = ALPHA[order]
        y_pred[:] = diffs[0]
        psi[:] = 0.0
        for j in range(1, order + 1):
            row = diffs[j]
            coef = GAMMA[j] / a_k
            for i in range(n):
                y_pred[i] += row[i]
                psi[i] += coef * row[i]
        c = h / a_k
        inv_c = 1.0 / c
        converged = False
        corr[:] = 0.0
        factored = False
        for attempt_jac in range(2):
            # first at the predictor with the accepted state's tension; if the
            # iteration stalls, at its last iterate, from which it goes on
            if attempt_jac == 1 and not all_finite(corr):
                break
            for i in range(n):
                y_new[i] = y_pred[i] + corr[i]
            if attempt_jac == 0 and w_kind == W_LOCAL:
                jacobian_band_tension_from(t_new, y_new, y, fparams, iparams, jac)
            else:
                approximate_jacobian(t_new, y_new, fparams, iparams, w_kind, row_sums, jac)
            counters[C_JAC] += 1
            iteration_matrix(jac, inv_c, lu, n, half, swapped)
            info = band_lu(lu, n, half, half, pivots, row_end, PIVOT_THRESHOLD)
            counters[C_LU] += 1
            swapped = any_interchange(pivots, n)
            factored = info == 0
            if not factored:
                break
            converged = _newton(
                t_new,
                y_pred,
                psi,
                inv_c,
                rtol,
                atol,
                newton_tol,
                corr,
                y_new,
                f_eval,
                delta,
                lu,
                pivots,
                row_end,
                swapped,
                half,
                fparams,
                iparams,
                counters,
            )
            if converged:
                break
        if not converged:
            # a fresh Jacobian did not help: halve the step
            counters[C_REJECTED] += 1
            rescale_differences(diffs, order, 0.5, work, scratch)
            h *= 0.5
            n_equal = 0
            if h < min_step(t):
                return STATUS_STEP_COLLAPSE if factored else STATUS_SINGULAR, h, t
            continue
        for i in range(n):
            y_new[i] = y_pred[i] + corr[i]
            delta[i] = ERROR_CONST[order] * corr[i]
        en = error_norm(delta, y, y_new, rtol, atol)
        if not np.isfinite(en):
            counters[C_REJECTED] += 1
            rescale_differences(diffs, order, MIN_FACTOR, work, scratch)
            h *= MIN_FACTOR
            n_equal = 0
            if h < min_step(t):
                return STATUS_NOT_FINITE, h, t
            continue
        if en > 1.0:
            counters[C_REJECTED] += 1
            factor = max(MIN_FACTOR, 0.9 * en ** (-1.0 / (order + 1)))
            rescale_differences(diffs, order, factor, work, scratch)
            h *= factor
            n_equal = 0
            continue
        # accepted
        counters[C_STEPS] += 1
        t = t_new
        y[:] = y_new
        n_equal += 1
        for i in range(n):
            d = corr[i]
            diffs[order + 2, i] = d - diffs[order + 1, i]
            diffs[order + 1, i] = d
        for j in range(order, -1, -1):
            for i in range(n):
                diffs[j, i] += diffs[j + 1, i]
        if n_equal < order + 1:
            continue
        # order and step: the neighbour order whose estimate allows the largest step
        en_low = np.inf
        en_high = np.inf
        if order > 1:
            for i in range(n):
                delta[i] = ERROR_CONST[order - 1] * diffs[order, i]
            en_low = error_norm(delta, y, y, rtol, atol)
        if order < MAX_ORDER:
            for i in range(n):
                delta[i] = ERROR_CONST[order + 1] * diffs[order + 2, i]
            en_high = error_norm(delta, y, y, rtol, atol)
        fac_low = en_low ** (-1.0 / order) if en_low > 0.0 else MAX_FACTOR
        fac_same = en ** (-1.0 / (order + 1)) if en > 0.0 else MAX_FACTOR
        fac_high = en_high ** (-1.0 / (order + 2)) if en_high > 0.0 else MAX_FACTOR
        best = fac_same
        change = 0
        if fac_low > best:
            best = fac_low
            change = -1
        if fac_high > best:
            best = fac_high
            change = 1
        order += change
        factor = min(MAX_FACTOR, 0.9 * best)
        rescale_differences(diffs, order, factor, work, scratch)
        h *= factor
        n_equal = 0
    return STATUS_OK, h, t


__all__ = ["ORDER", "advance", "rescale_differences", "rescale_matrix"]
