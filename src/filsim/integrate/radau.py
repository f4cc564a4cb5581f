"""Radau IIA with three stages (order 5, stiffly accurate, L-stable), for tight tolerances.

Why: the NDF's global error grows past its tolerance (15-30 times it at
tolerance 1e-10), and its steps grow like ``tol^(-1/6)`` at best, so an error
of 1e-10 costs it over a thousand steps per period. The collocation method
Radau IIA has order 5 at the step ends and stage order 3, has no free-end
boundary layer of the kind that costs the Rosenbrock methods their order,
and is accurate far beyond its error estimate (which is of order 3), so the
cost grows slowly as the tolerance tightens. It is the method for the orbit
maps (rtol 1e-10) and for reference solutions.

The step (Hairer & Wanner, Solving ODEs II, IV.8) solves for the stage
increments ``Z = (z_1, z_2, z_3)``, ``z_i = Y_i - y``, the collocation
equations ``Z = h (A x I) F(Z)`` by simplified Newton with one Jacobian ``J``
for the three stages. With ``A^-1 = T diag(gamma, [[alpha, -beta], [beta,
alpha]]) T^-1`` (computed here from the tableau, not tabulated) the Newton
system falls apart into one real system with ``gamma/h I - J`` and one
complex one with ``(alpha + i beta)/h I - J``; both are block-pentadiagonal
like every Newton matrix of the filament (:mod:`.newton_matrix`, complex
block LU). ``y_new = y + z_3``.

Error estimate: the embedded formula of order 3 with ``b0 = 1/gamma`` at
``f(t, y)`` (Hairer & Wanner IV.8, (8.19)-(8.22)), filtered through the
real factorisation, ``err = (gamma/h I - J)^-1 (f(t, y) + (gamma/h) e^T Z)``,
and after a rejection or on the first step refined once with ``f(t, y +
err)`` in place of ``f(t, y)``. The step controller has the exponent 1/4,
the predictive (Gustafsson) proposal after an accepted step, and a safety
factor that falls with the Newton iterations used (as in Hairer's RADAU5).

Where the Jacobian is taken: once per step, at the step's start ``y``
(exact there, and a rejected step keeps it). The Newton iteration starts
from the previous step's collocation polynomial, extrapolated.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import W_LOCAL, approximate_jacobian
from ..model.rhs import I_DIM, rhs
from ._common import (
    C_JAC,
    C_LU,
    C_REJECTED,
    C_RHS,
    C_STEPS,
    ERR_FLOOR,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_COLLAPSE,
    accepted_step_factor,
    all_finite,
    error_norm,
    min_step,
    step_factor,
)
from .blocks import block_lu
from .newton_matrix import FACTOR_BLOCKS, FACTOR_FAILED, factor, solve
from .newton_matrix import planar_newton_blocks as _planar_blocks

ORDER = 5
ERROR_EXPONENT = 0.25  # the embedded estimate is O(h^4)
# Options of the kernel (bits)
OPT_FIXED_STEP = 1  # take the incoming step and accept every step Newton solves (tests)
OPT_JAC_AT_START = 2  # the Jacobian at the step's start instead of the middle stage
NEWTON_MAXITER = 7
NEWTON_TOL = 0.03


def radau_iia_tableau() -> dict[str, np.ndarray | float]:
    """The 3-stage Radau IIA tableau and what the kernel derives from it.

    ``c`` the nodes, ``a`` the matrix (``a_ij`` the integral of the j-th
    Lagrange basis polynomial on ``c`` from 0 to ``c_i``), ``b = a[2]``;
    ``gamma``, ``alpha``, ``beta`` and ``t``, ``t_inv`` with ``a^-1 = t
    diag(gamma, [[alpha, -beta], [beta, alpha]]) t^-1``; ``e`` the weights of
    the embedded estimate (module docstring).
    """
    s6 = np.sqrt(6.0)
    c = np.array([(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0])
    vander = np.vander(c, 3, increasing=True)  # vander[i, k] = c_i^k
    basis = np.linalg.inv(vander)  # column j: coefficients of the j-th basis polynomial
    powers = np.arange(1, 4)
    a = np.array([[np.sum(basis[:, j] * ci**powers / powers) for j in range(3)] for ci in c])
    a_inv = np.linalg.inv(a)
    eigvals, eigvecs = np.linalg.eig(a_inv)
    real = int(np.argmin(np.abs(eigvals.imag)))
    pair = int(np.argmax(eigvals.imag))
    gamma = float(eigvals[real].real)
    alpha, beta = float(eigvals[pair].real), float(eigvals[pair].imag)
    t = np.column_stack([eigvecs[:, real].real, eigvecs[:, pair].real, -eigvecs[:, pair].imag])
    t_inv = np.linalg.inv(t)
    # embedded order-3 weights: b0 = 1/gamma at c = 0, then sum b_i c_i^(k-1) = 1/k
    b0 = 1.0 / gamma
    rhs_k = np.array([1.0 - b0, 1.0 / 2.0, 1.0 / 3.0])
    b_hat = np.linalg.solve(vander.T, rhs_k)
    e = (b_hat - a[2]) @ a_inv
    return {
        "c": c,
        "a": a,
        "b": a[2].copy(),
        "gamma": gamma,
        "alpha": alpha,
        "beta": beta,
        "t": t,
        "t_inv": t_inv,
        "e": e,
        "b0": b0,
    }


TABLEAU = radau_iia_tableau()
_C = TABLEAU["c"]
_T = TABLEAU["t"]
_T_INV = TABLEAU["t_inv"]
_E = TABLEAU["e"]
_GAMMA = TABLEAU["gamma"]
_ALPHA = TABLEAU["alpha"]
_BETA = TABLEAU["beta"]


@njit(cache=True, error_model="numpy")
def _extrapolate(z_prev, ratio, c, z_out):
    """Starting stage increments for a step ``ratio`` times the last one: its collocation
    polynomial (0 at 0, ``z_prev[i]`` at ``c_i``) at ``1 + ratio c_i``, minus ``z_prev[2]``."""
    nodes = np.array([0.0, c[0], c[1], c[2]])
    n = z_prev.shape[1]
    for i in range(3):
        s = 1.0 + ratio * c[i]
        weights = np.empty(3)
        for j in range(3):
            xj = nodes[j + 1]
            w = 1.0
            for m in range(4):
                if m != j + 1:
                    w *= (s - nodes[m]) / (xj - nodes[m])
            weights[j] = w
        for k in range(n):
            z_out[i, k] = (
                weights[0] * z_prev[0, k] + weights[1] * z_prev[1, k] + weights[2] * z_prev[2, k]
            ) - z_prev[2, k]


@njit(cache=True, error_model="numpy")
def _factor_pair(
    iparams,
    h,
    gamma,
    shift,
    neg_jac,
    planar,
    jac,
    blocks_r,
    blocks_c,
    lu_r,
    lu_c,
    piv_r,
    piv_c,
    end_r,
    end_c,
    counters,
):
    """Factor ``gamma/h I - J`` and ``shift/h I - J`` (``shift`` complex); return both modes.

    ``neg_jac`` holds ``-J`` in blocks when ``planar``, else ``jac`` holds ``J`` banded.
    """
    n_beads = blocks_r.shape[0]
    dim = iparams[I_DIM]
    counters[C_LU] += 2
    if planar:
        dr = gamma / h
        dc = shift / h
        for p in range(n_beads):
            for j in range(5):
                for a in range(dim):
                    for b in range(dim):
                        v = neg_jac[p, j, a, b]
                        blocks_r[p, j, a, b] = v
                        blocks_c[p, j, a, b] = v
            for a in range(dim):
                blocks_r[p, 2, a, a] += dr
                blocks_c[p, 2, a, a] += dc
        if block_lu(blocks_r, n_beads, dim) == 0 and block_lu(blocks_c, n_beads, dim) == 0:
            return FACTOR_BLOCKS, FACTOR_BLOCKS
        # a singular pivot block: the banded LU, with J copied into band storage
        half = 3 * dim - 1
        for p in range(n_beads):
            for j in range(5):
                q = p - 2 + j
                if q < 0 or q >= n_beads:
                    continue
                for a in range(dim):
                    for b in range(dim):
                        jac[dim * p + a, half + dim * (q - p) + b - a] = -neg_jac[p, j, a, b]
        mode_r = factor(jac, gamma / h, blocks_r, lu_r, piv_r, end_r, n_beads, dim, True)
        mode_c = factor(jac, shift / h, blocks_c, lu_c, piv_c, end_c, n_beads, dim, True)
        return mode_r, mode_c
    mode_r = factor(jac, gamma / h, blocks_r, lu_r, piv_r, end_r, n_beads, dim, False)
    mode_c = factor(jac, shift / h, blocks_c, lu_c, piv_c, end_c, n_beads, dim, False)
    return mode_r, mode_c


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
    c,
    t_mat,
    t_inv,
    e,
    gamma,
    alpha,
    beta,
    options,
):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with Radau IIA (3 stages).

    Arguments and return values as :func:`filsim.integrate.cash_karp.advance`,
    then ``w_kind`` (the matrix for ``J``, :func:`filsim.model.jacobian.approximate_jacobian`),
    the tableau's derived arrays (:func:`radau_iia_tableau`) and ``options``
    (``OPT_*`` bits, 0 for the method as registered).
    """
    fixed_step = (options & OPT_FIXED_STEP) != 0
    jac_mid = (options & OPT_JAC_AT_START) == 0
    n = y.shape[0]
    dim = iparams[I_DIM]
    n_beads = n // dim
    half = 3 * dim - 1
    planar = dim == 2 and w_kind == W_LOCAL
    shift = alpha + 1j * beta
    jac = np.zeros((n, 2 * half + 1))
    row_sums = np.zeros((n_beads, dim, dim))
    neg_jac = np.zeros((n_beads, 5, dim, dim))
    blocks_r = np.zeros((n_beads, 5, dim, dim))
    blocks_c = np.zeros((n_beads, 5, dim, dim), dtype=np.complex128)
    lu_r = np.zeros((n, 3 * half + 1))
    lu_c = np.zeros((n, 3 * half + 1), dtype=np.complex128)
    piv_r = np.zeros(n, dtype=np.int64)
    piv_c = np.zeros(n, dtype=np.int64)
    end_r = np.zeros(n, dtype=np.int64)
    end_c = np.zeros(n, dtype=np.int64)
    z = np.zeros((3, n))
    z_prev = np.zeros((3, n))
    w = np.zeros((3, n))
    f_stage = np.empty((3, n))
    dw = np.empty((3, n))
    cbuf = np.empty(n, dtype=np.complex128)
    f0 = np.empty(n)
    y_stage = np.empty(n)
    y_new = np.empty(n)
    err = np.empty(n)
    weights = np.empty(n)
    t = t0
    if not t1 > t0:
        return STATUS_OK, h, t
    rhs(t, y, fparams, iparams, f0)
    counters[C_RHS] += 1
    if not all_finite(f0):
        return STATUS_NOT_FINITE, 0.0, t
    if h <= 0.0:
        scale = error_norm(f0, y, y, rtol, atol)
        h = max(1e-3 / max(scale, 1e-300), 100.0 * min_step(t))
    h_next = min(h, t1 - t0)
    newton_tol = max(10.0 * np.finfo(np.float64).eps / rtol, NEWTON_TOL)
    attempts = 0
    need_jac = True
    have_start = False  # z_prev holds the last accepted step's stages
    h_last = 0.0  # its step
    h_prev = 0.0  # for the predictive controller
    en_prev = 1.0
    rejected_last = False
    first = True
    fac_memory = 1.0  # theta / (1 - theta) of the last Newton iteration
    factored_h = -1.0
    mode_r = FACTOR_FAILED
    mode_c = FACTOR_FAILED
    while t < t1:
        if attempts >= max_steps:
            return STATUS_MAX_STEPS, h_next, t
        attempts += 1
        last = False
        h_try = h_next
        if t + h_try >= t1 - min_step(t1):
            h_try = t1 - t
            last = True
        if h_try < min_step(t):
            return STATUS_STEP_COLLAPSE, h_try, t
        # starting values (the last step's collocation polynomial, extrapolated)
        if have_start:
            _extrapolate(z_prev, h_try / h_last, c, z)
        else:
            z[:, :] = 0.0
        if need_jac:
            # at the middle stage's starting value, with the springs' tension of y
            # (see filsim.integrate.bdf on why the predicted tension is not used)
            t_jac = t
            if jac_mid and have_start:
                for k in range(n):
                    y_stage[k] = y[k] + z[1, k]
                t_jac = t + c[1] * h_try
            else:
                y_stage[:] = y
            if planar:
                _planar_blocks(t_jac, y_stage, y, fparams, iparams, 0.0, neg_jac)
            else:
                approximate_jacobian(t_jac, y_stage, fparams, iparams, w_kind, row_sums, jac)
            counters[C_JAC] += 1
            need_jac = False
            factored_h = -1.0
        if h_try != factored_h:
            mode_r, mode_c = _factor_pair(
                iparams, h_try, gamma, shift, neg_jac, planar, jac,
                blocks_r, blocks_c, lu_r, lu_c, piv_r, piv_c, end_r, end_c, counters,
            )  # fmt: skip
            factored_h = h_try
            if mode_r == FACTOR_FAILED or mode_c == FACTOR_FAILED:
                counters[C_REJECTED] += 1
                rejected_last = True
                factored_h = -1.0
                h_next = 0.5 * h_try
                if h_next < min_step(t):
                    return STATUS_SINGULAR, h_next, t
                continue
        for i in range(3):
            for k in range(n):
                w[i, k] = t_inv[i, 0] * z[0, k] + t_inv[i, 1] * z[1, k] + t_inv[i, 2] * z[2, k]
        for k in range(n):
            weights[k] = 1.0 / (atol + rtol * abs(y[k]))
        converged = False
        diverged = False
        iterations = 0
        norm_old = 0.0
        theta_q_old = 0.0
        fac = max(fac_memory, np.finfo(np.float64).eps) ** 0.8
        ig = gamma / h_try
        ia = alpha / h_try
        ib = beta / h_try
        h_shrink = 0.5
        for it in range(NEWTON_MAXITER):
            iterations = it + 1
            for i in range(3):
                for k in range(n):
                    y_stage[k] = y[k] + z[i, k]
                rhs(t + c[i] * h_try, y_stage, fparams, iparams, f_stage[i])
                counters[C_RHS] += 1
            if not (all_finite(f_stage[0]) and all_finite(f_stage[1]) and all_finite(f_stage[2])):
                diverged = True
                break
            for k in range(n):
                f_a = f_stage[0, k]
                f_b = f_stage[1, k]
                f_c = f_stage[2, k]
                r0 = t_inv[0, 0] * f_a + t_inv[0, 1] * f_b + t_inv[0, 2] * f_c
                r1 = t_inv[1, 0] * f_a + t_inv[1, 1] * f_b + t_inv[1, 2] * f_c
                r2 = t_inv[2, 0] * f_a + t_inv[2, 1] * f_b + t_inv[2, 2] * f_c
                dw[0, k] = r0 - ig * w[0, k]
                cbuf[k] = (r1 - (ia * w[1, k] - ib * w[2, k])) + 1j * (
                    r2 - (ib * w[1, k] + ia * w[2, k])
                )
            solve(mode_r, blocks_r, lu_r, piv_r, end_r, n_beads, dim, dw[0], counters)
            solve(mode_c, blocks_c, lu_c, piv_c, end_c, n_beads, dim, cbuf, counters)
            acc = 0.0
            for k in range(n):
                dw[1, k] = cbuf[k].real
                dw[2, k] = cbuf[k].imag
                wk = weights[k]
                acc += (dw[0, k] * wk) ** 2 + (dw[1, k] * wk) ** 2 + (dw[2, k] * wk) ** 2
            norm = np.sqrt(acc / (3 * n))
            if it > 0:
                theta_q = norm / norm_old
                theta = theta_q if it == 1 else np.sqrt(theta_q * theta_q_old)
                theta_q_old = theta_q
                if theta >= 0.99:
                    diverged = True
                    break
                fac = theta / (1.0 - theta)
                predicted = fac * norm * theta ** (NEWTON_MAXITER - 1 - it) / newton_tol
                if predicted >= 1.0:
                    # too slow to converge in the iterations left: a step it can do
                    q = max(1e-4, min(20.0, predicted))
                    h_shrink = 0.8 * q ** (-1.0 / (4.0 + NEWTON_MAXITER - 1 - it))
                    diverged = True
                    break
            norm_old = max(norm, np.finfo(np.float64).eps)
            for i in range(3):
                for k in range(n):
                    w[i, k] += dw[i, k]
            for i in range(3):
                for k in range(n):
                    z[i, k] = t_mat[i, 0] * w[0, k] + t_mat[i, 1] * w[1, k] + t_mat[i, 2] * w[2, k]
            if fac * norm <= newton_tol:
                converged = True
                break
        fac_memory = fac
        if not converged:
            counters[C_REJECTED] += 1
            rejected_last = True
            h_next = h_try * (h_shrink if diverged else 0.5)
            fac_memory = 1.0
            if h_next < min_step(t):
                return STATUS_STEP_COLLAPSE, h_next, t
            continue
        for k in range(n):
            y_new[k] = y[k] + z[2, k]
        # the embedded estimate, filtered by the real factorisation
        for k in range(n):
            err[k] = f0[k] + ig * (e[0] * z[0, k] + e[1] * z[1, k] + e[2] * z[2, k])
        solve(mode_r, blocks_r, lu_r, piv_r, end_r, n_beads, dim, err, counters)
        en = error_norm(err, y, y_new, rtol, atol)
        if en >= 1.0 and (first or rejected_last):
            for k in range(n):
                y_stage[k] = y[k] + err[k]
            rhs(t, y_stage, fparams, iparams, err)
            counters[C_RHS] += 1
            for k in range(n):
                err[k] += ig * (e[0] * z[0, k] + e[1] * z[1, k] + e[2] * z[2, k])
            solve(mode_r, blocks_r, lu_r, piv_r, end_r, n_beads, dim, err, counters)
            en = error_norm(err, y, y_new, rtol, atol)
        if not np.isfinite(en):
            en = 1e10
        if fixed_step:
            en = 0.0
        fac_h = step_factor(en, ERROR_EXPONENT)
        # fewer steps are worth less when they need many iterations (Hairer's RADAU5)
        fac_h *= min(1.0, (2.0 * NEWTON_MAXITER + 1.0) / (2.0 * NEWTON_MAXITER + iterations))
        if en <= 1.0:
            fac_h = accepted_step_factor(
                fac_h, en, en_prev, h_try, h_prev, rejected_last, ERROR_EXPONENT
            )
            h_prev = h_try
            en_prev = max(en, ERR_FLOOR)
            rejected_last = False
            first = False
            counters[C_STEPS] += 1
            t = t1 if last else t + h_try
            y[:] = y_new
            z_prev[:, :] = z
            have_start = True
            h_last = h_try
            need_jac = True
            h_next = max(h_next, h_try * fac_h) if last else h_try * fac_h
            if fixed_step:
                h_next = h_try
            if t < t1:
                rhs(t, y, fparams, iparams, f0)
                counters[C_RHS] += 1
                if not all_finite(f0):
                    return STATUS_NOT_FINITE, h_next, t
        else:
            counters[C_REJECTED] += 1
            rejected_last = True
            h_next = h_try * min(1.0, fac_h)
            if h_next < min_step(t):
                return STATUS_STEP_COLLAPSE, h_next, t
    return STATUS_OK, h_next, t


__all__ = ["ORDER", "TABLEAU", "advance", "radau_iia_tableau"]
