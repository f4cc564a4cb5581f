"""Tests of filsim.cycles (and filsim.tangent): the Newton–Krylov-hookstep cycle solver.

The solver is tested on maps whose orbits are known in closed form (logistic
period 3 from the roots of f^3(x) - x, Hénon fixed points and 2-cycle from their
formulas), on a map without a fixed point (a recorded failure, not
garbage), and on the filament's straight fixed point against an independent dense
finite-difference Jacobian.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from filsim import shape
from filsim.io import read_dataset, scene_attrs, write_dataset
from filsim.orbits.maps import IteratedMap, MapError, ShapeMap, fd_jvp
from filsim.orbits.newton import newton_krylov_hookstep
from filsim.orbits.picard import newton_picard
from filsim.orbits.search import (
    closest_returns,
    cycles_dataset,
    deduplicate,
    find_cycles,
    recurrence_seeds,
    same_orbit,
)
from filsim.orbits.sharkovskii import leading_period, sharkovskii_key, sharkovskii_sorted
from filsim.orbits.shooting import (
    CycleResult,
    floquet_multipliers,
    minimal_period,
    periodic_orbit,
    segment_lengths,
)
from filsim.scene import Scene
from filsim.strobe import period_map, phase_map, tangent_period_map

R_LOGISTIC = 3.83
HENON_A, HENON_B = 1.4, 0.3


# --------------------------------------------------------------------------
# maps with known orbits
# --------------------------------------------------------------------------


def logistic_map(with_derivative: bool = True) -> IteratedMap:
    r = R_LOGISTIC
    return IteratedMap(
        lambda x: r * x * (1.0 - x),
        (lambda x, v: r * (1.0 - 2.0 * x) * v) if with_derivative else None,
    )


def henon_map() -> IteratedMap:
    a, b = HENON_A, HENON_B
    return IteratedMap(
        lambda x: np.array([1.0 - a * x[0] ** 2 + x[1], b * x[0]]),
        lambda x, v: np.array([-2.0 * a * x[0] * v[0] + v[1], b * v[0]]),
    )


def logistic_period3_roots() -> np.ndarray:
    """Real roots of f^3(x) - x that are not fixed points: the points of both 3-cycles."""
    f = Polynomial([0.0, R_LOGISTIC, -R_LOGISTIC])
    roots = (f(f(f)) - Polynomial([0.0, 1.0])).roots()
    real = np.sort(roots[np.abs(roots.imag) < 1e-9].real)
    fixed = np.array([0.0, 1.0 - 1.0 / R_LOGISTIC])
    keep = np.array([np.min(np.abs(x - fixed)) > 1e-6 for x in real])
    return real[keep]


def test_logistic_period3_matches_polynomial_roots():
    """From a poor guess the hookstep solver finds a 3-cycle; its points are 3 of the
    6 real non-fixed roots of f^3(x) - x, closed under f, multiplier = prod f'(x_k)."""
    roots = logistic_period3_roots()
    assert roots.size == 6  # two 3-cycles at r = 3.83 (one stable, one unstable)
    res = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14)
    assert res.success, res.message
    assert res.period == 3 and res.solved_period == 3
    residual = abs(logistic_map().step(res.z_star, 3)[0] - res.z_star[0])
    assert residual < 1e-12
    pts = res.orbit.ravel()
    for x in pts:
        assert np.min(np.abs(roots - x)) < 1e-10
    assert np.allclose(np.sort(R_LOGISTIC * pts * (1 - pts)), np.sort(pts), atol=1e-12)
    multiplier = np.prod(R_LOGISTIC * (1 - 2 * pts))
    assert res.floquet.shape == (1,)
    assert res.floquet[0] == pytest.approx(multiplier, rel=1e-9)


def test_logistic_both_three_cycles_found_from_the_roots_neighbourhood():
    """Starting next to each root converges to the cycle through it: both cycles found."""
    roots = logistic_period3_roots()
    found = [periodic_orbit(logistic_map(), np.array([x + 1e-3]), 3, tol=1e-14) for x in roots]
    assert all(r.success for r in found)
    unique = deduplicate(found)
    assert len(unique) == 2
    stable = [u for u in unique if abs(u.floquet[0]) < 1]
    assert len(stable) == 1  # the attracting 3-cycle of the window near r = 3.83


def test_period6_solve_reduces_to_minimal_period3():
    """A period-6 solve started on the 3-cycle is the 3-cycle traversed twice."""
    x = np.array([0.5])
    for _ in range(500):  # fall onto the attracting 3-cycle
        x = logistic_map().step(x)
    res = periodic_orbit(logistic_map(), x + 1e-4, 6, tol=1e-13)
    assert res.success, res.message
    assert res.solved_period == 6 and res.period == 3
    assert res.orbit.shape == (3, 1)
    assert "minimal period 3" in res.message


def test_henon_fixed_points_match_formula():
    """Both fixed points: x = (-(1-b) +- sqrt((1-b)^2 + 4a)) / 2a, y = b x."""
    a, b = HENON_A, HENON_B
    disc = math.sqrt((1 - b) ** 2 + 4 * a)
    for sign in (1.0, -1.0):
        x = (-(1 - b) + sign * disc) / (2 * a)
        exact = np.array([x, b * x])
        res = periodic_orbit(henon_map(), exact + np.array([0.05, -0.03]), 1, tol=1e-14)
        assert res.success, res.message
        assert np.allclose(res.z_star, exact, rtol=0, atol=1e-13)
        # multipliers: eigenvalues of the analytic Jacobian at the fixed point
        jac = np.array([[-2 * a * x, 1.0], [b, 0.0]])
        expected = np.sort_complex(np.linalg.eigvals(jac))
        assert np.allclose(np.sort_complex(res.floquet), expected, atol=1e-12)


def test_henon_two_cycle_matches_formula():
    """The 2-cycle: x0 + x1 = (1-b)/a and x0^2 + x1^2 = (2 - (1-b)(x0+x1))/a."""
    a, b = HENON_A, HENON_B
    s = (1 - b) / a
    sq = (2 - s * (1 - b)) / a
    q = (s * s - sq) / 2
    x0, x1 = np.roots([1.0, -s, q]).real
    exact = np.array([[x0, b * x1], [x1, b * x0]])
    res = periodic_orbit(henon_map(), exact[0] + np.array([0.03, 0.02]), 2, tol=1e-14)
    assert res.success, res.message
    assert res.period == 2
    assert same_orbit(res.orbit, exact, tol=1e-12)
    # multiple shooting from both (perturbed) points gives the same orbit
    ms = periodic_orbit(henon_map(), exact + 0.02, 2, tol=1e-14)
    assert ms.success and ms.shooting_points.shape == (2, 2)
    assert same_orbit(ms.orbit, exact, tol=1e-12)
    # multipliers of DP^2 = J(x1) J(x0)
    jacs = [np.array([[-2 * a * p[0], 1.0], [b, 0.0]]) for p in exact]
    expected = np.sort_complex(np.linalg.eigvals(jacs[1] @ jacs[0]))
    assert np.allclose(np.sort_complex(res.floquet), expected, atol=1e-10)


def test_finite_difference_jvp_and_multiple_shooting_logistic():
    """No derivative given: forward differences of the residual, 3 shooting points."""
    res = periodic_orbit(logistic_map(False), np.array([0.5]), 3, n_shoot=3, tol=1e-13)
    assert res.success, res.message
    assert res.shooting_points.shape == (3, 1)
    exact = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14)
    assert same_orbit(res.orbit, exact.orbit, tol=1e-12)


def test_condensed_and_block_shooting_agree_logistic():
    """Three shooting points: the step condensed onto the first point (default) and
    GMRES on the whole block-cyclic system converge to the same 3-cycle."""
    condensed = periodic_orbit(logistic_map(), np.array([0.5]), 3, n_shoot=3, tol=1e-14)
    block = periodic_orbit(logistic_map(), np.array([0.5]), 3, n_shoot=3, tol=1e-14, condense=False)
    assert condensed.success and block.success, (condensed.message, block.message)
    assert same_orbit(condensed.orbit, block.orbit, tol=1e-12)
    roots = logistic_period3_roots()
    for x in condensed.orbit[:, 0]:
        assert np.abs(roots - x).min() < 1e-10  # the polynomial roots are good to ~1e-11


def test_coarse_map_then_accurate_map():
    """A slightly wrong map (r off by 1e-4, like a looser integrator tolerance) takes
    Newton near the 3-cycle; the accurate map finishes on its own orbit."""
    coarse = IteratedMap(lambda x: (R_LOGISTIC + 1e-4) * x * (1.0 - x))
    exact = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14)
    res = periodic_orbit(
        logistic_map(), np.array([0.5]), 3, tol=1e-14, coarse_map=coarse, coarse_tol=1e-3
    )
    assert res.success, res.message
    assert same_orbit(res.orbit, exact.orbit, tol=1e-12)
    assert len(res.history) > len(exact.history) - 2  # both stages are in the history
    # a coarse map that fails everywhere still leaves the accurate stage its iterations
    broken = IteratedMap(lambda x: x + 1.0)
    res = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14, coarse_map=broken)
    assert res.success, res.message


def test_inexact_jacobian_map_converges_on_the_accurate_map():
    """Newton with the derivative of a slightly wrong map (r off by 1e-4, like the
    tangent of a looser integrator tolerance) still converges, linearly, to the
    accurate map's orbit: the residual is the accurate map's."""
    r_off = R_LOGISTIC + 1e-4
    jac = IteratedMap(lambda x: r_off * x * (1.0 - x), lambda x, v: r_off * (1.0 - 2.0 * x) * v)
    exact = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14)
    res = periodic_orbit(logistic_map(), np.array([0.5]), 3, tol=1e-14, jvp_map=jac, max_iter=60)
    assert res.success, res.message
    assert same_orbit(res.orbit, exact.orbit, tol=1e-12)
    f3 = logistic_map().step(res.z_star, 3)
    assert abs(f3[0] - res.z_star[0]) <= 1e-14 * abs(res.z_star[0])
    # the slightly wrong map's own orbit is 1e-5 away: the solve did not land there
    own = periodic_orbit(jac, exact.z_star, 3, tol=1e-14)
    assert not same_orbit(own.orbit, exact.orbit, tol=1e-8)


def slow_curved_map(eps: float = 1e-3) -> IteratedMap:
    """Stable fixed point at 0 with a slow direction s (multiplier 1 - eps) and a fast
    one q (0.3) relaxing to the curved manifold q = s^2."""
    return IteratedMap(
        lambda x: np.array([(1.0 - eps) * x[0], 0.3 * (x[1] - x[0] ** 2) + x[0] ** 2]),
        lambda x, v: np.array([(1.0 - eps) * v[0], 0.3 * v[1] + 1.4 * x[0] * v[0]]),
    )


def test_relaxed_trial_points_converge_a_slow_curved_fixed_point():
    """Newton's full step along the slow direction (length s) leaves a fast residual
    0.7 s^2 >> eps s, so the trust region crawls at steps ~ eps; relaxing each trial
    point by 5 turns of the map damps it by 0.3^5 and Newton converges in a few
    iterations. Both solve the same equations: the fixed point is 0."""
    fmap = slow_curved_map()
    x0 = np.array([0.1, 0.01])
    plain = periodic_orbit(fmap, x0, 1, tol=0.0, max_iter=12, floquet=0)
    res = periodic_orbit(fmap, x0, 1, tol=0.0, max_iter=12, floquet=0, relax_periods=5)
    assert not plain.success
    assert abs(plain.z_star[0]) > 1e-2  # crawled less than 90 % of the way
    # tol = 0 with |x| -> 0: judge by the absolute residual history instead
    assert res.history[-1] < 1e-12 < plain.history[-1]
    assert np.abs(res.z_star).max() < 1e-10
    assert len([h for h in res.history if h > 1e-12]) <= 6


def test_newton_picard_converges_the_slow_curved_fixed_point():
    """Newton on the slow direction (exact: s -> (1 - eps) s is linear) and the map's
    own contraction (0.3) on the fast one. Full steps along the slow direction leave a
    fast residual 0.7 s^2 above the slow one eps s removed (the curvature), so no
    step lowers |F| for a while; taking the step all the same (below ``max_growth``)
    lets the contraction damp it, and |F| falls by the fast multiplier 0.3 per
    iteration down to round-off. With a strict decrease test it crawls."""
    fmap = slow_curved_map()
    x0 = np.array([0.1, 0.01])
    res = newton_picard(fmap, x0, 1, tol=0.0, max_iter=40, n_basis=1)
    h = np.array(res.history)
    assert np.abs(res.x).max() < 1e-15
    assert h[-1] < 1e-17
    assert max(h) <= 100 * h[0]
    ratios = h[-10:] / h[-11:-1]
    assert ratios == pytest.approx(0.3, rel=1e-3)
    strict = newton_picard(fmap, x0, 1, tol=0.0, max_iter=40, n_basis=1, max_growth=1.0)
    assert strict.history[-1] > 1e6 * h[-1]


def unstable_linear_quadratic_map(n=30, seed=3):
    """``f(x) = x* + A (x - x*) + 0.5 |x - x*|^2 b`` on R^n with known multipliers
    (eigenvalues of A): 1.8 (unstable), 0.995 (slow), -0.9, then 0.4 ... 0.05."""
    rng = np.random.default_rng(seed)
    lam = np.concatenate([[1.8, 0.995, -0.9], np.linspace(0.4, 0.05, n - 3)])
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = q @ np.diag(lam) @ q.T
    x_star = rng.standard_normal(n)
    b = rng.standard_normal(n) / math.sqrt(n)

    def f(x):
        d = x - x_star
        return x_star + a @ d + 0.5 * (d @ d) * b

    def df(x, v):
        return a @ v + ((x - x_star) @ v) * b

    return IteratedMap(f, df), x_star, lam


def test_newton_picard_handles_an_unstable_and_a_slow_direction():
    """With the 3 dominant directions (1.8, 0.995, -0.9) in the Newton part (ARPACK,
    n = 30 > the dense limit) the rest is the flow's contraction, whose spectral radius
    0.4 bounds the ratio of successive residuals near the fixed point; the plain fixed
    point iteration diverges along 1.8."""
    fmap, x_star, lam = unstable_linear_quadratic_map()
    x0 = x_star + 1e-2 * np.random.default_rng(0).standard_normal(x_star.size)
    res = newton_picard(fmap, x0, 1, tol=1e-13, max_iter=40, n_basis=3)
    assert res.success, res.message
    assert np.linalg.norm(res.x - x_star) <= 1e-11 * np.linalg.norm(x_star)
    h = np.array(res.history)
    tail = h[2:] / h[1:-1]
    assert tail.max() <= 0.4 * 1.25, tail  # 25 % over the radius: the basis is approximate
    assert np.linalg.norm(fmap.step(x0, 20) - x_star) > 1.0  # fixed-point iteration escapes


def test_newton_picard_converges_onto_a_family_of_fixed_points():
    """(x0, x1) -> (x0, 0.5 x1): every (c, 0) is fixed, multiplier exactly 1 along the
    family. I - S is singular there; the least-squares step keeps x0 and converges."""
    fmap = IteratedMap(
        lambda x: np.array([x[0], 0.5 * x[1]]), lambda x, v: np.array([v[0], 0.5 * v[1]])
    )
    res = newton_picard(fmap, np.array([0.3, 0.2]), 1, tol=1e-14, n_basis=2)
    assert res.success, res.message
    assert res.n_iter == 1  # the map is linear: one Newton step
    assert res.x[0] == pytest.approx(0.3, abs=1e-14)
    assert abs(res.x[1]) <= 1e-14


@dataclasses.dataclass(frozen=True)
class _HalfPeriodMap:
    """A map given by its half-period step ``half`` (two steps per period), as
    find_cycles sees :class:`ShapeMap` with ``steps_per_period = 2``."""

    half: IteratedMap
    steps_per_period: int = 2
    has_jvp: bool = True
    fd_noise: float = 1e-16

    def with_steps_per_period(self, steps):
        if steps == 2:
            return self
        return IteratedMap(lambda x: self.half.step(x, 2), lambda x, v: self.half.jvp(x, v, 2))

    def step(self, x, n=1, start=0):
        return self.half.step(x, n)

    def jvp(self, x, v, n=1, start=0):
        return self.half.jvp(x, v, n)

    def difference(self, a, b):
        return self.half.difference(a, b)

    def normalize(self, x):
        return self.half.normalize(x)


def test_find_cycles_hands_a_stalled_period_end_stage_to_newton_picard():
    """The slow curved map (centred at (1, 1), so that relative residuals mean something)
    at half steps: the period-end hookstep (3 iterations) does not converge;
    Newton-Picard from its iterate does, and the result carries the work of both
    stages."""
    base, centre = slow_curved_map(eps=5e-4), np.array([1.0, 1.0])
    fmap = _HalfPeriodMap(
        IteratedMap(
            lambda x: centre + base.func(x - centre), lambda x, v: base.derivative(x - centre, v)
        )
    )
    period_map = fmap.with_steps_per_period(1)
    states = [centre + np.array([0.1, 0.01])]
    for _ in range(30):
        states.append(period_map.step(states[-1]))
    # the same seed and period-end stage each time; only the later stages differ
    search = functools.partial(
        find_cycles, fmap, np.array(states), 1, 1.0, max_per_period=1, tol=1e-12, first_iter=3
    )
    results, unique = search(floquet=2, picard_iter=30, picard_basis=1)
    assert len(results) == 1 and len(unique) == 1
    r = results[0]
    assert r.success, r.message
    assert "Newton-Picard" in r.message
    assert np.abs(r.z_star - centre).max() < 1e-10
    assert r.n_iter > 3  # the period-end stage's 3 iterations are counted
    # multipliers of the period map (two half steps): (1 - eps)^2 and 0.3^2
    assert sorted(np.abs(r.floquet)) == pytest.approx([0.09, (1 - 5e-4) ** 2], rel=1e-9)
    without, _ = search(floquet=0)
    assert "Newton-Picard" not in without[0].message
    # a Newton-Picard stage that fails is reported in the log too, with its residual
    lines = []
    short, _ = search(floquet=0, picard_iter=1, picard_basis=1, progress=lines.append)
    assert any(line.strip().startswith("-> failed (Newton-Picard): residual") for line in lines)
    assert "Newton-Picard" not in short[0].message  # converged later, at the inner points


def test_newton_gives_up_when_the_residual_stalls():
    """F(x) = x^2 + 1 has no real root: |F| creeps towards its minimum 1; with
    ``stall_iter`` Newton stops once 3 iterations brought less than a 2x decrease,
    and says so, rather than using all its iterations."""
    res_all = newton_krylov_hookstep(
        lambda x: x**2 + 1.0, np.array([3.0]), jvp=lambda x, v: 2 * x * v, max_iter=40
    )
    res = newton_krylov_hookstep(
        lambda x: x**2 + 1.0,
        np.array([3.0]),
        jvp=lambda x, v: 2 * x * v,
        max_iter=40,
        stall_iter=3,
    )
    assert not res.success and not res_all.success
    assert "stalled" in res.message
    assert 3 <= res.n_iter < res_all.n_iter
    h = res.history
    assert h[-1] > 0.5 * h[-4]
    assert all(h[k] <= 0.5 * h[k - 3] for k in range(3, len(h) - 1))
    # a seed that stalls on the coarse map is not handed to the accurate map
    calls = {"accurate": 0}

    def accurate(x):
        calls["accurate"] += 1
        return x + 1.0 + 0.1 * np.sin(x)

    nofix = IteratedMap(lambda x: x + 1.0 + 0.1 * np.sin(x))
    orbit = periodic_orbit(
        IteratedMap(accurate), np.array([0.3]), 1, coarse_map=nofix, stall_iter=3, max_iter=30
    )
    assert not orbit.success and "stalled" in orbit.message
    assert calls["accurate"] == 0 and orbit.n_iter < 30
    # converging problems are not cut short
    ok = newton_krylov_hookstep(
        np.arctan, np.array([3.0]), jvp=lambda x, v: v / (1 + x**2), atol=1e-14, stall_iter=2
    )
    assert ok.success, ok.message


def test_hookstep_rescues_overshooting_newton():
    """F = arctan: plain Newton diverges from |x0| > 1.39, the trust region does not."""
    res = newton_krylov_hookstep(
        np.arctan, np.array([3.0]), jvp=lambda x, v: v / (1 + x**2), atol=1e-14
    )
    assert res.success, res.message
    assert abs(res.x[0]) < 1e-14
    assert res.residual_norm < 1e-14
    # plain Newton from the same point runs away
    x = 3.0
    for _ in range(3):
        x = x - math.atan(x) * (1 + x * x)
    assert abs(x) > 100


def test_map_without_fixed_point_records_failure():
    """x -> x + 1 + 0.1 sin x has |f(x) - x| >= 0.9: the failure is recorded, with
    the last (finite) residual, never reported as converged."""
    nofix = IteratedMap(lambda x: x + 1.0 + 0.1 * np.sin(x))
    res = periodic_orbit(nofix, np.array([0.3]), 1, tol=1e-9, max_iter=30)
    assert not res.success
    assert res.message
    assert np.isfinite(res.residual_norm)
    absolute = abs(nofix.step(res.z_star)[0] - res.z_star[0])
    assert absolute >= 0.9 - 1e-12
    assert res.residual_norm == pytest.approx(absolute / abs(res.z_star[0]), rel=1e-6)
    assert res.orbit.shape[0] == 0 and res.floquet.size == 0
    ds = cycles_dataset([res])
    assert int(ds["success"][0]) == 0
    assert np.all(np.isnan(ds["state"].values))


def test_undefined_map_at_guess_is_a_failure():
    def bad(x):
        raise MapError("integration failed")

    res = periodic_orbit(IteratedMap(bad), np.array([0.1]), 1)
    assert not res.success and "undefined" in res.message


# --------------------------------------------------------------------------
# post-processing on synthetic orbits
# --------------------------------------------------------------------------


def test_minimal_period_on_synthetic_orbits(rng):
    base = rng.normal(size=(3, 4))
    assert minimal_period(np.vstack([base, base])) == 3
    assert minimal_period(np.vstack([base, base + 1e-9])) == 3
    assert minimal_period(np.vstack([base, base + 1e-3])) == 6
    assert minimal_period(np.tile(base[:1], (4, 1))) == 1
    assert minimal_period(base) == 3
    # with angles: 2 pi apart is the same point

    def wrapped(a, b):
        return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi

    assert minimal_period(np.vstack([base, base + 2 * np.pi])) == 6
    assert minimal_period(np.vstack([base, base + 2 * np.pi]), difference=wrapped) == 3


def test_same_orbit_and_deduplicate(rng):
    orbit = rng.normal(size=(4, 3))
    shifted = np.roll(orbit, 2, axis=0)
    assert same_orbit(orbit, shifted)
    assert same_orbit(orbit, shifted + 1e-10)
    assert not same_orbit(orbit, shifted + 1e-3)
    assert not same_orbit(orbit, orbit[:2])
    shift = np.array([0.0, 0.0, np.pi])
    assert not same_orbit(orbit, shifted + shift)
    assert same_orbit(orbit, shifted + shift, shifts=(-shift,))

    def result(points, success=True):
        return CycleResult(
            z_star=points[0],
            period=points.shape[0],
            residual_norm=1e-12,
            n_iter=1,
            floquet=np.empty(0, complex),
            success=success,
            message="",
            orbit=points,
        )

    other = rng.normal(size=(4, 3))
    results = [
        result(orbit),
        result(shifted),
        result(other),
        result(orbit[:2]),
        result(other, success=False),
    ]
    unique = deduplicate(results)
    assert len(unique) == 3
    assert unique[0] is results[0] and unique[1] is results[2] and unique[2] is results[3]


def test_sharkovskii_ordering():
    assert sharkovskii_sorted([1, 2, 4, 3, 5, 6, 10, 12, 8, 7]) == [3, 5, 7, 6, 10, 12, 8, 4, 2, 1]
    # table II, sigma = 0.75, mubar = 9.57e4
    assert sharkovskii_sorted([1, 4, 20, 22, 23, 27]) == [23, 27, 22, 20, 4, 1]
    assert leading_period([1, 2, 4, 32]) == 32
    assert leading_period([1, 16]) == 16
    assert leading_period([1, 2, 45]) == 45
    assert leading_period([]) == 0
    assert sharkovskii_key(3) < sharkovskii_key(99) < sharkovskii_key(6) < sharkovskii_key(1024)
    assert sharkovskii_key(1024) < sharkovskii_key(2) < sharkovskii_key(1)
    with pytest.raises(ValueError, match="period"):
        sharkovskii_key(0)


def test_recurrence_seeds_and_segments():
    pattern = np.array([[0.0], [1.0], [3.0]])
    n = np.arange(30)
    states = pattern[n % 3] + 0.1 * np.cos(0.5 * n)[:, None]
    seeds = recurrence_seeds(states, p_max=4, threshold=0.2)
    periods = {s.period for s in seeds}
    assert 3 in periods and 1 not in periods and 2 not in periods
    for s in seeds:
        d = abs(states[s.index + s.period, 0] - states[s.index, 0])
        assert d == pytest.approx(s.distance) and d < 0.2
    assert segment_lengths(7, 3) == [3, 2, 2]
    with pytest.raises(ValueError, match="n_shoot"):
        segment_lengths(2, 3)


def test_find_cycles_on_logistic_trajectory():
    """Seeds from an orbit on the attracting 3-cycle: periods 3 and 6 converge; all
    are one orbit of minimal period 3."""
    x = np.array([0.5])
    traj = []
    for _ in range(60):
        x = logistic_map().step(x)
        traj.append(x.copy())
    traj = np.array(traj)
    results, unique = find_cycles(logistic_map(), traj[40:], p_max=6, threshold=1e-3, tol=1e-13)
    assert {r.solved_period for r in results} == {3, 6}
    assert all(r.success for r in results)
    assert len(unique) == 1 and unique[0].period == 3
    # the duplicates reuse the first solve's multipliers instead of computing them
    reused = [r for r in results if "multipliers reused" in r.message]
    assert len(reused) == len(results) - 1
    for r in reused:
        assert np.allclose(r.floquet, results[0].floquet)
    # periods=[6] solves only the period-6 seeds
    only_six, _ = find_cycles(
        logistic_map(), traj[40:], p_max=6, threshold=1e-3, tol=1e-13, periods=[6]
    )
    assert only_six and {r.solved_period for r in only_six} == {6}


def test_closest_returns_of_a_period_three_sequence():
    """A sequence that repeats A, B, C returns exactly after 3 and 6 steps; after 1, 2,
    4, 5 its closest return is the smallest of the relative distances between its
    shapes, each divided by the norm of the earlier one. Straight shapes (norm 0) and
    lags longer than the trajectory give NaN."""
    rng = np.random.default_rng(5)
    a, b, c = rng.standard_normal((3, 7))
    shapes = np.array([a, b, c] * 4)
    got = closest_returns(shapes, 12)
    rel = lambda u, v: np.linalg.norm(v - u) / np.linalg.norm(u)  # noqa: E731
    one = min(rel(a, b), rel(b, c), rel(c, a))
    two = min(rel(a, c), rel(b, a), rel(c, b))
    assert got[2] == 0.0 and got[5] == 0.0 and got[8] == 0.0
    assert np.isclose(got[0], one) and np.isclose(got[3], one)
    assert np.isclose(got[1], two) and np.isclose(got[4], two)
    assert np.isnan(got[11])  # 12 shapes: no pair 12 apart
    assert np.isnan(closest_returns(np.zeros((5, 7)), 2)).all()


def test_cycles_dataset_round_trip(tmp_path):
    res = periodic_orbit(henon_map(), np.array([0.9, -0.1]), 2, tol=1e-14)
    fixed = periodic_orbit(henon_map(), np.array([0.6, 0.2]), 1, tol=1e-14)
    fake = CycleResult(
        z_star=np.arange(6.0),
        period=2,
        residual_norm=1e-10,
        n_iter=3,
        floquet=np.array([0.5 + 0.25j, 0.5 - 0.25j]),
        success=True,
        message="ok",
        seed_index=7,
        orbit=np.arange(12.0).reshape(2, 6),
    )
    ds = cycles_dataset([res, fixed], {"flow.sigma": 1.0})
    assert ds.sizes["cycle"] == 2 and ds.sizes["point"] == 2
    assert np.isnan(ds["state"].values[1, 1]).all()
    assert ds.attrs["cycles.leading_period"] == 2
    assert "git_revision" in ds.attrs and ds.attrs["flow.sigma"] == 1.0
    shape_ds = cycles_dataset([fake], rest_length=0.5)  # N = 4 beads
    assert np.allclose(shape_ds["curvature"].values[0, 1], [6.0 / 0.5, 7.0 / 0.5])
    assert np.allclose(shape_ds["bond_length"].values[0, 1], np.array([8.0, 9.0, 10.0]) * 0.5)
    assert shape_ds["orientation"].values[0, 1] == 11.0
    assert shape_ds["floquet_imag"].values[0, 1] == -0.25
    path = write_dataset(shape_ds, tmp_path / "cycles.nc")
    back = read_dataset(path)
    assert np.allclose(back["curvature"].values, shape_ds["curvature"].values)
    assert int(back["seed_index"][0]) == 7


def test_table2_comparison_with_the_paper(tmp_path):
    """At (1.67e6, 1) the paper lists 1,2,3,4,5,7,9,22,44; a file holding the stable
    and the unstable logistic 3-cycles and a failed seed confirms 3, misses 1 and 2
    (searched up to p_max = 3), did not search the rest, and adds nothing new."""
    from filsim.report.tables import PAPER_TABLE2, table2_comparison, write_table2_comparison

    roots = logistic_period3_roots()
    found = [periodic_orbit(logistic_map(), np.array([x]), 3, tol=1e-13) for x in roots[:2]]
    found = [r for r in found if r.success]
    assert {bool(np.max(np.abs(r.floquet)) < 1) for r in found} >= {True}
    failed = periodic_orbit(IteratedMap(lambda x: x + 1.0), np.array([0.3]), 1, max_iter=3)
    # a period-2 attempt that stopped at 1e-4: not ours, but inside the paper's 2e-2
    near = dataclasses.replace(failed, residual_norm=1e-4, period=2, solved_period=2)
    path = write_dataset(
        cycles_dataset(found + [failed, near], {"derived.mubar": 1.67e6, "flow.sigma": 1.0}),
        tmp_path / "c.nc",
    )
    (row,) = table2_comparison([path], p_max=3)
    assert row["paper"] == "1 2 3 4 5 7 9 22 44"
    assert row["ours"] == "3" and row["ours_stable"] == "3"
    assert row["confirmed"] == "3" and row["not_found"] == "1 2"
    assert row["not_searched"] == "4 5 7 9 22 44" and row["new"] == "-"
    assert row["seeds"] == len(found) + 2 and row["converged"] == len(found)
    assert failed.residual_norm > 2e-2
    assert row["near_paper_tol"] == "2" and row["best_failed_residual"] == 1e-4
    assert row["closest_return"] == "-"  # the file records none
    with_returns = (
        read_dataset(path)
        .assign(closest_return=("return_period", [0.5, np.nan, 0.0123]))
        .assign_coords(return_period=[1, 2, 3])
    )
    write_dataset(with_returns, tmp_path / "r.nc")
    (row,) = table2_comparison([tmp_path / "r.nc"], p_max=3)
    assert row["closest_return"] == "1:0.5 3:0.012"
    # the starred cells of the paper keep their star; every grid cell is in the table
    write_dataset(
        cycles_dataset([failed], {"derived.mubar": 3.35e7, "flow.sigma": 0.75}), tmp_path / "d.nc"
    )
    rows = write_table2_comparison([tmp_path / "d.nc", path], tmp_path / "t.csv", p_max=3)
    assert [r["mubar"] for r in rows] == [1.67e6, 3.35e7]
    assert rows[1]["paper"] == "1*" and rows[1]["not_found"] == "1"
    assert len(PAPER_TABLE2) == 48
    assert (tmp_path / "t.csv").read_text().splitlines()[0].startswith("mubar,sigma,paper")
    # fig. 2B puts the paper's 48 cells above the two confirmed here: a 3 at (1.67e6, 1),
    # as the paper leads there (ringed), and none at (3.35e7, 0.75)
    import matplotlib

    matplotlib.use("Agg")
    from filsim.report.figures import leading_period_figure
    from filsim.report.table2_entries import write_table2_entries

    out = [tmp_path / n for n in ("e.csv", "e.tex", "ec.csv")]
    write_table2_entries([path, tmp_path / "d.nc"], *out, p_max=3)
    fig = leading_period_figure(str(out[0]))
    paper_ax, ours_ax = fig.axes[:2]
    assert len(ours_ax.collections) == 3 and len(paper_ax.collections) == 48
    assert sorted(t.get_text() for t in ours_ax.texts) == ["3"]
    assert "3" in [t.get_text() for t in paper_ax.texts]


# --------------------------------------------------------------------------
# the filament
# --------------------------------------------------------------------------

# 16 beads in the straight phase (slowest bending multiplier about 0.16); integrator
# tolerances well below the 1e-9 target.
STRAIGHT = {
    "filament": {"n_beads": 16, "bead_diameter": 0.005, "mubar": 6.0e4},
    "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
    "integrator": {"method": "rodas4", "rtol": 1e-10, "atol": 1e-10},
}


@pytest.fixture(scope="module")
def straight_map() -> ShapeMap:
    return ShapeMap(Scene.from_dict(STRAIGHT))


def straight_z(fmap: ShapeMap, psi: float = np.pi / 2) -> np.ndarray:
    n = fmap.n_beads
    return np.concatenate([np.zeros(n - 2), np.ones(n - 1), [psi]])


def bent_z(fmap: ShapeMap, rng) -> np.ndarray:
    z = straight_z(fmap, 1.2)
    n = fmap.n_beads
    z[: n - 2] += 0.2 * rng.normal(size=n - 2)
    z[n - 2 : -1] += 1e-3 * rng.normal(size=n - 1)
    return z


def test_shape_coordinates_and_their_tangents(straight_map, rng):
    """z -> R -> z round trip, and the analytic tangents of both directions vs FD."""
    z = bent_z(straight_map, rng)
    pos = straight_map.to_positions(z)
    assert np.allclose(pos[0], 0.0)
    assert np.allclose(straight_map.from_positions(pos), z, atol=1e-14)
    dz = rng.normal(size=(2, z.size))
    eps = 1e-6
    fd = (straight_map.to_positions(z + eps * dz) - straight_map.to_positions(z - eps * dz)) / (
        2 * eps
    )
    assert np.allclose(straight_map._positions_tangent(z, dz), fd, atol=1e-8)
    dpos = rng.normal(size=(2,) + pos.shape) * 1e-2
    fd = (
        straight_map.from_positions(pos + eps * dpos)
        - straight_map.from_positions(pos - eps * dpos)
    ) / (2 * eps)
    assert np.allclose(straight_map._coords_tangent(pos, dpos), fd, atol=1e-7)


def test_tangent_map_is_period_map_and_its_derivative(straight_map, rng):
    """Same state as period_map (to rounding: same steps, the stage sums written
    differently); tangent = central differences of period_map."""
    scene = straight_map.scene
    pos = straight_map.to_positions(bent_z(straight_map, rng))
    vec = rng.normal(size=pos.shape) * 1e-2
    out, dout = tangent_period_map(scene, pos, vec, 2)
    assert np.abs(out - period_map(scene, pos, 2)).max() < 1e-12
    eps = 1e-3
    fd = (period_map(scene, pos + eps * vec, 2) - period_map(scene, pos - eps * vec, 2)) / (2 * eps)
    assert np.abs(fd - dout).max() <= 1e-6 * np.abs(dout).max()
    with pytest.raises(ValueError, match="needs one of"):
        tangent_period_map(scene.replace({"integrator.method": "cash_karp"}), pos, vec)


@pytest.mark.parametrize("method", ["rodas3", "rodas4"])
def test_tangent_map_state_is_the_period_map_bit_for_bit(straight_map, rng, method):
    """The tangents ride on period_map's own step loop: the state is period_map's (and
    phase_map's, for phase steps) exactly, not to rounding."""
    scene = straight_map.scene.replace(
        {"integrator.method": method, "integrator.rtol": 1e-8, "integrator.atol": 1e-8}
    )
    pos = straight_map.to_positions(bent_z(straight_map, rng))
    vectors = rng.normal(size=(2,) + pos.shape) * 1e-2
    out, dout = tangent_period_map(scene, pos, vectors, 2)
    assert out.tobytes() == period_map(scene, pos, 2).tobytes()
    assert dout.shape == vectors.shape and np.all(np.isfinite(dout))
    out, _ = tangent_period_map(scene, pos, vectors[0], 3, steps_per_period=4, start=1)
    assert out.tobytes() == phase_map(scene, pos, 3, 4, 1).tobytes()


def test_shape_map_jvp_tangent_vs_finite_differences(straight_map, rng):
    z = bent_z(straight_map, rng)
    v = rng.normal(size=z.size)
    tangent = straight_map.jvp(z, v)
    fd_fmap = ShapeMap(straight_map.scene, jvp_method="fd")
    forward = fd_fmap.jvp(z, v)  # eps |v| = sqrt(rtol) |z|
    assert np.linalg.norm(forward - tangent) <= 1e-4 * np.linalg.norm(tangent)
    eps = 1e-4
    central = straight_map.difference(
        straight_map.step(z + eps * v), straight_map.step(z - eps * v)
    ) / (2 * eps)
    assert np.linalg.norm(central - tangent) <= 1e-7 * np.linalg.norm(tangent)
    # a block of vectors gives the rows one at a time would
    block = straight_map.jvp(z, np.stack([v, 2 * v]))
    assert np.allclose(block[1], 2 * tangent, rtol=1e-10, atol=1e-12)
    assert np.allclose(block[0], tangent, rtol=1e-10, atol=1e-12)
    assert np.allclose(fd_jvp(straight_map, z, v), forward, rtol=1e-12, atol=1e-14)


def test_phase_steps_tangent_and_map(straight_map, rng):
    """A map of T/4 steps: its steps from a phase compose to the period map, and its
    tangent equals central differences of the same steps (started at phase 2)."""
    quarter = ShapeMap(straight_map.scene, steps_per_period=4)
    z = bent_z(straight_map, rng)
    whole = straight_map.step(z)
    assert np.abs(quarter.difference(quarter.step(z, 4), whole)).max() < 1e-8
    half = quarter.step(z, 2)
    assert np.abs(quarter.difference(quarter.step(half, 2, start=2), whole)).max() < 1e-8
    v = rng.normal(size=z.size)
    tangent = quarter.jvp(half, v, 1, start=2)
    # central differences err by O(eps^2) (truncation) plus O(rtol / eps) (the step
    # control reacting to the perturbation), balanced near rtol^(1/3) ~ 5e-4 at
    # rtol = 1e-10 with a floor ~ rtol^(2/3) ~ 2e-7 (times the map's constants)
    gaps = []
    for eps in (1e-3, 3e-4, 1e-4, 3e-5):
        central = quarter.difference(
            quarter.step(half + eps * v, 1, start=2), quarter.step(half - eps * v, 1, start=2)
        ) / (2 * eps)
        gaps.append(np.linalg.norm(central - tangent) / np.linalg.norm(tangent))
    assert min(gaps) <= 1e-6, gaps
    assert gaps[0] > 10 * min(gaps)  # the O(eps^2) branch is visible: the check can fail
    # fd JVP of a phase step uses the same phase
    forward = ShapeMap(straight_map.scene, jvp_method="fd", steps_per_period=4)
    assert np.linalg.norm(forward.jvp(half, v, 1, start=2) - tangent) <= 1e-4 * np.linalg.norm(
        tangent
    )
    with pytest.raises(ValueError, match="steps_per_period"):
        ShapeMap(straight_map.scene, steps_per_period=0)


def test_straight_fixed_point_with_shooting_inside_the_period(straight_map, rng):
    """Four shooting points per period (T/4 apart), condensed Newton: the same straight
    fixed point and multipliers as single shooting; one orbit point per period."""
    quarter = ShapeMap(straight_map.scene, steps_per_period=4)
    z0 = straight_z(straight_map)
    n = straight_map.n_beads
    z0[: n - 2] += 0.02 * rng.normal(size=n - 2)
    guess = np.stack([z0] + [quarter.step(z0, k) for k in range(1, 4)])
    res = periodic_orbit(quarter, guess, 1, tol=1e-9, floquet=3)
    assert res.success, res.message
    assert res.shooting_points.shape == (4, quarter.size)
    assert res.orbit.shape == (1, quarter.size) and res.period == 1
    assert np.abs(quarter.curvature(res.z_star)).max() * 1.28 < 1e-8
    single = periodic_orbit(straight_map, res.z_star, 1, tol=1e-9, floquet=3)
    assert np.allclose(np.abs(res.floquet), np.abs(single.floquet), atol=1e-6)
    # the period-2 solve from the same points reduces to period 1 (cut segments)
    double = periodic_orbit(quarter, np.concatenate([res.shooting_points] * 2), 2, floquet=2)
    assert double.success and double.period == 1, double.message
    assert np.allclose(np.abs(double.floquet), np.abs(single.floquet[:2]), atol=1e-6)


def test_shape_map_is_pure_and_rotation_by_pi_is_a_symmetry(straight_map, rng):
    z = bent_z(straight_map, rng)
    first = straight_map.step(z)
    straight_map.step(z + 0.01)  # another evaluation in between changes nothing
    assert np.array_equal(straight_map.step(z), first)
    (shift,) = straight_map.symmetry_shifts
    rotated = straight_map.step(z + shift)
    assert np.abs(straight_map.difference(rotated, first + shift)).max() < 1e-9


def test_straight_filament_is_a_stable_fixed_point(straight_map, rng):
    """From a bent, strained guess Newton converges to a straight fixed point. The
    straight fixed points form a family over the orientation (multiplier 1); the
    others lie inside the unit circle and match the eigenvalues of an independent
    dense finite-difference Jacobian of the period map."""
    z0 = straight_z(straight_map)
    n = straight_map.n_beads
    z0[: n - 2] += 0.02 * rng.normal(size=n - 2)
    z0[n - 2 : -1] += 1e-3 * rng.normal(size=n - 1)
    res = periodic_orbit(straight_map, z0, 1, tol=1e-9, floquet=6)
    assert res.success, res.message
    assert res.residual_norm <= 1e-9 and res.period == 1
    z = res.z_star
    step = straight_map.step(z)
    assert np.linalg.norm(straight_map.difference(step, z)) <= 1e-9 * np.linalg.norm(z)
    assert np.abs(straight_map.curvature(z)).max() * 1.28 < 1e-8  # straight
    mult = res.floquet
    assert mult.size == 6
    assert abs(mult[0] - 1.0) < 1e-6  # the orientation family
    assert np.all(np.abs(mult[1:]) < 1.0)
    assert abs(mult[1]) > 0.05  # the slowest bending mode, not round-off
    # independent estimate: dense Jacobian of the map by forward differences
    dense = ShapeMap(straight_map.scene, jvp_method="fd").jacobian(z)
    ev = np.linalg.eigvals(dense)
    ev = ev[np.argsort(-np.abs(ev))]
    assert np.allclose(mult[:2], ev[:2], atol=1e-4)
    # the neutral eigenvector is the rotation of the straight filament
    floq = floquet_multipliers(straight_map, z[None], [1], n_eig=2, dense_max=100)
    assert np.allclose(floq, mult[:2], atol=1e-8)
    rotate = np.zeros(z.size)
    rotate[-1] = 1.0
    eps = 1e-3
    tilted = straight_map.step(z + eps * rotate)
    # rotated straight filaments are fixed points too (lengths adjust at O(eps))
    assert np.abs(straight_map.difference(tilted, z + eps * rotate)).max() < 1e-4


# --------------------------------------------------------------------------
# slow: a buckled period-2 orbit at N = 32
# --------------------------------------------------------------------------


@pytest.mark.slow
def test_buckled_period2_orbit_n32():
    """N = 32, mubar = 1e6, sigma = 1: the slowly attracting buckled 2-cycle of a
    40-period run converges to |F|/|X| < 1e-9, single and double shooting."""
    from filsim.simulate import simulate

    scene = Scene.from_dict(
        {
            "filament": {"n_beads": 32, "bead_diameter": 0.005, "mubar": 1.0e6},
            "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
            "initial": {"perturbation": {"mode": 1, "amplitude": 1e-3}},
            "integrator": {"method": "rodas4", "rtol": 1e-10, "atol": 1e-10},
            "record": {"periods": 40, "samples_per_period": 0, "observables": []},
        }
    )
    fmap = ShapeMap(scene)
    states = fmap.states(simulate(scene).strobe_positions)
    res = periodic_orbit(fmap, states[-3], 2, floquet=4)
    assert res.success, res.message
    assert res.period == 2 and res.residual_norm <= 1e-9
    assert np.abs(fmap.curvature(res.orbit)).max() * 1.28 > 10  # buckled
    assert abs(res.floquet[0]) < 1.0  # attracting (slowly: about 0.98)
    # double shooting, from the orbit's two points moved off it (from the raw
    # trajectory it needs ~35 iterations: the valley along the 0.98 mode is long)
    rng = np.random.default_rng(5)
    guess = res.orbit + 1e-3 * rng.normal(size=res.orbit.shape)
    double = periodic_orbit(fmap, guess, 2, floquet=0)
    assert double.success, double.message
    assert double.shooting_points.shape == (2, fmap.size)
    assert same_orbit(res.orbit, double.orbit, tol=1e-6, difference=fmap.difference)
    # four shooting points per period, condensed: the same orbit
    quarter = ShapeMap(scene, steps_per_period=4)
    guess = np.stack([quarter.step(res.orbit[k], j) for k in range(2) for j in range(4)])
    guess += 1e-4 * rng.normal(size=guess.shape)
    phased = periodic_orbit(quarter, guess, 2, floquet=2)
    assert phased.success and phased.residual_norm <= 1e-9, phased.message
    assert same_orbit(res.orbit, phased.orbit, tol=1e-6, difference=fmap.difference)
    assert np.allclose(np.abs(phased.floquet), np.abs(res.floquet[:2]), atol=1e-4)
    attrs = scene_attrs(scene)
    ds = cycles_dataset([res, double], attrs)
    assert ds["curvature"].shape == (2, 2, 30)
    assert np.allclose(
        ds["curvature"].values[0, 0], shape.curvature(fmap.to_positions(res.orbit[0]), 1.28 / 31)
    )


def test_recurrence_seeds_skip_recurrences_of_a_divisor():
    """Near a fixed point every period recurs; with a divisor margin the period-2 and
    period-4 seeds taken there are dropped while a genuine 2-cycle's seeds are kept."""
    fixed = np.zeros((6, 1))
    two = np.array([[1.0], [2.0]] * 4) + 1e-3 * np.arange(8)[:, None]
    states = np.concatenate([fixed + 1e-6 * np.arange(6)[:, None], two])
    plain = recurrence_seeds(states, 4, threshold=0.1)
    kept = recurrence_seeds(states, 4, threshold=0.1, divisor_margin=3.0)
    assert {s.period for s in plain} == {1, 2, 3, 4}
    assert all(s.index >= 6 for s in kept if s.period == 2)
    assert any(s.period == 2 for s in kept)
    assert all(s.period != 4 for s in kept)  # the 2-cycle recurs after 2 as well
    assert [s for s in kept if s.period == 1] == [s for s in plain if s.period == 1]


def test_recurrence_seeds_accept_before_the_closest_are_taken():
    """``accept`` filters the seeds before ``max_per_period`` keeps the closest: with
    the two closest refused, the third-closest is the one kept."""
    n = np.arange(40)
    states = (0.1 * np.cos(0.9 * n) * (1.0 + 0.01 * n))[:, None]  # recurs near p = 7
    everyone = recurrence_seeds(states, 7, threshold=1.0)
    sevens = [s for s in everyone if s.period == 7]
    assert len(sevens) >= 3
    refused = {sevens[0].index, sevens[1].index}
    kept = recurrence_seeds(
        states, 7, threshold=1.0, max_per_period=1, accept=lambda s: s.index not in refused
    )
    assert [s for s in kept if s.period == 7] == [sevens[2]]
    assert recurrence_seeds(states, 7, threshold=1.0, accept=lambda s: False) == []


def test_shape_return_test_keeps_the_seeds_whose_shape_returns():
    """``seed_return``'s test: |k_{n+p} - k_n| / |k_n| below the limit, in the
    curvature's norm; no limit, no test."""
    from filsim.orbits.run_files import _shape_return_test
    from filsim.orbits.search import Seed

    shapes = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.03], [1.0, 0.0]])
    accept = _shape_return_test(shapes, 0.05)
    assert accept(Seed(2, 0, 0.0)) and not accept(Seed(1, 0, 0.0))  # 0.03 < 0.05 < 1.41
    assert not _shape_return_test(shapes, 0.02)(Seed(2, 0, 0.0))
    assert accept(Seed(3, 0, 0.0))
    assert _shape_return_test(shapes, None) is None


def test_find_cycles_with_points_inside_the_period(straight_map, rng):
    """With 4 map steps per period the search first shoots at period ends (the
    straight fixed point converges there), and with first_iter = 0 it goes straight to
    the 4 points per period; both find the same straight period-1 orbit."""
    quarter = ShapeMap(straight_map.scene, steps_per_period=4)
    z = straight_z(straight_map)
    n = straight_map.n_beads
    z[: n - 2] += 0.01 * rng.normal(size=n - 2)
    states = [z]
    for _ in range(6):
        states.append(straight_map.step(states[-1]))
    lines = []
    results, unique = find_cycles(
        quarter, np.array(states), 1, 1.0, floquet=2, progress=lines.append, max_iter=10
    )
    assert len(unique) == 1 and unique[0].period == 1
    assert unique[0].shooting_points.shape == (1, quarter.size)  # period ends only
    assert any("period-end shooting" in line for line in lines)
    inner, unique_inner = find_cycles(
        quarter, np.array(states), 1, 1.0, floquet=2, first_iter=0, max_iter=10
    )
    assert inner[0].success and inner[0].shooting_points.shape == (4, quarter.size)
    assert same_orbit(unique[0].orbit, unique_inner[0].orbit, 1e-6, quarter.difference)


def test_find_cycles_polishes_a_near_miss_with_the_accurate_jacobian():
    """A period-end stage on a wrong Jacobian (derivative 1.18x too large: Newton
    converges linearly, ratio ~0.15) stops after 6 iterations at 2e-8, within 100x of
    tol; ``polish_iter`` more iterations with the map's own derivative finish it
    quadratically at period ends, instead of going on to the inner shooting points."""

    def half(scale):
        return IteratedMap(
            lambda x: 1.0 + 0.5 * (x - 1.0) + 0.4 * (x - 1.0) ** 2,
            lambda x, v: scale * (0.5 + 0.8 * (x - 1.0)) * v,
        )

    fmap, wrong = _HalfPeriodMap(half(1.0)), _HalfPeriodMap(half(1.18))
    states = np.array([[1.0 + 2e-3], [1.0 + 2e-3]])
    options = dict(max_per_period=1, tol=1e-9, floquet=0, first_iter=6, jvp_map=wrong)
    lines_plain, lines = [], []
    plain, _ = find_cycles(fmap, states, 1, 1.0, **options, progress=lines_plain.append)
    polished, _ = find_cycles(fmap, states, 1, 1.0, **options, polish_iter=2, progress=lines.append)
    assert any("2 shooting points per period next" in line for line in lines_plain)
    r = polished[0]
    assert r.success, r.message
    assert any("polished" in line for line in lines)
    assert not any("shooting points per period next" in line for line in lines)
    assert r.residual_norm < 1e-14 < plain[0].residual_norm
    assert r.n_iter <= 6 + 2


def test_cycle_search_of_a_run_made_with_ndf_maps_with_rodas4(tmp_path):
    """The map's tangent equations follow a Rosenbrock scheme: a run made with ndf is
    searched on the same map integrated with rodas4 (the straight fixed point here)."""
    from filsim.io import read_dataset
    from filsim.orbits.run_files import cycles_run_to_file
    from filsim.scene import Scene
    from filsim.simulate import simulate_to_file

    scene = Scene.from_dict(STRAIGHT).replace(
        {"integrator.method": "ndf", "integrator.rtol": 1e-8, "integrator.atol": 1e-8}
    )
    scene = scene.replace({"record.periods": 6})
    run_path, out = tmp_path / "run.nc", tmp_path / "cycles.nc"
    simulate_to_file(scene, run_path)
    params = {
        "transient": 2, "p_max": 1, "threshold": 10.0, "max_per_period": 1, "max_iter": 8,
        "tol": 1e-9, "rtol": 1e-10, "jvp": "tangent", "floquet": 2,
    }  # fmt: skip
    cycles_run_to_file(run_path, params, out)
    ds = read_dataset(out)
    assert ds.attrs["integrator.method"] == "rodas4"
    # the trajectory's own closest return, one per searched period
    assert ds["closest_return"].dims == ("return_period",)
    assert list(ds["return_period"].values) == [1]
    assert ds.attrs["cycles.n_strobes"] == 7 - 2

    # extend_periods integrates on from the run's last state: the same trajectory as a
    # longer run, to round-off (a run's step control, an NDF history included, restarts
    # at every period end; what differs is the time offset of the join)
    extended, longer = tmp_path / "extended.nc", tmp_path / "longer.nc"
    # (jvp_rtol None, the schema's default, and a list of periods are written as attrs too)
    extra = {"p_max": 2, "extend_periods": 4, "jvp_rtol": None, "periods": [1, 2]}
    cycles_run_to_file(run_path, {**params, **extra}, extended)
    long_run = tmp_path / "long_run.nc"
    simulate_to_file(scene.replace({"record.periods": 10}), long_run)
    cycles_run_to_file(long_run, {**params, "p_max": 2}, longer)
    a, b = read_dataset(extended), read_dataset(longer)
    assert a.attrs["cycles.n_strobes"] == b.attrs["cycles.n_strobes"] == 11 - 2
    from filsim.io import read_run
    from filsim.strobe import extended_positions

    joined = extended_positions(read_run(run_path), 4, progress=False)
    # the period ends themselves (measured 9e-14 apart): the closest returns computed from
    # them are minima of ratios of small differences, which at this straight fixed point
    # move by 7e-4 relative for a 1e-13 change of the positions
    assert np.abs(joined - read_run(long_run)["position"].values).max() < 1e-12
    assert bool(ds["success"].values[0]) and ds["residual"].values[0] <= 1e-9
