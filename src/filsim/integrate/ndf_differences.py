"""The NDF's backward differences: coefficients, the history's layout, and the operations
on the differences that a step and a replay share (:mod:`.bdf`, :mod:`.ndf_replay`).

The formulas and the history are described in :mod:`filsim.integrate.bdf`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import jacobian_band
from ..model.rhs import I_DIM
from .banded import band_matvec

MAX_ORDER = 5
# Klopfenstein's NDF coefficients, kappa_k for k = 1..5 (index 0 unused; the
# order-5 formula is the BDF, as in Shampine & Reichelt).
KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
GAMMA = np.array([0.0] + [sum(1.0 / i for i in range(1, k + 1)) for k in range(1, MAX_ORDER + 1)])
ALPHA = (1.0 - KAPPA) * GAMMA
ERROR_CONST = KAPPA * GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)

# The history (one float64 array, :func:`new_history`): a header, then the
# backward differences D[0..MAX_ORDER + 2] row by row.
H_VALID = 0  # 1.0 when the rest describes the state at H_TIME
H_TIME = 1
H_ORDER = 2
H_STEP = 3  # the step the differences are spaced by
H_EQUAL = 4  # steps taken at that step since it last changed
H_WANTED = 5  # the step the controller asked for (H_STEP is it fitted to the interval)
H_RATE = 6  # remembered Newton contraction factor rate / (1 - rate)
H_ERR_PREV = 7  # the last accepted step's error norm (kept above ERR_FLOOR), its step
H_STEP_PREV = 8  # and its order, for the predictive step control
H_ORDER_PREV = 9
# diagnostics, added up over the history's life (not read by the kernel)
H_NEWTON_FAILS = 10  # attempts rejected because Newton did not converge
H_ERROR_FAILS = 11  # attempts rejected by the error test
H_BAND_FACTORS = 12  # factorisations that fell back on the banded LU
H_ONE_ITERATION = 13  # accepted steps whose Newton iteration stopped after one solve
H_HEAD = 16


def new_history(n: int) -> np.ndarray:
    """An empty history for a state of ``n`` unknowns (the first call starts afresh)."""
    return np.zeros(H_HEAD + (MAX_ORDER + 3) * n)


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
    rescale_matrix(order, factor, work)
    _resample(diffs, order, work, scratch)


@njit(cache=True, error_model="numpy")
def _resample(rows, order, work, scratch):
    """``rows[1:k+1] = work[1:k+1, 1:k+1] @ rows[1:k+1]``, through ``scratch``."""
    n = rows.shape[1]
    for q in range(1, order + 1):
        row = scratch[q]
        for i in range(n):
            row[i] = 0.0
        for m in range(1, order + 1):
            coef = work[q, m]
            for i in range(n):
                row[i] += coef * rows[m, i]
    for q in range(1, order + 1):
        rows[q, :] = scratch[q]


@njit(cache=True, error_model="numpy")
def rescale_tangents(vdiffs, n_vec, order, work, scratch):
    """Re-sample the tangents' differences with the matrix :func:`rescale_differences` just
    left in ``work`` (the same linear map as the state's)."""
    for v in range(n_vec):
        _resample(vdiffs[:, v, :], order, work, scratch)


@njit(cache=True, error_model="numpy")
def predict(diffs, order, rtol, atol, y_pred, psi, weights):
    """The predictor ``y_pred``, the history term ``psi`` (over ``alpha_k``) and the
    Newton norm's weights, in one pass over the differences."""
    inv_a = 1.0 / ALPHA[order]
    for i in range(diffs.shape[1]):
        yp = diffs[0, i]
        ps = 0.0
        for j in range(1, order + 1):
            v = diffs[j, i]
            yp += v
            ps += GAMMA[j] * v
        y_pred[i] = yp
        psi[i] = ps * inv_a
        weights[i] = 1.0 / (atol + rtol * abs(yp))


@njit(cache=True, error_model="numpy")
def accept_differences(diffs, order, corr, y_new):
    """Update the differences by an accepted step whose correction is ``corr``."""
    n = diffs.shape[1]
    for i in range(n):
        d = corr[i]
        diffs[order + 2, i] = d - diffs[order + 1, i]
        diffs[order + 1, i] = d
    for j in range(order, 0, -1):
        for i in range(n):
            diffs[j, i] += diffs[j + 1, i]
    # D[0] is the accepted state itself, to the bit (a later call checks it)
    diffs[0, :] = y_new


@njit(cache=True, error_model="numpy")
def history_holds(history, t0, y):
    """Whether ``history`` holds the state ``y`` at ``t0`` (same time, same ``y`` to the bit)."""
    if not (history[H_VALID] == 1.0 and history[H_TIME] == t0):
        return False
    diffs = history[H_HEAD:].reshape((MAX_ORDER + 3, y.shape[0]))
    for i in range(y.shape[0]):
        if diffs[0, i] != y[i]:
            return False
    return True


@njit(cache=True, error_model="numpy")
def start_differences(t, y, h, f_eval, diffs, vecs, vdiffs, fparams, iparams, t_jac, v_rhs):
    """A fresh start at order 1 with step ``h``: ``D[0] = y``, ``D[1] = h f`` (``f_eval``),
    and the tangents' ``D[0] = v``, ``D[1] = h J(t, y) v`` (``t_jac``, ``v_rhs``: scratch)."""
    n = y.shape[0]
    diffs[:, :] = 0.0
    diffs[0, :] = y
    for i in range(n):
        diffs[1, i] = h * f_eval[i]
    n_vec = vecs.shape[0]
    if n_vec > 0:
        half = 3 * iparams[I_DIM] - 1
        vdiffs[:, :, :] = 0.0
        jacobian_band(t, y, fparams, iparams, t_jac)
        for v in range(n_vec):
            vdiffs[0, v, :] = vecs[v]
            band_matvec(t_jac, vecs[v], v_rhs, n, half)
            for i in range(n):
                vdiffs[1, v, i] = h * v_rhs[i]


__all__ = [
    "ALPHA",
    "ERROR_CONST",
    "GAMMA",
    "H_BAND_FACTORS",
    "H_EQUAL",
    "H_ERROR_FAILS",
    "H_ERR_PREV",
    "H_HEAD",
    "H_NEWTON_FAILS",
    "H_ONE_ITERATION",
    "H_ORDER",
    "H_ORDER_PREV",
    "H_RATE",
    "H_STEP",
    "H_STEP_PREV",
    "H_TIME",
    "H_VALID",
    "H_WANTED",
    "KAPPA",
    "MAX_ORDER",
    "accept_differences",
    "history_holds",
    "new_history",
    "predict",
    "rescale_differences",
    "rescale_matrix",
    "rescale_tangents",
    "start_differences",
]
