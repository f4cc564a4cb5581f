"""Maps whose periodic orbits are sought: the protocol, a plain-function map, the filament's.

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
rotation invariant, so the orientation is kept (docs/model.md). The unknowns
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
orbit and its rotated copy are identified by
:func:`filsim.orbits.search.deduplicate` with ``shifts = ShapeMap.symmetry_shifts``.

Note also that a straight filament is a fixed point at **every**
orientation (a straight chain stays straight in a linear flow with local
drag, and it rotates like a rigid rod, which comes back after a period of
zero net strain). The straight fixed points form a one-parameter family with
a Floquet multiplier 1 along it; Newton converges to some member.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .. import shape
from ..frozen_steps import ScheduleBook, record_phase_map, replay_phase_map
from ..integrate import resolve_method
from ..scene import Scene
from ..simulate import SimulationError
from ..strobe import TANGENT_METHODS, TangentError, phase_map, tangent_period_map
from .newton import EPS, MapError

# ==========================================================================
# maps
# ==========================================================================

# anchor radius (relative) of the per-segment maps of multiple shooting: wider than a
# Newton solve's trial steps, so that a solve replays one schedule per segment
SEGMENT_ANCHOR_RADIUS = 0.5


class OrbitMap(Protocol):
    """What :func:`periodic_orbit` needs from a map (see the module docstring)."""

    has_jvp: bool
    fd_noise: float
    steps_per_period: int

    def step(self, x: np.ndarray, n: int, start: int = 0) -> np.ndarray: ...

    def jvp(self, x: np.ndarray, v: np.ndarray, n: int, start: int = 0) -> np.ndarray: ...

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray: ...

    def normalize(self, x: np.ndarray) -> np.ndarray: ...

    # Optional: ``anchored`` (True when the map's value depends on the states it
    # evaluated before, as the frozen-step NDF's does: a solution then counts only once
    # the map anchored at its own points holds it) and ``segment_maps(m)`` (one map
    # per shooting segment); a map without them is neither.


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
    frozen_steps: the NDF's steps frozen (:mod:`filsim.frozen_steps`): each
    segment replays the steps and orders recorded at the nearest earlier state
    of that segment within ``anchor_radius`` (relative; ``book``), so the map is
    smooth to round-off and its tangent is its exact derivative; needs the NDF.
    The map then depends on what was evaluated before (the anchors):
    ``book.clear()`` starts afresh; :meth:`segment_maps` gives shooting one map
    per segment.
    """

    scene: Scene
    jvp_method: str = "tangent"
    steps_per_period: int = 1
    frozen_steps: bool = False
    anchor_radius: float = 1e-3
    book: ScheduleBook = field(init=False, compare=False, repr=False)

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
                f"`jvp_method` = 'tangent' needs one of {list(TANGENT_METHODS)}, "
                f"the scene has {self.scene.integrator.method!r}; use jvp_method='fd'"
            )
        object.__setattr__(self, "book", ScheduleBook(radius=float(self.anchor_radius)))
        if self.frozen_steps and resolve_method(self.scene.integrator.method) != "ndf":
            raise ValueError(
                f"`frozen_steps` needs the NDF, the scene has {self.scene.integrator.method!r}"
            )

    @property
    def anchored(self) -> bool:
        """Whether the map's value depends on its anchors (:class:`OrbitMap`)."""
        return self.frozen_steps

    def with_rtol(self, rtol: float) -> ShapeMap:
        """The same map integrated with ``rtol = atol = rtol``."""
        scene = self.scene.replace({"integrator.rtol": rtol, "integrator.atol": rtol})
        return dataclasses.replace(self, scene=scene)

    def with_steps_per_period(self, steps: int) -> ShapeMap:
        """The same flow with ``steps`` map steps per period."""
        return dataclasses.replace(self, steps_per_period=int(steps))

    def with_book(self, book: ScheduleBook) -> ShapeMap:
        """This map keeping its anchors in ``book``, which other maps may share: maps of
        one flow at several parameters (mubar) that share a book replay the same steps
        at all of them, so the map is smooth in the parameter too (arclength
        continuation differentiates it there)."""
        out = dataclasses.replace(self)
        object.__setattr__(out, "book", book)
        return out

    def segment_maps(self, m: int) -> list[ShapeMap]:
        """Maps for ``m`` shooting segments: with frozen steps, one per segment, each with
        an empty book and a wide anchor radius (:data:`SEGMENT_ANCHOR_RADIUS`): a segment
        replays the schedule of its first state through a whole Newton solve, so the
        solve sees one smooth map, and a new solve (new maps) records afresh at its start.
        Without frozen steps, this map ``m`` times."""
        if not self.frozen_steps:
            return [self] * m
        return [dataclasses.replace(self, anchor_radius=SEGMENT_ANCHOR_RADIUS) for _ in range(m)]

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
            if self.frozen_steps:
                out = self._replayed(z, self.to_positions(z), int(n), int(start))
            else:
                out = phase_map(
                    self.scene, self.to_positions(z), int(n), self.steps_per_period, start
                )
        except (SimulationError, ValueError) as err:
            raise MapError(str(err)) from err
        return self.from_positions(out)

    def _schedules(self, z, positions, n, start):
        """The schedules the segment ``(start mod m, n)`` replays at ``z`` (``positions``): its
        nearest anchor's, or those recorded at ``z``, which becomes an anchor."""
        key = (start % self.steps_per_period, n)
        schedules = self.book.find(key, z)
        if schedules is None:
            _, schedules = record_phase_map(self.scene, positions, n, self.steps_per_period, start)
            self.book.add(key, z, schedules)
            self.book.n_recorded += 1
        else:
            self.book.n_replayed += 1
        return schedules

    def _replayed(self, z, positions, n, start, tangents=None):
        """The frozen-step map of ``n`` phase steps from ``start`` at ``z`` (``positions``;
        with ``tangents``, also its derivative along them). At an anchor the replay, not
        the recorded call, is the value, so that the map has no jump there."""
        return replay_phase_map(
            self.scene, positions, self._schedules(z, positions, n, start),
            self.steps_per_period, start, tangents,
        )  # fmt: skip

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
            if self.frozen_steps:
                out, dout = self._replayed(
                    z, positions, int(n), int(start), self._positions_tangent(z, block)
                )
            else:
                out, dout = tangent_period_map(
                    self.scene,
                    positions,
                    self._positions_tangent(z, block),
                    int(n),
                    self.steps_per_period,
                    start,
                )
        except (SimulationError, TangentError, ValueError) as err:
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


@dataclass(frozen=True)
class WithProducts:
    """``residual_map`` with the Jacobian-vector products of ``product_map``.

    Both are the same flow integrated by different methods (:class:`ShapeMap`):
    every value (``step``, ``difference``, the layout) is ``residual_map``'s, so an
    orbit is converged on it, while the products, the dense Jacobians included,
    come from ``product_map``, for instance the NDF's exact tangent at a fraction
    of rodas4's cost. An inexact Jacobian only turns Newton's last iterations
    from quadratic to linear; the multipliers are ``product_map``'s.
    """

    residual_map: ShapeMap
    product_map: ShapeMap

    def __getattr__(self, name):
        # step, difference, normalize, the layout and everything else of the
        # residual map (not the fields
        # themselves, which copy and pickle look up before they are set)
        if name in ("residual_map", "product_map") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.residual_map, name)

    @property
    def has_jvp(self) -> bool:
        return self.product_map.has_jvp

    def jvp(self, z, v, n=1, start=0) -> np.ndarray:
        return self.product_map.jvp(z, v, n, start)

    def jacobian(self, z, n=1) -> np.ndarray:
        return self.product_map.jacobian(z, n)

    def with_rtol(self, rtol: float) -> WithProducts:
        return WithProducts(self.residual_map.with_rtol(rtol), self.product_map.with_rtol(rtol))

    def with_steps_per_period(self, steps: int) -> WithProducts:
        return WithProducts(
            self.residual_map.with_steps_per_period(steps),
            self.product_map.with_steps_per_period(steps),
        )

    def segment_maps(self, m: int) -> list[WithProducts]:
        maps = zip(self.residual_map.segment_maps(m), self.product_map.segment_maps(m), strict=True)
        return [WithProducts(r, p) for r, p in maps]
