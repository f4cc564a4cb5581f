"""The stroboscopic (period) map and the sequences it produces.

The flow ``U0 = S sin(omega t) y x_hat`` is T-periodic, so the state at
``t = nT`` determines the state at ``(n+1)T`` through one map ``F``:
integrate exactly one period from ``t = 0`` (docs/model.md, "Maps and
orbits"). :func:`period_map` is ``F^n`` as a pure function of the bead
positions: every call starts at ``t = 0`` with the scene's own first step,
so two calls on the same input give bitwise identical output and nothing
carries over between calls.

The shape (curvature) is what the paper studies; rigid translations are an
exact symmetry of ``F`` with local drag (a shift ``c`` gives ``F(x + c) =
F(x) + c``, because ``int_0^T S sin(omega t) dt = 0``), and rigid rotations
are neutral to leading order (a rigid rod's Jeffery orbit comes back after
a period of zero net strain). :func:`remove_rigid_motion` projects such
motions out of a perturbation, which is what a Lyapunov exponent of the
shape needs (:func:`filsim.dynamics.lyapunov.filament_lyapunov`).

:func:`tangent_period_map` gives ``F^n`` together with its derivative along
a block of vectors, by the tangent equations of the Rosenbrock methods
(:mod:`filsim.integrate.tangent`), integrated by the same step loop as
``period_map``'s, so its ``F^n`` is ``period_map``'s bit for bit.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from . import shape
from .integrate import bdf, get_method
from .integrate._common import N_COUNTERS, STATUS_MESSAGES, STATUS_OK
from .integrate.rosenbrock import TABLEAUS, advance_with_tangents
from .integrate.rosenbrock import TANGENT_METHODS as ROSENBROCK_TANGENT_METHODS
from .io import scene_from_dataset
from .model.jacobian import W_LOCAL
from .scene import Scene
from .simulate import RunResult, SimulationError, _check_initial_state, simulate

__all__ = [
    "curvature_sequence",
    "extended_positions",
    "flat_period_map",
    "period_map",
    "phase_map",
    "remove_rigid_motion",
    "strobe_scene",
    "tangent_period_map",
    "theta_sequence",
    "with_tangent_method",
]


@lru_cache(maxsize=64)
def strobe_scene(scene: Scene, n_periods: int) -> Scene:
    """``scene`` set to run ``n_periods`` periods, period ends only, no observables.

    Cached: a scene is frozen, so this is a memo of a pure function, not state.
    """
    return scene.replace(
        {
            "record.periods": n_periods,
            "record.samples_per_period": 0,
            "record.observables": [],
        }
    )


def period_map(scene: Scene, positions: NDArray[np.float64], n_periods: int = 1) -> np.ndarray:
    """Apply the stroboscopic map ``n_periods`` times: positions at ``t = n_periods T``.

    Parameters
    ----------
    scene
        What to integrate (filament, fluid, flow, integrator and tolerances);
        its ``record`` and ``initial`` sections are ignored.
    positions
        Bead positions ``(N, dim)`` at ``t = 0`` [length]; not modified.
    n_periods
        Number of periods ``n >= 0`` (``0`` returns a copy).

    Returns
    -------
    ndarray
        Bead positions ``(N, dim)`` at ``t = n T`` [length], a new array.

    Notes
    -----
    The integration always starts at ``t = 0`` with the scene's
    ``integrator.first_step``, so the result depends on ``positions`` only.
    ``period_map(x, 2)`` integrates ``[0, T]`` then ``[T, 2T]`` with the step
    size carried across ``T``; ``period_map(period_map(x, 1), 1)`` restarts
    the step control at ``t = 0``. Both are valid solutions of the same
    problem and agree to the integrator's global error, not bitwise.
    Raises :class:`filsim.simulate.SimulationError` if the integrator fails.
    """
    try:
        n = operator.index(n_periods)
    except TypeError:
        raise ValueError(f"`n_periods` must be an integer, got {n_periods!r}") from None
    if n < 0:
        raise ValueError(f"`n_periods` must be >= 0, got {n}")
    positions = np.asarray(positions, dtype=np.float64)
    if n == 0:
        return positions.copy()
    result = simulate(strobe_scene(scene, n), positions)
    return result.strobe_positions[-1].copy()


def extended_positions(run, periods: int, progress: bool = True):
    """A run's period-end positions (M+1, N, dim), with ``periods`` more appended.

    The extra period ends are integrated from the run's last state with the
    run's own scene, recording period ends only (:func:`strobe_scene`).
    """
    positions = np.asarray(run["position"].values)
    if periods <= 0:
        return positions
    more = simulate(
        strobe_scene(scene_from_dataset(run), periods), positions[-1], progress=progress
    )
    return np.concatenate([positions, more.strobe_positions[1:]])


def phase_map(
    scene: Scene,
    positions: NDArray[np.float64],
    n_steps: int,
    steps_per_period: int = 1,
    start: int = 0,
) -> np.ndarray:
    """The flow map over ``n_steps`` phase steps of ``T / steps_per_period``.

    Integrates from ``t0 = start T / m`` to ``(start + n_steps) T / m`` (``m =
    steps_per_period``), landing on every ``T / m``, with the scene's own first
    step at ``t0``: a pure function of ``positions`` and ``start mod m`` (the
    flow is T-periodic). ``phase_map(scene, x, n, 1)`` is
    ``period_map(scene, x, n)`` bit for bit.

    This is what multiple shooting inside a period needs
    (:class:`filsim.cycles.ShapeMap`): at large mubar one period amplifies
    perturbations by 1e5..1e9 (the compression half), so the integrator's
    error at ``T`` is amplified alike, while over ``T / m`` the amplification
    is roughly its ``m``-th root. Raises
    :class:`filsim.simulate.SimulationError` if the integrator fails.
    """
    positions, n, m, k0 = phase_arguments(scene, positions, n_steps, steps_per_period, start)
    if n == 0:
        return positions.copy()
    if not np.all(np.isfinite(positions)):
        raise ValueError("`positions` contains non-finite values")
    fparams, iparams = scene.packed()
    _check_initial_state(positions, fparams, iparams)
    method = get_method(scene.integrator.method)
    integ = scene.integrator
    times = phase_times(scene.derived().period, n, m, k0)
    y = positions.ravel().copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    h = integ.first_step
    # a multistep method's history goes on across the landing points within a period
    # and restarts at period ends, as in simulate
    extra = ()
    for k in range(1, n + 1):
        if method.new_history and (k0 + k - 1) % m == 0:
            extra = (method.new_history(y.size),)
        elif method.new_history and not extra:
            extra = (method.new_history(y.size),)
        status, h, t_reached = method.advance(
            y, times[k - 1], times[k], h, integ.rtol, integ.atol, fparams, iparams,
            integ.max_steps, counters, *extra,
        )  # fmt: skip
        if status != STATUS_OK:
            raise phase_step_failure(status, t_reached, k, n, f" with step size {h:.3g}")
    return y.reshape(positions.shape)


def phase_arguments(scene: Scene, positions, n_steps, steps_per_period, start):
    """``(positions, n, m, k0)`` of a phase map's arguments, checked: integer counts with
    ``n >= 0`` and ``m >= 1``, positions ``(N, dim)`` as float64 (``ValueError`` if not)."""
    n = operator.index(n_steps)
    m = operator.index(steps_per_period)
    k0 = operator.index(start)
    if n < 0 or m < 1:
        raise ValueError(f"need n_steps >= 0 and steps_per_period >= 1, got {n}, {m}")
    positions = np.asarray(positions, dtype=np.float64)
    fil = scene.filament
    if positions.shape != (fil.n_beads, fil.dim):
        raise ValueError(
            f"`positions` has shape {positions.shape}, expected ({fil.n_beads}, {fil.dim})"
        )
    return positions, n, m, k0


def phase_step_failure(status, t_reached, k, n, detail="") -> SimulationError:
    """The error of phase step ``k`` of ``n`` whose integration ended with ``status``."""
    return SimulationError(
        f"{STATUS_MESSAGES[int(status)]} at t = {t_reached:.9g} (phase step {k} of {n}){detail}",
        None,
    )


def phase_times(period: float, n_steps: int, steps_per_period: int, start: int) -> np.ndarray:
    """``t_k = (k0 + k) T / m`` for ``k = 0..n``, with ``k0 = start mod m`` [time].

    The same floats as the grid of :func:`filsim.simulate.simulate` with
    ``samples_per_period = m``, so ``m = 1`` reproduces ``period_map``.
    """
    k0 = start % steps_per_period
    return (k0 + np.arange(n_steps + 1)) * (period / steps_per_period)


def flat_period_map(scene: Scene) -> Callable[[np.ndarray], np.ndarray]:
    """The one-period map on flattened positions ``(N*dim,) -> (N*dim,)``.

    A closure over ``scene`` only (no state), for generic map tools such as
    :func:`filsim.phases.lyapunov_exponent`.
    """
    n_beads, dim = scene.filament.n_beads, scene.filament.dim

    def step(x: np.ndarray) -> np.ndarray:
        return period_map(scene, np.reshape(x, (n_beads, dim))).ravel()

    return step


def remove_rigid_motion(delta: NDArray[np.float64], reference: NDArray[np.float64]) -> np.ndarray:
    """Project the rigid-body part out of a small displacement of ``reference``.

    Parameters
    ----------
    delta
        Displacement ``(N, dim)`` of the beads [length].
    reference
        Positions ``(N, dim)`` it displaces [length].

    Returns
    -------
    ndarray
        ``delta`` minus its least-squares (Euclidean) projection on the
        rigid motions of ``reference``: a uniform translation and an
        infinitesimal rotation about the centroid (``omega x r_i``). The
        result is orthogonal to all of them; to first order in ``delta`` its
        norm is the distance of ``reference + delta`` from the set of rigidly
        moved copies of ``reference``. Rotations the shape does not have (about
        the axis of a straight 3-D filament) are handled by a least-squares
        solve.
    """
    delta = np.asarray(delta, dtype=np.float64)
    reference = np.asarray(reference, dtype=np.float64)
    if delta.shape != reference.shape or delta.ndim != 2 or delta.shape[1] not in (2, 3):
        raise ValueError(
            f"`delta` {delta.shape} and `reference` {reference.shape} must both be (N, 2 or 3)"
        )
    out = delta - delta.mean(axis=0)
    r = reference - reference.mean(axis=0)
    if reference.shape[1] == 2:
        modes = np.stack([-r[:, 1], r[:, 0]], axis=1)[None]  # z x r, (1, N, 2)
    else:
        unit = np.eye(3)
        modes = np.stack([np.cross(unit[k], r) for k in range(3)])  # (3, N, 3)
    basis = modes.reshape(modes.shape[0], -1).T  # (N*dim, n_rot)
    coef, *_ = np.linalg.lstsq(basis, out.ravel(), rcond=None)
    return out - (basis @ coef).reshape(out.shape)


def _positions_of(run) -> np.ndarray:
    if isinstance(run, RunResult):
        return np.asarray(run.strobe_positions)
    if "position" in run:
        return np.asarray(run["position"].values)
    raise ValueError("`run` has no strobe positions: pass a RunResult or a filsim run Dataset")


def theta_sequence(run) -> np.ndarray:
    """Theta_n (radians) at the period ends, shape ``(P+1,)``.

    ``run`` is a :class:`filsim.simulate.RunResult` or a Dataset from
    :func:`filsim.io.run_to_dataset`; its ``theta`` variable is used when
    present, otherwise Theta is computed from the strobe positions.
    """
    if not isinstance(run, RunResult) and "theta" in run:
        return np.asarray(run["theta"].values, dtype=np.float64)
    return np.atleast_1d(shape.theta(_positions_of(run)))


def curvature_sequence(run) -> np.ndarray:
    """Curvature kappa_n (1/length) at the period ends, shape ``(P+1, N-2)``.

    Like :func:`theta_sequence`: the ``curvature`` variable of a run Dataset
    when present, otherwise computed from the strobe positions with the rest
    bond length ``a = L/(N-1)`` of the run's scene.
    """
    if isinstance(run, RunResult):
        rest = run.scene.derived().rest_length
    else:
        if "curvature" in run:
            return np.asarray(run["curvature"].values, dtype=np.float64)
        rest = float(run.attrs["derived.rest_length"])
    return shape.curvature(_positions_of(run), rest)


# --------------------------------------------------------------------------
# the period map's derivative (tangent equations)
# --------------------------------------------------------------------------


# methods whose period map has exact tangents: the Rosenbrock tableaus and the NDF
TANGENT_METHODS = (*ROSENBROCK_TANGENT_METHODS, "ndf")


def with_tangent_method(scene):
    """``scene``, or the same scene integrated with rodas4 when its method is not a
    Rosenbrock method with tangents.

    The orbit search needs a map that is smooth to well below its Newton tolerance.
    The NDF has exact tangents too (:data:`TANGENT_METHODS`), but its map moves by its
    step-control decisions (the number of steps to the period end, order changes) at
    about the tolerance: on the straight fixed point at rtol 1e-10 (N = 16) Newton on
    the NDF's map stalls at a residual of 4.5e-9, where on rodas4's it converges to 4e-12
    in one iteration (``tests/test_ndf_tangent.py``). So the period map of a run made
    with another method (ndf, auto, cvode) is the same map, integrated with rodas4.
    """
    if scene.integrator.method in ROSENBROCK_TANGENT_METHODS:
        return scene
    return scene.replace({"integrator.method": "rodas4"})


class TangentError(RuntimeError):
    """The tangent integration failed (the same failures as :class:`SimulationError`)."""


def tangent_period_map(
    scene: Scene,
    positions: NDArray[np.float64],
    tangents: NDArray[np.float64],
    n_periods: int = 1,
    steps_per_period: int = 1,
    start: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """``F^n`` and its derivative along ``tangents``, by the tangent equations.

    Parameters
    ----------
    scene
        As for :func:`filsim.strobe.period_map`; its integrator must be one
        of :data:`TANGENT_METHODS` (a Rosenbrock method or ``ndf``).
    positions
        Bead positions ``(N, dim)`` at ``t = 0`` [length]; not modified.
    tangents
        Tangent vectors, one ``(N, dim)`` or a block ``(k, N, dim)`` [length];
        not modified.
    n_periods
        Number of periods ``n >= 0``; with ``steps_per_period = m > 1``,
        the number of phase steps of ``T / m``, starting at phase ``start``
        (as :func:`filsim.strobe.phase_map`).

    Returns
    -------
    (ndarray, ndarray)
        Positions at ``t = nT``, shape ``(N, dim)``, bitwise equal to
        ``period_map(scene, positions, n_periods)`` (``phase_map`` with
        ``steps_per_period > 1``); and ``DF^n(positions) tangents`` with the
        shape of ``tangents``.

    Raises :class:`TangentError` if the integration fails and ``ValueError``
    for bad arguments.
    """
    method = scene.integrator.method
    if method not in TANGENT_METHODS:
        raise ValueError(
            f"`scene.integrator.method` = {method!r}: tangent integration needs one of "
            f"{list(TANGENT_METHODS)}"
        )
    n = int(n_periods)
    if n != n_periods or n < 0:
        raise ValueError(f"`n_periods` must be an integer >= 0, got {n_periods!r}")
    fil = scene.filament
    shape_ = (fil.n_beads, fil.dim)
    positions = np.asarray(positions, dtype=np.float64)
    if positions.shape != shape_:
        raise ValueError(f"`positions` has shape {positions.shape}, expected {shape_}")
    tangents = np.asarray(tangents, dtype=np.float64)
    single = tangents.ndim == 2
    block = tangents[None] if single else tangents
    if block.ndim != 3 or block.shape[1:] != shape_:
        raise ValueError(
            f"`tangents` has shape {tangents.shape}, expected {shape_} or (k, *{shape_})"
        )
    if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(block))):
        raise ValueError("`positions` and `tangents` must be finite")
    y = np.ascontiguousarray(positions).ravel().copy()
    vecs = np.ascontiguousarray(block.reshape(block.shape[0], -1)).copy()
    if n > 0:
        fparams, iparams = scene.packed()
        _check_initial_state(positions, fparams, iparams)
        m = int(steps_per_period)
        k0 = int(start)
        times = phase_times(scene.derived().period, n, m, k0)
        integ = scene.integrator
        h = integ.first_step
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        if method == "ndf":
            history = vdiffs = None
        else:
            tab = TABLEAUS[method]
            arrays = (tab.gamma, tab.a, tab.c, tab.m, tab.e, tab.alpha, tab.gamma_sum, tab.new_f)
        for k in range(1, n + 1):
            if method == "ndf":
                # the history (and the tangents' differences) goes on within a period and
                # restarts at period ends, as in phase_map
                if history is None or (k0 + k - 1) % m == 0:
                    history = bdf.new_history(y.size)
                    vdiffs = bdf.tangent_differences(vecs.shape[0], y.size)
                status, h, t_reached = bdf.advance(
                    y, times[k - 1], times[k], h, integ.rtol, integ.atol, fparams, iparams,
                    integ.max_steps, counters, W_LOCAL, history, 0, vecs, vdiffs,
                    bdf.no_schedule(),
                )  # fmt: skip
            else:
                status, h, t_reached = advance_with_tangents(
                    y, vecs, times[k - 1], times[k], h, integ.rtol, integ.atol, fparams,
                    iparams, integ.max_steps, counters, *arrays, W_LOCAL,
                    1.0 / tab.error_order,
                )  # fmt: skip
            if status != STATUS_OK:
                raise TangentError(
                    f"{STATUS_MESSAGES[int(status)]} at t = {t_reached:.9g} in period {k} "
                    f"with step size {h:.3g}"
                )
    out_v = vecs.reshape(block.shape)
    return y.reshape(shape_), (out_v[0] if single else out_v)
