"""Run a scene: integrate period by period and keep the stroboscopic states.

The time loop of each sampling interval runs inside the integrator's numba
kernel; Python only walks from one sample time to the next, so the cost of
orchestration is one call per sample. Observables are computed afterwards
from the stored positions (:func:`observables`), and only those the scene
asks for.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .initial import initial_positions
from .integrate import (
    COUNTER_NAMES,
    N_COUNTERS,
    STATUS_MESSAGES,
    STATUS_OK,
    get_method,
    resolve_method,
)
from .io import read_dataset, run_to_dataset, write_dataset, write_partial
from .model.rhs import rhs
from .scene import NONLOCAL_METHODS, Scene


class SimulationError(RuntimeError):
    """The integration failed; ``result`` holds everything up to the last good state."""

    def __init__(self, message: str, result: RunResult):
        super().__init__(message)
        self.result = result
        self.partial_file: Path | None = None  # set where the partial run was written


@dataclass
class RunResult:
    """Stroboscopic output of a run.

    strobe_times: (P+1,) period-end times [time]. strobe_positions: (P+1, N, dim).
    sample_times, sample_positions: the same at ``samples_per_period`` points
    per period (empty when not asked for). counters: integrator work.
    status: 0 on success (filsim.integrate status codes otherwise).
    """

    scene: Scene
    strobe_times: np.ndarray
    strobe_positions: np.ndarray
    sample_times: np.ndarray
    sample_positions: np.ndarray
    counters: dict[str, int]
    wall_time_s: float
    status: int = STATUS_OK
    message: str = STATUS_MESSAGES[STATUS_OK]
    extra_attrs: dict[str, object] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == STATUS_OK


def _sample_grid(period: float, periods: int, per_period: int) -> np.ndarray:
    """All times at which the state is kept: period ends, plus inner samples."""
    steps = max(per_period, 1)
    k = np.arange(periods * steps + 1)
    return k * (period / steps)


def simulate(
    scene: Scene,
    positions0: np.ndarray | None = None,
    progress: bool = False,
    checkpoint: str | Path | None = None,
    checkpoint_every: int = 50,
) -> RunResult:
    """Integrate ``scene`` for ``scene.record.periods`` periods from ``positions0``.

    ``positions0`` (N, dim) overrides the scene's initial shape. Raises
    :class:`SimulationError` (carrying the partial result) when the
    integrator fails.

    With ``checkpoint``, the states so far, the counters and the step size
    the controller would try next are written there (atomically) every
    ``checkpoint_every`` periods, and a run that finds a checkpoint of the
    same scene and initial state resumes from it. Because the kernels are
    deterministic and the checkpoint holds the exact state, the step size and
    a multistep method's history (:attr:`filsim.integrate.Method.new_history`,
    carried from one sample to the next within a period and started afresh
    at each period end), a resumed run gives bit for bit the result of an
    uninterrupted one. The checkpoint is removed when the run completes.
    """
    fil = scene.filament
    derived = scene.derived()
    fparams, iparams = scene.packed()
    method = get_method(scene.integrator.method)
    if scene.fluid.drag == "rotne_prager" and method.name not in NONLOCAL_METHODS:
        raise ValueError(
            f"integrator.method = {method.name!r}: with fluid.drag = rotne_prager use one of "
            f"{list(NONLOCAL_METHODS)}; the other implicit methods assume the exact "
            "(local-drag) Jacobian"
        )
    resolved = resolve_method(method.name, scene.fluid.drag, method.new_history is not None)
    if positions0 is None:
        positions0 = initial_positions(scene)
    positions0 = np.asarray(positions0, dtype=float)
    if positions0.shape != (fil.n_beads, fil.dim):
        raise ValueError(
            f"positions0 has shape {positions0.shape}, expected ({fil.n_beads}, {fil.dim})"
        )
    if not np.all(np.isfinite(positions0)):
        raise ValueError("positions0 contains non-finite values")
    _check_initial_state(positions0, fparams, iparams)

    periods = scene.record.periods
    per_period = scene.record.samples_per_period
    times = _sample_grid(derived.period, periods, per_period)
    stride = max(per_period, 1)
    kept = np.empty((times.size, fil.n_beads, fil.dim))
    kept[0] = positions0
    y = positions0.ravel().copy()
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    integ = scene.integrator
    h = integ.first_step
    # a multistep method's past values go on from one sample to the next in a period
    history = method.new_history(y.size) if method.new_history else None
    extra = () if history is None else (history,)
    status = STATUS_OK
    n_done = 1
    wall_before = 0.0
    if checkpoint is not None:
        resumed = _read_checkpoint(checkpoint, scene, positions0, times, history)
        if resumed is not None:
            n_done, h, counters, wall_before = resumed[1:]
            kept[:n_done] = resumed[0]
            y = kept[n_done - 1].ravel().copy()
    bar = _progress_bar(progress, periods, derived.period, (n_done - 1) // stride)
    start = time.perf_counter()
    for k in range(n_done, times.size):
        if history is not None and (k - 1) % stride == 0:
            # the history restarts at each period end, so that the period map stays a
            # function of the state there alone (as a later run from it sees it)
            history = method.new_history(y.size)
            extra = (history,)
        status, h, t_reached = method.advance(
            y, times[k - 1], times[k], h, integ.rtol, integ.atol, fparams, iparams,
            integ.max_steps, counters, *extra,
        )  # fmt: skip
        if status != STATUS_OK:
            break
        kept[k] = y.reshape(fil.n_beads, fil.dim)
        n_done = k + 1
        if checkpoint is not None and k % (stride * checkpoint_every) == 0 and k < times.size - 1:
            elapsed = wall_before + time.perf_counter() - start
            _write_checkpoint(
                checkpoint, scene, kept[:n_done], times, counters, h, elapsed, history
            )
        if bar is not None and k % stride == 0:
            elapsed = time.perf_counter() - start
            bar.update(1)
            bar.set_postfix(t=f"{times[k]:.4g}", steps_per_s=f"{counters[0] / elapsed:.3g}")
    wall = wall_before + time.perf_counter() - start
    if bar is not None:
        bar.close()
    if checkpoint is not None and status == STATUS_OK:
        Path(checkpoint).unlink(missing_ok=True)

    n_strobe = (n_done - 1) // stride + 1
    strobe_idx = np.arange(n_strobe) * stride
    result = RunResult(
        scene=scene,
        strobe_times=times[strobe_idx],
        strobe_positions=kept[strobe_idx],
        sample_times=times[:n_done] if per_period > 0 else np.empty(0),
        sample_positions=kept[:n_done] if per_period > 0 else np.empty((0, fil.n_beads, fil.dim)),
        counters=dict(zip(COUNTER_NAMES, (int(c) for c in counters), strict=True)),
        wall_time_s=wall,
        status=int(status),
        message=STATUS_MESSAGES[int(status)],
    )
    result.extra_attrs["integrator.method_resolved"] = resolved
    if status != STATUS_OK:
        last = kept[n_done - 1]
        velocity = np.empty(last.size)
        rhs(times[n_done - 1], last.ravel().copy(), fparams, iparams, velocity)
        speeds = np.linalg.norm(velocity.reshape(fil.n_beads, fil.dim), axis=1)
        worst = int(np.argmax(speeds))
        result.message = (
            f"{STATUS_MESSAGES[int(status)]} at t = {t_reached:.9g} "
            f"(interval {times[n_done - 1]:.6g}..{times[n_done]:.6g}) with step size {h:.3g}; "
            f"fastest bead at the last good state (t = {times[n_done - 1]:.6g}) is {worst} "
            f"(speed {speeds[worst]:.3g})"
        )
        result.extra_attrs.update(failure_time=float(t_reached), failure_step=float(h))
        result.extra_attrs["failure_bead"] = worst
        raise SimulationError(result.message, result)
    return result


def _check_initial_state(positions0: np.ndarray, fparams, iparams) -> None:
    """Reject initial states on which the model is undefined, naming the bead.

    Two coincident neighbours have no bond direction (the force kernels divide
    by the bond length), and coordinates so large that the elastic forces
    overflow make the right-hand side non-finite. Either way an integrator
    could only fail in its first step, with a message about step sizes (and,
    with a NaN first-step guess, after spinning to ``max_steps``); this names
    the bead instead, before any integration.
    """
    zero = np.flatnonzero(np.all(np.diff(positions0, axis=0) == 0.0, axis=1))
    if zero.size:
        i = int(zero[0])
        raise ValueError(
            f"positions0: beads {i} and {i + 1} coincide (bond length 0); "
            "the bond direction is undefined"
        )
    velocity = np.empty(positions0.size)
    rhs(0.0, positions0.ravel().copy(), fparams, iparams, velocity)
    bad = ~np.isfinite(velocity.reshape(positions0.shape)).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        j = int(np.argmax(np.abs(positions0).max(axis=1)))
        raise ValueError(
            f"positions0: the velocity of bead {i} at t = 0 is not finite; the largest "
            f"coordinate is {np.abs(positions0[j]).max():.3g} at bead {j} (too large?)"
        )


def _progress_bar(enabled: bool, periods: int, period: float, done: int = 0):
    """A tqdm bar on a terminal; elsewhere (a log file) one line per block of periods.

    tqdm redraws its bar with carriage returns, which a file keeps: a log of a
    long run would hold thousands of bars.
    """
    if not enabled:
        return None
    if not sys.stderr.isatty():
        return _PeriodLines(periods, period, done)
    from tqdm import tqdm

    return tqdm(
        total=periods,
        initial=done,
        unit="period",
        desc=f"simulating (T = {period:.4g})",
        leave=True,
        mininterval=1.0,
    )


class _PeriodLines:
    """Progress as plain lines on stderr: one per tenth of the run (at least one period)."""

    def __init__(self, periods: int, period: float, done: int = 0, blocks: int = 10):
        self.periods, self.done = periods, done
        self.block = max(1, -(-periods // blocks))
        self.postfix: dict[str, str] = {}
        self.start = time.perf_counter()
        self.started_at = done
        self._due = False  # a block ended with the last update: the next postfix prints it
        print(f"simulating {periods} periods (T = {period:.4g}) from {done}", file=sys.stderr)

    def update(self, n: int = 1) -> None:
        self.done += n
        self._due = self.done % self.block == 0 or self.done == self.periods

    def set_postfix(self, **values) -> None:
        if not self._due:
            return
        self._due = False
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.started_at) / elapsed if elapsed > 0 else float("nan")
        extra = " ".join(f"{k}={v}" for k, v in values.items())
        print(
            f"period {self.done}/{self.periods}: {elapsed:.3g} s, {rate:.3g} periods/s, {extra}",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        pass


def _write_checkpoint(path, scene, kept, times, counters, h, wall, history=None) -> None:
    import xarray as xr
    import yaml

    data = {"position": (("sample", "bead", "component"), kept)}
    if history is not None:
        data["integrator_history"] = (
            ("history",),
            history,
            {"long_name": "the integrator's past values at the last sample (method-specific)"},
        )
    ds = xr.Dataset(data, coords={"time": ("sample", times[: kept.shape[0]])})
    ds.attrs.update(
        scene_yaml=yaml.safe_dump(scene.to_dict(), sort_keys=False),
        h_next=float(h),
        wall_time_s=float(wall),
        counters=np.asarray(counters, dtype=np.int64),
    )
    write_dataset(ds, path)


def _read_checkpoint(path, scene, positions0, times, history=None):
    """``(kept, n_done, h, counters, wall)`` from a matching checkpoint, else None.

    ``history`` (the method's, or None) is overwritten with the checkpoint's.
    """
    import yaml

    path = Path(path)
    if not path.is_file():
        return None
    ds = read_dataset(path)
    same_scene = ds.attrs.get("scene_yaml") == yaml.safe_dump(scene.to_dict(), sort_keys=False)
    kept = np.asarray(ds["position"].values)
    n_done = kept.shape[0]
    saved_history = ds["integrator_history"].values if "integrator_history" in ds else None
    if (
        not same_scene
        or n_done > times.size
        or not np.array_equal(kept[0], positions0)
        or not np.array_equal(ds["time"].values, times[:n_done])
        or (history is not None and (saved_history is None or saved_history.shape != history.shape))
    ):
        print(f"ignoring checkpoint {path}: it belongs to another run", file=sys.stderr)
        return None
    counters = np.asarray(ds.attrs["counters"], dtype=np.int64).reshape(N_COUNTERS)
    if history is not None:
        history[:] = saved_history
    print(f"resuming from checkpoint {path} at t = {times[n_done - 1]:.6g}", file=sys.stderr)
    return kept, n_done, float(ds.attrs["h_next"]), counters.copy(), float(ds.attrs["wall_time_s"])


def checkpoint_path(output: str | Path) -> Path:
    """The checkpoint kept next to a run file while it is computed: OUTPUT.checkpoint.nc."""
    return Path(output).with_suffix(".checkpoint.nc")


def simulate_to_file(
    scene: Scene,
    output: str | Path,
    *,
    checkpoint: str | Path | None = None,
    checkpoint_every: int = 50,
    progress: bool = False,
) -> RunResult:
    """Run ``scene`` and write its run file to ``output``: the one path from a scene to a file.

    ``filsim simulate`` and the workflow both come here. A checkpoint is
    written every ``checkpoint_every`` periods (to ``checkpoint``, by default
    :func:`checkpoint_path` of the output), so that the same call after an
    interruption resumes where the run stopped; it is removed when the run
    completes. The run file is written atomically. If the integration fails,
    the run up to its last good state goes to :func:`filsim.io.partial_path`
    of the output, ``output`` is left untouched, and the
    :class:`SimulationError` is raised again.
    """
    if checkpoint is None:
        checkpoint = checkpoint_path(output)
    try:
        result = simulate(
            scene, progress=progress, checkpoint=checkpoint, checkpoint_every=checkpoint_every
        )
    except SimulationError as err:
        err.partial_file = write_partial(run_to_dataset(err.result), output)
        raise
    write_dataset(run_to_dataset(result), output)
    return result
