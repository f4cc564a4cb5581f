"""Periods, Lyapunov exponents and the paper's dynamical phases of a run.

The paper (section III, figure 2A) sorts the late-time stroboscopic
dynamics of the shape into five phases:

``straight``
    the filament stays straight;
``buckled``
    the same bent shape at every period end (period 1);
``periodic``
    the shape repeats after ``p > 1`` periods;
``complex``
    no period up to the longest one looked for (chaotic);
``complex_transient``
    aperiodic for a long time, then settled into a (possibly very slowly
    changing) shape.

"Shape" is the curvature profile ``kappa_n(s)`` at ``t = nT``; the filament
may come back translated or rotated (PHYSICS.md). Distances between shapes
use :func:`filsim.shape.shape_distance`, the L2 norm ``sqrt(int (ka - kb)^2
ds)``. Self-crossing (unphysical with local drag) is reported as a flag that
marks a run invalid; it does not change the label.

Tolerances are relative; see :func:`detect_period` for exactly to what.
They have no defaults here: they depend on how well the period-end state is
known (PHYSICS.md: about 1e-7 at mubar = 3.35e5, 1e-4 at 3.35e6), so the
workflow's config states them.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from . import shape
from .io import provenance
from .scene import Scene
from .strobe import curvature_sequence, flat_period_map, remove_rigid_motion, theta_sequence

__all__ = [
    "PHASES",
    "LyapunovResult",
    "PeriodResult",
    "PhaseResult",
    "classify",
    "detect_period",
    "filament_lyapunov",
    "lyapunov_exponent",
    "phase_dataset",
]

PHASES = ("straight", "buckled", "periodic", "complex", "complex_transient")

Metric = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _as_count(name: str, value, minimum: int) -> int:
    """``value`` as an int ``>= minimum``, or a ValueError naming ``name``."""
    if isinstance(value, bool):
        raise ValueError(f"`{name}` must be an integer, got {value!r}")
    try:
        number = operator.index(value)
    except TypeError:
        raise ValueError(f"`{name}` must be an integer, got {value!r}") from None
    if number < minimum:
        raise ValueError(f"`{name}` must be >= {minimum}, got {number}")
    return number


def _as_tolerance(name: str, value) -> float:
    number = float(value)
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError(f"`{name}` must be finite and >= 0, got {value!r}")
    return number


# --------------------------------------------------------------------------
# period detection
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PeriodResult:
    """Outcome of :func:`detect_period`.

    period: the minimal period found, 0 if none up to ``max_period``.
    residual: relative residual of ``period`` (see :func:`detect_period`);
    when none is found, the smallest residual over the lags tested (``nan``
    if none could be tested). best_lag: the lag with that residual.
    residuals: ``(max_period,)`` relative residual of lag ``p`` at entry
    ``p - 1``; ``nan`` for lags the window is too short to test.
    window: ``(start, stop)`` sample indices (into the sequence as passed)
    of the samples compared. scale: the scale the residuals are relative to.
    max_tested: the longest lag the window could test.
    """

    period: int
    residual: float
    best_lag: int
    residuals: np.ndarray
    window: tuple[int, int]
    scale: float
    tol: float
    max_tested: int

    @property
    def found(self) -> bool:
        return self.period > 0


def _default_metric(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    diff = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    if diff.ndim == 1:
        return np.abs(diff)
    return np.sqrt(np.sum(diff.reshape(diff.shape[0], -1) ** 2, axis=1))


def _lag_distances(x: np.ndarray, lag: int, metric: Metric) -> np.ndarray:
    """``metric(x[n + lag], x[n])`` for ``n = 0 .. len(x) - lag - 1``."""
    return np.asarray(metric(x[lag:], x[:-lag]), dtype=np.float64).reshape(-1)


def _sequence_scale(x: np.ndarray, metric: Metric) -> float:
    """Largest size ``metric(x_n, 0)`` of a sample in ``x``."""
    sizes = np.asarray(metric(x, np.zeros_like(x)), dtype=np.float64)
    return float(sizes.max()) if sizes.size else 0.0


def _relative(value: float, scale: float) -> float:
    if scale > 0.0:
        return value / scale
    return 0.0 if value == 0.0 else math.inf


def detect_period(
    sequence: NDArray[np.float64],
    *,
    tol: float,
    max_period: int,
    transient: int = 0,
    window: int | None = None,
    metric: Metric | None = None,
    scale: float | None = None,
    min_repeats: int = 2,
) -> PeriodResult:
    """Minimal period of a stroboscopic sequence.

    Parameters
    ----------
    sequence
        Samples ``x_n`` along axis 0: ``(n,)`` (e.g. Theta_n) or ``(n, ...)``
        (e.g. curvature profiles ``(n, N-2)``).
    tol
        Relative tolerance (see Notes).
    max_period
        Longest period looked for.
    transient
        Samples dropped from the start.
    window
        Compare only the last ``window`` samples after the transient (all if
        ``None``).
    metric
        ``metric(a, b) -> (m,)`` distances of two stacks ``(m, ...)``, e.g.
        ``lambda a, b: shape.shape_distance(a, b, rest_length)``. Default:
        ``|a - b|`` for scalars, the Euclidean norm over the trailing axes
        otherwise.
    scale
        What the residuals are relative to; default ``max_n metric(x_n, 0)``
        over the window (the size of the largest sample).
    min_repeats
        A lag ``p`` is tested only if the window holds at least
        ``min_repeats + 1`` repetitions, i.e. ``>= (min_repeats + 1) p``
        samples, so that a pattern is seen to recur ``min_repeats`` times.

    Returns
    -------
    PeriodResult

    Notes
    -----
    The residual of lag ``p`` is ``max_n metric(x_{n+p}, x_n) / scale`` over
    every pair inside the window, and the period is the smallest tested
    ``p <= max_period`` whose residual is ``<= tol``. Only samples ``p``
    apart are compared, never the start of the window with its end, so a
    slow drift ``delta`` per sample adds only about ``p * delta / scale`` to
    the residual: a drifting periodic sequence is still periodic when that is
    below ``tol``, and the residual reports how close it came. If ``scale``
    is 0 (all samples zero) every lag has residual 0.
    """
    x = np.asarray(sequence, dtype=np.float64)
    if x.ndim == 0:
        raise ValueError("`sequence` must have at least one axis (samples along axis 0)")
    tol = _as_tolerance("tol", tol)
    max_period = _as_count("max_period", max_period, 1)
    transient = _as_count("transient", transient, 0)
    min_repeats = _as_count("min_repeats", min_repeats, 1)
    if transient >= x.shape[0]:
        raise ValueError(f"`transient` = {transient} leaves no samples of {x.shape[0]}")
    start, stop = transient, x.shape[0]
    if window is not None:
        window = _as_count("window", window, 1)
        start = max(start, stop - window)
    if metric is None:
        metric = _default_metric
    x_win = x[start:stop]
    if not np.all(np.isfinite(x_win)):
        raise ValueError("`sequence` has non-finite samples in the window")
    if scale is None:
        scale = _sequence_scale(x_win, metric)
    scale = _as_tolerance("scale", scale)
    length = stop - start
    max_tested = min(max_period, length // (min_repeats + 1))
    residuals = np.full(max_period, np.nan)
    period = 0
    for lag in range(1, max_tested + 1):
        residuals[lag - 1] = _relative(float(_lag_distances(x_win, lag, metric).max()), scale)
        if residuals[lag - 1] <= tol:
            period = lag
            break
    if period:
        best_lag, residual = period, float(residuals[period - 1])
    elif max_tested > 0:
        best_lag = int(np.nanargmin(residuals)) + 1
        residual = float(residuals[best_lag - 1])
    else:
        best_lag, residual = 0, math.nan
    return PeriodResult(
        period=period,
        residual=residual,
        best_lag=best_lag,
        residuals=residuals,
        window=(start, stop),
        scale=scale,
        tol=tol,
        max_tested=max_tested,
    )


def _settle_start(
    x: np.ndarray, *, tol: float, scale: float, max_period: int, metric: Metric, min_repeats: int
) -> int | None:
    """Earliest index ``s`` from which ``x[s:]`` has some period ``p <= max_period``.

    For each lag ``p`` the tail from ``s`` is periodic iff no pair
    ``(n, n + p)`` with ``n >= s`` is further apart than ``tol * scale``, so
    ``s_p`` is one past the last such violation; the tail must hold
    ``(min_repeats + 1) p`` samples. ``None`` if no lag qualifies.
    """
    threshold = tol * scale
    best = None
    for lag in range(1, max_period + 1):
        if x.shape[0] < (min_repeats + 1) * lag:
            break
        bad = np.flatnonzero(_lag_distances(x, lag, metric) > threshold)
        s = int(bad[-1]) + 1 if bad.size else 0
        if x.shape[0] - s >= (min_repeats + 1) * lag and (best is None or s < best):
            best = s
    return best


# --------------------------------------------------------------------------
# Lyapunov exponents
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LyapunovResult:
    """Outcome of :func:`lyapunov_exponent`; exponents are per map iteration.

    exponent: the estimate, ``sum ln(d_k / d_0) / n_steps``.
    stderr: its uncertainty, ``std(block estimates, ddof=1) / sqrt(n_blocks)``
    over ``n_blocks`` contiguous blocks of the renormalisations (``nan``
    with fewer than two blocks); blocks must be longer than the correlation
    time of the growth rates for this to be honest.
    running: ``(n_renorm,)`` the estimate after each renormalisation.
    log_growth: ``(n_renorm,)`` ``ln(d_k / d_0)`` of each renormalisation.
    message: empty, or why the estimate stopped early (trajectories merged).
    """

    exponent: float
    stderr: float
    running: np.ndarray
    log_growth: np.ndarray
    n_steps: int
    eps: float
    renorm_every: int
    transient: int
    n_blocks: int
    message: str = ""


def lyapunov_exponent(
    map_fn: Callable[[np.ndarray], np.ndarray],
    x0: NDArray[np.float64],
    *,
    n_steps: int,
    eps: float,
    renorm_every: int = 1,
    transient: int = 0,
    n_blocks: int = 10,
    project: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    direction: NDArray[np.float64] | None = None,
    rng: np.random.Generator | None = None,
) -> LyapunovResult:
    """Largest Lyapunov exponent of a map by two nearby trajectories (Benettin et al.).

    Parameters
    ----------
    map_fn
        The map ``x -> F(x)`` on arrays of ``x0``'s shape; must be pure.
    x0
        Initial state.
    n_steps
        Map iterations averaged over (after the transient); a multiple of
        ``renorm_every``.
    eps
        Separation of the two trajectories after each renormalisation, in
        the units of the state. Large enough that round-off (and, for a
        simulated map, integration error) is small against it after
        ``renorm_every`` steps, small enough that the separation stays
        linear.
    renorm_every
        Iterations between renormalisations.
    transient
        Iterations of the reference trajectory before measuring.
    n_blocks
        Blocks for the uncertainty estimate.
    project
        ``project(delta, x_ref) -> delta``: removes directions not to be
        measured from a difference before its norm is taken, e.g. neutral
        symmetry directions (:func:`filsim.strobe.remove_rigid_motion`).
        Default: none.
    direction
        Initial perturbation direction; default a normal random vector from
        ``rng`` (default ``np.random.default_rng(0)``).

    Returns
    -------
    LyapunovResult

    Notes
    -----
    The perturbed trajectory starts at ``x + eps v / |v|``; every
    ``renorm_every`` steps the separation ``delta = project(x' - x, x)`` is
    measured (Euclidean norm ``d``), ``ln(d / d_0)`` is accumulated and the
    perturbed state reset to ``x + delta eps / d``. Growth is taken
    relative to the separation ``d_0`` actually stored after the reset,
    which differs from ``eps`` by round-off. If the trajectories merge
    (``d = 0``, a superstable orbit or ``eps`` below round-off), the estimate
    is ``-inf`` with a message; a non-finite state raises FloatingPointError.
    """
    n_steps = _as_count("n_steps", n_steps, 1)
    renorm_every = _as_count("renorm_every", renorm_every, 1)
    transient = _as_count("transient", transient, 0)
    n_blocks = _as_count("n_blocks", n_blocks, 1)
    if n_steps % renorm_every:
        raise ValueError(
            f"`n_steps` = {n_steps} must be a multiple of `renorm_every` = {renorm_every}"
        )
    eps = float(eps)
    if not (math.isfinite(eps) and eps > 0.0):
        raise ValueError(f"`eps` must be positive and finite, got {eps!r}")
    if project is None:

        def project(delta, _ref):
            return delta

    x = np.array(x0, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise ValueError("`x0` has non-finite entries")
    for _ in range(transient):
        x = np.asarray(map_fn(x), dtype=np.float64)
    if direction is None:
        rng = np.random.default_rng(0) if rng is None else rng
        direction = rng.standard_normal(x.shape)
    v = project(np.asarray(direction, dtype=np.float64).reshape(x.shape), x)
    size = float(np.linalg.norm(v))
    if not size > 0.0:
        raise ValueError("`direction` has no component left after `project`")
    xp = x + v * (eps / size)
    d0 = float(np.linalg.norm(project(xp - x, x)))

    n_renorm = n_steps // renorm_every
    logs = np.empty(n_renorm)
    message = ""
    done = n_renorm
    for k in range(n_renorm):
        for _ in range(renorm_every):
            x = np.asarray(map_fn(x), dtype=np.float64)
            xp = np.asarray(map_fn(xp), dtype=np.float64)
        delta = project(xp - x, x)
        d = float(np.linalg.norm(delta))
        if not math.isfinite(d) or not np.all(np.isfinite(x)):
            raise FloatingPointError(f"non-finite state or separation at renormalisation {k}")
        if d == 0.0:
            logs[k] = -math.inf
            done = k + 1
            message = f"trajectories merged at renormalisation {k}: increase `eps`"
            break
        logs[k] = math.log(d / d0)
        xp = x + delta * (eps / d)
        d0 = float(np.linalg.norm(project(xp - x, x)))
    logs = logs[:done]
    steps_done = np.arange(1, done + 1) * renorm_every
    running = np.cumsum(logs) / steps_done
    exponent = float(running[-1])
    stderr = math.nan
    if message == "" and n_blocks >= 2 and done >= n_blocks:
        blocks = np.array([b.mean() for b in np.array_split(logs, n_blocks)]) / renorm_every
        stderr = float(blocks.std(ddof=1) / math.sqrt(n_blocks))
    return LyapunovResult(
        exponent=exponent,
        stderr=stderr,
        running=running,
        log_growth=logs,
        n_steps=int(steps_done[-1]),
        eps=eps,
        renorm_every=renorm_every,
        transient=transient,
        n_blocks=n_blocks,
        message=message,
    )


def filament_lyapunov(
    scene: Scene,
    positions0: NDArray[np.float64],
    *,
    n_steps: int,
    eps: float,
    renorm_every: int = 1,
    transient: int = 0,
    n_blocks: int = 10,
    rng: np.random.Generator | None = None,
) -> LyapunovResult:
    """Largest Lyapunov exponent (per period) of the filament's shape dynamics.

    The map is :func:`filsim.strobe.period_map` on flattened positions
    ``(N*dim,)``; ``eps`` is the Euclidean norm of the position perturbation
    over all beads [length]. Perturbations are measured and renormalised in
    positions with the rigid-body part removed
    (:func:`filsim.strobe.remove_rigid_motion`), not in raw positions:
    translations are an exact symmetry of the map (multiplier 1) and
    rotations are neutral to leading order, so a raw-position estimate would
    converge to about 0 in every regular phase (or show the slow linear drift
    of a rotating filament) instead of the shape's contraction, and could
    never be negative. Working in positions rather than rebuilding shapes
    from perturbed curvature keeps bond-length modes (fast, decaying) and
    works in 3-D. ``eps`` must be far above the integrator's error over
    ``renorm_every`` periods (about ``atol`` per bead) and far below the
    filament's length. ``transient`` periods are run before measuring.
    """
    n_beads, dim = scene.filament.n_beads, scene.filament.dim

    def project(delta, ref):
        return remove_rigid_motion(delta.reshape(n_beads, dim), ref.reshape(n_beads, dim)).ravel()

    return lyapunov_exponent(
        flat_period_map(scene),
        np.asarray(positions0, dtype=np.float64).ravel(),
        n_steps=n_steps,
        eps=eps,
        renorm_every=renorm_every,
        transient=transient,
        n_blocks=n_blocks,
        project=project,
        rng=rng,
    )


# --------------------------------------------------------------------------
# phase classification
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PhaseResult:
    """Outcome of :func:`classify` (one run, one point of the phase diagram).

    label: one of :data:`PHASES`. period: the shape's period (1 for
    straight and buckled, the settled period for complex_transient, 0 for
    complex). residual: its relative residual (:func:`detect_period`; the
    smallest one tested for complex). transient: samples dropped.
    settle_index: strobe index from which ``period`` holds (``transient``
    unless complex_transient; -1 for complex). max_curvature: max |kappa|
    after the transient [1/length]; max_curvature_L: the same times L.
    theta_period, theta_residual: period of Theta_n over the same samples
    (it may differ from the shape's; paper, footnote in III.B).
    self_crossing: whether any strobe state crosses itself (then the run is
    not valid); first_crossing: the first such strobe index, or -1.
    lyapunov, lyapunov_stderr: as given to :func:`classify` (nan if not).
    residuals: (max_period,) shape residual per lag over the window tested.
    n_samples: strobe samples in the run. The remaining fields are the
    parameters used.
    """

    label: str
    period: int
    residual: float
    transient: int
    settle_index: int
    max_curvature: float
    max_curvature_L: float
    theta_period: int
    theta_residual: float
    self_crossing: bool
    first_crossing: int
    lyapunov: float
    lyapunov_stderr: float
    residuals: np.ndarray
    n_samples: int
    tol: float
    max_period: int
    straight_tol: float
    min_repeats: int
    min_aperiodic: int
    length: float

    @property
    def valid(self) -> bool:
        """False when the filament crossed itself (unphysical with local drag)."""
        return not self.self_crossing


def _run_length(run: xr.Dataset) -> tuple[float, float]:
    """Contour length L and rest bond length a of a run Dataset."""
    try:
        length = float(run.attrs["filament.length"])
    except KeyError:
        raise ValueError("`run` lacks the attribute 'filament.length'") from None
    if "derived.rest_length" in run.attrs:
        rest = float(run.attrs["derived.rest_length"])
    elif "curvature" in run:
        rest = length / (run["curvature"].shape[-1] + 1)
    else:
        rest = length / (run["position"].shape[-2] - 1)
    return length, rest


def _crossings(run: xr.Dataset) -> np.ndarray:
    if "self_crossing" in run:
        return np.asarray(run["self_crossing"].values).astype(bool).reshape(-1)
    if "position" in run:
        return np.atleast_1d(shape.self_crossing(np.asarray(run["position"].values)))
    raise ValueError("`run` has neither 'self_crossing' nor 'position' to check self-crossing")


def classify(
    run: xr.Dataset,
    *,
    transient: int,
    tol: float,
    max_period: int,
    straight_tol: float,
    lyapunov: LyapunovResult | float | None = None,
    min_repeats: int = 2,
    min_aperiodic: int | None = None,
) -> PhaseResult:
    """The paper's dynamical phase of a run.

    Parameters
    ----------
    run
        A Dataset as written by :func:`filsim.io.run_to_dataset`: variables
        ``curvature(strobe, joint)`` (or ``position``), ``theta(strobe)``
        and ``self_crossing(strobe)`` (else computed from ``position``),
        attribute ``filament.length`` (and ``derived.rest_length``).
    transient
        Strobe samples dropped before judging (sample 0 is the initial shape).
    tol
        Relative tolerance of :func:`detect_period` for the shape. Shape
        distances are :func:`filsim.shape.shape_distance` and are relative to
        ``max(max_n ||kappa_n||, straight_tol / sqrt(L))``: the largest
        shape norm after the transient, floored by the norm of a uniform
        curvature ``straight_tol / L`` (so that round-off on a nearly
        straight filament is not measured against itself). Theta uses the
        same ``tol`` relative to pi.
    max_period
        Longest period looked for.
    straight_tol
        ``straight`` if ``max_j |kappa_j| * L < straight_tol`` at every
        sample after the transient.
    lyapunov
        An estimate to store with the result (a :class:`LyapunovResult` or a
        number); it does not change the label.
    min_repeats
        See :func:`detect_period`.
    min_aperiodic
        Aperiodic samples after the transient needed to call a run that
        later settles ``complex_transient``; default ``max_period`` (a
        shorter aperiodic stretch is a long transient, and the run is
        labelled by what it settles into, with ``settle_index`` recording
        where).

    Returns
    -------
    PhaseResult

    Notes
    -----
    After the transient: straight if under ``straight_tol`` throughout;
    otherwise :func:`detect_period` on the curvature profiles gives buckled
    (period 1) or periodic (period ``p > 1``). Failing that, the earliest
    index ``s`` from which the rest of the run has a period is sought; if
    the samples before it number at least ``min_aperiodic``, the run is
    ``complex_transient`` with ``settle_index = s``, and ``complex`` if no
    such ``s`` exists.
    """
    transient = _as_count("transient", transient, 0)
    tol = _as_tolerance("tol", tol)
    max_period = _as_count("max_period", max_period, 1)
    straight_tol = _as_tolerance("straight_tol", straight_tol)
    min_repeats = _as_count("min_repeats", min_repeats, 1)
    min_aperiodic = max_period if min_aperiodic is None else min_aperiodic
    min_aperiodic = _as_count("min_aperiodic", min_aperiodic, 0)

    length, rest = _run_length(run)
    kappa = curvature_sequence(run)
    theta = theta_sequence(run)
    n_samples = kappa.shape[0]
    if n_samples - transient < min_repeats + 1:
        raise ValueError(
            f"`transient` = {transient} leaves {n_samples - transient} of {n_samples} samples; "
            f"at least {min_repeats + 1} are needed to judge a period"
        )
    crossing = _crossings(run)
    first_crossing = int(np.argmax(crossing)) if crossing.any() else -1

    def metric(a, b):
        return np.atleast_1d(shape.shape_distance(a, b, rest))

    post = kappa[transient:]
    per_sample = np.abs(post).max(axis=1) * length
    max_curvature_L = float(per_sample.max())
    scale = max(_sequence_scale(post, metric), straight_tol / math.sqrt(length))
    found = detect_period(
        post, tol=tol, max_period=max_period, metric=metric, scale=scale, min_repeats=min_repeats
    )
    settle = transient
    period, residual, residuals = found.period, found.residual, found.residuals
    if np.all(per_sample < straight_tol):
        label, period = "straight", 1
    elif found.found:
        label = "buckled" if period == 1 else "periodic"
    else:
        start = _settle_start(
            post,
            tol=tol,
            scale=scale,
            max_period=max_period,
            metric=metric,
            min_repeats=min_repeats,
        )
        if start is None:
            label, settle = "complex", -1
        else:
            tail = detect_period(
                post[start:],
                tol=tol,
                max_period=max_period,
                metric=metric,
                scale=scale,
                min_repeats=min_repeats,
            )
            period, residual, residuals = tail.period, tail.residual, tail.residuals
            settle = transient + start
            if start >= min_aperiodic:
                label = "complex_transient"
            else:
                label = "buckled" if period == 1 else "periodic"
    theta_found = detect_period(
        theta[max(settle, transient) :],
        tol=tol,
        max_period=max_period,
        scale=math.pi,
        min_repeats=min_repeats,
    )
    if isinstance(lyapunov, LyapunovResult):
        lyap, lyap_err = lyapunov.exponent, lyapunov.stderr
    elif lyapunov is None:
        lyap, lyap_err = math.nan, math.nan
    else:
        lyap, lyap_err = float(lyapunov), math.nan
    return PhaseResult(
        label=label,
        period=int(period),
        residual=float(residual),
        transient=transient,
        settle_index=int(settle),
        max_curvature=max_curvature_L / length,
        max_curvature_L=max_curvature_L,
        theta_period=theta_found.period,
        theta_residual=theta_found.residual,
        self_crossing=bool(crossing.any()),
        first_crossing=first_crossing,
        lyapunov=lyap,
        lyapunov_stderr=lyap_err,
        residuals=residuals,
        n_samples=n_samples,
        tol=tol,
        max_period=max_period,
        straight_tol=straight_tol,
        min_repeats=min_repeats,
        min_aperiodic=min_aperiodic,
        length=length,
    )


def _attr(value):
    """A value NetCDF can store as an attribute."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, list | tuple):
        return ",".join(str(v) for v in value)
    return value


def phase_dataset(result: PhaseResult, point_attrs: dict | None = None) -> xr.Dataset:
    """Dataset of one classification, ready for :func:`filsim.io.write_dataset`.

    Scalars ``phase`` (text), ``phase_code`` (index into :data:`PHASES`,
    CF flag variable), ``period``, ``residual``, ``transient``,
    ``settle_index``, ``max_curvature``, ``max_curvature_L``,
    ``theta_period``, ``theta_residual``, ``self_crossing``, ``valid``,
    ``first_crossing``, ``lyapunov_exponent``, ``lyapunov_stderr``, and
    ``shape_residual(lag)``. Attributes: ``point_attrs`` (e.g. the run's
    ``filament.mubar`` and ``flow.sigma``), the classification parameters as
    ``phases.*``, and :func:`filsim.io.provenance`.
    """
    lags = np.arange(1, result.max_period + 1)
    spec = {
        # name: (value, long_name, units)
        "phase": (result.label, "dynamical phase of the shape", ""),
        "phase_code": (np.int8(PHASES.index(result.label)), "dynamical phase (code)", ""),
        "period": (np.int32(result.period), "period of the shape in periods T, 0 if none", "1"),
        "residual": (result.residual, "relative residual of the period", "1"),
        "transient": (np.int32(result.transient), "strobe samples dropped as transient", "1"),
        "settle_index": (
            np.int32(result.settle_index),
            "strobe index from which the period holds, -1 if never",
            "1",
        ),
        "max_curvature": (result.max_curvature, "max |kappa| after the transient", "1/length"),
        "max_curvature_L": (result.max_curvature_L, "max |kappa| L after the transient", "1"),
        "theta_period": (np.int32(result.theta_period), "period of Theta_n, 0 if none", "1"),
        "theta_residual": (result.theta_residual, "relative residual of the Theta period", "1"),
        "self_crossing": (np.int8(result.self_crossing), "1 if the filament crossed itself", "1"),
        "valid": (np.int8(result.valid), "1 unless the filament crossed itself", "1"),
        "first_crossing": (
            np.int32(result.first_crossing),
            "first strobe index with self-crossing, -1 if none",
            "1",
        ),
        "lyapunov_exponent": (result.lyapunov, "largest Lyapunov exponent per period", "1/period"),
        "lyapunov_stderr": (result.lyapunov_stderr, "uncertainty of the exponent", "1/period"),
    }
    data_vars = {}
    for name, (value, long_name, units) in spec.items():
        attrs = {"long_name": long_name}
        if units:
            attrs["units"] = units
        data_vars[name] = xr.Variable((), value, attrs)
    data_vars["phase_code"].attrs.update(
        flag_values=np.arange(len(PHASES), dtype=np.int8), flag_meanings=" ".join(PHASES)
    )
    data_vars["shape_residual"] = xr.Variable(
        ("lag",),
        np.asarray(result.residuals, dtype=np.float64),
        {"long_name": "relative shape residual per lag (nan: untested)", "units": "1"},
    )
    ds = xr.Dataset(data_vars, coords={"lag": ("lag", lags, {"long_name": "lag in periods T"})})
    attrs = {"title": "filsim phase classification", "Conventions": "CF-1.10"}
    attrs.update({str(k): _attr(v) for k, v in (point_attrs or {}).items()})
    attrs.update(
        {
            "phases.tol": result.tol,
            "phases.max_period": result.max_period,
            "phases.straight_tol": result.straight_tol,
            "phases.transient": result.transient,
            "phases.min_repeats": result.min_repeats,
            "phases.min_aperiodic": result.min_aperiodic,
            "phases.n_samples": result.n_samples,
            "phases.shape_distance": "shape.shape_distance of curvature profiles",
        }
    )
    attrs.update(provenance())
    ds.attrs.update(attrs)
    return ds
