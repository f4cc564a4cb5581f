"""Statistics of the mixing study on synthetic data with known answers.

filsim.mixing.statistics (MSD, local slope, cells and the crossed interval)
and filsim.mixing.tails (tail fits with x_min by KS, intervals, goodness of fit).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from filsim.mixing import statistics as st
from filsim.mixing import tails


def walk(rng, n_cycles, n_tracers, scale=None):
    """Positions (P+1, n, 3) of independent Gaussian walks; ``scale`` (P,) multiplies every
    tracer's step in a cycle (a shared, time-dependent diffusivity)."""
    steps = rng.normal(size=(n_cycles, n_tracers, 3))
    if scale is not None:
        steps *= scale[:, None, None]
    return np.concatenate([np.zeros((1, n_tracers, 3)), np.cumsum(steps, axis=0)])


# --------------------------------------------------------------------------
# the MSD and its slopes
# --------------------------------------------------------------------------


def test_log_spaced_lags():
    q = st.log_spaced_lags(10, 1000, per_decade=10)
    assert q[0] == 10 and q[-1] == 1000
    assert np.all(np.diff(q) > 0)
    ratios = q[1:] / q[:-1]
    np.testing.assert_allclose(ratios, 10 ** (1 / 10), rtol=0.06)
    np.testing.assert_array_equal(st.log_spaced_lags(1, 3, 10), [1, 2, 3])


def test_local_slope_of_power_laws_is_exact():
    q = np.arange(0, 513, dtype=float)
    for power in (1.0, 1.5, 2.0):
        mid, slope = st.local_slope(3.0 * q**power)
        np.testing.assert_allclose(slope, power, rtol=1e-12)
        assert mid[0] > 1 and mid[-1] < 512
    # a crossover from ballistic to diffusive at q ~ 10: d log f / d log q = 2 - q / (10 + q),
    # matched at the geometric means to second order in the lag ratio 10^(1/8)
    mid, slope = st.local_slope(q**2 / (1 + q / 10))
    np.testing.assert_allclose(slope, 2 - mid / (10 + mid), atol=0.01)


def test_msd_slope_fits():
    rng = np.random.default_rng(2)
    velocity = rng.normal(size=(1, 300, 3))
    fit = st.msd_slope(st.net_displacements(np.repeat(velocity, 50, axis=0)))
    assert fit.slope == pytest.approx(2.0, abs=1e-12)
    assert (fit.q_min, fit.q_max) == (12, 50)
    with pytest.raises(ValueError, match="q_min"):
        st.msd_slope(st.net_displacements(np.repeat(velocity, 5, axis=0)), 4, 2)


def test_about_mean_drift_removes_a_common_drift():
    rng = np.random.default_rng(3)
    x = walk(rng, 200, 400)
    drift = np.zeros_like(x)
    drift[..., 0] = 0.5 * np.arange(201)[:, None]  # ballistic common motion
    rho = st.net_displacements(st.cycle_displacements(x + drift))
    assert st.msd_slope(rho, 20, 200).slope > 1.5
    # the common motion goes, the spread about it stays
    plain = st.net_displacements(st.cycle_displacements(x))
    np.testing.assert_allclose(st.about_mean_drift(rho), st.about_mean_drift(plain), atol=1e-9)
    np.testing.assert_allclose(st.about_mean_drift(rho).mean(axis=1), 0.0, atol=1e-12)
    centred = st.mean_square_displacement(st.about_mean_drift(plain))
    mean = plain.mean(axis=1)
    np.testing.assert_allclose(
        centred, st.mean_square_displacement(plain) - np.sum(mean**2, axis=1), atol=1e-9
    )


def test_groups_and_blocks():
    np.testing.assert_array_equal(st.tracer_groups(7, 3), [0, 1, 2, 0, 1, 2, 0])
    np.testing.assert_array_equal(st.time_blocks(10, 3), [[0, 3], [3, 6], [6, 9]])
    with pytest.raises(ValueError):
        st.tracer_groups(3, 4)
    with pytest.raises(ValueError):
        st.time_blocks(3, 4)


def test_crossed_mean_of_a_known_layout():
    # v_bg = mu + a_b + c_g exactly: no rest; the variance of the mean follows by hand
    a = np.array([-1.0, 0.0, 1.0])
    c = np.array([-0.5, 0.5])
    v = 2.0 + a[:, None] + c[None, :]
    est = st.crossed_mean(v)
    assert est.value == pytest.approx(2.0)
    # MS_B = G var(a) = 2, MS_G = B var(c) = 1.5, MS_E = 0: var(mean) = (2 + 1.5) / 6
    assert est.stderr == pytest.approx(math.sqrt(3.5 / 6))
    assert est.var_block == pytest.approx(1.0) and est.var_group == pytest.approx(0.5)
    # one block: the spread over groups alone
    one = st.crossed_mean(v[:1])
    assert one.stderr == pytest.approx(np.std(v[0], ddof=1) / math.sqrt(2))
    assert one.dof == 1


def test_crossed_interval_covers_and_the_naive_one_does_not():
    rng = np.random.default_rng(4)
    n_b, n_g, mu = 4, 8, 1.0
    covered = naive = 0
    n_rep = 400
    for _ in range(n_rep):
        v = (
            mu
            + rng.normal(scale=1.0, size=(n_b, 1))
            + rng.normal(scale=0.5, size=(1, n_g))
            + rng.normal(scale=0.5, size=(n_b, n_g))
        )
        est = st.crossed_mean(v)
        covered += est.ci_low <= mu <= est.ci_high
        half = 1.96 * np.std(v, ddof=1) / math.sqrt(v.size)  # cells taken as independent
        naive += abs(v.mean() - mu) <= half
    assert 0.90 <= covered / n_rep <= 0.995
    assert naive / n_rep < 0.75


def test_crossed_ratio_is_the_pooled_mean():
    rng = np.random.default_rng(5)
    counts = rng.integers(50, 150, size=(3, 4)).astype(float)
    sums = counts * 2.0 + rng.normal(scale=3.0, size=counts.shape)
    est = st.crossed_ratio(sums, counts)
    assert est.value == pytest.approx(sums.sum() / counts.sum())
    assert est.ci_low < est.value < est.ci_high


def test_block_slope_of_walks_covers_one_and_ballistic_is_two():
    rng = np.random.default_rng(6)
    fit = st.msd_slope_blocks(walk(rng, 1000, 512), n_groups=8, n_blocks=4)
    assert (fit.q_min, fit.q_max, fit.block_cycles) == (25, 250, 250)
    assert fit.cell_slopes.shape == (4, 8)
    assert fit.estimate.ci_low < 1.0 < fit.estimate.ci_high
    assert fit.estimate.ci_high - fit.estimate.ci_low < 0.1
    velocity = rng.normal(size=(1, 64, 3))
    x = np.concatenate([np.zeros((1, 64, 3)), np.cumsum(np.repeat(velocity, 100, 0), axis=0)])
    ballistic = st.msd_slope_blocks(x, n_groups=4, n_blocks=2)
    assert ballistic.estimate.value == pytest.approx(2.0, abs=1e-9)
    # about the mean drift, a common ballistic motion does not count
    drift = np.zeros_like(x)
    drift[..., 1] = np.arange(101)[:, None]
    drifting = walk(rng, 100, 64) + drift
    assert st.msd_slope_blocks(drifting, 4, 2).estimate.value > 1.5
    centred = st.msd_slope_blocks(drifting, 4, 2, centred=True).estimate
    assert centred.ci_low < 1.0 < centred.ci_high


def test_block_slope_covers_with_a_shared_time_dependent_diffusivity():
    # a diffusivity that changes from cycle to cycle, the same for all tracers (as the
    # filament's state is): the block effect dominates and the interval must include it
    rng = np.random.default_rng(7)
    n_rep, covered, groups_only = 60, 0, 0
    for _ in range(n_rep):
        scale = np.exp(0.5 * np.repeat(rng.normal(size=40), 20))  # 20-cycle episodes
        x = walk(rng, 800, 128, scale)
        est = st.msd_slope_blocks(x, n_groups=8, n_blocks=4).estimate
        covered += est.ci_low <= 1.0 <= est.ci_high
        slopes = st.msd_slope_blocks(x, n_groups=8, n_blocks=4).cell_slopes
        half = 1.96 * slopes.std(ddof=1) / math.sqrt(slopes.size)
        groups_only += abs(slopes.mean() - 1.0) <= half
    assert covered / n_rep >= 0.85
    assert groups_only / n_rep < 0.7


def test_consistency_of_sub_windows():
    chi2, dof, p = st.consistency([1.0, 1.1, 0.9, 1.05], [0.1, 0.1, 0.1, 0.1])
    assert dof == 3 and chi2 == pytest.approx(2.1875) and p > 0.5
    chi2, dof, p = st.consistency([1.0, 2.0], [0.1, 0.1])
    assert p < 1e-6
    assert math.isnan(st.consistency([1.0], [0.1])[2])


# --------------------------------------------------------------------------
# tails
# --------------------------------------------------------------------------


def pareto_above_body(rng, shape, alpha=3.0, x_min=1.0, tail_share=0.2):
    """|X|: uniform on (0, x_min) with probability 1 - tail_share, Pareto(alpha) above x_min."""
    tail = rng.random(shape) < tail_share
    body = rng.uniform(0, x_min, shape)
    pareto = x_min * (1 - rng.random(shape)) ** (-1 / alpha)
    return np.where(tail, pareto, body) * rng.choice([-1.0, 1.0], shape)


def test_thinned_ccdf_keeps_the_tail_and_the_curve():
    rng = np.random.default_rng(8)
    x = rng.exponential(size=100_000)
    full_x, full_p = tails.ccdf(x)
    tx, tp = tails.thinned_ccdf(x, 2000)
    assert 1000 < tx.size <= 2000
    np.testing.assert_array_equal(tx[-500:], full_x[-500:])  # the largest 500 all kept
    assert tp[0] == 1.0 and tp[-1] == pytest.approx(1e-5)
    idx = np.searchsorted(full_x, tx)
    np.testing.assert_array_equal(full_p[idx], tp)


def test_fixed_threshold_fits():
    rng = np.random.default_rng(4)
    rate = 2.5
    fit = tails.fit_exponential_tail(rng.laplace(scale=1 / rate, size=50_000), 0.1)
    assert fit.kind == "exponential" and fit.n_tail == 5000
    assert abs(fit.parameter - rate) < 3 * fit.stderr
    samples = rng.choice([-1.0, 1.0], 40_000) * (rng.pareto(3.0, 40_000) + 1.0)
    pl = tails.fit_power_law_tail(samples, threshold=2.0)
    assert abs(pl.parameter - 3.0) < 3 * pl.stderr


def test_threshold_scan_matches_direct_fits():
    rng = np.random.default_rng(13)
    x = np.sort(np.abs(pareto_above_body(rng, 20_000)))
    sizes = tails.candidate_tail_sizes(x.size, 50, 12)
    for kind in tails.KINDS:
        scan = tails.scan_thresholds(kind, x, sizes)
        for i, k in enumerate(sizes):
            u, tail = x[-k - 1], x[-k:]
            direct = (
                tails.fit_power_law_tail if kind == "power_law" else tails.fit_exponential_tail
            )(tail, threshold=u)
            assert scan.threshold[i] == u
            assert scan.parameter[i] == pytest.approx(direct.parameter, rel=1e-9)
            d = tails.ks_distance(kind, tail, u, direct.parameter)
            assert scan.ks[i] == pytest.approx(d, rel=1e-6, abs=1e-12)


def test_power_law_tail_with_x_min_by_ks():
    rng = np.random.default_rng(9)
    samples = pareto_above_body(rng, (400, 256), alpha=3.0, x_min=1.0)
    fit = tails.fit_tail("power_law", samples, n_groups=8, n_blocks=4, gof_samples=0)
    assert fit.x_min == pytest.approx(1.0, rel=0.3)
    assert fit.ci[0] < 3.0 < fit.ci[1]
    assert fit.ci[1] - fit.ci[0] < 0.5
    assert fit.interval.value == fit.parameter
    # independent samples: the cells' error is the asymptotic one
    assert fit.interval.stderr == pytest.approx(fit.stderr_iid, rel=0.5)
    assert fit.lr_z > 3  # the power law beats the exponential on its own data
    assert fit.scan.tail_size.size == fit.scan.ks.size
    assert fit.ks == pytest.approx(np.nanmin(fit.scan.ks))


def test_exponential_tail_with_x_min_by_ks():
    rng = np.random.default_rng(10)
    rate = 4.0
    covered = 0
    for _ in range(20):
        samples = rng.laplace(scale=1 / rate, size=(300, 256))
        fit = tails.fit_tail("exponential", samples, n_groups=8, n_blocks=4)
        covered += fit.ci[0] < rate < fit.ci[1]
        assert fit.lr_z < -3  # the exponential beats the power law on exponential data
    assert covered >= 16  # a 95 % interval: 19 of 20 expected, 16 or fewer has p < 2 %
    # a Pareto sample is not mistaken for an exponential
    heavy = pareto_above_body(rng, (300, 256))
    assert tails.fit_tail("exponential", heavy, gof_samples=20, rng=rng).gof_p < 0.05
    assert tails.fit_tail("power_law", heavy).lr_z > 3


def test_goodness_of_fit_pvalue_accepts_the_true_law_and_rejects_another():
    rng = np.random.default_rng(11)
    good = tails.fit_tail("power_law", pareto_above_body(rng, (100, 100)), gof_samples=40, rng=rng)
    assert good.gof_p > 0.1
    laplace = rng.laplace(size=(100, 100))
    bad = tails.fit_tail("power_law", laplace, gof_samples=40, k_min=200, rng=rng)
    assert bad.gof_p < 0.05


def test_tail_interval_widens_with_a_shared_time_effect():
    # the tail's scale changes from block to block (shared by all tracers): the cells see it
    rng = np.random.default_rng(12)
    samples = rng.laplace(scale=1.0, size=(400, 256))
    samples *= np.repeat([0.7, 1.0, 1.3, 1.0], 100)[:, None]
    fit = tails.fit_tail("exponential", samples, n_groups=8, n_blocks=4)
    assert fit.interval.stderr > 3 * fit.stderr_iid
    assert fit.interval.var_block > 10 * fit.interval.var_group


def test_fit_tail_rejects_bad_input():
    with pytest.raises(ValueError, match="kind"):
        tails.fit_tail("gauss", np.ones((10, 10)))
    with pytest.raises(ValueError, match="n_cycles, n_tracers"):
        tails.fit_tail("power_law", np.ones(100))
    with pytest.raises(ValueError, match="too few"):
        tails.fit_tail("power_law", np.ones((4, 10)))
