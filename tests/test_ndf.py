"""The variable-order NDF integrator: formulas, step re-sampling, the kernel on the filament."""

from __future__ import annotations

import numpy as np
import pytest
from test_integrators import convergence_problem, fitted_slope

from filsim.initial import initial_positions
from filsim.integrate import METHODS, N_COUNTERS, STATUS_OK, bdf
from filsim.integrate._common import C_JAC, C_RHS, C_STEPS, STATUS_MAX_STEPS, STATUS_NOT_FINITE
from filsim.model.jacobian import W_LOCAL
from filsim.scene import Scene

ADVANCE = METHODS["ndf"].advance


def backward_differences(values):
    """nabla^j of ``values[0], values[1], ...`` (newest first), j = 0..len - 1."""
    k = len(values) - 1
    out = np.zeros((k + 1,) + np.shape(values[0]))
    work = np.array(values, dtype=float)
    for j in range(k + 1):
        out[j] = work[0]
        work = work[:-1] - work[1:]
    return out


@pytest.mark.parametrize("order", range(1, bdf.MAX_ORDER + 1))
@pytest.mark.parametrize("factor", [0.3, 1.0, 2.7])
def test_rescaled_differences_are_those_of_the_resampled_polynomial(order, factor, rng):
    """Differences of a degree-k polynomial sampled at step h, re-sampled to factor h, equal
    the differences of the same polynomial sampled at factor h (exact up to round-off)."""
    coef = rng.standard_normal((order + 1, 3))  # three components
    h, t_n = 0.05, 0.4

    def poly(t):
        return sum(coef[p] * t**p for p in range(order + 1))

    diffs = np.zeros((bdf.MAX_ORDER + 3, 3))
    diffs[: order + 1] = backward_differences([poly(t_n - j * h) for j in range(order + 1)])
    expected = backward_differences([poly(t_n - j * factor * h) for j in range(order + 1)])
    work = np.zeros((bdf.MAX_ORDER + 1, bdf.MAX_ORDER + 1))
    scratch = np.empty((bdf.MAX_ORDER + 1, 3))
    bdf.rescale_differences(diffs, order, factor, work, scratch)
    # round-off: the entries of the map grow like (2 + 2 factor)^k, times |values| ~ 3
    atol = 16 * np.finfo(float).eps * 3.0 * (2.0 + 2.0 * factor) ** order
    np.testing.assert_allclose(diffs[: order + 1], expected, rtol=0, atol=atol)
    if factor == 1.0:
        matrix = np.zeros((bdf.MAX_ORDER + 1, bdf.MAX_ORDER + 1))
        bdf.rescale_matrix(order, 1.0, matrix)
        np.testing.assert_allclose(matrix[1 : order + 1, 1 : order + 1], np.eye(order), atol=1e-14)


def ndf_step_on_exponential(order, h):
    """One order-k NDF step for y' = y from exact history; returns (local error, d)."""
    t_n = 0.0
    diffs = backward_differences([np.exp(t_n - j * h) for j in range(order + 1)])
    y_pred = diffs.sum()
    history = sum(bdf.GAMMA[j] * diffs[j] for j in range(1, order + 1))
    # alpha_k d + history = h (y_pred + d), solved exactly (the ODE is linear)
    d = (h * y_pred - history) / (bdf.ALPHA[order] - h)
    return y_pred + d - np.exp(t_n + h), d


@pytest.mark.parametrize("order", range(1, bdf.MAX_ORDER + 1))
def test_formulas_have_their_order_and_error_constant(order):
    """For y' = y the local error of order k is C_k h^(k+1) y^(k+1) with C_k the NDF error
    constant: it falls by 2^(k+1) per halving, and the estimate C_k d matches it."""
    steps = np.array([0.08, 0.04, 0.02])  # large enough that round-off stays below 1e-4
    errors, estimates = [], []
    for h in steps:
        err, d = ndf_step_on_exponential(order, h)
        errors.append(abs(err))
        estimates.append(bdf.ERROR_CONST[order] * abs(d))
    errors, estimates = np.array(errors), np.array(estimates)
    slopes = np.diff(np.log(errors)) / np.log(0.5)
    # the next term, O(h) relative, shifts the local slopes by up to 0.11 at h = 0.08
    np.testing.assert_allclose(slopes, order + 1, atol=0.15)
    # leading term (y^(k+1) = 1 at t = 0): the formula's residual C_k h^(k+1) divided by
    # alpha_k, the weight of y_(n+1) in it. d = y_(n+1) - predictor is the predictor's
    # error h^(k+1) plus that, so the estimate C_k d is alpha_k + C_k (1.5-2.5) times the
    # error. Both ratios have an O(h) next term; extrapolating it away from the two
    # smallest steps leaves O(h^2), under 0.4 % here (measured 0.01-0.3 %).
    c_k, alpha_k = bdf.ERROR_CONST[order], bdf.ALPHA[order]

    def extrapolated(ratios):
        return 2.0 * ratios[-1] - ratios[-2]

    assert extrapolated(errors / steps ** (order + 1)) == pytest.approx(c_k / alpha_k, rel=5e-3)
    assert extrapolated(estimates / errors) == pytest.approx(alpha_k + c_k, rel=5e-3)


def test_order_five_is_the_bdf_and_the_ndfs_are_more_accurate():
    # Klopfenstein's kappa shrinks the error constant of orders 1-4 below the BDF's 1/(k+1)
    bdf_const = 1.0 / np.arange(2, bdf.MAX_ORDER + 2)
    assert bdf.KAPPA[bdf.MAX_ORDER] == 0.0
    assert np.all(np.abs(bdf.ERROR_CONST[1:5]) < bdf_const[:4])


def run(y0, fparams, iparams, t0, t1, tol, max_steps=10**6):
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, h_next, t_reached = ADVANCE(
        y, t0, t1, 0.0, tol, tol, fparams, iparams, max_steps, counters
    )
    return y, status, h_next, t_reached, counters


def test_advance_contract():
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    y, status, h_next, t_reached, counters = run(y0, fparams, iparams, 0.0, t_end, 1e-6)
    assert status == STATUS_OK and t_reached == t_end  # exactly
    assert np.isfinite(h_next) and h_next > 0
    assert counters[C_STEPS] > 0 and counters[C_RHS] > counters[C_STEPS]
    assert counters[C_JAC] >= counters[C_STEPS]  # one Jacobian per step at least
    # two calls over the halves: each restarts at order 1, and lands on the same answer
    y_half, *_ = run(y0, fparams, iparams, 0.0, 0.5 * t_end, 1e-6)
    y2, status, *_ = run(y_half, fparams, iparams, 0.5 * t_end, t_end, 1e-6)
    assert status == STATUS_OK and np.abs(y2 - y).max() < 1e-4
    # the step limit is reported with the time reached
    _, status, _, t_reached, _ = run(y0, fparams, iparams, 0.0, t_end, 1e-6, max_steps=3)
    assert status == STATUS_MAX_STEPS and 0.0 < t_reached < t_end
    # an empty interval is a no-op
    y3, status, _, t_reached, counters = run(y0, fparams, iparams, 0.3, 0.3, 1e-6)
    assert status == STATUS_OK and t_reached == 0.3 and np.array_equal(y3, y0)
    assert counters.sum() == 0


def test_non_finite_state_is_reported():
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    bad = y0.copy()
    bad[3] = np.nan
    _, status, _, t_reached, _ = run(bad, fparams, iparams, 0.0, t_end, 1e-6)
    assert status == STATUS_NOT_FINITE and t_reached == 0.0


def test_error_follows_the_tolerance():
    """Against a DOP853 reference over the tension half period (mubar 1e5, 8 beads), where
    the flow damps perturbations: the error falls with the tolerance and stays below the
    sum of the local errors allowed (steps x tolerance). The control is per step, without
    local extrapolation, so at order k the global error goes as tol^(k/(k+1)): 0.75-0.83 for
    the orders 3-5 used here (rodas4, which extrapolates, goes as tol^1)."""
    fparams, iparams, y0, t_end, ref = convergence_problem(1e5, periods=0.5)
    tolerances = 10.0 ** -np.arange(5.0, 10.0)
    errors = []
    for tol in tolerances:
        y, status, _, t_reached, counters = run(y0, fparams, iparams, 0.0, t_end, tol)
        assert status == STATUS_OK and t_reached == t_end
        errors.append(np.abs(y - ref).max())
        assert errors[-1] < counters[C_STEPS] * tol, (tol, errors[-1], counters[C_STEPS])
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0), errors
    assert 0.7 <= fitted_slope(tolerances, errors) <= 1.0, errors


def paper_filament(n_beads, mubar):
    scene = Scene().replace({"filament.mubar": mubar}).at_resolution(n_beads)
    fparams, iparams = scene.packed()
    return scene, fparams, iparams, initial_positions(scene).ravel(), scene.derived().period


def test_agrees_with_tight_rodas4_on_the_paper_filament():
    """N = 64, mubar 3.35e5, half a period from the perturbed straight start: the NDF at
    tolerance 1e-7 is within a few tolerances of rodas4 at 1e-11 (the work-precision study
    finds the error at T/2 within 0.2-5x the tolerance at N = 256)."""
    _, fparams, iparams, y0, period = paper_filament(64, 3.35e5)
    ref = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, _, _ = METHODS["rodas4"].advance(
        ref, 0.0, period / 2, 0.0, 1e-11, 1e-11, fparams, iparams, 10**7, counters
    )
    assert status == STATUS_OK
    y, status, *_ = run(y0, fparams, iparams, 0.0, period / 2, 1e-7)
    assert status == STATUS_OK
    assert np.abs(y - ref).max() < 10 * 1e-7


def test_steps_are_held_by_accuracy_not_by_stiffness():
    """Two decades of mubar change the fastest rate by 100x (4e7 -> 4e5 per unit time at
    N = 256); the NDF's steps per period change by less than 2x."""
    steps = []
    for mubar in (3.35e4, 3.35e6):
        _, fparams, iparams, y0, period = paper_filament(64, mubar)
        _, status, _, _, counters = run(y0, fparams, iparams, 0.0, period, 1e-6)
        assert status == STATUS_OK
        steps.append(counters[C_STEPS])
    assert max(steps) < 2 * min(steps), steps


def test_newton_cost_stays_flat_with_resolution():
    """From N = 64 to 1024 (spring stiffness x 256) the NDF's steps per period rise by
    less than 1.2x and its right-hand sides per step by less than 1.15x (measured at mubar
    3.35e4, tolerance 1e-6: 87 -> 95 steps, 2.53 -> 2.48 per step; rodas4's steps rise
    5x). With the Newton matrix built from the predictor's own tension, and reused after
    a rejection, it was 87 -> 125 steps and 2.40 -> 3.17 right-hand sides per step."""
    steps, rhs_per_step = {}, {}
    for n_beads in (64, 1024):
        _, fparams, iparams, y0, period = paper_filament(n_beads, 3.35e4)
        _, status, _, _, counters = run(y0, fparams, iparams, 0.0, period, 1e-6)
        assert status == STATUS_OK
        steps[n_beads] = counters[C_STEPS]
        rhs_per_step[n_beads] = counters[C_RHS] / counters[C_STEPS]
    assert steps[1024] < 1.2 * steps[64], steps
    assert rhs_per_step[1024] < 1.15 * rhs_per_step[64], rhs_per_step


def test_history_goes_on_across_calls():
    """A period in 32 calls that pass the history on costs little more than in 2 calls
    (measured at N = 64, mubar 3.35e5, tolerance 1e-6 from the straight start: 165 and 143
    steps; the rest comes from fitting whole steps into each interval); restarting at
    order 1 on every call, as without a history, costs far more (424 steps)."""
    _, fparams, iparams, y0, period = paper_filament(64, 3.35e5)

    def steps(calls, options=0):
        y = y0.copy()
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        history = bdf.new_history(y.size)
        times = np.linspace(0.0, period, calls + 1)
        for t0, t1 in zip(times[:-1], times[1:], strict=True):
            status, _, t_reached = bdf.advance(
                y, t0, t1, 0.0, 1e-6, 1e-6, fparams, iparams, 10**6, counters, W_LOCAL,
                history, options, *bdf.no_tangents(y.size), bdf.no_schedule(),
            )  # fmt: skip
            assert status == STATUS_OK and t_reached == t1
            if t1 == times[calls // 2]:
                y_half = y.copy()
        return counters[C_STEPS], y_half

    two, y_two = steps(2)
    many, y_many = steps(32)
    restarted, _ = steps(32, bdf.OPT_RESTART)
    assert many <= 1.25 * two, (two, many)
    assert restarted > 2 * many, (many, restarted)
    # at T/2 (the compression half period amplifies differences by ~1e5 before T) both are
    # within a few tolerances of the truth
    assert np.abs(y_many - y_two).max() < 1e-5


def test_a_history_from_elsewhere_is_not_used():
    """The history is used only for the time and the state it was left at: a call from
    another state (or time) starts afresh, as a call without one does."""
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    history = bdf.new_history(y0.size)
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    bdf.advance(y, 0.0, 0.5 * t_end, 0.0, 1e-6, 1e-6, fparams, iparams, 10**6, counters,
                W_LOCAL, history, 0, *bdf.no_tangents(y.size), bdf.no_schedule())  # fmt: skip
    assert history[bdf.H_VALID] == 1.0 and history[bdf.H_TIME] == 0.5 * t_end
    moved = y.copy()
    moved[0] += 1e-9
    fresh, _, _, _, _ = run(moved, fparams, iparams, 0.5 * t_end, t_end, 1e-6)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    bdf.advance(moved, 0.5 * t_end, t_end, 0.0, 1e-6, 1e-6, fparams, iparams, 10**6, counters,
                W_LOCAL, history, 0, *bdf.no_tangents(y.size), bdf.no_schedule())  # fmt: skip
    np.testing.assert_array_equal(moved, fresh)
