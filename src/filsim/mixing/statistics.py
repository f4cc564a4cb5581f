"""Statistics of stroboscopic tracer positions: displacements, MSD, its slope and their errors.

The statistics work on stroboscopic tracer positions ``X(jT)``
(shape ``(P+1, n, 3)``): per-cycle displacements
``dX_j = X((j+1)T) - X(jT)`` (paper eq. Dx), net displacements
``rho(q) = sum_{j<q} dX_j = X(qT) - X(0)`` (eq. rho; the paper sums
``j = 1..q``, which only shifts the origin by one cycle) and the mean square
displacement ``<|rho|^2>(q)`` (eq. msd), with its local slope
``d log MSD / d log q`` and a slope fitted over the last decade of q.

Errors from independent blocks
------------------------------
Successive q of one MSD curve are cumulative sums of the same
displacements, so the scatter of the curve about a line says nothing about
the slope's uncertainty, and a bootstrap over tracers misses that all
tracers move in the same filament's flow. The errors here come from
*cells*: the tracers are dealt into ``G`` interleaved groups (tracer ``k``
in group ``k mod G``, so every group samples every ring) and the window into
``B`` consecutive time blocks. Each cell's estimate (its own MSD from its
block's start, its slope) is computed alone, and the cell values ``v_bg`` are
treated as a crossed two-way layout, ``v_bg = mu + a_b + c_g + e_bg``: a
block effect (the filament's history, shared by all tracers), a group effect
and the rest. The variance of the grand mean is then
``(MS_B + MS_G - MS_E) / (B G)`` in the usual mean squares (variance
components truncated at zero), with Satterthwaite's degrees of freedom and a
Student-t interval (:func:`crossed_mean`). With ``B = 1`` it reduces to the
spread over groups alone, which does not cover the filament's history; the
datasets say which was used. Blocks must be longer than the correlation
time of the displacements for the cells to be independent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats as _stats

# ----------------------------------------------------------------------------
# displacements and the MSD
# ----------------------------------------------------------------------------


def cycle_displacements(strobe_positions: np.ndarray) -> np.ndarray:
    """Per-cycle displacements ``dX_j = X((j+1)T) - X(jT)`` (P, n, 3) from (P+1, n, 3)."""
    x = np.asarray(strobe_positions, dtype=float)
    if x.ndim != 3 or x.shape[0] < 1:
        raise ValueError(f"`strobe_positions` must have shape (P+1, n, dim), got {x.shape}")
    return np.diff(x, axis=0)


def net_displacements(displacements: np.ndarray) -> np.ndarray:
    """``rho(q) = sum_{j<q} dX_j`` for q = 0..P, shape (P+1, n, 3), with ``rho(0) = 0``."""
    dx = np.asarray(displacements, dtype=float)
    if dx.ndim != 3:
        raise ValueError(f"`displacements` must have shape (P, n, dim), got {dx.shape}")
    rho = np.zeros((dx.shape[0] + 1,) + dx.shape[1:])
    np.cumsum(dx, axis=0, out=rho[1:])
    return rho


def mean_square_displacement(rho: np.ndarray) -> np.ndarray:
    """``<|rho|^2>(q)`` averaged over tracers (paper eq. msd), shape (P+1,)."""
    r = np.asarray(rho, dtype=float)
    if r.ndim != 3:
        raise ValueError(f"`rho` must have shape (P+1, n, dim), got {r.shape}")
    return np.mean(np.sum(r * r, axis=2), axis=1)


def about_mean_drift(rho: np.ndarray) -> np.ndarray:
    """``rho - <rho>``: net displacements (P+1, n, 3) less the tracers' mean at each q."""
    r = np.asarray(rho, dtype=float)
    return r - r.mean(axis=1, keepdims=True)


def log_spaced_lags(q_min: int, q_max: int, per_decade: int = 10) -> np.ndarray:
    """Distinct integers from ``q_min`` to ``q_max`` (both kept), about evenly spaced in log q."""
    q_min, q_max = int(q_min), int(q_max)
    if not 1 <= q_min <= q_max:
        raise ValueError(f"need 1 <= q_min <= q_max, got {q_min}, {q_max}")
    n = max(2, int(math.ceil(per_decade * math.log10(q_max / q_min))) + 1)
    return np.unique(np.rint(np.geomspace(q_min, q_max, n)).astype(int))


def local_slope(msd: np.ndarray, per_decade: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """``d log MSD / d log q`` from an MSD curve (P+1,) sampled at q = 0..P.

    The slope between successive lags of :func:`log_spaced_lags` (1..P),
    placed at their geometric mean: ``(q_mid, slope)``. A difference over
    about a ``10^(1/per_decade)`` ratio of q rather than between neighbouring
    integers, where the steps in log q are tiny and the noise large.
    """
    m = np.asarray(msd, dtype=float)
    p = m.size - 1
    if p < 2:
        return np.empty(0), np.empty(0)
    q = log_spaced_lags(1, p, per_decade)
    lq = np.log(q)
    with np.errstate(divide="ignore", invalid="ignore"):
        lm = np.log(m[q])
    return np.exp(0.5 * (lq[1:] + lq[:-1])), np.diff(lm) / np.diff(lq)


def fit_loglog_slope(q: np.ndarray, values: np.ndarray) -> tuple[float, float, float]:
    """``(slope, stderr, intercept)`` of ``log(values)`` on ``log(q)`` by least squares.

    ``stderr`` is the ordinary least-squares one from the residuals: it
    assumes independent points, which successive MSD values are not (see the
    module docstring for the errors that are used).
    """
    lx = np.log(np.asarray(q, dtype=float))
    ly = np.log(np.asarray(values, dtype=float))
    if lx.size < 2 or not (np.all(np.isfinite(lx)) and np.all(np.isfinite(ly))):
        raise ValueError("need at least 2 positive, finite points for a log-log fit")
    xm = lx.mean()
    sxx = np.sum((lx - xm) ** 2)
    if sxx == 0:
        raise ValueError("need at least 2 distinct q for a log-log fit")
    slope = float(np.sum((lx - xm) * (ly - ly.mean())) / sxx)
    intercept = float(ly.mean() - slope * xm)
    if lx.size > 2:
        resid = ly - (intercept + slope * lx)
        stderr = float(np.sqrt(np.sum(resid**2) / (lx.size - 2) / sxx))
    else:
        stderr = float("nan")
    return slope, stderr, intercept


@dataclass(frozen=True)
class SlopeFit:
    """Least-squares line ``log MSD = slope log q + intercept`` over integer ``q_min..q_max``.

    stderr: the least-squares standard error, which treats the (strongly
    correlated) points as independent and so understates the uncertainty.
    """

    slope: float
    stderr: float
    intercept: float
    q_min: int
    q_max: int
    n_points: int


def msd_slope(rho: np.ndarray, q_min: int | None = None, q_max: int | None = None) -> SlopeFit:
    """Log-log slope of the MSD of ``rho`` (P+1, n, 3) over integer q in ``[q_min, q_max]``.

    Defaults ``q_min = max(1, P // 4)``, ``q_max = P``. Every integer q in the
    range is one point. Slope 1 is diffusion, 2 ballistic motion.
    """
    r = np.asarray(rho, dtype=float)
    msd = mean_square_displacement(r)
    p = msd.size - 1
    lo = max(1, p // 4) if q_min is None else int(q_min)
    hi = p if q_max is None else int(q_max)
    if not 1 <= lo < hi <= p:
        raise ValueError(f"need 1 <= q_min < q_max <= P = {p}, got {lo}, {hi}")
    q = np.arange(lo, hi + 1)
    slope, stderr, intercept = fit_loglog_slope(q, msd[lo : hi + 1])
    return SlopeFit(slope, stderr, intercept, lo, hi, q.size)


# ----------------------------------------------------------------------------
# cells: tracer groups x time blocks, and the crossed two-way variance
# ----------------------------------------------------------------------------


def tracer_groups(n_tracers: int, n_groups: int) -> np.ndarray:
    """Group label (n_tracers,) of each tracer: ``k mod n_groups`` (interleaved)."""
    if int(n_groups) < 1 or int(n_groups) > int(n_tracers):
        raise ValueError(f"need 1 <= n_groups <= n_tracers = {n_tracers}, got {n_groups}")
    return np.arange(int(n_tracers)) % int(n_groups)


def time_blocks(n_cycles: int, n_blocks: int) -> np.ndarray:
    """``(n_blocks, 2)`` cycle ranges ``[start, stop)`` of equal length covering ``0..n_cycles``.

    The length is ``n_cycles // n_blocks``; a remainder is left off the end.
    """
    if int(n_blocks) < 1 or int(n_blocks) > int(n_cycles):
        raise ValueError(f"need 1 <= n_blocks <= n_cycles = {n_cycles}, got {n_blocks}")
    length = int(n_cycles) // int(n_blocks)
    starts = np.arange(int(n_blocks)) * length
    return np.stack([starts, starts + length], axis=1)


@dataclass(frozen=True)
class BlockEstimate:
    """A mean over independent cells with its confidence interval.

    value: the estimate. stderr: its standard error from the crossed
    two-way layout (module docstring); dof: Satterthwaite's degrees of
    freedom of that variance; [ci_low, ci_high]: the Student-t interval at
    ``confidence``. var_block, var_group, var_rest: the variance components
    (of one cell value). n_blocks x n_groups cells.
    """

    value: float
    stderr: float
    dof: float
    ci_low: float
    ci_high: float
    confidence: float
    n_blocks: int
    n_groups: int
    var_block: float = float("nan")
    var_group: float = float("nan")
    var_rest: float = float("nan")


def _interval(value, stderr, dof, confidence):
    if not (np.isfinite(stderr) and np.isfinite(dof) and dof > 0):
        return float("nan"), float("nan")
    half = float(_stats.t.ppf(0.5 + 0.5 * confidence, dof)) * stderr
    return value - half, value + half


def _crossed_variance(v: np.ndarray) -> tuple[float, float, float, float, float]:
    """``(var_of_mean, dof, var_block, var_group, var_rest)`` of cell values ``v`` (B, G)."""
    n_b, n_g = v.shape
    m = v.mean()
    if n_b == 1 or n_g == 1:
        flat = v.ravel()
        if flat.size < 2:
            return float("nan"), float("nan"), float("nan"), float("nan"), float("nan")
        var = float(np.var(flat, ddof=1))
        comps = (var, 0.0, 0.0) if n_g == 1 else (0.0, var, 0.0)
        return var / flat.size, float(flat.size - 1), *comps
    rows = v.mean(axis=1)
    cols = v.mean(axis=0)
    df_b, df_g, df_e = n_b - 1, n_g - 1, (n_b - 1) * (n_g - 1)
    ms_b = n_g * float(np.sum((rows - m) ** 2)) / df_b
    ms_g = n_b * float(np.sum((cols - m) ** 2)) / df_g
    ms_e = float(np.sum((v - rows[:, None] - cols[None, :] + m) ** 2)) / df_e
    # var(mean) = s_B^2/B + s_G^2/G + s_E^2/(BG), s_B^2 = (MS_B - MS_E)/G etc., truncated at 0
    terms = []
    var_b = var_g = 0.0
    if ms_b > ms_e:
        var_b = (ms_b - ms_e) / n_g
        terms += [(ms_b, df_b), (-ms_e, df_e)]
    if ms_g > ms_e:
        var_g = (ms_g - ms_e) / n_b
        terms += [(ms_g, df_g), (-ms_e, df_e)]
    terms.append((ms_e, df_e))
    total = sum(t for t, _ in terms)
    var_mean = total / (n_b * n_g)
    denom = sum(t * t / df for t, df in terms)
    dof = total * total / denom if denom > 0 else float("nan")
    return var_mean, dof, var_b, var_g, ms_e


def crossed_mean(values: np.ndarray, confidence: float = 0.95) -> BlockEstimate:
    """Mean of cell values (B, G) with the crossed two-way interval (module docstring)."""
    v = np.asarray(values, dtype=float)
    if v.ndim != 2 or v.size < 2:
        raise ValueError(f"`values` must be (n_blocks, n_groups) with >= 2 cells, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("`values` has non-finite cells")
    var_mean, dof, vb, vg, ve = _crossed_variance(v)
    value = float(v.mean())
    stderr = math.sqrt(var_mean) if np.isfinite(var_mean) else float("nan")
    lo, hi = _interval(value, stderr, dof, confidence)
    return BlockEstimate(value, stderr, dof, lo, hi, confidence, *v.shape, vb, vg, ve)


def crossed_ratio(sums: np.ndarray, counts: np.ndarray, confidence: float = 0.95) -> BlockEstimate:
    """``sum(sums) / sum(counts)`` over cells (B, G) with the crossed interval.

    For a mean over unequal cells (a tail's mean log-excess, say): the ratio
    is linearised, ``R - R_true ~ mean_c (S_c - R n_c) / mean(n)``, and those
    cell values go through :func:`crossed_mean` (the delta method).
    """
    s = np.asarray(sums, dtype=float)
    n = np.asarray(counts, dtype=float)
    if s.shape != n.shape or s.ndim != 2:
        raise ValueError("`sums` and `counts` must be (n_blocks, n_groups) arrays of one shape")
    total = float(n.sum())
    if not total > 0:
        raise ValueError("no samples in any cell")
    ratio = float(s.sum()) / total
    linear = (s - ratio * n) / (total / n.size)
    spread = crossed_mean(linear, confidence)
    lo, hi = _interval(ratio, spread.stderr, spread.dof, confidence)
    return BlockEstimate(
        ratio, spread.stderr, spread.dof, lo, hi, confidence, *s.shape,
        spread.var_block, spread.var_group, spread.var_rest,
    )  # fmt: skip


def consistency(values: np.ndarray, stderrs: np.ndarray) -> tuple[float, int, float]:
    """Do sub-window estimates agree within their errors? ``(chi2, dof, p)``.

    ``chi2 = sum((v - v_w)^2 / se^2)`` about the inverse-variance weighted
    mean ``v_w``, with ``len(v) - 1`` degrees of freedom; ``p`` is the chance
    of a larger chi2 if all sub-windows measured the same quantity.
    """
    v = np.asarray(values, dtype=float)
    se = np.asarray(stderrs, dtype=float)
    ok = np.isfinite(v) & np.isfinite(se) & (se > 0)
    if ok.sum() < 2:
        return float("nan"), 0, float("nan")
    w = 1.0 / se[ok] ** 2
    mean = float(np.sum(w * v[ok]) / np.sum(w))
    chi2 = float(np.sum(w * (v[ok] - mean) ** 2))
    dof = int(ok.sum() - 1)
    return chi2, dof, float(_stats.chi2.sf(chi2, dof))


# ----------------------------------------------------------------------------
# the MSD slope over the last decade, from cells
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class MsdSlope:
    """Slope of the MSD over the last decade of q, from cells (module docstring).

    estimate: the mean of the cells' slopes with its interval. Each cell is
    one tracer group over one time block of ``block_cycles`` cycles, its MSD
    taken from the block's start (about the group's own mean drift when
    ``centred``) and its slope fitted by least squares on lags of
    :func:`log_spaced_lags` from ``q_min = ceil(block_cycles / 10)`` to
    ``q_max = block_cycles``. cell_slopes: (n_blocks, n_groups).
    """

    estimate: BlockEstimate
    q_min: int
    q_max: int
    block_cycles: int
    centred: bool
    cell_slopes: np.ndarray


def cell_msd(
    strobe_positions: np.ndarray, groups: np.ndarray, start: int, stop: int, centred: bool = False
) -> np.ndarray:
    """MSD (G, stop - start + 1) of each tracer group from ``X(start T)`` to ``X(stop T)``."""
    x = np.asarray(strobe_positions, dtype=float)
    rho = x[start : stop + 1] - x[start]
    n_groups = int(groups.max()) + 1
    out = np.empty((n_groups, stop - start + 1))
    for g in range(n_groups):
        r = rho[:, groups == g]
        if centred:
            r = r - r.mean(axis=1, keepdims=True)
        out[g] = np.mean(np.sum(r * r, axis=2), axis=1)
    return out


def msd_slope_blocks(
    strobe_positions: np.ndarray,
    n_groups: int = 8,
    n_blocks: int = 1,
    *,
    centred: bool = False,
    decade: float = 10.0,
    per_decade: int = 10,
    confidence: float = 0.95,
) -> MsdSlope:
    """The MSD's slope over the last decade of q with an interval from cells.

    ``strobe_positions`` (P+1, n, 3); ``n_groups`` interleaved tracer groups
    and ``n_blocks`` consecutive time blocks of ``P // n_blocks`` cycles
    (:class:`MsdSlope`). ``decade`` sets the fitted range
    ``[ceil(L / decade), L]`` for blocks of ``L`` cycles.
    """
    x = np.asarray(strobe_positions, dtype=float)
    if x.ndim != 3:
        raise ValueError(f"`strobe_positions` must be (P+1, n, 3), got {x.shape}")
    blocks = time_blocks(x.shape[0] - 1, n_blocks)
    groups = tracer_groups(x.shape[1], n_groups)
    length = int(blocks[0, 1] - blocks[0, 0])
    q_min = max(1, int(math.ceil(length / float(decade))))
    if q_min >= length:
        raise ValueError(f"blocks of {length} cycles are too short for a slope over a decade")
    lags = log_spaced_lags(q_min, length, per_decade)
    slopes = np.empty((blocks.shape[0], int(n_groups)))
    for b, (start, stop) in enumerate(blocks):
        msd = cell_msd(x, groups, int(start), int(stop), centred)
        for g in range(int(n_groups)):
            slopes[b, g] = fit_loglog_slope(lags, msd[g, lags])[0]
    return MsdSlope(crossed_mean(slopes, confidence), q_min, length, length, centred, slopes)
