"""Tails of the per-cycle displacements: CCDFs and maximum-likelihood tail fits.

Two tail models of ``|X|`` above a threshold ``u = x_min``:

* power law, ``P(|X| > x | |X| > u) = (x/u)^-alpha``; the MLE (Hill) is
  ``alpha = k / sum log(x_i / u)`` over the ``k`` samples above ``u``. The
  paper's "power-law tail of exponent -3" of the CPDF is ``alpha = 3`` (a PDF
  tail ``x^-(alpha+1)``);
* exponential, ``P(|X| > x | |X| > u) = exp(-lambda (x - u))``; the MLE is
  ``lambda = k / sum (x_i - u)``.

``x_min`` is chosen as Clauset, Shalizi & Newman (SIAM Rev. 51, 661, 2009)
do: among candidate thresholds (order statistics leaving ``k`` samples
above, ``k`` log-spaced), the one whose fit is closest to the data above it
in the Kolmogorov-Smirnov distance ``D`` (:func:`scan_thresholds`).

Goodness of fit, two statements (:func:`fit_tail`):

* CSN's semi-parametric bootstrap ``p``: synthetic samples drawn from the
  fitted tail above ``x_min`` and from the data below it, each refitted
  with its own threshold; ``p`` is the fraction whose ``D`` exceeds the
  data's. It assumes independent samples: displacements of neighbouring
  tracers and successive cycles are correlated, which makes the data's ``D``
  larger than for independent samples of the same law, so ``p`` is a lower
  bound; and with 10^5 to 10^6 samples any small departure from the exact
  law gives ``p ~ 0``;
* Vuong's likelihood-ratio test of the power law against the exponential on
  the same tail: the mean log-likelihood ratio per sample with its standard
  error from cells (:mod:`filsim.mixing.statistics`), so correlated samples
  are not counted as independent. ``z > 0`` favours the power law.

Intervals of ``alpha`` and ``lambda`` come from the cells in the same way
(their inverses, mean log-excess and mean excess, are ratios over the
cells: :func:`filsim.mixing.statistics.crossed_ratio`); the asymptotic
``parameter / sqrt(k)`` of independent samples is kept for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats as _stats

from .statistics import BlockEstimate, crossed_ratio, time_blocks, tracer_groups

KINDS = ("power_law", "exponential")


def ccdf(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Empirical complementary CDF: sorted samples ``x`` and ``P(X >= x)`` at each.

    For continuous data this is ``P(X > x)``; the ``>=`` form never reaches 0,
    so it can be drawn on log axes.
    """
    x = np.sort(np.asarray(samples, dtype=float).ravel())
    n = x.size
    return x, (n - np.arange(n)) / n


def component_ccdf(displacements: np.ndarray, component: int) -> tuple[np.ndarray, np.ndarray]:
    """CCDF ``P(|dX_c| >= x)`` of one component (0 x, 1 y, 2 z) of all displacements."""
    dx = np.asarray(displacements, dtype=float)
    return ccdf(np.abs(dx[..., component]))


def thinned_ccdf(samples: np.ndarray, n_points: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ccdf` at about ``n_points`` ranks, log-spaced in ``P`` (every one of the
    largest ``n_points // 4`` samples kept), for figures of very many samples."""
    x, p = ccdf(samples)
    n = x.size
    if n <= n_points:
        return x, p
    top = n_points // 4
    from_top = np.unique(np.rint(np.geomspace(1, n, n_points - top)).astype(int))
    from_top = np.union1d(from_top, np.arange(1, top + 1))  # 1 = the largest sample
    idx = np.sort(n - from_top)
    return x[idx], p[idx]


@dataclass(frozen=True)
class TailFit:
    """Maximum-likelihood fit of the tail of ``|X|`` above ``threshold``.

    kind 'exponential': ``P(|X| > x) ~ exp(-parameter x)`` (``parameter`` is
    the rate). kind 'power_law': ``P(|X| > x) ~ x^(-parameter)``.
    stderr: asymptotic standard error ``parameter / sqrt(n_tail)`` for
    independent samples (inverse Fisher information of the MLE).
    """

    kind: str
    parameter: float
    stderr: float
    threshold: float
    n_tail: int
    n_total: int


def _abs_finite(samples) -> np.ndarray:
    x = np.abs(np.asarray(samples, dtype=float).ravel())
    return x[np.isfinite(x)]


def _tail(samples, tail_fraction, threshold):
    x = _abs_finite(samples)
    n = x.size
    if threshold is None:
        if not 0 < tail_fraction < 1:
            raise ValueError(f"`tail_fraction` must be in (0, 1), got {tail_fraction!r}")
        k = int(math.floor(tail_fraction * n))
        if k < 2 or k >= n:
            raise ValueError(f"too few samples ({n}) for tail_fraction = {tail_fraction}")
        xs = np.sort(x)
        u = float(xs[n - k - 1])  # the (k+1)-th largest value
        tail = xs[n - k :]
    else:
        u = float(threshold)
        tail = x[x > u]
        if tail.size < 2:
            raise ValueError(f"fewer than 2 samples above threshold {u!r}")
    return tail, u, n


def _mle(kind: str, tail: np.ndarray, u: float) -> float:
    total = float(np.sum(np.log(tail / u) if kind == "power_law" else tail - u))
    if not total > 0:
        raise ValueError("tail has no spread above the threshold")
    return tail.size / total


def fit_exponential_tail(
    samples: np.ndarray, tail_fraction: float = 0.1, threshold: float | None = None
) -> TailFit:
    """MLE rate of an exponential tail of ``|samples|`` above a fixed threshold ``u``.

    ``u`` is the ``1 - tail_fraction`` order statistic, or given. Above it the
    excesses ``|X| - u`` of an exponential tail are exponential with the same
    rate (memorylessness): ``lambda = k / sum(|X_i| - u)``.
    """
    tail, u, n = _tail(samples, tail_fraction, threshold)
    rate = _mle("exponential", tail, u)
    return TailFit("exponential", rate, rate / math.sqrt(tail.size), u, tail.size, n)


def fit_power_law_tail(
    samples: np.ndarray, tail_fraction: float = 0.1, threshold: float | None = None
) -> TailFit:
    """Hill estimator of ``alpha`` in ``P(|X| > x) ~ x^-alpha`` above a fixed threshold.

    ``u`` (> 0) as for :func:`fit_exponential_tail`; ``alpha = k / sum(log(|X_i|/u))``.
    For an exponential tail the Hill value grows roughly like ``lambda u``
    with the threshold, for a power law it stays put.
    """
    tail, u, n = _tail(samples, tail_fraction, threshold)
    if not u > 0:
        raise ValueError("power-law tail needs a positive threshold")
    alpha = _mle("power_law", tail, u)
    return TailFit("power_law", alpha, alpha / math.sqrt(tail.size), u, tail.size, n)


def _tail_cdf(kind: str, x: np.ndarray, u: float, parameter: float) -> np.ndarray:
    if kind == "power_law":
        return 1.0 - (x / u) ** (-parameter)
    return 1.0 - np.exp(-parameter * (x - u))


def ks_distance(kind: str, tail_sorted: np.ndarray, u: float, parameter: float) -> float:
    """Kolmogorov-Smirnov distance between the sorted tail sample above ``u`` and the fit."""
    k = tail_sorted.size
    cdf = _tail_cdf(kind, tail_sorted, u, parameter)
    upper = np.arange(1, k + 1) / k
    return float(max(np.max(upper - cdf), np.max(cdf - (upper - 1.0 / k))))


def candidate_tail_sizes(n: int, k_min: int = 50, n_candidates: int = 40) -> np.ndarray:
    """Tail sizes ``k`` tried for ``x_min``: log-spaced from ``k_min`` to ``n // 2``."""
    k_max = n // 2
    if k_max < max(k_min, 2):
        raise ValueError(f"{n} samples are too few for tails of at least {k_min}")
    return np.unique(np.rint(np.geomspace(k_min, k_max, n_candidates)).astype(int))


@dataclass(frozen=True)
class ThresholdScan:
    """Fits at candidate thresholds: tail sizes k, thresholds u, MLE parameters, KS distances."""

    kind: str
    tail_size: np.ndarray
    threshold: np.ndarray
    parameter: np.ndarray
    ks: np.ndarray

    @property
    def best(self) -> int:
        """Index of the threshold with the smallest KS distance."""
        return int(np.nanargmin(self.ks))


def scan_thresholds(kind: str, sorted_abs: np.ndarray, tail_sizes: np.ndarray) -> ThresholdScan:
    """MLE and KS distance at each candidate (``u`` = the ``(k+1)``-th largest value).

    The MLEs come from suffix sums of ``log x`` (power law) or ``x``
    (exponential), so each candidate costs one pass over its tail for the KS
    distance only.
    """
    n = sorted_abs.size
    sizes = np.asarray(tail_sizes, dtype=int)
    u = sorted_abs[n - sizes - 1].astype(float)
    par = np.full(sizes.size, np.nan)
    ks = np.full(sizes.size, np.nan)
    if kind == "power_law":
        with np.errstate(divide="ignore"):
            values = np.log(sorted_abs)
        with np.errstate(divide="ignore"):
            shift = np.log(u)
    else:
        values = sorted_abs.astype(float)
        shift = u
    top = np.cumsum(values[::-1])  # top[k - 1]: the sum of the k largest
    ranks = np.arange(1, int(sizes.max()) + 1, dtype=float) if sizes.size else np.empty(0)
    for i, k in enumerate(sizes):
        if not np.isfinite(shift[i]):
            continue
        total = top[k - 1] - k * shift[i]
        if not total > 0:
            continue
        par[i] = k / total
        cdf = -np.expm1(-par[i] * (values[n - k :] - shift[i]))
        upper = ranks[:k] / k
        ks[i] = max(float(np.max(upper - cdf)), float(np.max(cdf - upper)) + 1.0 / k)
    if not np.any(np.isfinite(ks)):
        raise ValueError(f"no candidate threshold gives a {kind} fit")
    return ThresholdScan(kind, sizes, u, par, ks)


def _sorted_tail_sample(kind, rng, size, u, parameter):
    """``size`` sorted draws from the fitted tail above ``u`` (sorted uniforms, mapped)."""
    if size == 0:
        return np.empty(0)
    spacings = np.cumsum(rng.exponential(size=size + 1))
    e = spacings[:-1] / spacings[-1]  # sorted uniforms on (0, 1)
    if kind == "power_law":
        return u * (1.0 - e) ** (-1.0 / parameter)
    return u - np.log1p(-e) / parameter


def gof_pvalue(
    kind: str,
    sorted_abs: np.ndarray,
    scan: ThresholdScan,
    n_samples: int,
    rng: np.random.Generator,
) -> float:
    """CSN's semi-parametric bootstrap p-value of the best fit of ``scan`` (module docstring).

    Each synthetic sample is built sorted: the body resampled from the data
    at or below ``x_min`` (multinomial counts), the tail drawn from the fit.
    """
    if n_samples <= 0:
        return float("nan")
    best = scan.best
    n = sorted_abs.size
    k = int(scan.tail_size[best])
    u = float(scan.threshold[best])
    d_data = float(scan.ks[best])
    body = sorted_abs[: n - k]
    worse = 0
    for _ in range(int(n_samples)):
        n_tail = int(rng.binomial(n, k / n))
        counts = np.bincount(rng.integers(0, body.size, n - n_tail), minlength=body.size)
        synth = np.concatenate(
            [
                np.repeat(body, counts),
                _sorted_tail_sample(kind, rng, n_tail, u, scan.parameter[best]),
            ]
        )
        d = float(np.nanmin(scan_thresholds(kind, synth, scan.tail_size).ks))
        worse += d >= d_data
    return worse / int(n_samples)


def _log_density(kind, x, u, parameter):
    if kind == "power_law":
        return np.log(parameter / u) - (parameter + 1.0) * np.log(x / u)
    return math.log(parameter) - parameter * (x - u)


def _cell_labels(shape, n_groups, n_blocks):
    """Cell label ``b * G + g`` of every (cycle, tracer) sample; -1 off the blocks."""
    n_cycles, n_tracers = shape
    blocks = time_blocks(n_cycles, n_blocks)
    block_of = np.full(n_cycles, -1)
    for b, (start, stop) in enumerate(blocks):
        block_of[start:stop] = b
    groups = tracer_groups(n_tracers, n_groups)
    labels = block_of[:, None] * n_groups + groups[None, :]
    return np.where(block_of[:, None] >= 0, labels, -1)


def _cell_sums(values, labels, n_cells):
    ok = labels >= 0
    return np.bincount(labels[ok], weights=values[ok], minlength=n_cells)


@dataclass(frozen=True)
class TailModel:
    """A tail fit with its threshold chosen, interval and goodness of fit (module docstring).

    parameter: alpha (power law) or lambda (exponential, 1/length), the MLE
    over all samples above ``x_min``; interval: its :class:`BlockEstimate`
    (its ``value`` is the same MLE; the interval is that of the mean
    log-excess or excess, transformed, so it need not be symmetric);
    stderr_iid: ``parameter / sqrt(n_tail)``. ks: the KS distance at
    ``x_min``; gof_p: the bootstrap p-value from ``gof_samples`` samples (NaN
    when not computed). lr_z, lr_p: Vuong's statistic of power law against
    exponential (positive favours the power law) and its two-sided p, with
    the cells' standard error. scan: the fits at all candidate thresholds.
    cell_sums, cell_counts: (n_blocks, n_groups) sums of the log-excess
    (power law) or excess (exponential) and the numbers of samples above
    ``x_min`` in each cell (:func:`block_parameters`).
    """

    kind: str
    parameter: float
    x_min: float
    n_tail: int
    n_total: int
    stderr_iid: float
    interval: BlockEstimate
    ks: float
    gof_p: float
    gof_samples: int
    lr_z: float
    lr_p: float
    scan: ThresholdScan
    cell_sums: np.ndarray
    cell_counts: np.ndarray

    @property
    def ci(self) -> tuple[float, float]:
        return self.interval.ci_low, self.interval.ci_high


def fit_tail(
    kind: str,
    samples: np.ndarray,
    *,
    n_groups: int = 8,
    n_blocks: int = 4,
    k_min: int = 50,
    n_candidates: int = 40,
    gof_samples: int = 0,
    confidence: float = 0.95,
    rng: np.random.Generator | None = None,
) -> TailModel:
    """Fit a ``kind`` tail to ``|samples|`` (n_cycles, n_tracers) with ``x_min`` by KS.

    Cells for the interval and the likelihood ratio: ``n_blocks`` blocks of
    cycles x ``n_groups`` interleaved tracer groups. ``gof_samples`` > 0
    adds the bootstrap p-value (cost: that many refits with the threshold scan).
    """
    if kind not in KINDS:
        raise ValueError(f"`kind` = {kind!r}: must be one of {KINDS}")
    values = np.abs(np.asarray(samples, dtype=float))
    if values.ndim != 2:
        raise ValueError(f"`samples` must be (n_cycles, n_tracers), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("`samples` has non-finite values")
    sorted_abs = np.sort(values.ravel())
    n = sorted_abs.size
    scan = scan_thresholds(kind, sorted_abs, candidate_tail_sizes(n, k_min, n_candidates))
    best = scan.best
    u = float(scan.threshold[best])
    k = int(scan.tail_size[best])
    parameter = float(scan.parameter[best])

    n_cells = n_blocks * n_groups
    labels = _cell_labels(values.shape, n_groups, n_blocks)
    above = values > u
    safe = np.where(above, values, u)
    excess = np.where(above, np.log(safe / u) if kind == "power_law" else safe - u, 0.0)
    counts = _cell_sums(above.astype(float), labels, n_cells).reshape(n_blocks, n_groups)
    sums = _cell_sums(excess, labels, n_cells).reshape(n_blocks, n_groups)
    inverse = crossed_ratio(sums, counts, confidence)  # 1/alpha or 1/lambda
    lo = 1.0 / inverse.ci_high if inverse.ci_high > 0 else float("nan")
    hi = 1.0 / inverse.ci_low if inverse.ci_low > 0 else float("inf")
    interval = BlockEstimate(
        parameter, inverse.stderr * parameter**2, inverse.dof, lo, hi, confidence,
        n_blocks, n_groups, inverse.var_block, inverse.var_group, inverse.var_rest,
    )  # fmt: skip

    # Vuong: power law against exponential on the same tail, per-sample log-ratio
    alpha = _mle("power_law", sorted_abs[n - k :], u) if u > 0 else float("nan")
    rate = _mle("exponential", sorted_abs[n - k :], u)
    lr_z = lr_p = float("nan")
    if np.isfinite(alpha):
        ratio = np.where(
            above,
            _log_density("power_law", safe, u, alpha) - _log_density("exponential", safe, u, rate),
            0.0,
        )
        mean_lr = crossed_ratio(_cell_sums(ratio, labels, n_cells).reshape(sums.shape), counts)
        if mean_lr.stderr > 0:
            lr_z = mean_lr.value / mean_lr.stderr
            lr_p = float(2.0 * _stats.t.sf(abs(lr_z), mean_lr.dof))

    rng = np.random.default_rng(0) if rng is None else rng
    return TailModel(
        kind=kind,
        parameter=parameter,
        x_min=u,
        n_tail=k,
        n_total=n,
        stderr_iid=parameter / math.sqrt(k),
        interval=interval,
        ks=float(scan.ks[best]),
        gof_p=gof_pvalue(kind, sorted_abs, scan, gof_samples, rng),
        gof_samples=int(gof_samples),
        lr_z=float(lr_z),
        lr_p=lr_p,
        scan=scan,
        cell_sums=sums,
        cell_counts=counts,
    )


def block_parameters(
    model: TailModel, confidence: float = 0.95, min_count: int = 50
) -> dict[str, np.ndarray]:
    """The tail parameter of each time block at the model's ``x_min``, with intervals from the
    block's tracer groups alone: arrays ``parameter``, ``ci_low``, ``ci_high``, ``stderr``
    and ``n_tail`` (B,). A block with fewer than ``min_count`` samples above ``x_min``, or
    with them in fewer than two groups, gets NaN (too few for an interval)."""
    n_blocks = model.cell_sums.shape[0]
    keys = ("parameter", "ci_low", "ci_high", "stderr")
    out = {key: np.full(n_blocks, np.nan) for key in keys}
    out["n_tail"] = model.cell_counts.sum(axis=1)
    for b in range(n_blocks):
        counts = model.cell_counts[b]
        if counts.sum() < min_count or np.count_nonzero(counts) < 2:
            continue
        try:
            row = slice(b, b + 1)
            inv = crossed_ratio(model.cell_sums[row], model.cell_counts[row], confidence)
        except ValueError:
            continue
        if not inv.value > 0:
            continue
        out["parameter"][b] = 1.0 / inv.value
        out["stderr"][b] = inv.stderr / inv.value**2
        out["ci_low"][b] = 1.0 / inv.ci_high if inv.ci_high > 0 else np.nan
        out["ci_high"][b] = 1.0 / inv.ci_low if inv.ci_low > 0 else np.inf
    return out
