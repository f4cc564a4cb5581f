"""Integrator tests: tableau coefficients, linear stability, and convergence at design order.

Order is asserted, not plotted: the global error at a fixed time
is measured against an independent reference (SciPy's DOP853 at rtol 1e-13) for a
ladder of fixed step sizes, and the fitted slope of log(error) over log(steps) must
match the method's order. Fixed steps are taken with the kernels themselves: one
``advance`` call per step over ``[t_k, t_k + h]`` with the first step ``h`` and a
tolerance so loose that no step is rejected, so the kernel takes exactly one step
(checked with its counters).
"""

from __future__ import annotations

import functools
from itertools import combinations_with_replacement, product

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from filsim.initial import initial_positions
from filsim.integrate import METHODS, N_COUNTERS, STATUS_OK, _common, cash_karp, rosenbrock
from filsim.integrate._common import C_REJECTED, C_RHS, C_STEPS, STATUS_MAX_STEPS
from filsim.model.jacobian import W_LOCAL, band_to_dense, half_bandwidth, jacobian_band
from filsim.model.rhs import rhs
from filsim.scene import Scene

NATIVE = ["cash_karp", "rodas3", "rodas4"]
ROSENBROCK = [rosenbrock.RODAS3, rosenbrock.RODAS4]

# --------------------------------------------------------------------------
# Butcher trees and the explicit Runge-Kutta order conditions
# --------------------------------------------------------------------------


def rooted_trees(max_order):
    """All rooted trees up to ``max_order`` nodes, as sorted tuples of subtrees, by order."""
    trees = {1: [()]}

    def partitions(total, largest):
        if total == 0:
            yield []
            return
        for part in range(min(total, largest), 0, -1):
            for rest in partitions(total - part, part):
                yield [part, *rest]

    for order in range(2, max_order + 1):
        found = set()
        for parts in partitions(order - 1, order - 1):
            counts = {p: parts.count(p) for p in set(parts)}
            choices = [list(combinations_with_replacement(trees[p], k)) for p, k in counts.items()]
            for combo in product(*choices):
                found.add(tuple(sorted(child for group in combo for child in group)))
        trees[order] = sorted(found)
    return trees


def tree_order(tree):
    return 1 + sum(tree_order(child) for child in tree)


def tree_density(tree):
    """gamma(t) = |t| prod gamma(children): the exact solution's weight is 1/gamma(t)."""
    value = tree_order(tree)
    for child in tree:
        value *= tree_density(child)
    return value


def elementary_weights(matrix, tree):
    """Phi_i(t) = prod_children sum_j a_ij Phi_j(child) (Hairer, Norsett, Wanner I, II.2)."""
    phi = np.ones(matrix.shape[0])
    for child in tree:
        phi = phi * (matrix @ elementary_weights(matrix, child))
    return phi


TREES = rooted_trees(6)


def test_there_are_the_known_numbers_of_trees():
    # OEIS A000081: 1, 1, 2, 4, 9, 20 rooted trees with 1..6 nodes
    assert [len(TREES[k]) for k in range(1, 7)] == [1, 1, 2, 4, 9, 20]


def _ck_matrix():
    s = cash_karp.NODES.size
    matrix = np.zeros((s, s))
    matrix[:, : cash_karp.MATRIX.shape[1]] = cash_karp.MATRIX
    return matrix


def _rk_residuals(matrix, weights, order):
    return np.array(
        [weights @ elementary_weights(matrix, t) - 1.0 / tree_density(t) for t in TREES[order]]
    )


def test_cash_karp_tableau():
    matrix = _ck_matrix()
    assert np.all(np.triu(matrix) == 0.0)  # explicit
    np.testing.assert_allclose(matrix.sum(axis=1), cash_karp.NODES, rtol=0, atol=1e-15)
    assert cash_karp.WEIGHTS_5.sum() == pytest.approx(1.0, abs=1e-15)
    assert cash_karp.WEIGHTS_4.sum() == pytest.approx(1.0, abs=1e-15)
    for order in range(1, 6):
        assert np.abs(_rk_residuals(matrix, cash_karp.WEIGHTS_5, order)).max() < 1e-15
    for order in range(1, 5):
        assert np.abs(_rk_residuals(matrix, cash_karp.WEIGHTS_4, order)).max() < 1e-15
    # exactly orders 5 and 4: the next conditions fail, so that the difference of the two
    # solutions is a genuine O(h^5) error estimate
    assert np.abs(_rk_residuals(matrix, cash_karp.WEIGHTS_5, 6)).max() > 1e-4
    assert np.abs(_rk_residuals(matrix, cash_karp.WEIGHTS_4, 5)).max() > 1e-4
    assert cash_karp.ORDER == METHODS["cash_karp"].order == 5
    assert cash_karp.ERROR_EXPONENT == pytest.approx(1 / 5)


# --------------------------------------------------------------------------
# Rosenbrock coefficients
# --------------------------------------------------------------------------


def standard_form(tab):
    """Undo the transformation of the kernel's form to the standard Rosenbrock form.

    The kernel solves (I/(h gamma) - J) K_i = f(y + sum a_ij K_j) + sum (c_ij/h) K_j + ...
    with K = Gamma k for the standard stages (I - h gamma J) k_i = h f(y + sum alpha_ij k_j)
    + h J sum_{j<i} gamma_ij k_j (Hairer & Wanner II, IV.7, eq. 7.25). Hence
    Gamma = (diag(1/gamma) - C)^-1, alpha = A Gamma, b = m Gamma.
    """
    s = tab.m.size
    big_gamma = np.linalg.inv(np.diag(np.full(s, 1.0 / tab.gamma)) - tab.c)
    alpha = tab.a @ big_gamma
    return big_gamma, alpha, tab.m @ big_gamma, (tab.m - tab.e) @ big_gamma


def rosenbrock_residuals(b, alpha, big_gamma, gamma):
    """The eight order conditions up to order 4 (Hairer & Wanner II, table IV.7.1)."""
    beta = alpha + big_gamma - np.diag(np.diag(big_gamma))  # beta_ij = alpha_ij + gamma_ij
    a_i = alpha.sum(axis=1)
    b_i = beta.sum(axis=1)
    g = gamma
    by_order = {
        1: [b.sum() - 1.0],
        2: [b @ b_i - (0.5 - g)],
        3: [b @ a_i**2 - 1 / 3, b @ beta @ b_i - (1 / 6 - g + g**2)],
        4: [
            b @ a_i**3 - 1 / 4,
            (b * a_i) @ alpha @ b_i - (1 / 8 - g / 3),
            b @ beta @ a_i**2 - (1 / 12 - g / 3),
            b @ beta @ beta @ b_i - (1 / 24 - g / 2 + 1.5 * g**2 - g**3),
        ],
    }
    return {k: np.abs(v).max() for k, v in by_order.items()}


@pytest.mark.parametrize("tab", ROSENBROCK, ids=lambda t: t.name)
def test_rosenbrock_tableau(tab):
    s = tab.m.size
    big_gamma, alpha, b, b_hat = standard_form(tab)
    # the transformation is consistent: Gamma has gamma on its diagonal, and the kernel's
    # stage times and df/dt weights are the row sums of alpha and Gamma
    np.testing.assert_allclose(np.diag(big_gamma), tab.gamma, rtol=1e-14)
    np.testing.assert_allclose(alpha.sum(axis=1), tab.alpha, rtol=0, atol=1e-12)
    np.testing.assert_allclose(big_gamma.sum(axis=1), tab.gamma_sum, rtol=0, atol=1e-12)
    assert np.all(np.triu(tab.a) == 0.0) and np.all(np.triu(tab.c) == 0.0)
    # order p for the solution, p - 1 for the embedded one; the next condition fails
    res = rosenbrock_residuals(b, alpha, big_gamma, tab.gamma)
    res_hat = rosenbrock_residuals(b_hat, alpha, big_gamma, tab.gamma)
    for order in range(1, tab.order + 1):
        assert res[order] < 1e-12, (order, res)
    for order in range(1, tab.order):
        assert res_hat[order] < 1e-12, (order, res_hat)
    assert res_hat[tab.order] > 1e-3
    if tab.order < 4:
        assert res[tab.order + 1] > 1e-3
    # stiffly accurate: the solution is the last stage's argument plus its own increment
    np.testing.assert_allclose(tab.m[:-1], tab.a[-1, :-1], rtol=0, atol=1e-15)
    assert tab.m[-1] == 1.0
    # a stage that reuses f must have the same argument and time as the one before
    for i in range(1, s):
        if not tab.new_f[i]:
            assert np.all(tab.a[i, :i] == np.append(tab.a[i - 1, : i - 1], 0.0)[:i])
            assert tab.alpha[i] == tab.alpha[i - 1]
    assert tab.new_f[0]
    assert METHODS[tab.name].order == tab.order
    assert tab.error_order == tab.order  # controller exponent 1/(p_hat + 1) = 1/p


def stability_function(tab, z):
    """R(z) of the kernel's stage equations applied to y' = lambda y, y = 1, z = h lambda."""
    stages = np.zeros(tab.m.size, dtype=complex)
    for i in range(tab.m.size):
        known = z * (1.0 + tab.a[i, :i] @ stages[:i]) + tab.c[i, :i] @ stages[:i]
        stages[i] = known / (1.0 / tab.gamma - z)
    return 1.0 + tab.m @ stages


@pytest.mark.parametrize("tab", ROSENBROCK, ids=lambda t: t.name)
def test_rosenbrock_linear_stability(tab):
    # A-stable: |R| <= 1 on the closed left half plane. R is rational with its only pole
    # at z = 1/gamma > 0, so by the maximum principle the imaginary axis is the critical
    # set; sample it densely and the interior on a grid as well.
    axis = 1j * np.concatenate([np.linspace(-50, 50, 4001), np.geomspace(50, 1e8, 200)])
    assert max(abs(stability_function(tab, z)) for z in axis) <= 1.0 + 1e-12
    grid = (-np.geomspace(1e-3, 1e6, 60))[:, None] + 1j * np.linspace(-100, 100, 81)[None, :]
    assert max(abs(stability_function(tab, z)) for z in grid.ravel()) <= 1.0 + 1e-12
    # L-stable: R(z) -> 0 as z -> -inf, like 1/z (numerator of lower degree)
    r_big = abs(stability_function(tab, -1e8))
    assert r_big < 1e-6
    assert abs(stability_function(tab, -1e10)) == pytest.approx(r_big / 100, rel=1e-3)
    # local error on y' = lambda y: R(z) - e^z = O(z^{p+1}); halving z divides it by 2^{p+1}
    for direction in (-1.0, 1j, np.exp(0.75j * np.pi)):
        errors = [
            abs(stability_function(tab, z) - np.exp(z))
            for z in (0.04 * direction, 0.02 * direction)
        ]
        assert np.log2(errors[0] / errors[1]) == pytest.approx(tab.order + 1, abs=0.1)


# --------------------------------------------------------------------------
# convergence on the filament
# --------------------------------------------------------------------------

# An 8-bead filament with large beads (d = 0.18, close to a = 0.183) in periodic shear,
# bent by a mode-1 perturbation plus noise so that the motion is nonlinear and every
# bead moves. Integrated over half a period, where the flow reverses.
#   mubar = 1e5: |lambda_max| ~ 8, non-stiff over t = T/2 (h lambda <= 1.3 at 10 steps);
#   mubar = 1e4: |lambda_max| ~ 80, mildly stiff: h lambda ~ 6 at 20 steps, where the
#   explicit method diverges (its stability limit is h lambda ~ 3.7), 3 at 40 steps and
#   0.4 at 320 steps.
CONVERGENCE_SCENE = {
    "filament": {"n_beads": 8, "bead_diameter": 0.18},
    "flow": {"kind": "periodic_shear"},
    "initial": {"perturbation": {"mode": 1, "amplitude": 0.05, "noise": 0.01, "seed": 3}},
}


@functools.cache
def convergence_problem(mubar, periods=0.5):
    """(fparams, iparams, y0, t_end, reference y(t_end)) with t_end = periods * T."""
    scene = Scene.from_dict(CONVERGENCE_SCENE).replace({"filament.mubar": mubar})
    fparams, iparams = scene.packed()
    y0 = initial_positions(scene).ravel()
    t_end = periods * scene.derived().period

    def f(t, y):
        out = np.empty_like(y)
        rhs(t, y, fparams, iparams, out)
        return out

    # DOP853 at rtol 1e-13 agrees with Radau at 1e-12 to ~5e-15 here: far below the smallest
    # errors measured below (> 1e-12)
    ref = solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=1e-13, atol=1e-15)
    assert ref.success
    return fparams, iparams, y0, t_end, ref.y[:, -1]


def stiffness(mubar):
    fparams, iparams, y0, _, _ = convergence_problem(mubar)
    half = half_bandwidth(2)
    band = np.empty((y0.size, 2 * half + 1))
    jacobian_band(0.0, y0, fparams, iparams, band)
    return np.abs(np.linalg.eigvals(band_to_dense(band, y0.size, half))).max()


def fixed_step_error(method, mubar, n_steps, must_succeed=True):
    """Max-norm global error at t_end of ``n_steps`` equal steps (inf if the state blew up)."""
    fparams, iparams, y0, t_end, ref = convergence_problem(mubar)
    advance = METHODS[method].advance
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    times = np.linspace(0.0, t_end, n_steps + 1)
    for t0, t1 in zip(times[:-1], times[1:], strict=True):
        # rtol 0.1 and atol 1e10: the scaled error norm is ~1e-10, every step is accepted
        status, _, t_reached = advance(y, t0, t1, t1 - t0, 0.1, 1e10, fparams, iparams, 2, counters)
        if not must_succeed and status != STATUS_OK:
            return np.inf  # a non-finite trial state is rejected: the method diverged
        assert status == STATUS_OK and t_reached == t1
    assert counters[C_STEPS] == n_steps and counters[C_REJECTED] == 0
    return np.abs(y - ref).max()


def fitted_slope(x, y):
    return np.polyfit(np.log(x), np.log(y), 1)[0]


@pytest.mark.parametrize(
    ("method", "steps"),
    [("cash_karp", [10, 20, 40, 80]), ("rodas3", [20, 40, 80, 160]), ("rodas4", [20, 40, 80, 160])],
)
def test_fixed_step_order_non_stiff(method, steps):
    """Non-stiff case: the fitted order is the design order within 0.2."""
    errors = np.array([fixed_step_error(method, 1e5, n) for n in steps])
    assert errors.min() > 1e-12  # well above the reference's own error (~1e-14)
    order = METHODS[method].order
    # least squares over three doublings in the asymptotic range: the next term of the
    # error expansion, O(h^{p+1}), shifts the fitted slope by about 0.1 here
    assert fitted_slope(steps, errors) == pytest.approx(-order, abs=0.2), errors


@pytest.mark.parametrize("method", ["rodas3", "rodas4"])
def test_fixed_step_order_mildly_stiff(method):
    """Mildly stiff case (h lambda_max from 3 down to 0.4): at least the design order.

    RODAS3 shows order 3.0 here. RODAS4 shows 4.3-4.5 (local slopes 3.7-4.5 between
    doublings): in this range the components with h lambda ~ 1 contribute errors that fall
    faster than h^4, so the observed order approaches 4 from above only for h lambda << 1
    (at mubar = 1e5 above it is 4.1). Assert at least p - 0.2 and at most p + 0.7.
    """
    steps = [40, 80, 160, 320]
    errors = np.array([fixed_step_error(method, 1e4, n) for n in steps])
    assert errors.min() > 1e-12
    order = METHODS[method].order
    assert -(order + 0.7) <= fitted_slope(steps, errors) <= -(order - 0.2), errors


def test_mildly_stiff_case_is_stiff_for_the_explicit_method():
    """The mubar = 1e4 case is beyond Cash-Karp's stability at 20 steps; mubar = 1e5 is not."""
    _, _, _, t_end, _ = convergence_problem(1e4)
    assert stiffness(1e4) * t_end / 20 > 4.0
    assert stiffness(1e5) * t_end / 10 < 1.5
    explicit = fixed_step_error("cash_karp", 1e4, 20, must_succeed=False)
    assert explicit > 1e3 * fixed_step_error("rodas4", 1e4, 20)


@pytest.mark.parametrize("method", NATIVE)
def test_adaptive_error_is_proportional_to_tolerance(method):
    """Error-per-step control with local extrapolation: the local error estimate is
    O(h^{p_hat + 1}) = tol, so h ~ tol^{1/(p_hat + 1)} and the global error of the order-p
    solution is ~ h^p ~ tol^{p/(p_hat + 1)} = tol^1 for all three methods (p_hat = p - 1).
    An error estimate of the wrong order breaks the proportionality (the controller's
    exponent only sets how fast the step settles, not where).

    Over one period (20 to 3000 steps) the fitted exponent is 0.95-0.98; the start-up of the
    controller (first-step guess, growth limit 5 per step) is what keeps it below 1.
    """
    fparams, iparams, y0, t_end, ref = convergence_problem(1e5, periods=1.0)
    tolerances = 10.0 ** -np.arange(6.0, 11.0)
    errors = []
    for tol in tolerances:
        y = y0.copy()
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        status, h_next, t_reached = METHODS[method].advance(
            y, 0.0, t_end, 0.0, tol, tol, fparams, iparams, 10**6, counters
        )
        assert status == STATUS_OK and t_reached == t_end and h_next > 0
        errors.append(np.abs(y - ref).max())
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0)
    assert fitted_slope(tolerances, errors) == pytest.approx(1.0, abs=0.15), errors
    # and the error stays within a modest multiple of the tolerance (|y| <= 0.7 here)
    assert np.all(errors < 10 * tolerances)


def test_predictive_factor_follows_a_geometric_trend_of_the_error_constant():
    """With err_n = C_n h_n^q and C_{n+1} = g C_n, Gustafsson's proposal lands on the
    step whose error is SAFETY^q under C_{n+1} (the standard proposal would use C_n)."""
    q = 4.0
    c_prev, growth = 5.0e7, 1.7
    c_now, c_next = c_prev * growth, c_prev * growth**2
    h_prev, h_now = 1.0e-2, 9.0e-3
    err_prev, err_now = c_prev * h_prev**q, c_now * h_now**q
    fac = _common.predictive_factor(err_now, err_prev, h_now, h_prev, 1.0 / q)
    assert c_next * (fac * h_now) ** q == pytest.approx(_common.SAFETY**q, rel=1e-12)
    # a constant error constant: the two proposals agree
    fac_flat = _common.predictive_factor(c_now * h_now**q, c_now * h_prev**q, h_now, h_prev, 0.25)
    assert fac_flat == pytest.approx(_common.step_factor(c_now * h_now**q, 0.25), rel=1e-12)
    # bounded like the standard proposal
    assert _common.predictive_factor(1e-8, 1.0, 1.0, 1.0, 0.25) == _common.FAC_MAX
    assert _common.predictive_factor(1e3, 1e-2, 1.0, 1.0, 0.25) == _common.FAC_MIN


def test_accepted_step_factor_combines_the_proposals():
    fac = 3.0
    # no previous accepted step (h_prev = 0): the standard proposal stands
    assert _common.accepted_step_factor(fac, 0.1, 0.5, 1e-2, 0.0, False, 0.25) == fac
    # with one: the smaller of the two proposals
    pred = _common.predictive_factor(0.1, 0.5, 1e-2, 2e-2, 0.25)
    got = _common.accepted_step_factor(fac, 0.1, 0.5, 1e-2, 2e-2, False, 0.25)
    assert got == min(fac, pred)
    # right after a rejection the step may not grow
    assert _common.accepted_step_factor(fac, 0.1, 0.5, 1e-2, 0.0, True, 0.25) == 1.0
    assert _common.accepted_step_factor(0.7, 0.1, 0.5, 1e-2, 0.0, True, 0.25) == 0.7


def test_step_attempt_lands_on_the_end_and_reports_limits():
    ok, collapse, limit = STATUS_OK, _common.STATUS_STEP_COLLAPSE, STATUS_MAX_STEPS
    assert _common.step_attempt(1.0, 2.0, 0.25, 0, 10) == (ok, 0.25, False)
    # a step past the end, or short of it by less than round-off, lands on it exactly
    assert _common.step_attempt(1.0, 2.0, 4.0, 0, 10) == (ok, 1.0, True)
    below = 1.0 - 0.5 * _common.min_step(2.0)
    status, h_try, last = _common.step_attempt(1.0, 2.0, below, 0, 10)
    assert (status, last) == (ok, True) and 1.0 + h_try == 2.0
    # the step limit counts attempts, and hands the controller's step back
    assert _common.step_attempt(1.0, 2.0, 0.25, 10, 10) == (limit, 0.25, False)
    # a step that would not change t
    tiny = 0.5 * _common.min_step(1.0)
    assert _common.step_attempt(1.0, 2.0, tiny, 0, 10)[:2] == (collapse, tiny)


def test_first_step_moves_the_state_by_the_requested_fraction_of_tolerances():
    fparams, iparams, y0, _, _ = convergence_problem(1e5)
    f0 = np.empty_like(y0)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, h = _common.first_step(0.1, y0, f0, 1e-6, 1e-6, 1e-3, fparams, iparams, counters)
    assert status == STATUS_OK and counters[C_RHS] == 1
    f = np.empty_like(y0)
    rhs(0.1, y0, fparams, iparams, f)
    assert np.array_equal(f0, f)
    assert _common.error_norm(h * f, y0, y0, 1e-6, 1e-6) == pytest.approx(1e-3, rel=1e-12)
    bad = y0.copy()
    bad[3] = np.nan
    status, h = _common.first_step(0.1, bad, f0, 1e-6, 1e-6, 1e-3, fparams, iparams, counters)
    assert (status, h) == (_common.STATUS_NOT_FINITE, 0.0)


@pytest.mark.parametrize("method", ["rodas3", "rodas4"])
def test_few_steps_are_rejected_on_the_paper_filament(method):
    """Over the first period of the paper's filament (N = 256, mubar 3.35e5) the error
    constant swings with the reversing flow and the buckling; with the predictive
    controller 2-3 % of the steps are rejected (the standard controller alone: 8.5 %
    for rodas4 at tolerance 5e-7)."""
    scene = Scene().replace({"filament.mubar": 3.35e5})
    fparams, iparams = scene.packed()
    y = initial_positions(scene).ravel()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    period = scene.derived().period
    status, _, _ = METHODS[method].advance(
        y, 0.0, period, 0.0, 5e-7, 5e-7, fparams, iparams, 10**6, counters
    )
    assert status == STATUS_OK
    assert counters[C_REJECTED] <= 0.04 * counters[C_STEPS], counters


# --------------------------------------------------------------------------
# the advance contract
# --------------------------------------------------------------------------


@pytest.mark.parametrize("method", NATIVE)
def test_advance_contract(method):
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    advance = METHODS[method].advance
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, h_next, t_reached = advance(
        y, 0.0, t_end, 0.0, 1e-6, 1e-6, fparams, iparams, 10**6, counters
    )
    assert status == STATUS_OK
    assert t_reached == t_end  # exactly, not to round-off
    assert np.isfinite(h_next) and h_next > 0
    assert counters[C_STEPS] > 0 and counters[C_RHS] > 0
    assert not np.array_equal(y, y0)  # integrated in place
    # splitting the interval and passing h_next on continues the same integration
    y2 = y0.copy()
    counters2 = np.zeros(N_COUNTERS, dtype=np.int64)
    _, h_mid, _ = advance(y2, 0.0, 0.5 * t_end, 0.0, 1e-6, 1e-6, fparams, iparams, 10**6, counters2)
    advance(y2, 0.5 * t_end, t_end, h_mid, 1e-6, 1e-6, fparams, iparams, 10**6, counters2)
    assert np.abs(y2 - y).max() < 1e-4  # both within a few tolerances of the truth
    assert counters2[C_STEPS] <= counters[C_STEPS] + 3
    # the step limit is reported, with the time reached
    y3 = y0.copy()
    status, _, t_reached = advance(y3, 0.0, t_end, 0.0, 1e-6, 1e-6, fparams, iparams, 1, counters)
    assert status == STATUS_MAX_STEPS and 0.0 < t_reached < t_end


# --------------------------------------------------------------------------
# the tangent block of the Rosenbrock step loop
# --------------------------------------------------------------------------


@pytest.mark.parametrize("tab", ROSENBROCK, ids=lambda t: t.name)
def test_tangent_block_leaves_the_state_path_bitwise_unchanged(tab, rng):
    """advance_with_tangents takes advance's steps bit for bit: the same state, returned
    step and time, and counters, over a run with rejected steps (a first step of half
    the interval) and over one cut short by the step limit; a zero tangent stays zero."""
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    arrays = (tab.gamma, tab.a, tab.c, tab.m, tab.e, tab.alpha, tab.gamma_sum, tab.new_f)
    exponent = 1.0 / tab.error_order
    for max_steps, expected in ((10**6, STATUS_OK), (7, STATUS_MAX_STEPS)):
        runs = []
        for n_vectors in (0, 3):
            y = y0.copy()
            vectors = rng.normal(size=(n_vectors, y0.size))
            if n_vectors:
                vectors[1] = 0.0
            counters = np.zeros(N_COUNTERS, dtype=np.int64)
            result = rosenbrock.advance_with_tangents(
                y, vectors, 0.0, t_end, 0.5 * t_end, 1e-7, 1e-7, fparams, iparams, max_steps,
                counters, *arrays, W_LOCAL, exponent,
            )  # fmt: skip
            runs.append((result, y.tobytes(), counters.tolist(), vectors))
        (plain, y_plain, c_plain, _), (tangent, y_tangent, c_tangent, vectors) = runs
        assert plain[0] == expected
        assert tangent == plain
        assert y_tangent == y_plain
        assert c_tangent == c_plain
        assert c_plain[C_REJECTED] > 0
        assert np.all(vectors[1] == 0.0) and np.all(np.isfinite(vectors))
        assert np.abs(vectors[0]).max() > 0.0
    # advance is the loop without tangents
    y = y0.copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    result = rosenbrock.advance(
        y, 0.0, t_end, 0.5 * t_end, 1e-7, 1e-7, fparams, iparams, 7, counters, *arrays,
        W_LOCAL, exponent,
    )  # fmt: skip
    assert (result, y.tobytes(), counters.tolist()) == (plain, y_plain, c_plain)


# --------------------------------------------------------------------------
# auto, the default
# --------------------------------------------------------------------------


def test_auto_runs_the_method_it_resolves_to():
    """auto is ndf with a history, rodas4 without one, ros34pw2 with Rotne-Prager drag:
    to the bit the same states and counters as calling those methods."""
    from filsim.integrate import bdf, resolve_method

    assert Scene().integrator.method == "auto"
    fparams, iparams, y0, t_end, _ = convergence_problem(1e4)
    rpy = Scene.from_dict(CONVERGENCE_SCENE).replace({"fluid.drag": "rotne_prager"})
    rpy_fparams, rpy_iparams = rpy.packed()
    cases = [
        ("local", fparams, iparams, True),
        ("local", fparams, iparams, False),
        ("rotne_prager", rpy_fparams, rpy_iparams, False),
    ]
    for drag, fp, ip, with_history in cases:
        name = resolve_method("auto", drag, with_history)
        results = []
        for method in ("auto", name):
            y = y0.copy()
            counters = np.zeros(N_COUNTERS, dtype=np.int64)
            extra = (bdf.new_history(y.size),) if with_history else ()
            for t0, t1 in ((0.0, 0.5 * t_end), (0.5 * t_end, t_end)):
                status, _, _ = METHODS[method].advance(
                    y, t0, t1, 0.0, 1e-6, 1e-6, fp, ip, 10**6, counters, *extra
                )
                assert status == STATUS_OK
            results.append((y, counters))
        np.testing.assert_array_equal(results[0][0], results[1][0])
        np.testing.assert_array_equal(results[0][1], results[1][1])
    assert resolve_method("rodas3", "rotne_prager") == "rodas3"


def test_a_run_records_what_auto_resolved_to(tmp_path):
    from filsim.io import read_dataset, run_to_dataset, write_dataset
    from filsim.simulate import simulate

    scene = Scene.from_dict(CONVERGENCE_SCENE).replace({"record.periods": 1})
    result = simulate(scene)
    assert result.extra_attrs["integrator.method_resolved"] == "ndf"
    path = write_dataset(run_to_dataset(result), tmp_path / "run.nc")
    ds = read_dataset(path)
    assert ds.attrs["integrator.method"] == "auto"
    assert ds.attrs["integrator.method_resolved"] == "ndf"
    rpy = simulate(scene.replace({"fluid.drag": "rotne_prager"}))
    assert rpy.extra_attrs["integrator.method_resolved"] == "ros34pw2"
