"""Periodic orbits of a map by single or multiple shooting, with their Floquet multipliers.

:func:`periodic_orbit` turns a map into ``F`` for a period-``p`` orbit and
solves it with :func:`filsim.orbits.newton.newton_krylov_hookstep`, then
post-processes the solution: :func:`minimal_period`, all orbit points,
:func:`floquet_multipliers`.

Convergence is the relative residual ``|F(X)| / |X| <= tol`` over all
shooting points (Euclidean norms of the unknowns). The map is an adaptive
integration, so it is smooth only up to the integrator's error: the scene's
``rtol``/``atol`` must be well below ``tol`` (1e-10 and 1e-12 reach 1e-9 for
N <= 32).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .newton import MAP_ERRORS, held_at_own_anchors, newton_krylov_hookstep

# ==========================================================================
# periodic orbits
# ==========================================================================


@dataclass(frozen=True, eq=False)
class CycleResult:
    """A periodic orbit (or a failed attempt at one).

    z_star: the first orbit point (n,) (the last iterate if not converged).
    period: the minimal period (the solved period when not converged).
    residual_norm: relative residual ``|F| / |X|`` over the shooting points.
    n_iter: Newton iterations. floquet: complex multipliers of ``DP^p`` at
    the orbit, by decreasing modulus (empty if not computed). success,
    message: outcome. seed_index: where the guess came from (-1: given).
    solved_period: the ``p`` solved for (a multiple of ``period``).
    orbit: (period, n) all orbit points, ``orbit[k] = P^k(z_star)``
    (empty (0, n) if not converged). shooting_points: (m, n) the unknowns.
    n_residual, n_jvp: map evaluations for residuals and Jacobian products;
    wall_time_s: time of the solve; history: ``|F|`` per iteration.
    on_fallback: converged on the search's fallback map, not on its own
    (:func:`~filsim.orbits.search.find_cycles`).
    """

    z_star: np.ndarray
    period: int
    residual_norm: float
    n_iter: int
    floquet: np.ndarray
    success: bool
    message: str
    seed_index: int = -1
    solved_period: int = 0
    orbit: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    shooting_points: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    n_residual: int = 0
    n_jvp: int = 0
    wall_time_s: float = 0.0
    history: tuple[float, ...] = ()
    on_fallback: bool = False


def segment_lengths(period: int, n_shoot: int) -> list[int]:
    """Split ``period`` into ``n_shoot`` segments as evenly as possible (longer first)."""
    period, n_shoot = int(period), int(n_shoot)
    if period < 1:
        raise ValueError(f"`period` must be >= 1, got {period}")
    if not 1 <= n_shoot <= period:
        raise ValueError(f"`n_shoot` must be in 1..period = {period}, got {n_shoot}")
    q, r = divmod(period, n_shoot)
    return [q + 1] * r + [q] * (n_shoot - r)


def segment_starts(segments) -> np.ndarray:
    """Map step at which each segment starts: ``0, q_0, q_0 + q_1, ...``."""
    return np.concatenate([[0], np.cumsum(segments)[:-1]]).astype(int)


def _chain_points(fmap, z0, segments) -> np.ndarray:
    """Shooting points ``(m, n)`` from ``z0``: each the image of the one before over its segment."""
    pts = [np.asarray(z0, dtype=np.float64).ravel().copy()]
    for q, o in zip(segments[:-1], segment_starts(segments), strict=False):
        pts.append(fmap.step(pts[-1], q, start=int(o)))
    return np.stack(pts)


def _steps_per_period(fmap) -> int:
    return int(getattr(fmap, "steps_per_period", 1))


# relative distance within which an orbit's points repeating after a divisor of
# its period make that divisor its minimal period (periodic_orbit's default)
MIN_PERIOD_TOL = 1e-6

# solves of a frozen-step map from its own solution (new schedules) before giving up
REANCHOR_ROUNDS = 3


def _segment_maps(fmap, m: int) -> list:
    """One map per shooting segment: a map whose value depends on what it evaluated
    before (the frozen-step NDF's anchors, :meth:`ShapeMap.segment_maps`) gets one
    of its own for each segment, so that a segment always replays the steps recorded
    at its own first state; other maps are shared."""
    if hasattr(fmap, "segment_maps"):
        return fmap.segment_maps(m)
    return [fmap] * m


def _shooting_functions(fmap, segments, size):
    """``F(X)`` and ``J(X) V`` of multiple shooting: ``F_k = P^{q_k}(z_k) - z_{k+1}`` (cyclic).

    Segment ``k`` starts at map step ``o_k`` (:func:`segment_starts`), which
    sets its phase when the map is a fraction of a period.
    """
    m = len(segments)
    starts = segment_starts(segments)
    maps = _segment_maps(fmap, m)

    def residual(flat):
        pts = flat.reshape(m, size)
        images = [maps[k].step(pts[k], segments[k], start=int(starts[k])) for k in range(m)]
        return np.concatenate([fmap.difference(images[k], pts[(k + 1) % m]) for k in range(m)])

    if not fmap.has_jvp:
        return residual, None

    def jvp(flat, vflat):
        pts = flat.reshape(m, size)
        vs = vflat.reshape(m, size)
        return np.concatenate(
            [
                maps[k].jvp(pts[k], vs[k], segments[k], start=int(starts[k])) - vs[(k + 1) % m]
                for k in range(m)
            ]
        )

    return residual, jvp


def _condensed_shooting(fmap, segments, size):
    """The Newton step of multiple shooting by condensation onto the first point.

    The linearised equations ``A_k dz_k - dz_{k+1} = -F_k`` (``A_k`` the
    derivative of segment ``k`` at its own shooting point, indices cyclic)
    give ``dz_{k+1} = A_k dz_k + F_k`` and, closing the cycle, ``(Pi - I)
    dz_0 = -b`` with ``Pi = A_{m-1} ... A_0`` and ``b`` the chain driven by
    the ``F_k`` from ``dz_0 = 0``. GMRES on ``Pi - I`` converges like single
    shooting (the spectrum of ``Pi`` clusters at 0 for a dissipative flow,
    while the block-cyclic system's eigenvalues are the ``m``-th roots of
    ``Pi``'s and spread around a circle), yet each ``A_k`` is linearised on
    its own short segment, so the integrator's error is not amplified over
    the whole period. The chain of each Krylov vector is kept, so the full
    step ``dX`` costs no extra products.
    """
    m = len(segments)
    starts = segment_starts(segments)
    maps = _segment_maps(fmap, m)

    def chain(pts, v, drive=None):
        """``[v, A_0 v (+F_0), A_1(...) (+F_1), ...]`` (m+1 rows); the last closes on row 0."""
        rows = [v]
        for k in range(m):
            nxt = maps[k].jvp(pts[k], rows[-1], segments[k], start=int(starts[k]))
            if drive is not None:
                nxt = nxt + drive[k]
            rows.append(np.asarray(nxt, dtype=np.float64))
        return rows

    def linear_model(flat, fflat):
        pts = flat.reshape(m, size)
        fk = fflat.reshape(m, size)
        base = chain(pts, np.zeros(size), drive=fk)
        b = base[-1]  # dz_m - dz_0 with dz_0 = 0: the closing residual
        base_x = np.concatenate(base[:-1])
        lifted = []

        def matvec(v):
            rows = chain(pts, np.asarray(v, dtype=np.float64))
            lifted.append(np.concatenate(rows[:-1]))
            return rows[-1] - rows[0]

        def lift(y):
            return base_x + np.asarray(lifted[: y.size]).T @ y

        return matvec, b, lift

    return linear_model


def orbit_points(fmap, shooting_points, segments) -> np.ndarray:
    """The orbit's points at period ends, each from the shooting point that precedes it.

    With ``m = fmap.steps_per_period`` map steps per period, the period ends
    are the map steps ``0, m, 2m, ...`` below ``sum(segments)``; ``orbit[k]``
    is integrated from the last shooting point at or before step ``k m``, which
    keeps the error growth of an unstable orbit to one segment.
    """
    m = _steps_per_period(fmap)
    pts = []
    for z, q, o in zip(
        np.atleast_2d(shooting_points), segments, segment_starts(segments), strict=True
    ):
        current = np.asarray(z, dtype=np.float64).copy()
        pos = -(-int(o) // m) * m  # first period end at or after the segment start
        if pos >= o + q:
            continue
        if pos > o:
            current = fmap.step(current, pos - o, start=int(o))
        pts.append(current)
        while pos + m < o + q:
            current = fmap.step(current, m, start=pos)
            pos += m
            pts.append(current)
    return np.stack([fmap.normalize(p) for p in pts])


def minimal_period(points, tol: float = 1e-6, difference=None) -> int:
    """The smallest divisor ``d`` of ``p = len(points)`` with ``points[k + d] = points[k]``.

    ``points`` (p, n) is a closed orbit, ``points[k] = P^k(points[0])``. A
    divisor ``d`` counts when ``max_k |points[(k+d) % p] - points[k]|`` is at
    most ``tol`` times the largest ``|points[k]|``. A converged period-6
    solve that is a period-3 orbit traversed twice gives 3.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    p = pts.shape[0]
    diff = difference or (lambda a, b: a - b)
    scale = max(float(np.max(np.linalg.norm(pts, axis=1))), 1e-300)
    for d in range(1, p):
        if p % d:
            continue
        gap = max(float(np.linalg.norm(diff(pts[(k + d) % p], pts[k]))) for k in range(p))
        if gap <= tol * scale:
            return d
    return p


def floquet_multipliers(
    fmap,
    shooting_points,
    segments,
    n_eig: int = 10,
    dense_max: int = 20,
    tol: float = 1e-10,
    max_restarts: int | None = None,
) -> np.ndarray:
    """Leading eigenvalues of ``DP^p`` at the orbit, by decreasing modulus.

    ``DP^p = DP^{q_{m-1}}(z_{m-1}) ... DP^{q_0}(z_0)`` (each factor linearised
    at its own shooting point). Dense eigenvalues (all ``n``) when ``n <=
    dense_max`` or ``n_eig >= n - 1``; otherwise ``n_eig`` of them by
    implicitly restarted Arnoldi (``scipy.sparse.linalg.eigs``) on the
    Jacobian-vector products (tangent equations or finite differences),
    to ARPACK's relative tolerance ``tol``. Each product integrates the
    whole orbit, so ``max_restarts`` bounds the work; when it runs out, the
    multipliers converged so far are returned (possibly fewer than ``n_eig``).
    """
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

    pts = np.atleast_2d(np.asarray(shooting_points, dtype=np.float64))
    size = pts.shape[1]

    starts = segment_starts(segments)
    maps = _segment_maps(fmap, len(segments))

    def matvec(v):
        v = np.asarray(v, dtype=np.float64).reshape(-1, size)
        for z, q, o, seg_map in zip(pts, segments, starts, maps, strict=True):
            v = np.atleast_2d(seg_map.jvp(z, v if v.shape[0] > 1 else v[0], q, start=int(o)))
        return v

    if size <= dense_max or n_eig >= size - 1:
        jac = matvec(np.eye(size)).T
        vals = np.linalg.eigvals(jac)
    else:
        op = LinearOperator(
            (size, size), matvec=lambda v: matvec(np.real(v)).ravel(), dtype=np.float64
        )
        ncv = min(size, max(2 * n_eig + 1, 20))
        try:
            vals = eigs(
                op,
                k=n_eig,
                which="LM",
                return_eigenvectors=False,
                tol=tol,
                ncv=ncv,
                maxiter=max_restarts,
            )
        except ArpackNoConvergence as err:
            vals = np.asarray(err.eigenvalues)
    order = np.argsort(-np.abs(vals), kind="stable")
    return np.asarray(vals[order], dtype=np.complex128)[: max(n_eig, 0) if n_eig else None]


def periodic_orbit(
    fmap,
    x0,
    period: int,
    *,
    n_shoot: int | None = None,
    tol: float = 1e-9,
    max_iter: int = 30,
    max_krylov: int = 100,
    krylov_tol: float = 1e-4,
    trust_radius: float | None = None,
    floquet: int = 10,
    min_period_tol: float = MIN_PERIOD_TOL,
    seed_index: int = -1,
    condense: bool = True,
    callback: Callable[[dict], None] | None = None,
    coarse_map=None,
    coarse_tol: float = 1e-3,
    floquet_tol: float = 1e-10,
    known_floquet: Callable | None = None,
    jvp_map=None,
    stall_iter: int = 0,
    relax_periods: int = 0,
    floquet_map=None,
) -> CycleResult:
    """Find a period-``period`` orbit of ``fmap`` near ``x0`` and post-process it.

    Parameters
    ----------
    fmap
        An :class:`OrbitMap` (:class:`ShapeMap`, :class:`IteratedMap`, ...).
    x0
        Initial guess: one point (n,), or the shooting points (m, n)
        (``x0[k]`` near ``P^{q_0 + ... + q_{k-1}}(x0[0])``).
    period
        ``p`` in periods: solve ``P^{p s}(z) = z`` with ``s =
        fmap.steps_per_period`` map steps per period (1 for a period map).
    n_shoot
        Number of shooting points ``m`` (segments of :func:`segment_lengths`
        of the ``p s`` map steps); default ``len(x0)`` for a 2-D ``x0``, else
        1. With one point and ``m > 1`` the others are made by iterating the
        map from it.
    tol
        Relative residual ``|F|/|X|`` to reach.
    max_iter, max_krylov, krylov_tol, trust_radius, stall_iter
        See :func:`newton_krylov_hookstep` (``stall_iter`` applies to each
        stage: coarse, then accurate).
    floquet, floquet_tol
        Number of Floquet multipliers to compute (0: none), and ARPACK's
        relative tolerance for them (at most 10 restarts).
    known_floquet
        ``known_floquet(orbit, period)`` returns the multipliers of an orbit
        already found that equals this one, or None; they are then reused
        instead of computed again (the search uses it for duplicates).
    min_period_tol
        Tolerance of :func:`minimal_period`.
    seed_index
        Stored in the result.
    condense
        With several shooting points, solve each Newton step condensed on
        the first point (:func:`_condensed_shooting`; needs ``fmap.jvp``,
        finite differences of each segment when ``has_jvp`` is False) rather
        than by GMRES on the whole block-cyclic system.
    callback
        Passed to :func:`newton_krylov_hookstep` (called at every trial step).
    coarse_map, coarse_tol
        Optional cheaper version of ``fmap`` (the same map integrated at a
        looser tolerance, :meth:`ShapeMap.with_rtol`): Newton runs on it
        until ``|F|/|X| <= coarse_tol`` (or all but 3 of the iterations are
        used), then on ``fmap`` from there; ``max_iter`` counts both. Far from the orbit
        the map's accuracy is wasted, and a 100x looser tolerance costs about
        3x less with a fourth-order method.
    jvp_map
        Optional map whose Jacobian-vector products replace ``fmap``'s in the
        accurate Newton stage (the same flow at
        a looser tolerance, :meth:`ShapeMap.with_rtol`); the residual is still
        ``fmap``'s, so the orbit is converged on the accurate map. An inexact
        Jacobian only slows Newton from quadratic to linear convergence with
        ratio about ``|(DF)^-1| |DF - DF_jvp|``: with the tangent error ``~1e-6``
        of a 1e-8 map and ``|(DF)^-1| = 1/|1 - lambda|`` this is far below 1
        unless a multiplier ``lambda`` is within ``~1e-5`` of 1, while each
        product costs 6x less than at 1e-10.

    floquet_map
        Optional map whose products give the Floquet multipliers (the same flow at a
        tighter tolerance, :meth:`ShapeMap.with_rtol`; its steps per period are set to
        ``fmap``'s); None: ``fmap``.
    relax_periods
        ``k > 0``: every Newton trial point is mapped ``k`` times around the
        orbit (``k p`` periods from the first shooting point; the others are
        rebuilt from it) before its residual counts (``relax`` of
        :func:`newton_krylov_hookstep`). For stable orbits with a multiplier
        near 1, where the Newton step along the slow direction is long and
        the map curved on that scale: the map's own contraction removes what
        the step did to the fast directions (sigma 1.25, mubar 3.35e4: 1e-4 to
        3e-9 in 5 iterations with k = 5, against a crawl at 1e-6 without).
        Unstable directions grow by ``|lambda|^k``, so it is for stable orbits.

    Returns
    -------
    CycleResult
        On success ``period`` is the minimal period, ``orbit`` its points
        and ``floquet`` the multipliers of ``DP^period``; otherwise
        ``success`` is False and ``message`` and ``residual_norm`` tell how
        far it got.
    """
    start = time.perf_counter()
    p = int(period)
    n_steps = p * _steps_per_period(fmap)
    guess = np.asarray(x0, dtype=np.float64)
    if guess.ndim == 1:
        m = 1 if n_shoot is None else int(n_shoot)
        segments = segment_lengths(n_steps, m)
        try:
            pts = _chain_points(fmap, guess, segments)
        except MAP_ERRORS as err:
            return _failed(guess, p, f"could not build shooting points: {err}", seed_index, start)
    elif guess.ndim == 2:
        pts = guess.copy()
        m = pts.shape[0]
        if n_shoot is not None and int(n_shoot) != m:
            raise ValueError(f"`n_shoot` = {n_shoot} but `x0` holds {m} shooting points")
        segments = segment_lengths(n_steps, m)
    else:
        raise ValueError(f"`x0` must be (n,) or (m, n), got shape {guess.shape}")
    size = pts.shape[1]

    def relaxer(the_map):
        if relax_periods <= 0:
            return None
        # a frozen-step map: the turns and the chain replay the schedules of the solve's
        # first trial point, so that the relaxed residual is smooth too
        turns_map, *chain_maps = _segment_maps(the_map, len(segments))

        def relax(flat):
            current = turns_map.step(flat[:size], int(relax_periods) * n_steps, start=0)
            pts = [current]
            for q, o, seg_map in zip(
                segments[:-1], segment_starts(segments), chain_maps, strict=False
            ):
                pts.append(seg_map.step(pts[-1], q, start=int(o)))
            return np.stack(pts).ravel()

        return relax

    def solve(the_map, x_start, the_tol, iterations, radius, jac_map=None):
        jac_map = the_map if jac_map is None else jac_map
        residual, _ = _shooting_functions(the_map, segments, size)
        _, jvp = _shooting_functions(jac_map, segments, size)
        linear_model = _condensed_shooting(jac_map, segments, size) if condense and m > 1 else None
        return newton_krylov_hookstep(
            residual,
            x_start,
            jvp=jvp,
            linear_model=linear_model,
            callback=callback,
            tol=the_tol,
            max_iter=iterations,
            max_krylov=max_krylov,
            krylov_tol=krylov_tol,
            trust_radius=radius,
            fd_noise=the_map.fd_noise,
            stall_iter=stall_iter,
            relax=relaxer(the_map),
        )

    x_start, stages = pts.ravel(), []
    if coarse_map is not None:
        # the cheap map takes the iterate into the basin; the accurate one finishes
        first = solve(coarse_map, x_start, coarse_tol, max(max_iter - 3, 1), trust_radius)
        stages.append(first)
        if first.relative_residual < 1.0 and np.all(np.isfinite(first.x)):
            x_start = first.x
    if stages and stages[-1].stalled:
        res = stages[-1]  # far above the coarse map's noise: the accurate one would stall too
    else:
        used = sum(r.n_iter for r in stages)
        res = solve(fmap, x_start, tol, max(max_iter - used, 1), trust_radius, jvp_map)
        stages.append(res)
        # a frozen-step map converged with the schedules of the solve's first states,
        # one set per segment: the segments' maps differ by their integration error,
        # which a period at large mubar amplifies to 1e-2 (at sigma 1, mubar 1.67e6 a
        # period-1 orbit came out as "period 3" that way). So the solution counts only
        # once the schedules recorded at its own points (the NDF's own adaptive steps)
        # hold it within tol without another iteration; solved again from it until then
        if getattr(fmap, "anchored", False) and res.success:

            def resolve(x):
                used = sum(r.n_iter for r in stages)
                again = solve(fmap, x, tol, max(max_iter - used, 4), trust_radius, jvp_map)
                stages.append(again)
                return again

            res = held_at_own_anchors(resolve, res, REANCHOR_ROUNDS, "its own points")
    shoot = res.x.reshape(m, size)
    history = tuple(h for r in stages for h in r.history)
    common = dict(
        residual_norm=res.relative_residual,
        n_iter=sum(r.n_iter for r in stages),
        seed_index=int(seed_index),
        solved_period=p,
        shooting_points=np.stack([fmap.normalize(z) for z in shoot]),
        n_residual=sum(r.n_residual for r in stages),
        n_jvp=sum(r.n_jvp for r in stages),
        history=history,
    )
    if not res.success:
        return CycleResult(
            z_star=fmap.normalize(shoot[0]),
            period=p,
            floquet=np.empty(0, dtype=np.complex128),
            success=False,
            message=res.message,
            orbit=np.empty((0, size)),
            wall_time_s=time.perf_counter() - start,
            **common,
        )
    message = res.message
    try:
        orbit = orbit_points(fmap, shoot, segments)
        d = minimal_period(orbit, min_period_tol, fmap.difference)
        if d < p:
            message += f"; minimal period {d} (solved for {p})"
            orbit = orbit[:d]
            # DP^d: the shooting points inside the first d periods, the segment
            # that crosses d periods cut there (the chain closes on z_0)
            end = d * _steps_per_period(fmap)
            offs = segment_starts(segments)
            keep = offs < end
            shoot_d = shoot[keep]
            kept = zip(np.asarray(segments)[keep], offs[keep], strict=True)
            segs = [int(min(q, end - o)) for q, o in kept]
        else:
            shoot_d, segs = shoot, segments
        known = known_floquet(orbit, int(d)) if known_floquet is not None else None
        if known is not None:
            mult = np.asarray(known, dtype=np.complex128)
            message += "; an orbit found before (its multipliers reused)"
        elif floquet:
            mult = floquet_multipliers(
                fmap
                if floquet_map is None
                else floquet_map.with_steps_per_period(_steps_per_period(fmap)),
                shoot_d,
                segs,
                n_eig=floquet,
                tol=floquet_tol,
                max_restarts=10,
            )
        else:
            mult = np.empty(0, dtype=np.complex128)
    except MAP_ERRORS as err:
        return CycleResult(
            z_star=fmap.normalize(shoot[0]),
            period=p,
            floquet=np.empty(0, dtype=np.complex128),
            success=False,
            message=f"{res.message}; post-processing failed: {err}",
            orbit=np.empty((0, size)),
            wall_time_s=time.perf_counter() - start,
            **common,
        )
    return CycleResult(
        z_star=orbit[0],
        period=int(d),
        floquet=mult,
        success=True,
        message=message,
        orbit=orbit,
        wall_time_s=time.perf_counter() - start,
        **common,
    )


def _failed(guess, period, message, seed_index, start):
    z = np.asarray(guess, dtype=np.float64)
    z0 = z.ravel() if z.ndim == 1 else z[0]
    return CycleResult(
        z_star=z0.copy(),
        period=int(period),
        residual_norm=math.nan,
        n_iter=0,
        floquet=np.empty(0, dtype=np.complex128),
        success=False,
        message=message,
        seed_index=int(seed_index),
        solved_period=int(period),
        orbit=np.empty((0, z0.size)),
        shooting_points=np.atleast_2d(z).copy(),
        wall_time_s=time.perf_counter() - start,
    )
