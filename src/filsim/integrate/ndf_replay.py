"""The NDF's recorded steps taken again: a smooth map with the NDF tangent as its derivative.

:func:`filsim.integrate.bdf.advance` records each accepted step's size and order
(its ``schedule``); :func:`replay` integrates with exactly those steps and orders,
each corrector solved to round-off, and no error test or step control. The map
``y(t0) -> y(t1)`` is then one fixed sequence of NDF steps, smooth in ``y``, and
the tangents moved as in :func:`~filsim.integrate.bdf.advance` are its exact
derivative (:mod:`filsim.frozen_steps` builds the period maps on it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import W_LOCAL
from ..model.rhs import I_DIM, rhs
from ._common import (
    C_RHS,
    C_STEPS,
    STATUS_NEWTON_FAILED,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    all_finite,
)
from .bdf import _tangent_step, _weighted_norm, newton_scratch, step_scratch, tangent_scratch
from .ndf_differences import (
    ALPHA,
    H_HEAD,
    H_ORDER,
    H_STEP,
    H_TIME,
    H_VALID,
    MAX_ORDER,
    accept_differences,
    history_holds,
    predict,
    rescale_differences,
    rescale_tangents,
    start_differences,
)
from .newton_matrix import FACTOR_FAILED, assemble_and_factor, solve

# Replay: Newton to this weighted norm of the last correction times rtol (about
# 2e-13 of the state), so that the map is smooth to round-off
REPLAY_TOL = 1000.0 * np.finfo(np.float64).eps
REPLAY_MAXITER = 12
REPLAY_RATE = 0.1  # the matrix is refreshed when a correction shrinks less than this


@njit(cache=True, error_model="numpy")
def replay(
    y, t0, t1, rtol, atol, fparams, iparams, counters, history, schedule, n_steps, vecs,
    vdiffs,
):  # fmt: skip
    """Integrate ``y`` from ``t0`` to ``t1`` with the steps and orders an :func:`advance`
    call recorded (``schedule[:n_steps]``), each corrector solved to round-off.

    No error test and no step control: the map ``y(t0) -> y(t1)`` is a fixed
    sequence of NDF steps, smooth in ``y``, and the tangents (``vecs``,
    ``vdiffs`` as in :func:`advance`) are its exact derivative. At the state the
    schedule was recorded from it is the recorded call's map, up to the
    difference between Newton stopped at the tolerance and Newton converged
    (a fraction of the tolerance; a chaotic period amplifies it). ``history`` goes
    on as in :func:`advance` (``rtol``/``atol`` weigh the Newton norm only).
    Newton starts with the matrix :func:`advance` takes first (the predictor, the
    accepted state's tension), keeps it while each correction is less than
    :data:`REPLAY_RATE` of the last and otherwise refreshes it at the iterate;
    it stops when the weighted correction times ``rtol`` is below :data:`REPLAY_TOL`.
    Returns ``(status, t)``; :data:`STATUS_NEWTON_FAILED` when a step's Newton does
    not get there in :data:`REPLAY_MAXITER` iterations.
    """
    n = y.shape[0]
    dim = iparams[I_DIM]
    n_beads = n // dim
    jac, row_sums, blocks, lu, pivots, row_end = newton_scratch(n, dim)
    y_pred, y_new, psi, corr, delta, f_eval, weights, scratch, work = step_scratch(n)
    diffs = history[H_HEAD:].reshape((MAX_ORDER + 3, n))
    n_vec = vecs.shape[0]
    t_jac, t_row_sums, t_blocks, t_lu, t_pivots, t_row_end = newton_scratch(
        n if n_vec > 0 else 0, dim
    )
    v_pred, v_rhs, t_scratch, t_counters = tangent_scratch(n_vec, n, counters.shape[0])
    t = t0
    if n_steps < 1 or not t1 > t0:
        return STATUS_OK, t
    resume = history_holds(history, t0, y)
    history[H_VALID] = 0.0
    if resume:
        order = int(history[H_ORDER])
        h = history[H_STEP]
    else:
        # the recorded call's start, its first step already fitted to the interval
        h = schedule[0, 0]
        order = 1
        rhs(t, y, fparams, iparams, f_eval)
        counters[C_RHS] += 1
        if not all_finite(f_eval):
            return STATUS_NOT_FINITE, t
        start_differences(t, y, h, f_eval, diffs, vecs, vdiffs, fparams, iparams, t_jac, v_rhs)
    newton_tol = REPLAY_TOL / rtol
    for step in range(n_steps):
        h_step = schedule[step, 0]
        order_step = int(schedule[step, 1])
        if order_step != order or h_step != h:
            # one re-sampling for what the recorded call may have done in several (its
            # rejections): the same polynomial, sampled at the new spacing
            order = order_step
            rescale_differences(diffs, order, h_step / h, work, scratch)
            rescale_tangents(vdiffs, n_vec, order, work, t_scratch)
            h = h_step
        t_new = t1 if step == n_steps - 1 else t + h
        predict(diffs, order, rtol, atol, y_pred, psi, weights)
        inv_c = ALPHA[order] / h
        corr[:] = 0.0
        converged = False
        refresh = True
        norm_old = np.inf
        for it in range(REPLAY_MAXITER):
            for i in range(n):
                y_new[i] = y_pred[i] + corr[i]
            if refresh:
                mode = assemble_and_factor(
                    t_new, y_new, y if it == 0 else y_new, fparams, iparams, W_LOCAL, inv_c,
                    blocks, jac, row_sums, lu, pivots, row_end, False, counters,
                )  # fmt: skip
                if mode == FACTOR_FAILED:
                    return STATUS_SINGULAR, t
            rhs(t_new, y_new, fparams, iparams, f_eval)
            counters[C_RHS] += 1
            if not all_finite(f_eval):
                return STATUS_NOT_FINITE, t
            for i in range(n):
                delta[i] = f_eval[i] - (psi[i] + corr[i]) * inv_c
            solve(mode, blocks, lu, pivots, row_end, n_beads, dim, delta, counters)
            for i in range(n):
                corr[i] += delta[i]
            norm = _weighted_norm(delta, weights)
            if norm <= newton_tol:
                converged = True
                break
            # simplified Newton while it contracts fast; the matrix at the iterate if not
            refresh = norm > REPLAY_RATE * norm_old
            norm_old = norm
        if not converged:
            return STATUS_NEWTON_FAILED, t
        for i in range(n):
            y_new[i] = y_pred[i] + corr[i]
        counters[C_STEPS] += 1
        if n_vec > 0:
            status_t = _tangent_step(
                t_new, y_new, order, inv_c, vdiffs, vecs, fparams, iparams, t_blocks, t_jac,
                t_row_sums, t_lu, t_pivots, t_row_end, t_counters, v_pred, v_rhs, n_beads, dim,
            )  # fmt: skip
            if status_t != STATUS_OK:
                return status_t, t
        y[:] = y_new
        accept_differences(diffs, order, corr, y_new)
        t = t_new
    # what a following replay call needs to go on from here (not an advance call: the
    # controller's memory is not kept)
    history[H_VALID] = 1.0
    history[H_TIME] = t1
    history[H_ORDER] = order
    history[H_STEP] = h
    return STATUS_OK, t


__all__ = ["REPLAY_TOL", "replay"]
