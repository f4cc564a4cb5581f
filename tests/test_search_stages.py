"""The staged cycle search (filsim.orbits.search, filsim.orbits.stages): its list of stages
and their gates.

The maps are the closed forms of test_cycles: a quadratic map with a known fixed
point at half steps, and the slow curved map centred at (1, 1).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from test_cycles import _HalfPeriodMap, slow_curved_map

from filsim.orbits.maps import IteratedMap
from filsim.orbits.search import find_cycles
from filsim.orbits.shooting import CycleResult
from filsim.orbits.stages import StageGates, search_stages


def _result(residual: float) -> CycleResult:
    return CycleResult(np.zeros(1), 1, residual, 0, np.empty(0, np.complex128), False, "")


def test_search_stages_are_listed_with_their_named_gates():
    """The stages in the order a seed meets them, each admitted by a named gate:
    the polish below polish_below_tol x tol, the later ones below refine_below."""
    assert [st.name for st in search_stages(1, tol=1e-9, polish_iter=2)] == ["shooting"]
    stages = search_stages(2, tol=1e-9, polish_iter=2, relax_periods=3, picard_iter=4)
    assert [st.name for st in stages] == [
        "period_end", "polish", "relaxed", "newton_picard", "inner_from_iterate",
        "inner_from_seed",
    ]  # fmt: skip
    gate = {st.name: st.enter_below for st in stages}
    assert gate["polish"] == pytest.approx(100.0 * 1e-9)
    assert gate["relaxed"] == gate["newton_picard"] == gate["inner_from_iterate"] == 1e-3
    assert math.isinf(gate["period_end"]) and gate["inner_from_seed"] == 1e-2
    assert [st.final for st in stages] == [False] * 4 + [True] * 2
    # the optional stages drop out when their iterations are 0; without first_iter (or
    # a map without with_steps_per_period) only the inner points from the seed are left
    plain = search_stages(2, tol=1e-9)
    assert [st.name for st in plain] == ["period_end", "inner_from_iterate", "inner_from_seed"]
    assert [st.name for st in search_stages(2, tol=1e-9, first_iter=0, polish_iter=2)] == [
        "inner_from_seed"
    ]
    assert [st.name for st in search_stages(2, tol=1e-9, period_ends=False)] == ["inner_from_seed"]
    moved = search_stages(2, tol=1e-9, polish_iter=2, relax_periods=1, gates=StageGates(3.0, 1e-5))
    assert [st.enter_below for st in moved[1:3]] == [pytest.approx(3e-9), 1e-5]
    # a finite gate needs an iterate below it; an infinite one admits the first stage
    assert not moved[2].admits(None) and not moved[2].admits(_result(1e-4))
    assert moved[2].admits(_result(1e-6))
    assert stages[0].admits(None) and stages[5].admits(_result(5e-3))
    assert not stages[5].admits(_result(1e-2))
    # without a period-end stage the inner points from the seed are the first stage
    (first,) = search_stages(2, tol=1e-9, first_iter=0)
    assert first.admits(None)


def test_polish_gate_decides_whether_a_near_miss_is_polished():
    """The near miss of test_cycles' polish test (2e-8 after 6 iterations on a wrong
    Jacobian, 20x tol) is polished under a gate of 100 x tol and handed to the inner
    shooting points under 10 x tol."""

    def half(scale):
        return IteratedMap(
            lambda x: 1.0 + 0.5 * (x - 1.0) + 0.4 * (x - 1.0) ** 2,
            lambda x, v: scale * (0.5 + 0.8 * (x - 1.0)) * v,
        )

    fmap, wrong = _HalfPeriodMap(half(1.0)), _HalfPeriodMap(half(1.18))
    states = np.array([[1.0 + 2e-3], [1.0 + 2e-3]])
    options = dict(max_per_period=1, tol=1e-9, floquet=0, first_iter=6, jvp_map=wrong)
    for factor, polished in ((100.0, True), (10.0, False)):
        lines = []
        results, _ = find_cycles(
            fmap, states, 1, 1.0, **options, polish_iter=2, progress=lines.append,
            gates=StageGates(polish_below_tol=factor),
        )  # fmt: skip
        assert results[0].success
        assert any("polished" in line for line in lines) is polished
        assert any("2 shooting points per period next" in line for line in lines) is not polished


def test_refine_gate_decides_whether_the_period_end_iterate_is_handed_on():
    """The stalled period-end iterate of test_cycles' Newton-Picard test (3 iterations)
    goes on to Newton-Picard under the default refine gate 1e-3, and not under a gate
    below its residual: then the inner points start from the trajectory instead."""
    base, centre = slow_curved_map(eps=5e-4), np.array([1.0, 1.0])
    fmap = _HalfPeriodMap(
        IteratedMap(
            lambda x: centre + base.func(x - centre), lambda x, v: base.derivative(x - centre, v)
        )
    )
    states = [centre + np.array([0.1, 0.01])]
    for _ in range(30):
        states.append(fmap.with_steps_per_period(1).step(states[-1]))
    search = functools.partial(
        find_cycles, fmap, np.array(states), 1, 1.0, max_per_period=1, tol=1e-12,
        first_iter=3, floquet=0, picard_iter=30, picard_basis=1,
    )  # fmt: skip
    opened_log, closed_log = [], []
    opened, _ = search(progress=opened_log.append)
    closed, _ = search(progress=closed_log.append, gates=StageGates(refine_below=1e-12))
    assert "Newton-Picard" in opened[0].message
    assert any("Newton-Picard from that iterate" in line for line in opened_log)
    assert not any("Newton-Picard" in line for line in closed_log)
    assert "Newton-Picard" not in closed[0].message
    assert any("2 shooting points per period next" in line for line in closed_log)


def _rough_half_map(smooth: IteratedMap, floor: float) -> IteratedMap:
    """``smooth`` plus a deterministic value in [floor, 2 floor] that jumps with every
    digit of ``x`` beyond the 9th: a map that no Newton iteration converges below about
    ``floor``, as a frozen map's re-anchored solves stall, with ``smooth``'s derivative."""

    def rough(x):
        jitter = np.modf(np.abs(np.sin(np.asarray(x) * 1e9)) * 43758.5453)[0]
        return smooth.func(x) + floor * (1.0 + jitter)

    return IteratedMap(rough, smooth.derivative)


def test_fallback_stage_converges_where_the_search_map_stalls():
    """A period-end stage that stalls below fallback_below on a rough map (the smooth
    map plus a jump of 1e-6) is continued on the fallback map (the smooth one), which
    converges; the result says so. Without the fallback, or under a gate below the
    stall, the seed fails."""
    smooth = IteratedMap(
        lambda x: 1.0 + 0.5 * (x - 1.0) + 0.4 * (x - 1.0) ** 2,
        lambda x, v: (0.5 + 0.8 * (x - 1.0)) * v,
    )
    fallback = _HalfPeriodMap(smooth)
    states = np.array([[1.0 + 2e-3], [1.0 + 2e-3]])
    options = dict(max_per_period=1, tol=1e-10, floquet=0, first_iter=6, max_iter=8)

    def search(floor, **extra):
        lines = []
        results, _ = find_cycles(
            _HalfPeriodMap(_rough_half_map(smooth, floor)), states, 1, 1.0, **options,
            progress=lines.append, **extra,
        )  # fmt: skip
        return results[0], lines

    alone, _ = search(1e-6)
    assert not alone.success and 1e-8 < alone.residual_norm < 1e-4
    helped, lines = search(1e-6, fallback_map=fallback, fallback_iter=4)
    assert helped.success and helped.residual_norm <= 1e-10
    assert helped.message.startswith("on the fallback map")
    assert any("4 iterations on the fallback map" in line for line in lines)
    assert helped.n_iter > alone.n_iter - 8  # the period-end stage's work is carried
    np.testing.assert_allclose(helped.orbit[0], [1.0], atol=1e-10)
    # the gate: a stall at 1e-6 is not handed on under a gate of 1e-8
    gated, lines = search(1e-6, fallback_map=fallback, fallback_iter=4,
                          gates=StageGates(fallback_below=1e-8))  # fmt: skip
    assert not gated.success and not any("fallback" in line for line in lines)
    # no fallback map: no fallback stage, whatever fallback_iter says
    assert "fallback" not in [st.name for st in search_stages(2, tol=1e-9)]
    assert "fallback" in [st.name for st in search_stages(2, tol=1e-9, fallback_iter=2)]

    # with a fallback, the relaxed retry runs on the fallback map too
    def relaxed_on_fallback(**extra):
        stages = search_stages(2, tol=1e-9, relax_periods=1, **extra)
        return [st.on_fallback for st in stages if st.name == "relaxed"]

    assert relaxed_on_fallback() == [False]
    assert relaxed_on_fallback(fallback_iter=2) == [True]


def test_near_miss_multipliers_show_a_folds_ghost():
    """x' = x + c + (x - 1)^2 has no fixed point for c > 0, and |F| is least, c, at
    x = 1, where the multiplier is 1: the ghost of the fold at c = 0. Newton fails
    there, and the best failed iterate's multiplier comes out within 2 sqrt(c) of 1,
    where its residual is below near_miss_below; above it, none is computed."""

    def ghost(c):
        return IteratedMap(
            lambda x: x + c + (x - 1.0) ** 2, lambda x, v: (1.0 + 2.0 * (x - 1.0)) * v
        )

    states = np.array([[1.05], [1.05 + 1e-4]])
    for c, computed in ((1e-3, True), (5e-2, False)):
        lines = []
        results, unique = find_cycles(
            ghost(c), states, 1, 1.0, max_per_period=1, tol=1e-10, floquet=1, max_iter=20,
            near_miss_floquet=1, progress=lines.append,
        )  # fmt: skip
        assert not unique and not results[0].success
        assert results[0].residual_norm >= c / 1.1  # |F| >= c, |X| near 1
        if computed:
            (mult,) = results[0].floquet
            assert abs(mult - 1.0) <= 2.0 * math.sqrt(c) + 1e-12
            assert "multipliers at this iterate" in results[0].message
            assert any("leading multipliers" in line for line in lines)
        else:
            assert results[0].floquet.size == 0


def test_orbits_of_the_search_map_and_its_fallback_are_one_within_the_maps_difference():
    """Two period-1 orbits 5e-4 apart are two orbits of one map, and one orbit when one
    was converged on the fallback map (each map's orbit is off the flow's by its own
    integration error); 1e-2 apart they stay two."""
    from filsim.orbits.search import ACROSS_MAPS_TOL, deduplicate

    def orbit(x, on_fallback=False):
        z = np.array([x, 1.0])
        return CycleResult(z, 1, 1e-11, 3, np.empty(0, np.complex128), True, "", solved_period=1,
                           orbit=z[None], on_fallback=on_fallback)  # fmt: skip

    assert 5e-4 < ACROSS_MAPS_TOL < 1e-2
    assert len(deduplicate([orbit(1.0), orbit(1.0005)])) == 2
    assert len(deduplicate([orbit(1.0), orbit(1.0005, on_fallback=True)])) == 1
    assert len(deduplicate([orbit(1.0), orbit(1.01, on_fallback=True)])) == 2


class _TwoLapMap:
    """x' = 1 + 0.5 (x - 1) + eps at odd phases: a 2-cycle whose two points are eps
    apart, as two laps of one orbit come out when each segment replays its own steps."""

    steps_per_period = 1
    has_jvp = True
    fd_noise = 1e-16

    def __init__(self, eps):
        self.eps = eps

    def step(self, x, n=1, start=0):
        for k in range(int(n)):
            x = 1.0 + 0.5 * (x - 1.0) + (self.eps if (start + k) % 2 else 0.0)
        return x

    def jvp(self, x, v, n=1, start=0):
        return v * 0.5 ** int(n)

    def difference(self, a, b):
        return a - b

    def normalize(self, x):
        return x


def test_min_period_tol_decides_whether_two_close_laps_are_one_orbit():
    """Solved for period 2, the laps 1e-5 apart are a period-2 orbit at the default
    tolerance (1e-6) and a period-1 orbit at min_period_tol 1e-4."""
    states = np.array([[1.0], [1.0], [1.0]])
    options = dict(max_per_period=1, tol=1e-12, floquet=0, periods=[2])
    _, (strict,) = find_cycles(_TwoLapMap(1e-5), states, 2, 1.0, **options)
    _, (loose,) = find_cycles(_TwoLapMap(1e-5), states, 2, 1.0, **options, min_period_tol=1e-4)
    assert (strict.period, strict.solved_period) == (2, 2)
    assert (loose.period, loose.solved_period) == (1, 2)


def _smooth_half_map():
    return IteratedMap(
        lambda x: 1.0 + 0.5 * (x - 1.0) + 0.4 * (x - 1.0) ** 2,
        lambda x, v: (0.5 + 0.8 * (x - 1.0)) * v,
    )


def test_seed_inner_gate_ends_a_seed_far_from_any_orbit():
    """A map with no fixed point (a half step x + 0.025 + 1e-3 (x - 1)^2): the
    period-end stage ends at |F|/|x| of about 5e-2, which the default gate of 1e-2 does
    not hand to the inner points from the seed; the seed ends with that iterate and says
    why. Without the gate the inner points run."""
    drift = _HalfPeriodMap(
        IteratedMap(lambda x: x + 0.025 + 1e-3 * (x - 1.0) ** 2,
                    lambda x, v: (1.0 + 2e-3 * (x - 1.0)) * v)
    )  # fmt: skip
    states = np.array([[1.0], [1.0]])
    options = dict(max_per_period=1, tol=1e-10, floquet=0, first_iter=6, max_iter=8)
    for gate, inner in ((None, False), (math.inf, True)):
        lines = []
        gates = StageGates() if gate is None else StageGates(seed_inner_below=gate)
        results, _ = find_cycles(drift, states, 1, 1.0, **options, progress=lines.append,
                                 gates=gates)  # fmt: skip
        (res,) = results
        assert not res.success and res.residual_norm >= 1e-2
        assert any("2 shooting points per period next" in line for line in lines) is inner
        assert res.message.endswith("no inner shooting points from the seed") is not inner


def test_an_iterate_on_an_orbit_found_before_skips_the_fallback():
    """Seeds of period 1 and 2 from one state, on the rough map (a jump of 1e-10,
    below known_below) with the smooth map as fallback: the period-1 seed stalls and the
    fallback converges it; the period-2 seed's iterate repeats that orbit twice, so it
    is counted as that orbit without a second fallback. With known_below 0 the fallback
    runs for both."""
    smooth = _smooth_half_map()
    states = np.array([[1.0 + 2e-3]] * 3)
    rough = _HalfPeriodMap(_rough_half_map(smooth, 1e-10))
    options = dict(
        max_per_period=1, tol=1e-12, floquet=0, first_iter=6, max_iter=8,
        fallback_map=_HalfPeriodMap(smooth), fallback_iter=4,
    )  # fmt: skip

    def search(**gates):
        lines = []
        results, unique = find_cycles(rough, states, 2, 1.0, **options,
                                      progress=lines.append, gates=StageGates(**gates))  # fmt: skip
        return results, unique, lines

    results, unique, lines = search()
    assert [r.solved_period for r in results] == [1, 2]
    first, second = results
    assert first.success and first.on_fallback
    assert (
        second.success
        and second.period == 1
        and second.message.startswith("the orbit found before")
    )
    np.testing.assert_array_equal(second.orbit, first.orbit)
    assert second.residual_norm == first.residual_norm and second.seed_index == 0
    assert sum("iterations on the fallback map" in line for line in lines) == 1
    assert len(unique) == 1
    results, _, lines = search(known_below=0.0)
    assert sum("iterations on the fallback map" in line for line in lines) == 2
    assert all(r.on_fallback and r.success and r.period == 1 for r in results)
