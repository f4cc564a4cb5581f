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
neighbour whose error estimate allows the largest step. The step may also
shrink after any accepted step, when the error estimate (the smaller of the
standard and Gustafsson's predictive proposals, the latter from the last two
steps' errors) says the next one would fail. Why: with the step held for
``k + 1`` steps, where the flow speeds up the error grows from step to step
and only a rejection brought the step down, by too little to stop the next
rejection; 12-20 % of the attempts were rejected on the work-precision cases,
against 0-4 % with the early shrink (N = 256, tolerance 1e-6; ``OPT_HOLD_STEP``
keeps the old rule for the benchmarks).

Landing: each call ends exactly at ``t1`` with whole steps. When the step
changes, the rest of the interval is split into equal steps near the one
wanted (a remainder under ``LANDING_STRETCH`` of it is spread over them), so
the spacing stays equal across the end of the interval.

The history goes on from one call to the next (:func:`new_history`: the
differences, the order, the step and what the controllers remember), so a
run sampled often still climbs to high order: on the buckled case at mubar
3.35e5 (N = 256, tolerance 1e-6) a period takes 157, 163 and 179 steps with
2, 8 and 32 calls, against 165, 227 and 442 when each call restarts at
order 1 (``OPT_RESTART``). What grows with the calls is the fitting of
whole steps into each interval. A call whose ``y`` or ``t0`` is not what the
history was left at starts afresh, with a step estimated from the first two
right-hand sides.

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
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import W_LOCAL, jacobian_band
from ..model.rhs import I_DIM, rhs
from ._common import (
    C_REJECTED,
    C_RHS,
    C_STEPS,
    ERR_FLOOR,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_COLLAPSE,
    all_finite,
    error_norm,
    min_step,
)
from .banded import band_matvec
from .ndf_differences import (
    ALPHA,
    ERROR_CONST,
    GAMMA,
    H_BAND_FACTORS,
    H_EQUAL,
    H_ERR_PREV,
    H_ERROR_FAILS,
    H_HEAD,
    H_NEWTON_FAILS,
    H_ONE_ITERATION,
    H_ORDER,
    H_ORDER_PREV,
    H_RATE,
    H_STEP,
    H_STEP_PREV,
    H_TIME,
    H_VALID,
    H_WANTED,
    KAPPA,
    MAX_ORDER,
    accept_differences,
    history_holds,
    new_history,
    predict,
    rescale_differences,
    rescale_matrix,
    rescale_tangents,
    start_differences,
)
from .newton_matrix import FACTOR_BLOCKS, FACTOR_FAILED, assemble_and_factor, solve

ORDER = MAX_ORDER  # the order the registry reports: the highest used
NEWTON_MAXITER = 4
NEWTON_TOL = 0.1
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
# a remainder of up to this fraction of the planned steps is spread over them
# (stretching each a little) rather than taken as one more step
LANDING_STRETCH = 0.1

# Options of the kernel (bits), for the benchmarks of what each choice costs.
OPT_BAND_LU = 1  # the general pivoted banded LU instead of the block LU
OPT_TWO_ITERATIONS = 2  # no memory of the contraction rate: at least two iterations
OPT_KEEP_MATRIX = 4  # keep the factorisation while c = h / alpha_k is unchanged
OPT_RESTART = 8  # ignore the history: restart at order 1 on every call
OPT_HOLD_STEP = 16  # change the step only after order + 1 equal steps or a rejection


def no_tangents(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(vecs, vdiffs)`` for a call of :func:`advance` without tangents (``m = 0``)."""
    return np.empty((0, n)), np.empty((MAX_ORDER + 3, 0, n))


def no_schedule() -> np.ndarray:
    """``schedule`` for a call of :func:`advance` that records nothing."""
    return np.empty((0, 2))


def new_schedule(cap: int) -> np.ndarray:
    """Room for the steps and orders of up to ``cap`` accepted steps (:func:`advance`)."""
    return np.zeros((cap, 2))


def tangent_differences(m: int, n: int) -> np.ndarray:
    """The tangents' differences for ``m`` tangents of ``n`` unknowns (see :func:`advance`)."""
    return np.zeros((MAX_ORDER + 3, m, n))


@njit(cache=True, error_model="numpy")
def _weighted_norm(x, weights):
    acc = 0.0
    for i in range(x.shape[0]):
        e = x[i] * weights[i]
        acc += e * e
    return np.sqrt(acc / x.shape[0])


@njit(cache=True, error_model="numpy")
def _newton(
    t,
    y_pred,
    psi,
    inv_c,
    weights,
    newton_tol,
    fac_memory,
    corr,
    y_iter,
    f_eval,
    delta,
    mode,
    blocks,
    lu,
    pivots,
    row_end,
    n_beads,
    dim,
    fparams,
    iparams,
    counters,
):
    """Simplified Newton on ``G(d) = d + psi - c f(t, y_pred + d)`` from ``d = corr``.

    ``corr`` is updated in place. Returns ``(converged, iterations, fac)``:
    the iteration stops when ``fac * |delta|`` is below ``newton_tol``, with
    ``fac = rate / (1 - rate)`` from the last two corrections, and on the
    first one ``fac = fac_memory`` (inf: never); ``fac`` is the last one
    measured (``fac_memory`` if none was, inf after a failure).
    """
    n = corr.shape[0]
    norm_old = 0.0
    fac = fac_memory
    for it in range(NEWTON_MAXITER):
        for i in range(n):
            y_iter[i] = y_pred[i] + corr[i]
        rhs(t, y_iter, fparams, iparams, f_eval)
        counters[C_RHS] += 1
        if not all_finite(f_eval):
            return False, it + 1, np.inf
        for i in range(n):
            delta[i] = f_eval[i] - (psi[i] + corr[i]) * inv_c
        solve(mode, blocks, lu, pivots, row_end, n_beads, dim, delta, counters)
        norm = _weighted_norm(delta, weights)
        if it > 0:
            rate = norm / norm_old
            # diverging, or too slow to meet the tolerance in the iterations left
            remaining = NEWTON_MAXITER - it
            if rate >= 1.0 or rate**remaining / (1.0 - rate) * norm > newton_tol:
                return False, it + 1, rate / (1.0 - rate) if rate < 1.0 else np.inf
            fac = rate / (1.0 - rate)
        for i in range(n):
            corr[i] += delta[i]
        if norm == 0.0 or fac * norm < newton_tol:
            return True, it + 1, fac
        norm_old = norm
    return False, NEWTON_MAXITER, fac


@njit(cache=True, error_model="numpy")
def _refit(remaining, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch):
    """``(steps, h_new)``: whole steps near ``h_wanted`` over ``remaining``, and the state's
    and the tangents' differences re-sampled from ``h`` to ``h_new``."""
    steps = _steps_to(remaining, h_wanted)
    h_new = remaining / steps
    rescale_differences(diffs, order, h_new / h, work, scratch)
    rescale_tangents(vdiffs, n_vec, order, work, t_scratch)
    return steps, h_new


@njit(cache=True, error_model="numpy")
def _tangent_step(
    t_new, y_new, order, inv_c, vdiffs, vecs, fparams, iparams, blocks, jac, row_sums, lu,
    pivots, row_end, counters, v_pred, v_rhs, n_beads, dim,
):  # fmt: skip
    """Move every tangent over the step just accepted (``advance``'s docstring)."""
    n = y_new.shape[0]
    half = 3 * dim - 1
    mode = assemble_and_factor(
        t_new, y_new, y_new, fparams, iparams, W_LOCAL, inv_c, blocks, jac, row_sums, lu,
        pivots, row_end, False, counters,
    )  # fmt: skip
    if mode == FACTOR_FAILED:
        return STATUS_SINGULAR
    jacobian_band(t_new, y_new, fparams, iparams, jac)
    a_k = ALPHA[order]
    for v in range(vecs.shape[0]):
        # predictor and history term of the tangents, as the state's
        for i in range(n):
            vp = vdiffs[0, v, i]
            ps = 0.0
            for j in range(1, order + 1):
                w = vdiffs[j, v, i]
                vp += w
                ps += GAMMA[j] * w
            v_pred[i] = vp
            vecs[v, i] = ps / a_k  # psi_v, for now
        band_matvec(jac, v_pred, v_rhs, n, half)
        for i in range(n):
            v_rhs[i] -= vecs[v, i] * inv_c
        solve(mode, blocks, lu, pivots, row_end, n_beads, dim, v_rhs, counters)
        # the differences, as the state's: d_v is the tangent's correction
        for i in range(n):
            d = v_rhs[i]
            vdiffs[order + 2, v, i] = d - vdiffs[order + 1, v, i]
            vdiffs[order + 1, v, i] = d
        for j in range(order, 0, -1):
            for i in range(n):
                vdiffs[j, v, i] += vdiffs[j + 1, v, i]
        for i in range(n):
            vecs[v, i] = v_pred[i] + v_rhs[i]
            vdiffs[0, v, i] = vecs[v, i]
    return STATUS_OK


@njit(cache=True, error_model="numpy")
def newton_scratch(n, dim):
    """Scratch of :func:`~.newton_matrix.assemble_and_factor` for ``n`` unknowns (0: none):
    ``(jac, row_sums, blocks, lu, pivots, row_end)``."""
    n_beads = n // dim
    half = 3 * dim - 1
    return (
        np.empty((n, 2 * half + 1)),
        np.zeros((n_beads, dim, dim)),
        np.zeros((n_beads, 5, dim, dim)),
        np.zeros((n, 3 * half + 1)),
        np.zeros(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
    )


@njit(cache=True, error_model="numpy")
def step_scratch(n):
    """Vectors of one NDF step (``y_pred, y_new, psi, corr, delta, f_eval, weights``), the
    re-sampling's rows and its matrix (``scratch, work``)."""
    return (
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty((MAX_ORDER + 1, n)),
        np.zeros((MAX_ORDER + 1, MAX_ORDER + 1)),
    )


@njit(cache=True, error_model="numpy")
def tangent_scratch(n_vec, n, n_counters):
    """Scratch of the tangents' step, ``(v_pred, v_rhs, t_scratch, t_counters)``: empty when
    there are no tangents, so that a plain call does not pay for it."""
    n_t = n if n_vec > 0 else 0
    return (
        np.empty(n_t),
        np.empty(n_t),
        np.empty((MAX_ORDER + 1, n_t)),
        np.zeros(n_counters, dtype=np.int64),
    )


@njit(cache=True, error_model="numpy")
def _steps_to(remaining, wanted):
    """How many equal steps cover ``remaining`` with steps near ``wanted``."""
    ratio = remaining / wanted
    m = np.floor(ratio)
    if m < 1.0:
        return 1
    if ratio > (1.0 + LANDING_STRETCH) * m:
        m += 1.0
    return int(m)


@njit(cache=True, error_model="numpy")
def _fits(remaining, h):
    """Whether ``remaining`` is a whole number of steps ``h`` (to round-off); that number."""
    ratio = remaining / h
    m = np.round(ratio)
    if m >= 1.0 and abs(ratio - m) <= 1e-9 * m:
        return int(m)
    return 0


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
def advance(
    y,
    t0,
    t1,
    h,
    rtol,
    atol,
    fparams,
    iparams,
    max_steps,
    counters,
    w_kind,
    history,
    options,
    vecs,
    vdiffs,
    schedule,
):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with the variable-order NDF.

    Arguments and return values as :func:`filsim.integrate.cash_karp.advance`,
    then ``w_kind``, the Newton matrix (:func:`filsim.model.jacobian.approximate_jacobian`),
    ``history`` (:func:`new_history`), updated in place, and ``options``
    (``OPT_*`` bits, 0 for the method as registered). When ``history`` holds
    the state at ``t0`` (same time, same ``y`` to the bit) the integration
    goes on from it; otherwise it starts at order 1 with a step estimated
    from the first two right-hand sides (the incoming ``h`` is not used).

    Tangents (``vecs``, ``(m, n)``, with ``vdiffs``, ``(MAX_ORDER + 3, m, n)``,
    the tangents' own differences, which go on with the history; ``m = 0``:
    none, :func:`no_tangents`): after every accepted step each row ``v`` of ``vecs`` is moved
    by the derivative of that step with its size and order held fixed. The
    corrector ``d + psi - c f(t, y0 + d) = 0`` gives
    ``(I/c - J(t, y_new)) d_v = J(t, y_new) v0 - psi_v / c`` with ``v0`` and
    ``psi_v`` the predictor and history term of the tangents' differences, and
    ``v_new = v0 + d_v``; ``J`` is the exact banded Jacobian at the accepted
    state, factored apart from the step's own matrix, and the tangents' work is
    not counted, so that the state, steps and counters are those of a call
    without tangents to the bit. A restart sets ``vdiffs[1] = h J(t0, y) v``.
    ``w_kind`` must be ``W_LOCAL`` (the exact Jacobian) for tangents.

    ``schedule`` (``(cap, 2)``, :func:`no_schedule` for none) receives the
    step and order of each accepted step of this call, in order (the first
    ``cap``; ``counters[C_STEPS]`` tells how many there were), for
    :func:`filsim.integrate.ndf_replay.replay`.
    """
    n = y.shape[0]
    dim = iparams[I_DIM]
    n_beads = n // dim
    use_band = (options & OPT_BAND_LU) != 0
    two_iterations = (options & OPT_TWO_ITERATIONS) != 0
    keep_matrix = (options & OPT_KEEP_MATRIX) != 0
    hold_step = (options & OPT_HOLD_STEP) != 0
    jac, row_sums, blocks, lu, pivots, row_end = newton_scratch(n, dim)
    y_pred, y_new, psi, corr, delta, f_eval, weights, scratch, work = step_scratch(n)
    diffs = history[H_HEAD:].reshape((MAX_ORDER + 3, n))
    n_vec = vecs.shape[0]
    t_jac, t_row_sums, t_blocks, t_lu, t_pivots, t_row_end = newton_scratch(
        n if n_vec > 0 else 0, dim
    )
    v_pred, v_rhs, t_scratch, t_counters = tangent_scratch(n_vec, n, counters.shape[0])
    t = t0
    if not t1 > t0:
        return STATUS_OK, h, t
    resume = (options & OPT_RESTART) == 0 and history_holds(history, t0, y)
    history[H_VALID] = 0.0
    if resume:
        order = int(history[H_ORDER])
        h = history[H_STEP]
        n_equal = int(history[H_EQUAL])
        h_wanted = history[H_WANTED]
        fac_memory = history[H_RATE]
        err_prev = history[H_ERR_PREV]
        h_prev = history[H_STEP_PREV]
        order_prev = int(history[H_ORDER_PREV])
    else:
        rhs(t, y, fparams, iparams, f_eval)
        counters[C_RHS] += 1
        if not all_finite(f_eval):
            return STATUS_NOT_FINITE, 0.0, t
        h = initial_step(t, y, f_eval, t1, rtol, atol, fparams, iparams, y_new, psi, counters)
        order = 1
        start_differences(t, y, h, f_eval, diffs, vecs, vdiffs, fparams, iparams, t_jac, v_rhs)
        n_equal = 0
        h_wanted = h
        fac_memory = 1.0  # unknown: the first iteration counts only if its correction is tiny
        err_prev = 0.0
        h_prev = h
        order_prev = 0
    newton_tol = max(10.0 * np.finfo(np.float64).eps / rtol, NEWTON_TOL)
    # fit the step to the interval: keep it if it divides the interval, else
    # spread the interval over equal steps near the one wanted
    steps_left = _fits(t1 - t, h) if h <= (1.0 + LANDING_STRETCH) * h_wanted else 0
    if steps_left == 0:
        steps_left, h = _refit(
            t1 - t, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch
        )
        n_equal = 0
    matrix_c = -1.0  # c of the factorisation held (OPT_KEEP_MATRIX), none yet
    mode = FACTOR_FAILED
    attempts = 0
    recorded = 0
    while steps_left > 0:
        if attempts >= max_steps:
            return STATUS_MAX_STEPS, h_wanted, t
        attempts += 1
        if h < min_step(t):
            return STATUS_STEP_COLLAPSE, h, t
        t_new = t1 if steps_left == 1 else t + h
        predict(diffs, order, rtol, atol, y_pred, psi, weights)
        c = h / ALPHA[order]
        inv_c = 1.0 / c
        converged = False
        corr[:] = 0.0
        factored = True
        iterations = 0
        # the remembered factor grows a little each step, so that a run of steps
        # that stop after one iteration measures the rate again now and then
        fac_memory = max(fac_memory, np.finfo(np.float64).eps) ** 0.8
        for attempt_jac in range(2):
            # first at the predictor with the accepted state's tension; if the
            # iteration stalls, at its last iterate, from which it goes on
            if attempt_jac == 1 and not all_finite(corr):
                break
            if not (attempt_jac == 0 and keep_matrix and c == matrix_c):
                for i in range(n):
                    y_new[i] = y_pred[i] + corr[i]
                mode = assemble_and_factor(
                    t_new,
                    y_new,
                    y if attempt_jac == 0 else y_new,
                    fparams,
                    iparams,
                    w_kind,
                    inv_c,
                    blocks,
                    jac,
                    row_sums,
                    lu,
                    pivots,
                    row_end,
                    use_band,
                    counters,
                )
                matrix_c = c
                if mode == FACTOR_FAILED:
                    factored = False
                    matrix_c = -1.0
                    break
                if mode != FACTOR_BLOCKS and not use_band:
                    history[H_BAND_FACTORS] += 1.0
            converged, iterations, fac = _newton(
                t_new,
                y_pred,
                psi,
                inv_c,
                weights,
                newton_tol,
                fac_memory if attempt_jac == 0 and not two_iterations else np.inf,
                corr,
                y_new,
                f_eval,
                delta,
                mode,
                blocks,
                lu,
                pivots,
                row_end,
                n_beads,
                dim,
                fparams,
                iparams,
                counters,
            )
            fac_memory = fac
            if converged:
                break
        if not converged:
            # a fresh Jacobian did not help: halve the step
            counters[C_REJECTED] += 1
            history[H_NEWTON_FAILS] += 1.0
            matrix_c = -1.0
            h_wanted = 0.5 * h
            steps_left, h = _refit(
                t1 - t, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch
            )
            n_equal = 0
            if h < min_step(t):
                return STATUS_STEP_COLLAPSE if factored else STATUS_SINGULAR, h, t
            continue
        for i in range(n):
            y_new[i] = y_pred[i] + corr[i]
            delta[i] = ERROR_CONST[order] * corr[i]
        en = error_norm(delta, y, y_new, rtol, atol)
        if not en <= 1.0:
            counters[C_REJECTED] += 1
            history[H_ERROR_FAILS] += 1.0
            factor_h = MIN_FACTOR
            if np.isfinite(en):
                factor_h = max(MIN_FACTOR, 0.9 * en ** (-1.0 / (order + 1)))
            h_wanted = factor_h * h
            steps_left, h = _refit(
                t1 - t, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch
            )
            n_equal = 0
            if h < min_step(t):
                return STATUS_NOT_FINITE if not np.isfinite(en) else STATUS_STEP_COLLAPSE, h, t
            continue
        # accepted
        counters[C_STEPS] += 1
        if recorded < schedule.shape[0]:
            schedule[recorded, 0] = h
            schedule[recorded, 1] = order
        recorded += 1
        if iterations == 1:
            history[H_ONE_ITERATION] += 1.0
        t = t_new
        steps_left -= 1
        if n_vec > 0:
            status_t = _tangent_step(
                t_new, y_new, order, inv_c, vdiffs, vecs, fparams, iparams, t_blocks, t_jac,
                t_row_sums, t_lu, t_pivots, t_row_end, t_counters, v_pred, v_rhs, n_beads, dim,
            )  # fmt: skip
            if status_t != STATUS_OK:
                return status_t, h, t
        y[:] = y_new
        n_equal += 1
        accept_differences(diffs, order, corr, y_new)
        # the step the error allows at this order: the standard proposal, and
        # where the last step had the same order, the predictive one (its error
        # constant changes as it did over the last step); the smaller of the two
        fac_same = en ** (-1.0 / (order + 1)) if en > 0.0 else MAX_FACTOR
        if order == order_prev and err_prev > 0.0:
            fac_same = min(
                fac_same, (h / h_prev) * (err_prev / max(en, 1e-10) ** 2) ** (1.0 / (order + 1))
            )
        err_prev = max(en, ERR_FLOOR)
        h_prev = h
        order_prev = order
        change_now = n_equal >= order + 1
        if not change_now and not hold_step and 0.9 * fac_same < 1.0:
            # the error grows: shrink now rather than after the next rejection
            h_wanted = max(MIN_FACTOR, 0.9 * fac_same) * h
            if steps_left > 0:
                steps_left, h = _refit(
                    t1 - t, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch
                )
                n_equal = 0
                matrix_c = -1.0
            continue
        if not change_now or steps_left == 0:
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
        h_wanted = min(MAX_FACTOR, 0.9 * best) * h
        steps_left, h = _refit(
            t1 - t, h_wanted, h, diffs, vdiffs, n_vec, order, work, scratch, t_scratch
        )
        n_equal = 0
        matrix_c = -1.0
    history[H_VALID] = 1.0
    history[H_TIME] = t1
    history[H_ORDER] = order
    history[H_STEP] = h
    history[H_EQUAL] = n_equal
    history[H_WANTED] = h_wanted
    history[H_RATE] = fac_memory
    history[H_ERR_PREV] = err_prev
    history[H_STEP_PREV] = h_prev
    history[H_ORDER_PREV] = order_prev
    return STATUS_OK, h_wanted, t


# re-exported from .ndf_differences: the formulas' coefficients and the history's layout
__all__ = [
    "ALPHA",
    "ERROR_CONST",
    "GAMMA",
    "H_HEAD",
    "H_TIME",
    "H_VALID",
    "KAPPA",
    "MAX_ORDER",
    "OPT_BAND_LU",
    "OPT_KEEP_MATRIX",
    "OPT_RESTART",
    "OPT_TWO_ITERATIONS",
    "ORDER",
    "advance",
    "new_history",
    "new_schedule",
    "no_schedule",
    "rescale_differences",
    "rescale_matrix",
]
