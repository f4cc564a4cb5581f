"""Passive tracers in the flow of the filament, and the mixing statistics (paper III.C).

Tracer velocity (paper eqs. tracer, Ueuler, Green; PHYSICS.md "Tracers and mixing")
-----------------------------------------------------------------------------------
A tracer at ``r`` (always 3-D) moves with

    U(r, t) = U0(r, t) + sum_i G(r - R_i) F_i,     U0 = gdot(t) y x_hat,

where ``F_i = -dH/dR_i`` is the elastic force on bead ``i``
(:func:`filsim.model.forces.elastic_forces`; a 2-D filament lies in z = 0 and
its forces are padded with F_z = 0) and, with ``a = d/2`` the bead radius,

    G(R) = 1/(8 pi eta R) [ I + RR/R^2 + a^2/R^2 (I/3 - RR/R^2) ]      (R >= a).

This is the Rotne-Prager-Yamakawa tensor between a sphere of radius ``a`` and
a point (``d^2/4 = a^2``), i.e. the exact Stokes flow outside a rigid sphere
pushed by the force ``F``. Its divergence is zero and far away it tends to the
Stokeslet ``(I + RR/R^2)/(8 pi eta R)`` with relative deviation exactly
``d^2/(12 R^2)`` for every direction of ``F``.

Regularisation inside a bead. For ``R < a`` the point lies inside the sphere,
where that flow is the rigid translation of the sphere: ``G = I/(6 pi eta a) =
I/(3 pi eta d) = mu0 I``, the bead's own mobility. This is also the
generalised RPY form for a point inside a larger sphere (Zuk et al., J. Fluid
Mech. 741, R5, 2014). It is continuous at ``R = a`` (``(4/3)/(8 pi eta a) =
1/(6 pi eta a)``), bounded, and divergence-free, so the volume-preserving
property of the tracer flow survives; its gradient jumps at the surface, which
lowers the local order of the tracer integrator (the step controller copes).
Every tracer-bead pair found with ``R < a`` is counted: the kernels add to a
per-tracer counter and return the total for the call.

Advection scheme (:func:`advect`)
---------------------------------
The combined state (filament beads + tracers) is coupled one way: the
filament does not feel the tracers, the tracers feel the filament's forces at
the current time. The filament is stiff, the tracer ODE is not (its velocity
gradient is bounded by ``|F|/(eta d^2)``, independent of the filament's fast
spring modes). The scheme is therefore a partitioned one:

* the tracers are integrated with the explicit Dormand-Prince 5(4) pair
  (7 stages, first-same-as-last, local extrapolation: order 5, embedded
  order-4 estimate, controller exponent 1/5). Its stage nodes
  ``0, 1/5, 3/10, 4/5, 8/9, 1, 1`` increase monotonically, which is why it is
  used rather than Cash-Karp (whose nodes go back from 1 to 7/8);
* inside each tracer step the filament is advanced *through the stage
  times* with the scene's integrator (``rodas4`` by default) through its
  ``advance`` contract, which lands exactly on each stage time to the
  filament's own tolerance. Every tracer stage therefore sees the filament
  at exactly its stage time: nothing is frozen or lagged, and the tracer
  error estimate controls a step of an ODE whose right-hand side is the true
  (to filament tolerance) time-dependent field;
* a rejected tracer step throws away those filament states and re-advances
  the filament from the start of the step (the filament evolution does not
  depend on the tracers, so this is exact).

Order and error: order 5 in the tracer step given the filament; the filament
contributes its own global error (its rtol/atol, position units) times the
sensitivity of the tracer velocity to the bead positions. The tracer error
norm is, by default, the maximum over tracers of each tracer's 3-component
RMS scaled error (``atol + rtol |X|``), so a single tracer passing close to a
bead is not averaged away by the others (``norm="rms"`` gives the usual
mixed RMS over all tracer coordinates). In the paper's complex phase the
filament's own trajectory is sensitive: at sigma = 0.75, mubar = 6.7e7 a
buckling event within one period amplifies filament differences of 1e-9 to
1e-2, and the tracers follow, so single trajectories agree across filament
tolerances only up to such events; compare statistics, not trajectories.

Cost per accepted tracer step: 6 velocity evaluations (``n_tracers x N``
pair interactions each, the dominant cost for the paper's 1024 x 256) and 5
``advance`` calls for the filament (each at least one stiff step, restarting
from the step-size proposal of the previous call). A fully coupled
Rosenbrock method on the combined system was not chosen: it would need the
dense ``3 n_tracers x dim N`` block ``d U / d R_i`` (forces' Jacobian times
``G``, plus ``dG/dR``) and a linear solve with it at every stage, to treat
implicitly a tracer block that is not stiff; and its error control would mix
bead and tracer tolerances.

Seeding and statistics
----------------------
:func:`seed_rings` places tracers on concentric circles about the filament
midpoint in a plane ``z = offset`` parallel to the filament's plane (paper
Fig. 5A). The statistics work on stroboscopic tracer positions ``X(jT)``
(shape ``(P+1, n, 3)``) with plain numpy: per-cycle displacements
``dX_j = X((j+1)T) - X(jT)`` (paper eq. Dx), net displacements
``rho(q) = sum_{j<q} dX_j = X(qT) - X(0)`` (eq. rho; the paper sums
``j = 1..q``, which only shifts the origin by one cycle), the mean square
displacement ``<|rho|^2>(q)`` (eq. msd) with a log-log slope, and the
complementary cumulative distribution ``P(|dX_c| >= x)`` of each component
with maximum-likelihood tail fits (exponential rate, and the Hill estimator
of a power-law exponent).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .integrate import COUNTER_NAMES, N_COUNTERS, STATUS_MESSAGES, STATUS_OK, get_method
from .integrate._common import (
    FAC_MAX,
    FAC_MIN,
    SAFETY,
    STATUS_MAX_STEPS,
    STATUS_STEP_COLLAPSE,
    min_step,
)
from .model.forces import elastic_forces
from .model.mobility import beads_soa
from .model.rhs import I_FLOW, P_KBEND, P_KSTRETCH, P_REST, shear_rate_at
from .scene import Scene

# ----------------------------------------------------------------------------
# velocity kernels
# ----------------------------------------------------------------------------


# Floating-point reassociation and contraction let LLVM vectorise the bead loop
# (about 1.4x); "nnan"/"ninf" are left out so that non-finite states still propagate.
_FASTMATH = {"contract", "arcp", "reassoc", "nsz", "afn"}


@njit(cache=True, fastmath=_FASTMATH)
def _induced_at(px, py, pz, soa, radius, c_out):
    """Return ``(ux, uy, uz, n_close)``: ``sum_i G(p - R_i) F_i`` at the point ``p``.

    ``G`` is the sphere-point RPY tensor with ``c_out = 1/(8 pi eta)`` (module
    docstring), regularised inside the bead radius ``radius`` to the constant
    ``1/(6 pi eta radius)``. That is done without a branch: clamping ``R^2`` to
    ``radius^2`` gives ``s = a^2/R^2 = 1``, so the radial term ``(1 - s)``
    vanishes and the isotropic one is ``(4/3) c_out / radius = 1/(6 pi eta a)``.
    ``n_close`` counts the beads with ``R < radius``.
    """
    a2 = radius * radius
    ux = 0.0
    uy = 0.0
    uz = 0.0
    n_close = 0
    for i in range(soa.shape[1]):
        rx = px - soa[0, i]
        ry = py - soa[1, i]
        rz = pz - soa[2, i]
        fx = soa[3, i]
        fy = soa[4, i]
        fz = soa[5, i]
        r2 = rx * rx + ry * ry + rz * rz
        n_close += r2 < a2
        r2 = max(r2, a2)
        inv_r2 = 1.0 / r2
        inv_r = np.sqrt(inv_r2)
        s = a2 * inv_r2
        ci = c_out * inv_r * (1.0 + s / 3.0)
        cr = c_out * inv_r * inv_r2 * (1.0 - s) * (rx * fx + ry * fy + rz * fz)
        ux += ci * fx + cr * rx
        uy += ci * fy + cr * ry
        uz += ci * fz + cr * rz
    return ux, uy, uz, n_close


@njit(cache=True, parallel=True)
def _velocity_parallel(points, soa, gdot, viscosity, radius, with_filament, out, close_counts):
    """Write ``U(points)`` (n, 3) into ``out``; add close encounters to ``close_counts`` (n,).

    ``U = gdot * y * x_hat + [with_filament] sum_i G(r - R_i) F_i`` (paper
    eqs. Ueuler, Green); bead positions and forces in ``soa``
    (:func:`filsim.model.mobility.beads_soa`).
    Returns the number of tracer-bead pairs with ``R < radius``. Threads
    split the tracers (``prange``).
    """
    c_out = 1.0 / (8.0 * np.pi * viscosity)
    total = 0
    for k in prange(points.shape[0]):
        ux = 0.0
        uy = 0.0
        uz = 0.0
        n_close = 0
        if with_filament:
            ux, uy, uz, n_close = _induced_at(
                points[k, 0], points[k, 1], points[k, 2], soa, radius, c_out
            )
        out[k, 0] = ux + gdot * points[k, 1]
        out[k, 1] = uy
        out[k, 2] = uz
        close_counts[k] += n_close
        total += n_close
    return total


@njit(cache=True)
def _velocity_serial(points, soa, gdot, viscosity, radius, with_filament, out, close_counts):
    """Single-threaded twin of :func:`_velocity_parallel` (same contract)."""
    c_out = 1.0 / (8.0 * np.pi * viscosity)
    total = 0
    for k in range(points.shape[0]):
        ux = 0.0
        uy = 0.0
        uz = 0.0
        n_close = 0
        if with_filament:
            ux, uy, uz, n_close = _induced_at(
                points[k, 0], points[k, 1], points[k, 2], soa, radius, c_out
            )
        out[k, 0] = ux + gdot * points[k, 1]
        out[k, 1] = uy
        out[k, 2] = uz
        close_counts[k] += n_close
        total += n_close
    return total


# Below this many tracer-bead pairs per call the thread start-up of the parallel
# kernel costs more than it saves (``parallel=None`` picks by this).
PARALLEL_MIN_PAIRS = 65_536


def _pick_kernel(parallel, n_pairs):
    if parallel is None:
        parallel = n_pairs >= PARALLEL_MIN_PAIRS
    return _velocity_parallel if parallel else _velocity_serial


def _as_points(points, name="points") -> np.ndarray:
    arr = np.ascontiguousarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"`{name}` must have shape (n, 3), got {arr.shape}")
    return arr


def tracer_velocity(
    points: np.ndarray,
    bead_positions: np.ndarray,
    bead_forces: np.ndarray,
    viscosity: float,
    bead_diameter: float,
    shear_rate: float = 0.0,
    *,
    include_filament: bool = True,
    parallel: bool | None = None,
    close_counts: np.ndarray | None = None,
) -> tuple[np.ndarray, int]:
    """Flow velocity (n, 3) at ``points`` (n, 3) and the number of close encounters.

    ``bead_positions`` and ``bead_forces`` are (N, dim) with dim 2 or 3 (a
    2-D filament lies in z = 0); ``shear_rate`` is gdot at the time wanted.
    ``close_counts`` (n,) int64, if given, is incremented per tracer by the
    number of beads closer than d/2 (see the module docstring for the form used
    there). ``parallel`` picks the threaded (True) or the serial (False)
    kernel; None picks threads from ``PARALLEL_MIN_PAIRS`` pairs on.
    """
    pts = _as_points(points)
    beads = np.ascontiguousarray(bead_positions, dtype=float)
    forces = np.ascontiguousarray(bead_forces, dtype=float)
    if beads.ndim != 2 or beads.shape[1] not in (2, 3):
        raise ValueError(f"`bead_positions` must have shape (N, 2|3), got {beads.shape}")
    if forces.shape != beads.shape:
        raise ValueError(f"`bead_forces` has shape {forces.shape}, expected {beads.shape}")
    if not viscosity > 0 or not bead_diameter > 0:
        raise ValueError("`viscosity` and `bead_diameter` must be positive")
    n_beads, dim = beads.shape
    soa = np.empty((6, n_beads))
    beads_soa(beads.ravel(), forces.ravel(), n_beads, dim, soa)
    if close_counts is None:
        close_counts = np.zeros(pts.shape[0], dtype=np.int64)
    elif close_counts.shape != (pts.shape[0],) or close_counts.dtype != np.int64:
        raise ValueError("`close_counts` must be an int64 array of shape (n,)")
    out = np.empty_like(pts)
    kernel = _pick_kernel(parallel, pts.shape[0] * n_beads if include_filament else 0)
    n_close = kernel(
        pts, soa, float(shear_rate), float(viscosity), 0.5 * float(bead_diameter),
        bool(include_filament), out, close_counts,
    )  # fmt: skip
    return out, int(n_close)


class _Field:
    """The scene's tracer velocity field as a function of (t, filament flat state, points)."""

    def __init__(self, scene: Scene, include_filament: bool, parallel: bool | None):
        self.fparams, self.iparams = scene.packed()
        self.n_beads = scene.filament.n_beads
        self.dim = scene.filament.dim
        self.viscosity = float(scene.fluid.viscosity)
        self.radius = 0.5 * float(scene.filament.bead_diameter)
        self.flow_kind = int(self.iparams[I_FLOW])
        self.include_filament = bool(include_filament)
        self.parallel = parallel
        self.forces = np.empty(self.n_beads * self.dim)
        self.soa = np.empty((6, self.n_beads))
        self.n_pairs = 0
        self.n_calls = 0

    def __call__(self, t, filament_flat, points, out, close_counts) -> int:
        fp = self.fparams
        if self.include_filament:
            elastic_forces(
                filament_flat, self.n_beads, self.dim, fp[P_KBEND], fp[P_KSTRETCH], fp[P_REST],
                self.forces,
            )  # fmt: skip
            beads_soa(filament_flat, self.forces, self.n_beads, self.dim, self.soa)
            self.n_pairs += points.shape[0] * self.n_beads
        gdot = shear_rate_at(t, fp, self.flow_kind)
        self.n_calls += 1
        kernel = _pick_kernel(
            self.parallel, points.shape[0] * self.n_beads if self.include_filament else 0
        )
        return kernel(
            points, self.soa, gdot, self.viscosity, self.radius, self.include_filament,
            out, close_counts,
        )  # fmt: skip


def velocity_field(
    scene: Scene,
    filament_positions: np.ndarray,
    points: np.ndarray,
    t: float,
    *,
    include_filament: bool = True,
    parallel: bool | None = None,
) -> tuple[np.ndarray, int]:
    """Tracer velocity (n, 3) at ``points`` for the filament shape (N, dim) at time ``t``.

    The elastic forces come from the shape, the shear rate from the scene's
    flow at ``t``. Returns ``(velocity, n_close)``.
    """
    fil = _filament_flat(scene, filament_positions)
    pts = _as_points(points)
    field_ = _Field(scene, include_filament, parallel)
    out = np.empty_like(pts)
    n_close = field_(float(t), fil, pts, out, np.zeros(pts.shape[0], dtype=np.int64))
    return out, int(n_close)


def _filament_flat(scene: Scene, positions) -> np.ndarray:
    fil = scene.filament
    arr = np.asarray(positions, dtype=float)
    if arr.shape != (fil.n_beads, fil.dim):
        raise ValueError(
            f"filament positions have shape {arr.shape}, expected ({fil.n_beads}, {fil.dim})"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError("filament positions contain non-finite values")
    return np.ascontiguousarray(arr).ravel().copy()


# ----------------------------------------------------------------------------
# advection
# ----------------------------------------------------------------------------

# Dormand & Prince (1980) 5(4), first same as last.
DP_NODES = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0])
DP_MATRIX = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
        [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
        [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
    ]
)
DP_WEIGHTS_5 = np.append(DP_MATRIX[6], 0.0)
DP_WEIGHTS_4 = np.array(
    [
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ]
)
DP_ERROR = DP_WEIGHTS_5 - DP_WEIGHTS_4
DP_ORDER = 5
DP_EXPONENT = 1.0 / DP_ORDER

TRACER_COUNTER_NAMES = ("n_steps", "n_rejected", "n_velocity", "n_pairs")


@njit(cache=True)
def _stage_state(y, h, k, coeffs, n_prev, out):
    """``out = y + h * sum_{j < n_prev} coeffs[j] k[j]`` for (n, 3) tracer arrays."""
    for m in range(y.shape[0]):
        for c in range(3):
            acc = 0.0
            for j in range(n_prev):
                acc += coeffs[j] * k[j, m, c]
            out[m, c] = y[m, c] + h * acc


@njit(cache=True)
def _tracer_error(y, y_new, h, k, weights, rtol, atol, use_max):
    """Scaled norm of ``h * sum_j weights[j] k[j]`` (the embedded error estimate).

    Per tracer: RMS over the 3 components of ``err / (atol + rtol max(|y|, |y_new|))``;
    then the maximum over tracers (``use_max``) or the RMS over tracers.
    """
    worst = 0.0
    acc_all = 0.0
    for m in range(y.shape[0]):
        acc = 0.0
        for c in range(3):
            e = 0.0
            for j in range(weights.shape[0]):
                e += weights[j] * k[j, m, c]
            e *= h
            scale = atol + rtol * max(abs(y[m, c]), abs(y_new[m, c]))
            e /= scale
            acc += e * e
        acc /= 3.0
        acc_all += acc
        if acc > worst:
            worst = acc
    if use_max:
        return np.sqrt(worst)
    return np.sqrt(acc_all / max(y.shape[0], 1))


class AdvectionError(RuntimeError):
    """Advection failed; ``result`` holds the samples up to the last good one."""

    def __init__(self, message: str, result: AdvectionResult):
        super().__init__(message)
        self.result = result


@dataclass
class AdvectionResult:
    """Samples of a tracer advection.

    times: (S,) sample times [time]. tracer_positions: (S, n, 3) [length].
    filament_positions: (S, N, dim) [length]. close_encounters: (n,) int64,
    per tracer, the number of tracer-bead pairs with R < d/2 met in the
    velocity evaluations of accepted steps. counters: tracer work
    (``TRACER_COUNTER_NAMES``, ``n_velocity`` and ``n_pairs`` include rejected
    steps) and the filament integrator's counters prefixed ``filament_``.
    """

    scene: Scene
    times: np.ndarray
    tracer_positions: np.ndarray
    filament_positions: np.ndarray
    close_encounters: np.ndarray
    counters: dict[str, int]
    wall_time_s: float
    status: int = STATUS_OK
    message: str = STATUS_MESSAGES[STATUS_OK]
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == STATUS_OK


def strobe_times(scene: Scene, periods: int, t0: float = 0.0) -> np.ndarray:
    """Stroboscopic times ``t0 + j T`` for ``j = 0..periods``."""
    return float(t0) + scene.derived().period * np.arange(int(periods) + 1)


def advect(
    scene: Scene,
    filament_positions0: np.ndarray,
    tracer_positions0: np.ndarray,
    t0: float,
    t1: float,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    *,
    sample_times: np.ndarray | None = None,
    filament_rtol: float | None = None,
    filament_atol: float | None = None,
    first_step: float = 0.0,
    max_step: float | None = None,
    max_steps: int = 10_000_000,
    include_filament: bool = True,
    parallel: bool | None = None,
    norm: str = "max",
) -> AdvectionResult:
    """Advect tracers (n, 3) in the flow of the filament (N, dim) from ``t0`` to ``t1``.

    Scheme, order and cost: module docstring. ``rtol``, ``atol`` [length]
    control the tracer error (``norm`` 'max' over tracers or 'rms');
    ``filament_rtol``/``filament_atol`` (default: the scene's integrator
    tolerances) the filament's, integrated with ``scene.integrator.method``.
    ``sample_times`` (increasing, within [t0, t1], default ``[t0, t1]``) are
    hit exactly; ``t0`` and ``t1`` are always included. ``max_step`` bounds
    the tracer step (default T/16). ``include_filament=False`` leaves out the
    filament's flow (tracers then follow the background shear; the filament
    is still evolved and recorded). ``parallel`` as in
    :func:`tracer_velocity`. Raises :class:`AdvectionError` carrying
    the partial result on failure.
    """
    fil_scene = scene.filament
    t0 = float(t0)
    t1 = float(t1)
    if not (math.isfinite(t0) and math.isfinite(t1)) or not t1 >= t0:
        raise ValueError(f"need finite t0 <= t1, got t0 = {t0!r}, t1 = {t1!r}")
    if not (rtol > 0 and atol > 0):
        raise ValueError("`rtol` and `atol` must be positive")
    if norm not in ("max", "rms"):
        raise ValueError(f"`norm` = {norm!r}: must be 'max' or 'rms'")
    fil = _filament_flat(scene, filament_positions0)
    y = _as_points(tracer_positions0, "tracer_positions0").copy()
    if not np.all(np.isfinite(y)):
        raise ValueError("`tracer_positions0` contains non-finite values")
    times = _sample_schedule(t0, t1, sample_times)
    period = scene.derived().period
    if max_step is None:
        max_step = period / 16.0
    if not max_step > 0:
        raise ValueError("`max_step` must be positive")

    integ = scene.integrator
    method = get_method(integ.method)
    f_rtol = integ.rtol if filament_rtol is None else float(filament_rtol)
    f_atol = integ.atol if filament_atol is None else float(filament_atol)
    fparams, iparams = scene.packed()
    velocity = _Field(scene, include_filament, parallel)
    use_max = norm == "max"

    n_tr = y.shape[0]
    n_fil = fil.size
    kept_tr = np.empty((times.size, n_tr, 3))
    kept_fil = np.empty((times.size, fil_scene.n_beads, fil_scene.dim))
    kept_tr[0] = y
    kept_fil[0] = fil.reshape(fil_scene.n_beads, fil_scene.dim)
    close_total = np.zeros(n_tr, dtype=np.int64)
    close_step = np.zeros(n_tr, dtype=np.int64)
    fil_counters = np.zeros(N_COUNTERS, dtype=np.int64)
    n_steps = 0
    n_rejected = 0

    k = np.empty((7, n_tr, 3))
    y_stage = np.empty((n_tr, 3))
    y_new = np.empty((n_tr, 3))
    fil_work = np.empty(n_fil)
    fil_stage = np.empty((7, n_fil))
    dummy = np.zeros(n_tr, dtype=np.int64)

    start = time.perf_counter()
    t = t0
    velocity(t, fil, y, k[0], dummy)
    h = float(first_step)
    if h <= 0.0:
        h = _initial_step(y, k[0], rtol, atol)
    h = min(h, max_step)
    h_fil = integ.first_step
    status = STATUS_OK
    message = STATUS_MESSAGES[STATUS_OK]
    n_done = 1
    for idx in range(1, times.size):
        t_end = times[idx]
        while t < t_end and status == STATUS_OK:
            if n_steps + n_rejected >= max_steps:
                status = STATUS_MAX_STEPS
                message = f"tracers: exceeded max_steps = {max_steps}"
                break
            last = False
            h_try = min(h, max_step)
            # land exactly on t_end, never leaving a round-off-sized remainder
            if t + h_try >= t_end - 2.0 * min_step(t_end):
                h_try = t_end - t
                last = True
            if h_try < min_step(t):
                status = STATUS_STEP_COLLAPSE
                message = f"tracers: step size collapsed ({h_try:.3g}) at t = {t:.9g}"
                break
            # filament through the stage times, then the tracer stages
            fil_work[:] = fil
            h_f = h_fil
            t_prev = t
            close_step[:] = 0
            for s in range(1, 7):
                if s >= 5:
                    t_s = t_end if last else t + h_try
                else:
                    t_s = t + DP_NODES[s] * h_try
                if t_s > t_prev:
                    f_status, h_f, t_got = _advance_filament(
                        method.advance, fil_work, t_prev, t_s, h_f, f_rtol, f_atol, fparams,
                        iparams, integ.max_steps, fil_counters,
                    )  # fmt: skip
                    if f_status != STATUS_OK:
                        status = int(f_status)
                        message = (
                            f"filament ({method.name}): {STATUS_MESSAGES[int(f_status)]} "
                            f"at t = {t_got:.9g} inside the tracer step {t:.9g}..{t + h_try:.9g}"
                        )
                        break
                    t_prev = t_s
                fil_stage[s] = fil_work
                target = y_new if s == 6 else y_stage
                _stage_state(y, h_try, k, DP_MATRIX[s], s, target)
                velocity(t_s, fil_stage[s], target, k[s], close_step)
            if status != STATUS_OK:
                break
            err = _tracer_error(y, y_new, h_try, k, DP_ERROR, rtol, atol, use_max)
            if not (np.isfinite(err) and np.all(np.isfinite(y_new))):
                n_rejected += 1
                h = 0.2 * h_try
                continue
            fac = FAC_MAX if err == 0.0 else min(FAC_MAX, max(FAC_MIN, SAFETY * err**-DP_EXPONENT))
            if err <= 1.0:
                n_steps += 1
                t = t_end if last else t + h_try
                y[:] = y_new
                fil[:] = fil_stage[6]
                k[0] = k[6]
                close_total += close_step
                h_fil = h_f
                h = max(h, h_try * fac) if last else h_try * fac
            else:
                n_rejected += 1
                h = h_try * min(1.0, fac)
        if status != STATUS_OK:
            break
        kept_tr[idx] = y
        kept_fil[idx] = fil.reshape(fil_scene.n_beads, fil_scene.dim)
        n_done = idx + 1
    wall = time.perf_counter() - start

    counters = dict(
        zip(
            TRACER_COUNTER_NAMES,
            (n_steps, n_rejected, velocity.n_calls, velocity.n_pairs),
            strict=True,
        )
    )
    counters.update(
        {f"filament_{name}": int(c) for name, c in zip(COUNTER_NAMES, fil_counters, strict=True)}
    )
    result = AdvectionResult(
        scene=scene,
        times=times[:n_done],
        tracer_positions=kept_tr[:n_done],
        filament_positions=kept_fil[:n_done],
        close_encounters=close_total,
        counters=counters,
        wall_time_s=wall,
        status=status,
        message=message,
    )
    if status != STATUS_OK:
        result.extra.update(failure_time=float(t), failure_step=float(h))
        raise AdvectionError(message, result)
    return result


def _advance_filament(advance, y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
    """``advance`` the filament to ``t1``; returns ``(status, h_next, t_reached)``.

    The integrators' step loop can stop a few ulps short of ``t1`` (when
    ``t + h`` rounds below ``t1``) and then report a step-size collapse for
    the remaining ``~1e-18``. Over the short sub-intervals between tracer
    stage times this happens often; the state is then at ``t1`` to round-off,
    so it is accepted, keeping the step proposal from before the call.
    """
    status, h_next, t_got = advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)
    if status == STATUS_STEP_COLLAPSE and t1 - t_got < min_step(t_got):
        return STATUS_OK, h, t1
    return status, h_next, t_got


def _sample_schedule(t0, t1, sample_times) -> np.ndarray:
    if sample_times is None:
        return np.array([t0, t1]) if t1 > t0 else np.array([t0])
    s = np.asarray(sample_times, dtype=float).ravel()
    if not np.all(np.isfinite(s)):
        raise ValueError("`sample_times` contains non-finite values")
    if s.size and (s.min() < t0 or s.max() > t1):
        raise ValueError(f"`sample_times` must lie within [t0, t1] = [{t0}, {t1}]")
    if np.any(np.diff(s) <= 0):
        raise ValueError("`sample_times` must be strictly increasing")
    return np.unique(np.concatenate([[t0], s, [t1]]))


def _initial_step(y, f0, rtol, atol) -> float:
    """Hairer's first guess ``0.01 |y|/|f|`` in the scaled norm (capped by the caller)."""
    scale = atol + rtol * np.abs(y)
    d0 = np.sqrt(np.mean((y / scale) ** 2)) if y.size else 0.0
    d1 = np.sqrt(np.mean((f0 / scale) ** 2)) if y.size else 0.0
    if d0 < 1e-5 or d1 < 1e-5:
        return 1e-6
    return 0.01 * d0 / d1


# ----------------------------------------------------------------------------
# seeding
# ----------------------------------------------------------------------------


def filament_midpoint(positions: np.ndarray) -> np.ndarray:
    """Arc-length midpoint of a filament (N, dim) as a 3-vector.

    The middle bead for odd N, the mean of the two middle beads for even N.
    """
    arr = np.asarray(positions, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or arr.shape[0] < 1:
        raise ValueError(f"`positions` must have shape (N, 2|3), got {arr.shape}")
    n = arr.shape[0]
    mid = arr[n // 2] if n % 2 else 0.5 * (arr[n // 2 - 1] + arr[n // 2])
    out = np.zeros(3)
    out[: arr.shape[1]] = mid
    return out


def seed_rings(
    center,
    n_rings: int = 16,
    per_ring: int = 64,
    r_min: float = 0.01,
    r_max: float = 0.16,
    offset: float = 0.02,
) -> tuple[np.ndarray, np.ndarray]:
    """Tracers on concentric circles (paper Fig. 5A).

    ``n_rings`` circles of radii evenly spaced from ``r_min`` to ``r_max``
    [length], ``per_ring`` tracers each at angles ``2 pi j / per_ring``, in the
    plane parallel to x-y through ``center`` (2- or 3-vector, typically
    :func:`filament_midpoint`) shifted by ``offset`` along z. Returns
    ``(positions (n_rings * per_ring, 3), radius (n_rings * per_ring,))``, the
    radius being each tracer's initial ring radius (for colouring).
    """
    c = np.asarray(center, dtype=float).ravel()
    if c.size not in (2, 3) or not np.all(np.isfinite(c)):
        raise ValueError(f"`center` must be a finite 2- or 3-vector, got {center!r}")
    c3 = np.zeros(3)
    c3[: c.size] = c
    if int(n_rings) != n_rings or n_rings < 1:
        raise ValueError(f"`n_rings` must be a positive integer, got {n_rings!r}")
    if int(per_ring) != per_ring or per_ring < 1:
        raise ValueError(f"`per_ring` must be a positive integer, got {per_ring!r}")
    if not (0 <= r_min <= r_max) or (n_rings > 1 and not r_max > r_min):
        raise ValueError(f"need 0 <= r_min < r_max, got r_min = {r_min!r}, r_max = {r_max!r}")
    if not math.isfinite(offset):
        raise ValueError("`offset` must be finite")
    radii = np.linspace(r_min, r_max, int(n_rings))
    angles = 2.0 * np.pi * np.arange(int(per_ring)) / int(per_ring)
    r = np.repeat(radii, int(per_ring))
    phi = np.tile(angles, int(n_rings))
    positions = np.empty((r.size, 3))
    positions[:, 0] = c3[0] + r * np.cos(phi)
    positions[:, 1] = c3[1] + r * np.sin(phi)
    positions[:, 2] = c3[2] + offset
    return positions, r


# ----------------------------------------------------------------------------
# statistics (plain numpy)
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


@dataclass(frozen=True)
class SlopeFit:
    """Least-squares line ``log y = slope log q + intercept`` over ``q_min..q_max``.

    stderr: the ordinary least-squares standard error of the slope from the
    residuals. The MSD at successive q are strongly correlated (cumulative
    sums), so this understates the uncertainty; ``boot_stderr`` (NaN unless
    asked for) is the standard deviation of the slope over bootstrap
    resamples of the tracers, which treats tracers as independent.
    """

    slope: float
    stderr: float
    intercept: float
    q_min: int
    q_max: int
    n_points: int
    boot_stderr: float = float("nan")


def fit_loglog_slope(q: np.ndarray, values: np.ndarray) -> tuple[float, float, float]:
    """``(slope, stderr, intercept)`` of ``log(values)`` on ``log(q)`` by least squares."""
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


def msd_slope(
    rho: np.ndarray,
    q_min: int | None = None,
    q_max: int | None = None,
    *,
    n_boot: int = 0,
    seed: int = 0,
) -> SlopeFit:
    """Log-log slope of the MSD of ``rho`` (P+1, n, 3) over integer q in ``[q_min, q_max]``.

    Defaults ``q_min = max(1, P // 4)``, ``q_max = P`` (the upper three
    quarters of the range). Every integer q in the range is one point. Slope 1 is
    diffusion, 2 ballistic motion. ``n_boot > 0`` adds a bootstrap over
    tracers (``seed`` for its generator).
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
    boot = float("nan")
    if n_boot > 0:
        rng = np.random.default_rng(seed)
        sq = np.sum(r[lo : hi + 1] ** 2, axis=2)  # (q, n)
        n = sq.shape[1]
        slopes = np.empty(n_boot)
        for b in range(n_boot):
            pick = rng.integers(0, n, n)
            slopes[b] = fit_loglog_slope(q, sq[:, pick].mean(axis=1))[0]
        boot = float(np.std(slopes, ddof=1))
    return SlopeFit(slope, stderr, intercept, lo, hi, q.size, boot)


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


@dataclass(frozen=True)
class TailFit:
    """Maximum-likelihood fit of the tail of ``|X|`` above ``threshold``.

    kind 'exponential': ``P(|X| > x) ~ exp(-parameter x)`` (``parameter`` is
    the rate). kind 'power_law': ``P(|X| > x) ~ x^(-parameter)`` (the CCDF
    exponent is ``-parameter``; a PDF tail ``x^(-parameter - 1)``).
    stderr: asymptotic standard error ``parameter / sqrt(n_tail)`` (inverse
    Fisher information of the MLE).
    """

    kind: str
    parameter: float
    stderr: float
    threshold: float
    n_tail: int
    n_total: int


def _tail(samples, tail_fraction, threshold):
    x = np.abs(np.asarray(samples, dtype=float).ravel())
    x = x[np.isfinite(x)]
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


def fit_exponential_tail(
    samples: np.ndarray, tail_fraction: float = 0.1, threshold: float | None = None
) -> TailFit:
    """MLE rate of an exponential tail of ``|samples|``.

    Above the threshold ``u`` (the ``1 - tail_fraction`` order statistic, or
    given) the excesses ``|X| - u`` of an exponential tail are exponential with
    the same rate ``lambda`` (memorylessness); the MLE is
    ``lambda = k / sum(|X_i| - u)`` over the ``k`` samples above ``u``.
    """
    tail, u, n = _tail(samples, tail_fraction, threshold)
    excess = tail - u
    total = float(np.sum(excess))
    if total <= 0:
        raise ValueError("tail has no spread above the threshold")
    k = tail.size
    rate = k / total
    return TailFit("exponential", rate, rate / math.sqrt(k), u, k, n)


def fit_power_law_tail(
    samples: np.ndarray, tail_fraction: float = 0.1, threshold: float | None = None
) -> TailFit:
    """Hill estimator of the tail exponent ``alpha`` of ``|samples|``, ``P(|X|>x) ~ x^-alpha``.

    With ``u`` the threshold (the ``1 - tail_fraction`` order statistic, or
    given, > 0) and the ``k`` samples above it, ``alpha = k / sum(log(|X_i|/u))``,
    the MLE for a Pareto tail above ``u``. One estimate does not test the
    tail's form: for an exponential tail the Hill value grows roughly like
    ``lambda u`` with the threshold, for a power law it stays put, so compare
    a few ``tail_fraction`` values.
    """
    tail, u, n = _tail(samples, tail_fraction, threshold)
    if not u > 0:
        raise ValueError("power-law tail needs a positive threshold")
    total = float(np.sum(np.log(tail / u)))
    if total <= 0:
        raise ValueError("tail has no spread above the threshold")
    k = tail.size
    alpha = k / total
    return TailFit("power_law", alpha, alpha / math.sqrt(k), u, k, n)


def displacement_tail_fits(
    displacements: np.ndarray, tail_fraction: float = 0.1
) -> dict[str, dict[str, TailFit]]:
    """Both tail fits for each component of ``dX`` (..., 3): ``{'x': {'exponential': ..,
    'power_law': ..}, 'y': .., 'z': ..}``. The paper finds a power law (alpha ~ 3)
    in x and y and an exponential tail in z.
    """
    dx = np.asarray(displacements, dtype=float)
    out = {}
    for c, name in enumerate("xyz"[: dx.shape[-1]]):
        values = dx[..., c]
        out[name] = {
            "exponential": fit_exponential_tail(values, tail_fraction),
            "power_law": fit_power_law_tail(values, tail_fraction),
        }
    return out
