"""The filament's state over the tracer window: is it steady, or a transient?

The paper introduces the tracers "once the filament has reached a
statistically stationary state". Whether it has, and stays there while the
tracers move, is read from the filament's period-end states of the tracer
window, in blocks of ``block_periods`` periods (:func:`window_state`):

* shape: the maximum curvature ``max |kappa| L``, the end-to-end distance
  ``/ L``, the bending energy and Theta at every period end; per block their
  means, and the mean ``|Theta_{n+1} - Theta_n|`` (wrapped to (-pi, pi]);
* chaos: the leading Lyapunov exponent of the period map per block. A
  tangent vector ``v`` is carried along the stored trajectory:
  ``w = DF(X_j) v_j`` by the tangent equations
  (:func:`filsim.strobe.tangent_period_map`, exact for the discrete map,
  no finite-difference ``eps``), its rigid-body part removed
  (:func:`filsim.strobe.remove_rigid_motion`), ``g_j = log |w|`` and
  ``v_{j+1} = w / |w|`` (Benettin's renormalisation every period). Each
  period restarts from the stored ``X_j``, so the trajectory measured is the
  one the tracers saw. The block exponent is the mean of ``g_j`` over the
  block's periods, with the standard error of that mean (successive ``g_j``
  are correlated over a few periods, so it is a rough one).

A block is labelled ``chaotic`` when its exponent is positive by more than
two standard errors, ``regular`` when negative by more than two, else
``marginal``. The window is ``steady chaotic`` (or ``steady regular``,
``steady marginal``) when every block has the label of the first,
``transient`` otherwise (the labels are in the file). The
sub-window statistics of :mod:`filsim.mixing.study` are the other half of
the test: if the state is steady, the MSD slope and tail parameters of the
time blocks agree within their errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import shape
from ..scene import Scene

BLOCK_LABELS = ("regular", "marginal", "chaotic")


@dataclass(frozen=True)
class WindowState:
    """Per period end (S,), per period (S-1,) and per block (B,) indicators (module docstring).

    theta [rad], max_curvature [1] (``max |kappa| L``), end_to_end [1]
    (``/ L``), bending_energy [energy] at the period ends; log_growth [1 per
    period] of the tangent over each period (NaN where not computed);
    block_start, block_stop: period-end index ranges ``[start, stop)``;
    per block the means of those and ``theta_step`` [rad], ``lyapunov`` and
    ``lyapunov_stderr`` [1/period] and a label of :data:`BLOCK_LABELS`.
    verdict: 'steady <label>' or 'transient' (or '' without Lyapunov estimates).
    """

    theta: np.ndarray
    max_curvature: np.ndarray
    end_to_end: np.ndarray
    bending_energy: np.ndarray
    log_growth: np.ndarray
    block_start: np.ndarray
    block_stop: np.ndarray
    block_theta_step: np.ndarray
    block_max_curvature: np.ndarray
    block_end_to_end: np.ndarray
    block_bending_energy: np.ndarray
    block_lyapunov: np.ndarray
    block_lyapunov_stderr: np.ndarray
    block_label: list[str]
    verdict: str


def theta_steps(theta: np.ndarray) -> np.ndarray:
    """``|Theta_{n+1} - Theta_n|`` with the differences wrapped to (-pi, pi]."""
    t = np.asarray(theta, dtype=float)
    return np.abs(np.angle(np.exp(1j * np.diff(t))))


class TangentGrowth:
    """Benettin's renormalised tangent along period-end states, one period at a time.

    ``step(x_j)`` returns ``g_j = log |DF(x_j) v_j|`` with the rigid-body part
    removed and renormalises ``v``; ``direction`` is ``v`` (to resume a run).
    ``v_0`` is a normal random direction from ``seed`` (rigid part removed),
    unless ``direction`` is given.
    """

    def __init__(self, scene: Scene, x0: np.ndarray, seed: int = 0, direction=None):
        from ..strobe import remove_rigid_motion, with_tangent_method

        self.scene = with_tangent_method(scene)
        x0 = np.asarray(x0, dtype=float)
        if direction is None:
            direction = np.random.default_rng(seed).standard_normal(x0.shape)
        v = remove_rigid_motion(np.asarray(direction, dtype=float), x0)
        self.direction = v / np.linalg.norm(v)

    def step(self, x: np.ndarray) -> float:
        from ..strobe import remove_rigid_motion, tangent_period_map

        y, w = tangent_period_map(self.scene, np.asarray(x, dtype=float), self.direction)
        w = remove_rigid_motion(w, y)
        size = float(np.linalg.norm(w))
        if not (math.isfinite(size) and size > 0):
            return float("nan")
        self.direction = w / size
        return math.log(size)


def tangent_log_growth(
    scene: Scene, positions: np.ndarray, seed: int = 0, progress=None
) -> np.ndarray:
    """``g_j = log |DF(X_j) v_j|`` (S-1,) along stored period-end states (S, N, dim).

    Benettin's renormalised tangent (module docstring, :class:`TangentGrowth`).
    """
    x = np.asarray(positions, dtype=float)
    out = np.full(x.shape[0] - 1, np.nan)
    if out.size == 0:
        return out
    tangent = TangentGrowth(scene, x[0], seed)
    for j in range(out.size):
        out[j] = tangent.step(x[j])
        if not np.isfinite(out[j]):
            break
        if progress is not None and (j + 1) % 64 == 0:
            progress(f"window state: tangent {j + 1}/{out.size} periods")
    return out


def _label(lyap: float, stderr: float) -> str:
    if not np.isfinite(lyap):
        return ""
    margin = 2.0 * stderr if np.isfinite(stderr) else 0.0
    if lyap > margin:
        return "chaotic"
    if lyap < -margin:
        return "regular"
    return "marginal"


def window_state(
    scene: Scene,
    positions: np.ndarray,
    block_periods: int,
    *,
    lyapunov: bool = True,
    log_growth: np.ndarray | None = None,
    seed: int = 0,
    progress=None,
) -> WindowState:
    """Indicators of the filament's state over period-end states (S, N, dim), per block.

    Blocks of ``block_periods`` periods from the window's start; a remainder
    shorter than a block is left out of the block values. ``log_growth``
    (S-1,): the tangent's growth per period if already computed
    (:func:`tangent_log_growth`); else it is computed when ``lyapunov``
    (``lyapunov=False``: no exponents, no labels, no verdict).
    """
    x = np.asarray(positions, dtype=float)
    if x.ndim != 3 or x.shape[0] < 1:
        raise ValueError(f"`positions` must be (S, N, dim), got {x.shape}")
    d = scene.derived()
    length = float(scene.filament.length)
    theta = np.atleast_1d(np.asarray(shape.theta(x), dtype=float))
    kappa = np.abs(shape.curvature(x, d.rest_length)) * length
    max_curv = kappa.max(axis=-1) if kappa.shape[-1] else np.zeros(x.shape[0])
    e2e = np.atleast_1d(np.asarray(shape.end_to_end(x), dtype=float)) / length
    from ..observables import observables

    obs = observables(x, scene.replace({"record.observables": ["energy"]}))
    energy = np.asarray(obs["bending_energy"], dtype=float)
    n_periods = x.shape[0] - 1
    growth = np.full(n_periods, np.nan)
    if log_growth is not None:
        growth = np.asarray(log_growth, dtype=float)
        if growth.shape != (n_periods,):
            raise ValueError(f"`log_growth` must have shape ({n_periods},), got {growth.shape}")
    elif lyapunov and n_periods > 0:
        growth = tangent_log_growth(scene, x, seed, progress)

    block = max(1, int(block_periods))
    n_blocks = n_periods // block
    starts = np.arange(n_blocks) * block
    stops = starts + block
    steps = theta_steps(theta)

    def per_block(values, periods=False):
        # period-end values over [start, stop]; per-period values over [start, stop)
        ends = stops if periods else stops + 1
        return np.array([np.mean(values[s:e]) for s, e in zip(starts, ends, strict=True)])

    lyap = per_block(growth, periods=True) if n_blocks else np.empty(0)
    lyap_se = np.array(
        [np.std(growth[s:e], ddof=1) / math.sqrt(e - s) if e - s > 1 else np.nan
         for s, e in zip(starts, stops, strict=True)]
    )  # fmt: skip
    labels = [_label(a, b) for a, b in zip(lyap, lyap_se, strict=True)]
    verdict = ""
    if labels and all(labels):
        steady = all(lab == labels[0] for lab in labels)
        verdict = f"steady {labels[0]}" if steady else "transient"
    return WindowState(
        theta=theta,
        max_curvature=max_curv,
        end_to_end=e2e,
        bending_energy=energy,
        log_growth=growth,
        block_start=starts,
        block_stop=stops,
        block_theta_step=per_block(steps, periods=True) if n_blocks else np.empty(0),
        block_max_curvature=per_block(max_curv) if n_blocks else np.empty(0),
        block_end_to_end=per_block(e2e) if n_blocks else np.empty(0),
        block_bending_energy=per_block(energy) if n_blocks else np.empty(0),
        block_lyapunov=lyap,
        block_lyapunov_stderr=lyap_se,
        block_label=labels,
        verdict=verdict,
    )
