"""Orbit searches and continuations of run files, written to NetCDF.

The backends of the workflow's ``cycles`` and ``continuation`` rules and of
``filsim continue``: each reads a run, builds the filament's map
(:class:`~filsim.orbits.maps.ShapeMap`), solves, and writes every attempt with
its provenance. Their settings and defaults are the workflow's
``cycles.search`` and ``cycles.continuation`` sections; the schema states the
same defaults (a test checks that the two agree).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..io import attr_value, read_dataset, read_run, scene_attrs, scene_from_dataset, write_dataset
from ..strobe import extended_positions, with_tangent_method
from .continuation import continuation_dataset, filament_continuation
from .maps import ShapeMap
from .search import closest_returns, cycles_dataset, find_cycles, recurrence_seeds
from .shooting import MIN_PERIOD_TOL

# Settings of a run's orbit search (the workflow's `cycles.search`). The last five
# have no schema default: left out, they are off, and the params of searches made
# before they existed stay unchanged (so those searches are not rerun).
SEARCH_DEFAULTS: dict[str, Any] = {
    "transient": 200,
    "p_max": 3,
    "threshold": 0.5,
    "max_per_period": 1,
    "max_iter": 15,
    "tol": 1.0e-9,
    "rtol": 1.0e-10,
    "jvp": "tangent",
    "floquet": 6,
    "floquet_tol": 1.0e-6,
    "steps_per_period": 1,
    "coarse_rtol": None,
    "coarse_tol": 1.0e-3,
    "jvp_rtol": None,
    "stall_iter": 0,
    "relax_periods": 0,
    "divisor_margin": 0.0,
    "first_iter": 5,
    "polish_iter": 0,
    "picard_iter": 0,
    "picard_basis": 6,
    "extend_periods": 0,
    "periods": None,
    "jvp_integrator": None,
    "map_integrator": None,
    "floquet_rtol": None,
    "fallback_iter": None,
    "seed_return": None,
    "near_miss_floquet": None,
    "min_period_tol": None,
}
OPTIONAL_SEARCH_KEYS = (
    "polish_iter",
    "picard_iter",
    "picard_basis",
    "extend_periods",
    "periods",
    "jvp_integrator",
    "map_integrator",
    "floquet_rtol",
    "fallback_iter",
    "seed_return",
    "near_miss_floquet",
    "min_period_tol",
)


def _jvp_map(fmap: ShapeMap, jvp_rtol, integrator) -> ShapeMap | None:
    """The map of the Newton steps' Jacobian-vector products: ``fmap`` at ``jvp_rtol``
    and, with ``integrator`` (``ndf``), integrated with that method and its tangent
    (None: ``fmap`` itself). The residuals stay on ``fmap``, whose map is smooth to below
    the Newton tolerance; the products only need to be close to its derivative."""
    if not jvp_rtol and not integrator:
        return None
    jmap = fmap.with_rtol(float(jvp_rtol)) if jvp_rtol else fmap
    if integrator:
        scene = jmap.scene.replace({"integrator.method": str(integrator)})
        jmap = ShapeMap(scene, jvp_method="tangent", steps_per_period=jmap.steps_per_period)
    return jmap


def _search_map(scene, params) -> ShapeMap:
    """The map the search solves on: rodas4's (a run made with another method is mapped
    with rodas4, :func:`~filsim.strobe.with_tangent_method`), or with ``map_integrator:
    ndf`` the NDF with its steps frozen (:mod:`filsim.frozen_steps`), smooth to round-off,
    for the residuals, the Newton steps' products and the multipliers alike."""
    steps = int(params["steps_per_period"])
    if params["map_integrator"] is not None:
        if params["map_integrator"] != "ndf":
            raise ValueError(
                f"`map_integrator` must be 'ndf' or left out, got {params['map_integrator']!r}"
            )
        if params["jvp"] != "tangent" or params["jvp_integrator"] is not None:
            raise ValueError("`map_integrator: ndf` takes `jvp: tangent` and no `jvp_integrator`")
        scene = scene.replace({"integrator.method": "ndf"})
        return ShapeMap(scene, jvp_method="tangent", steps_per_period=steps, frozen_steps=True)
    if params["jvp"] == "tangent" and with_tangent_method(scene) is not scene:
        print(f"run made with {scene.integrator.method}; the map uses rodas4")
        scene = with_tangent_method(scene)
    return ShapeMap(scene, jvp_method=params["jvp"], steps_per_period=steps)


def _fallback_map(fmap: ShapeMap, params) -> ShapeMap | None:
    """rodas4's map at the search's ``rtol`` for the ``fallback`` stage of a search on
    the frozen-step NDF (``fallback_iter`` > 0), or None. Its residuals are smooth to
    below the search's ``tol`` without anchors, so it converges where the frozen map's
    re-anchored solves stall; its Newton steps take rodas4's own products at
    :data:`FALLBACK_JVP_RTOL`."""
    if not params["fallback_iter"]:
        return None
    if not fmap.frozen_steps:
        raise ValueError(
            "`fallback_iter` needs `map_integrator: ndf` (the fallback is rodas4's map)"
        )
    scene = fmap.scene.replace({"integrator.method": "rodas4"})
    return ShapeMap(scene, jvp_method="tangent", steps_per_period=fmap.steps_per_period)


# map tolerance of the fallback stage's products: rodas4's own tangent, at the
# tolerance of the products in the rodas4 search (`jvp_rtol` 1e-8)
FALLBACK_JVP_RTOL = 1e-8


def _shape_return_test(shapes: np.ndarray, limit):
    """``accept`` of :func:`~filsim.orbits.search.recurrence_seeds` for ``seed_return``:
    a seed ``(p, n)`` is kept when ``|k_{n+p} - k_n| / |k_n| < limit``, with ``k`` the
    curvature at the joints of ``shapes`` (M, joints), the norm of the closest returns and
    of the paper's residual. None for no limit. Where the trajectory is chaotic, the
    seeds in the map's unknowns are plenty at every period and nearly all fail; this
    keeps those that are near returns of the shape itself."""
    if limit is None:
        return None
    limit = float(limit)

    def accept(seed) -> bool:
        here, later = shapes[seed.index], shapes[seed.index + seed.period]
        return float(np.linalg.norm(later - here)) < limit * float(np.linalg.norm(here))

    return accept


def cycles_run_to_file(run_path: str | Path, params: dict[str, Any], output: str | Path) -> None:
    """Search one run's stroboscopic trajectory for periodic orbits and write every attempt.

    ``params``: ``transient`` (period ends dropped), ``p_max``, ``threshold``
    (recurrence distance in the map's unknowns), ``max_per_period`` (seeds
    per period), ``max_iter``, ``tol`` (relative residual), ``rtol`` (the
    integrator tolerance of the map, tighter than the runs'), ``jvp``
    ('tangent' or 'fd'), ``floquet`` (multipliers per orbit),
    ``steps_per_period`` (shooting points per period, :class:`~filsim.orbits.maps.ShapeMap`),
    ``coarse_rtol``/``coarse_tol`` (a looser map tolerance used until the
    residual reaches ``coarse_tol``; None: none), ``divisor_margin``
    (:func:`~filsim.orbits.search.recurrence_seeds`), ``jvp_rtol`` (the map tolerance of
    the Jacobian-vector products of the accurate Newton stage; None: ``rtol``),
    ``stall_iter`` (give up a seed whose residual fell less than 2x in that many
    iterations; 0: never), ``relax_periods`` (turns of the map applied to each
    trial point when a period-end stage is retried; 0: no retry),
    ``polish_iter`` (iterations with the accurate map's Jacobian for a
    period-end stage that ends within 100x of ``tol``; 0: none),
    ``picard_iter``/``picard_basis`` (Newton–Picard iterations and dominant
    directions for a period-end stage that ends below 1e-3; 0: none),
    ``extend_periods`` (period ends integrated on from the run's last state,
    with the run's own scene, and appended to the trajectory the seeds and
    closest returns come from: a longer trajectory comes closer to the orbits
    it shadows; 0: the run's period ends only), ``periods`` (solve only the
    seeds of these periods; absent: all up to ``p_max``), ``map_integrator``
    (``ndf``: the search's map is the NDF with frozen steps, :func:`_search_map`;
    absent: rodas4's), ``floquet_rtol`` (the map tolerance of the Floquet
    multipliers' products; absent: ``rtol``), ``fallback_iter`` (with
    ``map_integrator: ndf``: iterations on rodas4's map, :func:`_fallback_map`,
    for a seed whose frozen-map stage ends below 1e-4; absent: none), ``seed_return``
    (solve only the seeds whose shape returns within this relative distance after their
    period, in the paper's norm, :func:`_shape_return_test`; absent: every seed),
    ``near_miss_floquet`` (leading multipliers at the best failed iterate of each period
    that did not converge, below a residual of 2e-2; absent: none), ``min_period_tol``
    (the relative distance within which an orbit's points repeating after a divisor of
    its period make that divisor its minimal period; absent: 1e-6).
    """
    unknown = sorted(set(params) - set(SEARCH_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown search settings {unknown}; allowed: {sorted(SEARCH_DEFAULTS)}")
    params = SEARCH_DEFAULTS | dict(params)
    run = read_run(run_path)
    rtol = float(params["rtol"])
    scene = scene_from_dataset(run).replace({"integrator.rtol": rtol, "integrator.atol": rtol})
    fmap = _search_map(scene, params)
    scene = fmap.scene
    coarse = params["coarse_rtol"]
    jvp_rtol = params["jvp_rtol"]
    extend = int(params["extend_periods"])
    if extend > 0:
        print(f"{run_path}: {extend} more periods from the run's last state", flush=True)
    positions = extended_positions(run, extend)
    positions = positions[int(params["transient"]) :]
    states = fmap.states(positions)
    shapes = fmap.curvature(states)
    fallback = _fallback_map(fmap, params)
    results, unique = find_cycles(
        fmap,
        states,
        int(params["p_max"]),
        float(params["threshold"]),
        max_per_period=int(params["max_per_period"]),
        divisor_margin=float(params["divisor_margin"]),
        tol=float(params["tol"]),
        floquet=int(params["floquet"]),
        floquet_tol=float(params["floquet_tol"]),
        max_iter=int(params["max_iter"]),
        coarse_map=fmap.with_rtol(float(coarse)) if coarse else None,
        coarse_tol=float(params["coarse_tol"]),
        jvp_map=_jvp_map(fmap, jvp_rtol, params["jvp_integrator"]),
        floquet_map=fmap.with_rtol(float(params["floquet_rtol"]))
        if params["floquet_rtol"]
        else None,
        stall_iter=int(params["stall_iter"]),
        progress=lambda line: print(line, flush=True),
        first_iter=int(params["first_iter"]),
        relax_periods=int(params["relax_periods"]),
        picard_iter=int(params["picard_iter"]),
        picard_basis=int(params["picard_basis"]),
        polish_iter=int(params["polish_iter"]),
        periods=params["periods"],
        fallback_map=fallback,
        fallback_iter=int(params["fallback_iter"] or 0),
        fallback_jvp_map=fallback.with_rtol(FALLBACK_JVP_RTOL) if fallback else None,
        accept_seed=_shape_return_test(shapes, params["seed_return"]),
        near_miss_floquet=int(params["near_miss_floquet"] or 0),
        min_period_tol=float(params["min_period_tol"] or MIN_PERIOD_TOL),
    )
    attrs = scene_attrs(scene)
    given = {k: v for k, v in params.items() if k not in OPTIONAL_SEARCH_KEYS or v is not None}
    attrs.update({f"cycles.param.{k}": attr_value(v) for k, v in given.items()})
    attrs["cycles.unique_periods"] = ",".join(str(r.period) for r in unique) or "none"
    attrs["run_file"] = str(run_path)
    attrs["cycles.n_strobes"] = len(positions)  # period ends searched, after the transient
    ds = cycles_dataset(results, attrs)
    p_max = int(params["p_max"])
    ds["closest_return"] = (("return_period",), closest_returns(shapes, p_max))
    ds["closest_return"].attrs.update(
        {
            "long_name": "smallest relative return of the trajectory's shape after p periods, "
            "min_n |kappa_{n+p} - kappa_n| / |kappa_n| (the paper's residual norm)",
            "units": "1",
        }
    )
    ds = ds.assign_coords(return_period=np.arange(1, p_max + 1))
    ds["return_period"].attrs.update(long_name="return time p in periods T", units="1")
    ds["closest_return"].attrs["coverage_content_type"] = "modelResult"
    write_dataset(ds, output)
    print(f"{run_path}: {len(results)} attempts, unique periods {[r.period for r in unique]}")


# Settings of continuation_to_file and `filsim continue` (the workflow's
# `cycles.continuation`, whose schema states the same defaults)
CONTINUATION_DEFAULTS: dict[str, Any] = {
    "period": None,
    "from": None,
    "step": 0.01,
    "min_step": 1e-3,
    "seed_rank": 0,
    "transient": 200,
    "extend": 0,
    "divisor_margin": 3.0,
    "cycles": None,
    "cycle": None,
    "rtol": 1e-10,
    "jvp_rtol": 1e-8,
    "tol": 1e-9,
    "max_iter": 20,
    "floquet": 4,
    "steps_per_period": 1,
}


def continuation_to_file(
    run_path: str | Path,
    params: dict[str, Any],
    output: str | Path,
    *,
    progress: bool = True,
):
    """Follow a periodic orbit of one run's period map in mubar and write it (``filsim continue``).

    ``params``: ``period`` (None: the cycle's), ``to`` (last mubar), and
    optionally ``from`` (first mubar; default the run's), ``step`` and
    ``min_step`` (fractions of ``from``; 0.01, 1e-3), the start: ``cycles``
    and ``cycle`` (an orbit of a cycle file) or a recurrence of the run's
    period ends, ``seed_rank`` (0: closest), ``transient`` (200),
    ``extend`` (periods added from the run's last state; 0),
    ``divisor_margin`` (3.0), and the solver: ``rtol`` (1e-10), ``jvp_rtol``
    (1e-8; 0 or None: ``rtol``), ``tol`` (1e-9), ``max_iter`` (20),
    ``floquet`` (4), ``steps_per_period`` (1): :data:`CONTINUATION_DEFAULTS`.
    Writes the dataset of :func:`~filsim.orbits.continuation.continuation_dataset`
    and returns the :class:`~filsim.orbits.continuation.Continuation` and that
    dataset (for a figure: :func:`filsim.report.figures.continuation_figure`);
    raises ValueError for bad settings before any computation.
    """
    p = dict(CONTINUATION_DEFAULTS)
    unknown = set(params) - set(p) - {"to"}
    if unknown:
        raise ValueError(f"unknown continuation settings: {sorted(unknown)}")
    p.update(params)
    if "to" not in params or params["to"] is None:
        raise ValueError("the last mubar (`to`) is needed")
    for name in ("step", "min_step", "rtol", "tol"):
        if not float(p[name]) > 0:
            raise ValueError(f"--{name.replace('_', '-')} must be positive")
    if float(p["min_step"]) > float(p["step"]):
        raise ValueError("--min-step must not exceed --step")
    run = read_run(run_path)
    scene = scene_from_dataset(run)
    mubar_from = float(p["from"]) if p["from"] is not None else scene.filament.mubar
    if mubar_from is None or not mubar_from > 0 or not float(p["to"]) > 0:
        raise ValueError("--from and --to must be positive (and the run must state its mubar)")
    from ..strobe import with_tangent_method

    fmap = ShapeMap(with_tangent_method(scene), jvp_method="tangent", steps_per_period=1)
    period = p["period"]
    if p["cycles"]:
        k = p["cycle"]
        if k is None:
            raise ValueError("--cycles needs --cycle K (which orbit of the file)")
        cyc = read_dataset(p["cycles"])
        n = cyc.sizes.get("cycle", 0)
        if not 0 <= k < n:
            raise ValueError(f"--cycle {k}: {p['cycles']} holds cycles 0..{n - 1}")
        if not bool(cyc["success"].values[k]):
            raise ValueError(f"--cycle {k} of {p['cycles']} did not converge")
        guess = np.asarray(cyc["last_iterate"].values[k], dtype=np.float64)
        if guess.size != fmap.size:
            raise ValueError(f"{p['cycles']} has {guess.size} unknowns, the run's map {fmap.size}")
        own = int(cyc["period"].values[k])
        if period is not None and int(period) % own:
            raise ValueError(f"--period {period} is not a multiple of the cycle's {own}")
        period = int(period or own)
        where = f"cycle {k} of {p['cycles']}"
    else:
        if period is None or int(period) < 1:
            raise ValueError("--period p (>= 1) is needed to seed from the run")
        period = int(period)
        positions = np.asarray(run["position"].values)
        transient = int(p["transient"])
        extend = int(p["extend"])
        if transient >= positions.shape[0] + max(extend, 0) - period:
            raise ValueError(
                f"--transient {transient} leaves no period ends of {positions.shape[0]}"
            )
        positions = extended_positions(run, extend, progress=progress)
        states = fmap.states(positions[transient:])
        margin = float(p["divisor_margin"])
        seeds = recurrence_seeds(states, period, np.inf, fmap.difference, None, margin)
        seeds = [s for s in seeds if s.period == period]  # sorted by distance
        rank = int(p["seed_rank"])
        if len(seeds) <= rank:
            raise ValueError(f"--seed-rank {rank}: the run has {len(seeds)} seeds")
        seed = seeds[rank]
        guess = states[seed.index]
        where = f"period end {seed.index + transient} (recurrence distance {seed.distance:.3g})"
    say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else None
    if say:
        say(f"period {period} from {where}; mubar {mubar_from:.6g} -> {float(p['to']):.6g}")
    spp = int(p["steps_per_period"])
    cont = filament_continuation(
        scene,
        guess,
        period,
        mubar_from,
        float(p["to"]),
        step=float(p["step"]),
        min_step=float(p["min_step"]),
        rtol=float(p["rtol"]),
        jvp_rtol=float(p["jvp_rtol"]) if p["jvp_rtol"] else None,
        steps_per_period=spp,
        n_shoot=period * spp,
        tol=float(p["tol"]),
        max_iter=int(p["max_iter"]),
        floquet=int(p["floquet"]),
        progress=say,
    )
    attrs = scene_attrs(scene)
    attrs.update({f"continuation.{k}": attr_value(v) for k, v in p.items() if k not in ("from",)})
    attrs.update(
        {
            "run_file": str(run_path),
            "continuation.period": period,
            "continuation.start": where,
            "continuation.from": mubar_from,
            "continuation.to": float(p["to"]),
        }
    )
    ds = continuation_dataset(cont, "mubar", attrs)
    write_dataset(ds, output)
    if say:
        say(f"filsim: {cont.message}; wrote {output}")
    return cont, ds
