"""SUNDIALS CVODE (variable-order BDF) as a reference integrator, via scikit-sundae.

CVODE runs BDF of orders 1-5 with a modified Newton iteration whose linear
systems ``(I - gamma J) x = b`` are solved by SUNDIALS' banded direct solver
(``linsolver='band'``, ``lband = uband = 3 dim - 1``). ``J`` is the analytic
Jacobian of :mod:`filsim.model.jacobian`: scikit-sundae hands the Jacobian
callback a dense ``(n, n)`` template ``JJ`` (``JJ[i, j] = df_i/dy_j``) and copies
only its band into the SUNDIALS band matrix, so the callback scatters our
row-major band storage into the band of ``JJ`` and never touches the rest.

Each :func:`advance` builds a fresh solver and takes CVODE's internal steps one
at a time (``onestep`` with ``tstop = t1``), so the interval ends exactly at
``t1`` and ``max_steps`` is enforced here. Restarting every call means CVODE
starts again at order 1 each sampling interval; for a reference solver that
is the price of the ``advance`` contract (no state carried between calls).

Work counters. scikit-sundae reports only ``nfev`` and ``njev``; the rest is
recovered from what the callbacks see:

* ``n_steps``: internal steps returned by ``onestep`` (exact);
* ``n_rhs``: CVODE's ``nfev`` (exact); ``n_jac``: ``njev`` (exact);
* ``n_solve``: right-hand-side calls at trial times past the current step
  start. CVODE's Newton iteration evaluates ``f`` once per iteration and does
  one linear solve per iteration, so this is the number of Newton iterations
  (= linear solves); the initial ``f(t0)``, the step-size estimate of the
  first step and the order-1 restart after repeated error-test failures are
  not counted;
* ``n_rejected``: step attempts abandoned for a smaller step (error-test and
  Newton-convergence failures), detected as the trial time falling back
  within one internal step. Both are approximate in the first step when
  CVODE chooses the initial step itself (``h <= 0``): its step-size estimate
  probes a few trial times, which count as solves and are not taken as
  rejections;
* ``n_lu``: ``njev``, a lower bound. CVODE refactors ``I - gamma J`` with a
  saved Jacobian whenever ``gamma`` changes enough, and those setups are not
  reported by scikit-sundae.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.jacobian import jacobian_band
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
)

ORDER = 5

# CVODE return flags (cvode.h) that this module distinguishes.
CV_SUCCESS = 0
CV_TSTOP_RETURN = 1
CV_TOO_MUCH_WORK = -1
_FLAG_STATUS = {
    CV_TOO_MUCH_WORK: STATUS_MAX_STEPS,
    -2: STATUS_STEP_COLLAPSE,  # CV_TOO_MUCH_ACC
    -3: STATUS_STEP_COLLAPSE,  # CV_ERR_FAILURE: error test failed at the minimum step
    -4: STATUS_STEP_COLLAPSE,  # CV_CONV_FAILURE: Newton failed at the minimum step
    -5: STATUS_SINGULAR,  # CV_LINIT_FAIL
    -6: STATUS_SINGULAR,  # CV_LSETUP_FAIL
    -7: STATUS_SINGULAR,  # CV_LSOLVE_FAIL
    -8: STATUS_NOT_FINITE,  # CV_RHSFUNC_FAIL
    -9: STATUS_NOT_FINITE,  # CV_FIRST_RHSFUNC_ERR
    -10: STATUS_NOT_FINITE,  # CV_REPTD_RHSFUNC_ERR
    -11: STATUS_NOT_FINITE,  # CV_UNREC_RHSFUNC_ERR
}


@njit(cache=True, error_model="numpy")
def band_into_full(band, half, full):
    """Copy row-major band storage ``band[r, half + c - r]`` into the band of ``full``.

    Entries of ``full`` outside ``|c - r| <= half`` are left as they are.
    """
    n = full.shape[0]
    for r in range(n):
        lo = max(0, r - half)
        hi = min(n, r + half + 1)
        for c in range(lo, hi):
            full[r, c] = band[r, half + c - r]


def flag_status(flag: int, y: np.ndarray, rhs_finite: bool = True) -> int:
    """Map a negative CVODE flag to a filsim status code.

    ``y`` is the state CVODE left and ``rhs_finite`` whether the latest
    right-hand side was finite: a NaN/inf in either makes the failure
    :data:`STATUS_NOT_FINITE` whatever CVODE called it (it only sees the
    Newton iteration or the error test failing).
    """
    if not (rhs_finite and np.all(np.isfinite(y))):
        return STATUS_NOT_FINITE
    return _FLAG_STATUS.get(int(flag), STATUS_STEP_COLLAPSE)


class _Callbacks:
    """RHS and Jacobian callbacks for CVODE, plus the bookkeeping behind the counters."""

    def __init__(self, fparams, iparams, n):
        self.fparams = fparams
        self.iparams = iparams
        self.half = 3 * int(iparams[I_DIM]) - 1
        self.band = np.zeros((n, 2 * self.half + 1))
        # Trial-time bookkeeping for n_solve / n_rejected (see module docstring).
        self.t_start = -np.inf  # start of the internal step being attempted
        self.t_last = -np.inf  # latest trial time past t_start (-inf: none yet)
        self.count_rejections = True
        self.last_finite = True  # was the latest right-hand side finite?
        self.n_solve = 0
        self.n_rejected = 0

    def rhs(self, t, y, yp):
        rhs(t, y, self.fparams, self.iparams, yp)
        self.last_finite = all_finite(yp)
        if t > self.t_start:
            self.n_solve += 1
            if t < self.t_last and self.count_rejections:
                self.n_rejected += 1
            self.t_last = t

    def jac(self, t, y, yp, jj):
        jacobian_band(t, y, self.fparams, self.iparams, self.band)
        band_into_full(self.band, self.half, jj)

    def new_step(self, t_start):
        self.t_start = t_start
        self.t_last = -np.inf


def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with CVODE (BDF, banded).

    Arguments and return values as :func:`filsim.integrate.cash_karp.advance`:
    ``h > 0`` is used as CVODE's first step (clipped to the interval), ``h <= 0``
    lets CVODE choose; the returned step is the last internal step size that
    was not shortened to land on ``t1``. ``y`` is left at ``t_reached``.
    """
    t0 = float(t0)
    t1 = float(t1)
    if t1 <= t0:
        return STATUS_OK, h, t0
    if not np.all(np.isfinite(y)):
        return STATUS_NOT_FINITE, h, t0
    n = y.shape[0]
    fparams = np.ascontiguousarray(fparams, dtype=np.float64)
    iparams = np.ascontiguousarray(iparams, dtype=np.int64)
    cb = _Callbacks(fparams, iparams, n)
    half = cb.half
    first_step = min(float(h), t1 - t0) if h > 0.0 else 0.0
    cb.count_rejections = first_step > 0.0
    # imported here: scikit-sundae and the SciPy parts it loads cost about 0.6 s at start-up,
    # which every simulation job would pay without calling CVODE
    from sksundae.cvode import CVODE

    solver = CVODE(
        cb.rhs,
        method="BDF",
        rtol=float(rtol),
        atol=float(atol),
        first_step=first_step,
        linsolver="band",
        lband=half,
        uband=half,
        jacfn=cb.jac,
        max_num_steps=max(int(max_steps), 1),
    )
    solver.init_step(t0, y)
    t = t0
    h_next = h
    h_last = 0.0
    n_steps = 0
    status = STATUS_OK
    nfev = njev = 0
    y_now = y
    while t < t1:
        if n_steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        cb.new_step(t)
        try:
            res = solver.step(t1, method="onestep", tstop=t1)
        except ArithmeticError:
            # numba raises on a division by zero in the model (coincident beads).
            status = STATUS_NOT_FINITE
            break
        nfev, njev = res.nfev, res.njev
        if res.status < 0:
            status = flag_status(res.status, y_now, cb.last_finite)
            break
        t_new = float(res.t)
        if not np.all(np.isfinite(res.y)):
            status = STATUS_NOT_FINITE
            break
        y_now = res.y
        n_steps += 1
        cb.count_rejections = True
        # CVODE shortens the step that lands on tstop; report the natural size.
        step = t_new - t
        if res.status == CV_TSTOP_RETURN or t_new >= t1:
            t_new = t1
            h_next = max(h_last, step)
        else:
            h_last = step
            h_next = step
        t = t_new
    if y_now is not y:
        y[:] = y_now
    counters[C_STEPS] += n_steps
    counters[C_REJECTED] += cb.n_rejected
    counters[C_RHS] += nfev
    counters[C_JAC] += njev
    counters[C_LU] += njev
    counters[C_SOLVE] += cb.n_solve
    return status, h_next, t
