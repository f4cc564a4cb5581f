"""What accuracy costs: work-precision, spatial and stiffness studies.

All studies start from a *buckled* state (a few periods of the scene run
with a tight tolerance), because the straight initial filament makes the
first periods unrepresentatively easy.

Error is measured at ``T/2`` (the end of the tension half period) as the
largest bead displacement from a tight reference, in length units. At the
period end ``T`` the compression half period amplifies any perturbation (by
about 1e5 at mubar 3.35e5, 1e9 at 3.35e6), so the pointwise state at ``T``
is not a fair judge of an integrator; :func:`amplification` measures that
factor so the reports can show it. Wall times are medians over repeats after
a warm-up call (compilation excluded), for a whole period (``[0, T/2]`` then
``[T/2, T]``), and so are the thread's CPU times next to them: on a machine
that others share, the wall time counts the time the process waits for a
core, the CPU time does not (it still shares the core's caches and, with
simultaneous multithreading, its execution units).

Methods whose probed cost per period exceeds ``budget_s`` are skipped and
recorded as such (the explicit method at small mubar would take many
minutes per period).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..initial import initial_positions
from ..integrate import COUNTER_NAMES, N_COUNTERS, STATUS_OK, Method, get_method
from ..scene import NONLOCAL_METHODS, Scene
from ._common import (  # noqa: F401  (part of this module's interface)
    COORDINATES,
    NONLOCAL_REFERENCE_METHOD,
    REFERENCE_METHOD,
    REFERENCE_TOL,
    STUDY_SUMMARIES,
    _bench_attrs,
    _complete,
    buckled_state,
    reference_method,
)


def method_allowed(name: str, scene: Scene) -> bool:
    """Whether ``name`` is valid for ``scene`` (non-local drag: W-method or explicit only)."""
    return scene.fluid.drag != "rotne_prager" or name in NONLOCAL_METHODS


def variant_methods() -> dict[str, Method]:
    """The NDF and Radau kernels with one of their choices undone, for the benchmarks.

    Each name is the method's and the option (``filsim.integrate.bdf.OPT_*``,
    ``filsim.integrate.radau.OPT_*``): ``ndf_band_lu`` (the pivoted banded
    LU instead of the block LU), ``ndf_two_iterations`` (no remembered
    contraction rate), ``ndf_keep_matrix`` (the factorisation kept while
    ``h / alpha_k`` is unchanged), ``ndf_hold_step`` (the step changed only
    after ``k + 1`` equal steps or a rejection), ``ndf_restart`` (order 1 at
    every call), ``radau_jac_at_start`` (the Jacobian at the step's start).
    """
    from ..integrate import METHODS, bdf, radau
    from ..integrate import _ndf_variant as ndf_variant
    from ..integrate import _radau_variant as radau_variant

    ndf = METHODS["ndf"]
    out = {}
    for suffix, option in [
        ("band_lu", bdf.OPT_BAND_LU),
        ("two_iterations", bdf.OPT_TWO_ITERATIONS),
        ("keep_matrix", bdf.OPT_KEEP_MATRIX),
        ("hold_step", bdf.OPT_HOLD_STEP),
        ("restart", bdf.OPT_RESTART),
    ]:
        name = f"ndf_{suffix}"
        out[name] = Method(
            name, ndf.order, True, f"ndf with {suffix}", ndf_variant(option), ndf.new_history
        )
    rad = METHODS["radau"]
    out["radau_jac_at_start"] = Method(
        "radau_jac_at_start",
        rad.order,
        True,
        "radau with the Jacobian at the step's start",
        radau_variant(radau.OPT_JAC_AT_START),
    )
    return out


def all_methods() -> dict[str, Method]:
    """Every integrator the studies can compare: the registry, the option variants of
    :func:`variant_methods` and scipy's."""
    from ..integrate import METHODS

    methods = dict(METHODS)
    methods.update(variant_methods())
    try:
        from ..integrate.scipy_ivp import bench_methods

        methods.update(bench_methods())
    except ImportError:  # scipy adapters are optional for the product
        pass
    return methods


def _method(name: str) -> Method:
    methods = all_methods()
    if name not in methods:
        raise ValueError(f"unknown bench method {name!r}; choose from {sorted(methods)}")
    return methods[name]


@dataclass
class Timing:
    """Outcome of integrating one interval set with one method and tolerance."""

    states: list[np.ndarray]  # state at each requested time (flat)
    wall_s: float  # median wall time of the repeats [s]
    wall_min_s: float
    counters: dict[str, int]
    status: int
    cpu_s: float = np.nan  # median CPU time of this thread over the repeats [s]
    cpu_min_s: float = np.nan


def integrate_to(
    method: Method,
    scene: Scene,
    y0: np.ndarray,
    times: Sequence[float],
    tol: float,
    repeats: int = 1,
    max_steps: int = 50_000_000,
) -> Timing:
    """Integrate from ``times[0]`` through each later time; time the whole chain."""
    fparams, iparams = scene.packed()
    walls = []
    cpus = []
    for _ in range(max(repeats, 1)):
        y = np.array(y0, dtype=float).ravel()
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        # a multistep method goes on from one interval to the next, as in a run
        extra = (method.new_history(y.size),) if method.new_history else ()
        states = []
        h = 0.0
        status = STATUS_OK
        start = time.perf_counter()
        start_cpu = time.thread_time()
        for t0, t1 in zip(times[:-1], times[1:], strict=True):
            status, h, _ = method.advance(
                y, t0, t1, h, tol, tol, fparams, iparams, max_steps, counters, *extra
            )
            if status != STATUS_OK:
                break
            states.append(y.copy())
        cpus.append(time.thread_time() - start_cpu)
        walls.append(time.perf_counter() - start)
        if status != STATUS_OK:
            break
    return Timing(
        states=states,
        wall_s=float(np.median(walls)),
        wall_min_s=float(np.min(walls)),
        counters=dict(zip(COUNTER_NAMES, (int(c) for c in counters), strict=True)),
        status=int(status),
        cpu_s=float(np.median(cpus)),
        cpu_min_s=float(np.min(cpus)),
    )


def amplification(scene: Scene, y0: np.ndarray, size: float = 1e-8, seed: int = 0) -> dict:
    """Growth of a small random perturbation over [0, T/2] and [0, T].

    Both trajectories use the reference method and tolerance; the factor is
    ``max|dy(t)| / max|dy(0)|``.
    """
    period = scene.derived().period
    rng = np.random.default_rng(seed)
    delta = size * rng.standard_normal(np.size(y0))
    method = get_method(reference_method(scene))
    times = [0.0, period / 2, period]
    base = integrate_to(method, scene, y0, times, REFERENCE_TOL)
    pert = integrate_to(method, scene, np.ravel(y0) + delta, times, REFERENCE_TOL)
    d0 = np.abs(delta).max()
    return {
        "half": float(np.abs(pert.states[0] - base.states[0]).max() / d0),
        "period": float(np.abs(pert.states[1] - base.states[1]).max() / d0),
    }


def probe_cost(method: Method, scene: Scene, y0: np.ndarray, tol: float, fraction=0.05) -> float:
    """Wall time per period extrapolated from a run over ``fraction`` of a period."""
    period = scene.derived().period
    integrate_to(method, scene, y0, [0.0, 1e-6 * period], tol)  # compile, warm caches
    run = integrate_to(method, scene, y0, [0.0, fraction * period], tol)
    return run.wall_s / fraction


def work_precision(
    scenes: dict[str, Scene],
    methods: Sequence[str],
    tolerances: Sequence[float],
    *,
    warm_periods: dict[str, int] | int = 3,
    repeats: int = 3,
    budget_s: float = 60.0,
    method_tolerances: dict[str, Sequence[float]] | None = None,
    single_run_s: float = 5.0,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Error at T/2 and T, wall time per period and counters, per case, method and tolerance.

    ``warm_periods`` (per case or one for all) is the number of periods run
    before the measured one: 0 starts from the scene's perturbed straight
    filament, more from a buckled state. ``method_tolerances`` restricts a
    method to some of the tolerances (the explicit method's cost does not
    depend on them); a run longer than ``single_run_s`` is timed once.
    """
    method_tolerances = method_tolerances or {}
    say = progress or (lambda msg: None)
    cases = list(scenes)
    shape = (len(cases), len(methods), len(tolerances))
    err_half = np.full(shape, np.nan)
    err_period = np.full(shape, np.nan)
    wall = np.full(shape, np.nan)
    wall_min = np.full(shape, np.nan)
    cpu = np.full(shape, np.nan)
    cpu_min = np.full(shape, np.nan)
    status = np.full(shape, -1, dtype=np.int64)
    probed = np.full(shape[:2], np.nan)
    counters = {name: np.full(shape, -1, dtype=np.int64) for name in COUNTER_NAMES}
    amp_half = np.full(len(cases), np.nan)
    amp_period = np.full(len(cases), np.nan)
    ref_check = np.full(len(cases), np.nan)
    mubar = np.array([scenes[c].derived().mubar for c in cases])
    skipped: list[str] = []
    ref_names: list[str] = []
    for ci, case in enumerate(cases):
        scene = scenes[case]
        period = scene.derived().period
        warm = warm_periods[case] if isinstance(warm_periods, dict) else warm_periods
        y0 = buckled_state(scene, warm).ravel()
        times = [0.0, period / 2, period]
        ref_method = get_method(reference_method(scene))
        ref_names.append(ref_method.name)
        say(f"[{case}] reference ({ref_method.name}, tol {REFERENCE_TOL:g})")
        ref = integrate_to(ref_method, scene, y0, times, REFERENCE_TOL)
        # the reference's own error, judged against a 10x looser run of itself
        looser = integrate_to(ref_method, scene, y0, times, 10 * REFERENCE_TOL)
        ref_check[ci] = float(np.abs(looser.states[0] - ref.states[0]).max())
        amp = amplification(scene, y0)
        amp_half[ci], amp_period[ci] = amp["half"], amp["period"]
        for mi, name in enumerate(methods):
            if not method_allowed(name, scene):
                skipped.append(f"{case}:{name} (not valid with {scene.fluid.drag} drag)")
                continue
            method = _method(name)
            cost = probe_cost(method, scene, y0, max(tolerances))
            probed[ci, mi] = cost
            if cost > budget_s:
                skipped.append(f"{case}:{name} (probed {cost:.3g} s/period > {budget_s:g} s)")
                say(f"[{case}] skip {name}: probed {cost:.3g} s per period")
                continue
            for ti, tol in enumerate(tolerances):
                allowed = method_tolerances.get(name)
                if allowed is not None and not any(np.isclose(tol, a) for a in allowed):
                    continue
                run = integrate_to(method, scene, y0, times, tol, repeats=1)  # warm-up
                if run.status == STATUS_OK and repeats > 1 and run.wall_s < single_run_s:
                    run = integrate_to(method, scene, y0, times, tol, repeats=repeats)
                status[ci, mi, ti] = run.status
                for key, val in run.counters.items():
                    counters[key][ci, mi, ti] = val
                if run.status != STATUS_OK:
                    say(f"[{case}] {name} tol {tol:g}: failed with status {run.status}")
                    continue
                err_half[ci, mi, ti] = np.abs(run.states[0] - ref.states[0]).max()
                err_period[ci, mi, ti] = np.abs(run.states[1] - ref.states[1]).max()
                wall[ci, mi, ti] = run.wall_s
                wall_min[ci, mi, ti] = run.wall_min_s
                cpu[ci, mi, ti] = run.cpu_s
                cpu_min[ci, mi, ti] = run.cpu_min_s
                say(
                    f"[{case}] {name:12s} tol {tol:8.1e}: err(T/2) {err_half[ci, mi, ti]:9.3e} "
                    f"wall/period {run.wall_s * 1e3:9.3f} ms cpu {run.cpu_s * 1e3:9.3f} ms "
                    f"steps {run.counters['n_steps']}"
                )
    dims = ("case", "method", "tol")
    data_vars = {
        "error_half": (dims, err_half, {"units": "length", "long_name": "max bead error at T/2"}),
        "error_period": (dims, err_period, {"units": "length", "long_name": "max bead error at T"}),
        "wall_time": (dims, wall, {"units": "s", "long_name": "median wall time per period"}),
        "wall_time_min": (dims, wall_min, {"units": "s", "long_name": "min wall time per period"}),
        "cpu_time": (dims, cpu, {"units": "s", "long_name": "median CPU time per period"}),
        "cpu_time_min": (dims, cpu_min, {"units": "s", "long_name": "min CPU time per period"}),
        "status": (dims, status, {"long_name": "integrator status (0 ok, -1 not run)"}),
        "amplification_half": (
            ("case",),
            amp_half,
            {"units": "1", "long_name": "growth of a perturbation over [0, T/2]"},
        ),
        "amplification_period": (
            ("case",),
            amp_period,
            {"units": "1", "long_name": "growth of a perturbation over [0, T]"},
        ),
        "probed_wall_time": (
            ("case", "method"),
            probed,
            {
                "units": "s",
                "long_name": "wall time per period extrapolated from 5 % of a period at the "
                "loosest tolerance (also for methods skipped by the budget)",
            },
        ),
        "reference_error": (
            ("case",),
            ref_check,
            {"units": "length", "long_name": "reference vs 10x looser reference at T/2"},
        ),
    }
    for key, arr in counters.items():
        data_vars[key] = (dims, arr, {"long_name": f"integrator counter {key} per period"})
    ds = xr.Dataset(
        data_vars,
        coords={
            "case": cases,
            "method": list(methods),
            "tol": ("tol", np.asarray(tolerances, dtype=float), {"long_name": "rtol = atol"}),
            "mubar": ("case", mubar),
            "n_beads": ("case", np.array([scenes[c].filament.n_beads for c in cases])),
            "drag": ("case", [scenes[c].fluid.drag for c in cases]),
            "reference_method": ("case", ref_names),
            "warm_periods": (
                "case",
                np.array(
                    [
                        warm_periods[c] if isinstance(warm_periods, dict) else warm_periods
                        for c in cases
                    ]
                ),
            ),
        },
    )
    ds.attrs.update(_bench_attrs(scenes, repeats, budget_s, "work_precision"))
    ds.attrs["skipped"] = "; ".join(skipped) or "none"
    return _complete(ds)


def spatial_study(
    scene: Scene,
    n_beads: Sequence[int],
    tol: float,
    *,
    methods: Sequence[str] | None = None,
    repeats: int = 3,
    reference: str | None = None,
    reference_max_beads: int | None = None,
    fit_min_beads: int = 64,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Theta after one period from the perturbed straight state, and cost per period, vs N.

    One row per method (default: the scene's own), each with its error at
    ``T/2`` and ``T`` against the tight reference at the same N (``reference``:
    its method, by default :func:`reference_method`; none above
    ``reference_max_beads``). Theta comes from the reference too
    (``theta_reference``): it is the angle of the top bond, where the error
    of a 1e-6 run gathers, and at ``T`` it differs between methods at that
    tolerance by more than between resolutions. The bead diameter is scaled
    with the bond length (``d/a`` fixed) so that the drag per unit length,
    and hence the continuum limit, stays the same. ``cost_exponent`` is the
    slope of log CPU time against log N from ``fit_min_beads`` up.
    """
    from ..shape import contour_length, theta

    say = progress or (lambda msg: None)
    methods = list(methods) if methods else [scene.integrator.method]
    shape = (len(methods), len(n_beads))
    thetas = np.full(shape, np.nan)
    walls = np.full(shape, np.nan)
    cpus = np.full(shape, np.nan)
    steps = np.full(shape, -1, dtype=np.int64)
    rejected = np.full(shape, -1, dtype=np.int64)
    lengths = np.full(shape, np.nan)
    err_half = np.full(shape, np.nan)
    err_period = np.full(shape, np.nan)
    theta_ref = np.full(len(n_beads), np.nan)
    for ni, n in enumerate(n_beads):
        sc = scene.at_resolution(n)
        y0 = initial_positions(sc).ravel()
        period = sc.derived().period
        times = [0.0, period / 2, period]
        ref_states: list[np.ndarray] = []
        if reference_max_beads is None or n <= reference_max_beads:
            ref_method = get_method(reference or reference_method(sc))
            ref_states = integrate_to(ref_method, sc, y0, times, REFERENCE_TOL).states
        if len(ref_states) == 2:
            theta_ref[ni] = theta(ref_states[1].reshape(n, sc.filament.dim))
        say(f"reference N = {n:5d}: Theta(T) = {theta_ref[ni]:+.6f}")
        for mi, name in enumerate(methods):
            method = _method(name)
            integrate_to(method, sc, y0, [0.0, 1e-6 * period], tol)  # compile
            run = integrate_to(method, sc, y0, times, tol, repeats=repeats)
            if len(run.states) == 2:
                end = run.states[-1].reshape(n, sc.filament.dim)
                thetas[mi, ni] = theta(end)
                lengths[mi, ni] = contour_length(end)
                if len(ref_states) == 2:
                    err_half[mi, ni] = np.abs(run.states[0] - ref_states[0]).max()
                    err_period[mi, ni] = np.abs(run.states[1] - ref_states[1]).max()
            walls[mi, ni] = run.wall_s
            cpus[mi, ni] = run.cpu_s
            steps[mi, ni] = run.counters["n_steps"]
            rejected[mi, ni] = run.counters["n_rejected"]
            say(
                f"{name} N = {n:5d}: {run.wall_s * 1e3:.2f} ms/period (cpu "
                f"{run.cpu_s * 1e3:.2f} ms), {steps[mi, ni]} steps, "
                f"error at T/2 {err_half[mi, ni]:.2e}"
            )
    fitted = np.asarray(n_beads) >= fit_min_beads
    exponents = np.full(len(methods), np.nan)
    for mi in range(len(methods)):
        ok = fitted & np.isfinite(cpus[mi])
        if ok.sum() >= 2:
            exponents[mi] = np.polyfit(np.log(np.asarray(n_beads)[ok]), np.log(cpus[mi, ok]), 1)[0]
    dims = ("method", "n_beads")
    ds = xr.Dataset(
        {
            "theta_reference": (
                "n_beads",
                theta_ref,
                {"units": "rad", "long_name": "Theta at t = T of the tight reference"},
            ),
            "theta": (dims, thetas, {"units": "rad", "long_name": "Theta at t = T"}),
            "error_half": (
                dims,
                err_half,
                {"units": "length", "long_name": "max bead error at T/2 against the reference"},
            ),
            "error_period": (
                dims,
                err_period,
                {"units": "length", "long_name": "max bead error at T against the reference"},
            ),
            "wall_time": (dims, walls, {"units": "s", "long_name": "wall time per period"}),
            "cpu_time": (dims, cpus, {"units": "s", "long_name": "CPU time per period"}),
            "cost_exponent": (
                ("method",),
                exponents,
                {
                    "units": "1",
                    "long_name": f"slope of log CPU time against log N for N >= {fit_min_beads}",
                },
            ),
            "n_steps": (dims, steps, {"long_name": "steps per period"}),
            "n_rejected": (dims, rejected, {"long_name": "rejected steps per period"}),
            "length": (dims, lengths, {"units": "length", "long_name": "contour length at T"}),
        },
        coords={"method": methods, "n_beads": np.asarray(n_beads)},
    )
    ds.attrs.update(_bench_attrs({"spatial": scene}, repeats, np.inf, "spatial"))
    ds.attrs["tol"] = tol
    ds.attrs["spatial_reference_method"] = reference or reference_method(scene)
    ds.attrs["reference_max_beads"] = -1 if reference_max_beads is None else reference_max_beads
    return _complete(ds)


def stiffness_study(
    scene: Scene,
    mubars: Sequence[float],
    methods: Sequence[str],
    tol: float,
    *,
    warm_periods: int = 3,
    budget_s: float = 60.0,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Steps and wall time per period against mubar, per method, at one tolerance."""
    say = progress or (lambda msg: None)
    steps = np.full((len(mubars), len(methods)), -1, dtype=np.int64)
    walls = np.full((len(mubars), len(methods)), np.nan)
    cpus = np.full((len(mubars), len(methods)), np.nan)
    for i, mu in enumerate(mubars):
        sc = scene.at_point(mubar=mu)
        y0 = buckled_state(sc, warm_periods).ravel()
        period = sc.derived().period
        for j, name in enumerate(methods):
            method = _method(name)
            cost = probe_cost(method, sc, y0, tol)
            if cost > budget_s:
                say(f"mubar {mu:.3g}: skip {name} (probed {cost:.3g} s/period)")
                continue
            run = integrate_to(method, sc, y0, [0.0, period], tol)
            if run.status == STATUS_OK:
                steps[i, j] = run.counters["n_steps"]
                walls[i, j] = run.wall_s
                cpus[i, j] = run.cpu_s
            say(f"mubar {mu:.3g} {name:12s}: {steps[i, j]} steps, {walls[i, j] * 1e3:.2f} ms")
    ds = xr.Dataset(
        {
            "n_steps": (
                ("mubar", "method"),
                steps,
                {"long_name": "steps per period (-1: not run)"},
            ),
            "wall_time": (
                ("mubar", "method"),
                walls,
                {"units": "s", "long_name": "wall time per period"},
            ),
            "cpu_time": (
                ("mubar", "method"),
                cpus,
                {"units": "s", "long_name": "CPU time per period"},
            ),
        },
        coords={"mubar": np.asarray(mubars, dtype=float), "method": list(methods)},
    )
    ds.attrs.update(_bench_attrs({"stiffness": scene}, 1, budget_s, "stiffness"))
    ds.attrs["tol"] = tol
    ds.attrs["warm_periods"] = warm_periods
    return _complete(ds)


STUDIES = ("work_precision", "spatial", "stiffness", "profile")

# Settings a study spec may leave out (the workflow's `bench` section, whose schema
# states the same defaults). Every study runs at its own sigma, 1 unless it says.
BENCH_DEFAULTS: dict[str, dict[str, Any]] = {
    "work_precision": {"repeats": 3, "budget_s": 60},
    "case": {"sigma": 1.0, "warm_periods": 0, "drag": "local"},
    "spatial": {
        "sigma": 1.0,
        "repeats": 3,
        "reference": None,
        "reference_max_beads": None,
        "fit_min_beads": 64,
    },
    "stiffness": {"sigma": 1.0, "warm_periods": 3, "budget_s": 60},
    "profile": {
        "sigma": 1.0,
        "method": "ndf",
        "warm_periods": 3,
        "repeats": 5,
        "loops": 2000,
    },
}


def run_study(
    study: str,
    spec: dict,
    base_scene: dict | None = None,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Run one study from its config ``spec`` (see ``bench:`` in config/config.yaml)."""
    base = Scene.from_dict(base_scene or {})
    if study not in STUDIES:
        raise ValueError(f"unknown study {study!r}; one of {list(STUDIES)}")
    spec = BENCH_DEFAULTS[study] | dict(spec)
    if study == "work_precision":
        scenes, warm = {}, {}
        for given in spec["cases"]:
            case = BENCH_DEFAULTS["case"] | dict(given)
            name = f"mubar{case['mubar']:.3g}-warm{case['warm_periods']}"
            if float(case["sigma"]) != 1.0:
                name += f"-sigma{case['sigma']:g}"
            scene = base
            if case["drag"] != "local":
                name += f"-{case['drag']}"
                scene = scene.replace({"fluid.drag": case["drag"]})
            if "n_beads" in case:
                scene = scene.at_resolution(int(case["n_beads"]))
                name += f"-N{int(case['n_beads'])}"
            scene = scene.at_point(case["mubar"], case["sigma"])
            scenes[name] = scene
            warm[name] = int(case["warm_periods"])
        return work_precision(
            scenes,
            spec["methods"],
            [float(t) for t in spec["tolerances"]],
            warm_periods=warm,
            repeats=int(spec["repeats"]),
            budget_s=float(spec["budget_s"]),
            method_tolerances=spec.get("method_tolerances"),
            progress=progress,
        )
    if study == "spatial":
        max_ref = spec.get("reference_max_beads")
        return spatial_study(
            base.at_point(spec["mubar"], spec["sigma"]),
            [int(n) for n in spec["n_beads"]],
            float(spec["tol"]),
            methods=spec.get("methods"),
            repeats=int(spec["repeats"]),
            reference=spec.get("reference"),
            reference_max_beads=None if max_ref is None else int(max_ref),
            fit_min_beads=int(spec.get("fit_min_beads", 64)),
            progress=progress,
        )
    if study == "profile":
        from .profile import step_profile

        scene = base
        if spec.get("n_beads"):
            scene = scene.at_resolution(int(spec["n_beads"]))
        return step_profile(
            scene.at_point(spec["mubar"], spec["sigma"]),
            float(spec["tol"]),
            method=spec["method"],
            warm_periods=int(spec["warm_periods"]),
            repeats=int(spec["repeats"]),
            loops=int(spec["loops"]),
        )
    return stiffness_study(
        base.at_point(sigma=spec["sigma"]),
        [float(m) for m in spec["mubar"]],
        spec["methods"],
        float(spec["tol"]),
        warm_periods=int(spec["warm_periods"]),
        budget_s=float(spec["budget_s"]),
        progress=progress,
    )
