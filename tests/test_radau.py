"""Radau IIA (3 stages): the tableau, the order at fixed steps, accuracy on the filament."""

from __future__ import annotations

import numpy as np
import pytest
from test_integrators import convergence_problem, fitted_slope
from test_ndf import paper_filament

from filsim.integrate import METHODS, N_COUNTERS, STATUS_OK, radau
from filsim.integrate._common import C_REJECTED, C_STEPS, STATUS_MAX_STEPS
from filsim.model.jacobian import W_LOCAL

TAB = radau.TABLEAU


def test_tableau_is_radau_iia():
    """Nodes the zeros of P_3 - P_2 on [0, 1] (shifted Legendre), B(5) and C(3) (order 5,
    stage order 3), and the transform T that splits A^-1 into a real and a complex pair."""
    c, a, b = TAB["c"], TAB["a"], TAB["b"]
    assert c[2] == 1.0
    # Radau right points: roots of x^3 - 9/5 x^2 + 9/10 x - 1/10 (P3 - P2 shifted, monic)
    np.testing.assert_allclose(
        np.polyval([1.0, -9.0 / 5.0, 9.0 / 10.0, -1.0 / 10.0], c), 0, atol=1e-15
    )
    for k in range(1, 6):
        assert b @ c ** (k - 1) == pytest.approx(1.0 / k, abs=1e-14)
    for k in range(1, 4):
        np.testing.assert_allclose(a @ c ** (k - 1), c**k / k, atol=1e-14)
    lam = TAB["t_inv"] @ np.linalg.inv(a) @ TAB["t"]
    g, al, be = TAB["gamma"], TAB["alpha"], TAB["beta"]
    np.testing.assert_allclose(lam, [[g, 0, 0], [0, al, -be], [0, be, al]], atol=1e-12)
    # the real eigenvalue of A^-1 is the root of the characteristic polynomial of A^-1:
    # det(A) = 1/60 for the 3-stage Radau IIA, so gamma (alpha^2 + beta^2) = 60
    assert g * (al**2 + be**2) == pytest.approx(60.0, rel=1e-12)


def test_embedded_estimate_has_order_three():
    """The embedded weights (b0 = 1/gamma at c = 0) integrate polynomials of degree <= 2
    exactly and not degree 3, so the error estimate is O(h^4)."""
    c, b = TAB["c"], TAB["b"]
    b_hat = b + TAB["e"] @ TAB["a"]  # e = (b_hat - b) A^-1
    nodes = np.concatenate([[0.0], c])
    weights = np.concatenate([[TAB["b0"]], b_hat])
    for k in range(1, 4):
        assert weights @ nodes ** (k - 1) == pytest.approx(1.0 / k, abs=1e-13)
    assert abs(weights @ nodes**3 - 0.25) > 1e-3


def fixed_step_error(mubar, n_steps):
    """Max-norm error at t_end of n equal Radau steps, Newton converged to 1e-13."""
    fparams, iparams, y0, t_end, ref = convergence_problem(mubar)
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    times = np.linspace(0.0, t_end, n_steps + 1)
    for t0, t1 in zip(times[:-1], times[1:], strict=True):
        status, _, t_reached = radau.advance(
            y, t0, t1, t1 - t0, 1e-13, 1e-13, fparams, iparams, 1, counters, W_LOCAL,
            TAB["c"], TAB["t"], TAB["t_inv"], TAB["e"], TAB["gamma"], TAB["alpha"],
            TAB["beta"], radau.OPT_FIXED_STEP,
        )  # fmt: skip
        assert status == STATUS_OK and t_reached == t1
    assert counters[C_STEPS] == n_steps and counters[C_REJECTED] == 0
    return np.abs(y - ref).max()


def test_fixed_step_order_is_five():
    """Half a period at mubar 1e5 (8 beads) in 16 ... 128 equal steps: the fitted order is
    5 within 0.2 (measured 4.94); the smallest error, 1.7e-13, is still 30 times the
    reference's own (~5e-15)."""
    steps = np.array([16, 32, 64, 128])
    errors = np.array([fixed_step_error(1e5, n) for n in steps])
    assert errors.min() > 5e-14
    assert fitted_slope(steps, errors) == pytest.approx(-5.0, abs=0.2), errors


def run(y0, fparams, iparams, t0, t1, tol, max_steps=10**6):
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, h_next, t_reached = METHODS["radau"].advance(
        y, t0, t1, 0.0, tol, tol, fparams, iparams, max_steps, counters
    )
    return y, status, h_next, t_reached, counters


def test_advance_contract():
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    y, status, h_next, t_reached, counters = run(y0, fparams, iparams, 0.0, t_end, 1e-6)
    assert status == STATUS_OK and t_reached == t_end
    assert np.isfinite(h_next) and h_next > 0
    _, status, _, t_reached, _ = run(y0, fparams, iparams, 0.0, t_end, 1e-6, max_steps=2)
    assert status == STATUS_MAX_STEPS and 0.0 < t_reached < t_end


def test_error_against_the_reference_falls_with_the_tolerance():
    """Against DOP853 at 1e-13 (8 beads, mubar 1e5, half a period): the error falls with
    the tolerance and stays below it (the estimate is of order 3 while the method is of
    order 5, so the error is well below the tolerance)."""
    fparams, iparams, y0, t_end, ref = convergence_problem(1e5)
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        y, status, _, t_reached, _ = run(y0, fparams, iparams, 0.0, t_end, tol)
        assert status == STATUS_OK and t_reached == t_end
        errors.append(np.abs(y - ref).max())
        assert errors[-1] < tol, (tol, errors[-1])
    assert np.all(np.diff(errors) < 0), errors


def test_agrees_with_tight_rodas4_on_the_paper_filament():
    """N = 64, mubar 3.35e5, half a period from the perturbed straight start: Radau at
    tolerance 1e-9 is within the tolerance of rodas4 at 1e-12 (measured 4e-11 at N = 256
    on the work-precision cases, 1.7-7e-11)."""
    _, fparams, iparams, y0, period = paper_filament(64, 3.35e5)
    ref = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, _, _ = METHODS["rodas4"].advance(
        ref, 0.0, period / 2, 0.0, 1e-12, 1e-12, fparams, iparams, 10**7, counters
    )
    assert status == STATUS_OK
    y, status, *_ = run(y0, fparams, iparams, 0.0, period / 2, 1e-9)
    assert status == STATUS_OK
    assert np.abs(y - ref).max() < 1e-9
