"""Newton–Krylov with a hookstep: solve ``F(x) = 0`` from values and Jacobian-vector products.

GMRES (Arnoldi) builds a Krylov subspace, and the step is the minimiser of
the linear model inside a trust region, found from the SVD of the small
Hessenberg matrix (Viswanath's "hookstep"; Dennis & Schnabel, ch. 6). The
solver knows nothing of maps or filaments: :mod:`filsim.orbits.shooting`
turns a map into ``F``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

EPS = float(np.finfo(np.float64).eps)


class MapError(RuntimeError):
    """The map could not be evaluated at a state (integration failure, invalid shape)."""


# Errors that mean "the map is not defined there": the solver rejects the trial
# point and shrinks its trust region instead of failing.
MAP_ERRORS = (ArithmeticError, RuntimeError)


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


def held_at_own_anchors(
    resolve: Callable[[np.ndarray], NewtonResult], res: NewtonResult, rounds: int, points: str
) -> NewtonResult:
    """A solution of an anchored map (frozen steps) that holds at its own anchors.

    ``res`` was converged with the steps recorded at earlier states; ``resolve(x)``
    solves again from ``x`` with the steps recorded at ``x``. The solution counts once
    such a solve needs no iteration; after ``rounds`` solves that still iterate, the
    last is returned as failed, saying so (``points``: what was re-anchored, e.g. "its
    own points").
    """
    for _ in range(rounds):
        res = resolve(res.x)
        if not res.success or res.n_iter == 0:
            return res
    if res.success and res.n_iter > 0:
        res = dataclasses.replace(
            res,
            success=False,
            message=f"{res.message}; but not with the steps recorded at {points} after "
            f"{rounds} rounds",
        )
    return res
