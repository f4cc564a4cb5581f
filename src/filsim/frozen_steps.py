"""The NDF's phase map with its steps frozen: a smooth map with an exact derivative.

The adaptive NDF map (:func:`filsim.strobe.phase_map` with ``ndf``) moves by its
step-control decisions: a perturbation of 1e-5 already changes how many steps
land on the period end or when the order changes, so the map jumps at about
the tolerance and Newton on it stalls there (``tests/test_ndf_tangent.py``).
Recording the steps and orders of one evaluation (a *schedule*) and replaying
them at nearby states (:func:`filsim.integrate.ndf_replay.replay`, each corrector
solved to round-off) gives a fixed sequence of NDF steps: a discrete map that
is smooth in the state, whose tangent (the NDF's variational step with the same
matrix shift) is its exact derivative, and whose accuracy is the recorded
call's, since every step it takes was accepted by the error test there.

:class:`ScheduleBook` keeps one schedule per *anchor*: the first state at which a
segment (phase ``start`` mod m, ``n`` phase steps) was evaluated. A later
evaluation of the same segment within ``radius`` of an anchor replays that
anchor's schedule; one farther away is evaluated adaptively and becomes an anchor
itself. Near convergence of a Newton iteration every trial point is near one
anchor, so the iteration sees one smooth map and converges to round-off, where
the adaptive map stalls at the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .integrate import bdf, resolve_method
from .integrate._common import C_STEPS, N_COUNTERS, STATUS_OK
from .integrate.ndf_replay import replay
from .model.jacobian import W_LOCAL
from .scene import Scene
from .simulate import _check_initial_state
from .strobe import phase_arguments, phase_step_failure, phase_times

__all__ = ["ScheduleBook", "record_phase_map", "replay_phase_map"]

# schedule rows allocated per call at first (grown when a call takes more steps)
FIRST_CAPACITY = 4096


def _check(scene: Scene, positions, n_steps, steps_per_period, start):
    positions, n, m, k0 = phase_arguments(scene, positions, n_steps, steps_per_period, start)
    if resolve_method(scene.integrator.method, scene.fluid.drag) != "ndf":
        raise ValueError(
            f"frozen steps need the NDF (`ndf`, or `auto` with local drag), the scene has "
            f"{scene.integrator.method!r}"
        )
    if not np.all(np.isfinite(positions)):
        raise ValueError("`positions` contains non-finite values")
    return positions, n, m, k0


def record_phase_map(
    scene: Scene,
    positions: NDArray[np.float64],
    n_steps: int,
    steps_per_period: int = 1,
    start: int = 0,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """:func:`filsim.strobe.phase_map` with the NDF (bitwise), and the schedule of each call.

    Returns the positions after ``n_steps`` phase steps and, per phase step,
    an array ``(steps, 2)`` of its accepted steps' sizes [time] and orders.
    """
    positions, n, m, k0 = _check(scene, positions, n_steps, steps_per_period, start)
    if n == 0:
        return positions.copy(), []
    fparams, iparams = scene.packed()
    _check_initial_state(positions, fparams, iparams)
    integ = scene.integrator
    times = phase_times(scene.derived().period, n, m, k0)
    y = positions.ravel().copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    vecs, vdiffs = bdf.no_tangents(y.size)
    h = integ.first_step
    history = None
    schedules = []
    capacity = FIRST_CAPACITY
    for k in range(1, n + 1):
        if history is None or (k0 + k - 1) % m == 0:
            history = bdf.new_history(y.size)
        while True:
            # a call that takes more steps than the schedule holds is taken again from
            # copies, with room for them (the same call: same state, same history)
            y_try, history_try = y.copy(), history.copy()
            schedule = bdf.new_schedule(capacity)
            before = int(counters[C_STEPS])
            status, h_out, t_reached = bdf.advance(
                y_try, times[k - 1], times[k], h, integ.rtol, integ.atol, fparams, iparams,
                integ.max_steps, counters, W_LOCAL, history_try, 0, vecs, vdiffs, schedule,
            )  # fmt: skip
            taken = int(counters[C_STEPS]) - before
            if status != STATUS_OK or taken <= capacity:
                break
            capacity = 2 * taken
        if status != STATUS_OK:
            raise phase_step_failure(status, t_reached, k, n)
        y, history, h = y_try, history_try, h_out
        schedules.append(schedule[:taken].copy())
    return y.reshape(positions.shape), schedules


def replay_phase_map(
    scene: Scene,
    positions: NDArray[np.float64],
    schedules: list[np.ndarray],
    steps_per_period: int = 1,
    start: int = 0,
    tangents: NDArray[np.float64] | None = None,
):
    """The map of ``len(schedules)`` phase steps with the steps and orders of ``schedules``.

    ``positions`` (N, dim) [length]; ``tangents`` None, (N, dim) or (k, N, dim).
    Returns the positions after the phase steps, and with ``tangents`` also the
    map's derivative along them (same shape). Raises
    :class:`filsim.simulate.SimulationError` when a replayed step's Newton
    iteration fails (the state is too far from the one the schedule came from).
    """
    n = len(schedules)
    positions, n, m, k0 = _check(scene, positions, n, steps_per_period, start)
    y = positions.ravel().copy()
    if tangents is None:
        vecs, vdiffs = bdf.no_tangents(y.size)
        single = False
    else:
        tangents = np.asarray(tangents, dtype=np.float64)
        single = tangents.ndim == 2
        block = tangents[None] if single else tangents
        if block.shape[1:] != positions.shape:
            raise ValueError(f"`tangents` has shape {tangents.shape}, expected (k, N, dim)")
        vecs = np.ascontiguousarray(block.reshape(block.shape[0], -1)).copy()
        vdiffs = bdf.tangent_differences(vecs.shape[0], y.size)
    if n > 0:
        fparams, iparams = scene.packed()
        _check_initial_state(positions, fparams, iparams)
        integ = scene.integrator
        times = phase_times(scene.derived().period, n, m, k0)
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        history = None
        for k in range(1, n + 1):
            if history is None or (k0 + k - 1) % m == 0:
                history = bdf.new_history(y.size)
            schedule = np.ascontiguousarray(schedules[k - 1], dtype=np.float64)
            status, t_reached = replay(
                y, times[k - 1], times[k], integ.rtol, integ.atol, fparams, iparams, counters,
                history, schedule, schedule.shape[0], vecs, vdiffs,
            )  # fmt: skip
            if status != STATUS_OK:
                raise phase_step_failure(status, t_reached, k, n)
    out = y.reshape(positions.shape)
    if tangents is None:
        return out
    out_v = vecs.reshape((vecs.shape[0], *positions.shape))
    return out, (out_v[0] if single else out_v)


@dataclass(eq=False)
class ScheduleBook:
    """Schedules of the segments a map evaluated, by anchor (module docstring).

    radius: a state within ``radius * max(1, |anchor|)`` of an anchor (2-norm)
    replays the anchor's schedule. n_recorded, n_replayed: evaluations of each kind.
    """

    radius: float = 1e-3
    anchors: dict = field(default_factory=dict)
    n_recorded: int = 0
    n_replayed: int = 0

    def find(self, key, state: np.ndarray):
        """The schedules of the nearest anchor of ``key`` within the radius, or None."""
        best, best_dist = None, np.inf
        for anchor, schedules in self.anchors.get(key, ()):
            dist = float(np.linalg.norm(state - anchor))
            if dist <= self.radius * max(1.0, float(np.linalg.norm(anchor))) and dist < best_dist:
                best, best_dist = schedules, dist
        return best

    def add(self, key, state: np.ndarray, schedules: list[np.ndarray]) -> None:
        self.anchors.setdefault(key, []).append((np.array(state, copy=True), schedules))

    def clear(self) -> None:
        """Forget every anchor (the next evaluations record afresh)."""
        self.anchors.clear()
