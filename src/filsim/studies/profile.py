"""Where an implicit step's time goes: each kernel a step calls, timed alone, against the step.

:func:`step_profile` integrates one period of a scene with a method (by default
``ndf``) from a buckled state, counts what the period called (right-hand
sides, Newton matrices, factorisations, solves), and times each of those
kernels alone in a compiled loop on a state of that period. The product of a
kernel's count and its time alone is the least the period can spend in it; what
the period costs beyond the sum of those products is the rest of the step: the
predictor, the error norm, the step and order control and the history updates
("step control" below). What the one-pass assembly and LU replaced is timed too,
so that a reader sees what each change saved: the same matrix assembled into
blocks and factored in two passes, and the banded Jacobian with the pivoted
banded LU and solve from before the blocks.

Times are CPU times of this thread (``time.thread_time``), medians over
``repeats`` loops of ``loops`` calls, so that another process on the machine
inflates them less than wall time would.
"""

from __future__ import annotations

import time

import numpy as np
import xarray as xr
from numba import njit

from ..integrate import COUNTER_NAMES, N_COUNTERS, STATUS_OK
from ..integrate.banded import PIVOT_THRESHOLD, band_lu, band_solve, iteration_matrix
from ..integrate.blocks import block_lu, block_solve
from ..integrate.newton_matrix import planar_newton_blocks, planar_newton_lu
from ..model.jacobian import jacobian_band
from ..model.rhs import rhs
from ..scene import Scene
from ._common import _bench_attrs, _complete, buckled_state

# component -> the counter whose count multiplies its time alone (None: not used by the
# default kernels, shown for comparison)
COMPONENTS = {
    "rhs": "n_rhs",
    "newton_lu": "n_lu",
    "block_solve": "n_solve",
    "newton_matrix_blocks": None,
    "block_lu": None,
    "jacobian_band": None,
    "band_lu": None,
    "band_solve": None,
}
COMPONENT_NAMES = {
    "rhs": "right-hand side (forces, drag, flow)",
    "newton_lu": "Newton matrix diag*I - J assembled and block-factored in one pass",
    "block_solve": "block forward and back substitution",
    "newton_matrix_blocks": "Newton matrix written into 2x2 blocks (two passes, first)",
    "block_lu": "block-pentadiagonal LU (two passes, second)",
    "jacobian_band": "banded Jacobian (before the blocks)",
    "band_lu": "iteration matrix and pivoted banded LU (before the blocks)",
    "band_solve": "pivoted banded solve (before the blocks)",
}


@njit(cache=True)
def _loop_rhs(n, t, y, fparams, iparams, out):
    for _ in range(n):
        rhs(t, y, fparams, iparams, out)


@njit(cache=True)
def _loop_newton_blocks(n, t, y, fparams, iparams, diag, blocks):
    for _ in range(n):
        planar_newton_blocks(t, y, y, fparams, iparams, diag, blocks)


@njit(cache=True)
def _loop_newton_lu(n, t, y, fparams, iparams, diag, blocks):
    for _ in range(n):
        planar_newton_lu(t, y, y, fparams, iparams, diag, blocks)


@njit(cache=True)
def _loop_copy(n, source, target):
    for _ in range(n):
        target[...] = source


@njit(cache=True)
def _loop_block_lu(n, source, blocks, n_beads, dim):
    for _ in range(n):
        blocks[...] = source
        block_lu(blocks, n_beads, dim)


@njit(cache=True)
def _loop_block_solve(n, blocks, n_beads, dim, source, rhs_vec):
    for _ in range(n):
        rhs_vec[:] = source
        block_solve(blocks, n_beads, dim, rhs_vec)


@njit(cache=True)
def _loop_jacobian_band(n, t, y, fparams, iparams, jac):
    for _ in range(n):
        jacobian_band(t, y, fparams, iparams, jac)


@njit(cache=True)
def _loop_band_lu(n, jac, diag, ab, size, half, pivots, row_end):
    for _ in range(n):
        iteration_matrix(jac, diag, ab, size, half, True)
        band_lu(ab, size, half, half, pivots, row_end, PIVOT_THRESHOLD)


@njit(cache=True)
def _loop_band_solve(n, ab, size, half, pivots, row_end, source, rhs_vec):
    for _ in range(n):
        rhs_vec[:] = source
        band_solve(ab, size, half, pivots, row_end, rhs_vec)


def _cpu_per_call(loop, args, loops: int, repeats: int) -> float:
    """Median CPU time of one call of ``loop``'s body [s]."""
    loop(1, *args)  # compile
    samples = []
    for _ in range(repeats):
        start = time.thread_time()
        loop(loops, *args)
        samples.append((time.thread_time() - start) / loops)
    return float(np.median(samples))


def step_profile(
    scene: Scene,
    tol: float,
    *,
    method: str = "ndf",
    warm_periods: int = 3,
    repeats: int = 5,
    loops: int = 2000,
) -> xr.Dataset:
    """One period of ``scene`` with ``method`` at ``rtol = atol = tol``, its cost split by kernel.

    The state is the one after ``warm_periods`` tight periods
    (:func:`filsim.studies.bench.buckled_state`); the period is integrated
    ``repeats`` times (median CPU time) and each kernel of :data:`COMPONENTS`
    is timed on the state at ``T/4``. Needs a planar scene with local drag
    (the kernels of the block factorisation).
    """
    from ..integrate import get_method

    if scene.fluid.drag != "local" or scene.filament.dim != 2:
        raise ValueError("the step profile needs a planar filament with local drag")
    meth = get_method(method)
    period = scene.derived().period
    fparams, iparams = scene.packed()
    y0 = np.ascontiguousarray(buckled_state(scene, warm_periods), dtype=float).ravel()
    n = y0.size
    n_beads, dim = n // 2, 2

    # the period, timed as a run takes it (after one untimed pass that loads the kernels)
    cpus, counters = [], None
    for k in range(max(repeats, 1) + 1):
        y = y0.copy()
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        extra = (meth.new_history(n),) if meth.new_history else ()
        start = time.thread_time()
        status, _, _ = meth.advance(
            y, 0.0, period, 0.0, tol, tol, fparams, iparams, 50_000_000, counters, *extra
        )
        if k:
            cpus.append(time.thread_time() - start)
        if status != STATUS_OK:
            raise RuntimeError(f"{method} failed on the profiled period (status {status})")
    cpu_period = float(np.median(cpus))
    count = dict(zip(COUNTER_NAMES, (int(c) for c in counters), strict=True))
    attempts = count["n_steps"] + count["n_rejected"]

    # a state inside the period, and the Newton matrix of a typical step there
    y = y0.copy()
    extra = (meth.new_history(n),) if meth.new_history else ()
    scratch = np.zeros(N_COUNTERS, dtype=np.int64)
    meth.advance(
        y, 0.0, 0.25 * period, 0.0, tol, tol, fparams, iparams, 50_000_000, scratch, *extra
    )
    t = 0.25 * period
    diag = attempts / period  # 1 / (a typical step): the Newton matrix's shift
    half = 3 * dim - 1
    out = np.empty(n)
    blocks_src = np.zeros((n_beads, 5, dim, dim))
    planar_newton_blocks(t, y, y, fparams, iparams, diag, blocks_src)
    blocks = blocks_src.copy()
    blocks_lu = blocks_src.copy()
    if block_lu(blocks_lu, n_beads, dim) != 0:
        raise RuntimeError("the profiled Newton matrix has a singular pivot block")
    jac = np.empty((n, 2 * half + 1))
    jacobian_band(t, y, fparams, iparams, jac)
    ab = np.zeros((n, 3 * half + 1))
    pivots = np.zeros(n, dtype=np.int64)
    row_end = np.empty(n, dtype=np.int64)
    iteration_matrix(jac, diag, ab, n, half, True)
    band_lu(ab, n, half, half, pivots, row_end, PIVOT_THRESHOLD)
    source = np.sin(np.arange(n, dtype=float))
    vec = np.empty(n)

    unit = {
        "rhs": _cpu_per_call(_loop_rhs, (t, y, fparams, iparams, out), loops, repeats),
        "newton_lu": _cpu_per_call(
            _loop_newton_lu, (t, y, fparams, iparams, diag, blocks.copy()), loops, repeats
        ),
        "newton_matrix_blocks": _cpu_per_call(
            _loop_newton_blocks, (t, y, fparams, iparams, diag, blocks), loops, repeats
        ),
        "block_lu": _cpu_per_call(
            _loop_block_lu, (blocks_src, blocks, n_beads, dim), loops, repeats
        )
        - _cpu_per_call(_loop_copy, (blocks_src, blocks), loops, repeats),
        "block_solve": _cpu_per_call(
            _loop_block_solve, (blocks_lu, n_beads, dim, source, vec), loops, repeats
        ),
        "jacobian_band": _cpu_per_call(
            _loop_jacobian_band, (t, y, fparams, iparams, jac), loops, repeats
        ),
        "band_lu": _cpu_per_call(
            _loop_band_lu,
            (jac, diag, ab.copy(), n, half, pivots.copy(), row_end.copy()),
            loops,
            repeats,
        ),
        "band_solve": _cpu_per_call(
            _loop_band_solve, (ab, n, half, pivots, row_end, source, vec), loops, repeats
        ),
    }
    names = list(COMPONENTS)
    calls = np.array([count[COMPONENTS[c]] if COMPONENTS[c] else np.nan for c in names])
    per_call = np.array([unit[c] for c in names])
    in_period = per_call * calls
    kernels = float(np.nansum(in_period))
    ds = xr.Dataset(
        {
            "time_per_call": (
                ("component",),
                per_call * 1e6,
                {"units": "us", "long_name": "CPU time of one call, alone"},
            ),
            "calls_per_period": (
                ("component",),
                calls,
                {"long_name": "calls in the profiled period (NaN: not called)"},
            ),
            "calls_per_attempt": (
                ("component",),
                calls / max(attempts, 1),
                {"long_name": "calls per step attempt"},
            ),
            "time_per_period": (
                ("component",),
                in_period * 1e3,
                {"units": "ms", "long_name": "calls times time alone"},
            ),
            "share_of_period": (
                ("component",),
                in_period / cpu_period,
                {"long_name": "share of the period's CPU time"},
            ),
        },
        coords={
            "component": names,
            "component_name": (
                "component",
                [COMPONENT_NAMES[c] for c in names],
                {"long_name": "what the kernel computes"},
            ),
        },
    )
    ds["cpu_time_per_period"] = (
        (),
        cpu_period * 1e3,
        {"units": "ms", "long_name": "CPU time of the period (median)"},
    )
    ds["step_control_per_period"] = (
        (),
        (cpu_period - kernels) * 1e3,
        {"units": "ms", "long_name": "the period's CPU time beyond its kernels' (step control)"},
    )
    ds["time_per_attempt"] = (
        (),
        cpu_period / max(attempts, 1) * 1e6,
        {"units": "us", "long_name": "CPU time per step attempt"},
    )
    for name, value in count.items():
        ds[f"period_{name}"] = ((), value, {"long_name": f"{name} in the profiled period"})
    ds.attrs.update(_bench_attrs({"profile": scene}, repeats, np.inf, "profile"))
    ds.attrs.update(
        {
            "profile.method": method,
            "profile.tol": tol,
            "profile.warm_periods": warm_periods,
            "profile.loops": loops,
            "profile.newton_shift": diag,
        }
    )
    return _complete(ds)
