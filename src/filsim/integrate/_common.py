"""Pieces shared by the integrator kernels: error norm, step control, status codes.

The one-step kernels (Cash-Karp, Rosenbrock) open with :func:`first_step`
when called without a step size and open every attempt with
:func:`step_attempt`.

Counters are an int64 array laid out as ``COUNTER_NAMES``; every kernel adds
to it in place so that one array accumulates a whole run.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.rhs import rhs

COUNTER_NAMES = ("n_steps", "n_rejected", "n_rhs", "n_jac", "n_lu", "n_solve")
C_STEPS = 0
C_REJECTED = 1
C_RHS = 2
C_JAC = 3
C_LU = 4
C_SOLVE = 5
N_COUNTERS = len(COUNTER_NAMES)

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_COLLAPSE = 2
STATUS_NOT_FINITE = 3
STATUS_SINGULAR = 4
STATUS_NEWTON_FAILED = 5  # a step of fixed size whose Newton iteration did not converge
STATUS_MESSAGES = {
    STATUS_OK: "reached the end of the interval",
    STATUS_MAX_STEPS: "exceeded the maximum number of steps",
    STATUS_STEP_COLLAPSE: "step size collapsed below the round-off limit",
    STATUS_NOT_FINITE: "state became non-finite (NaN or inf)",
    STATUS_SINGULAR: "iteration matrix is singular",
    STATUS_NEWTON_FAILED: "Newton iteration of a step of fixed size did not converge",
}

# Step-size controller limits: keep the step change bounded so that one
# unlucky error estimate cannot throw the step far away.
SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 5.0
# The predictive controller's memory of the last error is kept above this, so
# that one very accurate step does not license a large jump (Hairer's RODAS).
ERR_FLOOR = 1e-2


@njit(cache=True, error_model="numpy")
def error_norm(err, y_old, y_new, rtol, atol):
    """RMS of ``err / (atol + rtol * max(|y_old|, |y_new|))`` (scipy/Hairer norm)."""
    acc = 0.0
    n = err.shape[0]
    for k in range(n):
        scale = atol + rtol * max(abs(y_old[k]), abs(y_new[k]))
        e = err[k] / scale
        acc += e * e
    return np.sqrt(acc / n)


@njit(cache=True, error_model="numpy")
def all_finite(y):
    """True when every entry of ``y`` is finite."""
    for k in range(y.shape[0]):
        if not np.isfinite(y[k]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def step_factor(err_norm, exponent):
    """Multiplier for the next step from a scaled error norm."""
    if err_norm == 0.0:
        return FAC_MAX
    fac = SAFETY * err_norm ** (-exponent)
    return min(FAC_MAX, max(FAC_MIN, fac))


@njit(cache=True, error_model="numpy")
def predictive_factor(err_norm, err_prev, h, h_prev, exponent):
    """Gustafsson's predictive step multiplier after an accepted step.

    Uses the last two accepted steps (``h_prev`` with error ``err_prev``,
    ``h`` with ``err_norm``) to predict how the error constant changes
    (Hairer & Wanner II, IV.8, eq. 8.21).
    """
    if err_norm == 0.0:
        return FAC_MAX
    fac = SAFETY * (h / h_prev) * (err_prev / err_norm**2) ** exponent
    return min(FAC_MAX, max(FAC_MIN, fac))


@njit(cache=True, error_model="numpy")
def accepted_step_factor(fac, err_norm, err_prev, h, h_prev, rejected_last, exponent):
    """Multiplier for the step after an accepted one, from the standard proposal ``fac``.

    Takes the smaller of ``fac`` and :func:`predictive_factor` when there is
    a previous accepted step (``h_prev > 0``, its error ``err_prev`` kept
    above ``ERR_FLOOR``), and does not let the step grow right after a
    rejection (``rejected_last``).
    """
    if h_prev > 0.0:
        fac = min(fac, predictive_factor(err_norm, err_prev, h, h_prev, exponent))
    if rejected_last:
        fac = min(fac, 1.0)
    return fac


@njit(cache=True, error_model="numpy")
def min_step(t):
    """Smallest step that still changes ``t`` by more than round-off."""
    return 16.0 * np.finfo(np.float64).eps * max(abs(t), 1.0)


@njit(cache=True, error_model="numpy")
def first_step(t, y, f0, rtol, atol, fraction, fparams, iparams, counters):
    """A first step ``fraction / ||f(t, y)||`` [time] for a kernel called without one.

    Writes ``f(t, y)`` into ``f0`` (one right-hand side, counted) and returns
    ``(status, h)``: ``STATUS_NOT_FINITE`` and 0 when ``f0`` is not finite.
    ``||.||`` is :func:`error_norm`'s, so ``h`` moves the state by about
    ``fraction`` tolerances.
    """
    rhs(t, y, fparams, iparams, f0)
    counters[C_RHS] += 1
    if not all_finite(f0):
        return STATUS_NOT_FINITE, 0.0
    scale = error_norm(f0, y, y, rtol, atol)
    # kept well above round-off (an infinite scale, from a tiny atol, gives the
    # smallest meaningful step)
    return STATUS_OK, max(fraction / max(scale, 1e-300), 100.0 * min_step(t))


@njit(cache=True, error_model="numpy")
def step_attempt(t, t1, h_next, attempts, max_steps):
    """The step to attempt from ``t`` towards ``t1``: ``(status, h_try, last)``.

    ``h_try`` is the controller's ``h_next``, clipped to land exactly on
    ``t1`` (``last`` true). ``status`` is ``STATUS_MAX_STEPS`` (``h_try =
    h_next``) when ``attempts`` has reached ``max_steps``, and
    ``STATUS_STEP_COLLAPSE`` when ``h_try`` is below round-off at ``t``;
    the kernel then returns ``(status, h_try, t)``.
    """
    if attempts >= max_steps:
        return STATUS_MAX_STEPS, h_next, False
    h_try = h_next
    last = False
    # a remainder below round-off would be a step-size collapse: take it now
    if t + h_try >= t1 - min_step(t1):
        h_try = t1 - t
        last = True
    if h_try < min_step(t):
        return STATUS_STEP_COLLAPSE, h_try, last
    return STATUS_OK, h_try, last
