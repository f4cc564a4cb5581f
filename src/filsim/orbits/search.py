"""The staged search for periodic orbits on a stroboscopic trajectory, and its output.

:func:`same_orbit` / :func:`deduplicate` compare orbits as sets of points;
:func:`recurrence_seeds` picks initial guesses from near recurrences of a
trajectory; :func:`find_cycles` runs the whole search and
:func:`cycles_dataset` stores the results with provenance.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .newton import MAP_ERRORS
from .picard import newton_picard
from .sharkovskii import leading_period, sharkovskii_key, sharkovskii_sorted
from .shooting import (
    CycleResult,
    _failed,
    _steps_per_period,
    floquet_multipliers,
    orbit_points,
    periodic_orbit,
    segment_lengths,
    segment_starts,
)
from .stages import DEFAULT_GATES, StageGates, search_stages

# ==========================================================================
# orbit identity, seeds, the whole search
# ==========================================================================


def same_orbit(a, b, tol: float = 1e-6, difference=None, shifts=()) -> bool:
    """Whether orbits ``a`` (p, n) and ``b`` (q, n) are the same set of points.

    Same length, and for some cyclic shift ``s`` (and some symmetry shift
    ``g`` in ``(0, *shifts)``, added to every point of ``b``) every
    ``|a[k] - b[k+s] - g|`` is at most ``tol`` times the largest ``|a[k]|``.
    """
    a = np.atleast_2d(np.asarray(a, dtype=np.float64))
    b = np.atleast_2d(np.asarray(b, dtype=np.float64))
    if a.shape != b.shape:
        return False
    diff = difference or (lambda u, v: u - v)
    scale = max(float(np.max(np.linalg.norm(a, axis=1))), 1e-300)
    p = a.shape[0]
    for g in (np.zeros(a.shape[1]), *[np.asarray(s, dtype=np.float64) for s in shifts]):
        moved = b + g
        for s in range(p):
            gap = np.linalg.norm(diff(a, np.roll(moved, -s, axis=0)), axis=1).max()
            if gap <= tol * scale:
                return True
    return False


# relative distance within which two orbits converged on different maps (the
# search's and its fallback, :func:`find_cycles`) are one orbit: each map's orbit
# differs from the flow's by its integration error, amplified by 1/|1 - lambda|
# (the period-3 orbit at sigma 0.75, mubar 3.35e5: 2.5e-4 between rodas4 and the NDF)
ACROSS_MAPS_TOL = 1e-3


def _dedupe_tol(a_on_fallback: bool, b_on_fallback: bool, tol: float) -> float:
    """``tol`` for two orbits of one map, at least :data:`ACROSS_MAPS_TOL` across maps."""
    return tol if a_on_fallback == b_on_fallback else max(tol, ACROSS_MAPS_TOL)


def deduplicate(results, tol: float = 1e-6, difference=None, shifts=()) -> list[CycleResult]:
    """The successful results with distinct orbits (:func:`same_orbit`), first kept.

    Orbits are compared with their minimal periods, so a period-3 found as
    period 6 and the same orbit found from another seed or starting point
    count once; two orbits converged on different maps (``on_fallback``) are
    compared within :data:`ACROSS_MAPS_TOL` instead of ``tol``.
    """
    unique: list[CycleResult] = []
    for res in results:
        if not res.success:
            continue
        if not any(
            u.period == res.period
            and same_orbit(
                u.orbit,
                res.orbit,
                _dedupe_tol(u.on_fallback, res.on_fallback, tol),
                difference,
                shifts,
            )
            for u in unique
        ):
            unique.append(res)
    return unique


@dataclass(frozen=True)
class Seed:
    """A near recurrence: ``|x_{index + period} - x_index| = distance``, a local minimum."""

    period: int
    index: int
    distance: float


def recurrence_seeds(
    states,
    p_max: int,
    threshold: float,
    difference=None,
    max_per_period: int | None = None,
    divisor_margin: float = 0.0,
    accept: Callable[[Seed], bool] | None = None,
) -> list[Seed]:
    """Near recurrences of a trajectory ``states`` (M, n) as seeds for ``p = 1..p_max``.

    For each ``p`` the distances ``d_n = |x_{n+p} - x_n|`` (with
    ``difference``) are computed for all ``n``; an ``n`` is a seed when
    ``d_n`` is a local minimum in ``n`` (not above its neighbours; the ends
    compare with their one neighbour) and below ``threshold`` (absolute, in
    the norm of the states). Sorted by period, then distance; at most
    ``max_per_period`` per period.

    ``divisor_margin > 0`` drops a period-``p`` seed whose state is nearly a
    recurrence of a proper divisor ``q`` of ``p`` too (``|x_{n+q} - x_n| <=
    divisor_margin d_n``): near a period-1 orbit every ``p`` recurs, and such
    seeds converge to that orbit again rather than to a new period-``p`` one.

    ``accept`` (None: all) keeps only the seeds it returns True for, before the
    ``max_per_period`` closest are taken: a second test of a near return, in
    another norm than ``difference``'s.
    """
    x = np.atleast_2d(np.asarray(states, dtype=np.float64))
    diff = difference or (lambda u, v: u - v)
    seeds: list[Seed] = []
    dist: dict[int, np.ndarray] = {}
    for p in range(1, int(p_max) + 1):
        if x.shape[0] <= p:
            break
        d = np.linalg.norm(diff(x[p:], x[:-p]), axis=1)
        dist[p] = d
        divisors = [q for q in range(1, p) if p % q == 0] if divisor_margin > 0 else []
        found = []
        for i, di in enumerate(d):
            left = d[i - 1] if i > 0 else math.inf
            right = d[i + 1] if i + 1 < d.size else math.inf
            if any(dist[q][i] <= divisor_margin * di for q in divisors):
                continue
            if di < threshold and di <= left and di <= right:
                seed = Seed(p, i, float(di))
                if accept is None or accept(seed):
                    found.append(seed)
        found.sort(key=lambda s: s.distance)
        seeds.extend(found[:max_per_period] if max_per_period else found)
    return seeds


def closest_returns(shapes, p_max: int) -> np.ndarray:
    """Smallest relative return distance of a trajectory for each ``p = 1..p_max``.

    ``shapes`` (M, n) are the stroboscopic shapes (curvature at the joints);
    entry ``p - 1`` is ``min_n |k_{n+p} - k_n| / |k_n|``: the relative
    residual, in the paper's norm (shape only), that a period-``p`` Newton
    solve starts from at the trajectory's best seed. Near a chaotic attractor
    every ``p`` returns to some distance; an acceptance threshold at or above
    that distance cannot tell an orbit from a near return. NaN where the
    trajectory is shorter than ``p + 1`` or every shape is straight.
    """
    k = np.atleast_2d(np.asarray(shapes, dtype=np.float64))
    norms = np.linalg.norm(k, axis=1)
    out = np.full(int(p_max), np.nan)
    for p in range(1, int(p_max) + 1):
        if k.shape[0] <= p:
            break
        base = norms[:-p]
        bent = base > 0.0
        if bent.any():
            dist = np.linalg.norm(k[p:] - k[:-p], axis=1)
            out[p - 1] = float(np.min(dist[bent] / base[bent]))
    return out


def _report(say, r, how):
    outcome = f"period {r.period}" if r.success else "failed"
    say(
        f"    -> {outcome}{' (' + how + ')' if how else ''}: residual {r.residual_norm:.3g}, "
        f"{r.n_iter} iterations, {r.wall_time_s:.1f} s; {r.message}"
    )


def _phase_points(fmap, period_ends, s):
    """Shooting points at every map step: each period end and its ``s - 1`` images."""
    pts = []
    for z in period_ends:
        current = np.asarray(z, dtype=np.float64).copy()
        pts.append(current)
        for j in range(1, s):
            current = fmap.step(current, 1, start=j - 1)
            pts.append(current)
    return np.stack(pts)


def _with_work_of(result: CycleResult, before: CycleResult | None) -> CycleResult:
    """``result`` with the iterations, evaluations and wall time of the stage ``before`` added."""
    if before is None:
        return result
    return dataclasses.replace(
        result,
        n_iter=result.n_iter + before.n_iter,
        n_residual=result.n_residual + before.n_residual,
        n_jvp=result.n_jvp + before.n_jvp,
        wall_time_s=result.wall_time_s + before.wall_time_s,
    )


def find_cycles(
    fmap,
    states,
    p_max: int,
    threshold: float,
    *,
    max_segment: int = 4,
    max_per_period: int | None = 3,
    divisor_margin: float = 0.0,
    tol: float = 1e-9,
    floquet: int = 10,
    dedupe_tol: float = 1e-6,
    identify_symmetric: bool = True,
    progress: Callable[[str], None] | None = None,
    first_iter: int = 5,
    relax_periods: int = 0,
    picard_iter: int = 0,
    picard_basis: int = 6,
    polish_iter: int = 0,
    periods: Sequence[int] | None = None,
    gates: StageGates = DEFAULT_GATES,
    fallback_map=None,
    fallback_iter: int = 0,
    fallback_jvp_map=None,
    accept_seed: Callable[[Seed], bool] | None = None,
    near_miss_floquet: int = 0,
    **solver,
) -> tuple[list[CycleResult], list[CycleResult]]:
    """Search a stroboscopic trajectory for periodic orbits.

    Seeds from :func:`recurrence_seeds` (``accept_seed`` its ``accept``); each is solved with
    :func:`periodic_orbit` using ``ceil(p / max_segment)`` shooting points
    taken from the trajectory itself (``states[index + offset_k]``), by the
    stages of :func:`search_stages`, each admitted by a gate of ``gates``
    (:class:`StageGates`). When the map takes ``s = fmap.steps_per_period >
    1`` steps per period, each seed is first solved for ``first_iter``
    iterations with shooting points at period ends only
    (``fmap.with_steps_per_period(1)``, stage ``period_end``), which suits
    orbits that are not strongly unstable; if that does not converge, every
    map step is a segment: the ``p s`` shooting points are the trajectory's
    period ends ``states[index + j]`` and the map steps from each of them
    (``inner_from_seed``). With ``relax_periods = k > 0``, a period-end stage
    that ends below ``gates.refine_below`` is first retried from the seed with
    every trial point relaxed by ``k`` turns of the map (``relaxed``,
    :func:`periodic_orbit`), which converges stable orbits with a slow,
    curved direction, before the inner points are tried. A period-end stage
    that ends below ``gates.polish_below_tol`` times ``tol`` first gets
    ``polish_iter`` more iterations with the accurate map's own Jacobian
    products instead of ``jvp_map``'s (``polish``: the linear tail of the
    inexact Newton). With ``picard_iter > 0`` a period-end stage still above
    ``tol`` but below ``gates.refine_below`` then goes on by
    :func:`newton_picard` (``newton_picard``: ``picard_iter`` iterations,
    ``picard_basis`` dominant directions) from the better iterate, for orbits
    the flow attracts in all but a few directions; below the same gate the
    inner points then start from that iterate (``inner_from_iterate``).
    With a ``fallback_map`` and ``fallback_iter > 0``, a period-end stage that ends below
    ``gates.fallback_below`` is first continued for ``fallback_iter`` iterations with the
    residuals of ``fallback_map`` (the same flow by another integrator) and the products of
    ``fallback_jvp_map`` (None: ``fmap``'s) (``fallback``), and the relaxed retry runs on
    ``fallback_map`` too; an orbit converged there is converged on ``fallback_map``, and its
    message says so. ``near_miss_floquet > 0``: the best failed iterate of each period that
    no attempt converged gets that many leading multipliers when its residual is below
    ``gates.near_miss_below`` (:func:`_near_miss_multipliers`). ``periods`` (None: all up to
    ``p_max``) solves only the seeds of those periods; the divisor test still sees every
    shorter one. Returns ``(all_results, unique)``: every attempt (failures included, with
    their ``seed_index``) and the distinct converged orbits (:func:`deduplicate`,
    identifying symmetric copies when ``identify_symmetric`` and the map has
    ``symmetry_shifts``), sorted in Sharkovskii's order of their periods. ``progress``
    receives one line per seed (before and after its solve) and one per stage after the
    first.
    """
    x = np.atleast_2d(np.asarray(states, dtype=np.float64))
    results = []
    s = _steps_per_period(fmap)
    seeds = recurrence_seeds(
        x, p_max, threshold, fmap.difference, max_per_period, divisor_margin, accept_seed
    )
    if periods is not None:
        wanted = {int(p) for p in periods}
        seeds = [seed for seed in seeds if seed.period in wanted]
    say = progress or (lambda line: None)
    shifts = getattr(fmap, "symmetry_shifts", ()) if identify_symmetric else ()
    stages = search_stages(
        s,
        tol=tol,
        period_ends=hasattr(fmap, "with_steps_per_period"),
        first_iter=first_iter,
        polish_iter=polish_iter,
        relax_periods=relax_periods,
        picard_iter=picard_iter,
        picard_basis=picard_basis,
        fallback_iter=fallback_iter if fallback_map is not None else 0,
        gates=gates,
    )

    def known_floquet(orbit, period, on_fallback=False):
        for r in results:
            tol = _dedupe_tol(r.on_fallback, on_fallback, dedupe_tol)
            if (
                r.success
                and r.period == period
                and same_orbit(r.orbit, orbit, tol, fmap.difference, shifts)
            ):
                return r.floquet
        return None

    say(f"{len(seeds)} seeds: " + ", ".join(f"p={s.period}@{s.index}" for s in seeds))

    def at_period_ends(the_map):
        return the_map.with_steps_per_period(1) if the_map is not None else None

    def maps_of(stage):
        """The stage's map, coarse map and Jacobian map."""
        coarse = solver.get("coarse_map") if stage.coarse else None
        jacobian = solver.get("jvp_map") if stage.jacobian_map else None
        the_map = fallback_map if stage.on_fallback else fmap
        if stage.on_fallback:
            # products of the fallback's own flow where given: the search map's
            # products are the derivative of another discrete map, and near a
            # multiplier close to 1 that slows Newton to a crawl (frozen NDF products
            # on rodas4's residual at sigma 0.75, mubar 1.67e6: 1.1e-6 to 1.0e-6 in 4)
            jacobian = fallback_jvp_map if fallback_jvp_map is not None else fmap
        if stage.at_period_ends:
            return at_period_ends(the_map), at_period_ends(coarse), at_period_ends(jacobian)
        return the_map, coarse, jacobian

    def newton_stage(stage, x0, seed):
        the_map, coarse, jacobian = maps_of(stage)
        options = {"coarse_map": coarse, "jvp_map": jacobian, "relax_periods": stage.relax_periods}
        if stage.max_iter is not None:
            options["max_iter"] = stage.max_iter
        if stage.every_step:
            options["n_shoot"] = seed.period * s
        return periodic_orbit(
            the_map,
            x0,
            seed.period,
            tol=tol,
            floquet=floquet,
            seed_index=seed.index,
            known_floquet=functools.partial(known_floquet, on_fallback=stage.on_fallback),
            **{**solver, **options},
        )

    def picard_stage(stage, z, seed):
        """Newton–Picard from ``z``; post-processed when it converges."""
        start = time.perf_counter()
        end_map, _, jacobian = maps_of(stage)
        res = newton_picard(
            end_map,
            z,
            seed.period,
            tol=tol,
            max_iter=stage.max_iter,
            n_basis=stage.picard_basis,
            jvp_map=jacobian,
            # no stall test: near the orbit |F| crawls for ~10 iterations (steps
            # halved 3x by the curvature) before it drops fast (sigma 1.25, mubar
            # 6.7e5: 4.5e-7 -> 2.7e-7 in 13 iterations, then 1.2e-10 in 3)
            stall_iter=0,
        )
        work = dict(
            n_iter=res.n_iter,
            n_residual=res.n_residual,
            n_jvp=res.n_jvp,
            history=res.history,
        )
        if res.success:
            # the residual is below tol already: no Newton step, only the checks
            done = periodic_orbit(
                end_map,
                res.x,
                seed.period,
                tol=tol,
                floquet=floquet,
                seed_index=seed.index,
                known_floquet=known_floquet,
                **{**solver, "max_iter": 1, "coarse_map": None, "jvp_map": None},
            )
            if done.success:
                return dataclasses.replace(
                    done,
                    message=f"Newton-Picard {res.message}; {done.message}",
                    wall_time_s=time.perf_counter() - start,
                    n_iter=done.n_iter + res.n_iter,
                    n_residual=done.n_residual + res.n_residual,
                    n_jvp=done.n_jvp + res.n_jvp,
                    history=res.history,
                )
        return CycleResult(
            z_star=end_map.normalize(res.x),
            period=seed.period,
            residual_norm=res.relative_residual,
            floquet=np.empty(0, dtype=np.complex128),
            success=False,
            message=f"Newton-Picard: {res.message}",
            seed_index=seed.index,
            solved_period=seed.period,
            orbit=np.empty((0, res.x.size)),
            shooting_points=end_map.normalize(res.x)[None],
            wall_time_s=time.perf_counter() - start,
            **work,
        )

    def starting_point(stage, seed, best):
        if stage.start == "seed":
            segments = segment_lengths(seed.period, math.ceil(seed.period / max_segment))
            return x[seed.index + segment_starts(segments)]
        if stage.start == "seed_every_step":
            return _phase_points(fmap, x[seed.index : seed.index + seed.period], s)
        if stage.start == "iterate_points":
            return best.shooting_points
        if stage.start == "iterate_point":
            return best.z_star
        raise ValueError(f"unknown start {stage.start!r} of stage {stage.name!r}")

    def known_orbit(iterate, period):
        """The orbit converged before whose points the iterate's period ends repeat
        (within ACROSS_MAPS_TOL, traversed period / d times), as this seed's result."""
        start = time.perf_counter()
        candidates = [r for r in results if r.success and period % r.period == 0]
        if not candidates:
            return None
        starts = np.atleast_2d(iterate.shooting_points)
        if not 1 <= starts.shape[0] <= period:
            starts = np.atleast_2d(iterate.z_star)
        try:
            # each period end from its own segment's start, as the solve had them
            points = orbit_points(
                at_period_ends(fmap), starts, segment_lengths(period, starts.shape[0])
            )
        except MAP_ERRORS:
            return None
        for r in candidates:
            tiled = np.tile(r.orbit, (period // r.period, 1))
            if same_orbit(tiled, points, max(dedupe_tol, ACROSS_MAPS_TOL), fmap.difference,
                          shifts):  # fmt: skip
                return dataclasses.replace(
                    r,
                    seed_index=seed.index,
                    solved_period=period,
                    message=(
                        f"the orbit found before from strobe {r.seed_index} (period {r.period}): "
                        f"this seed's iterate (residual {iterate.residual_norm:.3g}) repeats its "
                        f"points within {ACROSS_MAPS_TOL:g}, so the fallback was not run; "
                        f"residual and state are that orbit's"
                    ),
                    n_iter=iterate.n_iter,
                    n_residual=iterate.n_residual,
                    n_jvp=iterate.n_jvp,
                    history=iterate.history,
                    shooting_points=iterate.shooting_points,
                    wall_time_s=iterate.wall_time_s + time.perf_counter() - start,
                )
        return None

    for k, seed in enumerate(seeds):
        say(f"[{k + 1}/{len(seeds)}] period {seed.period} from strobe {seed.index} "
            f"(recurrence distance {seed.distance:.3g})")  # fmt: skip
        best = None  # the best iterate of the stages so far, with the work of all of them
        for stage in stages:
            if not stage.admits(best):
                continue
            if stage.on_fallback and best.residual_norm < gates.known_below:
                known = known_orbit(best, seed.period)
                if known is not None:
                    results.append(known)
                    _report(say, known, "an orbit found before")
                    break
            if best is not None:
                say(f"    period-end shooting: residual {best.residual_norm:.3g}; "
                    f"{stage.announce}")  # fmt: skip
            try:
                x0 = starting_point(stage, seed, best)
            except MAP_ERRORS as err:
                start = time.perf_counter()
                results.append(
                    _failed(x[seed.index], seed.period, f"seed: {err}", seed.index, start)
                )
                break
            if stage.picard_basis > 0:
                res = picard_stage(stage, x0, seed)
            else:
                res = newton_stage(stage, x0, seed)
            if stage.on_fallback and res.success:
                res = dataclasses.replace(
                    res, message=f"on the fallback map: {res.message}", on_fallback=True
                )
            if res.success or stage.final:
                results.append(_with_work_of(res, best))
                _report(say, results[-1], stage.label)
                break
            if best is None:
                best = res  # the first stage's residual goes into the next line
                continue
            _report(say, res, stage.label)
            if stage.name == "polish":
                best = _with_work_of(res, best) if res.residual_norm < best.residual_norm else best
                continue
            # go on from the better of the two iterates, with the work of both
            better, other = (res, best) if res.residual_norm < best.residual_norm else (best, res)
            best = _with_work_of(better, other)
        else:
            if best is not None:
                # no final stage admitted the iterate: the seed ends with it
                results.append(
                    dataclasses.replace(
                        best,
                        message=f"{best.message}; above {gates.seed_inner_below:g}, "
                        "no inner shooting points from the seed",
                    )
                )
                _report(say, results[-1], "period-end shooting")
    if near_miss_floquet > 0:
        results = _near_miss_multipliers(
            results, fmap, near_miss_floquet, gates.near_miss_below, say, **solver
        )
    unique = deduplicate(results, dedupe_tol, fmap.difference, shifts)
    unique.sort(key=lambda r: sharkovskii_key(r.period))
    return results, unique


def _near_miss_multipliers(results, fmap, n_eig, below, say, **solver):
    """``results`` with the ``n_eig`` leading multipliers of ``DP^p`` at the best
    failed iterate of every period ``p`` that no attempt converged, where that
    iterate's residual is below ``below``; single shooting from its first point on
    the period-end map (the ``floquet_map`` where given). They say whether the
    near miss sits beside a multiplier near 1 (a fold's ghost) or a saddle."""
    results = list(results)
    converged = {r.solved_period for r in results if r.success}
    best: dict[int, int] = {}
    for k, r in enumerate(results):
        p = r.solved_period
        if r.success or p in converged or not r.residual_norm < below:
            continue
        if p not in best or r.residual_norm < results[best[p]].residual_norm:
            best[p] = k
    the_map = solver.get("floquet_map") or fmap
    if hasattr(the_map, "with_steps_per_period"):
        the_map = the_map.with_steps_per_period(1)
    for p, k in sorted(best.items()):
        r = results[k]
        try:
            mult = floquet_multipliers(
                the_map, r.z_star[None], [p], n_eig=n_eig, tol=solver.get("floquet_tol", 1e-6),
                max_restarts=10,
            )  # fmt: skip
        except MAP_ERRORS as err:
            say(f"    period {p}: no multipliers at the best failed iterate ({err})")
            continue
        say(f"    period {p}: best failed iterate {r.residual_norm:.3g}, leading multipliers "
            + ", ".join(f"{abs(m):.4g}" for m in mult[:3]) + " (moduli)")  # fmt: skip
        results[k] = dataclasses.replace(
            r, floquet=mult, message=f"{r.message}; multipliers at this iterate"
        )
    return results


# ==========================================================================
# dataset
# ==========================================================================


def cycles_dataset(results: Sequence[CycleResult], attrs: dict | None = None, *, rest_length=None):
    """Dataset of cycle results, ready for :func:`filsim.io.write_dataset`.

    Dimensions ``cycle``, ``point`` (orbit point, up to the longest period;
    shorter orbits padded with NaN), ``joint``, ``bond``, ``multiplier``,
    ``component``. Variables: ``period``, ``solved_period``, ``residual``
    (relative), ``n_iter``, ``success``, ``on_fallback``, ``seed_index``, ``message``,
    ``state(cycle, point, component)`` (the unknowns ``z``) and, for the
    filament layout, ``curvature(cycle, point, joint)`` [1/length],
    ``bond_length(cycle, point, bond)`` [length], ``orientation(cycle,
    point)`` [rad]; ``floquet_real``/``floquet_imag(cycle, multiplier)``.
    Failed attempts have no orbit points (NaN) and their last iterate in
    ``last_iterate(cycle, component)``.

    ``rest_length`` (or ``attrs['derived.rest_length']``, as written by
    :func:`filsim.io.scene_attrs`) enables the filament variables.
    Attributes: ``attrs`` and :func:`filsim.io.file_attrs`.
    """
    import xarray as xr

    from ..io import file_attrs, index_coordinate, netcdf_attrs, quantity

    attrs = dict(attrs or {})
    results = list(results)
    if rest_length is None and "derived.rest_length" in attrs:
        rest_length = float(attrs["derived.rest_length"])
    size = max((r.z_star.size for r in results), default=0)
    n_cyc = len(results)
    n_pts = max((r.orbit.shape[0] for r in results), default=0)
    n_mult = max((r.floquet.size for r in results), default=0)
    state = np.full((n_cyc, n_pts, size), np.nan)
    last = np.full((n_cyc, size), np.nan)
    mult = np.full((n_cyc, n_mult), np.nan + 0j)
    for i, r in enumerate(results):
        if r.orbit.size:
            state[i, : r.orbit.shape[0]] = r.orbit
        last[i, : r.z_star.size] = r.z_star
        mult[i, : r.floquet.size] = r.floquet
    data = {
        "period": (("cycle",), np.array([r.period for r in results], dtype=np.int32)),
        "solved_period": (("cycle",), np.array([r.solved_period for r in results], np.int32)),
        "residual": (("cycle",), np.array([r.residual_norm for r in results], dtype=np.float64)),
        "n_iter": (("cycle",), np.array([r.n_iter for r in results], dtype=np.int32)),
        "success": (("cycle",), np.array([r.success for r in results], dtype=np.int8)),
        "on_fallback": (("cycle",), np.array([r.on_fallback for r in results], dtype=np.int8)),
        "seed_index": (("cycle",), np.array([r.seed_index for r in results], dtype=np.int32)),
        "message": (("cycle",), np.array([r.message for r in results], dtype=str)),
        "wall_time_s": (("cycle",), np.array([r.wall_time_s for r in results], np.float64)),
        "state": (("cycle", "point", "component"), state),
        "last_iterate": (("cycle", "component"), last),
        "floquet_real": (("cycle", "multiplier"), mult.real.copy()),
        "floquet_imag": (("cycle", "multiplier"), mult.imag.copy()),
    }
    meta = {
        "period": ("minimal period of the orbit in periods T", "1"),
        "solved_period": ("period solved for", "1"),
        "residual": ("relative residual |F|/|X| over the shooting points", "1"),
        "n_iter": ("Newton iterations", "1"),
        "success": ("1 if converged", "1"),
        "on_fallback": ("1 if converged on the search's fallback map (rodas4's)", "1"),
        "seed_index": ("strobe index of the seed, -1 if given", "1"),
        "message": ("solver message", "1"),
        "wall_time_s": ("wall time of the solve", "s"),
        "state": ("orbit points z = (turning angles, l/a, psi_0)", "1"),
        "last_iterate": ("last Newton iterate z (first shooting point)", "1"),
        "floquet_real": ("Floquet multiplier, real part", "1"),
        "floquet_imag": ("Floquet multiplier, imaginary part", "1"),
    }
    coords = {
        "cycle": ("cycle", np.arange(n_cyc), index_coordinate("attempt index (one seed each)")),
        "point": ("point", np.arange(n_pts), index_coordinate("orbit point k, z_k = P^k(z_0)")),
        "component": ("component", np.arange(size), index_coordinate("component of z")),
        "multiplier": (
            "multiplier",
            np.arange(n_mult),
            index_coordinate("Floquet multiplier rank, largest modulus first"),
        ),
    }
    if rest_length is not None and size >= 4 and size % 2 == 0:
        n_beads = (size + 2) // 2
        data["curvature"] = (
            ("cycle", "point", "joint"),
            state[..., : n_beads - 2] / rest_length,
        )
        data["bond_length"] = (
            ("cycle", "point", "bond"),
            state[..., n_beads - 2 : 2 * n_beads - 3] * rest_length,
        )
        data["orientation"] = (("cycle", "point"), state[..., -1])
        meta["curvature"] = ("signed curvature at the joints, turning angle / a", "1/length")
        meta["bond_length"] = ("bond length", "length")
        meta["orientation"] = ("angle of bond 0 to the x axis", "rad")
        joints = np.arange(1, n_beads - 1)
        coords["joint"] = (
            "joint",
            joints,
            index_coordinate("joint index j (between bonds j-1 and j)"),
        )
        coords["arc_length"] = (
            "joint",
            joints * rest_length,
            quantity("rest arc length s = j a of the joint from bead 0", "length"),
        )
        coords["bond"] = (
            "bond",
            np.arange(n_beads - 1),
            index_coordinate("bond index, from bead i to bead i+1"),
        )
    ds = xr.Dataset(data, coords=coords)
    for name, (long_name, units) in meta.items():
        ds[name].attrs.update(quantity(long_name, units), coverage_content_type="modelResult")
    out = file_attrs(
        "filsim periodic orbits of the stroboscopic map",
        "Periodic orbits of the period map of a filament in time-periodic shear flow, solved "
        "by Newton-Krylov shooting from near recurrences of a run's period ends: every "
        "attempt with its residual, orbit points, curvature and Floquet multipliers.",
    )
    out.update(attrs)
    successes = sorted({int(r.period) for r in results if r.success})
    out["cycles.periods"] = ",".join(str(p) for p in sharkovskii_sorted(successes)) or "none"
    out["cycles.leading_period"] = leading_period(successes)
    out["cycles.n_converged"] = len([r for r in results if r.success])
    ds.attrs.update(netcdf_attrs(out))
    return ds
