"""Pseudo-arclength continuation of periodic orbits, and the bifurcations along a branch.

A period-``p`` orbit of a map ``P_lambda`` solves the multiple-shooting
equations ``F_k(X, lambda) = P^{q_k}(z_k) - z_{k+1} = 0`` (:mod:`.shooting`).
Natural-parameter continuation (:mod:`.continuation`) fixes ``lambda`` and
stops where ``F_X`` becomes singular: at a fold. Here ``lambda`` is an unknown
too, ``Y = (X, p)`` with ``p = lambda / scale``, and each new point solves

    F(Y) = 0,    t . (Y - Y_k - h t) = 0,

the second equation putting it on the hyperplane normal to the unit tangent
``t`` of the branch at the last point ``Y_k``, a distance ``h`` along it (Keller's
pseudo-arclength). The bordered matrix ``[F_X F_p; t^T]`` stays regular at a
fold, so the branch turns round it. The corrector is
:func:`~filsim.orbits.newton.newton_krylov_hookstep`, its GMRES
right-preconditioned by the LU of the last point's bordered matrix (the
filament's shooting systems at large mubar are out of GMRES's reach without
it); the tangent of each point
solves ``[F_X F_p; t_k^T] t = e_last`` (so it keeps the orientation of the last
one) with the dense Jacobians of the segments, whose product is the monodromy
matrix ``DP^p`` whose eigenvalues are the Floquet multipliers.

Between two points of a branch four signs are watched:

* ``dp/ds``, the tangent's parameter component: it changes at a **fold** (a
  limit point, where a real multiplier goes through +1 and two orbits meet);
* ``prod (mu_i - 1)``: it changes when a real multiplier goes through +1; with
  ``dp/ds`` unchanged that is a **branch point** (another branch crosses);
* ``prod (mu_i + 1)``: a real multiplier through -1, a **period doubling**
  (flip); the doubled branch leaves along the multiplier's eigenvector;
* ``prod_{i<j} (mu_i mu_j - 1)``: a complex pair through the unit circle, a
  **torus** (Neimark–Sacker) bifurcation; the same sign changes when two real
  multipliers have product 1, a **neutral saddle**, which is no bifurcation and
  is named so.

A change is located by bisection of the arclength step from the point before
it, down to ``locate_tol``. Both bracket ends are converged orbits, so the
crossing of a multiplier lies between their parameters; a fold's parameter
``lambda*`` is the extremum of ``lambda(s)``, above both ends (for a maximum) and
below ``lambda_end + |d lambda / ds| Delta s`` from either end (``|d lambda / ds|``
being monotone across a simple fold), a bracket of width ``O(Delta s^2)``.

Stations (``ArclengthSettings.stations``) are parameters at which the branch's
orbit is converged as well, the parameter fixed, each time a step passes one:
a grid's rows, so that the orbits found there can be compared with the
branch's own.

A period doubling is switched to by starting the period-``2p`` equations at the
located point displaced along the eigenvector ``v`` of the multiplier -1 (the
second half of the doubled orbit displaced by ``-v``, which is where ``DP^p``
takes ``v``) with the parameter fixed, the direction of the new branch at a flip.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .bifurcations import (
    PERIOD_DOUBLING,
    Bifurcation,
    BranchPoint,
    changes,
    located,
    signatures,
)
from .newton import EPS, MAP_ERRORS, held_at_own_anchors, newton_krylov_hookstep
from .shooting import (
    _steps_per_period,
    minimal_period,
    orbit_points,
    periodic_orbit,
    segment_lengths,
    segment_starts,
)

# dense Jacobians of recorded points kept for the corrector's preconditioner (a bisection
# steps from the point before a bifurcation, a station from the point after it)
KEPT_JACOBIANS = 3


@dataclass
class Branch:
    """A branch of period-``period`` orbits in the order it was followed.

    origin: where it started (``"start"``, or the period doubling it was
    switched from, as ``"period doubling of branch k at lambda"``). message:
    why it ended. failures: arclength steps that were rejected (``(s, why)``).
    segments: the map steps of each shooting segment. n_map, n_jvp: segment
    integrations for residuals and for Jacobian products (a dense segment
    Jacobian counts as ``n`` products); wall_time_s: time spent following it.
    stations: the orbits converged at the parameters of ``ArclengthSettings.stations``
    that a step passed, the parameter fixed, in the order passed (a branch that turns
    at a fold and comes back passes a station twice).
    """

    period: int
    segments: list[int]
    points: list[BranchPoint] = field(default_factory=list)
    bifurcations: list[Bifurcation] = field(default_factory=list)
    origin: str = "start"
    message: str = ""
    failures: list[tuple[float, str]] = field(default_factory=list)
    n_map: int = 0
    n_jvp: int = 0
    wall_time_s: float = 0.0
    stations: list[BranchPoint] = field(default_factory=list)


# ==========================================================================
# the orbit equations with the parameter as an unknown
# ==========================================================================


class _OrbitEquations:
    """``F(X, p)`` of multiple shooting, its derivatives and dense Jacobians.

    The unknowns are ``Y = (w X, p)``: with ``weight`` ``w`` below 1 the arclength
    weighs the orbit's unknowns less against the parameter (``ArclengthSettings.rms_state``).
    """

    def __init__(self, map_at, segments, size, scale, noise, weight=1.0):
        self.map_at = map_at
        self.segments = [int(q) for q in segments]
        self.starts = segment_starts(self.segments)
        self.m = len(self.segments)
        self.size = int(size)
        self.scale = float(scale)
        self.noise = float(noise)
        self.weight = float(weight)
        self._maps: dict[float, object] = {}
        self._fp_key: bytes | None = None
        self._fp: np.ndarray | None = None
        self.n_map = 0
        self.n_jvp = 0

    def fmap(self, p: float):
        """The map at scaled parameter ``p`` (the last few kept)."""
        key = float(p)
        if key not in self._maps:
            if len(self._maps) > 8:
                self._maps.clear()
            self._maps[key] = self.map_at(key * self.scale)
        return self._maps[key]

    def reanchor(self, y) -> bool:
        """Forget the anchors of the map at ``y``'s parameter (frozen steps), so that the
        next evaluations replay the steps recorded at the next state evaluated; returns
        whether the map is anchored (False: nothing to forget). The maps of one follower
        share one book over the parameter (``filament_branches``)."""
        f = self.fmap(float(y[-1]))
        if not getattr(f, "anchored", False):
            return False
        f.book.clear()
        self._fp_key = None
        return True

    def split(self, y):
        """``(X, p)`` of ``Y``."""
        return y[:-1].reshape(self.m, self.size) / self.weight, float(y[-1])

    def y_from(self, x, p: float) -> np.ndarray:
        """``Y`` of the shooting points ``x`` (m, n) and the scaled parameter ``p``."""
        return np.concatenate([self.weight * np.asarray(x, dtype=np.float64).ravel(), [p]])

    def plain(self, t) -> np.ndarray:
        """A direction in ``Y`` as the unit direction in the unweighted ``(X, p)``."""
        out = np.concatenate([t[:-1] / self.weight, t[-1:]])
        return out / np.linalg.norm(out)

    def plain_norm(self, y) -> float:
        """``|(X, p)|``, the norm that a relative residual refers to, whatever the weight."""
        return math.hypot(float(np.linalg.norm(y[:-1])) / self.weight, float(y[-1]))

    def residual(self, y) -> np.ndarray:
        x, p = self.split(y)
        f = self.fmap(p)
        self.n_map += self.m
        images = [f.step(x[k], self.segments[k], start=int(self.starts[k])) for k in range(self.m)]
        return np.concatenate([f.difference(images[k], x[(k + 1) % self.m]) for k in range(self.m)])

    def parameter_derivative(self, y) -> np.ndarray:
        """``dF/dp`` by central differences, step ``noise^(1/3) max(|p|, 1)`` (kept for ``y``)."""
        key = y.tobytes()
        if key != self._fp_key:
            p = float(y[-1])
            delta = max(self.noise, EPS) ** (1.0 / 3.0) * max(abs(p), 1.0)
            up, down = y.copy(), y.copy()
            up[-1], down[-1] = p + delta, p - delta
            self._fp = (self.residual(up) - self.residual(down)) / (2.0 * delta)
            self._fp_key = key
        return self._fp

    def jvp(self, y, v) -> np.ndarray:
        """``F_X v_X + F_p v_p``."""
        x, p = self.split(y)
        f = self.fmap(p)
        vx = v[:-1].reshape(self.m, self.size) / self.weight
        self.n_jvp += self.m
        rows = [
            np.asarray(f.jvp(x[k], vx[k], self.segments[k], start=int(self.starts[k])))
            - vx[(k + 1) % self.m]
            for k in range(self.m)
        ]
        out = np.concatenate(rows)
        if v[-1] != 0.0:
            out = out + v[-1] * self.parameter_derivative(y)
        return out

    def segment_jacobians(self, y) -> list[np.ndarray]:
        """Dense ``DP^{q_k}(z_k)`` (n, n) of every segment."""
        x, p = self.split(y)
        f = self.fmap(p)
        eye = np.eye(self.size)
        self.n_jvp += self.m * self.size
        return [
            np.atleast_2d(f.jvp(x[k], eye, self.segments[k], start=int(self.starts[k]))).T
            for k in range(self.m)
        ]

    def jacobian(self, y, blocks) -> np.ndarray:
        """Dense ``[F_X F_p]`` (m n, m n + 1) from the segments' Jacobians."""
        n, m = self.size, self.m
        a = np.zeros((m * n, m * n + 1))
        for k in range(m):
            a[k * n : (k + 1) * n, k * n : (k + 1) * n] = blocks[k]
            nxt = (k + 1) % m
            a[k * n : (k + 1) * n, nxt * n : (nxt + 1) * n] -= np.eye(n)
        a[:, :-1] /= self.weight
        a[:, -1] = self.parameter_derivative(y)
        return a


def _angle(a, b) -> float:
    """Angle between two unit vectors [rad]."""
    return math.acos(min(1.0, max(-1.0, float(a @ b))))


def _tangent(jac, previous) -> np.ndarray:
    """Unit null vector of ``jac`` (rows ``N``, ``N + 1`` columns) on ``previous``'s side."""
    bordered = np.vstack([jac, previous[None, :]])
    rhs = np.zeros(bordered.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(bordered, rhs)
    return t / np.linalg.norm(t)


def _monodromy(blocks) -> np.ndarray:
    out = np.eye(blocks[0].shape[0])
    for b in blocks:
        out = b @ out
    return out


def _sorted_multipliers(mono) -> np.ndarray:
    vals = np.linalg.eigvals(mono)
    return np.asarray(vals[np.argsort(-np.abs(vals), kind="stable")], dtype=np.complex128)


# ==========================================================================
# following a branch
# ==========================================================================


@dataclass(frozen=True)
class ArclengthSettings:
    """How a branch is followed.

    step, min_step, max_step: arclength steps (scaled units). A rejected
    step is halved; below ``min_step`` the branch ends. After a step that
    converged in at most ``easy_iter`` iterations the next is ``growth``
    times longer. max_turn: largest angle (radians) between consecutive
    tangents; a larger one rejects the step (a jump to another branch).
    tol, max_iter: the corrector's relative residual and iterations.
    locate_tol: arclength width to which a bifurcation is bisected.
    max_points: points per branch at most. max_time_s: wall time per branch
    at most [s], checked before each step (a bound on a job's time; a branch
    cut by it says so). bounds: ``(low, high)`` of
    ``lambda``; the branch ends at the first point outside. rms_state: measure the
    orbit's part of the arclength by its root mean square over the ``m n`` shooting
    unknowns instead of its Euclidean norm (weight ``1 / sqrt(m n)``), so that a step
    in the parameter does not shrink as ``sqrt(m n)`` where the orbit changes with it;
    ``max_turn`` then bounds the turn of the unweighted tangent too, since the
    weighted one, dominated by the parameter, hardly turns where the orbit jumps.
    stations: values of ``lambda`` at which the branch's orbit is converged as well, the
    parameter fixed, wherever a step passes one (``Branch.stations``): the grid's rows,
    say, so that an orbit found there can be compared with the branch's own.
    reanchor_rounds: on an anchored map (frozen steps), the solves from a converged point
    with the steps recorded at it, at most, before the point is rejected (0: a point
    solved with its predictor's steps is accepted as it is).
    """

    step: float = 0.02
    min_step: float = 1e-6
    max_step: float = 0.05
    growth: float = 1.5
    easy_iter: int = 3
    max_turn: float = 0.3
    tol: float = 1e-12
    max_iter: int = 20
    locate_tol: float = 1e-6
    max_points: int = 500
    max_time_s: float = math.inf
    bounds: tuple[float, float] = (-math.inf, math.inf)
    rms_state: bool = False
    stations: tuple[float, ...] = ()
    reanchor_rounds: int = 3

    def weight(self, n_unknowns: int) -> float:
        """The weight of the orbit's unknowns in the arclength."""
        return 1.0 / math.sqrt(n_unknowns) if self.rms_state else 1.0


class _Follower:
    """Corrector, point records and bisection on one set of orbit equations."""

    def __init__(self, eq: _OrbitEquations, period, settings, measure, say):
        self.eq = eq
        self.period = int(period)
        self.settings = settings
        self.measure = measure
        self.say = say
        # the dense [F_X F_p] of the last few recorded points, by id (with the point,
        # which keeps the id taken while it is here): the corrector's preconditioner
        self._jacobians: dict[int, tuple[BranchPoint, np.ndarray]] = {}
        self.predictor_iter = 0  # Newton iterations of the last corrector's first solve

    def _keep_jacobian(self, point: BranchPoint, jac: np.ndarray) -> None:
        while len(self._jacobians) >= KEPT_JACOBIANS:
            self._jacobians.pop(next(iter(self._jacobians)))
        self._jacobians[id(point)] = (point, jac)

    def _preconditioned(self, jvp, point, normal, jacobian=None):
        """``linear_model`` of the Newton solver: GMRES on ``J M^-1``, right-preconditioned
        by the LU of ``M = [F_X F_p; normal^T]`` at ``point`` (a recorded point near the
        solution), or None without one. Unpreconditioned, GMRES on the bordered
        multiple-shooting system took its full 100 dimensions at every iteration at
        sigma 1, mubar 9.57e5 and Newton stalled at |F| 1e-5."""
        if jacobian is None:
            if id(point) not in self._jacobians:
                return None
            jacobian = self._jacobians[id(point)][1]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            lu = scipy.linalg.lu_factor(np.vstack([jacobian, normal[None, :]]), check_finite=False)
        pivots = np.abs(np.diag(lu[0]))
        if not np.all(np.isfinite(lu[0])) or pivots.min() <= 1e-13 * pivots.max():
            return None  # singular (a bifurcation): GMRES on the bare system

        def linear_model(y, fy):
            directions = []
            # M^-1 / c with |M^-1 F| = c |F|: then u = c M dx has the size of the step dx,
            # which the solver's trust region bounds
            f_norm = float(np.linalg.norm(fy))
            c = float(np.linalg.norm(scipy.linalg.lu_solve(lu, fy, check_finite=False)))
            c = c / f_norm if f_norm > 0 and c > 0 else 1.0

            def matvec(u):
                v = scipy.linalg.lu_solve(lu, u, check_finite=False) / c
                directions.append(v)
                return jvp(y, v)

            def lift(coefficients):
                return np.asarray(directions[: coefficients.size]).T @ coefficients

            return matvec, fy, lift

        return linear_model

    def correct(self, y_pred, normal, near: BranchPoint | None = None, jacobian=None):
        """Solve ``F = 0`` on the hyperplane through ``y_pred`` normal to ``normal``
        (preconditioned by ``jacobian``, a dense ``[F_X F_p]`` near the solution, or by
        that of the recorded point ``near``, if kept)."""
        eq = self.eq

        def residual(y):
            return np.concatenate([eq.residual(y), [normal @ (y - y_pred)]])

        def jvp(y, v):
            return np.concatenate([eq.jvp(y, v), [normal @ v]])

        model = self._preconditioned(jvp, near, normal, jacobian)

        def solve(y_start, iterations):
            # the tolerance is relative to |(X, p)|, not to the weighted |Y|: Newton stops
            # at |F| <= tol' |Y|, so tol' = tol |(X, p)| / |Y|
            return newton_krylov_hookstep(
                residual,
                y_start,
                jvp=jvp,
                linear_model=model,
                tol=self.settings.tol * eq.plain_norm(y_start) / float(np.linalg.norm(y_start)),
                max_iter=iterations,
                fd_noise=eq.noise,
            )

        # frozen steps: the whole solve replays the steps recorded at the predictor, one
        # smooth map in the orbit and the parameter; the point then counts only once the
        # steps recorded at itself hold it within tol without another iteration (solved
        # again from it until then), as in the search (filsim.orbits.shooting)
        anchored = eq.reanchor(y_pred)
        res = solve(y_pred, self.settings.max_iter)
        iterations = [res.n_iter]
        self.predictor_iter = res.n_iter
        if anchored and res.success and self.settings.reanchor_rounds > 0:

            def resolve(y):
                eq.reanchor(y)
                again = solve(y, max(self.settings.max_iter - sum(iterations), 4))
                iterations.append(again.n_iter)
                return again

            res = held_at_own_anchors(resolve, res, self.settings.reanchor_rounds, "its own point")
        plain = res.residual_norm / max(eq.plain_norm(res.x), 1e-300)
        return dataclasses.replace(res, relative_residual=plain, n_iter=sum(iterations))

    def record(self, y, previous_tangent, arclength, residual, n_iter) -> BranchPoint:
        eq = self.eq
        blocks = eq.segment_jacobians(y)
        jac = eq.jacobian(y, blocks)
        t = _tangent(jac, previous_tangent)
        x, p = eq.split(y)
        fmap = eq.fmap(p)
        orbit = orbit_points(fmap, x, eq.segments)
        mu = _sorted_multipliers(_monodromy(blocks))
        point = BranchPoint(
            parameter=p * eq.scale,
            arclength=float(arclength),
            shooting_points=x.copy(),
            tangent=t,
            orbit=orbit,
            floquet=mu,
            minimal_period=minimal_period(orbit, 1e-6, fmap.difference),
            residual=float(residual),
            n_iter=int(n_iter),
            measure=float(self.measure(orbit)),
        )
        self._keep_jacobian(point, jac)
        return point

    def y_of(self, point: BranchPoint) -> np.ndarray:
        return self.eq.y_from(point.shooting_points, point.parameter / self.eq.scale)

    def step_from(self, point: BranchPoint, h: float):
        """The point a step ``h`` along ``point``'s tangent, or ``(None, why)``."""
        y0 = self.y_of(point)
        y_pred = y0 + h * point.tangent
        try:
            res = self.correct(y_pred, point.tangent, near=point)
        except MAP_ERRORS as err:
            return None, f"map failed: {err}"
        if not res.success:
            return None, res.message
        if float(np.linalg.norm(res.x - y_pred)) > abs(h):
            return None, "the corrector moved further than the step (another branch?)"
        try:
            new = self.record(res.x, point.tangent, point.arclength + h, res.relative_residual,
                              res.n_iter)  # fmt: skip
        except (MAP_ERRORS, np.linalg.LinAlgError) as err:
            return None, f"tangent or multipliers failed: {err}"
        turn = _angle(new.tangent, point.tangent)
        if turn > self.settings.max_turn:
            return None, f"the tangent turned by {turn:.3g} rad"
        if self.eq.weight != 1.0:
            # weighted, a jump onto a nearby branch can turn the orbit's direction a lot and
            # the weighted tangent, dominated by the parameter, little
            plain = _angle(self.eq.plain(new.tangent), self.eq.plain(point.tangent))
            if plain > self.settings.max_turn:
                return None, f"the unweighted tangent turned by {plain:.3g} rad"
        return new, ""

    def station(self, before: BranchPoint, after: BranchPoint, value: float):
        """The orbit at ``lambda = value``, which the step from ``before`` to ``after``
        passed: solved with the parameter fixed from the chord between them, or
        ``(None, why)``."""
        eq = self.eq
        y_a, y_b = self.y_of(before), self.y_of(after)
        q = float(value) / eq.scale
        t = (q - y_a[-1]) / (y_b[-1] - y_a[-1])
        y_pred = (1.0 - t) * y_a + t * y_b
        y_pred[-1] = q
        normal = np.zeros_like(y_pred)
        normal[-1] = 1.0
        try:
            res = self.correct(y_pred, normal, near=after)
            if not res.success:
                return None, res.message
            s = before.arclength + t * (after.arclength - before.arclength)
            return self.record(res.x, after.tangent, s, res.relative_residual, res.n_iter), ""
        except (MAP_ERRORS, np.linalg.LinAlgError) as err:
            return None, f"map, tangent or multipliers failed: {err}"

    def stations_passed(self, branch: Branch, before: BranchPoint, after: BranchPoint):
        """Converge the branch at every station the step from ``before`` to ``after``
        passed (its end included, its start not)."""
        a, b = before.parameter, after.parameter
        lo, hi = sorted((a, b))
        for value in sorted(self.settings.stations, reverse=b < a):
            if not (lo < value < hi or value == b):
                continue
            got, why = (after, "") if value == b else self.station(before, after, value)
            if got is None:
                branch.failures.append((after.arclength, f"station lambda = {value:.10g}: {why}"))
                self.say(f"    station lambda = {value:.10g} not converged ({why})")
                continue
            branch.stations.append(got)
            self.say(f"    station lambda = {value:.10g}: measure {got.measure:.6g}, "
                     f"{got.n_unstable} unstable, {got.n_iter} iterations")  # fmt: skip

    def locate(self, index, before: BranchPoint, after: BranchPoint, name: str, kind: str):
        """Bisect the step from ``before`` to ``after`` on the sign ``name``."""
        lo, hi = before, after
        want = signatures(before)[name]
        h_lo, h_hi = 0.0, after.arclength - before.arclength
        while abs(h_hi - h_lo) > self.settings.locate_tol:
            mid_h = 0.5 * (h_lo + h_hi)
            mid, _ = self.step_from(before, mid_h)
            if mid is None:
                break
            if signatures(mid)[name] == want:
                lo, h_lo = mid, mid_h
            else:
                hi, h_hi = mid, mid_h
        return located(index, lo, hi, name, kind, self.eq.scale)

    def detect(self, index, before: BranchPoint, after: BranchPoint) -> list[Bifurcation]:
        return [
            self.locate(index, before, after, name, kind) for name, kind in changes(before, after)
        ]

    def follow(self, branch: Branch, first: BranchPoint):
        """Follow ``branch`` from its point ``first`` until it ends; the work is added to it."""
        start, n_map, n_jvp = time.perf_counter(), self.eq.n_map, self.eq.n_jvp
        self._follow(branch, first)
        branch.wall_time_s += time.perf_counter() - start
        branch.n_map += self.eq.n_map - n_map
        branch.n_jvp += self.eq.n_jvp - n_jvp
        return branch

    def _follow(self, branch: Branch, first: BranchPoint):
        cfg = self.settings
        low, high = cfg.bounds
        branch.points.append(first)
        h = cfg.step
        started = time.perf_counter()
        while len(branch.points) < cfg.max_points:
            if time.perf_counter() - started > cfg.max_time_s:
                branch.message = f"time budget of {cfg.max_time_s:g} s spent"
                return branch
            last = branch.points[-1]
            new, why = self.step_from(last, h)
            # the predictor's solve, not the re-anchoring rounds, says how good the step
            # was (taken before a bisection or a station solves again)
            easy = self.predictor_iter <= cfg.easy_iter
            if new is None:
                branch.failures.append((last.arclength + h, why))
                h *= 0.5
                self.say(f"    step {h * 2:.3g} rejected ({why}); halved")
                if h < cfg.min_step:
                    branch.message = (
                        f"no step above min_step {cfg.min_step:g} from lambda = "
                        f"{last.parameter:.10g} (last: {why})"
                    )
                    return branch
                continue
            for bif in self.detect(len(branch.points) - 1, last, new):
                branch.bifurcations.append(bif)
                lo, hi = bif.parameter_bracket
                self.say(f"    {bif.kind} at lambda in [{lo:.10g}, {hi:.10g}], "
                         f"multiplier {bif.multiplier:.6g}")  # fmt: skip
            branch.points.append(new)
            self.say(f"  s = {new.arclength:.6g}: lambda = {new.parameter:.10g}, "
                     f"measure {new.measure:.6g}, {new.n_unstable} unstable, "
                     f"{new.n_iter} iterations")  # fmt: skip
            self.stations_passed(branch, last, new)
            if new.minimal_period < branch.period:
                branch.message = (
                    f"the orbit has minimal period {new.minimal_period} at lambda = "
                    f"{new.parameter:.10g}: it merged into a shorter one"
                )
                return branch
            if not low <= new.parameter <= high:
                branch.message = f"left the bounds at lambda = {new.parameter:.10g}"
                return branch
            if easy:
                h = min(h * cfg.growth, cfg.max_step)
        branch.message = f"{cfg.max_points} points"
        return branch


# ==========================================================================
# the driver
# ==========================================================================


def _first_component(orbit) -> float:
    return float(orbit[0, 0])


def follow_branches(
    map_at: Callable[[float], object],
    guess,
    period: int,
    start: float,
    *,
    direction: float = 1.0,
    n_shoot: int = 1,
    scale: float = 1.0,
    settings: ArclengthSettings = ArclengthSettings(),
    measure: Callable[[np.ndarray], float] = _first_component,
    switch_doublings: int = 0,
    switch_amplitude: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Branch]:
    """Follow a period-``period`` orbit in ``lambda`` by pseudo-arclength, and its doublings.

    Parameters
    ----------
    map_at
        ``map_at(lambda)`` returns the map at that parameter (an
        :class:`~filsim.orbits.maps.OrbitMap`).
    guess
        One point (n,) or the shooting points (n_shoot, n) of an orbit near
        ``start``; it is first converged at ``lambda = start``.
    direction
        The sign of ``d lambda / ds`` at the start.
    n_shoot
        Shooting points (segments of the ``period * steps_per_period`` steps).
    scale
        ``p = lambda / scale`` is the unknown, so that a step weighs the
        parameter like the orbit's unknowns (the filament's mubar: its start).
    settings
        :class:`ArclengthSettings`: steps and ``locate_tol`` in scaled
        arclength, ``bounds`` in ``lambda``.
    measure
        ``measure(orbit (period, n)) -> float``, the orbit measure stored
        per point (default: the first component of the first orbit point).
    switch_doublings
        How many generations of period doublings to switch onto and follow.
    switch_amplitude
        Displacement along the flip's eigenvector at a switch (scaled
        units; default ``settings.step``).
    progress
        Receives one line per point and per event.

    Returns
    -------
    list of :class:`Branch`
        The branch from ``start`` first, then each doubled branch.
    """
    say = progress or (lambda line: None)
    scale = float(scale)
    if not scale > 0:
        raise ValueError(f"`scale` must be positive, got {scale}")
    fmap = map_at(float(start))
    s = _steps_per_period(fmap)
    x0 = np.asarray(guess, dtype=np.float64)
    segments = segment_lengths(int(period) * s, x0.shape[0] if x0.ndim == 2 else int(n_shoot))
    first = periodic_orbit(
        fmap, x0, int(period), n_shoot=len(segments), tol=settings.tol, floquet=0,
        max_iter=settings.max_iter,
    )  # fmt: skip
    branch = Branch(
        period=int(period),
        segments=segments,
        n_map=first.n_residual * len(segments),
        n_jvp=first.n_jvp * len(segments),
        wall_time_s=first.wall_time_s,
    )
    if not first.success or first.period != int(period):
        branch.message = f"no period-{period} orbit at the start: {first.message}"
        return [branch]
    size = first.shooting_points.shape[1]
    weight = settings.weight(len(segments) * size)
    eq = _OrbitEquations(map_at, segments, size, scale, getattr(fmap, "fd_noise", EPS), weight)
    follower = _Follower(eq, period, settings, measure, say)
    y = eq.y_from(first.shooting_points, float(start) / scale)
    along = np.zeros(y.size)
    along[-1] = 1.0 if direction >= 0 else -1.0
    point = follower.record(y, along, 0.0, first.residual_norm, first.n_iter)
    say(f"period {period} from lambda = {start:.10g}")
    branches = [follower.follow(branch, point)]
    generation = [0]
    k = 0
    while k < len(branches):
        done = branches[k]
        if generation[k] < switch_doublings:
            for bif in done.bifurcations:
                if bif.kind != PERIOD_DOUBLING:
                    continue
                doubled = _switch(
                    map_at, done, bif, k, scale, settings, measure, say,
                    switch_amplitude if switch_amplitude is not None else settings.step,
                )  # fmt: skip
                branches.append(doubled)
                generation.append(generation[k] + 1)
        k += 1
    return branches


def _switch(map_at, branch, bif, index, scale, settings, measure, say, amplitude) -> Branch:
    """The period-``2p`` branch that leaves ``branch`` at the period doubling ``bif``."""
    point = bif.point
    segments = list(branch.segments) * 2
    size = point.shooting_points.shape[1]
    origin = f"period doubling of branch {index} at lambda = {bif.parameter:.10g}"
    doubled = Branch(period=2 * branch.period, segments=segments, origin=origin)
    eq_old = _OrbitEquations(map_at, branch.segments, size, scale, EPS)
    y_old = np.concatenate([point.shooting_points.ravel(), [point.parameter / scale]])
    blocks = eq_old.segment_jacobians(y_old)
    vals, vecs = np.linalg.eig(_monodromy(blocks))
    k = int(np.argmin(np.abs(vals + 1.0)))
    v = np.real(vecs[:, k])
    chain = [v]
    for b in blocks[:-1]:
        chain.append(b @ chain[-1])
    direction = np.concatenate([*chain, *[-c for c in chain], [0.0]])
    direction /= np.linalg.norm(direction)
    noise = getattr(map_at(point.parameter), "fd_noise", EPS)
    eq = _OrbitEquations(
        map_at, segments, size, scale, noise, settings.weight(len(segments) * size)
    )
    follower = _Follower(eq, doubled.period, settings, measure, say)
    base = eq.y_from(np.concatenate([point.shooting_points] * 2), point.parameter / scale)
    say(f"period {doubled.period} from the {origin}")
    started = time.perf_counter()
    for _ in range(8):
        # each try is a Newton solve of the doubled system: the branch's budget holds here too
        if time.perf_counter() - started > settings.max_time_s:
            doubled.message = (
                f"time budget of {settings.max_time_s:g} s spent switching onto the doubled "
                f"branch ({len(doubled.failures)} tries)"
            )
            return doubled
        # `amplitude` displaces X (unweighted), as without rms_state
        y_pred = base + amplitude * eq.weight * direction
        # the solves' preconditioner: the doubled system's Jacobian at the displaced point
        # (at the flip itself it is singular: the period-p branch and the doubled one
        # cross there); unpreconditioned, a switch at sigma 0.75 took over 12 min
        try:
            jacobian = eq.jacobian(y_pred, eq.segment_jacobians(y_pred))
        except MAP_ERRORS:
            jacobian = None
        res = follower.correct(y_pred, direction, jacobian=jacobian)
        new = None
        if res.success:
            try:
                new = follower.record(res.x, direction, 0.0, res.relative_residual, res.n_iter)
            except (MAP_ERRORS, np.linalg.LinAlgError) as err:
                res = dataclasses.replace(res, success=False, message=f"tangent failed: {err}")
        if new is not None:
            if new.minimal_period == doubled.period:
                doubled.n_map, doubled.n_jvp = eq.n_map, eq.n_jvp  # the switch's work
                return follower.follow(doubled, new)
            why = f"converged to minimal period {new.minimal_period}"
        else:
            why = res.message
        doubled.failures.append((amplitude, why))
        amplitude *= 0.5
    doubled.message = f"no doubled orbit off the period doubling (last: {why})"
    return doubled
