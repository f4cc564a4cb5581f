"""Advection of passive tracers together with the filament, and their seeding.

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
sensitivity of the tracer velocity to the bead positions. In the paper's
complex phase the filament's own trajectory is sensitive: at sigma = 0.75,
mubar = 6.7e7 a buckling event within one period amplifies filament
differences of 1e-9 to 1e-2, and the tracers follow, so single trajectories
agree across filament tolerances only up to such events; compare
statistics, not trajectories.

Step control
------------
Each tracer ``m`` has its own scaled error ``e_m``: the RMS over its three
components of ``err / (atol + rtol max(|X|, |X_new|))``. With ``norm='max'``
(the default) a step is good for a tracer when ``e_m <= 1``, so a single
tracer passing close to a bead is not averaged away by the others
(``norm='rms'`` accepts on the RMS over all tracers instead, which lets
single tracers exceed the tolerance).

Taking ``max_m e_m`` as the controller's input lets one tracer set the step
of all of them. At the paper's point (N = 256, 1024 tracers) the largest
error of a step is typically 3-100 times the median one, set by the one to
few tracers nearest the filament, and it jumps from step to step as
tracers pass beads and the filament buckles; the elementary controller then
rejected 30-45 % of all steps. So with ``substep_fraction = f > 0`` the
step of all tracers is controlled by ``e_ctrl``, the error of the tracer
ranked ``floor(f n) + 1`` from the top (``f = 0`` is the maximum), and after
a step with ``e_ctrl <= 1`` the at most ``floor(f n)`` tracers with
``e_m > 1`` are integrated again over that step alone (*sub-stepping*):
with their own adaptive steps under the maximum norm, the filament
re-advanced through their stage times from its state at the start of the
step. Every tracer's local error per step is still within the tolerance;
what changes is that a close encounter costs one tracer's work, not
everyone's. The sub-stepped tracers see a filament re-integrated with a
different step sequence, which agrees with the main one to the filament's
tolerance; at the step's end they rejoin the main filament (their next
first stage is re-evaluated with it).

The step-size proposal (``controller``) is ``'predictive'`` by default:
after an accepted step the smaller of the elementary proposal
``0.9 e^(-1/5)`` and Gustafsson's predictive one, which uses the error
ratio of the last two accepted steps, and no growth right after a
rejection (:func:`filsim.integrate._common.accepted_step_factor`, as in the
filament integrators); ``'standard'`` is the elementary proposal alone.

Cost per accepted tracer step: 6 velocity evaluations (``n_tracers x N``
pair interactions each, the dominant cost for the paper's 1024 x 256) and 5
``advance`` calls for the filament (each at least one stiff step, restarting
from the step-size proposal of the previous call); a sub-step costs 6
evaluations of the few tracers it carries and 5 more ``advance`` calls. A
fully coupled Rosenbrock method on the combined system was not chosen: it
would need the dense ``3 n_tracers x dim N`` block ``d U / d R_i`` (forces'
Jacobian times ``G``, plus ``dG/dR``) and a linear solve with it at every
stage, to treat implicitly a tracer block that is not stiff; and its error
control would mix bead and tracer tolerances.

Seeding
-------
:func:`seed_rings` places tracers on concentric circles about the filament
midpoint in a plane ``z = offset`` parallel to the filament's plane (paper
Fig. 5A).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..integrate import COUNTER_NAMES, N_COUNTERS, STATUS_MESSAGES, STATUS_OK, get_method
from ..integrate._common import (
    ERR_FLOOR,
    FAC_MIN,
    SAFETY,
    STATUS_MAX_STEPS,
    STATUS_STEP_COLLAPSE,
    accepted_step_factor,
    min_step,
    step_factor,
)
from ..scene import Scene
from .velocity import _as_points, _Field, _filament_flat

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

CONTROLLERS = ("predictive", "standard")
NORMS = ("max", "rms")

# n_steps/n_rejected: steps of all tracers; n_substeps/n_subrejected: the steps of the
# sub-stepped tracers; n_substepped: (tracer, step) pairs sub-stepped; n_velocity: velocity
# evaluations (any number of tracers); n_pairs: tracer-bead pairs evaluated (all of them).
TRACER_COUNTER_NAMES = (
    "n_steps",
    "n_rejected",
    "n_substeps",
    "n_subrejected",
    "n_substepped",
    "n_velocity",
    "n_pairs",
)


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
def _tracer_errors(y, y_new, h, k, weights, rtol, atol, out):
    """Per tracer (n,): RMS over the 3 components of ``h sum_j weights[j] k[j]`` scaled by
    ``atol + rtol max(|y|, |y_new|)`` (the embedded error estimate, dimensionless)."""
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
        out[m] = np.sqrt(acc / 3.0)


def control_error(errors: np.ndarray, norm: str = "max", n_allowed: int = 0) -> float:
    """The error the step controller sees, from per-tracer errors (n,).

    ``norm='rms'``: the RMS over tracers. ``norm='max'``: the largest error
    once the ``n_allowed`` largest are set aside (the ``n_allowed + 1``-th
    largest; ``n_allowed = 0`` is the maximum). Non-finite errors give inf.
    """
    e = np.asarray(errors, dtype=float)
    if e.size == 0:
        return 0.0
    if not np.all(np.isfinite(e)):
        return math.inf
    if norm == "rms":
        return float(np.sqrt(np.mean(e * e)))
    rank = e.size - 1 - min(int(n_allowed), e.size - 1)
    if rank == e.size - 1:
        return float(e.max())
    return float(np.partition(e, rank)[rank])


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
    (``TRACER_COUNTER_NAMES``; ``n_velocity`` and ``n_pairs`` include rejected
    steps and sub-steps) and the filament integrator's counters prefixed
    ``filament_`` (sub-steps included).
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


class _Filament:
    """The filament's integrator with its tolerances and counters (``advance`` to a time)."""

    def __init__(self, scene: Scene, rtol: float, atol: float):
        self.method = get_method(scene.integrator.method)
        self.rtol = float(rtol)
        self.atol = float(atol)
        self.fparams, self.iparams = scene.packed()
        self.max_steps = scene.integrator.max_steps
        self.counters = np.zeros(N_COUNTERS, dtype=np.int64)

    def advance(self, y, t0, t1, h):
        """``advance`` ``y`` in place to ``t1``; returns ``(status, h_next, t_reached)``.

        The integrators' step loop can stop a few ulps short of ``t1`` (when
        ``t + h`` rounds below ``t1``) and then report a step-size collapse
        for the remaining ``~1e-18``. Over the short sub-intervals between
        tracer stage times this happens often; the state is then at ``t1``
        to round-off, so it is accepted, keeping the step proposal from
        before the call.
        """
        status, h_next, t_got = self.method.advance(
            y, t0, t1, h, self.rtol, self.atol, self.fparams, self.iparams, self.max_steps,
            self.counters,
        )  # fmt: skip
        if status == STATUS_STEP_COLLAPSE and t1 - t_got < min_step(t_got):
            return STATUS_OK, h, t1
        return status, h_next, t_got


class _Stages:
    """Buffers for one set of tracers and one Dormand-Prince attempt on them."""

    def __init__(self, n_tracers: int, n_filament: int):
        self.k = np.empty((7, n_tracers, 3))
        self.y_stage = np.empty((n_tracers, 3))
        self.y_new = np.empty((n_tracers, 3))
        self.errors = np.empty(n_tracers)
        self.fil_work = np.empty(n_filament)
        self.fil_stage = np.empty((7, n_filament))
        self.close = np.zeros(n_tracers, dtype=np.int64)


@dataclass
class _Control:
    """Step-size controller state of one set of tracers."""

    h: float
    h_fil: float
    h_prev: float = 0.0
    err_prev: float = 1.0
    rejected_last: bool = False


class _Advector:
    """The step loop: accepts, rejects and sub-steps (module docstring, "Step control")."""

    def __init__(self, velocity, filament, rtol, atol, norm, controller, max_step, max_steps):
        self.velocity = velocity
        self.filament = filament
        self.rtol = float(rtol)
        self.atol = float(atol)
        self.norm = norm
        self.predictive = controller == "predictive"
        self.max_step = float(max_step)
        self.max_steps = int(max_steps)
        # steps, rejected, sub-steps, sub-rejected, sub-stepped tracer-steps
        self.counts = [0, 0, 0, 0, 0]

    def _attempt(self, st: _Stages, y, fil, t, h, t_new, h_fil):
        """One step of ``h`` from ``t`` (``st.k[0]`` holds the velocity at ``t``).

        The filament goes from ``fil`` through the stage times into
        ``st.fil_stage``; fills ``st.y_new``, ``st.errors`` and ``st.close``.
        Returns ``(status, message, h_fil_next)``.
        """
        st.fil_work[:] = fil
        st.close[:] = 0
        t_prev = t
        for s in range(1, 7):
            t_s = t_new if s >= 5 else t + DP_NODES[s] * h
            if t_s > t_prev:
                status, h_fil, t_got = self.filament.advance(st.fil_work, t_prev, t_s, h_fil)
                if status != STATUS_OK:
                    message = (
                        f"filament ({self.filament.method.name}): {STATUS_MESSAGES[int(status)]} "
                        f"at t = {t_got:.9g} inside the tracer step {t:.9g}..{t_new:.9g}"
                    )
                    return int(status), message, h_fil
                t_prev = t_s
            st.fil_stage[s] = st.fil_work
            target = st.y_new if s == 6 else st.y_stage
            _stage_state(y, h, st.k, DP_MATRIX[s], s, target)
            self.velocity(t_s, st.fil_stage[s], target, st.k[s], st.close)
        _tracer_errors(y, st.y_new, h, st.k, DP_ERROR, self.rtol, self.atol, st.errors)
        return STATUS_OK, "", h_fil

    def integrate(self, st, y, fil, t, t_end, ctl, n_allowed, close_total, sub=False):
        """Advance ``y`` (n, 3) and ``fil`` in place from ``t`` to ``t_end``.

        ``st.k[0]`` holds the velocity at ``(t, y, fil)`` on entry and at
        ``t_end`` on return; ``ctl`` carries the step proposal between calls;
        ``close_total`` (n,) collects the close encounters of accepted steps.
        ``n_allowed`` tracers per step may be sub-stepped. Returns
        ``(t_reached, status, message)``.
        """
        i_step, i_rej = (2, 3) if sub else (0, 1)
        while t < t_end:
            if sum(self.counts[:4]) >= self.max_steps:
                return t, STATUS_MAX_STEPS, f"tracers: exceeded max_steps = {self.max_steps}"
            h_try = min(ctl.h, self.max_step)
            # land exactly on t_end, never leaving a round-off-sized remainder
            last = t + h_try >= t_end - 2.0 * min_step(t_end)
            if last:
                h_try = t_end - t
            if h_try < min_step(t):
                message = f"tracers: step size collapsed ({h_try:.3g}) at t = {t:.9g}"
                return t, STATUS_STEP_COLLAPSE, message
            t_new = t_end if last else t + h_try
            status, message, h_fil = self._attempt(st, y, fil, t, h_try, t_new, ctl.h_fil)
            if status != STATUS_OK:
                return t, status, message
            finite = bool(np.all(np.isfinite(st.y_new)))
            err = control_error(st.errors, self.norm, n_allowed) if finite else math.inf
            if not math.isfinite(err):
                self.counts[i_rej] += 1
                ctl.h = 0.2 * h_try
                ctl.rejected_last = True
                continue
            if err > 1.0:
                self.counts[i_rej] += 1
                ctl.h = h_try * min(1.0, step_factor(err, DP_EXPONENT))
                ctl.rejected_last = True
                continue
            if n_allowed > 0:
                failing = np.flatnonzero(st.errors > 1.0)
                if failing.size:
                    status, message = self._substep(st, failing, y, fil, t, t_new, h_try, ctl)
                    if status != STATUS_OK:
                        return t, status, message
            self.counts[i_step] += 1
            fac = step_factor(err, DP_EXPONENT)
            if self.predictive:
                fac = accepted_step_factor(
                    fac, err, ctl.err_prev, h_try, ctl.h_prev, ctl.rejected_last, DP_EXPONENT
                )
            ctl.h_prev = h_try
            ctl.err_prev = max(err, ERR_FLOOR)
            ctl.rejected_last = False
            # a step cut short to land on t_end says nothing about the next one
            ctl.h = max(ctl.h, h_try * fac) if last else h_try * fac
            ctl.h_fil = h_fil
            t = t_new
            y[:] = st.y_new
            fil[:] = st.fil_stage[6]
            st.k[0] = st.k[6]
            close_total += st.close
        return t, STATUS_OK, ""

    def _substep(self, st, failing, y, fil, t, t_new, h_try, ctl):
        """Integrate the tracers ``failing`` again over ``[t, t_new]`` on their own.

        Their results replace theirs in ``st`` (positions, close encounters,
        and the velocity at ``t_new``, evaluated with the main filament).
        """
        self.counts[4] += failing.size
        sub = _Stages(failing.size, fil.size)
        ys = np.ascontiguousarray(y[failing])
        sub.k[0] = st.k[0][failing]
        fil_sub = fil.copy()
        worst = float(st.errors[failing].max())
        h0 = h_try * max(FAC_MIN, min(1.0, SAFETY * worst**-DP_EXPONENT))
        sub_ctl = _Control(h=h0, h_fil=ctl.h_fil)
        close = np.zeros(failing.size, dtype=np.int64)
        t_got, status, message = self.integrate(sub, ys, fil_sub, t, t_new, sub_ctl, 0, close, True)
        if status != STATUS_OK:
            return status, f"{message} (sub-stepping {failing.size} tracers)"
        st.y_new[failing] = ys
        st.close[failing] = close
        k_end = np.empty_like(ys)
        self.velocity(t_new, st.fil_stage[6], ys, k_end, np.zeros(failing.size, dtype=np.int64))
        st.k[6][failing] = k_end
        return STATUS_OK, ""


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
    controller: str = "predictive",
    substep_fraction: float = 0.0,
) -> AdvectionResult:
    """Advect tracers (n, 3) in the flow of the filament (N, dim) from ``t0`` to ``t1``.

    Scheme, order, step control and cost: module docstring. ``rtol``,
    ``atol`` [length] control the tracer error (``norm`` 'max': every
    tracer's error, or 'rms' over all tracers); ``filament_rtol`` and
    ``filament_atol`` (default: the scene's integrator tolerances) the
    filament's, integrated with ``scene.integrator.method``.
    ``sample_times`` (increasing, within [t0, t1], default ``[t0, t1]``) are
    hit exactly; ``t0`` and ``t1`` are always included. ``max_step`` bounds
    the tracer step (default T/16). ``controller``: 'predictive' or
    'standard'. ``substep_fraction`` in [0, 1): the fraction of tracers per
    step that may be sub-stepped instead of shrinking everyone's step (needs
    ``norm='max'``). ``include_filament=False`` leaves out the filament's
    flow (tracers then follow the background shear; the filament is still
    evolved and recorded). ``parallel`` as in
    :func:`filsim.mixing.velocity.tracer_velocity`. The result's
    ``extra['next_step']`` is the step proposal at ``t1`` (a ``first_step``
    for a continuation). Raises
    :class:`AdvectionError` carrying the partial result on failure.
    """
    fil_scene = scene.filament
    t0 = float(t0)
    t1 = float(t1)
    if not (math.isfinite(t0) and math.isfinite(t1)) or not t1 >= t0:
        raise ValueError(f"need finite t0 <= t1, got t0 = {t0!r}, t1 = {t1!r}")
    if not (rtol > 0 and atol > 0):
        raise ValueError("`rtol` and `atol` must be positive")
    if norm not in NORMS:
        raise ValueError(f"`norm` = {norm!r}: must be 'max' or 'rms'")
    if controller not in CONTROLLERS:
        raise ValueError(f"`controller` = {controller!r}: must be one of {CONTROLLERS}")
    if not 0.0 <= float(substep_fraction) < 1.0:
        raise ValueError(f"`substep_fraction` = {substep_fraction!r}: must be in [0, 1)")
    if substep_fraction > 0 and norm != "max":
        raise ValueError("`substep_fraction` > 0 needs norm = 'max' (a per-tracer acceptance)")
    fil = _filament_flat(scene, filament_positions0)
    y = _as_points(tracer_positions0, "tracer_positions0").copy()
    if not np.all(np.isfinite(y)):
        raise ValueError("`tracer_positions0` contains non-finite values")
    times = _sample_schedule(t0, t1, sample_times)
    if max_step is None:
        max_step = scene.derived().period / 16.0
    if not max_step > 0:
        raise ValueError("`max_step` must be positive")

    integ = scene.integrator
    filament = _Filament(
        scene,
        integ.rtol if filament_rtol is None else float(filament_rtol),
        integ.atol if filament_atol is None else float(filament_atol),
    )
    velocity = _Field(scene, include_filament, parallel)
    stepper = _Advector(velocity, filament, rtol, atol, norm, controller, max_step, max_steps)
    n_tr = y.shape[0]
    n_allowed = int(math.floor(float(substep_fraction) * n_tr))

    kept_tr = np.empty((times.size, n_tr, 3))
    kept_fil = np.empty((times.size, fil_scene.n_beads, fil_scene.dim))
    kept_tr[0] = y
    kept_fil[0] = fil.reshape(fil_scene.n_beads, fil_scene.dim)
    close_total = np.zeros(n_tr, dtype=np.int64)
    st = _Stages(n_tr, fil.size)

    start = time.perf_counter()
    velocity(t0, fil, y, st.k[0], np.zeros(n_tr, dtype=np.int64))
    h = float(first_step)
    if h <= 0.0:
        h = _initial_step(y, st.k[0], rtol, atol)
    ctl = _Control(h=min(h, max_step), h_fil=integ.first_step)
    t = t0
    status, message = STATUS_OK, STATUS_MESSAGES[STATUS_OK]
    n_done = 1
    for idx in range(1, times.size):
        t, status, why = stepper.integrate(st, y, fil, t, times[idx], ctl, n_allowed, close_total)
        if status != STATUS_OK:
            message = why or STATUS_MESSAGES.get(status, str(status))
            break
        kept_tr[idx] = y
        kept_fil[idx] = fil.reshape(fil_scene.n_beads, fil_scene.dim)
        n_done = idx + 1
    wall = time.perf_counter() - start

    values = (*stepper.counts, velocity.n_calls, velocity.n_pairs)
    counters = dict(zip(TRACER_COUNTER_NAMES, (int(v) for v in values), strict=True))
    counters.update(
        {
            f"filament_{name}": int(c)
            for name, c in zip(COUNTER_NAMES, filament.counters, strict=True)
        }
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
    result.extra["next_step"] = float(ctl.h)
    if status != STATUS_OK:
        result.extra.update(failure_time=float(t), failure_step=float(ctl.h))
        raise AdvectionError(message, result)
    return result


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
