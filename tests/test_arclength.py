"""Pseudo-arclength continuation and its bifurcations (filsim.orbits.arclength).

Every branch here is known in closed form:

* x -> x + r + x^2 - x^3: fixed points on r = x^3 - x^2, folds at (x, r) = (0, 0)
  and (2/3, -4/27), the multiplier 1 + 2x - 3x^2 through -1 at x = (2 + sqrt 28)/6;
* the logistic map r x (1 - x): the period-3 window's fold at r = 1 + sqrt 8; the
  fixed point 1 - 1/r (multiplier 2 - r) doubling at r = 3 into the 2-cycle
  (r + 1 +- sqrt((r - 3)(r + 1))) / 2r (multiplier 4 + 2r - r^2), which doubles at
  r = 1 + sqrt 6;
* the delayed logistic map (x, y) -> (a x (1 - y), x): the fixed point 1 - 1/a has
  the multipliers of mu^2 - mu + (a - 1), a complex pair of modulus sqrt(a - 1)
  through the unit circle at a = 2 with mu = exp(+-i pi/3).

Brackets: both ends of a located crossing are converged orbits bisected to
``locate_tol`` in arclength, so the parameter bracket is at most ``locate_tol``
wide (|d lambda/ds| <= 1); a fold's bracket is quadratic in the arclength step.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from filsim.io import read_dataset, write_dataset
from filsim.orbits.arclength import ArclengthSettings, follow_branches
from filsim.orbits.bifurcations import (
    FOLD,
    PERIOD_DOUBLING,
    TORUS,
)
from filsim.orbits.branch_data import branches_dataset
from filsim.orbits.maps import IteratedMap

LOCATE = 1e-6


def cubic(r: float) -> IteratedMap:
    return IteratedMap(lambda x: x + r + x**2 - x**3, lambda x, v: (1 + 2 * x - 3 * x**2) * v)


def logistic(r: float) -> IteratedMap:
    return IteratedMap(lambda x: r * x * (1.0 - x), lambda x, v: r * (1.0 - 2.0 * x) * v)


def delayed_logistic(a: float) -> IteratedMap:
    return IteratedMap(
        lambda z: np.array([a * z[0] * (1.0 - z[1]), z[0]]),
        lambda z, v: np.array([a * (1.0 - z[1]) * v[0] - a * z[0] * v[1], v[0]]),
    )


def kinds(branch):
    return [b.kind for b in branch.bifurcations]


def test_branch_turns_round_both_folds_of_a_cubic_and_finds_its_flip():
    """From x = -0.3 the fixed points rise in r to the fold at 0, turn back down to
    the fold at -4/27 and rise again to the period doubling: each named, bracketed,
    with its critical multiplier, and every point on r = x^3 - x^2."""
    x0 = -0.3
    settings = ArclengthSettings(bounds=(-0.5, 0.5), locate_tol=LOCATE)
    (branch,) = follow_branches(cubic, np.array([x0]), 1, x0**3 - x0**2, settings=settings)
    assert branch.message.startswith("left the bounds")
    x = np.array([p.orbit[0, 0] for p in branch.points])
    r = np.array([p.parameter for p in branch.points])
    assert np.abs(r - (x**3 - x**2)).max() < 1e-11
    assert np.all(np.diff(x) > 0)  # the branch is a graph over x: it never jumped back
    assert kinds(branch) == [FOLD, FOLD, PERIOD_DOUBLING]
    top, bottom, flip = branch.bifurcations
    exact = {id(top): 0.0, id(bottom): -4.0 / 27.0}
    for fold, x_fold in ((top, 0.0), (bottom, 2.0 / 3.0)):
        low, high = fold.parameter_bracket
        assert low <= exact[id(fold)] <= high
        assert high - low <= LOCATE**1.5  # quadratic in the step, not linear
        assert fold.point.orbit[0, 0] == pytest.approx(x_fold, abs=2 * LOCATE)
        assert abs(fold.multiplier - 1.0) <= 4 * 2 * LOCATE  # |dmu/dx| <= 2 near both
    assert top.parameter_bracket[0] >= max(r[: top.index + 1])  # a maximum of r(s)
    assert bottom.parameter_bracket[1] <= min(r[top.index + 1 : bottom.index + 1])
    x_flip = (2.0 + math.sqrt(28.0)) / 6.0
    low, high = flip.parameter_bracket
    assert low <= x_flip**3 - x_flip**2 <= high and high - low <= LOCATE
    assert flip.multiplier.real == pytest.approx(-1.0, abs=10 * LOCATE)
    # stable up to the first fold, a saddle between the folds, stable again
    stable = [p.stable for p in branch.points]
    assert all(stable[: top.index + 1]) and not any(stable[top.index + 1 : bottom.index + 1])
    assert all(stable[bottom.index + 1 : flip.index + 1])


def test_period3_window_branch_turns_at_the_fold_and_comes_back():
    """The stable 3-cycle from r = 3.835 down to the fold at 1 + sqrt 8 (multiple
    shooting, 3 points), round it, and back up past 3.835 as the unstable 3-cycle: the
    other roots of f^3(x) = x."""
    fold_r = 1.0 + math.sqrt(8.0)
    guess = logistic(3.835).step(np.array([0.5]), 2000)
    settings = ArclengthSettings(bounds=(3.82, 3.84), step=2e-3, max_step=5e-3, locate_tol=LOCATE)
    (branch,) = follow_branches(
        logistic, guess, 3, 3.835, direction=-1.0, n_shoot=3, settings=settings
    )
    assert kinds(branch) == [FOLD]
    (fold,) = branch.bifurcations
    low, high = fold.parameter_bracket
    assert low <= fold_r <= high and high - low <= LOCATE**1.5
    assert low <= fold.parameter <= high
    assert abs(fold.multiplier - 1.0) < 100 * LOCATE  # mu - 1 is linear in s at a fold
    r = np.array([p.parameter for p in branch.points])
    before, after = branch.points[: fold.index + 1], branch.points[fold.index + 1 :]
    assert all(p.stable for p in before) and not any(p.stable for p in after)
    assert r[-1] > 3.84 and min(r) > fold_r  # came back past the start
    for p in after[-3:]:
        f = Polynomial([0.0, p.parameter, -p.parameter])
        roots = (f(f(f)) - Polynomial([0.0, 1.0])).roots()
        real = roots[np.abs(roots.imag) < 1e-9].real
        assert np.min(np.abs(real - p.orbit[0, 0])) < 1e-10
        stable_cycle = logistic(p.parameter).step(np.array([0.5]), 3000)
        assert np.min(np.abs(p.orbit[:, 0] - stable_cycle[0])) > 1e-3
        assert p.floquet[0].real > 1.0 and p.minimal_period == 3


def test_period_doubling_of_the_logistic_fixed_point_is_switched_onto_the_2_cycle():
    """The fixed point's multiplier 2 - r reaches -1 at r = 3; the switch follows the
    2-cycle, which doubles in turn at 1 + sqrt 6 onto a 4-cycle."""
    settings = ArclengthSettings(bounds=(2.5, 3.47), locate_tol=LOCATE)
    branches = follow_branches(
        logistic, np.array([0.6]), 1, 2.8, settings=settings, switch_doublings=2
    )
    assert [b.period for b in branches] == [1, 2, 4]
    fixed, two, four = branches
    assert kinds(fixed) == [PERIOD_DOUBLING]
    (flip,) = fixed.bifurcations
    low, high = flip.parameter_bracket
    assert low <= 3.0 <= high and high - low <= LOCATE
    assert flip.multiplier.real == pytest.approx(-1.0, abs=LOCATE)  # 2 - r, |d/dr| = 1
    assert two.origin.startswith("period doubling of branch 0")
    for p in two.points:
        r = p.parameter
        root = math.sqrt((r - 3.0) * (r + 1.0))
        assert sorted(p.orbit[:, 0]) == pytest.approx(
            [(r + 1 - root) / (2 * r), (r + 1 + root) / (2 * r)], abs=1e-10
        )
        assert p.floquet[0].real == pytest.approx(4 + 2 * r - r * r, abs=1e-9)
        assert p.minimal_period == 2 and r > 3.0
    assert min(p.parameter for p in two.points) - 3.0 < 0.01  # it starts at the flip
    assert PERIOD_DOUBLING in kinds(two)
    second = two.bifurcations[kinds(two).index(PERIOD_DOUBLING)]
    low, high = second.parameter_bracket
    assert low <= 1.0 + math.sqrt(6.0) <= high and high - low <= LOCATE
    assert four.points and all(p.minimal_period == 4 for p in four.points)
    assert all(p.stable for p in four.points)  # the period-8 doubling is at 3.544


def test_the_switch_onto_a_doubled_branch_keeps_the_time_budget():
    """The switch's Newton solves on the doubled system count against max_time_s: with
    the budget spent, the doubled branch ends before its first try, and says so."""
    from filsim.orbits.arclength import _switch

    settings = ArclengthSettings(bounds=(2.5, 3.2), locate_tol=LOCATE)
    (fixed,) = follow_branches(logistic, np.array([0.6]), 1, 2.8, settings=settings)
    (flip,) = fixed.bifurcations
    spent = dataclasses.replace(settings, max_time_s=0.0)
    doubled = _switch(logistic, fixed, flip, 0, 1.0, spent, lambda o: float(o[0, 0]),
                      lambda line: None, settings.step)  # fmt: skip
    assert doubled.period == 2 and not doubled.points and not doubled.failures
    assert doubled.message.startswith("time budget of 0 s spent switching")
    ok = _switch(logistic, fixed, flip, 0, 1.0, settings, lambda o: float(o[0, 0]),
                 lambda line: None, settings.step)  # fmt: skip
    assert ok.points and ok.points[0].minimal_period == 2


def test_torus_bifurcation_of_the_delayed_logistic_map():
    """A complex pair of modulus sqrt(a - 1) leaves the unit circle at a = 2, at
    angle pi / 3; the fixed point is stable before and has 2 unstable multipliers
    after."""
    settings = ArclengthSettings(bounds=(1.5, 2.2), locate_tol=LOCATE)
    (branch,) = follow_branches(delayed_logistic, np.array([0.44, 0.44]), 1, 1.8, settings=settings)
    assert kinds(branch) == [TORUS]
    (torus,) = branch.bifurcations
    low, high = torus.parameter_bracket
    assert low <= 2.0 <= high and high - low <= LOCATE
    assert abs(torus.multiplier) == pytest.approx(1.0, abs=LOCATE)  # d|mu|/da = 1/2
    assert np.angle(torus.multiplier) == pytest.approx(math.pi / 3.0, abs=10 * LOCATE)
    for p in branch.points:
        a = p.parameter
        assert p.orbit[0] == pytest.approx([1 - 1 / a, 1 - 1 / a], abs=1e-12)
        assert np.abs(p.floquet) == pytest.approx([math.sqrt(a - 1)] * 2, abs=1e-12)
        assert p.n_unstable == (2 if a > 2.0 else 0)


def test_branch_points_and_neutral_saddles_are_told_apart_from_folds_and_tori():
    """x -> x + r x - x^2 along x = 0 (multiplier 1 + r, no fold: another branch x = r
    crosses) and (x, y) -> (2x, c y) (multipliers 2 and c, product 1 at c = 1/2: a
    neutral saddle, no bifurcation)."""
    crossing = follow_branches(
        lambda r: IteratedMap(lambda x: x + r * x - x**2, lambda x, v: (1 + r - 2 * x) * v),
        np.array([0.0]),
        1,
        -0.3,
        settings=ArclengthSettings(bounds=(-0.5, 0.3), locate_tol=LOCATE),
    )[0]
    assert kinds(crossing) == ["branch point"]
    low, high = crossing.bifurcations[0].parameter_bracket
    assert low <= 0.0 <= high and high - low <= LOCATE
    saddle = follow_branches(
        lambda c: IteratedMap(
            lambda z: np.array([2 * z[0], c * z[1]]), lambda z, v: np.array([2 * v[0], c * v[1]])
        ),  # fmt: skip
        np.zeros(2),
        1,
        0.3,
        settings=ArclengthSettings(bounds=(0.0, 0.7), locate_tol=LOCATE),
    )[0]
    assert kinds(saddle) == ["neutral saddle"]
    low, high = saddle.bifurcations[0].parameter_bracket
    assert low <= 0.5 <= high


def test_branches_dataset_round_trip(tmp_path):
    settings = ArclengthSettings(bounds=(2.5, 3.2), locate_tol=LOCATE)
    branches = follow_branches(
        logistic, np.array([0.6]), 1, 2.8, settings=settings, switch_doublings=1
    )
    ds = branches_dataset(branches, "r", {"map": "logistic"}, settings=settings)
    path = write_dataset(ds, tmp_path / "branches.nc")
    back = read_dataset(path)
    n_points = sum(len(b.points) for b in branches)
    assert back.sizes["point"] == n_points and back.sizes["branch"] == 2
    assert list(back["branch_period"].values) == [1, 2]
    assert back.sizes["bifurcation"] == 1
    assert str(back["bifurcation_kind"].values[0]) == PERIOD_DOUBLING
    assert back["bifurcation_low"].values[0] <= 3.0 <= back["bifurcation_high"].values[0]
    k = int(back["bifurcation_point"].values[0])
    assert back["r"].values[k] < 3.0 < back["r"].values[k + 1]
    on_two = back["point_branch"].values == 1
    assert np.all(back["minimal_period"].values[on_two] == 2)
    assert np.all(back["stable"].values[on_two] == 1)
    assert back.attrs["map"] == "logistic" and back.attrs["arclength.locate_tol"] == LOCATE
    assert "git_revision" in back.attrs and back.attrs["arclength.parameter"] == "r"
    # the work: the start's Newton solve, the corrector, the dense Jacobians
    assert np.all(back["branch_map_evaluations"].values > back.sizes["point"])
    assert np.all(back["branch_jvp"].values >= back.sizes["point"])


def test_no_orbit_at_the_start_is_reported():
    (branch,) = follow_branches(logistic, np.array([0.5]), 3, 3.82)
    assert not branch.points and "no period-3 orbit at the start" in branch.message


def copies_of_cubic(n: int):
    """n uncoupled copies of the cubic map: the same branch, in n unknowns."""

    def at(r):
        return IteratedMap(lambda x: x + r + x**2 - x**3, lambda x, v: (1 + 2 * x - 3 * x**2) * v)

    return at


def test_rms_state_makes_the_steps_independent_of_the_number_of_unknowns():
    """n copies of the cubic's fixed point all move together: with the RMS norm the
    arclength sees one copy, so the branch is point for point that of the scalar map,
    its folds located alike; with the Euclidean norm each unknown weighs in and the same
    stretch of branch takes more points."""
    x0, n = -0.3, 64
    settings = ArclengthSettings(bounds=(-0.5, 0.5), locate_tol=LOCATE, rms_state=True)
    (one,) = follow_branches(cubic, np.array([x0]), 1, x0**3 - x0**2, settings=settings)
    (many,) = follow_branches(
        copies_of_cubic(n), np.full(n, x0), 1, x0**3 - x0**2, settings=settings
    )
    assert len(many.points) == len(one.points)
    r_one = np.array([p.parameter for p in one.points])
    r_many = np.array([p.parameter for p in many.points])
    np.testing.assert_allclose(r_many, r_one, rtol=0, atol=1e-9)
    x = np.array([p.orbit[0] for p in many.points])
    assert np.abs(x - x[:, :1]).max() < 1e-9  # the copies stay together
    assert np.abs(r_many - (x[:, 0] ** 3 - x[:, 0] ** 2)).max() < 1e-11

    # the folds (the n multipliers cross together, so only the slope's sign is generic)
    def folds(branch):
        return [b for b in branch.bifurcations if b.kind == FOLD]

    assert len(folds(many)) == len(folds(one)) == 2
    for a, b in zip(folds(many), folds(one), strict=True):
        assert a.parameter == pytest.approx(b.parameter, abs=1e-8)
        low, high = a.parameter_bracket
        assert high - low <= LOCATE**1.5
    # the residual stays relative to |(X, p)|, not to the weighted unknowns
    assert max(p.residual for p in many.points) <= settings.tol
    euclid = dataclasses.replace(settings, rms_state=False)
    (plain,) = follow_branches(
        copies_of_cubic(n), np.full(n, x0), 1, x0**3 - x0**2, settings=euclid
    )
    assert len(folds(plain)) == 2
    assert len(plain.points) > 2 * len(one.points)


def test_rms_state_corrector_stops_at_tol_relative_to_the_unweighted_unknowns(monkeypatch):
    """With weights 1/sqrt(n) the corrector's Newton, which stops at |F| <= tol' |Y| in
    the weighted Y, is given tol' = tol |(X, p)| / |Y|: |F| <= tol |(X, p)|, the
    tolerance of the unweighted problem (the inverse ratio asked for a residual
    (|Y| / |(X, p)|)^2 = 1/n times smaller, below the noise of a filament's map)."""
    from filsim.orbits import arclength

    calls = []
    real = arclength.newton_krylov_hookstep

    def recording(residual, x0, **kw):
        calls.append((kw["tol"], np.array(x0)))
        return real(residual, x0, **kw)

    monkeypatch.setattr(arclength, "newton_krylov_hookstep", recording)
    x0, n = -0.3, 64
    settings = ArclengthSettings(bounds=(-0.5, 0.5), rms_state=True, max_points=6)
    follow_branches(copies_of_cubic(n), np.full(n, x0), 1, x0**3 - x0**2, settings=settings)
    assert len(calls) >= 5
    for tol, y in calls:
        plain = math.hypot(float(np.linalg.norm(y[:-1])) * math.sqrt(n), float(y[-1]))
        assert tol * float(np.linalg.norm(y)) == pytest.approx(settings.tol * plain, rel=1e-12)


def test_rms_state_bounds_the_turn_of_the_unweighted_tangent():
    """Fixed points x = g(r) of x -> x + (g(r) - x) / 2 in 400 unknowns, two of them on a
    small circle g = 0.1 (cos 40 r, sin 40 r): weighted by 1/20, the tangent is mostly
    the parameter's and turns little, while the orbit's own direction turns by 40 rad per
    unit of r. max_turn bounds the turn of the unweighted tangent too, by rejected
    steps, and every point is a fixed point."""
    n, radius, k, turn = 400, 0.1, 40.0, 0.3

    def g(r):
        out = np.zeros(n)
        out[:2] = radius * math.cos(k * r), radius * math.sin(k * r)
        return out

    def at(r):
        target = g(r)
        return IteratedMap(lambda x: x + 0.5 * (target - x), lambda x, v: 0.5 * v)

    settings = ArclengthSettings(bounds=(-1.0, 0.2), rms_state=True, max_turn=turn,
                                 step=0.02, max_step=0.05)  # fmt: skip
    (branch,) = follow_branches(at, g(0.0), 1, 0.0, settings=settings)
    assert branch.message.startswith("left the bounds")
    w = 1.0 / math.sqrt(n)

    def plain(t):
        out = np.concatenate([t[:-1] / w, t[-1:]])
        return out / np.linalg.norm(out)

    def angle(a, b):
        return math.acos(min(1.0, max(-1.0, float(a @ b))))

    tangents = [plain(p.tangent) for p in branch.points]
    assert max(angle(a, b) for a, b in zip(tangents[:-1], tangents[1:], strict=True)) <= turn
    weighted = [p.tangent for p in branch.points]
    assert max(angle(a, b) for a, b in zip(weighted[:-1], weighted[1:], strict=True)) < turn / 2
    assert any("unweighted tangent turned" in why for _, why in branch.failures)
    for p in branch.points:
        np.testing.assert_allclose(p.orbit[0], g(p.parameter), rtol=0, atol=1e-10)


def test_time_budget_ends_a_branch_with_its_reason():
    x0 = -0.3
    settings = ArclengthSettings(bounds=(-0.5, 0.5), max_time_s=0.0)
    (branch,) = follow_branches(cubic, np.array([x0]), 1, x0**3 - x0**2, settings=settings)
    # the budget is looked at before each step: only the start
    assert len(branch.points) == 1
    assert branch.message == "time budget of 0 s spent"
    unbounded = dataclasses.replace(settings, max_time_s=math.inf)
    (free,) = follow_branches(cubic, np.array([x0]), 1, x0**3 - x0**2, settings=unbounded)
    assert free.message.startswith("left the bounds")


class _Book:
    """The anchor of :class:`_AnchoredLogistic`, shared by its maps at every r."""

    def __init__(self):
        self.anchor = None
        self.n_cleared = 0

    def clear(self):
        self.anchor, self.n_cleared = None, self.n_cleared + 1


class _AnchoredLogistic:
    """The logistic map plus ``k (x - a)``, ``a`` the first state evaluated since the
    book was cleared: a map whose value depends on its anchor, as the frozen-step NDF's
    does (by its integration error, which grows with the distance from the anchor). At
    its own anchor it is the logistic map, so a self-consistent fixed point is
    ``1 - 1 / r``; anchored at a predictor ``a``, the fixed point is off by about
    ``k (x - a) / (1 - f'(x))``."""

    anchored = True
    has_jvp = True
    fd_noise = 2.2e-16
    steps_per_period = 1
    symmetry_shifts = ()

    def __init__(self, r, book, k):
        self.r, self.book, self.k = r, book, k

    def step(self, x, n=1, start=0):
        x = np.array(x, dtype=np.float64).ravel()
        for _ in range(int(n)):
            if self.book.anchor is None:
                self.book.anchor = x.copy()
            x = self.r * x * (1.0 - x) + self.k * (x - self.book.anchor)
        return x

    def jvp(self, x, v, n=1, start=0):
        x, v = np.array(x, dtype=np.float64).ravel(), np.asarray(v, dtype=np.float64)
        for _ in range(int(n)):
            v = (self.r * (1.0 - 2.0 * x) + self.k) * v
            x = self.step(x)
        return v

    def difference(self, a, b):
        return np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)

    def normalize(self, x):
        return np.asarray(x, dtype=np.float64)


@pytest.mark.parametrize("rounds", [0, 3])
def test_points_on_an_anchored_map_count_once_its_own_anchor_holds_them(rounds):
    """Each corrector solve forgets the anchors and replays those of its predictor; with
    re-anchoring rounds a point is accepted only once the map anchored at the point
    itself holds it, so every point is the true fixed point 1 - 1/r to the tolerance.
    Without them the points are off by k (x - a) / (1 - f'), about 1e-7 here."""
    book = _Book()
    settings = ArclengthSettings(
        bounds=(2.2, 2.8), tol=1e-12, step=0.05, max_step=0.05, reanchor_rounds=rounds
    )
    (branch,) = follow_branches(
        lambda r: _AnchoredLogistic(r, book, 1e-4), np.array([1.0 - 1.0 / 2.3]), 1, 2.3,
        settings=settings,
    )  # fmt: skip
    assert (
        len(branch.points) >= 8 and book.n_cleared >= len(branch.points) - 1
    )  # the start: a search
    off = max(abs(p.orbit[0, 0] - (1.0 - 1.0 / p.parameter)) for p in branch.points)
    if rounds:
        assert off <= 1e-11
    else:
        assert off > 1e-9


def test_stations_converge_the_branch_at_given_parameters_each_time_it_passes():
    """The cubic's branch passes r = -0.05 three times (rising, between the folds, rising
    again): three stations, each at r = -0.05 exactly, on the three roots of
    x^3 - x^2 = -0.05, with the multiplier 1 + 2x - 3x^2 and the stability it gives."""
    x0 = -0.3
    settings = ArclengthSettings(bounds=(-0.5, 0.5), locate_tol=LOCATE, stations=(-0.05, 0.7))
    (branch,) = follow_branches(cubic, np.array([x0]), 1, x0**3 - x0**2, settings=settings)
    assert [st.parameter for st in branch.stations] == [-0.05] * 3
    x = np.array([st.orbit[0, 0] for st in branch.stations])
    roots = np.sort(np.roots([1.0, -1.0, 0.0, 0.05]).real)
    assert x == pytest.approx(roots, abs=1e-10)
    for st, xs in zip(branch.stations, x, strict=True):
        assert st.floquet[0].real == pytest.approx(1 + 2 * xs - 3 * xs**2, abs=1e-9)
        assert st.residual <= settings.tol
    assert [st.stable for st in branch.stations] == [True, False, True]
    # in arclength order, between the points of the steps that passed them
    s = [st.arclength for st in branch.stations]
    assert s == sorted(s) and s[0] > 0.0


def test_stations_in_the_branches_dataset(tmp_path):
    settings = ArclengthSettings(bounds=(2.5, 2.9), locate_tol=LOCATE, stations=(2.6, 2.75))
    branches = follow_branches(logistic, np.array([0.6]), 1, 2.8, settings=settings)
    branches += follow_branches(
        logistic, np.array([0.6]), 1, 2.8, settings=settings, direction=-1.0
    )
    back = read_dataset(write_dataset(branches_dataset(branches, "r"), tmp_path / "b.nc"))
    assert back.sizes["station"] == 2
    assert list(back["station_branch"].values) == [1, 1]
    r = back["station_r"].values
    assert list(r) == [2.75, 2.6]
    assert back["station_state"].values[:, 0] == pytest.approx(1.0 - 1.0 / r, abs=1e-10)
    assert back["station_floquet_real"].values[:, 0] == pytest.approx(2.0 - r, abs=1e-9)
    assert np.all(back["station_stable"].values == 1)


def test_the_corrector_is_preconditioned_by_the_last_points_jacobian(monkeypatch):
    """Fixed points of x' = D x + r c + x^2 / 10 with D - I spread over five decades: GMRES
    on the bare bordered system needs about as many dimensions as unknowns, preconditioned
    by the LU of the last point's bordered Jacobian (nearly this one) a few. Without the
    preconditioner the corrector runs into the 100-dimension cap at every iteration."""
    import filsim.orbits.arclength as arclength

    n = 150
    d = 1.0 - np.logspace(-2, 3, n)
    c = np.linspace(0.5, 1.5, n)

    def at(r):
        return IteratedMap(lambda x: d * x + r * c + 0.1 * x**2, lambda x, v: (d + 0.2 * x) * v)

    dims = []
    solver = arclength.newton_krylov_hookstep

    def counted(*args, **kwargs):
        kwargs["callback"] = lambda info: dims.append(info["krylov_dim"])
        return solver(*args, **kwargs)

    monkeypatch.setattr(arclength, "newton_krylov_hookstep", counted)
    settings = ArclengthSettings(bounds=(-1.0, 0.2), tol=1e-12, max_points=6, step=0.05)

    def follow(points):
        dims.clear()
        (branch,) = follow_branches(
            at, np.zeros(n), 1, 0.0, settings=dataclasses.replace(settings, max_points=points)
        )
        assert len(branch.points) == points
        for p in branch.points:
            x = p.orbit[0]
            assert np.abs(d * x + p.parameter * c + 0.1 * x**2 - x).max() <= 1e-10
        return list(dims)

    assert max(follow(6)) <= 15  # 5 to 11 here
    monkeypatch.setattr(arclength._Follower, "_preconditioned", lambda *args: None)
    assert min(follow(2)) == 100  # one step
