"""Periodic orbits of the stroboscopic map: Newton–Krylov with a hookstep, Floquet, ordering.

The pieces, generic first and then for the filament:

* :func:`newton_krylov_hookstep` solves ``F(x) = 0`` for any smooth ``F``
  given by its values and Jacobian-vector products: GMRES (Arnoldi) builds a
  Krylov subspace, and the step is the minimiser of the linear model inside
  a trust region, found from the SVD of the small Hessenberg matrix
  (Viswanath's "hookstep"; Dennis & Schnabel, ch. 6).
* :func:`periodic_orbit` turns a map into ``F`` for a period-``p`` orbit,
  with single or multiple shooting, and post-processes the solution:
  :func:`minimal_period`, all orbit points, :func:`floquet_multipliers`.
* :func:`same_orbit` / :func:`deduplicate` compare orbits as sets of
  points; :func:`recurrence_seeds` picks initial guesses from near
  recurrences of a trajectory; :func:`sharkovskii_key` and
  :func:`leading_period` order periods as in the paper's figure 2B.
* :class:`ShapeMap` is the filament's period map in shape space (below);
  :func:`find_cycles` runs the whole search on a stroboscopic trajectory and
  :func:`cycles_dataset` stores the results with provenance.

A map is anything with the methods of :class:`OrbitMap`: ``step(x, n)``
(``f^n(x)``, a pure function), ``jvp(x, v, n)`` (``Df^n(x) v``, ``v`` one
vector or a block of rows), ``has_jvp`` (False: finite differences are used
instead), ``difference(a, b)`` (``a - b`` with angles wrapped),
``normalize(x)`` and ``fd_noise`` (the map's relative noise level).
:class:`IteratedMap` wraps a plain function.

The filament's map in shape space
---------------------------------
The state of :func:`filsim.strobe.period_map` is the bead positions. A
translation is an exact symmetry of the map (``F(R + c) = F(R) + c``, see
:mod:`filsim.strobe`), so the position is dropped; the shear is not
rotation invariant, so the orientation is kept (PHYSICS.md). The unknowns
of :class:`ShapeMap` are, for ``N`` beads,

    z = (phi_1 .. phi_{N-2},  l_0/a .. l_{N-2}/a,  psi_0)      (2N - 2 values)

turning angles ``phi_j`` (radians, ``kappa_j a``), bond lengths in units of
the rest length ``a`` and the angle ``psi_0`` of bond 0 to the x axis. All
are dimensionless and weighted alike: moving one bead by ``delta`` changes
its angles and its bond strains both by about ``delta / a``. Positions are
rebuilt with bead 0 at the origin (:func:`filsim.shape.positions_from_curvature`).

An orbit of period ``p`` satisfies ``P^p(z) = z`` with the angles compared
modulo ``2 pi``: the shape **and** the orientation repeat, so it is a true
periodic orbit of the map. The paper's "period-p solution" asks only that
``kappa(s)`` repeats; a shape that repeats while the filament comes back
rotated is not a periodic orbit here, except for a rotation by ``pi``: the
shear is symmetric under ``R -> -R`` (``U0(-R) = -U0(R)``), so ``z`` and
``z + pi e_psi`` are images of each other; a shape that comes back rotated by
``pi`` after ``p`` periods is found here as an orbit of period ``2p``, and an
orbit and its rotated copy are identified by :func:`deduplicate` with
``shifts = ShapeMap.symmetry_shifts``.

Note also that a straight filament is a fixed point at **every**
orientation (a straight chain stays straight in a linear flow with local
drag, and it rotates like a rigid rod, which comes back after a period of
zero net strain). The straight fixed points form a one-parameter family with
a Floquet multiplier 1 along it; Newton converges to some member.

Convergence is the relative residual ``|F(X)| / |X| <= tol`` over all
shooting points (Euclidean norms of the unknowns above). The map is an
adaptive integration, so it is smooth only up to the integrator's error:
the scene's ``rtol``/``atol`` must be well below ``tol`` (1e-10 and 1e-12
reach 1e-9 for N <= 32).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from . import shape
from .scene import Scene
from .simulate import SimulationError
from .strobe import phase_map
from .tangent import TANGENT_METHODS, TangentError, tangent_period_map

__all__ = [
    "CycleResult",
    "IteratedMap",
    "MapError",
    "NewtonResult",
    "OrbitMap",
    "Seed",
    "ShapeMap",
    "cycles_dataset",
    "deduplicate",
    "fd_jvp",
    "find_cycles",
    "floquet_multipliers",
    "leading_period",
    "minimal_period",
    "newton_krylov_hookstep",
    "newton_picard",
    "orbit_points",
    "periodic_orbit",
    "closest_returns",
    "recurrence_seeds",
    "same_orbit",
    "segment_lengths",
    "segment_starts",
    "sharkovskii_key",
    "sharkovskii_sorted",
]

EPS = float(np.finfo(np.float64).eps)


class MapError(RuntimeError):
    """The map could not be evaluated at a state (integration failure, invalid shape)."""


# Errors that mean "the map is not defined there": the solver rejects the trial
# point and shrinks its trust region instead of failing.
MAP_ERRORS = (ArithmeticError, RuntimeError)


# ==========================================================================
# Sharkovskii ordering
# ==========================================================================


def sharkovskii_key(period: int) -> tuple[int, int, int]:
    """Sort key of ``period`` in Sharkovskii's order.

    ``3 < 5 < 7 < ... < 2*3 < 2*5 < ... < 4*3 < ... < 8 < 4 < 2 < 1``: write
    ``p = 2^k m`` with ``m`` odd; numbers with ``m > 1`` come first, by ``k``
    and then ``m``; the powers of two come last, in decreasing order.
    """
    p = int(period)
    if p != period or p < 1:
        raise ValueError(f"`period` must be a positive integer, got {period!r}")
    k = (p & -p).bit_length() - 1
    odd = p >> k
    if odd > 1:
        return (0, k, odd)
    return (1, -k, 0)


def sharkovskii_sorted(periods: Sequence[int]) -> list[int]:
    """Distinct ``periods`` in Sharkovskii's order (first = leading)."""
    return sorted({int(p) for p in periods}, key=sharkovskii_key)


def leading_period(periods: Sequence[int]) -> int:
    """The period that comes first in Sharkovskii's order (figure 2B); 0 if none."""
    ordered = sharkovskii_sorted(periods)
    return ordered[0] if ordered else 0


# ==========================================================================
# Newton–Krylov with a hookstep
# ==========================================================================


@dataclass(frozen=True, eq=False)
class NewtonResult:
    """Outcome of :func:`newton_krylov_hookstep`.

    x: the last iterate (the solution when ``success``). residual: ``F(x)``.
    residual_norm: ``|F(x)|``; relative_residual: ``|F(x)| / |x|``.
    n_iter: Newton iterations; n_residual, n_jvp: evaluations of ``F`` and of
    ``J v``. history: ``|F|`` at the start and after each iteration.
    stalled: it gave up because ``|F|`` stopped decreasing (``stall_iter``).
    """

    x: np.ndarray
    residual: np.ndarray
    residual_norm: float
    relative_residual: float
    n_iter: int
    n_residual: int
    n_jvp: int
    success: bool
    message: str
    history: tuple[float, ...]
    stalled: bool = False


def _arnoldi(matvec, r0, max_dim, rtol):
    """Arnoldi on ``J`` started at ``-r0``: returns ``Q (n, k+1), H (k+1, k), beta``.

    Stops when the least-squares residual ``min_y |beta e1 - H y|`` is below
    ``rtol * beta`` (GMRES's test), at ``max_dim`` or on a breakdown (the
    subspace is invariant). Modified Gram–Schmidt, applied twice.
    """
    n = r0.size
    beta = float(np.linalg.norm(r0))
    max_dim = max(1, min(max_dim, n))
    q = np.zeros((n, max_dim + 1))
    h = np.zeros((max_dim + 1, max_dim))
    q[:, 0] = -r0 / beta
    k = 0
    for j in range(max_dim):
        w = np.asarray(matvec(q[:, j]), dtype=np.float64).ravel()
        if not np.all(np.isfinite(w)):
            raise MapError("Jacobian-vector product is not finite")
        w_norm0 = float(np.linalg.norm(w))
        for _ in range(2):
            for i in range(j + 1):
                coef = float(q[:, i] @ w)
                h[i, j] += coef
                w -= coef * q[:, i]
        h_next = float(np.linalg.norm(w))
        h[j + 1, j] = h_next
        k = j + 1
        if h_next <= 1e-14 * max(w_norm0, beta * EPS):
            h[j + 1, j] = 0.0
            break
        q[:, j + 1] = w / h_next
        rhs = np.zeros(k + 1)
        rhs[0] = beta
        y, *_ = np.linalg.lstsq(h[: k + 1, :k], rhs, rcond=None)
        if np.linalg.norm(rhs - h[: k + 1, :k] @ y) <= rtol * beta:
            break
    return q[:, : k + 1], h[: k + 1, :k], beta


class _Hook:
    """The trust-region problem ``min |beta e1 - H y|`` s.t. ``|y| <= delta`` via ``H = U S V^T``.

    With ``p = U^T beta e1`` and ``y = V w``: ``w_i(mu) = s_i p_i / (s_i^2 + mu)``,
    ``mu = 0`` the (minimum-norm least-squares) Newton step, ``mu > 0`` chosen so
    that ``|w| = delta`` when the Newton step is longer than ``delta``.
    Singular values below ``1e-13 s_max`` are dropped.
    """

    def __init__(self, h, beta):
        u, s, vt = np.linalg.svd(h, full_matrices=True)
        self.s = s
        self.vt = vt
        self.p = beta * u[0, :]  # U^T (beta e1)
        keep = s > 1e-13 * (s[0] if s.size and s[0] > 0 else 1.0)
        self.keep = keep & (s > 0)
        self.k = h.shape[1]

    def w_of(self, mu):
        s, p = self.s, self.p[: self.k]
        w = np.zeros(self.k)
        w[self.keep] = s[self.keep] * p[self.keep] / (s[self.keep] ** 2 + mu)
        return w

    def newton_norm(self):
        return float(np.linalg.norm(self.w_of(0.0)))

    def _mu(self, delta):
        """``mu > 0`` with ``|w(mu)| = delta`` (|w| decreases in mu), by Brent on ``log mu``."""
        from scipy.optimize import brentq

        def gap(log_mu):
            return float(np.linalg.norm(self.w_of(math.exp(log_mu)))) - delta

        top = float(np.linalg.norm(self.s * self.p[: self.k])) / delta  # |w(top)| <= delta
        hi = math.log(max(top, 1e-300)) + 1e-12
        lo = -690.0
        if gap(lo) <= 0.0:
            return math.exp(lo)
        if gap(hi) > 0.0:  # round-off at the bracket's end
            return math.exp(hi)
        return math.exp(brentq(gap, lo, hi, xtol=1e-12, rtol=1e-12))

    def step(self, delta):
        """``(y, predicted |F + J dx|, hit_boundary)`` for radius ``delta``."""
        w = self.w_of(0.0)
        norm = float(np.linalg.norm(w))
        hit = False
        if norm > delta:
            hit = True
            w = self.w_of(self._mu(delta))
        pred2 = float(np.sum((self.p[: self.k] - self.s * w) ** 2))
        if self.p.size > self.k:
            pred2 += float(np.sum(self.p[self.k :] ** 2))
        return self.vt.T @ w, math.sqrt(max(pred2, 0.0)), hit


def _fd_matvec(residual, x, fx, noise):
    """Forward differences ``J v ~ (F(x + eps v) - F(x)) / eps``, ``eps |v| = sqrt(noise) |x|``.

    ``|x|`` is floored at 1.
        The step balances truncation (``eps |F''|``) against the noise of ``F``
        (``noise |x| / eps``), both of order ``sqrt(noise)``.
    """
    x_norm = max(float(np.linalg.norm(x)), 1.0)
    counter = {"n": 0}

    def matvec(v):
        v_norm = float(np.linalg.norm(v))
        if v_norm == 0.0:
            return np.zeros_like(fx)
        eps = math.sqrt(max(noise, EPS)) * x_norm / v_norm
        counter["n"] += 1
        return (np.asarray(residual(x + eps * v)) - fx) / eps

    return matvec, counter


def newton_krylov_hookstep(
    residual: Callable[[np.ndarray], np.ndarray],
    x0: NDArray[np.float64],
    *,
    jvp: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    tol: float = 1e-9,
    atol: float = 0.0,
    max_iter: int = 50,
    max_krylov: int = 100,
    krylov_tol: float = 1e-4,
    trust_radius: float | None = None,
    max_hooks: int = 30,
    fd_noise: float = EPS,
    map_errors: tuple[type[BaseException], ...] = MAP_ERRORS,
    callback: Callable[[dict], None] | None = None,
    linear_model: Callable | None = None,
    stall_iter: int = 0,
    stall_ratio: float = 0.5,
    relax: Callable[[np.ndarray], np.ndarray] | None = None,
) -> NewtonResult:
    """Solve ``F(x) = 0`` by Newton–Krylov with a hookstep trust region.

    Parameters
    ----------
    residual
        ``F``: ``(n,) -> (n,)``, a pure function. Exceptions in ``map_errors``
        at a trial point reject that point (the trust region shrinks).
    x0
        Initial guess ``(n,)``.
    jvp
        ``jvp(x, v) -> J(x) v``; None: forward differences of ``F``
        (:func:`_fd_matvec`) with relative noise level ``fd_noise``.
    tol, atol
        Converged when ``|F(x)| <= max(atol, tol |x|)``.
    max_iter
        Newton iterations at most.
    max_krylov, krylov_tol
        Krylov dimension at most, and GMRES's relative tolerance on the
        linearised residual.
    trust_radius
        Initial radius (in the norm of ``x``); None: the length of the first
        Newton step.
    max_hooks
        Trust-region reductions per iteration before giving up.
    linear_model
        Optional reduced linear problem (replaces ``jvp``):
        ``linear_model(x, F(x)) -> (matvec, r0, lift)``; the step is ``dx =
        lift(y)`` with ``y`` the coefficients of the Krylov vectors passed to
        ``matvec`` so far, and the linearised residual ``F(x) + J dx`` must be
        zero except in its last ``len(r0)`` components, where it is ``r0 + A
        u`` (``A`` = ``matvec``'s operator, ``u`` = the combination of those
        vectors). Condensed multiple shooting uses it
        (:func:`_condensed_shooting`). The trust region bounds ``|u|`` by the
        hook and then ``|dx|`` by scaling ``dx`` (the linear model of the
        scaled step is ``(1 - alpha) F + alpha (F + J dx)``).
    stall_iter, stall_ratio
        Give up when ``|F|`` after an iteration is above ``stall_ratio`` times
        its value ``stall_iter`` iterations earlier (0: never). A seed far from
        any orbit of a chaotic map makes the trust region crawl with tiny
        steps; every one of them costs a map evaluation per hook.
    relax
        Optional ``relax(x) -> x'`` applied to every trial point ``x + dx``
        before its residual is evaluated (the trial point is then ``x'``).
        :func:`periodic_orbit` uses a few turns of the map itself: near a
        stable orbit it damps the fast directions that a long Newton step
        along a slow, curved one has disturbed.

    Returns
    -------
    NewtonResult
        ``success`` False with a message and the last residual when it does
        not converge (too many iterations, trust region collapsed, no
        descent in the Krylov subspace, map undefined at ``x0``).

    Notes
    -----
    Each iteration: Arnoldi on ``J`` from ``-F`` gives ``J Q_k = Q_{k+1}
    H_k``; with ``H_k = U S V^T`` the step ``dx = Q_k V w`` minimises the
    linear model ``|beta e1 - H_k y|`` subject to ``|dx| <= delta``
    (:class:`_Hook`). The step is taken if the actual decrease of ``|F|^2``
    is at least 1 % of the predicted one; otherwise ``delta`` is halved and
    the hook recomputed in the same subspace (no new Jacobian products).
    ``delta`` doubles after a good step (ratio > 0.75) on the boundary and
    halves after a poor one (< 0.25).
    """
    x = np.array(x0, dtype=np.float64, copy=True).ravel()
    n_res = 0
    n_jvp = 0

    def fail(message, fx, stalled=False):
        nf = float(np.linalg.norm(fx)) if fx is not None else math.nan
        return NewtonResult(
            stalled=stalled,
            x=x,
            residual=fx if fx is not None else np.full_like(x, np.nan),
            residual_norm=nf,
            relative_residual=nf / max(float(np.linalg.norm(x)), 1e-300),
            n_iter=it,
            n_residual=n_res,
            n_jvp=n_jvp,
            success=False,
            message=message,
            history=tuple(history),
        )

    it = 0
    history: list[float] = []
    if not np.all(np.isfinite(x)):
        return fail("`x0` is not finite", None)
    try:
        fx = np.asarray(residual(x), dtype=np.float64).ravel()
        n_res += 1
    except map_errors as err:
        return fail(f"residual undefined at the initial guess: {err}", None)
    if fx.shape != x.shape or not np.all(np.isfinite(fx)):
        return fail("residual at the initial guess is not finite (or has the wrong shape)", None)
    nf = float(np.linalg.norm(fx))
    history.append(nf)
    delta = trust_radius
    while True:
        x_norm = float(np.linalg.norm(x))
        if nf <= max(atol, tol * x_norm):
            return NewtonResult(
                x=x,
                residual=fx,
                residual_norm=nf,
                relative_residual=nf / max(x_norm, 1e-300),
                n_iter=it,
                n_residual=n_res,
                n_jvp=n_jvp,
                success=True,
                message=f"converged: |F| = {nf:.3g}, |F|/|x| = {nf / max(x_norm, 1e-300):.3g}",
                history=tuple(history),
            )
        if it >= max_iter:
            return fail(f"not converged in {max_iter} iterations: |F| = {nf:.3g}", fx)
        if stall_iter > 0 and it >= stall_iter and nf > stall_ratio * history[-1 - stall_iter]:
            return fail(
                f"stalled: |F| = {nf:.3g} after {it} iterations, above {stall_ratio:g} x "
                f"its value {stall_iter} iterations before ({history[-1 - stall_iter]:.3g})",
                fx,
                stalled=True,
            )
        it += 1
        lift = None
        r0 = fx
        if linear_model is not None:
            count = {"n": 0}
            try:
                reduced, r0, lift = linear_model(x, fx)
            except map_errors as err:
                return fail(f"Jacobian-vector product failed: {err}", fx)

            def matvec(v, _reduced=reduced, _count=count):
                _count["n"] += 1
                return _reduced(v)

        elif jvp is None:
            matvec, count = _fd_matvec(residual, x, fx, fd_noise)
        else:
            count = {"n": 0}

            def matvec(v, _x=x, _count=count):
                _count["n"] += 1
                return jvp(_x, v)

        try:
            q, h, beta = _arnoldi(matvec, r0, max_krylov, krylov_tol)
        except map_errors as err:
            n_jvp += count["n"]
            n_res += count["n"] if jvp is None else 0
            return fail(f"Jacobian-vector product failed: {err}", fx)
        n_jvp += count["n"]
        n_res += count["n"] if jvp is None else 0
        hook = _Hook(h, beta)
        if delta is None:
            delta = hook.newton_norm()
            if lift is not None and delta > 0:
                delta = float(np.linalg.norm(lift(hook.vt.T @ hook.w_of(0.0))))
            if not delta > 0:
                return fail(
                    f"no descent direction in the Krylov subspace at |F| = {nf:.3g} "
                    "(singular Jacobian: a local minimum of |F|?)",
                    fx,
                )
        accepted = False
        for _ in range(max_hooks):
            y, pred, hit = hook.step(delta)
            if lift is None:
                dx = q[:, : y.size] @ y
            else:
                dx = lift(y)
                alpha = delta / max(float(np.linalg.norm(dx)), 1e-300)
                if alpha < 1.0:
                    e1 = np.zeros(y.size + 1)
                    e1[0] = beta
                    r_lin = q[:, : y.size + 1] @ (h[: y.size + 1, : y.size] @ y - e1)
                    model = (1.0 - alpha) * fx
                    model[-r_lin.size :] += alpha * r_lin
                    pred, dx, hit = float(np.linalg.norm(model)), alpha * dx, True
            dx_norm = float(np.linalg.norm(dx))
            predicted = nf**2 - pred**2
            if not predicted > 1e-15 * nf**2:
                return fail(
                    f"no descent predicted in the Krylov subspace at |F| = {nf:.3g} "
                    f"(trust radius {delta:.3g}; singular Jacobian or a local minimum of |F|?)",
                    fx,
                )
            if dx_norm <= 8 * EPS * max(x_norm, 1e-300):
                return fail(
                    f"trust region collapsed to {delta:.3g} without a decrease of |F| = {nf:.3g} "
                    "(noise of the map or inaccurate Jacobian-vector products?)",
                    fx,
                )
            x_try = x + dx
            if relax is not None:
                try:
                    x_try = np.asarray(relax(x_try), dtype=np.float64).ravel()
                except map_errors:
                    x_try = np.full_like(x, np.nan)
            n_res += 1
            try:
                f_try = np.asarray(residual(x_try), dtype=np.float64).ravel()
                nf_try = float(np.linalg.norm(f_try))
            except map_errors:
                nf_try = math.inf
            ratio = (nf**2 - nf_try**2) / predicted if np.isfinite(nf_try) else -math.inf
            if callback is not None:
                callback(
                    {
                        "iteration": it,
                        "residual_norm": nf,
                        "trial_residual_norm": nf_try,
                        "trust_radius": delta,
                        "step_norm": dx_norm,
                        "newton_step_norm": hook.newton_norm(),
                        "ratio": ratio,
                        "krylov_dim": y.size,
                    }
                )
            if ratio < 0.01:
                delta = 0.5 * min(delta, dx_norm)
                continue
            if ratio > 0.75 and hit:
                delta = 2.0 * delta
            elif ratio < 0.25:
                delta = 0.5 * dx_norm
            x, fx, nf = x_try, f_try, nf_try
            accepted = True
            break
        history.append(nf)
        if not accepted:
            return fail(
                f"trust region collapsed after {max_hooks} reductions at |F| = {nf:.3g} "
                f"(radius {delta:.3g})",
                fx,
            )


# ==========================================================================
# maps
# ==========================================================================


class OrbitMap(Protocol):
    """What :func:`periodic_orbit` needs from a map (see the module docstring)."""

    has_jvp: bool
    fd_noise: float
    steps_per_period: int

    def step(self, x: np.ndarray, n: int, start: int = 0) -> np.ndarray: ...

    def jvp(self, x: np.ndarray, v: np.ndarray, n: int, start: int = 0) -> np.ndarray: ...

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray: ...

    def normalize(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class IteratedMap:
    """A map ``f`` on ``R^n`` given as a Python function, iterated on demand.

    func: ``f(x) -> x'`` (pure). derivative: ``derivative(x, v) -> Df(x) v``
    (optional: finite differences otherwise). fd_noise: relative noise of
    ``f`` (machine epsilon for closed forms).
    """

    func: Callable[[np.ndarray], np.ndarray]
    derivative: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    fd_noise: float = EPS
    symmetry_shifts: tuple = ()
    steps_per_period: int = 1

    @property
    def has_jvp(self) -> bool:
        return self.derivative is not None

    def step(self, x, n=1, start=0):
        x = np.array(x, dtype=np.float64, copy=True).ravel()
        for _ in range(int(n)):
            x = np.asarray(self.func(x), dtype=np.float64).ravel()
        return x

    def jvp(self, x, v, n=1, start=0):
        if self.derivative is None:
            return fd_jvp(self, x, v, n)
        v = np.asarray(v, dtype=np.float64)
        if v.ndim == 2:
            return np.stack([self.jvp(x, row, n) for row in v])
        x = np.array(x, dtype=np.float64, copy=True).ravel()
        v = v.ravel().copy()
        for _ in range(int(n)):
            v = np.asarray(self.derivative(x, v), dtype=np.float64).ravel()
            x = np.asarray(self.func(x), dtype=np.float64).ravel()
        return v

    def difference(self, a, b):
        return np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)

    def normalize(self, x):
        return np.asarray(x, dtype=np.float64).copy()


def fd_jvp(fmap, x, v, n=1, fx=None, noise=None, start=0):
    """Forward-difference ``Df^n(x) v``; ``v`` (n,) or a block (k, n).

    Step ``eps |v| = sqrt(noise) max(|x|, 1)`` with ``noise`` the map's
    relative noise (``fmap.fd_noise``): for an adaptive integration with
    tolerance ``rtol`` that is about ``sqrt(rtol) |x|``. ``fx = f^n(x)`` saves
    one evaluation.
    """
    noise = fmap.fd_noise if noise is None else noise
    x = np.asarray(x, dtype=np.float64).ravel()
    v = np.asarray(v, dtype=np.float64)
    if fx is None:
        fx = fmap.step(x, n, start=start)
    if v.ndim == 2:
        return np.stack([fd_jvp(fmap, x, row, n, fx, noise, start) for row in v])
    v_norm = float(np.linalg.norm(v))
    if v_norm == 0.0:
        return np.zeros_like(fx)
    eps = math.sqrt(max(noise, EPS)) * max(float(np.linalg.norm(x)), 1.0) / v_norm
    return fmap.difference(fmap.step(x + eps * v.ravel(), n, start=start), fx) / eps


@dataclass(frozen=True)
class ShapeMap:
    """The filament's period map on ``z = (turning angles, l/a, psi_0)`` (module docstring).

    scene: what to integrate (2-D). jvp_method: 'tangent' (tangent
    equations, :mod:`filsim.tangent`; needs a Rosenbrock integrator) or 'fd'
    (forward differences with ``eps |v| ~ sqrt(rtol) |z|``).
    steps_per_period: ``m``; one step of the map is ``T / m`` of the flow
    (:func:`filsim.strobe.phase_map`), so that multiple shooting can put
    points inside a period. ``step(z, n, start)`` starts at phase ``start``
    (mod ``m``); a period-``p`` orbit is ``p m`` steps. With ``m = 1`` it is
    the period map.
    """

    scene: Scene
    jvp_method: str = "tangent"
    steps_per_period: int = 1

    def __post_init__(self):
        if self.scene.filament.dim != 2:
            raise ValueError("`scene.filament.dim` must be 2 for the shape-space map")
        if int(self.steps_per_period) != self.steps_per_period or self.steps_per_period < 1:
            raise ValueError(
                f"`steps_per_period` must be an integer >= 1, got {self.steps_per_period!r}"
            )
        if self.jvp_method not in ("tangent", "fd"):
            raise ValueError(f"`jvp_method` must be 'tangent' or 'fd', got {self.jvp_method!r}")
        if self.jvp_method == "tangent" and self.scene.integrator.method not in TANGENT_METHODS:
            raise ValueError(
                f"`jvp_method` = 'tangent' needs a Rosenbrock integrator {list(TANGENT_METHODS)}, "
                f"the scene has {self.scene.integrator.method!r}; use jvp_method='fd'"
            )

    def with_rtol(self, rtol: float) -> ShapeMap:
        """The same map integrated with ``rtol = atol = rtol``."""
        scene = self.scene.replace({"integrator.rtol": rtol, "integrator.atol": rtol})
        return dataclasses.replace(self, scene=scene)

    def with_steps_per_period(self, steps: int) -> ShapeMap:
        """The same flow with ``steps`` map steps per period."""
        return dataclasses.replace(self, steps_per_period=int(steps))

    # ---- layout ------------------------------------------------------
    @property
    def n_beads(self) -> int:
        return self.scene.filament.n_beads

    @property
    def size(self) -> int:
        """Number of unknowns ``2N - 2``."""
        return 2 * self.n_beads - 2

    @property
    def rest_length(self) -> float:
        return self.scene.derived().rest_length

    @property
    def angle_mask(self) -> np.ndarray:
        """True for the components that are angles (turning angles and ``psi_0``)."""
        mask = np.zeros(self.size, dtype=bool)
        mask[: self.n_beads - 2] = True
        mask[-1] = True
        return mask

    @property
    def symmetry_shifts(self) -> tuple[np.ndarray, ...]:
        """``pi e_psi``: rotation by ``pi``, a symmetry of the shear (``U0(-R) = -U0(R)``)."""
        shift = np.zeros(self.size)
        shift[-1] = math.pi
        return (shift,)

    @property
    def has_jvp(self) -> bool:
        return self.jvp_method == "tangent"

    @property
    def fd_noise(self) -> float:
        return float(self.scene.integrator.rtol)

    def split(self, z):
        """``(turning angles (..., N-2), bond lengths (..., N-1) [length], psi_0 (...))``."""
        z = np.asarray(z, dtype=np.float64)
        n = self.n_beads
        return z[..., : n - 2], z[..., n - 2 : 2 * n - 3] * self.rest_length, z[..., -1]

    def to_positions(self, z) -> np.ndarray:
        """Bead positions ``(..., N, 2)`` of ``z`` (..., 2N-2), bead 0 at the origin."""
        angles, lengths, psi = self.split(z)
        a = self.rest_length
        origin = np.zeros(np.shape(psi) + (2,))
        return shape.positions_from_curvature(angles / a, a, origin, psi, lengths)

    def from_positions(self, positions) -> np.ndarray:
        """``z`` (..., 2N-2) of positions (..., N, 2)."""
        c = shape.shape_coordinates(positions)
        psi = np.asarray(c.orientation, dtype=np.float64)[..., None]
        return np.concatenate([c.turning_angles, c.bond_lengths / self.rest_length, psi], axis=-1)

    def curvature(self, z) -> np.ndarray:
        """Curvature ``kappa`` (..., N-2) [1/length] of ``z``."""
        return self.split(z)[0] / self.rest_length

    def _positions_tangent(self, z, dz):
        """``dR`` (k, N, 2) of the rebuild ``z -> R`` along rows ``dz`` (k, 2N-2)."""
        angles, lengths, psi = self.split(z)
        dphi, dlen, dpsi0 = self.split(dz)
        psi_b = psi + np.concatenate([[0.0], np.cumsum(angles)])  # (N-1,)
        dpsi_b = dpsi0[:, None] + np.concatenate(
            [np.zeros((dz.shape[0], 1)), np.cumsum(dphi, axis=1)], axis=1
        )
        u = np.stack([np.cos(psi_b), np.sin(psi_b)], axis=-1)  # (N-1, 2)
        nrm = np.stack([-np.sin(psi_b), np.cos(psi_b)], axis=-1)
        dbond = dlen[..., None] * u + (lengths * dpsi_b)[..., None] * nrm  # (k, N-1, 2)
        out = np.zeros((dz.shape[0], self.n_beads, 2))
        out[:, 1:] = np.cumsum(dbond, axis=1)
        return out

    def _coords_tangent(self, positions, dpos):
        """``dz`` (k, 2N-2) of ``R -> z`` at ``positions`` (N, 2) along ``dpos`` (k, N, 2)."""
        bonds = np.diff(positions, axis=0)  # (N-1, 2)
        dbonds = np.diff(dpos, axis=1)  # (k, N-1, 2)
        l2 = np.sum(bonds**2, axis=1)
        dpsi = (bonds[:, 0] * dbonds[..., 1] - bonds[:, 1] * dbonds[..., 0]) / l2
        dlen = (bonds[:, 0] * dbonds[..., 0] + bonds[:, 1] * dbonds[..., 1]) / np.sqrt(l2)
        dphi = np.diff(dpsi, axis=1)
        return np.concatenate([dphi, dlen / self.rest_length, dpsi[:, :1]], axis=1)

    # ---- the map -----------------------------------------------------
    def step(self, z, n=1, start=0) -> np.ndarray:
        """``P^n(z)``: one integration of ``n`` steps from phase ``start`` (:func:`phase_map`)."""
        z = self._check(z)
        try:
            out = phase_map(self.scene, self.to_positions(z), int(n), self.steps_per_period, start)
        except (SimulationError, ValueError) as err:
            raise MapError(str(err)) from err
        return self.from_positions(out)

    def jvp(self, z, v, n=1, start=0) -> np.ndarray:
        """``DP^n(z) v`` for ``v`` (2N-2,) or a block (k, 2N-2), from phase ``start``."""
        if self.jvp_method == "fd":
            return fd_jvp(self, z, v, n, start=start)
        z = self._check(z)
        v = np.asarray(v, dtype=np.float64)
        block = np.atleast_2d(v)
        if block.shape[-1] != self.size:
            raise ValueError(f"`v` has shape {v.shape}, expected (..., {self.size})")
        positions = self.to_positions(z)
        try:
            out, dout = tangent_period_map(
                self.scene,
                positions,
                self._positions_tangent(z, block),
                int(n),
                self.steps_per_period,
                start,
            )
        except (TangentError, ValueError) as err:
            raise MapError(str(err)) from err
        dz = self._coords_tangent(out, dout)
        return dz[0] if v.ndim == 1 else dz

    def jacobian(self, z, n=1) -> np.ndarray:
        """Dense ``DP^n(z)`` (2N-2, 2N-2), one tangent integration with the identity block."""
        return self.jvp(z, np.eye(self.size), n).T

    def difference(self, a, b) -> np.ndarray:
        """``a - b`` with the angle components wrapped to ``[-pi, pi)``."""
        d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
        mask = self.angle_mask
        d[..., mask] = (d[..., mask] + math.pi) % (2.0 * math.pi) - math.pi
        return d

    def normalize(self, z) -> np.ndarray:
        """``z`` with ``psi_0`` and the turning angles wrapped to ``(-pi, pi]``."""
        z = np.array(z, dtype=np.float64, copy=True)
        mask = self.angle_mask
        z[..., mask] = -((-z[..., mask] + math.pi) % (2.0 * math.pi) - math.pi)
        return z

    def states(self, positions) -> np.ndarray:
        """``z`` of a stack of positions (M, N, 2), e.g. a run's strobe states."""
        return self.from_positions(np.asarray(positions, dtype=np.float64))

    def _check(self, z):
        z = np.asarray(z, dtype=np.float64).ravel()
        if z.size != self.size:
            raise ValueError(f"`z` has {z.size} values, expected 2N - 2 = {self.size}")
        if not np.all(np.isfinite(z)):
            raise MapError("`z` is not finite")
        return z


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


def _shooting_functions(fmap, segments, size):
    """``F(X)`` and ``J(X) V`` of multiple shooting: ``F_k = P^{q_k}(z_k) - z_{k+1}`` (cyclic).

    Segment ``k`` starts at map step ``o_k`` (:func:`segment_starts`), which
    sets its phase when the map is a fraction of a period.
    """
    m = len(segments)
    starts = segment_starts(segments)

    def residual(flat):
        pts = flat.reshape(m, size)
        images = [fmap.step(pts[k], segments[k], start=int(starts[k])) for k in range(m)]
        return np.concatenate([fmap.difference(images[k], pts[(k + 1) % m]) for k in range(m)])

    if not fmap.has_jvp:
        return residual, None

    def jvp(flat, vflat):
        pts = flat.reshape(m, size)
        vs = vflat.reshape(m, size)
        return np.concatenate(
            [
                fmap.jvp(pts[k], vs[k], segments[k], start=int(starts[k])) - vs[(k + 1) % m]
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

    def chain(pts, v, drive=None):
        """``[v, A_0 v (+F_0), A_1(...) (+F_1), ...]`` (m+1 rows); the last closes on row 0."""
        rows = [v]
        for k in range(m):
            nxt = fmap.jvp(pts[k], rows[-1], segments[k], start=int(starts[k]))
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

    def matvec(v):
        v = np.asarray(v, dtype=np.float64).reshape(-1, size)
        for z, q, o in zip(pts, segments, starts, strict=True):
            v = np.atleast_2d(fmap.jvp(z, v if v.shape[0] > 1 else v[0], q, start=int(o)))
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
    min_period_tol: float = 1e-6,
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

        def relax(flat):
            first = the_map.step(flat[:size], int(relax_periods) * n_steps, start=0)
            return _chain_points(the_map, first, segments).ravel()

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
                fmap,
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


def _dominant_basis(matvec, size, n_basis, tol, max_restarts, rng_seed=0):
    """Orthonormal rows spanning the eigenvectors of the ``n_basis`` largest ``|lambda|``.

    ARPACK on ``matvec``; a complex pair cut at the boundary is kept whole
    (so up to ``n_basis + 1`` rows), since half a pair spans no invariant
    subspace. Returns ``(basis (k, size), eigenvalues (k,))``.
    """
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

    k = min(int(n_basis), size)
    if size <= 20 or k >= size - 1:
        # ARPACK needs k < n - 1; small maps are cheaper dense anyway
        jac = np.stack([matvec(e) for e in np.eye(size)], axis=1)
        vals, vecs = np.linalg.eig(jac)
        order = np.argsort(-np.abs(vals), kind="stable")[:k]
        if k < size and abs(np.imag(vals[order[-1]])) > 0:
            order = np.argsort(-np.abs(vals), kind="stable")[: k + 1]
        vals, vecs = vals[order], vecs[:, order]
        return _real_basis(vals, vecs), vals
    op = LinearOperator((size, size), matvec=lambda v: matvec(np.real(v)), dtype=np.float64)
    v0 = np.random.default_rng(rng_seed).standard_normal(size)
    try:
        vals, vecs = eigs(
            op,
            k=k,
            which="LM",
            tol=tol,
            ncv=min(size, max(2 * k + 1, 20)),
            maxiter=max_restarts,
            v0=v0,
        )
    except ArpackNoConvergence as err:
        vals, vecs = np.asarray(err.eigenvalues), np.asarray(err.eigenvectors)
    order = np.argsort(-np.abs(vals), kind="stable")
    vals, vecs = vals[order], vecs[:, order]
    return _real_basis(vals, vecs), vals


def _real_basis(vals, vecs):
    """Orthonormal real rows spanning the (complex) eigenvectors ``vecs[:, j]``."""
    columns = []
    for lam, vec in zip(vals, vecs.T, strict=True):
        columns.append(np.real(vec))
        if abs(np.imag(lam)) > 1e-12 * max(abs(lam), 1e-300):
            columns.append(np.imag(vec))
    q, r = np.linalg.qr(np.stack(columns, axis=1))
    # drop directions that the real and imaginary parts of a pair share twice
    keep = np.abs(np.diag(r)) > 1e-8 * np.abs(r[0, 0])
    return q[:, keep].T.copy()


def newton_picard(
    fmap,
    x0,
    n_steps: int,
    *,
    tol: float = 1e-9,
    max_iter: int = 20,
    n_basis: int = 6,
    jvp_map=None,
    basis_tol: float = 1e-4,
    basis_restarts: int = 5,
    stall_iter: int = 0,
    stall_ratio: float = 0.5,
    max_growth: float = 100.0,
    callback: Callable[[dict], None] | None = None,
) -> NewtonResult:
    """Solve ``P^n(z) = z`` (single shooting) by Newton–Picard iteration.

    Newton on the dominant subspace, fixed-point iteration on the rest
    (Lust, Roose, Spence & Champneys, SIAM J. Sci. Comput. 19, 1998). The
    rows of ``V`` span the eigenvectors of the ``n_basis`` largest Floquet
    multipliers of ``J = DP^n(z)`` (ARPACK at the start, one step of
    subspace iteration ``V <- orth(J V)`` per iteration after). With the
    residual ``r = P^n(z) - z``, its part outside the subspace
    ``w = r - V^T V r`` and ``S = V J V^T``, the step is

        dz = w + V^T a,    (I - S) a = V r + V J w,

    i.e. the complement part of ``z`` becomes that of ``P^n(z)`` (the flow's
    own contraction, ratio ``|lambda_{k+1}|``) and the subspace part takes
    the Newton step. This is for orbits that the flow attracts in all but a
    few directions, where Newton–Krylov stalls: at sigma 1.25, mubar 6.7e5
    the period-1 orbit has multipliers 0.986 +- 0.011i, 0.964, 0.80, 0.30,
    ...: the Newton step along the slow pair is ``1/|1 - lambda| = 55``
    times the residual and the map is curved on that scale, while the fixed
    point iteration alone gains 1.4 % per period. Unstable directions, if
    any, are among the dominant ones and handled by the Newton part.

    A step that does not lower ``|r|`` is halved (4 times at most; each
    iteration starts from twice the length accepted before). If none of
    these lowers it, the longest is taken all the same while ``|r|`` stays
    below ``max_growth`` times its smallest value so far: where the slow
    direction is curved, the full Newton step along it leaves a fast
    residual of the order of the curvature times the step squared, larger
    than the slow residual it removed (70x in the slow curved test map), and
    the fixed-point part damps it in the next iterations; a decrease test
    alone would crawl there as the hookstep does. Past that bound
    the basis is recomputed by ARPACK at the iterate, and the solve gives up
    when that happens twice in a row. ``jvp_map`` (default ``fmap``)
    gives the Jacobian products (a looser tolerance suffices: they only
    steer the iteration, the residual is ``fmap``'s). ``stall_iter`` and
    ``stall_ratio``: give up when the smallest ``|r|`` of the last
    ``stall_iter`` iterations is above ``stall_ratio`` times the smallest
    before them (0: never). ``n_jvp`` counts
    tangent vectors integrated (a block of ``k`` counts ``k``).
    """
    jmap = fmap if jvp_map is None else jvp_map
    n = int(n_steps)
    z = fmap.normalize(np.asarray(x0, dtype=np.float64).ravel())
    size = z.size
    counts = {"res": 0, "jvp": 0}
    history: list[float] = []

    def residual(x):
        counts["res"] += 1
        return fmap.difference(fmap.step(x, n), x)

    def jvp_block(x, vs):
        counts["jvp"] += vs.shape[0]
        return np.atleast_2d(jmap.jvp(x, vs, n))

    def done(success, message, r, it, stalled=False):
        nr = float(np.linalg.norm(r)) if r is not None else math.nan
        return NewtonResult(
            x=z,
            residual=r if r is not None else np.full(size, np.nan),
            residual_norm=nr,
            relative_residual=nr / max(float(np.linalg.norm(z)), 1e-300),
            n_iter=it,
            n_residual=counts["res"],
            n_jvp=counts["jvp"],
            success=success,
            message=message,
            history=tuple(history),
            stalled=stalled,
        )

    def fresh_basis(x):
        def matvec(v):
            counts["jvp"] += 1
            return jmap.jvp(x, v, n)

        basis, _ = _dominant_basis(matvec, size, n_basis, basis_tol, basis_restarts)
        return basis

    try:
        r = residual(z)
    except MAP_ERRORS as err:
        return done(False, f"residual undefined at the initial guess: {err}", None, 0)
    nr = float(np.linalg.norm(r))
    history.append(nr)
    try:
        basis = fresh_basis(z)
    except MAP_ERRORS as err:
        return done(False, f"no dominant subspace at the initial guess: {err}", r, 0)
    # the step length that worked last time, doubled: where the map is curved
    # on the scale of the step this saves the residuals of the halvings
    rebuilt, last_scale = False, 1.0
    it = 0
    while True:
        z_norm = float(np.linalg.norm(z))
        if nr <= tol * z_norm:
            return done(True, f"converged: |F| = {nr:.3g}, |F|/|x| = {nr / z_norm:.3g}", r, it)
        if it >= max_iter:
            return done(False, f"not converged in {max_iter} iterations: |F| = {nr:.3g}", r, it)
        if stall_iter > 0 and it >= stall_iter:
            recent, before = min(history[-stall_iter:]), min(history[:-stall_iter])
            if recent > stall_ratio * before:
                return done(
                    False,
                    f"stalled: smallest |F| of the last {stall_iter} iterations {recent:.3g}, "
                    f"above {stall_ratio:g} x the smallest before ({before:.3g})",
                    r,
                    it,
                    stalled=True,
                )
        k = basis.shape[0]
        w = r - (basis @ r) @ basis
        try:
            products = jvp_block(z, np.vstack([basis, w[None]]))
        except MAP_ERRORS as err:
            return done(False, f"Jacobian products failed: {err}", r, it)
        jv, jw = products[:k], products[k]
        s_matrix = basis @ jv.T  # S_ij = v_i . J v_j
        # least squares: a multiplier of exactly 1 (a family of orbits) leaves I - S singular
        a = np.linalg.lstsq(np.eye(k) - s_matrix, basis @ r + basis @ jw, rcond=1e-12)[0]
        dz = w + a @ basis
        accepted = False
        scale = min(1.0, 2.0 * last_scale)
        longest = None
        for _ in range(5):
            z_try = fmap.normalize(z + scale * dz)
            try:
                r_try = residual(z_try)
                n_try = float(np.linalg.norm(r_try))
            except MAP_ERRORS:
                n_try = math.inf
            if callback is not None:
                callback({"iteration": it, "scale": scale, "residual": n_try, "basis": k})
            if longest is None:
                longest = (z_try, r_try, n_try, scale)
            if np.isfinite(n_try) and n_try < nr:
                accepted = True
                break
            scale *= 0.5
        if not accepted and np.isfinite(longest[2]) and longest[2] <= max_growth * min(history):
            # no shorter step lowers |r| either: the growth is the fast residual of a
            # curved slow direction, which the flow's contraction damps afterwards
            z_try, r_try, n_try, scale = longest
            accepted = True
        if not accepted:
            if rebuilt:
                message = f"no decrease along the Newton-Picard step at |F| = {nr:.3g}"
                return done(False, message, r, it)
            try:
                basis = fresh_basis(z)
            except MAP_ERRORS as err:
                return done(False, f"no dominant subspace at the iterate: {err}", r, it)
            rebuilt = True
            continue
        it += 1
        z, r, nr = z_try, r_try, n_try
        history.append(nr)
        rebuilt, last_scale = False, scale
        # subspace iteration: the span follows the dominant eigenvectors as z moves
        q, _ = np.linalg.qr(jv.T)
        basis = q.T.copy()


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


def deduplicate(results, tol: float = 1e-6, difference=None, shifts=()) -> list[CycleResult]:
    """The successful results with distinct orbits (:func:`same_orbit`), first kept.

    Orbits are compared with their minimal periods, so a period-3 found as
    period 6 and the same orbit found from another seed or starting point
    count once.
    """
    unique: list[CycleResult] = []
    for res in results:
        if not res.success:
            continue
        if not any(
            u.period == res.period and same_orbit(u.orbit, res.orbit, tol, difference, shifts)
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
                found.append(Seed(p, i, float(di)))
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
    **solver,
) -> tuple[list[CycleResult], list[CycleResult]]:
    """Search a stroboscopic trajectory for periodic orbits.

    Seeds from :func:`recurrence_seeds`; each is solved with
    :func:`periodic_orbit` using ``ceil(p / max_segment)`` shooting points
    taken from the trajectory itself (``states[index + offset_k]``). When
    the map takes ``s = fmap.steps_per_period > 1`` steps per period, each
    seed is first solved for ``first_iter`` iterations with shooting points
    at period ends only (``fmap.with_steps_per_period(1)``), which suits
    orbits that are not strongly unstable; if that does not converge, every
    map step is a segment: the ``p s`` shooting points are the trajectory's
    period ends ``states[index + j]`` and the map steps from each of them.
    With ``relax_periods = k > 0``, a period-end stage that ends below a
    relative residual of 1e-3 is first retried from the seed with every
    trial point relaxed by ``k`` turns of the map (:func:`periodic_orbit`),
    which converges stable orbits with a slow, curved direction, before the
    inner points are tried. A period-end stage that ends within 100x of
    ``tol`` first gets ``polish_iter`` more iterations with the accurate
    map's own Jacobian products instead of ``jvp_map``'s (the linear tail
    of the inexact Newton). With ``picard_iter > 0`` a period-end stage
    still above ``tol`` but below 1e-3 then goes on by :func:`newton_picard`
    (``picard_iter`` iterations, ``picard_basis`` dominant directions) from
    the better iterate, for orbits the flow attracts in all but a few
    directions. ``periods`` (None: all up to ``p_max``) solves only the
    seeds of those periods; the divisor test still sees every shorter one.
    Returns ``(all_results, unique)``: every attempt (failures included, with
    their ``seed_index``) and the distinct converged orbits
    (:func:`deduplicate`, identifying symmetric copies when
    ``identify_symmetric`` and the map has ``symmetry_shifts``), sorted in
    Sharkovskii's order of their periods. ``progress`` receives one line
    per seed (before and after its solve).
    """
    x = np.atleast_2d(np.asarray(states, dtype=np.float64))
    results = []
    s = _steps_per_period(fmap)
    seeds = recurrence_seeds(x, p_max, threshold, fmap.difference, max_per_period, divisor_margin)
    if periods is not None:
        wanted = {int(p) for p in periods}
        seeds = [seed for seed in seeds if seed.period in wanted]
    say = progress or (lambda line: None)
    shifts = getattr(fmap, "symmetry_shifts", ()) if identify_symmetric else ()

    def known_floquet(orbit, period):
        for r in results:
            if (
                r.success
                and r.period == period
                and same_orbit(r.orbit, orbit, dedupe_tol, fmap.difference, shifts)
            ):
                return r.floquet
        return None

    say(f"{len(seeds)} seeds: " + ", ".join(f"p={s.period}@{s.index}" for s in seeds))

    def solve(the_map, guess, period, seed_index, **extra):
        options = {**solver, **extra}
        return periodic_orbit(
            the_map,
            guess,
            period,
            tol=tol,
            floquet=floquet,
            seed_index=seed_index,
            known_floquet=known_floquet,
            **options,
        )

    def at_period_ends(the_map):
        return the_map.with_steps_per_period(1) if the_map is not None else None

    def period_end(guess, seed, **extra):
        """The seed solved with shooting points at period ends only."""
        options = {
            "max_iter": first_iter,
            "coarse_map": at_period_ends(solver.get("coarse_map")),
            "jvp_map": at_period_ends(solver.get("jvp_map")),
            **extra,
        }
        return solve(at_period_ends(fmap), guess, seed.period, seed.index, **options)

    def picard_stage(z, seed):
        """Newton–Picard from ``z`` at period ends; post-processed when it converges."""
        start = time.perf_counter()
        end_map = at_period_ends(fmap)
        res = newton_picard(
            end_map,
            z,
            seed.period,
            tol=tol,
            max_iter=picard_iter,
            n_basis=picard_basis,
            jvp_map=at_period_ends(solver.get("jvp_map")),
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
            done = solve(
                end_map, res.x, seed.period, seed.index, max_iter=1, coarse_map=None, jvp_map=None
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

    inner = f"{s} points per period" if s > 1 else ""
    for k, seed in enumerate(seeds):
        say(f"[{k + 1}/{len(seeds)}] period {seed.period} from strobe {seed.index} "
            f"(recurrence distance {seed.distance:.3g})")  # fmt: skip
        m = math.ceil(seed.period / max_segment)
        segments = segment_lengths(seed.period, m)
        period_guess = x[seed.index + segment_starts(segments)]
        if s == 1:
            results.append(solve(fmap, period_guess, seed.period, seed.index))
            _report(say, results[-1], inner)
            continue
        if first_iter > 0 and hasattr(fmap, "with_steps_per_period"):
            # shooting at period ends first: where the orbit is not strongly
            # unstable it converges in a few iterations, while points inside
            # the period, which the buckling half amplifies and the stretching
            # half contracts again, make the linear model poor (ratio ~ -1e6
            # for the full step) and the trust region crawls
            first = period_end(period_guess, seed)
            if first.success:
                results.append(first)
                _report(say, first, "period-end shooting")
                continue
            if polish_iter > 0 and first.residual_norm < 100.0 * tol:
                say(f"    period-end shooting: residual {first.residual_norm:.3g}; "
                    f"{polish_iter} iterations with the accurate map's Jacobian")  # fmt: skip
                # the tail of linear convergence that the looser Jacobian leaves
                polished = period_end(
                    first.shooting_points,
                    seed,
                    coarse_map=None,
                    jvp_map=None,
                    max_iter=polish_iter,
                )
                polished = _with_work_of(polished, first)
                if polished.success:
                    results.append(polished)
                    _report(say, polished, "period-end shooting, polished")
                    continue
                _report(say, polished, "period-end shooting, polished")
                if polished.residual_norm < first.residual_norm:
                    first = polished
            if relax_periods > 0 and first.residual_norm < 1e-3:
                say(f"    period-end shooting: residual {first.residual_norm:.3g}; "
                    f"again from the seed with trial points relaxed by {relax_periods} "
                    "turns")  # fmt: skip
                # from the seed, not from that iterate: where Newton crawled it can
                # end beside an unstable direction that the relaxation amplifies
                relaxed = period_end(
                    period_guess, seed, coarse_map=None, relax_periods=relax_periods
                )
                if relaxed.success:
                    results.append(_with_work_of(relaxed, first))
                    _report(say, results[-1], "period-end shooting, relaxed")
                    continue
                _report(say, relaxed, "period-end shooting, relaxed")
                # go on from the better of the two iterates, with the work of both
                better, other = (
                    (relaxed, first)
                    if relaxed.residual_norm < first.residual_norm
                    else (first, relaxed)
                )
                first = _with_work_of(better, other)
            if picard_iter > 0 and first.residual_norm < 1e-3:
                say(f"    period-end shooting: residual {first.residual_norm:.3g}; "
                    "Newton-Picard from that iterate")  # fmt: skip
                picard = picard_stage(first.z_star, seed)
                if picard.success:
                    results.append(_with_work_of(picard, first))
                    _report(say, results[-1], "Newton-Picard")
                    continue
                _report(say, picard, "Newton-Picard")
                better, other = (
                    (picard, first)
                    if picard.residual_norm < first.residual_norm
                    else (first, picard)
                )
                first = _with_work_of(better, other)
            say(f"    period-end shooting: residual {first.residual_norm:.3g}; "
                f"{s} shooting points per period next")  # fmt: skip
            if first.residual_norm < 1e-3:
                # continue from its iterate: the inner points are its images
                # without the coarse map: its own error, amplified over the segments,
                # is above this residual at large mubar and would lead Newton away
                again = solve(
                    fmap,
                    first.z_star,
                    seed.period,
                    seed.index,
                    n_shoot=seed.period * s,
                    coarse_map=None,
                )
                results.append(_with_work_of(again, first))
                _report(say, results[-1], inner)
                continue
        else:
            first = None
        try:
            guess = _phase_points(fmap, x[seed.index : seed.index + seed.period], s)
        except MAP_ERRORS as err:
            start = time.perf_counter()
            results.append(_failed(x[seed.index], seed.period, f"seed: {err}", seed.index, start))
            continue
        results.append(_with_work_of(solve(fmap, guess, seed.period, seed.index), first))
        _report(say, results[-1], inner)
    unique = deduplicate(results, dedupe_tol, fmap.difference, shifts)
    unique.sort(key=lambda r: sharkovskii_key(r.period))
    return results, unique


# ==========================================================================
# dataset
# ==========================================================================


def cycles_dataset(results: Sequence[CycleResult], attrs: dict | None = None, *, rest_length=None):
    """Dataset of cycle results, ready for :func:`filsim.io.write_dataset`.

    Dimensions ``cycle``, ``point`` (orbit point, up to the longest period;
    shorter orbits padded with NaN), ``joint``, ``bond``, ``multiplier``,
    ``component``. Variables: ``period``, ``solved_period``, ``residual``
    (relative), ``n_iter``, ``success``, ``seed_index``, ``message``,
    ``state(cycle, point, component)`` (the unknowns ``z``) and, for the
    filament layout, ``curvature(cycle, point, joint)`` [1/length],
    ``bond_length(cycle, point, bond)`` [length], ``orientation(cycle,
    point)`` [rad]; ``floquet_real``/``floquet_imag(cycle, multiplier)``.
    Failed attempts have no orbit points (NaN) and their last iterate in
    ``last_iterate(cycle, component)``.

    ``rest_length`` (or ``attrs['derived.rest_length']``, as written by
    :func:`filsim.io.scene_attrs`) enables the filament variables.
    Attributes: ``attrs`` and :func:`filsim.io.provenance`.
    """
    import xarray as xr

    from .io import provenance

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
        "seed_index": ("strobe index of the seed, -1 if given", "1"),
        "message": ("solver message", ""),
        "wall_time_s": ("wall time of the solve", "s"),
        "state": ("orbit points z = (turning angles, l/a, psi_0)", "1"),
        "last_iterate": ("last Newton iterate z (first shooting point)", "1"),
        "floquet_real": ("Floquet multiplier, real part", "1"),
        "floquet_imag": ("Floquet multiplier, imaginary part", "1"),
    }
    coords = {
        "cycle": np.arange(n_cyc),
        "point": np.arange(n_pts),
        "component": np.arange(size),
        "multiplier": np.arange(n_mult),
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
        coords["joint"] = np.arange(1, n_beads - 1)
        coords["bond"] = np.arange(n_beads - 1)
    ds = xr.Dataset(data, coords=coords)
    for name, (long_name, units) in meta.items():
        ds[name].attrs["long_name"] = long_name
        if units:
            ds[name].attrs["units"] = units
    ds["point"].attrs["long_name"] = "orbit point k, z_k = P^k(z_0)"
    out = {"title": "filsim periodic orbits of the stroboscopic map", "Conventions": "CF-1.10"}
    out.update(attrs)
    successes = sorted({int(r.period) for r in results if r.success})
    out["cycles.periods"] = ",".join(str(p) for p in sharkovskii_sorted(successes))
    out["cycles.leading_period"] = leading_period(successes)
    out["cycles.n_converged"] = len([r for r in results if r.success])
    out.update(provenance())
    ds.attrs.update(out)
    return ds
